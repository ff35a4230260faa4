//! Grain segmentation of an EBSD map and merging of twin-related grains.
//!
//! 1. **Point filter.** A point takes part when it is indexed (phase ≠ 0), belongs to
//!    the selected phase (all phases when none is selected), and passes the quality
//!    limits that apply to the file's columns (`CI ≥ min_ci` for .ang, `MAD ≤ max_mad`
//!    for Oxford files).
//!    Optionally, unindexed gaps are filled first (`fill_passes`, see [`SegmentParams`]).
//! 2. **Segmentation.** Neighbouring points of the same phase belong to the same grain
//!    when their disorientation is below the threshold (default 15°); grains are the
//!    connected components (union–find over neighbour pairs, as MTEX's
//!    `calcGrains` with a pixel-pair criterion).
//! 3. **Minimum size.** Grains with fewer than `min_grain_px` points are removed: their
//!    points count as unassigned and their boundaries are not grain boundaries.
//! 4. **Grain properties.** Area `A = n · step_x · step_y`, equivalent-circle diameter
//!    `d = 2√(A/π)`, mean orientation ([`super::orientation::mean_orientation`]),
//!    second moments of the point positions (each point a uniform cell, adding
//!    `step²/12`), border flag (a point on the map's outer edge).
//! 5. **Boundaries.** Each pair of adjacent grains, with the total length of shared
//!    pixel edges, the disorientation of the mean orientations, and its CSL type
//!    (Brandon criterion, [`super::csl`]).
//! 6. **Twins.** [`merge_twins`] joins grains across Σ3 and Σ9 boundaries into parent
//!    grains (union–find over grains), the parent taking the orientation of its
//!    largest member; the boundaries between parents are those left.

use std::collections::HashMap;

use rayon::prelude::*;

use super::csl::{classify, Csl};
use super::ebsd::{EbsdMap, Symmetry};
use super::orientation::{disorientation, disorientation_angle, mean_orientation};
use super::quat::Quat;
use crate::error::{Error, Result};

/// Unassigned point.
pub const NO_GRAIN: u32 = u32::MAX;

/// Segmentation settings.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SegmentParams {
    /// Disorientation threshold between neighbouring points, degrees.
    pub threshold_deg: f64,
    /// Smallest grain kept, points.
    pub min_grain_px: usize,
    /// Phase to analyse (id); `None` = all phases.
    pub phase: Option<u32>,
    /// Minimum confidence index (applies when the map has a `CI` column).
    pub min_ci: Option<f64>,
    /// Maximum mean angular deviation, ° (applies when the map has a `MAD` column).
    pub max_mad: Option<f64>,
    /// Passes of gap filling: each pass gives every unindexed (or low-quality) point
    /// next to an accepted one the orientation and phase of that neighbour (the first
    /// in scan order), so that grains meet across the unindexed bands EBSD leaves at
    /// boundaries (MTEX `fill`, DREAM.3D "fill bad data"). 0 = no filling.
    pub fill_passes: usize,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self { threshold_deg: 15.0, min_grain_px: 5, phase: None, min_ci: None, max_mad: None, fill_passes: 0 }
    }
}

/// A grain (or a parent grain after twin merging).
#[derive(Debug, Clone)]
pub struct Grain {
    /// Index in the grain list.
    pub id: u32,
    /// Phase id.
    pub phase: u32,
    /// Number of points.
    pub pixels: usize,
    /// Area, µm².
    pub area_um2: f64,
    /// Sums Σx, Σy, Σx², Σy², Σxy of point positions (µm, µm²).
    pub sums: [f64; 5],
    /// Mean orientation.
    pub orientation: Quat,
    /// Touches the map's outer edge.
    pub border: bool,
    /// Member grains (for a parent grain: the twin-related grains it was built from).
    pub members: Vec<u32>,
}

impl Grain {
    /// Equivalent-circle diameter, µm.
    pub fn ecd_um(&self) -> f64 {
        2.0 * (self.area_um2 / std::f64::consts::PI).sqrt()
    }
    /// Centroid (µm).
    pub fn centroid(&self) -> [f64; 2] {
        let n = self.pixels as f64;
        [self.sums[0] / n, self.sums[1] / n]
    }
}

/// A boundary between two grains.
#[derive(Debug, Clone)]
pub struct Boundary {
    /// Grain ids, `a < b`.
    pub a: u32,
    pub b: u32,
    /// Total length, µm.
    pub length_um: f64,
    /// Disorientation angle of the mean orientations, degrees.
    pub angle_deg: f64,
    /// Disorientation axis in the standard triangle (crystal frame).
    pub axis: [f64; 3],
    /// CSL type by the Brandon criterion.
    pub csl: Option<Csl>,
}

/// The result of [`segment`].
#[derive(Debug, Clone)]
pub struct Segmentation {
    /// Grain of every map point ([`NO_GRAIN`] where none).
    pub grain_of: Vec<u32>,
    /// Grains.
    pub grains: Vec<Grain>,
    /// Boundaries between adjacent grains.
    pub boundaries: Vec<Boundary>,
    /// Points that passed the filter.
    pub valid_points: usize,
    /// Point area, µm².
    pub pixel_area_um2: f64,
    /// Step sizes (µm), for the ellipse's cell correction.
    pub step_um: [f64; 2],
}

fn find(p: &mut [u32], mut i: u32) -> u32 {
    while p[i as usize] != i {
        let g = p[p[i as usize] as usize];
        p[i as usize] = g;
        i = g;
    }
    i
}

fn union(p: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(p, a), find(p, b));
    if ra != rb {
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        p[hi as usize] = lo;
    }
}

/// Segment `map` into grains.
pub fn segment(map: &EbsdMap, prm: &SegmentParams) -> Result<Segmentation> {
    let file = &map.source;
    if !(prm.threshold_deg > 0.0 && prm.threshold_deg < 62.8) {
        return Err(Error::invalid("threshold_deg", format!("{} is out of range; expected 0 < threshold < 62.8°", prm.threshold_deg)));
    }
    if let Some(p) = prm.phase {
        if !map.phases.iter().any(|ph| ph.id == p) {
            let names: Vec<String> = map.phases.iter().map(|p| format!("{} ({})", p.id, p.name)).collect();
            return Err(Error::input(file, None, Some("phase"), format!("unknown phase id {p}; the map has {}", names.join(", "))));
        }
    }
    for ph in &map.phases {
        let used = prm.phase.map_or(true, |p| p == ph.id);
        if used && ph.symmetry != Symmetry::Cubic && map.phase.iter().any(|&p| p == ph.id) {
            let cubic: Vec<String> = map.phases.iter().filter(|p| p.symmetry == Symmetry::Cubic).map(|p| format!("`{}`", p.name)).collect();
            let choose = if cubic.is_empty() { "the map has no m-3m phase".to_owned() } else { format!("select one of the m-3m phases: {}", cubic.join(", ")) };
            let why = if ph.symmetry.laue() == "m-3" {
                " (m-3 is cubic, but its 12 proper rotations do not identify orientations 90° apart about ⟨100⟩, which an m-3m analysis merges)"
            } else {
                ""
            };
            return Err(Error::input(
                file,
                None,
                Some("phase"),
                format!(
                    "phase {} `{}` has {}; the grain, misorientation, twin and Taylor analysis handles only the cubic Laue class m-3m (point groups 432, -43m, m-3m){why}; {choose}",
                    ph.id,
                    ph.name,
                    ph.symmetry.describe()
                ),
            ));
        }
    }
    let n = map.len();
    let ci = prm.min_ci.and_then(|_| map.fields.get("CI"));
    let mad = prm.max_mad.and_then(|_| map.fields.get("MAD"));
    let mut valid: Vec<bool> = (0..n)
        .map(|i| {
            let p = map.phase[i];
            p != 0
                && prm.phase.map_or(true, |s| s == p)
                && ci.map_or(true, |c| c[i] as f64 >= prm.min_ci.unwrap_or(f64::NEG_INFINITY))
                && mad.map_or(true, |m| m[i] as f64 <= prm.max_mad.unwrap_or(f64::INFINITY))
        })
        .collect();
    if !valid.iter().any(|&v| v) {
        return Err(Error::input(file, None, None, "no indexed points pass the phase and quality filters (nothing to segment)"));
    }
    // gap filling (points of a phase that is not selected stay out)
    let mut qw = map.q.clone();
    let mut phw = map.phase.clone();
    let fillable: Vec<bool> = (0..n).map(|i| !valid[i] && (map.phase[i] == 0 || prm.phase.map_or(true, |s| s == map.phase[i]))).collect();
    for _ in 0..prm.fill_passes {
        let mut src = vec![usize::MAX; n];
        map.for_each_neighbour_pair(|i, j, _| {
            if valid[i] && !valid[j] && fillable[j] && src[j] == usize::MAX {
                src[j] = i;
            } else if valid[j] && !valid[i] && fillable[i] && src[i] == usize::MAX {
                src[i] = j;
            }
        });
        let mut any = false;
        for i in 0..n {
            if src[i] != usize::MAX {
                qw[i] = qw[src[i]];
                phw[i] = phw[src[i]];
                valid[i] = true;
                any = true;
            }
        }
        if !any {
            break;
        }
    }
    let valid_points = valid.iter().filter(|&&v| v).count();
    let cos_thr = (0.5 * prm.threshold_deg.to_radians()).cos();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    map.for_each_neighbour_pair(|i, j, _| {
        if valid[i] && valid[j] && phw[i] == phw[j] {
            let dq = qw[j].mul(&qw[i].conj());
            if super::orientation::cubic_max_w(&dq) > cos_thr {
                union(&mut parent, i as u32, j as u32);
            }
        }
    });
    // component sizes
    let mut size: HashMap<u32, usize> = HashMap::new();
    let mut root = vec![NO_GRAIN; n];
    for i in 0..n {
        if valid[i] {
            let r = find(&mut parent, i as u32);
            root[i] = r;
            *size.entry(r).or_default() += 1;
        }
    }
    // ids in order of first point (deterministic)
    let mut id_of: HashMap<u32, u32> = HashMap::new();
    let mut grain_of = vec![NO_GRAIN; n];
    let mut count = 0u32;
    for i in 0..n {
        let r = root[i];
        if r == NO_GRAIN || size[&r] < prm.min_grain_px.max(1) {
            continue;
        }
        let id = *id_of.entry(r).or_insert_with(|| {
            count += 1;
            count - 1
        });
        grain_of[i] = id;
    }
    let ng = count as usize;
    if ng == 0 {
        return Err(Error::input(
            file,
            None,
            None,
            format!("no grain has at least {} points (min_grain_px); nothing left to analyse", prm.min_grain_px),
        ));
    }
    // points per grain (counting sort)
    let mut start = vec![0usize; ng + 1];
    for &g in &grain_of {
        if g != NO_GRAIN {
            start[g as usize + 1] += 1;
        }
    }
    for k in 0..ng {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut members = vec![0usize; start[ng]];
    for (i, &g) in grain_of.iter().enumerate() {
        if g != NO_GRAIN {
            members[fill[g as usize]] = i;
            fill[g as usize] += 1;
        }
    }
    let area = map.pixel_area_um2();
    let grains: Vec<Grain> = (0..ng)
        .into_par_iter()
        .map(|g| {
            let pts = &members[start[g]..start[g + 1]];
            let qs: Vec<Quat> = pts.iter().map(|&i| qw[i]).collect();
            let mut s = [0.0; 5];
            let mut border = false;
            for &i in pts {
                let (x, y) = (map.x_um[i], map.y_um[i]);
                s[0] += x;
                s[1] += y;
                s[2] += x * x;
                s[3] += y * y;
                s[4] += x * y;
                border |= map.on_edge(i);
            }
            Grain {
                id: g as u32,
                phase: phw[pts[0]],
                pixels: pts.len(),
                area_um2: pts.len() as f64 * area,
                sums: s,
                orientation: mean_orientation(&qs, None).unwrap_or(qs[0]),
                border,
                members: vec![g as u32],
            }
        })
        .collect();
    let mut lengths: HashMap<(u32, u32), f64> = HashMap::new();
    map.for_each_neighbour_pair(|i, j, len| {
        let (a, b) = (grain_of[i], grain_of[j]);
        if a != NO_GRAIN && b != NO_GRAIN && a != b {
            *lengths.entry((a.min(b), a.max(b))).or_default() += len;
        }
    });
    let boundaries = boundaries_from(&lengths, &grains);
    Ok(Segmentation { grain_of, grains, boundaries, valid_points, pixel_area_um2: area, step_um: [map.step_x_um, map.step_y_um] })
}

fn boundaries_from(lengths: &HashMap<(u32, u32), f64>, grains: &[Grain]) -> Vec<Boundary> {
    let mut keys: Vec<(u32, u32)> = lengths.keys().copied().collect();
    keys.sort_unstable();
    keys.par_iter()
        .map(|&(a, b)| {
            let (qa, qb) = (&grains[a as usize].orientation, &grains[b as usize].orientation);
            let (ang, axis) = disorientation(qa, qb);
            let same_phase = grains[a as usize].phase == grains[b as usize].phase;
            Boundary {
                a,
                b,
                length_um: lengths[&(a, b)],
                angle_deg: ang.to_degrees(),
                axis,
                csl: if same_phase { classify(qa, qb) } else { None },
            }
        })
        .collect()
}

/// Twin-merged grains.
#[derive(Debug, Clone)]
pub struct Merged {
    /// Parent of every grain of the segmentation.
    pub parent_of: Vec<u32>,
    /// Parent grains.
    pub parents: Vec<Grain>,
    /// Boundaries between parent grains (twin boundaries removed).
    pub boundaries: Vec<Boundary>,
}

/// Join grains across Σ3 and Σ9 boundaries into parent grains.
pub fn merge_twins(seg: &Segmentation) -> Merged {
    let ng = seg.grains.len();
    let mut p: Vec<u32> = (0..ng as u32).collect();
    for b in &seg.boundaries {
        if b.csl.is_some() {
            union(&mut p, b.a, b.b);
        }
    }
    let mut pid: HashMap<u32, u32> = HashMap::new();
    let mut parent_of = vec![0u32; ng];
    let mut parents: Vec<Grain> = Vec::new();
    for g in 0..ng {
        let r = find(&mut p, g as u32);
        let next = pid.len() as u32;
        let id = *pid.entry(r).or_insert(next);
        parent_of[g] = id;
        let gr = &seg.grains[g];
        if id as usize == parents.len() {
            parents.push(Grain { id, members: vec![g as u32], ..gr.clone() });
        } else {
            let pg = &mut parents[id as usize];
            let largest = pg.members.iter().map(|&m| seg.grains[m as usize].pixels).max().unwrap_or(0);
            if gr.pixels > largest {
                pg.orientation = gr.orientation;
            }
            pg.pixels += gr.pixels;
            pg.area_um2 += gr.area_um2;
            for k in 0..5 {
                pg.sums[k] += gr.sums[k];
            }
            pg.border |= gr.border;
            pg.members.push(g as u32);
        }
    }
    let mut lengths: HashMap<(u32, u32), f64> = HashMap::new();
    for b in &seg.boundaries {
        let (a, c) = (parent_of[b.a as usize], parent_of[b.b as usize]);
        if a != c {
            *lengths.entry((a.min(c), a.max(c))).or_default() += b.length_um;
        }
    }
    let boundaries = boundaries_from(&lengths, &parents);
    Merged { parent_of, parents, boundaries }
}

/// Disorientation angle (°) between two grains' mean orientations.
pub fn grain_disorientation_deg(a: &Grain, b: &Grain) -> f64 {
    disorientation_angle(&a.orientation, &b.orientation).to_degrees()
}
