//! Calibration with the volumetric many-body term: the bond model plus the term
//! ([`crate::dem::volumetric`]) to a cubic crystal's C11, C12, C44, and an isotropic
//! network to a Poisson's ratio.
//!
//! # Why a two-constant term reaches any stable cubic crystal
//!
//! The term adds an isotropic tensor (λ′, μ′) ([`super::analytic::volumetric_cubic`]):
//! it moves C′ = (C11 − C12)/2 and C44 by the same μ′ and the bulk modulus K by K′.
//! The Zener ratio of the sum, (C44 + μ′)/(C′ + μ′), reaches the target's with
//! μ′ = (C44 − Z·C′)/(Z − 1) from a bond model whose Zener ratio lies on the same side
//! of one as the target's (the bond model supplies the anisotropy C44 − C′, the term
//! cannot; near Z = 1 the division is ill-conditioned, see [`choose`]), and K′ then
//! sets C12/C11. The inverse is linear ([`super::analytic::volumetric_for_ratios`]).
//!
//! # The bond model
//!
//! The term must not carry the anisotropy: it moves both shear moduli alike. Taking
//! it from the spheroid families fails in the DEM: their Zener ratio stays below
//! about 1.6 in the seed's box, so Nimonic 75 (Z = 2.65) needs a ≈ −0.8·k0, more than
//! the normal stiffness of the soft bond directions (≈ 0.15·k0), and a few percent of
//! the elements lose local stability ([`crate::dem::volumetric::Volumetric::check`]).
//! The imposed approach (Eq. 22–25) reaches Zener ratios above 2.3 with positive
//! definite bonds, so the calibration uses it: over its constants C* (C11* = 1) we
//! pick the one needing the smallest |a| among those whose every bond matrix keeps a
//! smallest eigenvalue of at least [`EIG_MARGIN`]·k̄ (k̄ the mean normal stiffness,
//! the term's reference). The term then mostly supplies bulk stiffness (b > 0, which
//! stabilises) and a small deviatoric correction.
//!
//! # The DEM correction
//!
//! A disordered packing relaxes non-affinely, so the DEM's ratios differ from the mean
//! field's. Output space mapping: with d_k = m(x_k) − g(x_k) the measured minus the
//! mean-field ratios at the k-th constants x_k = (a, b), the next constants solve
//! g(x) = target − d_k with the closed-form inverse (or, when that would need
//! |a| > [`REFINE_ABOVE`], with a bond model chosen anew for the aimed ratios). Once the
//! ratios are within the tolerance, C* is scaled by C11_target/C11_measured (every
//! stiffness scales with it, the ratios do not) and a final six-path run confirms all
//! three constants with their block standard errors.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::analytic::{deviatoric_for_poisson, isotropic_with_term, mean_field, volumetric_cubic, volumetric_for_ratios, SphereQuadrature};
use super::dem_run::{measure, BondModel, DemResult, RunConfig};
use super::tensor::Path;
use crate::dem::anisotropy::imposed;
use crate::dem::anisotropy::stiffness::StiffnessModel;
use crate::dem::anisotropy::Cubic;
use crate::dem::assembly::Assembly;
use crate::error::{Error, Result};

/// Smallest eigenvalue of any bond matrix of a chosen imposed model, as a fraction
/// of the mean normal stiffness k̄.
pub const EIG_MARGIN: f64 = 0.02;

/// The grid's best |a| above which [`choose`] refines C* continuously.
pub const REFINE_ABOVE: f64 = 0.3;

/// An imposed bond model with the term that reaches a target in the mean field.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Choice {
    /// The imposed constants C* (C11* = 1; Eq. 23–25).
    pub cstar: [f64; 3],
    /// The term's (a, b).
    pub term: [f64; 2],
    /// Mean-field constants of the bond model alone, units of k̄·ρ⟨A l²⟩.
    pub bond: [f64; 3],
    /// Mean-field ratios of the bond model alone.
    pub bond_ratios: [f64; 2],
    /// Smallest eigenvalue of any bond matrix over k̄.
    pub eig_margin: f64,
}

impl Choice {
    /// The bond model's mean-field constants.
    pub fn bond_cubic(&self) -> Cubic {
        Cubic { c11: self.bond[0], c12: self.bond[1], c44: self.bond[2] }
    }
    /// C* scaled to C11* = `c11` (Pa).
    pub fn cstar_scaled(&self, c11: f64) -> Cubic {
        Cubic { c11, c12: self.cstar[1] * c11, c44: self.cstar[2] * c11 }
    }
}

/// The imposed bond model's mean-field constants in units of k̄·ρ⟨A l²⟩ and its
/// smallest bond eigenvalue over k̄, for C* (C11* = 1).
pub fn imposed_mean_field(cstar: &Cubic, q: &SphereQuadrature) -> Result<(Cubic, f64)> {
    imposed::k_local_shape(0.3, 0.2, cstar)?;
    let (mut kbar, mut emin) = (0.0, f64::INFINITY);
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let k = imposed::k_global_per_area(n, 1.0, cstar)?;
        kbar += w * (n.transpose() * k * n)[(0, 0)];
        emin = emin.min(k.symmetric_eigenvalues().min());
    }
    let t = mean_field(|n| imposed::k_global_per_area(n, 1.0, cstar).unwrap_or_else(|_| nalgebra::Matrix3::zeros()), q);
    Ok((Cubic::symmetrise(&t).scaled(1.0 / kbar), emin / kbar))
}

/// Over a grid of C* (C12*/C11* ∈ [−0.3, 0.99], C44*/C11* ∈ [0.05, 4]), the imposed
/// bond model that reaches `target` with the term needing the smallest |a| (see the
/// module documentation); when that |a| exceeds [`REFINE_ABOVE`], the five best grid
/// points are refined by Nelder–Mead over C*.
pub fn choose(target: [f64; 2], q: &SphereQuadrature) -> Result<Choice> {
    let n = 40;
    let cstar = |v: &[f64]| Cubic { c11: 1.0, c12: -0.3 + 1.29 * v[0].clamp(0.0, 1.0), c44: 0.05 + 3.95 * v[1].clamp(0.0, 1.0) };
    let eval = |v: &[f64]| -> Option<Choice> {
        let c = cstar(v);
        let (bond, eig) = imposed_mean_field(&c, q).ok()?;
        if eig < EIG_MARGIN {
            return None;
        }
        let term = volumetric_for_ratios(&bond, target).ok()?;
        Some(Choice { cstar: [1.0, c.c12, c.c44], term, bond: [bond.c11, bond.c12, bond.c44], bond_ratios: ratios(&bond), eig_margin: eig })
    };
    let mut grid: Vec<(f64, [f64; 2], Choice)> = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let v = [i as f64 / (n - 1) as f64, j as f64 / (n - 1) as f64];
            if let Some(ch) = eval(&v) {
                grid.push((ch.term[0].abs(), v, ch));
            }
        }
    }
    grid.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best: Option<Choice> = grid.first().map(|g| g.2.clone());
    // Near a target's own Zener ratio the needed shear shift μ′ = (C44 − Z·C′)/(Z − 1)
    // changes fast with C* (ill-conditioned near Z = 1): refine the grid's best points
    // continuously when they still need a large deviatoric constant.
    if grid.first().is_some_and(|g| g.0 > REFINE_ABOVE) {
        let obj = |v: &[f64]| eval(v).map_or(1e3, |c| c.term[0].abs());
        for g in grid.iter().take(5) {
            let (v, _) = super::surrogate::nelder_mead(&obj, &g.1, 1.0 / (n - 1) as f64, 300);
            if let Some(ch) = eval(&v) {
                if best.as_ref().is_none_or(|b| ch.term[0].abs() < b.term[0].abs()) {
                    best = Some(ch);
                }
            }
        }
    }
    best.ok_or_else(|| {
        Error::numerical(
            "volumetric calibration",
            format!(
                "no imposed bond model with positive definite bonds (smallest eigenvalue ≥ {EIG_MARGIN}·k̄) reaches \
                 (C12/C11, C44/C11) = ({:.4}, {:.4}) with the term",
                target[0], target[1]
            ),
        )
    })
}

/// Mean-field points (C12/C11, C44/C11) the term adds to the domain (Figure 51):
/// random imposed constants C* with positive definite bonds (margin [`EIG_MARGIN`])
/// and random a ∈ [−0.3, 0.3], b ∈ [0, 2], stable sums only.
pub fn region(seed: u64) -> Vec<[f64; 2]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let q = SphereQuadrature::new(24);
    let mut out = Vec::new();
    for _ in 0..400 {
        let c = Cubic { c11: 1.0, c12: rng.gen_range(-0.3..0.99), c44: rng.gen_range(0.05..4.0) };
        let Ok((bond, eig)) = imposed_mean_field(&c, &q) else { continue };
        if eig < EIG_MARGIN {
            continue;
        }
        for _ in 0..4 {
            let sum = bond.add(&volumetric_cubic(rng.gen_range(-0.3..0.3), rng.gen_range(0.0..2.0)));
            if sum.check_stable("").is_ok() {
                out.push(ratios(&sum));
            }
        }
    }
    out
}

/// One DEM run of the term calibration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TermStep {
    /// 0 = the mean-field inverse, 1.. = corrected, last = the confirmation at the scaled k0.
    pub run: usize,
    /// (a, b).
    pub term: [f64; 2],
    /// C11* of the imposed bonds, Pa.
    pub k0_pa_per_m: f64,
    /// C12*/C11*, C44*/C11* of the imposed bonds.
    pub cstar_ratios: [f64; 2],
    /// Mean-field ratios at these constants.
    pub predicted: [f64; 2],
    /// DEM ratios.
    pub measured: [f64; 2],
    /// Block standard errors of the DEM ratios.
    pub measured_se: [f64; 2],
    /// DEM constants, Pa.
    pub cubic_pa: [f64; 3],
    /// Block standard errors of the DEM constants, Pa.
    pub cubic_se_pa: [f64; 3],
    /// Distance of the DEM ratios from the target.
    pub distance: f64,
    /// Wall time of this run, s.
    pub wall_s: f64,
}

/// The outcome of a term calibration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TermCalibration {
    /// The chosen bond model.
    pub choice: Choice,
    /// Target constants, Pa.
    pub target_pa: [f64; 3],
    /// The runs.
    pub steps: Vec<TermStep>,
    /// Final (a, b).
    pub term: [f64; 2],
    /// Final C11* of the imposed bonds, Pa.
    pub k0_pa_per_m: f64,
    /// The confirmation run's constants, Pa.
    pub reached_pa: [f64; 3],
    /// Their block standard errors, Pa.
    pub reached_se_pa: [f64; 3],
    /// Distance of the confirmation run's ratios from the target.
    pub distance: f64,
    /// Relative error of C11.
    pub c11_error: f64,
    /// Whether the confirmation run is within `tol` in ratios and `c11_tol` in C11.
    pub reached: bool,
    /// Why the loop stopped early, when a corrected step was refused (local stability).
    pub refused: Option<String>,
    /// Total wall time, s.
    pub wall_s: f64,
}

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy)]
pub struct TermOptions {
    /// Ratio distance to stop at.
    pub tol: f64,
    /// Relative C11 tolerance of the confirmation.
    pub c11_tol: f64,
    /// DEM runs at most before the confirmation.
    pub max_runs: usize,
    /// Initial k0, Pa/m.
    pub k0_pa_per_m: f64,
    /// Paths of each run: the combined path (Eq. 48) or the six.
    pub six: bool,
}

impl Default for TermOptions {
    fn default() -> Self {
        TermOptions { tol: 0.01, c11_tol: 0.02, max_runs: 5, k0_pa_per_m: 1e14, six: true }
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn ratios(c: &Cubic) -> [f64; 2] {
    [c.c12 / c.c11, c.c44 / c.c11]
}

#[allow(clippy::too_many_arguments)]
fn step_of(run: usize, ch: &Choice, term: [f64; 2], k0: f64, predicted: [f64; 2], r: &DemResult, target: [f64; 2], wall_s: f64) -> TermStep {
    let m = ratios(&r.cubic);
    TermStep {
        run,
        term,
        k0_pa_per_m: k0,
        cstar_ratios: [ch.cstar[1], ch.cstar[2]],
        predicted,
        measured: m,
        measured_se: [r.ratio_se[0], r.ratio_se[1]],
        cubic_pa: [r.cubic.c11, r.cubic.c12, r.cubic.c44],
        cubic_se_pa: [r.standard_error.c11, r.standard_error.c12, r.standard_error.c44],
        distance: dist(m, target),
        wall_s,
    }
}

/// Calibrate the imposed bond model with the term to `target` (Pa) on `asm`.
/// `progress` gets each run as it finishes.
pub fn calibrate(
    asm: &mut Assembly,
    cfg: &RunConfig,
    target: &Cubic,
    opts: &TermOptions,
    progress: &mut dyn FnMut(&TermStep),
) -> Result<TermCalibration> {
    let t0 = Instant::now();
    target.check_stable("target crystal")?;
    let tr = ratios(target);
    let q = SphereQuadrature::new(48);
    let mut choice = choose(tr, &q)?;
    let predict = |ch: &Choice, x: [f64; 2]| ratios(&ch.bond_cubic().add(&volumetric_cubic(x[0], x[1])));
    let mut choices: Vec<Choice> = Vec::new();
    let paths = if opts.six { super::dem_run::six_paths() } else { vec![Path::Combined] };
    // C11* of a moderate bond stiffness (as the stage's imposed runs: 2·10⁻³·k0)
    let mut c11s = opts.k0_pa_per_m * 2e-3;
    let mut x = choice.term;
    let mut steps: Vec<TermStep> = Vec::new();
    let mut best: Option<usize> = None;
    let mut refused: Option<String> = None;
    let eye = nalgebra::Matrix3::identity();
    for run in 0..opts.max_runs.max(1) {
        let c = RunConfig { volumetric: x, ..cfg.clone() };
        let t = Instant::now();
        let r = match measure(asm, &BondModel::Imposed(choice.cstar_scaled(c11s), eye), &paths, &c) {
            Ok(r) => r,
            // a corrected step the stability checks refuse ends the loop at the best run so far
            Err(e) if run > 0 => {
                refused = Some(format!("run {run} with a = {:.4}, b = {:.4} refused: {e}", x[0], x[1]));
                break;
            }
            Err(e) => return Err(e),
        };
        let s = step_of(run, &choice, x, c11s, predict(&choice, x), &r, tr, t.elapsed().as_secs_f64());
        progress(&s);
        let done = s.distance <= opts.tol;
        let meas = s.measured;
        if best.is_none_or(|b| s.distance < steps[b].distance) {
            best = Some(steps.len());
        }
        steps.push(s);
        choices.push(choice.clone());
        if done {
            break;
        }
        // output space mapping: aim the mean field at target − (measured − predicted);
        // when this bond model would need a large deviatoric constant for the aim (a
        // Zener ratio to correct near one), choose the bond model anew for the aim
        let g = predict(&choice, x);
        let aim = [tr[0] - (meas[0] - g[0]), tr[1] - (meas[1] - g[1])];
        match volumetric_for_ratios(&choice.bond_cubic(), aim) {
            Ok(nx) if nx[0].abs() <= REFINE_ABOVE.max(x[0].abs()) => x = nx,
            _ => match choose(aim, &q) {
                Ok(ch) => {
                    x = ch.term;
                    choice = ch;
                }
                Err(_) => break,
            },
        }
    }
    let bi = best.expect("one run");
    let b = &steps[bi];
    choice = choices[bi].clone();
    x = b.term;
    // C* to C11 (every stiffness scales with it), then the six-path confirmation
    c11s = b.k0_pa_per_m * target.c11 / b.cubic_pa[0];
    let c = RunConfig { volumetric: x, ..cfg.clone() };
    let t = Instant::now();
    let r = measure(asm, &BondModel::Imposed(choice.cstar_scaled(c11s), eye), &super::dem_run::six_paths(), &c)?;
    let s = step_of(steps.len(), &choice, x, c11s, predict(&choice, x), &r, tr, t.elapsed().as_secs_f64());
    progress(&s);
    let c11_error = s.cubic_pa[0] / target.c11 - 1.0;
    let out = TermCalibration {
        choice,
        target_pa: [target.c11, target.c12, target.c44],
        term: x,
        k0_pa_per_m: c11s,
        reached_pa: s.cubic_pa,
        reached_se_pa: s.cubic_se_pa,
        distance: s.distance,
        c11_error,
        reached: s.distance <= opts.tol && c11_error.abs() <= opts.c11_tol,
        refused,
        steps: {
            steps.push(s);
            steps
        },
        wall_s: t0.elapsed().as_secs_f64(),
    };
    Ok(out)
}

/// Smallest fraction of an element's own stiffness the deviatoric term may leave an
/// isotropic network, in the mean field (see [`element_margin`]).
pub const STIFFNESS_MARGIN: f64 = 0.25;

/// (kₙ + a + 2kₛ)/(kₙ + 2kₛ): the ratio of the isotropic element blocks of
/// [`crate::dem::volumetric::Volumetric::check`] with and without the term, for an
/// isotropic star of a kₙ/kₛ network (k̄ = kₙ).
pub fn element_margin(kn: f64, ks: f64, a: f64) -> f64 {
    (kn + a + 2.0 * ks) / (kn + 2.0 * ks)
}

/// Rotational invariance (seed Eq. 51–54) of a calibrated model with the term.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct TermInvariance {
    /// Elements of the assembly.
    pub elements: usize,
    /// The unrotated tensor, GPa.
    pub C_GPa: Vec<Vec<f64>>,
    /// The rotated tensor predicted by rotating the unrotated one (Eq. 52), GPa.
    pub C_rotated_predicted_GPa: Vec<Vec<f64>>,
    /// The tensor measured with the crystal rotated (Eq. 53), GPa.
    pub C_rotated_measured_GPa: Vec<Vec<f64>>,
    /// |ΔC11|, |ΔC12|, |ΔC44| of the rotated-back measurement against the unrotated, GPa.
    pub delta_GPa: [f64; 3],
    /// Three standard errors of each difference (both runs' block errors), GPa.
    pub limit_3se_GPa: [f64; 3],
    /// Every difference within its limit.
    pub within_3se: bool,
    /// Wall time of both runs, s.
    pub wall_s: f64,
}

/// Measure the calibrated model `cal` with six paths on `asm` with the crystal
/// unrotated and rotated by the seed's Eq. 51 rotation, and compare (Eq. 51–54).
pub fn invariance(asm: &mut Assembly, cfg: &RunConfig, cal: &TermCalibration) -> Result<TermInvariance> {
    use super::voigt::to_nested;
    let cs = cal.choice.cstar_scaled(cal.k0_pa_per_m);
    let c = RunConfig { volumetric: cal.term, ..cfg.clone() };
    let q = crate::dem::anisotropy::stiffness::seed_rotation_eq51().transpose();
    let paths = super::dem_run::six_paths();
    let r0 = measure(asm, &BondModel::Imposed(cs, nalgebra::Matrix3::identity()), &paths, &c)?;
    let r1 = measure(asm, &BondModel::Imposed(cs, q), &paths, &c)?;
    let inv = super::invariance::compare(&r0.c, &r1.c, &q);
    let d = inv.summary.delta();
    let se = |r: &DemResult| [r.standard_error.c11, r.standard_error.c12, r.standard_error.c44];
    let (s0, s1) = (se(&r0), se(&r1));
    let lim = [0, 1, 2].map(|k| 3.0 * (s0[k] * s0[k] + s1[k] * s1[k]).sqrt());
    let tab = |m| to_nested(m, 1e-9);
    Ok(TermInvariance {
        elements: asm.report.elements,
        C_GPa: tab(&r0.c),
        C_rotated_predicted_GPa: tab(&inv.predicted),
        C_rotated_measured_GPa: tab(&inv.measured),
        delta_GPa: d.map(|x| x * 1e-9),
        limit_3se_GPa: lim.map(|x| x * 1e-9),
        within_3se: (0..3).all(|k| d[k] <= lim[k]),
        wall_s: r0.wall_s + r1.wall_s,
    })
}

/// An isotropic network at a requested Poisson's ratio.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IsotropicCalibration {
    /// Requested ν.
    pub nu_target: f64,
    /// Requested E, Pa.
    pub e_target_pa: f64,
    /// kₛ/kₙ.
    pub ks_over_kn: f64,
    /// Mean-field a for ν (b = 0).
    pub analytic_a: f64,
    /// Runs: (a, kₙ Pa/m, E Pa, ν, se(ν), wall s).
    pub runs: Vec<IsotropicRun>,
    /// Final a.
    pub deviatoric: f64,
    /// Final kₙ, Pa/m.
    pub kn_pa_per_m: f64,
    /// Confirmation: E, Pa.
    pub e_pa: f64,
    /// Confirmation: ν.
    pub nu: f64,
    /// Block standard error of ν.
    pub nu_se: f64,
    /// Whether ν is within `tol` and E within `e_tol`.
    pub reached: bool,
    /// Total wall time, s.
    pub wall_s: f64,
}

/// One run of an isotropic calibration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IsotropicRun {
    /// a.
    pub deviatoric: f64,
    /// kₙ, Pa/m.
    pub kn_pa_per_m: f64,
    /// Mean-field ν at a.
    pub nu_predicted: f64,
    /// E, Pa.
    pub e_pa: f64,
    /// ν.
    pub nu: f64,
    /// se(ν).
    pub nu_se: f64,
    /// s.
    pub wall_s: f64,
}

/// Isotropic E (Pa) and ν of measured cubic constants: their Hill average (for a
/// statistically isotropic network C44 ≈ (C11 − C12)/2 and the three averages agree).
pub fn isotropic_of(c: &Cubic) -> (f64, f64) {
    match crate::elastic::cubic::Cubic::new(c.c11, c.c12, c.c44) {
        Ok(e) => {
            let (young, _, nu) = e.hill();
            (young, nu)
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// The isotropic normal/shear network (kₛ = `ks_over_kn`·kₙ) with the deviatoric
/// term at the Poisson's ratio `nu`, kₙ scaled so that E = `e_target` (Pa), on `asm`.
#[allow(clippy::too_many_arguments)]
pub fn isotropic(
    asm: &mut Assembly,
    cfg: &RunConfig,
    ks_over_kn: f64,
    nu: f64,
    e_target: f64,
    tol: f64,
    e_tol: f64,
    max_runs: usize,
    progress: &mut dyn FnMut(&IsotropicRun),
) -> Result<IsotropicCalibration> {
    let t0 = Instant::now();
    if !(0.0..=1.0).contains(&ks_over_kn) {
        return Err(Error::invalid("ks/kn", format!("{ks_over_kn} must lie in [0, 1]")));
    }
    let a0 = deviatoric_for_poisson(1.0, ks_over_kn, nu)?;
    let mut a = a0;
    let mut kn = 1e14;
    let mut runs: Vec<IsotropicRun> = Vec::new();
    // one DEM run: E and ν of the isotropic fit, ν's block error from that of C12/C11
    let one = |asm: &mut Assembly, a: f64, kn: f64| -> Result<IsotropicRun> {
        let m = StiffnessModel::new(crate::dem::anisotropy::Family::ZGt1, 1.0, 1.0, ks_over_kn.max(1e-4), kn)?;
        let c = RunConfig { volumetric: [a, 0.0], ..cfg.clone() };
        let t = Instant::now();
        let r = measure(asm, &BondModel::Spheroid(m), &[Path::Combined], &c)?;
        let (e, nu) = isotropic_of(&r.cubic);
        let x = r.cubic.c12 / r.cubic.c11;
        Ok(IsotropicRun {
            deviatoric: a,
            kn_pa_per_m: kn,
            nu_predicted: isotropic_with_term(1.0, ks_over_kn, a, 0.0).1,
            e_pa: e,
            nu,
            nu_se: r.ratio_se[0] / (1.0 + x).powi(2),
            wall_s: t.elapsed().as_secs_f64(),
        })
    };
    for _ in 0..max_runs.max(1) {
        if element_margin(1.0, ks_over_kn, a) < STIFFNESS_MARGIN {
            return Err(Error::numerical(
                "isotropic calibration",
                format!(
                    "ν = {nu} needs a deviatoric constant a = {a:.3}, which would leave each element less than {:.0} % of its \
                     own stiffness (mean field {:.3}): raise ks/kn or lower ν",
                    100.0 * STIFFNESS_MARGIN,
                    element_margin(1.0, ks_over_kn, a)
                ),
            ));
        }
        let run = one(asm, a, kn)?;
        progress(&run);
        let n = run.nu;
        runs.push(run);
        if (n - nu).abs() <= tol {
            break;
        }
        // secant on the measured ν(a); the first step from the mean-field slope
        let k = runs.len();
        let slope = if k >= 2 {
            (runs[k - 1].nu - runs[k - 2].nu) / (runs[k - 1].deviatoric - runs[k - 2].deviatoric)
        } else {
            let h = 1e-4;
            (isotropic_with_term(1.0, ks_over_kn, a + h, 0.0).1 - isotropic_with_term(1.0, ks_over_kn, a - h, 0.0).1) / (2.0 * h)
        };
        if !(slope.is_finite() && slope != 0.0) {
            break;
        }
        a += (nu - n) / slope;
    }
    let best = runs.iter().min_by(|x, y| (x.nu - nu).abs().total_cmp(&(y.nu - nu).abs())).expect("a run");
    a = best.deviatoric;
    kn = best.kn_pa_per_m * e_target / best.e_pa;
    let run = one(asm, a, kn)?;
    progress(&run);
    let (e, n, se) = (run.e_pa, run.nu, run.nu_se);
    runs.push(run);
    Ok(IsotropicCalibration {
        nu_target: nu,
        e_target_pa: e_target,
        ks_over_kn,
        analytic_a: a0,
        runs,
        deviatoric: a,
        kn_pa_per_m: kn,
        e_pa: e,
        nu: n,
        nu_se: se,
        reached: (n - nu).abs() <= tol && (e / e_target - 1.0).abs() <= e_tol,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

