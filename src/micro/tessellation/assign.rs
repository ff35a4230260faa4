//! Orientations for the 3-D grains: sampling from the measured orientations, then
//! swapping to match the measured misorientation distribution (DREAM.3D's "Match
//! Crystallography" idea).
//!
//! * **Sampling (ODF).** Each 3-D grain draws an orientation from the measured
//!   (twin-merged parent) grains with probability proportional to their area.
//! * **Misorientation distribution (MDF).** In 3-D, the disorientation angles of
//!   neighbouring cells weighted by their shared face area; in the map, the
//!   disorientation angles of the parent-grain boundaries weighted by their length.
//!   Length fractions in a section estimate area fractions in the volume
//!   (stereology), so the two are directly comparable. Histograms on 2.5° bins.
//! * **Swapping.** Two random grains exchange orientations; the swap is kept when the
//!   L2 distance between the 3-D and measured MDFs decreases (the change is computed
//!   from the faces of the two grains only).
//! * **ODF error.** A coarse ODF proxy: the volume-weighted histograms of the
//!   crystal directions of the sample x, y and z axes in the standard triangle (a
//!   6 × 6 grid each), compared by L2 between the 3-D grains and the map's grains.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};

use crate::micro::orientation::{crystal_direction, disorientation_angle, reduce_to_triangle};
use crate::micro::quat::Quat;
use crate::micro::stats;
use crate::error::{Error, Result};

/// Result of the assignment.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Assignment {
    #[serde(skip)]
    pub orientations: Vec<Quat>,
    pub mdf_l2_before: f64,
    pub mdf_l2_after: f64,
    pub odf_l2_before: f64,
    pub odf_l2_after: f64,
    pub swaps_tried: usize,
    pub swaps_accepted: usize,
    pub mdf_target: Vec<f64>,
    pub mdf_after: Vec<f64>,
    pub mdf_before: Vec<f64>,
}

/// Bin edges of the MDF, degrees.
pub fn mdf_edges() -> Vec<f64> {
    stats::edges(0.0, 65.0, 26)
}

fn bin_of(angle_deg: f64) -> usize {
    ((angle_deg / 2.5).floor().max(0.0) as usize).min(25)
}

/// Coarse ODF proxy (see the module docs): 3 × 36 bins, normalised per axis.
pub fn odf_proxy(qs: &[Quat], w: &[f64]) -> Vec<f64> {
    let mut h = vec![0.0; 108];
    let tot: f64 = w.iter().sum();
    for (q, &wi) in qs.iter().zip(w) {
        for (a, axis) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].iter().enumerate() {
            let d = reduce_to_triangle(crystal_direction(q, *axis));
            // (h, k, l) with h ≤ k ≤ l: coordinates k/l, h/l in [0, 1]
            let u = ((d[1] / d[2]) * 6.0).floor().clamp(0.0, 5.0) as usize;
            let v = ((d[0] / d[2]) * 6.0).floor().clamp(0.0, 5.0) as usize;
            h[a * 36 + u * 6 + v] += wi / tot.max(1e-300);
        }
    }
    h
}

/// Assign orientations to `n` grains with volumes `volumes` and face areas `faces`.
pub fn assign(
    measured: &[Quat],
    measured_area: &[f64],
    target_mdf: &[f64],
    volumes: &[f64],
    faces: &[BTreeMap<u32, f64>],
    swaps: usize,
    seed: u64,
) -> Result<Assignment> {
    let n = volumes.len();
    if measured.is_empty() || measured.len() != measured_area.len() {
        return Err(Error::invalid("orientations", "no measured orientations to sample from"));
    }
    if target_mdf.len() != 26 {
        return Err(Error::invalid("target_mdf", "expected 26 bins of 2.5°"));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x0d1e_c7ed);
    let tot: f64 = measured_area.iter().sum();
    let mut cdf = Vec::with_capacity(measured.len());
    let mut acc = 0.0;
    for a in measured_area {
        acc += a / tot;
        cdf.push(acc);
    }
    let mut ori: Vec<Quat> = (0..n)
        .map(|_| {
            let u: f64 = rng.gen();
            let k = cdf.partition_point(|c| *c < u).min(measured.len() - 1);
            measured[k]
        })
        .collect();
    let odf_ref = odf_proxy(measured, measured_area);
    let odf_before = stats::l2(&odf_proxy(&ori, volumes), &odf_ref);
    // MDF as raw area per bin
    let total_area: f64 = faces.iter().flat_map(|f| f.values()).sum::<f64>() / 2.0;
    if total_area <= 0.0 {
        return Err(Error::invalid("faces", "the tessellation has no internal faces"));
    }
    let mut raw = vec![0.0; 26];
    for (i, f) in faces.iter().enumerate() {
        for (&j, &a) in f {
            if (j as usize) > i {
                raw[bin_of(disorientation_angle(&ori[i], &ori[j as usize]).to_degrees())] += a;
            }
        }
    }
    let err = |raw: &[f64]| -> f64 { raw.iter().zip(target_mdf).map(|(r, t)| (r / total_area - t).powi(2)).sum::<f64>().sqrt() };
    let mdf_before: Vec<f64> = raw.iter().map(|r| r / total_area).collect();
    let before = err(&raw);
    let mut cur = before;
    let mut accepted = 0;
    let mut delta = vec![0.0; 26];
    for _ in 0..swaps {
        let i = rng.gen_range(0..n);
        let j = rng.gen_range(0..n);
        if i == j || ori[i] == ori[j] {
            continue;
        }
        delta.iter_mut().for_each(|d| *d = 0.0);
        let (oi, oj) = (ori[i], ori[j]);
        let new_of = |k: usize| if k == i { oj } else if k == j { oi } else { ori[k] };
        for (g, og) in [(i, oi), (j, oj)] {
            for (&k, &a) in &faces[g] {
                let k = k as usize;
                if g == j && k == i {
                    continue; // the i–j face is counted once, from i
                }
                let old = disorientation_angle(&og, &ori[k]).to_degrees();
                let new = disorientation_angle(&new_of(g), &new_of(k)).to_degrees();
                delta[bin_of(old)] -= a;
                delta[bin_of(new)] += a;
            }
        }
        let trial: Vec<f64> = raw.iter().zip(&delta).map(|(r, d)| r + d).collect();
        let e = err(&trial);
        if e < cur {
            cur = e;
            raw = trial;
            ori.swap(i, j);
            accepted += 1;
        }
    }
    let odf_after = stats::l2(&odf_proxy(&ori, volumes), &odf_ref);
    Ok(Assignment {
        mdf_after: raw.iter().map(|r| r / total_area).collect(),
        orientations: ori,
        mdf_l2_before: before,
        mdf_l2_after: cur,
        odf_l2_before: odf_before,
        odf_l2_after: odf_after,
        swaps_tried: swaps,
        swaps_accepted: accepted,
        mdf_target: target_mdf.to_vec(),
        mdf_before,
    })
}
