//! The `tensile` pipeline stage.
//!
//! Scene table `[tensile]` (every key optional; defaults shown):
//!
//! ```toml
//! [tensile]
//! table2 = "data/tensile/table2_modulus_crss.csv"   # the seed's Tables 2–5 (SOURCE.md)
//! table3 = "data/tensile/table3_plateau.csv"
//! table4 = "data/tensile/table4_fracture.csv"
//! table5 = "data/tensile/table5_creep_certified.csv"
//! table14 = "data/tensile/table14_dem_validation.csv"  # the seed's DEM validation (Exp 1–3)
//! calibration = "table14"              # calibration targets: "table14" or "tables2-4"
//! target_rate_per_s = 1.43e-3          # DEM targets at this rate (Tables 2–4)
//! crss_reference_MPa = 23.1            # single-crystal CRSS (Eq. 4 calibration)
//! crss_reference_rate_per_s = 1.45e-4  # its rate; σ_P,ref from Table 2 at that rate
//! # reference_proportional_limit_MPa = 208.84   # overrides Table 2
//! taylor_factor_default = 3.06         # M when the scene has no micro stage
//!
//! [tensile.analysis]                   # AnalysisOptions: offset_strain, fracture_drop,
//! # plateau_theta_MPa, theta_half_window, noise_MPa, [modulus], [serrations]
//!
//! [tensile.analysis.modulus]           # the R² procedure
//! # r2_min = 0.99                      # below it E is flagged unreliable, not refused
//! # min_points = 6, toe = "auto", fit_start_MPa = ...
//!
//! [[tensile.curves]]                   # measured curves
//! name = "al6061-100C"
//! file = "data/tensile/al6061_sandia/cleaned_6061-01-01-100C-L.csv"
//! material = "Al 6061-T6"
//! temperature_C = 100.0
//! # strain_rate_per_s = 1e-3           # else measured from the time column
//! columns = { strain_col = "engineering_strain", strain_unit = "fraction",
//!             stress_col = "engineering_stress", stress_unit = "ksi",
//!             time_col = "time", time_unit = "s" }
//!
//! [[tensile.creep]]                    # creep curves (time, creep strain)
//! name = "netl-160MPa"
//! file = "data/tensile/table6_creep_samples.csv"
//! stress_MPa = 160.0
//! rate_at_h = [400.0]
//! time_to_strain = [0.02, 0.04]
//! columns = { time_col = "time_h", time_unit = "h", strain_col = "creep_strain", strain_unit = "fraction" }
//! ```
//!
//! A curve whose best R² stays below `r2_min` is still analysed with the best section's
//! modulus: its `properties.E_reliable` is `false` and a warning names it (UTS,
//! elongations and the offset yield stay measured; see [`crate::tensile::analysis`]).
//!
//! Outputs: `results.json` (`targets` from Tables 2–4; `calibration`, the targets the
//! calibrate and dem stages calibrate the plastic DEM to: with `calibration = "table14"`
//! the means, ranges and rows of Table 14's experiments and its `Numerical` row, with
//! `"tables2-4"` the `targets` again; the Eq. 4 calibration, every curve's properties,
//! per-group mean and spread, the serration map, creep summaries), tables (CSV + Parquet)
//! and plots (PNG + SVG) named in the report.
//!
//! | file | concept |
//! |---|---|
//! | `mod.rs` | the `Stage` impl: configure, and `run` as its steps (seed tables, Taylor factor, Eq. 4, targets, curves, creep, `results.json`) |
//! | [`params`] | `[tensile]` parameters, defaults and scene checks |
//! | [`results`] | per-curve results, group statistics and their tables |
//! | `plots.rs` | per-curve figures and R² tables, serration map, rate sensitivity, creep plots |
//! | `creep_curves.rs` | the scene's creep curves |
//! | `report.rs` | the report section |

mod creep_curves;
pub mod params;
mod plots;
mod report;
pub mod results;

pub use params::{CalibrationChoice, CreepEntry, CurveEntry, Params};
pub use report::report_blocks;
pub use results::{group_stats, CurveResult, GroupStat};

use serde_json::{json, Value};

use self::creep_curves::analyse_creep;
use self::plots::{plot_creep, plot_serration_map, rate_sensitivity, write_curve_outputs};
use self::results::{write_group_table, write_properties_table};
use super::analysis::{analyse_curve_tolerant, unreliable_modulus_note};
use super::creep::{norton, Norton};
use super::crss::CrssCalibration;
use super::curve::Curve;
use super::reader::load_curve;
use super::seed_tables::{
    self, derive_targets, CalibrationTargets, Table14Row, Table2Row, Table3Row, Table4Row, Table5Row, Targets,
};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// The stage.
pub struct TensileStage;

const DEPS: &[Dep] = &[Dep { stage: "micro", required: false }];

/// The seed's tables as read for one run (Table 14 only when it is the calibration source).
struct SeedTables {
    t2: Vec<Table2Row>,
    t3: Vec<Table3Row>,
    t4: Vec<Table4Row>,
    t5: Vec<Table5Row>,
    t14: Option<Vec<Table14Row>>,
}

impl Stage for TensileStage {
    fn name(&self) -> &'static str {
        "tensile"
    }
    fn summary(&self) -> &'static str {
        "stress–strain curves → E and proportional limit (R²), CRSS (Eq. 4), yield, UTS, hardening, serrations, creep; DEM targets"
    }
    fn deps(&self) -> &'static [Dep] {
        DEPS
    }

    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let mut p: Params = scene.section("tensile")?;
        let inputs = params::validate(scene, &mut p)?;
        Ok(Configured { params: normalise(&p), inputs })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone())
            .map_err(|e| Error::stage("tensile", format!("parameters do not deserialise: {e}")))?;
        let scene = ctx.scene;
        let out = ctx.out_dir.clone();
        let seed = read_seed_tables(scene, &p)?;
        let mut warnings = Vec::new();
        let cal = crss_calibration(scene, ctx, &p, &seed.t2)?;
        let targets = derive_targets(&seed.t2, &seed.t3, &seed.t4, p.target_rate_per_s, cal.mf)?;
        let calibration = calibration_targets(&p, &seed, &targets);
        let t2check = table2_check(&seed.t2, &cal, &mut warnings);
        let results = analyse_curves(scene, ctx, &p, &cal, &mut warnings)?;
        let groups = group_stats(&results);
        write_group_table(&out, &groups)?;
        write_properties_table(&out, &results)?;
        let map = serration_map(&results);
        plot_serration_map(&out, &results)?;
        let sensitivity = rate_sensitivity(&out, &seed.t2, &seed.t3, &results)?;
        let (creep, norton_fit) = creep_curves(scene, &p, &out)?;
        let (t2, t3, t4, table5) = (seed.t2, seed.t3, seed.t4, seed.t5);
        write_json(
            &out.join("results.json"),
            &json!({
                "targets": targets,
                "targets_source": {
                    "E_GPa": "seed Table 2 at the target rate",
                    "proportional_limit_MPa": "seed Table 2 at the target rate",
                    "crss_MPa": "Eq. 4 on Table 2's proportional limit, τ = σ_P/(M·F)",
                    "yield_0p2_MPa": "seed Table 3 plateau stress at the target rate (the plateau contains the 0.2 % offset point)",
                    "uts_MPa": "seed Table 4 mean fracture stress at the target rate (no UTS is tabulated at 600 °C; a lower bound)",
                    "failure_strain": "seed Table 4 mean fracture strain at the target rate",
                },
                "calibration": calibration,
                "taylor_factor": cal.taylor_factor,
                "taylor_source": cal.taylor_source,
                "crss_calibration": cal,
                "seed_table2_check": t2check,
                "seed": {"table2": t2, "table3": t3, "table4": t4, "table5": table5},
                "curves": results,
                "groups": groups,
                "serration_map": map,
                "rate_sensitivity": sensitivity,
                "creep": creep,
                "norton": norton_fit,
                "warnings": warnings,
            }),
        )?;
        Ok(())
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        report_blocks(ctx.out_dir)
    }
}

/// The seed's Tables 2–5, and Table 14 when it is the calibration source.
fn read_seed_tables(scene: &Scene, p: &Params) -> Result<SeedTables> {
    Ok(SeedTables {
        t2: seed_tables::read_table2(&scene.input_path("tensile.table2", &p.table2)?)?,
        t3: seed_tables::read_table3(&scene.input_path("tensile.table3", &p.table3)?)?,
        t4: seed_tables::read_table4(&scene.input_path("tensile.table4", &p.table4)?)?,
        t5: seed_tables::read_table5(&scene.input_path("tensile.table5", &p.table5)?)?,
        t14: match p.calibration {
            CalibrationChoice::Table14 => Some(seed_tables::read_table14(&scene.input_path("tensile.table14", &p.table14)?)?),
            CalibrationChoice::Tables2to4 => None,
        },
    })
}

/// Eq. 4's calibration M·F = σ_P,ref/τ_ref, with the Taylor factor M of the micro stage
/// (else random-texture FCC, or the scene's default) and σ_P,ref from the scene or
/// Table 2 at the reference rate.
fn crss_calibration(scene: &Scene, ctx: &RunContext<'_>, p: &Params, t2: &[Table2Row]) -> Result<CrssCalibration> {
    let (m, m_src) = match ctx.upstream_dir("micro") {
        Some(dir) => {
            let f = dir.join("results.json");
            let v: serde_json::Value = read_json(&f)?;
            let m = v
                .get("taylor_factor")
                .and_then(|x| x.as_f64())
                .ok_or_else(|| Error::input(&f, None, Some("taylor_factor"), "missing or not a number"))?;
            if !(1.0..=5.0).contains(&m) {
                return Err(Error::input(&f, None, Some("taylor_factor"), format!("{m}: expected 1 ≤ M ≤ 5")));
            }
            (m, "micro stage (measured texture)")
        }
        None => (p.taylor_factor_default, "random-texture FCC (no micro stage in the scene)"),
    };
    let sigma_ref = match p.reference_proportional_limit_MPa {
        Some(s) => s,
        None => {
            seed_tables::nearest(t2, p.crss_reference_rate_per_s, |r| r.rate_per_s)
                .ok_or_else(|| {
                    scene.error(
                        "tensile.crss_reference_rate_per_s",
                        "no Table 2 row at this rate; give reference_proportional_limit_MPa",
                    )
                })?
                .proportional_limit_mpa
        }
    };
    CrssCalibration::calibrate(m, m_src, p.crss_reference_MPa * 1e6, sigma_ref * 1e6, p.crss_reference_rate_per_s)
}

/// `results.json → calibration`: Table 14's experiments or the Tables 2–4 targets.
fn calibration_targets(p: &Params, seed: &SeedTables, targets: &Targets) -> CalibrationTargets {
    match p.calibration {
        CalibrationChoice::Table14 => {
            seed_tables::calibration_from_table14(seed.t14.as_deref().unwrap_or_default(), &p.table14)
        }
        CalibrationChoice::Tables2to4 => seed_tables::calibration_from_targets(
            targets,
            &seed.t4,
            &format!("{}, {}, {}", p.table2, p.table3, p.table4),
        ),
    }
}

/// Eq. 4 on Table 2's proportional limits against Table 2's CRSS column; a row off by
/// more than 0.5 % is a warning (the seed's misprint).
fn table2_check(t2: &[Table2Row], cal: &CrssCalibration, warnings: &mut Vec<String>) -> Vec<Value> {
    let t2check: Vec<Value> = t2
        .iter()
        .map(|r| {
            let tau = r.proportional_limit_mpa / cal.mf;
            json!({"strain_rate_per_s": r.rate_per_s, "proportional_limit_MPa": r.proportional_limit_mpa,
                "crss_eq4_MPa": tau, "crss_table_MPa": r.crss_mpa, "rel_err": (tau - r.crss_mpa) / r.crss_mpa})
        })
        .collect();
    for r in t2 {
        let tau = r.proportional_limit_mpa / cal.mf;
        if ((tau - r.crss_mpa) / r.crss_mpa).abs() > 0.005 {
            warnings.push(format!(
                "Table 2 row at {:.2e} /s: σ_P/(M·F) = {:.3}/{:.4} = {:.2} MPa, but the table prints {:.2} MPa; the printed value is inconsistent with Eq. 4 and the other rows (misprint in the seed)",
                r.rate_per_s, r.proportional_limit_mpa, cal.mf, tau, r.crss_mpa
            ));
        }
    }
    t2check
}

/// The scene's measured curves, each analysed (R² procedure, yield, UTS, hardening,
/// serrations) with its figures and tables written; CRSS by Eq. 4 with `cal`.
fn analyse_curves(scene: &Scene, ctx: &RunContext<'_>, p: &Params, cal: &CrssCalibration, warnings: &mut Vec<String>) -> Result<Vec<CurveResult>> {
    let out = &ctx.out_dir;
    let pb = ctx.progress(p.curves.len() as u64, "curves");
    let mut results = Vec::new();
    for c in &p.curves {
        let path = scene.input_path("tensile.curves.file", &c.file)?;
        let loaded = load_curve(&path, &c.columns)?;
        let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, loaded.time_s.as_deref())
            .map_err(|e| Error::input(&path, None, None, format!("curve `{}`: {e}", c.name)))?;
        let a = analyse_curve_tolerant(&curve, &p.analysis)
            .map_err(|e| Error::input(&path, None, None, format!("curve `{}`: {e}", c.name)))?;
        if let Some(note) = unreliable_modulus_note(&a.modulus, p.analysis.modulus.r2_min, "tensile.analysis.modulus.r2_min") {
            warnings.push(format!("curve `{}`: {note}", c.name));
        }
        let (rate, rate_src) = match (c.strain_rate_per_s, a.measured_rate_per_s) {
            (Some(r), _) => (Some(r), "scene"),
            (None, Some(r)) => (Some(r), "measured"),
            _ => (None, "unknown"),
        };
        let group = c.group.clone().unwrap_or_else(|| {
            let mut g = if c.material.is_empty() { "unnamed".to_owned() } else { c.material.clone() };
            if let Some(t) = c.temperature_C {
                g.push_str(&format!(", {t} °C"));
            }
            if let Some(r) = rate {
                g.push_str(&format!(", {:.1e} /s", r));
            }
            g
        });
        let summary = a.summary();
        if a.modulus.at_min_section {
            warnings.push(format!(
                "curve `{}`: the R² maximum lies at the smallest fitting section ({} points): the elastic part is too coarsely sampled to resolve the proportional limit (the {:.1} MPa found is set by the sampling, not by the material)",
                c.name, p.analysis.modulus.min_points, a.modulus.proportional_limit_pa / 1e6
            ));
        }
        if loaded.dropped_rows > 0 {
            warnings.push(format!(
                "curve `{}`: {} row(s) with blank/NaN cells dropped (lines {:?}…)",
                c.name, loaded.dropped_rows, loaded.dropped_lines
            ));
        }
        results.push(CurveResult {
            name: c.name.clone(),
            file: c.file.clone(),
            material: c.material.clone(),
            temperature_C: c.temperature_C,
            strain_rate_per_s: rate,
            rate_source: rate_src.into(),
            group,
            provenance: loaded.provenance.clone(),
            metadata: loaded.metadata.clone(),
            dropped_rows: loaded.dropped_rows,
            crss_MPa: cal.crss(a.modulus.proportional_limit_pa) / 1e6,
            properties: summary,
            reference: c.reference.clone(),
            reference_source: c.reference_source.clone(),
        });
        write_curve_outputs(out, &c.name, &curve, &a)?;
        pb.inc(1);
    }
    pb.finish_and_clear();
    Ok(results)
}

/// The serration map over the curves (type against strain and rate).
fn serration_map(results: &[CurveResult]) -> Vec<Value> {
    let mut map = Vec::new();
    for r in results {
        for (a, b, k) in &r.properties.serrations.segments {
            map.push(json!({"curve": r.name, "strain_rate_per_s": r.strain_rate_per_s, "from_strain": a, "to_strain": b, "type": k}));
        }
    }
    map
}

/// The scene's creep curves with their plots, and Norton's law over their minimum rates
/// (two stresses or more).
fn creep_curves(scene: &Scene, p: &Params, out: &std::path::Path) -> Result<(Vec<Value>, Option<Norton>)> {
    let mut creep = Vec::new();
    let mut norton_pairs = Vec::new();
    for c in &p.creep {
        let path = scene.input_path("tensile.creep.file", &c.file)?;
        let (cc, s, j) = analyse_creep(&path, c)?;
        norton_pairs.push((c.stress_MPa * 1e6, s.min_rate_per_s));
        plot_creep(out, c, &cc, &j)?;
        creep.push(j);
    }
    let norton_fit = if norton_pairs.len() >= 2 { norton(&norton_pairs).ok() } else { None };
    Ok((creep, norton_fit))
}
