//! Calibration: target cubic constants → stiffness-model parameters (seed sections
//! 2.2.5.3.13–16).
//!
//! 1. **First guess** from the analytic mean-field model ([`super::analytic`]):
//!    minimise the distance d(α) = |(C12/C11, C44/C11)_MF(α) − target| over the
//!    log-normalised parameters α ∈ [0,1]³ (multi-start Nelder–Mead).
//! 2. **DEM correction**: the surrogate f(α) = f_MF(α) + δ(α), δ a Gaussian process
//!    over the DEM − MF discrepancies seen so far ([`super::surrogate`]), is minimised
//!    again, the DEM is run there, δ is refitted, until the DEM ratios are within
//!    `tol` of the target or `max_runs` is spent. Each step records the error, the
//!    surrogate's predicted uncertainty, and the cumulative wall time.
//! 3. **Magnitude**: ratios do not depend on k0, so k0 is finally scaled by
//!    C11_target/C11_DEM.
//!
//! Since three parameters map onto two ratios, solutions form curves (Figure 55). The
//! [`Criterion`] picks one: `EqualAnisotropy` (a_n = a_s, prolate a ≥ 1 preferred, as
//! the seed suggests, Figure 56), or `LeastHeterogeneity` (a_n, a_s as close to one as
//! possible, i.e. the least (ln a_n)² + (ln a_s)², the seed's smallest-MRV argument;
//! the measurement-sphere strain noise of Table 10 is reported for the result).
//!
//! When the target is out of the family's reach the optimum is the nearest reachable
//! point; its distance is reported and `reachable` is false.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::analytic::{analytic, ratios_fast, OctantQuadrature, SphereQuadrature};
use super::surrogate::{nelder_mead, Gp};
use crate::dem::anisotropy::stiffness::{AlphaBox, Family, StiffnessModel};
use crate::dem::anisotropy::Cubic;
use crate::error::{Error, Result};

/// How to choose among parameter sets that give the same ratios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// a_n = a_s (the seed's equi-anisotropy plane), a ≥ 1 preferred.
    EqualAnisotropy,
    /// a_n and a_s as close to one as possible.
    LeastHeterogeneity,
}

/// A model family with its parameter box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Space {
    /// Spheroid family.
    pub family: Family,
    /// ⟨110⟩ weight (0 for the seed's basic model).
    pub w110: f64,
    /// Ranges behind α.
    pub bx: AlphaBox,
}

impl Space {
    /// The model at α with magnitude `k0`.
    pub fn model(&self, alpha: [f64; 3], k0: f64) -> Result<StiffnessModel> {
        let a = self.bx.from_alpha(alpha);
        let m = StiffnessModel::new(self.family, a[0], a[1], a[2], k0)?;
        if self.w110 > 0.0 {
            m.with_110(self.w110)
        } else {
            Ok(m)
        }
    }
    /// The model at α without the positivity check of the ⟨110⟩ shear term
    /// (mean-field exploration only).
    pub fn model_unchecked(&self, alpha: [f64; 3], k0: f64) -> Result<StiffnessModel> {
        let a = self.bx.from_alpha(alpha);
        Ok(StiffnessModel::new(self.family, a[0], a[1], a[2], k0)?.with_110_unchecked(self.w110))
    }
    /// Name for tables, e.g. `z-gt-1+110`.
    pub fn name(&self) -> String {
        if self.w110 > 0.0 {
            format!("{}+110", self.family.name())
        } else {
            self.family.name().to_string()
        }
    }
}

/// What one expensive evaluation (a DEM run, or a stand-in) returns.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Measurement {
    /// (C12/C11, C44/C11).
    pub ratios: [f64; 2],
    /// C11 in Pa.
    pub c11_pa: f64,
    /// Standard uncertainty of the ratios (from the tensor's uncertainty metrics).
    pub ratio_sd: f64,
    /// Mean normalised measurement-sphere noise of normal and shear strain (Table 10), if measured.
    pub strain_noise: Option<[f64; 2]>,
    /// Warnings (e.g. too few stiff bonds).
    pub flags: Vec<String>,
}

/// The expensive model being calibrated.
pub trait Oracle {
    /// Evaluate the model.
    fn measure(&mut self, m: &StiffnessModel) -> Result<Measurement>;
}

/// One calibration step.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Step {
    /// 0 = the analytic first guess evaluated with the oracle, 1.. = corrected runs.
    pub run: usize,
    /// α.
    pub alpha: [f64; 3],
    /// (a_n, a_s, a_k).
    pub params: [f64; 3],
    /// Surrogate prediction (C12/C11, C44/C11) before the run.
    pub predicted: [f64; 2],
    /// Surrogate standard deviation before the run.
    pub predicted_sd: [f64; 2],
    /// Oracle result.
    pub measured: [f64; 2],
    /// Distance of the measured ratios from the target.
    pub error: f64,
    /// Cumulative wall time, s.
    pub wall_s: f64,
}

/// The outcome of a calibration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Calibration {
    /// Model family name.
    pub space: String,
    /// Selection criterion.
    pub criterion: Criterion,
    /// Target ratios.
    pub target: [f64; 2],
    /// Analytic first guess α and its distance from the target (mean-field).
    pub analytic_alpha: [f64; 3],
    /// Mean-field distance at the first guess.
    pub analytic_error: f64,
    /// The steps.
    pub steps: Vec<Step>,
    /// Index of the best step.
    pub best: usize,
    /// Final (a_n, a_s, a_k).
    pub params: [f64; 3],
    /// Final k0 (Pa/m) scaled to the target C11.
    pub k0_pa_per_m: f64,
    /// Whether the target was reached within `tol`.
    pub reachable: bool,
    /// Surrogate uncertainty at the final point.
    pub final_sd: [f64; 2],
    /// Last oracle measurement.
    pub final_measurement: Option<Measurement>,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Free variables → α under the criterion.
fn expand(space: &Space, crit: Criterion, v: &[f64], prolate: bool) -> [f64; 3] {
    match crit {
        Criterion::EqualAnisotropy => {
            // v[0] ∈ [0,1] maps to ln a over [ln 1, ln a_max] (prolate) or the full range
            let lo = if prolate { 1.0f64.max(space.bx.a_n.0) } else { space.bx.a_n.0.max(space.bx.a_s.0) };
            let hi = space.bx.a_n.1.min(space.bx.a_s.1);
            let a = (lo.ln() + v[0] * (hi.ln() - lo.ln())).exp();
            let al = space.bx.to_alpha([a, a, 1.0]);
            [al[0], al[1], v[1]]
        }
        Criterion::LeastHeterogeneity => [v[0], v[1], v[2]],
    }
}

fn heterogeneity(space: &Space, alpha: [f64; 3]) -> f64 {
    let a = space.bx.from_alpha(alpha);
    a[0].ln().powi(2) + a[1].ln().powi(2)
}

/// Minimise the distance of `f(α)` from `target` (plus a weak criterion penalty) over
/// the free variables; returns (α, f(α), distance).
pub fn solve_for(
    space: &Space,
    crit: Criterion,
    target: [f64; 2],
    f: &dyn Fn([f64; 3]) -> Option<[f64; 2]>,
) -> ([f64; 3], [f64; 2], f64) {
    let tau = 2e-3;
    let w = 1e-3;
    let mut best: Option<([f64; 3], [f64; 2], f64, f64)> = None;
    let passes: &[bool] = match crit {
        Criterion::EqualAnisotropy => &[true, false],
        Criterion::LeastHeterogeneity => &[false],
    };
    for &prolate in passes {
        let dim = if crit == Criterion::EqualAnisotropy { 2 } else { 3 };
        let obj = |v: &[f64]| {
            let al = expand(space, crit, v, prolate);
            match f(al) {
                Some(r) => (dist(r, target) / tau).powi(2) + w * heterogeneity(space, al),
                None => 1e12,
            }
        };
        let grid = [0.1, 0.5, 0.9];
        let mut starts = Vec::new();
        if dim == 2 {
            for &a in &grid {
                for &b in &grid {
                    starts.push(vec![a, b]);
                }
            }
        } else {
            for &a in &grid {
                for &b in &[0.3, 0.7] {
                    for &c in &grid {
                        starts.push(vec![a, b, c]);
                    }
                }
            }
        }
        for s in starts {
            let (v, j) = nelder_mead(&obj, &s, 0.15, 300);
            let al = expand(space, crit, &v, prolate);
            if let Some(r) = f(al) {
                let d = dist(r, target);
                if best.as_ref().map_or(true, |b| j < b.3) {
                    best = Some((al, r, d, j));
                }
            }
        }
        if let Some(b) = &best {
            if b.2 < 2e-3 {
                break; // reached on the preferred (prolate) branch
            }
        }
    }
    match best {
        Some((al, r, d, _)) => (al, r, d),
        None => ([0.5; 3], [f64::NAN; 2], f64::INFINITY),
    }
}

/// Analytic-only calibration (no oracle): the mean-field model's best α.
pub fn analytic_solution(space: &Space, crit: Criterion, target: [f64; 2], q: &OctantQuadrature) -> ([f64; 3], [f64; 2], f64) {
    let f = |al: [f64; 3]| space.model(al, 1.0).ok().map(|m| ratios_fast(&m, q));
    solve_for(space, crit, target, &f)
}

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Stop when the oracle's ratios are within this distance of the target.
    pub tol: f64,
    /// Oracle evaluations at most (including the first guess).
    pub max_runs: usize,
    /// Initial magnitude k0, Pa/m.
    pub k0_pa_per_m: f64,
}

/// Calibrate `space` to `target` (Pa) with `oracle` standing for the DEM.
pub fn calibrate(
    space: &Space,
    crit: Criterion,
    target: &Cubic,
    oracle: &mut dyn Oracle,
    q: &OctantQuadrature,
    opt: Options,
    mut progress: impl FnMut(&Step),
) -> Result<Calibration> {
    target.check_stable("calibration target")?;
    if opt.max_runs == 0 {
        return Err(Error::invalid("max_runs", "need at least one run"));
    }
    let t0 = Instant::now();
    let tr = [target.c12 / target.c11, target.c44 / target.c11];
    let mf = |al: [f64; 3]| space.model(al, 1.0).ok().map(|m| ratios_fast(&m, q));
    let (al0, _r0, d0) = solve_for(space, crit, tr, &mf);
    let mut xs: Vec<[f64; 3]> = Vec::new();
    let mut ds: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut steps: Vec<Step> = Vec::new();
    let mut measurements: Vec<Measurement> = Vec::new();
    let mut alpha = al0;
    let mut pred = mf(al0).unwrap_or([f64::NAN; 2]);
    let mut pred_sd = [f64::NAN; 2];
    let mut noise = 2e-3f64;
    let mut gps: Option<[Gp; 2]> = None;
    for run in 0..opt.max_runs {
        let m = space.model(alpha, opt.k0_pa_per_m)?;
        let meas = oracle.measure(&m)?;
        noise = noise.max(meas.ratio_sd.min(0.05));
        let base = mf(alpha).ok_or_else(|| Error::numerical("calibration", "analytic model failed at the proposed point"))?;
        xs.push(alpha);
        ds[0].push(meas.ratios[0] - base[0]);
        ds[1].push(meas.ratios[1] - base[1]);
        let err = dist(meas.ratios, tr);
        let a = space.bx.from_alpha(alpha);
        let st = Step { run, alpha, params: a, predicted: pred, predicted_sd: pred_sd, measured: meas.ratios, error: err, wall_s: t0.elapsed().as_secs_f64() };
        progress(&st);
        steps.push(st);
        measurements.push(meas);
        if err <= opt.tol || run + 1 == opt.max_runs {
            // refit for the reported uncertainty
            gps = Some([Gp::fit(&xs, &ds[0], noise, 0.01)?, Gp::fit(&xs, &ds[1], noise, 0.01)?]);
            break;
        }
        let g = [Gp::fit(&xs, &ds[0], noise, 0.01)?, Gp::fit(&xs, &ds[1], noise, 0.01)?];
        let sur = |al: [f64; 3]| mf(al).map(|r| [r[0] + g[0].predict(&al).0, r[1] + g[1].predict(&al).0]);
        let (al, r, _d) = solve_for(space, crit, tr, &sur);
        pred = r;
        pred_sd = [g[0].predict(&al).1, g[1].predict(&al).1];
        alpha = al;
        gps = Some(g);
    }
    let best = (0..steps.len()).min_by(|&a, &b| steps[a].error.total_cmp(&steps[b].error)).unwrap_or(0);
    let bm = &measurements[best];
    if !(bm.c11_pa > 0.0 && bm.c11_pa.is_finite()) {
        return Err(Error::numerical("calibration", format!("oracle returned C11 = {}", bm.c11_pa)));
    }
    let k0 = opt.k0_pa_per_m * target.c11 / bm.c11_pa;
    let final_sd = gps.map(|g| [g[0].predict(&steps[best].alpha).1, g[1].predict(&steps[best].alpha).1]).unwrap_or([f64::NAN; 2]);
    Ok(Calibration {
        space: space.name(),
        criterion: crit,
        target: tr,
        analytic_alpha: al0,
        analytic_error: d0,
        params: steps[best].params,
        k0_pa_per_m: k0,
        reachable: steps[best].error <= opt.tol,
        final_sd,
        final_measurement: Some(measurements[best].clone()),
        best,
        steps,
    })
}

/// The mean-field model as an oracle, with an optional smooth discrepancy added
/// (used to test the loop, and as the `analytic` oracle of the CLI).
pub struct AnalyticOracle<'a> {
    /// Quadrature.
    pub q: &'a SphereQuadrature,
    /// Added discrepancy as a function of (a_n, a_s, a_k).
    pub bias: Box<dyn Fn([f64; 3]) -> [f64; 2] + 'a>,
    /// Number of evaluations made.
    pub calls: usize,
}

impl Oracle for AnalyticOracle<'_> {
    fn measure(&mut self, m: &StiffnessModel) -> Result<Measurement> {
        self.calls += 1;
        let r = analytic(m, self.q)?;
        let b = (self.bias)([m.a_n, m.a_s, m.a_k]);
        Ok(Measurement {
            ratios: [r.c12_c11 + b[0], r.c44_c11 + b[1]],
            // ρ⟨A l²⟩ = 1 m: C11 in Pa equals the dimensionless C11 times k0 (Pa/m · m)
            c11_pa: crate::calibrate::cubic::analytic::model_tensor(m, self.q)[(0, 0)] * m.k0_pa_per_m,
            ratio_sd: 1e-3,
            strain_noise: None,
            flags: vec![],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::cubic::analytic::{FAST_N, OCTANT_N};

    #[test]
    fn analytic_first_guess_hits_a_reachable_target_on_both_criteria() {
        let q = OctantQuadrature::new(OCTANT_N);
        let space = Space { family: Family::ZLt1, w110: 0.0, bx: AlphaBox::seed() };
        for crit in [Criterion::EqualAnisotropy, Criterion::LeastHeterogeneity] {
            let (al, r, d) = analytic_solution(&space, crit, [0.19, 0.35], &q);
            assert!(d < 1e-3, "{crit:?}: {r:?} at {al:?}, d = {d}");
            let a = space.bx.from_alpha(al);
            if crit == Criterion::EqualAnisotropy {
                assert!((a[0] - a[1]).abs() < 1e-9 * a[0] && a[0] >= 1.0 - 1e-9, "{a:?}");
            }
        }
    }

    #[test]
    fn surrogate_loop_corrects_a_biased_oracle_in_few_runs() {
        // The "DEM" is the mean-field model plus a smooth bias of the size the seed
        // reports (Appendix C: C12 higher, C44 lower in the DEM).
        let q = OctantQuadrature::new(OCTANT_N);
        let qs = SphereQuadrature::new(FAST_N);
        let space = Space { family: Family::ZGt1, w110: 0.0, bx: AlphaBox::seed() };
        let mut oracle = AnalyticOracle { q: &qs, bias: Box::new(|a: [f64; 3]| [0.04 + 0.03 * a[2], -0.03 - 0.02 * a[2]]), calls: 0 };
        let target = Cubic { c11: 100e9, c12: 28e9, c44: 38e9 };
        let opt = Options { tol: 2e-3, max_runs: 6, k0_pa_per_m: 1e13 };
        let cal = calibrate(&space, Criterion::LeastHeterogeneity, &target, &mut oracle, &q, opt, |_| {}).unwrap();
        assert!(cal.reachable, "{:?}", cal.steps.iter().map(|s| s.error).collect::<Vec<_>>());
        assert!(cal.steps.len() <= 4, "needed {} runs", cal.steps.len());
        // the first (uncorrected) run is off by roughly the bias
        assert!(cal.steps[0].error > 0.02);
        // the magnitude is scaled to C11
        let m = space.model(space.bx.to_alpha(cal.params), cal.k0_pa_per_m).unwrap();
        let c11 = oracle.measure(&m).unwrap().c11_pa;
        assert!((c11 / 100e9 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn nimonic_target_is_out_of_reach_and_the_nearest_point_is_reported() {
        // Ni-20Cr at 873 K: C12/C11 ≈ 0.64, C44/C11 ≈ 0.47 (Z ≈ 2.6) — far outside.
        let q = OctantQuadrature::new(OCTANT_N);
        let space = Space { family: Family::ZGt1, w110: 0.0, bx: AlphaBox::seed() };
        let (_al, r, d) = analytic_solution(&space, Criterion::LeastHeterogeneity, [0.64, 0.47], &q);
        assert!(d > 0.1, "{r:?}");
        // C12 ≤ C44 in the mean field: the nearest point lies on or left of the Cauchy line
        assert!(r[0] <= r[1] + 1e-3, "{r:?}");
        // with positive bond stiffness the ⟨110⟩ extension does not reach it either
        let ext = Space { w110: 0.5, ..space };
        let (_, r2, d2) = analytic_solution(&ext, Criterion::LeastHeterogeneity, [0.64, 0.47], &q);
        assert!(d2 > 0.1 && r2[0] <= r2[1] + 1e-3, "{r2:?}");
    }
}
