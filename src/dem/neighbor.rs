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
#[derive(Debug, Clone)]
pub struct CellGrid {
    lo: Vector3<f64>,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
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
        if x.is_empty() {
            lo = Vector3::zeros();
            hi = Vector3::zeros();
        }
        let mut dims = [1usize; 3];
        let mut cell = cell;
        // Keep the grid to at most ~8 cells per point (memory bound for sparse sets).
        loop {
            for a in 0..3 {
                dims[a] = (((hi[a] - lo[a]) / cell).floor() as usize + 1).max(1);
            }
            if dims[0] * dims[1] * dims[2] <= 8 * x.len().max(1) + 27 {
                break;
            }
            cell *= 1.25;
        }
        let ncell = dims[0] * dims[1] * dims[2];
        let mut g = CellGrid { lo, cell, dims, start: vec![0; ncell + 1], items: vec![0; x.len()] };
        let cells: Vec<usize> = x.iter().map(|p| g.cell_of(p)).collect();
        for &c in &cells {
            g.start[c + 1] += 1;
        }
        for c in 0..ncell {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (k, &c) in cells.iter().enumerate() {
            g.items[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        g
    }

    fn coords(&self, p: &Vector3<f64>) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let q = ((p[a] - self.lo[a]) / self.cell).floor();
            c[a] = (q.max(0.0) as usize).min(self.dims[a] - 1);
        }
        c
    }

    fn cell_of(&self, p: &Vector3<f64>) -> usize {
        let c = self.coords(p);
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Call `f(k)` for every point in the cells within `reach` cells of `p`.
    fn visit(&self, p: &Vector3<f64>, reach: usize, mut f: impl FnMut(u32)) {
        let c = self.coords(p);
        let r = |a: usize| (c[a].saturating_sub(reach), (c[a] + reach).min(self.dims[a] - 1));
        let (x0, x1) = r(0);
        let (y0, y1) = r(1);
        let (z0, z1) = r(2);
        for z in z0..=z1 {
            for y in y0..=y1 {
                let row = (z * self.dims[1] + y) * self.dims[0];
                for x in x0..=x1 {
                    let cc = row + x;
                    for &k in &self.items[self.start[cc] as usize..self.start[cc + 1] as usize] {
                        f(k);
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

    #[test]
    fn morton_code_interleaves_bits() {
        assert_eq!(morton3(1, 0, 0), 1);
        assert_eq!(morton3(0, 1, 0), 2);
        assert_eq!(morton3(0, 0, 1), 4);
        assert_eq!(morton3(3, 0, 0), 9);
    }
}
