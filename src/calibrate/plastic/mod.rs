//! Plastic calibration: the tensile stage's targets (E, 0.2 % yield, UTS, strain to
//! failure) → the bonded dog-bone's parameters (seed §2.2.7.2.10, Table 15).
//!
//! 1. **Small, fast specimens first** (seed §2.2.7.1.4): the dog-bone of the base
//!    model at `elements` and a higher inertial number, one packing seed for all runs
//!    (common random numbers: the runs differ by their parameters only).
//! 2. **Surrogate-corrected secant iteration** ([`secant`]) over four knobs
//!    ([`knobs`]): the stiffness scale s, the bond strength τ, the pair share p and the
//!    removal gap g, from the scaling-law prior Jacobian, corrected with every run,
//!    until every property is within its tolerance or `max_runs` is spent.
//! 3. **Carried to the validation size**: one run of the best small-specimen model on
//!    the validation specimen (the dem stage's `[dem.tensile]` size and rate) gives the
//!    size-and-rate offset δ = ln y_big − ln y_small; the small-specimen surrogate is
//!    solved once more for y* − δ ([`secant::Secant::aim`]) when the iteration reached
//!    every tolerance, else only the stiffness scale takes the E offset (the exact
//!    scaling law; a surrogate that has not converged is not trusted to extrapolate).
//!    The dem stage's run of that model is the independent confirmation.
//!
//! The specimen is the scene's: isotropic bonds with the volumetric term of
//! `[dem.tensile]`, or — [`Specimen::Grains`] — the calibrate stage's crystal (imposed
//! bonds and volumetric term) in the micro stage's grains, whose stiffness scale
//! multiplies C*.

pub mod knobs;
pub mod secant;
pub mod targets;

use std::time::Instant;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::calibrate::cubic::polycrystal::{self as pcx, BoundaryStrength, Crystal, TensileGrains};
use crate::dem::laws::BoundaryRule;
use crate::dem::tensile::analysis::{analyse, TensileSummary};
use crate::dem::tensile::{self as dogbone, TensileParams, TensileRun};
use crate::error::{Error, Result};
use crate::micro::tessellation::Polycrystal;
pub use knobs::Knobs;
use secant::Secant;
pub use targets::{Properties, Targets};

/// `[calibrate.plastic]` parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlasticParams {
    /// Elements of the small calibration specimen.
    pub elements: usize,
    /// Inertial number of the small specimen's loading (at 2·10⁻³ the 600-element
    /// specimen's yield does not follow the bond strength: the rate carries it).
    pub inertial_number: f64,
    /// Packing seed of the small specimen (one for every run).
    pub seed: u64,
    /// Small-specimen runs at most.
    pub max_runs: usize,
    /// Relative tolerance on E, the yield and the UTS.
    pub tol: f64,
    /// Relative tolerance on the strain to failure (the most scattered property:
    /// seed Table 16).
    pub tol_failure: f64,
    /// Largest change of a knob per run (a factor).
    pub max_factor: f64,
    /// Run the validation-size specimen once to carry the calibration over.
    pub carry: bool,
    /// `auto` (grains when the scene has `micro` and the crystal was calibrated),
    /// `isotropic` or `grains`.
    pub specimen: String,
    /// Grains of the polycrystal specimen.
    pub grains: usize,
}

impl Default for PlasticParams {
    fn default() -> Self {
        PlasticParams {
            elements: 600,
            inertial_number: 4e-4,
            seed: 1,
            max_runs: 6,
            tol: 0.05,
            tol_failure: 0.15,
            max_factor: 2.0,
            carry: true,
            specimen: "auto".into(),
            grains: 50,
        }
    }
}

impl PlasticParams {
    /// Check ranges; `key` prefixes the error's key.
    pub fn validate(&self, key: &str) -> Result<()> {
        let bad = |k: &str, m: String| Err(Error::invalid(format!("{key}.{k}"), m));
        if !(200..=1_000_000).contains(&self.elements) {
            return bad("elements", format!("{}: expected 200–10⁶", self.elements));
        }
        if !(self.inertial_number > 0.0 && self.inertial_number <= 1e-2) {
            return bad("inertial_number", format!("{}: expected (0, 10⁻²]", self.inertial_number));
        }
        if !(1..=50).contains(&self.max_runs) {
            return bad("max_runs", format!("{}: expected 1–50", self.max_runs));
        }
        for (k, v) in [("tol", self.tol), ("tol_failure", self.tol_failure)] {
            if !(v > 0.0 && v < 1.0) {
                return bad(k, format!("{v}: expected a fraction in (0, 1)"));
            }
        }
        if !(self.max_factor > 1.0 && self.max_factor <= 10.0) {
            return bad("max_factor", format!("{}: expected (1, 10]", self.max_factor));
        }
        if !["auto", "isotropic", "grains"].contains(&self.specimen.as_str()) {
            return bad("specimen", format!("'{}': expected auto, isotropic or grains", self.specimen));
        }
        if self.grains == 0 {
            return bad("grains", "0: expected at least one grain".into());
        }
        Ok(())
    }
}

/// The grains of a polycrystal specimen.
#[derive(Debug, Clone)]
pub struct GrainSpec {
    /// The crystal in every grain.
    pub crystal: Crystal,
    /// Π of the crystal's calibration packing ([`pcx::bond_prefactor`]).
    pub prefactor: f64,
    /// The micro stage's polycrystal and its orientations.
    pub polycrystal: Polycrystal,
    /// Grains per specimen.
    pub grains: usize,
    /// Boundary strengths.
    pub strength: BoundaryStrength,
    /// Seed of the grain map.
    pub seed: u64,
}

/// Which specimen the calibration runs.
#[derive(Debug, Clone)]
pub enum Specimen {
    /// Isotropic bonds (with the base model's volumetric term).
    Isotropic,
    /// The crystal in grains.
    Grains(Box<GrainSpec>),
}

impl Specimen {
    /// Name in tables and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Specimen::Isotropic => "isotropic",
            Specimen::Grains(_) => "grains",
        }
    }

    /// The same specimen with its grain count scaled by `f` (the same grain size on a
    /// specimen `f` times as large), at least two grains.
    pub fn scaled(&self, f: f64) -> Specimen {
        match self {
            Specimen::Isotropic => Specimen::Isotropic,
            Specimen::Grains(g) => Specimen::Grains(Box::new(GrainSpec { grains: ((g.grains as f64 * f).round() as usize).max(2), ..(**g).clone() })),
        }
    }

    /// Run the dog-bone of `base` with `knobs`.
    pub fn run(&self, base: &TensileParams, knobs: &Knobs, progress: impl FnMut(f64, &str)) -> Result<TensileRun> {
        match self {
            Specimen::Isotropic => dogbone::run(&knobs.apply(base, false)?, None, progress),
            Specimen::Grains(g) => {
                let tp = knobs.apply(base, true)?;
                let tg = TensileGrains {
                    crystal: g.crystal,
                    calibration_prefactor: g.prefactor * knobs.scale,
                    grains: Some((&g.polycrystal, g.grains.min(g.polycrystal.tess.len()))),
                    textured: true,
                    rule: BoundaryRule::Series,
                    strength: g.strength,
                    seed: g.seed,
                };
                Ok(pcx::tensile(&tp, &tg, None, progress)?.0)
            }
        }
    }
}

/// One run of the calibration (a row of the Table 15-style table).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct RunRow {
    /// 1-based run number.
    pub run: usize,
    /// `small` or `validation`.
    pub specimen: String,
    /// Elements and inertial number.
    pub elements: usize,
    pub inertial_number: f64,
    /// The knobs.
    pub knobs: Knobs,
    /// The model's physical parameters: E_b (Pa), βₛ, βₙ, g_max (d̄), ε (J), R_c (d̄).
    pub bond_modulus_Pa: f64,
    pub beta_s: f64,
    pub beta_n: f64,
    pub g_max_rel: f64,
    pub pair_epsilon_J: f64,
    pub r_cut_rel: f64,
    /// Measured properties (failure strain: the largest strain reached when the
    /// specimen did not fail; `failed` says which).
    pub measured: Properties,
    pub failed: bool,
    pub proportional_limit_Pa: f64,
    pub nu: Option<f64>,
    /// F_p/F_b at the yield (Table 15's ratio).
    pub pair_to_bond_force: Option<f64>,
    /// Relative errors against the targets.
    pub rel_err: [f64; 4],
    /// Largest |relative error| over its tolerance (≤ 1: within every tolerance).
    pub merit: f64,
    /// Wall time of the run and cumulative, s.
    pub wall_s: f64,
    pub cumulative_s: f64,
}

/// The calibration's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Calibration {
    /// Specimen kind.
    pub specimen: String,
    /// The targets.
    pub targets: Targets,
    /// Relative tolerances of E, yield, UTS and strain to failure.
    pub tol: [f64; 4],
    /// The runs.
    pub runs: Vec<RunRow>,
    /// Index of the best small-specimen run.
    pub best: usize,
    /// Whether the best small run is within every tolerance.
    pub converged: bool,
    /// Small-specimen runs used.
    pub small_runs: usize,
    /// The knobs for the validation specimen (carried over; the best small run's
    /// knobs without the carry run).
    pub knobs: Knobs,
    /// The carried model's parameters for the validation specimen (`elements` and the
    /// rate of the base).
    pub params: TensileParams,
    /// The validation-size offset δ = ln y_big − ln y_small at the best point.
    pub offset: Option<[f64; 4]>,
    /// The properties the surrogate predicts for the validation specimen, SI.
    pub predicted: Option<Properties>,
    /// C* scale of the crystal bonds (grains) for the validation specimen: the
    /// crystal's calibration Π × s.
    pub crystal_prefactor: Option<f64>,
    /// Grains of the validation specimen and the seed of their map (grains specimen).
    pub grains: Option<usize>,
    pub grain_seed: Option<u64>,
    /// The secant Jacobian at the end.
    pub jacobian: Vec<Vec<f64>>,
    /// Wall time, s.
    pub wall_s: f64,
}

fn measured(s: &TensileSummary, run: &TensileRun) -> Result<(Properties, bool)> {
    let y = s.yield_0p2_MPa.ok_or_else(|| Error::numerical("plastic calibration", "the simulated curve has no 0.2 % offset yield"))?;
    let max_strain = run.records.iter().map(|r| r.gauge_strain).fold(0.0, f64::max);
    let (ef, failed) = match s.failure_strain {
        Some(e) => (e, true),
        None => (max_strain, false),
    };
    let p = Properties { E_Pa: s.E_GPa * 1e9, yield_Pa: y * 1e6, uts_Pa: s.uts_MPa * 1e6, failure_strain: ef };
    if !p.to_array().iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(Error::numerical("plastic calibration", format!("a run gave non-positive or non-finite properties {p:?}")));
    }
    Ok((p, failed))
}

/// One line on a run: knobs, properties, error over tolerance, wall time.
pub fn summary(r: &RunRow) -> String {
    let m = r.measured.report();
    format!(
        "run {} ({}, {} elements): s {:.3}, τ {:.3}, p {:.3}, g {:.3} → E {:.1} GPa, yield {:.1} MPa, UTS {:.1} MPa, strain to failure {:.1} %{}; error/tol {:.2} [{:.1} s]",
        r.run, r.specimen, r.elements, r.knobs.scale, r.knobs.strength, r.knobs.pair, r.knobs.gap, m[0], m[1], m[2], m[3],
        if r.failed { "" } else { " (no failure)" }, r.merit, r.wall_s
    )
}

fn log_props(p: &Properties) -> DVector<f64> {
    DVector::from_iterator(4, p.to_array().iter().map(|v| v.ln()))
}

fn row(run: usize, kind: &str, tp: &TensileParams, knobs: &Knobs, crystal: bool, s: &TensileSummary, r: &TensileRun, t: &Targets, tol: &[f64; 4], cumulative_s: f64) -> Result<RunRow> {
    let (m, failed) = measured(s, r)?;
    let p = knobs.apply(tp, crystal)?;
    let (a, b) = (m.to_array(), t.properties.to_array());
    let rel_err = [a[0] / b[0] - 1.0, a[1] / b[1] - 1.0, a[2] / b[2] - 1.0, a[3] / b[3] - 1.0];
    let merit = (0..4).map(|k| rel_err[k].abs() / tol[k]).fold(0.0, f64::max);
    Ok(RunRow {
        run,
        specimen: kind.into(),
        elements: r.elements,
        inertial_number: tp.inertial_number,
        knobs: *knobs,
        bond_modulus_Pa: p.bond_modulus_Pa,
        beta_s: p.beta_s,
        beta_n: p.beta_n,
        g_max_rel: p.g_max_rel,
        pair_epsilon_J: p.pair.map(|q| q.epsilon_J).unwrap_or(0.0),
        r_cut_rel: p.pair.map(|q| q.r_cut_rel).unwrap_or(0.0),
        measured: m,
        failed,
        proportional_limit_Pa: s.proportional_limit_MPa * 1e6,
        nu: s.nu,
        pair_to_bond_force: s.pair_to_bond_force,
        rel_err,
        merit,
        wall_s: r.wall_s,
        cumulative_s,
    })
}

/// Calibrate `base` (the validation specimen's model: its `elements` and
/// `inertial_number` are the validation size and rate) to `targets`.
/// `progress(run, message)` is called before and after every run.
pub fn calibrate(base: &TensileParams, targets: &Targets, p: &PlasticParams, specimen: &Specimen, mut progress: impl FnMut(usize, &str)) -> Result<Calibration> {
    p.validate("calibrate.plastic")?;
    let t0 = Instant::now();
    let crystal = matches!(specimen, Specimen::Grains(_));
    // small specimens run to 1.6 × the target strain to failure at most (a longer run
    // only tells that the specimen has not failed yet)
    let max_strain = base.max_strain.min(1.6 * targets.properties.failure_strain);
    // the calibration needs no volume analysis (and a small gauge section may hold too
    // few elements for its slabs)
    let small = TensileParams { elements: p.elements, inertial_number: p.inertial_number, seed: p.seed, max_strain, volume_every: 0, ..base.clone() };
    let carry = TensileParams { volume_every: 0, ..base.clone() };
    let tol = [p.tol, p.tol, p.tol, p.tol_failure];
    let small_specimen = specimen.scaled(p.elements as f64 / base.elements as f64);
    let target = log_props(&targets.properties);
    let mut sec = Secant::new(target, DVector::from_row_slice(&tol), knobs::prior_jacobian(), p.max_factor.ln())?;
    let mut rows: Vec<RunRow> = vec![];
    let mut x = DVector::zeros(4);
    for k in 0..p.max_runs {
        let kn = Knobs::from_log(&x);
        progress(k + 1, &format!("plastic calibration: small specimen, run {}", k + 1));
        let r = small_specimen.run(&small, &kn, |_, _| {})?;
        let s = analyse(&r)?;
        let rw = row(k + 1, "small", &small, &kn, crystal, &s, &r, targets, &tol, t0.elapsed().as_secs_f64())?;
        sec.record(x.clone(), log_props(&rw.measured))?;
        progress(k + 1, &summary(&rw));
        rows.push(rw);
        if sec.converged() {
            break;
        }
        x = Knobs::clamp(&sec.next()?.expect("a run was recorded"), &small);
    }
    let best = sec.best().expect("at least one run");
    let converged = sec.converged();
    let small_runs = rows.len();
    let x_best = sec.steps[best].x.clone();
    let (knobs, offset, predicted) = if p.carry {
        let kb = Knobs::from_log(&x_best);
        progress(small_runs + 1, "plastic calibration: validation-size specimen");
        let r = specimen.run(&carry, &kb, |_, _| {})?;
        let s = analyse(&r)?;
        let rw = row(small_runs + 1, "validation", &carry, &kb, crystal, &s, &r, targets, &tol, t0.elapsed().as_secs_f64())?;
        progress(small_runs + 1, &summary(&rw));
        let delta = log_props(&rw.measured) - &sec.steps[best].y;
        rows.push(rw);
        // the full surrogate carries the knobs over only when it has reached the targets
        // on the small specimen; otherwise only the exact law is used: all stresses scale
        // with s, so the stiffness scale takes the E offset and the other knobs stay
        let xc = if converged {
            Knobs::clamp(&sec.aim(&delta)?, base)
        } else {
            let mut x = x_best.clone();
            x[0] -= delta[0];
            Knobs::clamp(&x, base)
        };
        // the prediction by the same rule: the surrogate when converged, else the
        // validation-size run scaled by the exact law (stresses ∝ s, strains unchanged)
        let yp = if converged {
            &sec.steps[best].y + &sec.jacobian * (&xc - &x_best) + &delta
        } else {
            let ds = xc[0] - x_best[0];
            &sec.steps[best].y + &delta + DVector::from_vec(vec![ds, ds, ds, 0.0])
        };
        (Knobs::from_log(&xc), Some([delta[0], delta[1], delta[2], delta[3]]), Some(Properties::from_array([yp[0].exp(), yp[1].exp(), yp[2].exp(), yp[3].exp()])))
    } else {
        (Knobs::from_log(&x_best), None, None)
    };
    let params = knobs.apply(base, crystal)?;
    let crystal_prefactor = match specimen {
        Specimen::Grains(g) => Some(g.prefactor * knobs.scale),
        Specimen::Isotropic => None,
    };
    let jacobian = (0..4).map(|i| (0..4).map(|j| sec.jacobian[(i, j)]).collect()).collect();
    Ok(Calibration {
        specimen: specimen.name().into(),
        targets: targets.clone(),
        tol,
        runs: rows,
        best,
        converged,
        small_runs,
        knobs,
        params,
        offset,
        predicted,
        crystal_prefactor,
        grains: match specimen {
            Specimen::Grains(g) => Some(g.grains),
            Specimen::Isotropic => None,
        },
        grain_seed: match specimen {
            Specimen::Grains(g) => Some(g.seed),
            Specimen::Isotropic => None,
        },
        jacobian,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
