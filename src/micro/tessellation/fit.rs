//! Fitting a Laguerre tessellation so that its planar sections reproduce a measured
//! 2-D grain-size distribution.
//!
//! EBSD sees sections: the target is the distribution of section equivalent-circle
//! diameters `d` (a sample, or a log-normal LN(μ₂, σ₂)). The 3-D cells are given target
//! equivalent-sphere diameters `D_i = exp(μ₃ + σ₃ z_i)` (`z_i` fixed standard-normal
//! quantiles in random order), i.e. target volumes `V_i ∝ D_i³` filling the box.
//! The start is a random sequential packing of spheres of the target volumes with
//! weights `r²` (see `sphere_start`). Each iteration (Neper's idea of optimising seeds and weights, here by a fixed-point
//! scheme rather than a general optimiser):
//!
//! 1. voxelise, measure cell volumes `V_i` and centroids `c_i`;
//! 2. weights `w_i ← w_i + η (V_target,i^{2/3} − V_i^{2/3})` (η = 0.3: a cell's volume
//!    grows about linearly with its weight, `ΔV ≈ π R Δw`; each change is limited to
//!    a fifth of the squared mean seed spacing, and an empty cell gets that increase),
//!    seeds move half-way to
//!    their centroids (damped Lloyd step: more regular, foam-like cells);
//! 3. cut the voxel image by planes normal to x, y and z (spacing ≈ half a mean
//!    grain), take section diameters `d = 2√(A/π)`; because the geometry is
//!    scale-free, the absolute scale is fixed by `s = exp(⟨ln d_target⟩ − ⟨ln d⟩)`;
//! 4. every 4th iteration the spread is corrected, `σ₃ ← σ₃ (σ₂/σ_sections)^0.8`
//!    (a stereological correction found by iteration instead of by formula).
//!
//! The fit quality is the two-sample Kolmogorov–Smirnov distance and the L2 distance
//! of the section-diameter histograms (20 equal bins from 0 to the larger of the
//! largest target diameter and 2.5 × the target median) between the scaled sections
//! and the target; every iteration is recorded in [`Fitted::history`] with its wall
//! time, and the best iterate without empty cells is kept. Broad, small targets
//! (a few dozen parent grains with σ ≳ 1) converge slowly: the report warns when
//! KS > 0.1. The final tessellation is the best iterate scaled by `s`
//! (seeds × s, weights × s², box × s).

use std::time::Instant;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

use super::laguerre::Laguerre;
use super::voxels::Voxels;
use crate::error::{Error, Result};
use crate::micro::stats::{self, LogNormal};

/// The measured 2-D section distribution to reproduce.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Target {
    /// Measured section diameters, µm.
    Sample(Vec<f64>),
    /// A log-normal of section diameters (ln µm).
    LogNormal(LogNormal),
}

impl Target {
    /// The target as a sample (a log-normal is represented by 2000 quantiles).
    pub fn sample(&self) -> Result<Vec<f64>> {
        match self {
            Target::Sample(v) => {
                if v.len() < 2 || v.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
                    return Err(Error::invalid("target", "needs at least 2 positive, finite diameters"));
                }
                Ok(v.clone())
            }
            Target::LogNormal(ln) => {
                if !(ln.mu.is_finite() && ln.sigma.is_finite() && ln.sigma > 0.0 && ln.sigma < 3.0) {
                    return Err(Error::invalid("ecd_lognormal", format!("expected finite μ and 0 < σ < 3, got {ln:?}")));
                }
                Ok((0..2000).map(|i| (ln.mu + ln.sigma * normal_quantile((i as f64 + 0.5) / 2000.0)).exp()).collect())
            }
        }
    }
}

/// Standard-normal quantile (Acklam's rational approximation, |rel. error| < 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    let a = [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.383577518672690e2, -3.066479806614716e1, 2.506628277459239];
    let b = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    let c = [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    let d = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let pl = 0.02425;
    if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q / (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0)
    } else {
        -normal_quantile(1.0 - p)
    }
}

/// Fit settings.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FitParams {
    /// Number of grains.
    pub grains: usize,
    /// Periodic box?
    pub periodic: bool,
    /// Voxels per mean grain (resolution of the fit).
    pub voxels_per_grain: usize,
    /// Iterations.
    pub iterations: usize,
    /// Smallest section counted, voxel faces.
    pub min_section_px: usize,
    /// Random seed.
    pub seed: u64,
}

impl Default for FitParams {
    fn default() -> Self {
        Self { grains: 200, periodic: true, voxels_per_grain: 400, iterations: 24, min_section_px: 5, seed: 1 }
    }
}

/// One row of the convergence history.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FitStep {
    pub iteration: usize,
    pub wall_s: f64,
    pub ks_distance: f64,
    pub l2_distance: f64,
    /// Mean |V − V_target|/V_target.
    pub volume_error: f64,
    pub sigma3: f64,
}

/// A fitted tessellation.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub tess: Laguerre,
    pub voxels: Voxels,
    /// Cell volumes, µm³.
    pub volumes_um3: Vec<f64>,
    /// Section diameters of the final tessellation, µm.
    pub section_ecd_um: Vec<f64>,
    /// Target section diameters, µm.
    pub target_ecd_um: Vec<f64>,
    pub ks_distance: f64,
    pub l2_distance: f64,
    pub history: Vec<FitStep>,
    pub wall_s: f64,
    /// Histogram edges used for L2, µm.
    pub edges_um: Vec<f64>,
}

struct State {
    seeds: Vec<[f64; 3]>,
    weights: Vec<f64>,
}

/// Initial seeds and weights: random sequential addition of non-overlapping spheres
/// of the target volumes (largest first, packing fraction 0.3) in the unit box, with
/// the weights `w_i = r_i²`. The power diagram of such a packing has cells whose
/// volumes follow the sphere volumes (the Laguerre tessellation of a sphere packing),
/// so even broad size distributions start close to their targets.
fn sphere_start(vt: &[f64], periodic: bool, rng: &mut rand_chacha::ChaCha8Rng) -> State {
    let n = vt.len();
    let phi = 0.3;
    let r: Vec<f64> = vt.iter().map(|v| (3.0 * phi * v / (4.0 * std::f64::consts::PI)).cbrt()).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| r[b].total_cmp(&r[a]).then(a.cmp(&b)));
    let mut seeds = vec![[0.0; 3]; n];
    let mut placed: Vec<usize> = Vec::with_capacity(n);
    let d2 = |a: &[f64; 3], b: &[f64; 3]| -> f64 {
        (0..3)
            .map(|k| {
                let mut d = a[k] - b[k];
                if periodic {
                    d -= d.round();
                }
                d * d
            })
            .sum()
    };
    for &i in &order {
        let mut best = ([0.5; 3], f64::INFINITY);
        for _ in 0..400 {
            let c = [rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>()];
            // largest overlap with the spheres already placed
            let ov = placed.iter().map(|&j| r[i] + r[j] - d2(&c, &seeds[j]).sqrt()).fold(0.0f64, f64::max);
            if ov < best.1 {
                best = (c, ov);
                if ov <= 0.0 {
                    break;
                }
            }
        }
        seeds[i] = best.0;
        placed.push(i);
    }
    let wmax = r.iter().fold(0.0f64, |m, v| m.max(v * v));
    State { seeds, weights: r.iter().map(|v| v * v - wmax).collect() }
}

/// Fit a tessellation of `p.grains` cells to `target`.
pub fn fit(p: &FitParams, target: &Target, mut progress: impl FnMut(usize)) -> Result<Fitted> {
    let t0 = Instant::now();
    if p.grains < 2 || p.grains > 200_000 {
        return Err(Error::invalid("grains", format!("{} is out of range; expected 2 ≤ grains ≤ 200000", p.grains)));
    }
    if p.iterations == 0 || p.voxels_per_grain < 27 {
        return Err(Error::invalid("iterations/voxels_per_grain", "need ≥ 1 iteration and ≥ 27 voxels per grain"));
    }
    let tgt = target.sample()?;
    let tln = LogNormal::fit(&tgt).map_err(|e| Error::invalid("target", e.to_string()))?;
    let med = stats::median(&tgt);
    let edges = stats::edges(0.0, tgt.iter().copied().fold(0.0, f64::max).max(2.5 * med), 20);
    let h_t = stats::histogram(&tgt, None, &edges);
    let n = p.grains;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(p.seed ^ 0x7e55_e11a);
    let mut z: Vec<f64> = (0..n).map(|i| normal_quantile((i as f64 + 0.5) / n as f64)).collect();
    z.shuffle(&mut rng);
    // sections of equal cells already spread (σ ≈ 0.45 in ln d for foam-like
    // cells): start from the difference in quadrature
    let mut sigma3 = (tln.sigma * tln.sigma - 0.2).max(0.01).sqrt();
    let n_long = ((n * p.voxels_per_grain) as f64).cbrt().round() as usize;
    // smallest target: 20 voxels (the resolution limit of the fit)
    let v_min = 20.0 / (n_long as f64).powi(3);
    let target_vols = |sigma3: f64| -> Vec<f64> {
        let d3: Vec<f64> = z.iter().map(|zi| (3.0 * sigma3 * zi).exp()).collect();
        let s: f64 = d3.iter().sum();
        let v: Vec<f64> = d3.iter().map(|v| (v / s).max(v_min)).collect();
        let s2: f64 = v.iter().sum();
        v.iter().map(|x| x / s2).collect()
    };
    let mut vt = target_vols(sigma3);
    let bx = [1.0; 3];
    let mut st = sphere_start(&vt, p.periodic, &mut rng);
    let every = ((n_long as f64 / (n as f64).cbrt()) * 0.5).round().max(1.0) as usize;
    let mut history = Vec::new();
    // largest weight change per iteration: a fifth of the squared mean seed spacing
    let dw_max = 0.2 * (1.0 / n as f64).powf(2.0 / 3.0);
    let mut best: Option<(f64, f64, Laguerre, Voxels, Vec<f64>, Vec<f64>, f64)> = None;
    for it in 0..p.iterations {
        progress(it);
        let tess = Laguerre::new(bx, p.periodic, st.seeds.clone(), st.weights.clone())?;
        let vox = Voxels::new(&tess, n_long);
        let (vols, cents) = vox.volumes_centroids(&tess);
        let areas = vox.section_areas(every, p.min_section_px);
        let ecd: Vec<f64> = areas.iter().map(|a| 2.0 * (a / std::f64::consts::PI).sqrt()).collect();
        if ecd.len() < 2 {
            return Err(Error::numerical("tessellation fit", "fewer than 2 sections are resolved; raise voxels_per_grain"));
        }
        let lns: Vec<f64> = ecd.iter().map(|d| d.ln()).collect();
        let m_s = stats::mean(&lns);
        let sd_s = (lns.iter().map(|v| (v - m_s).powi(2)).sum::<f64>() / lns.len() as f64).sqrt();
        let scale = (tln.mu - m_s).exp();
        let scaled: Vec<f64> = ecd.iter().map(|d| d * scale).collect();
        let ks = stats::ks_two_sample(&scaled, &tgt);
        let l2 = stats::l2(&stats::histogram(&scaled, None, &edges), &h_t);
        let verr = vols.iter().zip(&vt).map(|(v, t)| (v - t).abs() / t).sum::<f64>() / n as f64;
        history.push(FitStep { iteration: it, wall_s: t0.elapsed().as_secs_f64(), ks_distance: ks, l2_distance: l2, volume_error: verr, sigma3 });
        let has_empty = vols.iter().any(|v| *v == 0.0);
        if !has_empty && best.as_ref().map_or(true, |b| ks < b.0) {
            best = Some((ks, l2, tess.clone(), vox.clone(), vols.clone(), scaled.clone(), scale));
        }
        if it + 1 == p.iterations {
            break;
        }
        if it % 4 == 3 && sd_s > 0.0 {
            sigma3 = (sigma3 * (tln.sigma / sd_s).powf(0.8)).clamp(0.02, 1.5);
            vt = target_vols(sigma3);
        }
        for i in 0..n {
            let dw = if vols[i] == 0.0 { dw_max } else { (0.3 * (vt[i].powf(2.0 / 3.0) - vols[i].powf(2.0 / 3.0))).clamp(-dw_max, dw_max) };
            st.weights[i] += dw;
            for k in 0..3 {
                let mut d = cents[i][k] - st.seeds[i][k];
                if p.periodic {
                    d -= (d).round();
                }
                let mut v = st.seeds[i][k] + 0.5 * d;
                v = if p.periodic { v.rem_euclid(1.0) } else { v.clamp(0.0, 1.0) };
                st.seeds[i][k] = v;
            }
        }
        let wmax = st.weights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        for w in &mut st.weights {
            *w -= wmax;
        }
    }
    let (ks, l2, tess, mut vox, vols, scaled, s) = best.ok_or_else(|| {
        Error::numerical(
            "tessellation fit",
            format!("every iterate left some cells without a voxel (the target is too broad for {} voxels per grain); raise voxels_per_grain or iterations", p.voxels_per_grain),
        )
    })?;
    let box_um = [s; 3];
    let seeds: Vec<[f64; 3]> = tess.seeds.iter().map(|p| p.map(|v| (v * s).min(s))).collect();
    let weights: Vec<f64> = tess.weights.iter().map(|w| w * s * s).collect();
    let tess = Laguerre::new(box_um, p.periodic, seeds, weights)?;
    vox.h = vox.h.map(|h| h * s);
    Ok(Fitted {
        volumes_um3: vols.iter().map(|v| v * s * s * s).collect(),
        tess,
        voxels: vox,
        section_ecd_um: scaled,
        target_ecd_um: tgt,
        ks_distance: ks,
        l2_distance: l2,
        history,
        wall_s: t0.elapsed().as_secs_f64(),
        edges_um: edges,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_known_values() {
        assert!(normal_quantile(0.5).abs() < 1e-12);
        assert!((normal_quantile(0.975) - 1.959963985).abs() < 1e-8);
        assert!((normal_quantile(0.01) + 2.326347874).abs() < 1e-8);
    }
}
