//! Step 3b of the stage (`volumetric = true`): the imposed bonds with the volumetric
//! many-body term ([`crate::calibrate::cubic::term`]), which reaches C12 > C44,
//! calibrated to the target by six-path DEM runs on the calibration assembly, each with
//! its error and wall time (`volumetric_steps.csv`), and the rotational invariance with
//! the term (Eq. 51–54) on the tensor assembly.

use serde_json::{json, Value};

use crate::calibrate::cubic::dem_run::{generate, DemOracle};
use crate::calibrate::cubic::term::{calibrate as term_calibrate, invariance as term_invariance, TermCalibration, TermOptions, TermStep};
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::pipeline::RunContext;

use super::params::run_cfg;
use super::Setup;

/// What the volumetric step gives the later steps.
pub(super) struct Volumetric {
    /// `results.json → volumetric` (null when not run; `{"error": …}` when it failed).
    pub json: Value,
    /// The DEM ratios (C12/C11, C44/C11) of its runs, for the domain plot.
    pub points: Vec<[f64; 2]>,
}

/// Step 3b: the term calibration on the calibration assembly. A failed calibration is
/// noted and recorded as its error; failures writing its outputs are errors.
pub(super) fn volumetric(s: &Setup, oracle: &mut DemOracle, ctx: &RunContext<'_>) -> Result<Volumetric> {
    let p = &s.p;
    let mut vol = Volumetric { json: Value::Null, points: Vec::new() };
    if !p.volumetric {
        return Ok(vol);
    }
    let pb = ctx.progress(p.volumetric_max_runs as u64 + 1, "volumetric term calibration");
    let opts = TermOptions { tol: p.volumetric_tol, c11_tol: 0.02, max_runs: p.volumetric_max_runs, k0_pa_per_m: p.k0_Pa_per_m, six: true };
    match term_calibrate(&mut oracle.asm, &oracle.cfg, &s.target, &opts, &mut |_| pb.inc(1)) {
        Ok(tc) => {
            vol.points = tc.steps.iter().map(|s| s.measured).collect();
            write_steps(s, &tc.steps)?;
            // rotational invariance with the term (Eq. 51–54) on the tensor assembly
            let mut inv_json = Value::Null;
            if p.tensor_elements > 0 {
                let mut asm_t = generate(p.tensor_elements, s.seed ^ 0x7f)?;
                inv_json = json!(term_invariance(&mut asm_t, &run_cfg(p, s.seed), &tc)?);
            }
            vol.json = term_json(s, &tc, inv_json);
        }
        Err(e) => {
            ctx.note(&format!("volumetric term calibration failed: {e}"));
            vol.json = json!({"error": e.to_string()});
        }
    }
    pb.finish_and_clear();
    Ok(vol)
}

/// `volumetric_steps.csv`: each DEM run of the term calibration, the last the
/// confirmation at the scaled C11*.
fn write_steps(s: &Setup, st: &[TermStep]) -> Result<()> {
    let mut cum = 0.0;
    write_table(
        &s.out.join("volumetric_steps"),
        &Table::new()
            .i64("run", st.iter().map(|s| s.run as i64).collect())
            .f64("deviatoric_a", st.iter().map(|s| s.term[0]).collect())
            .f64("volumetric_b", st.iter().map(|s| s.term[1]).collect())
            .f64("C11_star_GPa", st.iter().map(|s| s.k0_pa_per_m * 1e-9).collect())
            .f64("C12_star_over_C11_star", st.iter().map(|s| s.cstar_ratios[0]).collect())
            .f64("C44_star_over_C11_star", st.iter().map(|s| s.cstar_ratios[1]).collect())
            .f64("predicted_C12_C11", st.iter().map(|s| s.predicted[0]).collect())
            .f64("predicted_C44_C11", st.iter().map(|s| s.predicted[1]).collect())
            .f64("C12_C11", st.iter().map(|s| s.measured[0]).collect())
            .f64("se_C12_C11", st.iter().map(|s| s.measured_se[0]).collect())
            .f64("C44_C11", st.iter().map(|s| s.measured[1]).collect())
            .f64("se_C44_C11", st.iter().map(|s| s.measured_se[1]).collect())
            .f64("C11_GPa", st.iter().map(|s| s.cubic_pa[0] * 1e-9).collect())
            .f64("distance", st.iter().map(|s| s.distance).collect())
            .f64("wall_s", st.iter().map(|s| s.wall_s).collect())
            .f64(
                "cumulative_wall_s",
                st.iter()
                    .map(|s| {
                        cum += s.wall_s;
                        cum
                    })
                    .collect(),
            ),
    )
}

/// `results.json → volumetric` of a finished term calibration: the bond model, the term,
/// the confirmation run's constants (GPa) with C12 − C44 and its standard error, and the
/// invariance test (null without tensor runs).
fn term_json(s: &Setup, tc: &TermCalibration, inv_json: Value) -> Value {
    let st = &tc.steps;
    let c12_c44 = tc.reached_pa[1] - tc.reached_pa[2];
    let c12_c44_se = (tc.reached_se_pa[1].powi(2) + tc.reached_se_pa[2].powi(2)).sqrt();
    json!({
        "bond_model": "imposed", "cstar_ratios": [tc.choice.cstar[1], tc.choice.cstar[2]],
        "C11_star_GPa": tc.k0_pa_per_m * 1e-9, "bond_mean_field_ratios": tc.choice.bond_ratios,
        "bond_eigenvalue_margin": tc.choice.eig_margin,
        "deviatoric": tc.term[0], "volumetric": tc.term[1], "analytic_term": tc.choice.term,
        "C11_GPa": tc.reached_pa[0] * 1e-9, "C12_GPa": tc.reached_pa[1] * 1e-9, "C44_GPa": tc.reached_pa[2] * 1e-9,
        "se_GPa": [tc.reached_se_pa[0] * 1e-9, tc.reached_se_pa[1] * 1e-9, tc.reached_se_pa[2] * 1e-9],
        "ratios": st.last().map(|s| s.measured), "ratio_se": st.last().map(|s| s.measured_se),
        "C12_minus_C44_GPa": c12_c44 * 1e-9, "C12_minus_C44_se_GPa": c12_c44_se * 1e-9,
        "distance": tc.distance, "C11_error": tc.c11_error, "tol": s.p.volumetric_tol, "reached": tc.reached,
        "refused": tc.refused,
        "dem_runs": st.len(), "wall_s": tc.wall_s,
        "invariance": inv_json,
    })
}
