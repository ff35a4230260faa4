//! Map images (IPF and grain maps as PNG) and histogram helpers for the micro stage.

use std::collections::HashMap;
use std::path::Path;

use super::csl::Csl;
use super::ebsd::{EbsdMap, Grid};
use super::grains::{Merged, Segmentation, NO_GRAIN};
use super::orientation::ipf_colour;
use crate::error::Result;
use crate::plot::{write_rgb_png, Series};

/// Raster position of every map point: (pixel x, pixel y, width in pixels).
fn raster(map: &EbsdMap) -> (Vec<(usize, usize)>, usize, usize, usize) {
    let rows = map.rows();
    let cols = (0..rows).map(|r| map.row_start[r + 1] - map.row_start[r]).max().unwrap_or(1);
    let (sub, width) = match map.grid {
        Grid::Square => (1, cols),
        Grid::Hex => (2, 2 * cols + 1),
    };
    let pos = (0..map.len())
        .map(|i| {
            let (r, c) = map.row_col(i);
            let shift = if map.grid == Grid::Hex && r % 2 == 1 { 1 } else { 0 };
            (c * sub + shift, r)
        })
        .collect();
    (pos, sub, width, rows)
}

fn save_scaled(path: &Path, w: usize, h: usize, rgb: &[u8]) -> Result<()> {
    let f = (900 / w.max(1)).clamp(1, 8);
    let (sw, sh) = (w * f, h * f);
    let mut out = vec![0u8; sw * sh * 3];
    for y in 0..sh {
        for x in 0..sw {
            let s = ((y / f) * w + x / f) * 3;
            let d = (y * sw + x) * 3;
            out[d..d + 3].copy_from_slice(&rgb[s..s + 3]);
        }
    }
    write_rgb_png(path, sw as u32, sh as u32, &out)
}

/// IPF map of sample direction `dir` with grain boundaries in black.
pub fn ipf_map(path: &Path, map: &EbsdMap, seg: &Segmentation, dir: [f64; 3]) -> Result<()> {
    let (pos, sub, w, h) = raster(map);
    let mut rgb = vec![0u8; w * h * 3];
    for i in 0..map.len() {
        let c = if map.phase[i] == 0 { [0, 0, 0] } else { ipf_colour(&map.q[i], dir) };
        let (x, y) = pos[i];
        for k in 0..sub {
            let d = (y * w + x + k) * 3;
            rgb[d..d + 3].copy_from_slice(&c);
        }
    }
    map.for_each_neighbour_pair(|i, j, _| {
        if seg.grain_of[i] != seg.grain_of[j] && seg.grain_of[i] != NO_GRAIN && seg.grain_of[j] != NO_GRAIN {
            let (x, y) = pos[i];
            let d = (y * w + x) * 3;
            rgb[d..d + 3].copy_from_slice(&[0, 0, 0]);
        }
    });
    save_scaled(path, w, h, &rgb)
}

fn id_colour(id: u32) -> [u8; 3] {
    let mut z = (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5555;
    z ^= z >> 29;
    z = z.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    [80 + (z & 0x7f) as u8 + 40, 80 + ((z >> 8) & 0x7f) as u8 + 40, 80 + ((z >> 16) & 0x7f) as u8 + 40]
}

/// Grain map coloured by parent grain (twins merged); boundaries: general black,
/// Σ3 red, Σ9 blue; unassigned points white.
pub fn grain_map(path: &Path, map: &EbsdMap, seg: &Segmentation, merged: &Merged) -> Result<()> {
    let (pos, sub, w, h) = raster(map);
    let mut rgb = vec![255u8; w * h * 3];
    for i in 0..map.len() {
        let g = seg.grain_of[i];
        if g == NO_GRAIN {
            continue;
        }
        let c = id_colour(merged.parent_of[g as usize]);
        let (x, y) = pos[i];
        for k in 0..sub {
            let d = (y * w + x + k) * 3;
            rgb[d..d + 3].copy_from_slice(&c);
        }
    }
    let csl: HashMap<(u32, u32), Option<Csl>> = seg.boundaries.iter().map(|b| ((b.a, b.b), b.csl)).collect();
    map.for_each_neighbour_pair(|i, j, _| {
        let (a, b) = (seg.grain_of[i], seg.grain_of[j]);
        if a != b && a != NO_GRAIN && b != NO_GRAIN {
            let c = match csl.get(&(a.min(b), a.max(b))).copied().flatten() {
                Some(Csl::Sigma3) => [220, 0, 0],
                Some(Csl::Sigma9) => [0, 0, 230],
                None => [0, 0, 0],
            };
            let (x, y) = pos[i];
            let d = (y * w + x) * 3;
            rgb[d..d + 3].copy_from_slice(&c);
        }
    });
    save_scaled(path, w, h, &rgb)
}

/// A histogram (probabilities per bin on `edges`) as a step line, as density per unit
/// of x when `density` is set.
pub fn step_series(label: &str, edges: &[f64], p: &[f64], density: bool) -> Series {
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (k, &v) in p.iter().enumerate() {
        let wdt = edges[k + 1] - edges[k];
        let yv = if density { v / wdt } else { v };
        x.push(edges[k]);
        y.push(yv);
        x.push(edges[k + 1]);
        y.push(yv);
    }
    Series::line(label, x, y)
}
