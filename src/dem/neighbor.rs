//! Neighbour search: cell lists and Morton (Z-order) sorting.
//!
//! Elements are binned into cubic cells of side ≥ the largest interaction range; a
//! query visits the 27 cells around a point. Element arrays are re-ordered along the
//! Morton curve of their cell coordinates ([`morton_order`]) so that elements close
//! in space are close in memory; bonds sorted by `(i, j)` then walk memory almost
//! sequentially.

use nalgebra::Vector3;
use rayon::prelude::*;

/// Spread the low 21 bits of `v` to every third bit.
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

/// 63-bit Morton code of integer cell coordinates.
pub fn morton3(a: u64, b: u64, c: u64) -> u64 {
    spread(a) | spread(b) << 1 | spread(c) << 2
}

/// Permutation sorting points along the Morton curve of a grid of cell side `cell`
/// (new index k holds old point `perm[k]`). Ties keep the old order (stable).
pub fn morton_order(x: &[Vector3<f64>], cell: f64) -> Vec<u32> {
    if x.is_empty() {
        return vec![];
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    for p in x {
        lo = lo.inf(p);
    }
    let key = |p: &Vector3<f64>| {
        let q = (p - lo) / cell;
        morton3(q.x.max(0.0) as u64, q.y.max(0.0) as u64, q.z.max(0.0) as u64)
    };
    let mut perm: Vec<(u64, u32)> = x.iter().enumerate().map(|(k, p)| (key(p), k as u32)).collect();
    perm.sort_unstable();
    perm.into_iter().map(|(_, k)| k).collect()
}

/// A cell list over a set of points.
///
/// **Dense** when the points' bounding box holds at most `8·N + 27` cells of the
/// requested side: cell `(a, b, c)` is slot `(c·n_y + b)·n_x + a`, and points outside
/// the box are binned into its boundary cells. **Hashed** otherwise (a few elements
/// thrown far from a broken specimen): cell coordinates are hashed into `2·N`
/// (rounded up to a power of two) slots, and every item keeps its cell's coordinates,
/// so that a query returns the items of exactly the cells it asks for. In both modes
/// the cell side stays the requested one, and a query visits `(2·reach + 1)³` cells,
/// however far apart the points lie (coarsening the cells instead would make a query
/// visit every point: O(N²) per rebuild).
#[derive(Debug, Clone)]
pub struct CellGrid {
    lo: Vector3<f64>,
    cell: f64,
    /// Dense grid dimensions; `None`: hashed.
    dims: Option<[i64; 3]>,
    /// Hashed slots − 1 (a power of two minus one).
    mask: u64,
    start: Vec<u32>,
    items: Vec<u32>,
    /// Hashed mode: the cell coordinates of `items[k]`.
    keys: Vec<[i64; 3]>,
}

impl CellGrid {
    /// Bin `x` into cells of side `cell` (> 0).
    pub fn build(x: &[Vector3<f64>], cell: f64) -> Self {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in x {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if x.is_empty() || !(lo.iter().chain(hi.iter()).all(|v| v.is_finite())) {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let budget = 8.0 * x.len().max(1) as f64 + 27.0;
        let extent: Vec<f64> = (0..3).map(|a| ((hi[a] - lo[a]) / cell).floor() + 1.0).collect();
        let dense = extent[0] * extent[1] * extent[2] <= budget;
        let (dims, nslot, mask) = if dense {
            let d = [extent[0] as i64, extent[1] as i64, extent[2] as i64];
            (Some(d), (d[0] * d[1] * d[2]) as usize, 0)
        } else {
            let n = (2 * x.len()).next_power_of_two().max(1);
            (None, n, n as u64 - 1)
        };
        let mut g = CellGrid { lo, cell, dims, mask, start: vec![0; nslot + 1], items: vec![0; x.len()], keys: vec![] };
        let coords: Vec<[i64; 3]> = x.iter().map(|p| g.coords(p)).collect();
        let slots: Vec<usize> = coords.iter().map(|c| g.slot(c)).collect();
        for &c in &slots {
            g.start[c + 1] += 1;
        }
        for c in 0..nslot {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        if !dense {
            g.keys = vec![[0; 3]; x.len()];
        }
        for (k, &c) in slots.iter().enumerate() {
            let at = fill[c] as usize;
            g.items[at] = k as u32;
            if !dense {
                g.keys[at] = coords[k];
            }
            fill[c] += 1;
        }
        g
    }

    /// Cell coordinates of `p` (dense: clamped into the grid).
    fn coords(&self, p: &Vector3<f64>) -> [i64; 3] {
        let mut c = [0i64; 3];
        for a in 0..3 {
            // a saturating cast: far or non-finite coordinates land in an edge cell
            let q = ((p[a] - self.lo[a]) / self.cell).floor() as i64;
            c[a] = match self.dims {
                Some(d) => q.clamp(0, d[a] - 1),
                None => q.clamp(-(1 << 40), 1 << 40),
            };
        }
        c
    }

    /// The slot of cell `c` (dense: in the grid).
    fn slot(&self, c: &[i64; 3]) -> usize {
        match self.dims {
            Some(d) => ((c[2] * d[1] + c[1]) * d[0] + c[0]) as usize,
            None => {
                let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
                    ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
                ((h ^ h >> 29) & self.mask) as usize
            }
        }
    }

    /// Call `f(k)` for every point in the cells within `reach` cells of `p`.
    fn visit(&self, p: &Vector3<f64>, reach: usize, mut f: impl FnMut(u32)) {
        let c = self.coords(p);
        let r = reach as i64;
        match self.dims {
            Some(d) => {
                let span = |a: usize| ((c[a] - r).max(0), (c[a] + r).min(d[a] - 1));
                let (x0, x1) = span(0);
                let (y0, y1) = span(1);
                let (z0, z1) = span(2);
                for z in z0..=z1 {
                    for y in y0..=y1 {
                        let row = ((z * d[1] + y) * d[0]) as usize;
                        for x in x0 as usize..=x1 as usize {
                            let cc = row + x;
                            for &k in &self.items[self.start[cc] as usize..self.start[cc + 1] as usize] {
                                f(k);
                            }
                        }
                    }
                }
            }
            None => {
                for z in c[2] - r..=c[2] + r {
                    for y in c[1] - r..=c[1] + r {
                        for x in c[0] - r..=c[0] + r {
                            let q = [x, y, z];
                            let s = self.slot(&q);
                            for at in self.start[s] as usize..self.start[s + 1] as usize {
                                if self.keys[at] == q {
                                    f(self.items[at]);
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    /// Call `f(k)` for every point `k` within distance `r` of `p`, in the grid's fixed
    /// visiting order (no allocation, no sort).
    pub fn for_each_within(&self, x: &[Vector3<f64>], p: &Vector3<f64>, r: f64, mut f: impl FnMut(u32)) {
        let reach = (r / self.cell).ceil() as usize;
        self.visit(p, reach.max(1), |k| {
            if (x[k as usize] - p).norm_squared() <= r * r {
                f(k);
            }
        });
    }

    /// Points within distance `r` of `p` (sorted).
    pub fn within(&self, x: &[Vector3<f64>], p: &Vector3<f64>, r: f64) -> Vec<u32> {
        let reach = (r / self.cell).ceil() as usize;
        let mut out = vec![];
        self.visit(p, reach.max(1), |k| {
            if (x[k as usize] - p).norm_squared() <= r * r {
                out.push(k);
            }
        });
        out.sort_unstable();
        out
    }

    /// All pairs `(i, j)`, `i < j`, of spheres (centres `x`, radii `radius`) whose gap
    /// `|xⱼ − xᵢ| − Rᵢ − Rⱼ` is at most `gap` (seed Eq. 8), sorted. The cell side must be
    /// at least `2·R_max + gap`.
    pub fn pairs_within_gap(&self, x: &[Vector3<f64>], radius: &[f64], gap: f64) -> Vec<(u32, u32)> {
        let rmax = radius.iter().cloned().fold(0.0, f64::max);
        let reach = ((2.0 * rmax + gap) / self.cell).ceil().max(1.0) as usize;
        let per: Vec<Vec<(u32, u32)>> = (0..x.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|i| {
                let mut v = vec![];
                self.visit(&x[i], reach, |k| {
                    let j = k as usize;
                    if j > i {
                        let d = (x[j] - x[i]).norm();
                        if d - radius[i] - radius[j] <= gap {
                            v.push((i as u32, k));
                        }
                    }
                });
                v.sort_unstable();
                v
            })
            .collect();
        per.into_iter().flatten().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn cell_list_pairs_equal_brute_force() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let x: Vec<Vector3<f64>> = (0..400).map(|_| Vector3::new(rng.gen(), rng.gen(), rng.gen())).collect();
        let r: Vec<f64> = (0..400).map(|_| rng.gen_range(0.03..0.05)).collect();
        let g = CellGrid::build(&x, 0.11);
        let got = g.pairs_within_gap(&x, &r, 0.01);
        let mut want = vec![];
        for i in 0..400 {
            for j in i + 1..400 {
                if (x[j] - x[i]).norm() - r[i] - r[j] <= 0.01 {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(got, want);
        let p = Vector3::new(0.5, 0.5, 0.5);
        let w = g.within(&x, &p, 0.2);
        let bw: Vec<u32> = (0..400u32).filter(|&k| (x[k as usize] - p).norm() <= 0.2).collect();
        assert_eq!(w, bw);
    }

    /// A few points thrown far from a compact cloud (fragments of a broken specimen)
    /// switch the grid to hashed cells: the pairs and the queries stay exact, and a
    /// query visits only the cells it asks for.
    #[test]
    fn far_points_hash_the_cells_and_stay_exact() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut x: Vec<Vector3<f64>> = (0..500).map(|_| Vector3::new(rng.gen(), rng.gen(), rng.gen())).collect();
        x.push(Vector3::new(1e3, -2e4, 5.0));
        x.push(Vector3::new(1e3 + 0.05, -2e4, 5.0));
        x.push(Vector3::new(-1e9, 0.5, 0.5));
        let r = vec![0.03; x.len()];
        let g = CellGrid::build(&x, 0.1);
        assert!(g.dims.is_none(), "a sparse set is hashed");
        let got = g.pairs_within_gap(&x, &r, 0.02);
        let mut want = vec![];
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                if (x[j] - x[i]).norm() - r[i] - r[j] <= 0.02 {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(got, want);
        assert!(want.contains(&(500, 501)), "the far pair is found");
        let mut visited = 0usize;
        g.visit(&Vector3::new(0.5, 0.5, 0.5), 1, |_| visited += 1);
        assert!(visited < 200, "a query visits its 27 cells, not the whole set ({visited} points)");
        for p in [Vector3::new(0.5, 0.5, 0.5), Vector3::new(1e3, -2e4, 5.0)] {
            let w = g.within(&x, &p, 0.15);
            let bw: Vec<u32> = (0..x.len() as u32).filter(|&k| (x[k as usize] - p).norm() <= 0.15).collect();
            assert_eq!(w, bw);
        }
    }

    #[test]
    fn morton_code_interleaves_bits() {
        assert_eq!(morton3(1, 0, 0), 1);
        assert_eq!(morton3(0, 1, 0), 2);
        assert_eq!(morton3(0, 0, 1), 4);
        assert_eq!(morton3(3, 0, 0), 9);
    }
}
