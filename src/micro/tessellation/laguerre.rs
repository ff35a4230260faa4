//! Laguerre (power) tessellation of a box and its exact point → cell lookup.
//!
//! Seeds `s_i` with weights `w_i` (µm²) partition the box into cells
//!
//! ```text
//! C_i = { x : |x − s_i|² − w_i ≤ |x − s_j|² − w_j  for all j },
//! ```
//!
//! convex polyhedra (Aurenhammer 1987); equal weights give the Voronoi tessellation.
//! Adding one constant to every weight changes nothing, so weights are stored shifted
//! to `max w = 0`. With a periodic box the distance is the minimum-image distance.
//!
//! **Lookup.** Seeds are binned into a uniform grid of buckets of edge `h`. A query
//! visits buckets in rings of growing Chebyshev radius `k` around its own bucket;
//! every seed outside rings `0..=k` is at least `k h` away, so its power distance is at
//! least `(k h)² − max w = (k h)²`, and the search stops as soon as the best power
//! distance found is below that bound. The result is exact (ties go to the lower
//! index), and each query costs a few dozen distance evaluations.

use crate::error::{Error, Result};

/// A Laguerre tessellation of the box `[0, L_x] × [0, L_y] × [0, L_z]` (µm).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Laguerre {
    /// Box edge lengths, µm.
    pub box_um: [f64; 3],
    /// Periodic in all three directions?
    pub periodic: bool,
    /// Seed positions, µm.
    pub seeds: Vec<[f64; 3]>,
    /// Weights, µm² (shifted so that the largest is 0).
    pub weights: Vec<f64>,
    #[serde(skip)]
    grid: Buckets,
}

#[derive(Debug, Clone, Default)]
struct Buckets {
    n: [usize; 3],
    h: [f64; 3],
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Laguerre {
    /// Build and check a tessellation. Errors: no seeds, non-finite or out-of-box
    /// seeds, weights of the wrong length or non-finite, coincident seeds (two seeds
    /// closer than 10⁻⁹ of the box size: their cells would be undefined).
    /// Zero weights are allowed (Voronoi); coplanar seeds are allowed (the cells are
    /// then prisms).
    pub fn new(box_um: [f64; 3], periodic: bool, seeds: Vec<[f64; 3]>, weights: Vec<f64>) -> Result<Self> {
        if seeds.is_empty() {
            return Err(Error::invalid("seeds", "a tessellation needs at least one seed"));
        }
        if !box_um.iter().all(|l| l.is_finite() && *l > 0.0) {
            return Err(Error::invalid("box_um", format!("box edges must be positive, got {box_um:?}")));
        }
        if weights.len() != seeds.len() {
            return Err(Error::invalid("weights", format!("{} weights for {} seeds", weights.len(), seeds.len())));
        }
        for (i, s) in seeds.iter().enumerate() {
            for k in 0..3 {
                if !s[k].is_finite() || s[k] < 0.0 || s[k] > box_um[k] {
                    return Err(Error::invalid("seeds", format!("seed {i} at {s:?} is outside the box {box_um:?}")));
                }
            }
            if !weights[i].is_finite() {
                return Err(Error::invalid("weights", format!("weight of seed {i} is not finite ({})", weights[i])));
            }
        }
        let wmax = weights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let weights: Vec<f64> = weights.iter().map(|w| w - wmax).collect();
        let mut t = Laguerre { box_um, periodic, seeds, weights, grid: Buckets::default() };
        t.rebuild();
        t.check_coincident()?;
        Ok(t)
    }

    /// Rebuild the bucket grid (after deserialising, or after moving seeds).
    pub fn rebuild(&mut self) {
        let n = self.seeds.len();
        let vol = self.box_um[0] * self.box_um[1] * self.box_um[2];
        let h0 = (vol / n as f64).cbrt();
        let mut nb = [1usize; 3];
        let mut h = [0.0; 3];
        for k in 0..3 {
            nb[k] = ((self.box_um[k] / h0).floor() as usize).clamp(1, 256);
            h[k] = self.box_um[k] / nb[k] as f64;
        }
        let mut count = vec![0usize; nb[0] * nb[1] * nb[2] + 1];
        let cell: Vec<usize> = self.seeds.iter().map(|s| self.bucket_of(s, nb, h)).collect();
        for &c in &cell {
            count[c + 1] += 1;
        }
        for i in 1..count.len() {
            count[i] += count[i - 1];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; n];
        for (i, &c) in cell.iter().enumerate() {
            items[fill[c]] = i as u32;
            fill[c] += 1;
        }
        self.grid = Buckets { n: nb, h, start: count, items };
    }

    fn bucket_of(&self, p: &[f64; 3], nb: [usize; 3], h: [f64; 3]) -> usize {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            idx[k] = ((p[k] / h[k]).floor().max(0.0) as usize).min(nb[k] - 1);
        }
        (idx[2] * nb[1] + idx[1]) * nb[0] + idx[0]
    }

    fn check_coincident(&self) -> Result<()> {
        let tol = 1e-9 * self.box_um.iter().copied().fold(0.0, f64::max);
        for i in 0..self.seeds.len() {
            let s = self.seeds[i];
            let mut hit = None;
            self.visit_ring_buckets(&s, 1, |j| {
                if j as usize != i && self.dist2(&s, &self.seeds[j as usize]) <= tol * tol {
                    hit = Some(j);
                }
            });
            if let Some(j) = hit {
                return Err(Error::invalid(
                    "seeds",
                    format!("seeds {} and {} coincide at {:?}; their cells are undefined", i.min(j as usize), i.max(j as usize), s),
                ));
            }
        }
        Ok(())
    }

    /// Visit the seeds of all buckets within Chebyshev radius `r` of p's bucket.
    fn visit_ring_buckets(&self, p: &[f64; 3], r: usize, mut f: impl FnMut(u32)) {
        let g = &self.grid;
        let c = [0, 1, 2].map(|k| ((p[k] / g.h[k]).floor().max(0.0) as i64).min(g.n[k] as i64 - 1));
        let r = r as i64;
        let span = |k: usize| -> Vec<i64> {
            let n = g.n[k] as i64;
            if self.periodic {
                if 2 * r + 1 >= n {
                    (0..n).collect()
                } else {
                    (c[k] - r..=c[k] + r).map(|v| v.rem_euclid(n)).collect()
                }
            } else {
                (c[k] - r..=c[k] + r).filter(|&v| v >= 0 && v < n).collect()
            }
        };
        let (sx, sy, sz) = (span(0), span(1), span(2));
        for &z in &sz {
            for &y in &sy {
                for &x in &sx {
                    let b = ((z as usize) * g.n[1] + y as usize) * g.n[0] + x as usize;
                    for &it in &g.items[g.start[b]..g.start[b + 1]] {
                        f(it);
                    }
                }
            }
        }
    }

    /// Squared (minimum-image when periodic) distance.
    #[inline]
    pub fn dist2(&self, a: &[f64; 3], b: &[f64; 3]) -> f64 {
        let mut d2 = 0.0;
        for k in 0..3 {
            let mut d = a[k] - b[k];
            if self.periodic {
                let l = self.box_um[k];
                d -= l * (d / l).round();
            }
            d2 += d * d;
        }
        d2
    }

    /// Power distance of `p` to seed `i`.
    #[inline]
    pub fn power(&self, p: &[f64; 3], i: usize) -> f64 {
        self.dist2(p, &self.seeds[i]) - self.weights[i]
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.seeds.len()
    }

    /// No cells?
    pub fn is_empty(&self) -> bool {
        self.seeds.is_empty()
    }

    /// The cell (grain index) containing point `p` (µm). Points outside the box are
    /// wrapped into it when periodic and clamped to it otherwise.
    pub fn grain_at(&self, p: [f64; 3]) -> usize {
        let mut q = p;
        for k in 0..3 {
            let l = self.box_um[k];
            q[k] = if self.periodic { q[k].rem_euclid(l) } else { q[k].clamp(0.0, l) };
        }
        let g = &self.grid;
        let c = [0, 1, 2].map(|k| ((q[k] / g.h[k]).floor().max(0.0) as i64).min(g.n[k] as i64 - 1));
        let hmin = g.h.iter().copied().fold(f64::INFINITY, f64::min);
        let nmax = *g.n.iter().max().unwrap_or(&1) as i64;
        let mut best = (f64::INFINITY, usize::MAX);
        let consider = |i: u32, best: &mut (f64, usize)| {
            let pw = self.power(&q, i as usize);
            if pw < best.0 || (pw == best.0 && (i as usize) < best.1) {
                *best = (pw, i as usize);
            }
        };
        let limit = if self.periodic { (nmax - 1) / 2 } else { nmax };
        for r in 0..=limit {
            // shell of Chebyshev radius r
            for dz in -r..=r {
                for dy in -r..=r {
                    for dx in -r..=r {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                            continue;
                        }
                        let idx = [c[0] + dx, c[1] + dy, c[2] + dz];
                        let mut b = [0usize; 3];
                        let mut ok = true;
                        for k in 0..3 {
                            let n = g.n[k] as i64;
                            if self.periodic {
                                b[k] = idx[k].rem_euclid(n) as usize;
                            } else if idx[k] < 0 || idx[k] >= n {
                                ok = false;
                            } else {
                                b[k] = idx[k] as usize;
                            }
                        }
                        if !ok {
                            continue;
                        }
                        let bi = (b[2] * g.n[1] + b[1]) * g.n[0] + b[0];
                        for &it in &g.items[g.start[bi]..g.start[bi + 1]] {
                            consider(it, &mut best);
                        }
                    }
                }
            }
            let bound = (r as f64 * hmin).powi(2);
            if best.1 != usize::MAX && best.0 <= bound {
                return best.1;
            }
        }
        if self.periodic {
            // rings wrapped around the whole box: make sure by a full scan
            for i in 0..self.len() {
                consider(i as u32, &mut best);
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute(t: &Laguerre, p: [f64; 3]) -> usize {
        (0..t.len()).min_by(|&a, &b| t.power(&p, a).total_cmp(&t.power(&p, b)).then(a.cmp(&b))).unwrap()
    }

    #[test]
    fn lookup_equals_brute_force_periodic_and_not() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for periodic in [false, true] {
            let n = 300;
            let l = [10.0, 12.0, 8.0];
            let seeds: Vec<[f64; 3]> = (0..n).map(|_| [rng.gen::<f64>() * l[0], rng.gen::<f64>() * l[1], rng.gen::<f64>() * l[2]]).collect();
            let w: Vec<f64> = (0..n).map(|_| rng.gen::<f64>() * 2.0).collect();
            let t = Laguerre::new(l, periodic, seeds, w).unwrap();
            for _ in 0..3000 {
                let p = [rng.gen::<f64>() * l[0], rng.gen::<f64>() * l[1], rng.gen::<f64>() * l[2]];
                assert_eq!(t.grain_at(p), brute(&t, p));
            }
        }
    }

    #[test]
    fn coincident_seeds_are_refused_and_coplanar_seeds_work() {
        let e = Laguerre::new([1.0; 3], false, vec![[0.5; 3], [0.2; 3], [0.5; 3]], vec![0.0; 3]).unwrap_err().to_string();
        assert!(e.contains("seeds 0 and 2 coincide"), "{e}");
        let seeds: Vec<[f64; 3]> = (0..16).map(|i| [(i % 4) as f64 * 0.25 + 0.1, (i / 4) as f64 * 0.25 + 0.1, 0.5]).collect();
        let t = Laguerre::new([1.0; 3], false, seeds, vec![0.0; 16]).unwrap();
        // prism cells: the z coordinate does not matter
        assert_eq!(t.grain_at([0.12, 0.37, 0.0]), t.grain_at([0.12, 0.37, 1.0]));
        assert_eq!(t.grain_at([0.12, 0.37, 0.9]), 4);
        assert!(Laguerre::new([1.0; 3], false, vec![[2.0, 0.0, 0.0]], vec![0.0]).is_err());
        assert!(Laguerre::new([1.0; 3], false, vec![[0.5; 3]], vec![f64::NAN]).is_err());
    }

    #[test]
    fn larger_weight_takes_the_bisector_away() {
        // two seeds on x; power bisector at x = (d² + w1 − w2)/(2d) from seed 1
        let t = Laguerre::new([4.0, 1.0, 1.0], false, vec![[1.0, 0.5, 0.5], [3.0, 0.5, 0.5]], vec![1.0, 0.0]).unwrap();
        let xb = 1.0 + (4.0 + 1.0) / 4.0;
        assert_eq!(t.grain_at([xb - 1e-6, 0.5, 0.5]), 0);
        assert_eq!(t.grain_at([xb + 1e-6, 0.5, 0.5]), 1);
    }
}
