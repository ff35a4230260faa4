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
//! **Lookup.** With weights shifted to `w_i ≤ 0`, the power distance is a Euclidean
//! distance in four dimensions: `|x − s_i|² − w_i = |(x, 0) − (s_i, h_i)|²` with
//! `h_i = √(−w_i)`. The seeds are lifted to `(s_i, h_i)` and stored in a 4-D k-d tree
//! (median splits on the widest dimension, leaves of 8); a query is an exact
//! nearest-neighbour search, pruned by the distance to each node's bounding box, so
//! strongly weighted diagrams (a few very large cells) cost no more than Voronoi ones.
//! In a periodic box the 26 neighbouring images of the query are searched as well,
//! each only when the box image is closer than the best power distance found. Ties go
//! to the lower seed index.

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
    tree: KdTree,
}

#[derive(Debug, Clone, Default)]
struct KdTree {
    pts: Vec<[f64; 4]>,
    idx: Vec<u32>,
    nodes: Vec<KdNode>,
}

#[derive(Debug, Clone, Copy)]
struct KdNode {
    lo: [f64; 4],
    hi: [f64; 4],
    start: u32,
    end: u32,
    left: u32,
    right: u32,
}

const LEAF: u32 = u32::MAX;

impl KdTree {
    fn new(pts: Vec<[f64; 4]>) -> Self {
        let n = pts.len();
        let mut t = KdTree { pts, idx: (0..n as u32).collect(), nodes: Vec::with_capacity(2 * n / 8 + 2) };
        if n > 0 {
            t.build(0, n);
        }
        t
    }
    fn build(&mut self, start: usize, end: usize) -> u32 {
        let mut lo = [f64::INFINITY; 4];
        let mut hi = [f64::NEG_INFINITY; 4];
        for &i in &self.idx[start..end] {
            let p = self.pts[i as usize];
            for k in 0..4 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(KdNode { lo, hi, start: start as u32, end: end as u32, left: LEAF, right: LEAF });
        if end - start > 8 {
            let dim = (0..4).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
            let mid = (start + end) / 2;
            let pts = &self.pts;
            self.idx[start..end].select_nth_unstable_by(mid - start, |a, b| pts[*a as usize][dim].total_cmp(&pts[*b as usize][dim]));
            let l = self.build(start, mid);
            let r = self.build(mid, end);
            self.nodes[id as usize].left = l;
            self.nodes[id as usize].right = r;
        }
        id
    }
    #[inline]
    fn box_d2(n: &KdNode, q: &[f64; 4]) -> f64 {
        let mut d = 0.0;
        for k in 0..4 {
            let v = if q[k] < n.lo[k] { n.lo[k] - q[k] } else if q[k] > n.hi[k] { q[k] - n.hi[k] } else { 0.0 };
            d += v * v;
        }
        d
    }
    fn nearest(&self, node: u32, q: &[f64; 4], best: &mut (f64, u32)) {
        let n = &self.nodes[node as usize];
        if Self::box_d2(n, q) > best.0 {
            return;
        }
        if n.left == LEAF {
            for &i in &self.idx[n.start as usize..n.end as usize] {
                let p = &self.pts[i as usize];
                let d = (0..4).map(|k| (p[k] - q[k]) * (p[k] - q[k])).sum::<f64>();
                if d < best.0 || (d == best.0 && i < best.1) {
                    *best = (d, i);
                }
            }
            return;
        }
        let (a, b) = (n.left, n.right);
        let (da, db) = (Self::box_d2(&self.nodes[a as usize], q), Self::box_d2(&self.nodes[b as usize], q));
        if da <= db {
            self.nearest(a, q, best);
            self.nearest(b, q, best);
        } else {
            self.nearest(b, q, best);
            self.nearest(a, q, best);
        }
    }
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
        let mut t = Laguerre { box_um, periodic, seeds, weights, tree: KdTree::default() };
        t.rebuild();
        t.check_coincident()?;
        Ok(t)
    }

    /// Rebuild the search tree (after deserialising, or after moving seeds).
    pub fn rebuild(&mut self) {
        let pts = self.seeds.iter().zip(&self.weights).map(|(s, w)| [s[0], s[1], s[2], (-w).max(0.0).sqrt()]).collect();
        self.tree = KdTree::new(pts);
    }

    fn check_coincident(&self) -> Result<()> {
        let tol = 1e-9 * self.box_um.iter().copied().fold(0.0, f64::max);
        let mut order: Vec<usize> = (0..self.seeds.len()).collect();
        order.sort_by(|&a, &b| self.seeds[a][0].total_cmp(&self.seeds[b][0]).then(a.cmp(&b)));
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if self.seeds[j][0] - self.seeds[i][0] > tol {
                    break;
                }
                let d2: f64 = (0..3).map(|c| (self.seeds[i][c] - self.seeds[j][c]).powi(2)).sum();
                if d2 <= tol * tol {
                    return Err(Error::invalid(
                        "seeds",
                        format!("seeds {} and {} coincide at {:?}; their cells are undefined", i.min(j), i.max(j), self.seeds[i]),
                    ));
                }
            }
        }
        Ok(())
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
        let mut best = (f64::INFINITY, u32::MAX);
        self.tree.nearest(0, &[q[0], q[1], q[2], 0.0], &mut best);
        if self.periodic {
            let l = self.box_um;
            for sx in -1i32..=1 {
                for sy in -1i32..=1 {
                    for sz in -1i32..=1 {
                        if sx == 0 && sy == 0 && sz == 0 {
                            continue;
                        }
                        let s = [sx, sy, sz];
                        // distance from the query to the image box [S, S + L]
                        let mut d2 = 0.0;
                        let mut qi = [0.0; 4];
                        for k in 0..3 {
                            qi[k] = q[k] - s[k] as f64 * l[k];
                            let v = if qi[k] < 0.0 { -qi[k] } else if qi[k] > l[k] { qi[k] - l[k] } else { 0.0 };
                            d2 += v * v;
                        }
                        if d2 <= best.0 {
                            self.tree.nearest(0, &qi, &mut best);
                        }
                    }
                }
            }
        }
        best.1 as usize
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
