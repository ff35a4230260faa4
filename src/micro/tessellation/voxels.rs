//! Voxel images of a Laguerre tessellation: cell volumes, centroids, face-sharing
//! neighbours and planar sections.
//!
//! The box is sampled at voxel centres `x = (i + ½) h`; each voxel takes the cell of
//! its centre ([`super::laguerre::Laguerre::grain_at`], exact). Volumes and shared face
//! areas converge as O(h) with the voxel size; sections are whole voxel planes.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::laguerre::Laguerre;

/// A labelled voxel grid.
#[derive(Debug, Clone)]
pub struct Voxels {
    /// Voxels per edge.
    pub n: [usize; 3],
    /// Voxel edge, µm.
    pub h: [f64; 3],
    /// Cell of every voxel, x fastest.
    pub labels: Vec<u32>,
    /// Periodic box?
    pub periodic: bool,
}

impl Voxels {
    /// Voxelise with about `n_long` voxels along the longest box edge (cubic voxels).
    pub fn new(t: &Laguerre, n_long: usize) -> Voxels {
        let lmax = t.box_um.iter().copied().fold(0.0, f64::max);
        let h0 = lmax / n_long.max(1) as f64;
        let n = [0, 1, 2].map(|k| ((t.box_um[k] / h0).round() as usize).max(1));
        let h = [0, 1, 2].map(|k| t.box_um[k] / n[k] as f64);
        let labels: Vec<u32> = (0..n[2])
            .into_par_iter()
            .flat_map_iter(|z| {
                let mut out = Vec::with_capacity(n[0] * n[1]);
                for y in 0..n[1] {
                    for x in 0..n[0] {
                        let p = [(x as f64 + 0.5) * h[0], (y as f64 + 0.5) * h[1], (z as f64 + 0.5) * h[2]];
                        out.push(t.grain_at(p) as u32);
                    }
                }
                out.into_iter()
            })
            .collect();
        Voxels { n, h, labels, periodic: t.periodic }
    }

    #[inline]
    fn idx(&self, x: usize, y: usize, z: usize) -> usize {
        (z * self.n[1] + y) * self.n[0] + x
    }

    /// Voxel volume, µm³.
    pub fn voxel_volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    /// Cell volumes (µm³) and centroids (µm; for a periodic box the centroid of the
    /// minimum images about `seeds`, wrapped into the box).
    pub fn volumes_centroids(&self, t: &Laguerre) -> (Vec<f64>, Vec<[f64; 3]>) {
        let m = t.len();
        let mut cnt = vec![0usize; m];
        let mut acc = vec![[0.0f64; 3]; m];
        for z in 0..self.n[2] {
            for y in 0..self.n[1] {
                for x in 0..self.n[0] {
                    let l = self.labels[self.idx(x, y, z)] as usize;
                    let p = [(x as f64 + 0.5) * self.h[0], (y as f64 + 0.5) * self.h[1], (z as f64 + 0.5) * self.h[2]];
                    let s = t.seeds[l];
                    cnt[l] += 1;
                    for k in 0..3 {
                        let mut d = p[k] - s[k];
                        if self.periodic {
                            let bl = t.box_um[k];
                            d -= bl * (d / bl).round();
                        }
                        acc[l][k] += d;
                    }
                }
            }
        }
        let v = self.voxel_volume();
        let vols = cnt.iter().map(|&c| c as f64 * v).collect();
        let cents = (0..m)
            .map(|i| {
                if cnt[i] == 0 {
                    return t.seeds[i];
                }
                let mut c = [0.0; 3];
                for k in 0..3 {
                    c[k] = t.seeds[i][k] + acc[i][k] / cnt[i] as f64;
                    c[k] = if self.periodic { c[k].rem_euclid(t.box_um[k]) } else { c[k].clamp(0.0, t.box_um[k]) };
                }
                c
            })
            .collect();
        (vols, cents)
    }

    /// Face-sharing neighbours of every cell with the shared area (µm²).
    pub fn neighbours(&self, m: usize) -> Vec<BTreeMap<u32, f64>> {
        let mut nb: Vec<BTreeMap<u32, f64>> = vec![BTreeMap::new(); m];
        let fa = [self.h[1] * self.h[2], self.h[0] * self.h[2], self.h[0] * self.h[1]];
        for z in 0..self.n[2] {
            for y in 0..self.n[1] {
                for x in 0..self.n[0] {
                    let a = self.labels[self.idx(x, y, z)];
                    let nexts = [(x + 1, y, z, 0), (x, y + 1, z, 1), (x, y, z + 1, 2)];
                    for (xn, yn, zn, k) in nexts {
                        let c = [xn, yn, zn];
                        if c[k] >= self.n[k] {
                            if !self.periodic {
                                continue;
                            }
                        }
                        let w = [c[0] % self.n[0], c[1] % self.n[1], c[2] % self.n[2]];
                        let b = self.labels[self.idx(w[0], w[1], w[2])];
                        if a != b {
                            *nb[a as usize].entry(b).or_default() += fa[k];
                            *nb[b as usize].entry(a).or_default() += fa[k];
                        }
                    }
                }
            }
        }
        nb
    }

    /// Areas (µm²) of the planar sections of the cells by voxel planes normal to x, y
    /// and z, every `every` planes; sections with fewer than `min_px` voxel faces are
    /// left out (the analogue of EBSD's minimum grain size).
    pub fn section_areas(&self, every: usize, min_px: usize) -> Vec<f64> {
        let m = self.labels.iter().copied().max().unwrap_or(0) as usize + 1;
        let mut out = Vec::new();
        let mut cnt = vec![0usize; m];
        let mut touched: Vec<u32> = Vec::new();
        let every = every.max(1);
        for axis in 0..3 {
            let (u, v) = match axis {
                0 => (1, 2),
                1 => (0, 2),
                _ => (0, 1),
            };
            let fa = self.h[u] * self.h[v];
            let mut s = every / 2;
            while s < self.n[axis] {
                for j in 0..self.n[v] {
                    for i in 0..self.n[u] {
                        let mut c = [0usize; 3];
                        c[axis] = s;
                        c[u] = i;
                        c[v] = j;
                        let l = self.labels[self.idx(c[0], c[1], c[2])];
                        if cnt[l as usize] == 0 {
                            touched.push(l);
                        }
                        cnt[l as usize] += 1;
                    }
                }
                for &l in &touched {
                    if cnt[l as usize] >= min_px {
                        out.push(cnt[l as usize] as f64 * fa);
                    }
                    cnt[l as usize] = 0;
                }
                touched.clear();
                s += every;
            }
        }
        out
    }
}
