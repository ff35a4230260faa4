//! The calibrate stage's plastic step ([`crate::calibrate::plastic`]): the tensile
//! stage's targets → the dog-bone's parameters, with its table, plots and report.
//!
//! Outputs: `results.json → plastic`, `plastic_runs.{csv,parquet}` (Table 15-style:
//! knobs, parameters, measured properties, errors, wall time),
//! `plastic_error.{png,svg}` (largest error over its tolerance against runs) and
//! `plastic_error_time.{png,svg}` (the same against cumulative wall time).

use std::path::Path;

use serde_json::{json, Value};

use crate::calibrate::cubic::dem_run::generate;
use crate::calibrate::cubic::polycrystal::{bond_prefactor, BoundaryStrength, Crystal};
use crate::calibrate::plastic::{self, knobs, Calibration, GrainSpec, PlasticParams, Properties, Specimen};
use crate::dem::tensile::TensileParams;
use crate::error::{Error, Result};
use crate::io::{write_table, Table};
use crate::micro::tessellation::Polycrystal;
use crate::pipeline::{RunContext, Scene};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

/// The base model of the calibration: the scene's `[dem.tensile]` (preset and keys)
/// when the scene runs the dem stage with one, else the seed's Table 13 preset.
pub fn base_model(scene: &Scene) -> Result<TensileParams> {
    if scene.has_stage("dem") {
        let dem: toml::Table = scene.section("dem")?;
        if let Some(t) = dem.get("tensile").and_then(|t| t.as_table()) {
            return TensileParams::from_table(t).map_err(|e| Error::scene(&scene.file, "dem.tensile", e.to_string()));
        }
    }
    Ok(TensileParams::table13())
}

/// Configure-time checks of `[calibrate.plastic]`.
pub fn check(scene: &Scene, p: &PlasticParams) -> Result<()> {
    p.validate("calibrate.plastic").map_err(|e| Error::scene(&scene.file, "calibrate.plastic", e.to_string()))?;
    if !scene.has_stage("tensile") {
        return Err(Error::scene(&scene.file, "calibrate.plastic", "needs the tensile stage in [scene].stages (its calibration targets)"));
    }
    if p.specimen == "grains" && !scene.has_stage("micro") {
        return Err(Error::scene(&scene.file, "calibrate.plastic.specimen", "'grains' needs the micro stage in [scene].stages (its polycrystal)"));
    }
    Ok(())
}

/// Run the plastic calibration; `results` is the stage's `results.json` written so far
/// (the crystal of `volumetric` is read from it for a grains specimen).
pub fn run(p: &PlasticParams, base: &TensileParams, results: &Path, seed: u64, out: &Path, ctx: &mut RunContext<'_>) -> Result<Value> {
    let tdir = ctx.upstream_dir("tensile").ok_or_else(|| Error::stage("calibrate", "the plastic calibration needs the tensile stage's outputs"))?;
    let targets = plastic::targets::read(&tdir.join("results.json"))?;
    let micro = ctx.upstream_dir("micro").map(|d| d.join("polycrystal.json")).filter(|f| f.is_file());
    let has_crystal = results.is_file() && Crystal::from_calibrate(results).is_ok();
    let grains = match p.specimen.as_str() {
        "grains" => true,
        "isotropic" => false,
        _ => micro.is_some() && has_crystal,
    };
    let specimen = if grains {
        let pcf = micro.ok_or_else(|| Error::stage("calibrate", "calibrate.plastic.specimen = 'grains' needs the micro stage's polycrystal.json"))?;
        let crystal = Crystal::from_calibrate(results)?;
        let cal = generate(1000, seed ^ 0x9c)?;
        let prefactor = bond_prefactor(&cal.sim.bonds, cal.sim.reference_volume);
        Specimen::Grains(Box::new(GrainSpec {
            crystal,
            prefactor,
            polycrystal: Polycrystal::load(&pcf)?,
            grains: p.grains,
            strength: BoundaryStrength::default(),
            seed: seed ^ 0x7e,
        }))
    } else {
        Specimen::Isotropic
    };
    let pb = ctx.progress(p.max_runs as u64 + 1, "plastic calibration");
    let note = |m: &str| ctx.note(m);
    let cal = plastic::calibrate(base, &targets, p, &specimen, |k, m| {
        pb.set_position(k as u64 - 1);
        if m.starts_with("run ") {
            pb.suspend(|| note(m));
        } else {
            pb.set_message(m.to_owned());
        }
    })?;
    pb.finish_and_clear();
    write_outputs(&cal, out)?;
    let mut v = serde_json::to_value(&cal).map_err(|e| Error::stage("calibrate", e.to_string()))?;
    v["grains_small"] = json!(match &specimen {
        Specimen::Grains(_) => Some(p.grains),
        Specimen::Isotropic => None,
    });
    Ok(v)
}

fn write_outputs(cal: &Calibration, out: &Path) -> Result<()> {
    let r = &cal.runs;
    let col = |f: &dyn Fn(&plastic::RunRow) -> f64| -> Vec<f64> { r.iter().map(f).collect() };
    let t = Table::new()
        .i64("run", r.iter().map(|x| x.run as i64).collect())
        .str("specimen", r.iter().map(|x| x.specimen.clone()).collect())
        .i64("elements", r.iter().map(|x| x.elements as i64).collect())
        .f64("inertial_number", col(&|x| x.inertial_number))
        .f64("scale", col(&|x| x.knobs.scale))
        .f64("strength", col(&|x| x.knobs.strength))
        .f64("pair", col(&|x| x.knobs.pair))
        .f64("gap", col(&|x| x.knobs.gap))
        .f64("bond_modulus_GPa", col(&|x| x.bond_modulus_Pa * 1e-9))
        .f64("beta_s", col(&|x| x.beta_s))
        .f64("g_max_rel", col(&|x| x.g_max_rel))
        .f64("pair_epsilon_J", col(&|x| x.pair_epsilon_J))
        .f64("r_cut_rel", col(&|x| x.r_cut_rel))
        .f64("E_GPa", col(&|x| x.measured.E_Pa * 1e-9))
        .f64("yield_0p2_MPa", col(&|x| x.measured.yield_Pa * 1e-6))
        .f64("uts_MPa", col(&|x| x.measured.uts_Pa * 1e-6))
        .f64("failure_strain", col(&|x| x.measured.failure_strain))
        .str("failed", r.iter().map(|x| x.failed.to_string()).collect())
        .f64("proportional_limit_MPa", col(&|x| x.proportional_limit_Pa * 1e-6))
        .f64("nu", col(&|x| x.nu.unwrap_or(f64::NAN)))
        .f64("pair_to_bond_force", col(&|x| x.pair_to_bond_force.unwrap_or(f64::NAN)))
        .f64("err_E", col(&|x| x.rel_err[0]))
        .f64("err_yield", col(&|x| x.rel_err[1]))
        .f64("err_uts", col(&|x| x.rel_err[2]))
        .f64("err_failure_strain", col(&|x| x.rel_err[3]))
        .f64("merit", col(&|x| x.merit))
        .f64("wall_s", col(&|x| x.wall_s))
        .f64("cumulative_s", col(&|x| x.cumulative_s));
    write_table(&out.join("plastic_runs"), &t)?;
    let small: Vec<&plastic::RunRow> = r.iter().filter(|x| x.specimen == "small").collect();
    let xs: Vec<f64> = small.iter().map(|x| x.run as f64).collect();
    let ts: Vec<f64> = small.iter().map(|x| x.cumulative_s).collect();
    let mut by_run = Plot::new("Plastic calibration: error against DEM runs (small specimen)", "DEM run", "|relative error| (%)");
    let mut by_time = Plot::new("Plastic calibration: error against wall time (small specimen)", "cumulative wall time (s)", "|relative error| (%)");
    for (k, name) in Properties::NAMES.iter().enumerate() {
        let e: Vec<f64> = small.iter().map(|x| 100.0 * x.rel_err[k].abs()).collect();
        by_run = by_run.with(Series::line(name, xs.clone(), e.clone()));
        by_time = by_time.with(Series::line(name, ts.clone(), e));
    }
    let tol_line = |x: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let lo = x.first().copied().unwrap_or(0.0);
        let hi = x.last().copied().unwrap_or(1.0);
        (vec![lo, hi], vec![100.0 * cal.tol[0]; 2])
    };
    let (a, b) = tol_line(&xs);
    by_run = by_run.with(Series::thin("tolerance (E, yield, UTS)", a, b));
    let (a, b) = tol_line(&ts);
    by_time = by_time.with(Series::thin("tolerance (E, yield, UTS)", a, b));
    by_run.save(&out.join("plastic_error"))?;
    by_time.save(&out.join("plastic_error_time"))
}

/// The report blocks of `results.json → plastic`.
pub fn report(v: &Value) -> Vec<Block> {
    let f = |x: &Value| x.as_f64().unwrap_or(f64::NAN);
    let mut b = vec![Block::Heading("Plastic calibration to the tensile targets (seed §2.2.7.2.10, Table 15)".into())];
    let t = &v["targets"]["properties"];
    let tv = [f(&t["E_Pa"]) * 1e-9, f(&t["yield_Pa"]) * 1e-6, f(&t["uts_Pa"]) * 1e-6, 100.0 * f(&t["failure_strain"])];
    let runs = v["runs"].as_array().cloned().unwrap_or_default();
    let small = v["small_runs"].as_u64().unwrap_or(0);
    let k = &v["knobs"];
    b.push(Block::Text(format!(
        "Targets: {} — E {} GPa, 0.2 % yield {} MPa, UTS {} MPa, strain to failure {} %. Specimen: {} bonds{}. \
         {} small-specimen runs ({} elements, I = {}), {}; then {} Knobs for the validation specimen (multipliers on [dem.tensile]): \
         stiffness s = {}, strength τ = {}, pair share p = {}, removal gap g = {}. Wall time {} s.",
        v["targets"]["source"].as_str().unwrap_or("?"),
        fmt_sig(tv[0], 4), fmt_sig(tv[1], 4), fmt_sig(tv[2], 4), fmt_sig(tv[3], 3),
        v["specimen"].as_str().unwrap_or("?"),
        if v["specimen"] == "grains" { format!(" (the calibrated crystal in {} grains of the micro stage's polycrystal)", v["grains_small"]) } else { " with the volumetric term of [dem.tensile]".into() },
        small,
        runs.first().map(|r| r["elements"].to_string()).unwrap_or_default(),
        runs.first().map(|r| fmt_sig(f(&r["inertial_number"]), 2)).unwrap_or_default(),
        if v["converged"] == Value::Bool(true) { "within every tolerance" } else { "not within every tolerance (the best run is kept)" },
        if v["offset"].is_null() { "no validation-size run.".to_owned() } else { "one validation-size run carried the model over (offset δ below).".to_owned() },
        fmt_sig(f(&k["scale"]), 4), fmt_sig(f(&k["strength"]), 4), fmt_sig(f(&k["pair"]), 4), fmt_sig(f(&k["gap"]), 4),
        fmt_sig(f(&v["wall_s"]), 3),
    )));
    if v["converged"] != Value::Bool(true) {
        b.push(Block::Warning(format!("the plastic calibration did not bring every property within its tolerance in {small} small-specimen runs; the best run is used")));
    }
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| {
            let m = &r["measured"];
            vec![
                r["run"].to_string(),
                format!("{} ({})", r["specimen"].as_str().unwrap_or(""), r["elements"]),
                fmt_sig(f(&r["bond_modulus_Pa"]) * 1e-9, 4),
                fmt_sig(f(&r["beta_s"]), 4),
                fmt_sig(f(&r["g_max_rel"]), 3),
                fmt_sig(f(&r["pair_epsilon_J"]), 4),
                fmt_sig(f(&r["pair_to_bond_force"]), 3),
                fmt_sig(f(&m["E_Pa"]) * 1e-9, 4),
                fmt_sig(f(&r["nu"]), 3),
                fmt_sig(f(&m["yield_Pa"]) * 1e-6, 4),
                fmt_sig(f(&m["uts_Pa"]) * 1e-6, 4),
                format!("{}{}", fmt_sig(100.0 * f(&m["failure_strain"]), 3), if r["failed"] == Value::Bool(true) { "" } else { " (no failure)" }),
                fmt_sig(f(&r["merit"]), 3),
                fmt_sig(f(&r["wall_s"]), 3),
            ]
        })
        .collect();
    b.push(Block::Table {
        caption: "Calibration runs (cf. seed Table 15): parameters, measured properties, largest error over its tolerance (≤ 1: within), wall time".into(),
        header: ["run", "specimen (elements)", "E_b (GPa)", "βₛ", "g_max (d̄)", "ε (J)", "F_p/F_b", "E (GPa)", "ν", "σ_y (MPa)", "UTS (MPa)", "ε_f (%)", "error/tol", "wall (s)"].iter().map(|s| s.to_string()).collect(),
        rows,
    });
    if let Some(best) = runs.get(v["best"].as_u64().unwrap_or(0) as usize) {
        let m = &best["measured"];
        let mv = [f(&m["E_Pa"]) * 1e-9, f(&m["yield_Pa"]) * 1e-6, f(&m["uts_Pa"]) * 1e-6, 100.0 * f(&m["failure_strain"])];
        let mut cmp = vec![];
        for i in 0..4 {
            cmp.push(Comparison::new(&format!("{} (best small run)", Properties::NAMES[i]), Properties::UNITS[i], mv[i], Some(tv[i]), "calibration target"));
        }
        if let Some(pr) = v["predicted"].as_object() {
            let pv = [f(&pr["E_Pa"]) * 1e-9, f(&pr["yield_Pa"]) * 1e-6, f(&pr["uts_Pa"]) * 1e-6, 100.0 * f(&pr["failure_strain"])];
            for i in 0..4 {
                cmp.push(Comparison::new(&format!("{} predicted for the validation specimen", Properties::NAMES[i]), Properties::UNITS[i], pv[i], Some(tv[i]), "calibration target (the dem stage's run checks it)"));
            }
        }
        b.push(Block::Comparisons { caption: "Calibrated properties against the targets".into(), rows: cmp });
    }
    if let Some(d) = v["offset"].as_array() {
        b.push(Block::Text(format!(
            "Size-and-rate offset of the validation specimen against the small one at the best knobs (factor e^δ): E ×{}, yield ×{}, UTS ×{}, strain to failure ×{}.",
            fmt_sig(f(&d[0]).exp(), 3), fmt_sig(f(&d[1]).exp(), 3), fmt_sig(f(&d[2]).exp(), 3), fmt_sig(f(&d[3]).exp(), 3)
        )));
    }
    if let Some(j) = v["jacobian"].as_array() {
        let rows = j
            .iter()
            .enumerate()
            .map(|(i, r)| std::iter::once(Properties::NAMES[i].to_string()).chain(r.as_array().into_iter().flatten().map(|x| fmt_sig(f(x), 3))).collect())
            .collect();
        b.push(Block::Table {
            caption: "Secant Jacobian ∂ln(property)/∂ln(knob) after the runs (prior: the scaling law for s, first estimates for the others)".into(),
            header: std::iter::once("property".to_string()).chain(knobs::NAMES.iter().map(|s| s.to_string())).collect(),
            rows,
        });
    }
    b.push(Block::Image { path: "plastic_error.png".into(), caption: "Error of each property against the number of DEM runs".into() });
    b.push(Block::Image { path: "plastic_error_time.png".into(), caption: "Error of each property against cumulative wall time".into() });
    b
}
