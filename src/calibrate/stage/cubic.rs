//! Steps 2–3 of the stage with the bond-stiffness families: the mean-field nearest
//! solution of each family (Z > 1, Z < 1, both with the ⟨110⟩ extension) and of the
//! imposed approach (the C* whose mean-field ratios best match the target), the
//! surrogate-corrected DEM calibration of the better basic family
//! ([`crate::calibrate::cubic::calibration`]), one DEM run at the mean-field optimum of
//! the ⟨110⟩ extension and two with imposed 3×3 bonds (C* = target, and C* fitted in the
//! mean field), and the calibration's per-run table and error plot.

use nalgebra::Matrix3;
use serde_json::{json, Value};

use crate::calibrate::cubic::analytic::{mean_field, SphereQuadrature};
use crate::calibrate::cubic::calibration::{analytic_solution, calibrate, Calibration, Options, Space};
use crate::calibrate::cubic::dem_run::{generate, measure, BondModel, DemOracle, DemResult};
use crate::calibrate::cubic::surrogate::nelder_mead;
use crate::calibrate::cubic::tensor::Path as StrainPath;
use crate::dem::anisotropy::imposed;
use crate::dem::anisotropy::{AlphaBox, Cubic, Family, StiffnessModel};
use crate::dem::assembly::GenerationReport;
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::pipeline::RunContext;
use crate::plot::{Plot, Series};

use super::params::run_cfg;
use super::Setup;

/// The four model spaces of the seed's box: Z > 1, Z < 1, then both with the ⟨110⟩
/// extension (weight 0.5).
pub(super) fn spaces(bx: AlphaBox) -> [Space; 4] {
    [
        Space { family: Family::ZGt1, w110: 0.0, bx },
        Space { family: Family::ZLt1, w110: 0.0, bx },
        Space { family: Family::ZGt1, w110: 0.5, bx },
        Space { family: Family::ZLt1, w110: 0.5, bx },
    ]
}

/// Mean-field ratios of the imposed approach for constants `c`.
fn imposed_ratios(c: &Cubic, q: &SphereQuadrature) -> Result<[f64; 2]> {
    imposed::k_local_shape(0.3, 0.2, c)?;
    let t = mean_field(|n| imposed::k_global_per_area(n, 1.0, c).unwrap_or_else(|_| Matrix3::zeros()), q);
    let cub = Cubic::symmetrise(&t);
    Ok([cub.c12 / cub.c11, cub.c44 / cub.c11])
}

/// One family's mean-field nearest point: space, parameters (a_n, a_s, a_k; imposed:
/// C12*/C11*, C44*/C11*, NaN), ratios (C12/C11, C44/C11) and distance from the target.
pub(super) type FamilyRow = (String, [f64; 3], [f64; 2], f64);

/// Step 2: the mean-field reach of every family and of the imposed approach.
pub(super) struct Families {
    /// The four spaces in the order of [`spaces`], then the imposed approach.
    pub rows: Vec<FamilyRow>,
    /// The imposed approach's C* (C11* = 1) whose mean-field ratios best match the target.
    pub imposed_cstar: Cubic,
    /// The imposed approach's mean-field ratios with C* equal to the target.
    pub imposed_at_target: [f64; 2],
}

impl Families {
    /// `results.json → families`.
    pub fn json(&self) -> Value {
        json!(self
            .rows
            .iter()
            .map(|(n, a, r, d)| json!({"space": n, "params": a.iter().map(|x| if x.is_finite() { json!(x) } else { json!(null) }).collect::<Vec<_>>(), "mean_field_ratios": r, "distance": d}))
            .collect::<Vec<_>>())
    }
}

/// Step 2: the analytic solution of each space under the criterion, and the imposed
/// approach's mean-field C* that best matches (2-D search over C12*/C11*, C44*/C11*).
pub(super) fn mean_field_reach(s: &Setup, ctx: &RunContext<'_>) -> Result<Families> {
    let (bx, tr) = (s.bx, s.tr);
    let sq = SphereQuadrature::new(48);
    let pb = ctx.progress(4, "mean-field reach");
    let mut rows = Vec::new();
    for sp in &s.spaces {
        let (al, r, d) = analytic_solution(sp, s.p.criterion, tr, &s.oq);
        rows.push((sp.name(), bx.from_alpha(al), r, d));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let imp_f = |v: &[f64]| -> f64 {
        let c = Cubic { c11: 1.0, c12: -0.5 + 1.45 * v[0], c44: 0.02 + 2.0 * v[1] };
        imposed_ratios(&c, &sq).map(|r| (r[0] - tr[0]).powi(2) + (r[1] - tr[1]).powi(2)).unwrap_or(1e6)
    };
    let mut imp_best = (vec![0.5, 0.5], f64::INFINITY);
    for s0 in [[0.3, 0.3], [0.7, 0.3], [0.5, 0.7], [0.8, 0.6]] {
        let r = nelder_mead(&imp_f, &s0, 0.15, 200);
        if r.1 < imp_best.1 {
            imp_best = r;
        }
    }
    let imp_c = Cubic { c11: 1.0, c12: -0.5 + 1.45 * imp_best.0[0], c44: 0.02 + 2.0 * imp_best.0[1] };
    let imp_r = imposed_ratios(&imp_c, &sq)?;
    let imp_target_r = imposed_ratios(&s.target.scaled(1.0 / s.target.c11), &sq)?;
    rows.push(("imposed".into(), [imp_c.c12, imp_c.c44, f64::NAN], imp_r, imp_best.1.sqrt()));
    Ok(Families { rows, imposed_cstar: imp_c, imposed_at_target: imp_target_r })
}

/// Step 3: the DEM calibration of the better basic family.
pub(super) struct DemCalibration {
    /// The space calibrated (Z > 1 or Z < 1, whichever the mean field puts nearer).
    pub space: Space,
    /// The calibration assembly, its run settings and every run of the calibration.
    pub oracle: DemOracle,
    /// The calibration's steps and result.
    pub cal: Calibration,
    /// The calibration assembly as generated.
    pub assembly: GenerationReport,
}

impl DemCalibration {
    /// The DEM run of the best step.
    fn best_dem(&self) -> &DemResult {
        &self.oracle.log[self.cal.best].1
    }

    /// The calibrated model: the best parameters at the k0 scaled to the target C11.
    pub fn final_model(&self, bx: &AlphaBox) -> Result<StiffnessModel> {
        self.space.model(bx.to_alpha(self.cal.params), self.cal.k0_pa_per_m)
    }

    /// (C12/C11, C44/C11) of every calibration run.
    pub fn run_ratios(&self) -> Vec<[f64; 2]> {
        self.oracle.log.iter().map(|(_, r)| [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11]).collect()
    }

    /// `results.json → calibration`: the parameters, the best run's ratios and the
    /// constants scaled to the calibrated k0.
    pub fn json(&self, s: &Setup) -> Value {
        let (cal, st) = (&self.cal, &self.cal.steps);
        let best_dem = self.best_dem();
        let scale = cal.k0_pa_per_m / s.p.k0_Pa_per_m;
        let final_cubic = best_dem.cubic.scaled(scale);
        let fm = cal.final_measurement.clone();
        let gen_report = &self.assembly;
        json!({
            "space": cal.space, "reachable": cal.reachable, "tol": s.p.tol,
            "a_n": cal.params[0], "a_s": cal.params[1], "a_k": cal.params[2], "k0_Pa_per_m": cal.k0_pa_per_m,
            "analytic_first_guess": s.bx.from_alpha(cal.analytic_alpha), "analytic_distance": cal.analytic_error,
            "dem_ratios": st[cal.best].measured, "distance": st[cal.best].error, "surrogate_sd": cal.final_sd,
            "dem_ratio_se": [best_dem.ratio_se[0], best_dem.ratio_se[1]],
            "C11_GPa": final_cubic.c11 * 1e-9, "C12_GPa": final_cubic.c12 * 1e-9, "C44_GPa": final_cubic.c44 * 1e-9,
            "zener": final_cubic.zener(),
            "uncertainty_GPa": best_dem.uncertainty.c11 * scale * 1e-9,
            "strain_noise": fm.as_ref().and_then(|m| m.strain_noise),
            "flags": fm.as_ref().map(|m| m.flags.clone()).unwrap_or_default(),
            "dem_runs": st.len(), "wall_s": st.last().map(|s| s.wall_s),
            "assembly": {"elements": gen_report.elements, "bonds": gen_report.bonds, "coordination": gen_report.coordination, "generation_s": gen_report.wall_s},
        })
    }
}

/// Step 3: the calibration assembly and the surrogate-corrected DEM calibration of the
/// basic family whose mean-field solution is nearer the target.
pub(super) fn dem_calibration(s: &Setup, fam: &Families, ctx: &RunContext<'_>) -> Result<DemCalibration> {
    let p = &s.p;
    let space = if fam.rows[0].3 <= fam.rows[1].3 { s.spaces[0] } else { s.spaces[1] };
    let pb = ctx.progress(1, "generating assembly");
    let asm = generate(p.elements, s.seed)?;
    pb.finish_and_clear();
    let assembly = asm.report.clone();
    let mut oracle = DemOracle { asm, cfg: run_cfg(p, s.seed), six: false, log: Vec::new() };
    let pb = ctx.progress(p.max_runs as u64, "DEM calibration");
    let cal: Calibration = calibrate(&space, p.criterion, &s.target, &mut oracle, &s.oq, Options { tol: p.tol, max_runs: p.max_runs, k0_pa_per_m: p.k0_Pa_per_m }, |_| pb.inc(1))?;
    pb.finish_and_clear();
    Ok(DemCalibration { space, oracle, cal, assembly })
}

/// One extension run: space, DEM ratios, distance from the target, wall time.
pub(super) type ExtRow = (String, [f64; 2], f64, f64);

fn ext_row(name: String, r: &DemResult, tr: [f64; 2]) -> ExtRow {
    let rr = [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11];
    (name, rr, ((rr[0] - tr[0]).powi(2) + (rr[1] - tr[1]).powi(2)).sqrt(), r.wall_s)
}

/// `results.json → extensions`.
pub(super) fn extensions_json(rows: &[ExtRow]) -> Value {
    json!(rows.iter().map(|(n, r, d, w)| json!({"space": n, "dem_ratios": r, "distance": d, "wall_s": w})).collect::<Vec<_>>())
}

/// Step 3, `extensions = true`: on the calibration assembly, the ⟨110⟩ extension of the
/// calibrated family at its mean-field optimum, and the imposed approach with C* = target
/// and with the mean-field fitted C* (both scaled down to a moderate bond stiffness).
/// A failed imposed run is noted and left out.
pub(super) fn extensions(s: &Setup, fam: &Families, dc: &mut DemCalibration, ctx: &RunContext<'_>) -> Result<Vec<ExtRow>> {
    let (p, tr) = (&s.p, s.tr);
    let mut rows: Vec<ExtRow> = Vec::new();
    if !p.extensions {
        return Ok(rows);
    }
    let oracle = &mut dc.oracle;
    let pb = ctx.progress(3, "⟨110⟩ and imposed DEM runs");
    let ext_space = if dc.space.family == Family::ZGt1 { s.spaces[2] } else { s.spaces[3] };
    let (al, _, _) = analytic_solution(&ext_space, p.criterion, tr, &s.oq);
    let m = ext_space.model(al, p.k0_Pa_per_m)?;
    let r = measure(&mut oracle.asm, &BondModel::Spheroid(m), &[StrainPath::Combined], &oracle.cfg)?;
    rows.push(ext_row(ext_space.name(), &r, tr));
    pb.inc(1);
    // imposed: C* equal to the target (scaled down to a moderate bond stiffness)
    let cstar = s.target.scaled(p.k0_Pa_per_m * 2e-3 / s.target.c11);
    match measure(&mut oracle.asm, &BondModel::Imposed(cstar, Matrix3::identity()), &[StrainPath::Combined], &oracle.cfg) {
        Ok(r) => rows.push(ext_row("imposed (C* = target)".into(), &r, tr)),
        Err(e) => ctx.note(&format!("imposed-approach DEM run failed: {e}")),
    }
    // imposed: C* fitted in the mean field so that the assembly's ratios match the target
    let imp_c = fam.imposed_cstar;
    let cfit = imp_c.scaled(p.k0_Pa_per_m * 2e-3 / imp_c.c11);
    match measure(&mut oracle.asm, &BondModel::Imposed(cfit, Matrix3::identity()), &[StrainPath::Combined], &oracle.cfg) {
        Ok(r) => rows.push(ext_row("imposed (C* fitted in the mean field)".into(), &r, tr)),
        Err(e) => ctx.note(&format!("imposed-approach DEM run (fitted C*) failed: {e}")),
    }
    pb.finish_and_clear();
    Ok(rows)
}

/// The calibration's per-run table (`calibration_steps.csv`) and its error against the
/// DEM runs (`calibration_error.png`).
pub(super) fn write_calibration_steps(s: &Setup, cal: &Calibration) -> Result<()> {
    let (out, tol) = (&s.out, s.p.tol);
    let st = &cal.steps;
    write_table(
        &out.join("calibration_steps"),
        &Table::new()
            .i64("run", st.iter().map(|s| s.run as i64).collect())
            .f64("a_n", st.iter().map(|s| s.params[0]).collect())
            .f64("a_s", st.iter().map(|s| s.params[1]).collect())
            .f64("a_k", st.iter().map(|s| s.params[2]).collect())
            .f64("predicted_C12_C11", st.iter().map(|s| s.predicted[0]).collect())
            .f64("predicted_C44_C11", st.iter().map(|s| s.predicted[1]).collect())
            .f64("predicted_sd_C12_C11", st.iter().map(|s| s.predicted_sd[0]).collect())
            .f64("predicted_sd_C44_C11", st.iter().map(|s| s.predicted_sd[1]).collect())
            .f64("dem_C12_C11", st.iter().map(|s| s.measured[0]).collect())
            .f64("dem_C44_C11", st.iter().map(|s| s.measured[1]).collect())
            .f64("error", st.iter().map(|s| s.error).collect())
            .f64("wall_s", st.iter().map(|s| s.wall_s).collect()),
    )?;
    Plot::new("Calibration error against DEM runs", "DEM runs", "distance from target in (C12/C11, C44/C11)")
        .with(Series::line("surrogate-corrected DEM", st.iter().map(|s| (s.run + 1) as f64).collect(), st.iter().map(|s| s.error).collect()))
        .with(Series::thin("tolerance", vec![1.0, st.len().max(2) as f64], vec![tol, tol]))
        .save(&out.join("calibration_error"))?;
    Ok(())
}
