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
//! Outputs: `results.json` (`targets` from Tables 2–4; `calibration`, the targets the
//! calibrate and dem stages calibrate the plastic DEM to: with `calibration = "table14"`
//! the means, ranges and rows of Table 14's experiments and its `Numerical` row, with
//! `"tables2-4"` the `targets` again; the Eq. 4 calibration, every curve's properties,
//! per-group mean and spread, the serration map, creep summaries), tables (CSV + Parquet)
//! and plots (PNG + SVG) named in the report.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::analysis::{analyse_curve, AnalysisOptions, CurveAnalysis, CurveSummary};
use super::creep::{norton, CreepCurve};
use super::crss::{CrssCalibration, TAYLOR_RANDOM_FCC};
use super::curve::Curve;
use super::reader::{length_factor, load_curve, strain_factor, time_factor, ColumnSpec, RawTable};
use super::seed_tables::{
    self, derive_targets, CalibrationTargets, Table2Row, Table3Row, Table4Row, Table5Row, Targets,
};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

/// A measured tensile curve in the scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct CurveEntry {
    /// Name (letters, digits, `-`, `_`): used in output file names.
    pub name: String,
    /// File, relative to the project root.
    pub file: String,
    /// Material label.
    #[serde(default)]
    pub material: String,
    /// Test temperature, °C.
    #[serde(default)]
    pub temperature_C: Option<f64>,
    /// Nominal strain rate, 1/s (else measured from the time column).
    #[serde(default)]
    pub strain_rate_per_s: Option<f64>,
    /// Group label for mean/spread (default: material, temperature and rate).
    #[serde(default)]
    pub group: Option<String>,
    /// Literature/source values to compare with: `{ E_GPa = 68.9, uts_MPa = 324.1 }`.
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
    /// Source of `reference`.
    #[serde(default)]
    pub reference_source: String,
    /// Columns and units.
    pub columns: ColumnSpec,
}

/// A creep curve in the scene.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct CreepEntry {
    /// Name.
    pub name: String,
    /// File (time and creep strain columns).
    pub file: String,
    /// Applied stress, MPa.
    pub stress_MPa: f64,
    /// Times at which to report the rate, h.
    #[serde(default)]
    pub rate_at_h: Vec<f64>,
    /// Creep strains to report the time to.
    #[serde(default)]
    pub time_to_strain: Vec<f64>,
    /// Columns and units (`time_col`, `time_unit`, `strain_col`, `strain_unit`).
    pub columns: ColumnSpec,
}

/// `[tensile]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Params {
    /// Seed Table 2 (modulus, proportional limit, CRSS).
    #[serde(default = "d_t2")]
    pub table2: String,
    /// Seed Table 3 (plateau).
    #[serde(default = "d_t3")]
    pub table3: String,
    /// Seed Table 4 (fracture).
    #[serde(default = "d_t4")]
    pub table4: String,
    /// Seed Table 5 (creep, certified vs NETL).
    #[serde(default = "d_t5")]
    pub table5: String,
    /// Seed Table 14 (the seed's DEM and three experiments at 600 °C).
    #[serde(default = "d_t14")]
    pub table14: String,
    /// Which set is the calibration target (`results.json → calibration`).
    #[serde(default)]
    pub calibration: CalibrationChoice,
    /// Rate of the DEM targets, 1/s.
    #[serde(default = "d_rate")]
    pub target_rate_per_s: f64,
    /// Reference single-crystal CRSS, MPa.
    #[serde(default = "d_tau")]
    pub crss_reference_MPa: f64,
    /// Rate of the reference, 1/s.
    #[serde(default = "d_ref_rate")]
    pub crss_reference_rate_per_s: f64,
    /// Polycrystal proportional limit at the reference rate, MPa (default: Table 2).
    #[serde(default)]
    pub reference_proportional_limit_MPa: Option<f64>,
    /// Taylor factor without a micro stage.
    #[serde(default = "d_m")]
    pub taylor_factor_default: f64,
    /// Curve analysis options.
    #[serde(default)]
    pub analysis: AnalysisOptions,
    /// Measured tensile curves.
    #[serde(default)]
    pub curves: Vec<CurveEntry>,
    /// Creep curves.
    #[serde(default)]
    pub creep: Vec<CreepEntry>,
}

fn d_t2() -> String {
    "data/tensile/table2_modulus_crss.csv".into()
}
fn d_t3() -> String {
    "data/tensile/table3_plateau.csv".into()
}
fn d_t4() -> String {
    "data/tensile/table4_fracture.csv".into()
}
fn d_t5() -> String {
    "data/tensile/table5_creep_certified.csv".into()
}
fn d_t14() -> String {
    "data/tensile/table14_dem_validation.csv".into()
}
fn d_rate() -> f64 {
    1.43e-3
}
fn d_tau() -> f64 {
    23.1
}
fn d_ref_rate() -> f64 {
    1.45e-4
}
fn d_m() -> f64 {
    TAYLOR_RANDOM_FCC
}

/// `tensile.calibration`: the set of calibration targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum CalibrationChoice {
    /// The seed's Table 14 experiments (Exp 1–3).
    #[default]
    #[serde(rename = "table14")]
    Table14,
    /// The stage's targets from the seed's Tables 2–4.
    #[serde(rename = "tables2-4")]
    Tables2to4,
}

/// One curve's results in `results.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CurveResult {
    /// Name.
    pub name: String,
    /// File as given in the scene.
    pub file: String,
    /// Material.
    pub material: String,
    /// Temperature, °C.
    pub temperature_C: Option<f64>,
    /// Strain rate used for grouping, 1/s.
    pub strain_rate_per_s: Option<f64>,
    /// `scene`, `measured` or `unknown`.
    pub rate_source: String,
    /// Group label.
    pub group: String,
    /// How strain and stress were read.
    pub provenance: String,
    /// Metadata lines of the file.
    pub metadata: Vec<String>,
    /// Rows dropped for blank/NaN cells.
    pub dropped_rows: usize,
    /// Single-crystal CRSS by Eq. 4, MPa.
    pub crss_MPa: f64,
    /// Properties.
    pub properties: CurveSummary,
    /// Reference values and their source.
    pub reference: BTreeMap<String, f64>,
    /// Source of the references.
    pub reference_source: String,
}

/// Mean and spread of one property over a group.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GroupStat {
    /// Group label.
    pub group: String,
    /// Curves in the group.
    pub n: usize,
    /// Mean strain rate, 1/s.
    pub rate_per_s: Option<f64>,
    /// Property → (mean, sample standard deviation; 0 for one curve).
    pub stats: BTreeMap<String, (f64, f64)>,
}

/// The stage.
pub struct TensileStage;

const DEPS: &[Dep] = &[Dep { stage: "micro", required: false }];

fn check_name(scene: &Scene, key: &str, name: &str) -> Result<()> {
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(scene.error(key, format!("`{name}`: expected letters, digits, '-' or '_' (used in file names)")));
    }
    Ok(())
}

fn check_units(scene: &Scene, key: &str, c: &ColumnSpec) -> Result<()> {
    let checks: [(&str, &Option<String>, fn(&str) -> Option<f64>); 5] = [
        ("strain_unit", &c.strain_unit, strain_factor),
        ("extension_unit", &c.extension_unit, length_factor),
        ("geometry_unit", &c.geometry_unit, length_factor),
        ("time_unit", &c.time_unit, time_factor),
        ("stress_unit", &c.stress_unit, super::reader::stress_factor),
    ];
    for (k, v, f) in checks {
        if let Some(u) = v {
            if f(u).is_none() {
                return Err(scene.error(&format!("{key}.columns.{k}"), format!("unknown unit `{u}`")));
            }
        }
    }
    if let Some(u) = &c.load_unit {
        if super::reader::force_factor(u).is_none() {
            return Err(scene
                .error(&format!("{key}.columns.load_unit"), format!("unknown unit `{u}`; expected N, kN, lbf, kip")));
        }
    }
    Ok(())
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
        let p: Params = scene.section("tensile")?;
        let mut inputs = vec![
            scene.input_path("tensile.table2", &p.table2)?,
            scene.input_path("tensile.table3", &p.table3)?,
            scene.input_path("tensile.table4", &p.table4)?,
            scene.input_path("tensile.table5", &p.table5)?,
        ];
        if p.calibration == CalibrationChoice::Table14 {
            inputs.push(scene.input_path("tensile.table14", &p.table14)?);
        }
        scene.check_range("tensile.target_rate_per_s", p.target_rate_per_s, 1e-9, 1e3, "1/s")?;
        scene.check_range("tensile.crss_reference_MPa", p.crss_reference_MPa, 1e-3, 1e4, "MPa")?;
        scene.check_range("tensile.crss_reference_rate_per_s", p.crss_reference_rate_per_s, 1e-9, 1e3, "1/s")?;
        scene.check_range("tensile.taylor_factor_default", p.taylor_factor_default, 1.0, 5.0, "")?;
        if let Some(s) = p.reference_proportional_limit_MPa {
            scene.check_range("tensile.reference_proportional_limit_MPa", s, 1e-3, 1e5, "MPa")?;
        }
        let a = &p.analysis;
        scene.check_range("tensile.analysis.offset_strain", a.offset_strain, 1e-5, 0.05, "")?;
        scene.check_range("tensile.analysis.fracture_drop", a.fracture_drop, 0.01, 1.0, "")?;
        scene.check_range("tensile.analysis.plateau_theta_MPa", a.plateau_theta_MPa, 0.0, 1e6, "MPa")?;
        scene.check_range("tensile.analysis.theta_half_window", a.theta_half_window, 1e-6, 0.1, "")?;
        scene.check_range("tensile.analysis.modulus.r2_min", a.modulus.r2_min, 0.0, 1.0, "")?;
        scene.check_range("tensile.analysis.serrations.threshold_sigma", a.serrations.threshold_sigma, 0.0, 1e3, "")?;
        if a.modulus.min_points < 3 {
            return Err(scene.error("tensile.analysis.modulus.min_points", "expected at least 3"));
        }
        if a.modulus.toe != "auto" && a.modulus.toe != "none" {
            return Err(
                scene.error("tensile.analysis.modulus.toe", format!("`{}`: expected `auto` or `none`", a.modulus.toe))
            );
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, c) in p.curves.iter().enumerate() {
            let key = format!("tensile.curves[{i}]");
            check_name(scene, &format!("{key}.name"), &c.name)?;
            if !names.insert(c.name.clone()) {
                return Err(scene.error(&format!("{key}.name"), format!("`{}` used twice", c.name)));
            }
            inputs.push(scene.input_path(&format!("{key}.file"), &c.file)?);
            check_units(scene, &key, &c.columns)?;
            if let Some(r) = c.strain_rate_per_s {
                scene.check_range(&format!("{key}.strain_rate_per_s"), r, 1e-12, 1e4, "1/s")?;
            }
        }
        for (i, c) in p.creep.iter().enumerate() {
            let key = format!("tensile.creep[{i}]");
            check_name(scene, &format!("{key}.name"), &c.name)?;
            if !names.insert(c.name.clone()) {
                return Err(scene.error(&format!("{key}.name"), format!("`{}` used twice", c.name)));
            }
            inputs.push(scene.input_path(&format!("{key}.file"), &c.file)?);
            check_units(scene, &key, &c.columns)?;
            scene.check_range(&format!("{key}.stress_MPa"), c.stress_MPa, 1e-3, 1e5, "MPa")?;
            scene.check_each(&format!("{key}.time_to_strain"), c.time_to_strain.iter().copied(), 1e-9, 10.0, "")?;
        }
        Ok(Configured { params: normalise(&p), inputs })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone())
            .map_err(|e| Error::stage("tensile", format!("parameters do not deserialise: {e}")))?;
        let scene = ctx.scene;
        let out = ctx.out_dir.clone();
        let t2 = seed_tables::read_table2(&scene.input_path("tensile.table2", &p.table2)?)?;
        let t3 = seed_tables::read_table3(&scene.input_path("tensile.table3", &p.table3)?)?;
        let t4 = seed_tables::read_table4(&scene.input_path("tensile.table4", &p.table4)?)?;
        let t5 = seed_tables::read_table5(&scene.input_path("tensile.table5", &p.table5)?)?;
        let t14 = match p.calibration {
            CalibrationChoice::Table14 => {
                Some(seed_tables::read_table14(&scene.input_path("tensile.table14", &p.table14)?)?)
            }
            CalibrationChoice::Tables2to4 => None,
        };
        let mut warnings = Vec::new();

        // Taylor factor: micro stage's, else random FCC (or the scene's default).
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
                seed_tables::nearest(&t2, p.crss_reference_rate_per_s, |r| r.rate_per_s)
                    .ok_or_else(|| {
                        scene.error(
                            "tensile.crss_reference_rate_per_s",
                            "no Table 2 row at this rate; give reference_proportional_limit_MPa",
                        )
                    })?
                    .proportional_limit_mpa
            }
        };
        let cal = CrssCalibration::calibrate(
            m,
            m_src,
            p.crss_reference_MPa * 1e6,
            sigma_ref * 1e6,
            p.crss_reference_rate_per_s,
        )?;
        let targets = derive_targets(&t2, &t3, &t4, p.target_rate_per_s, cal.mf)?;
        let calibration = match p.calibration {
            CalibrationChoice::Table14 => seed_tables::calibration_from_table14(&t14.unwrap_or_default(), &p.table14),
            CalibrationChoice::Tables2to4 => seed_tables::calibration_from_targets(
                &targets,
                &t4,
                &format!("{}, {}, {}", p.table2, p.table3, p.table4),
            ),
        };

        // Eq. 4 against Table 2's CRSS column.
        let t2check: Vec<serde_json::Value> = t2
            .iter()
            .map(|r| {
                let tau = r.proportional_limit_mpa / cal.mf;
                serde_json::json!({"strain_rate_per_s": r.rate_per_s, "proportional_limit_MPa": r.proportional_limit_mpa,
                    "crss_eq4_MPa": tau, "crss_table_MPa": r.crss_mpa, "rel_err": (tau - r.crss_mpa) / r.crss_mpa})
            })
            .collect();
        for r in &t2 {
            let tau = r.proportional_limit_mpa / cal.mf;
            if ((tau - r.crss_mpa) / r.crss_mpa).abs() > 0.005 {
                warnings.push(format!(
                    "Table 2 row at {:.2e} /s: σ_P/(M·F) = {:.3}/{:.4} = {:.2} MPa, but the table prints {:.2} MPa; the printed value is inconsistent with Eq. 4 and the other rows (misprint in the seed)",
                    r.rate_per_s, r.proportional_limit_mpa, cal.mf, tau, r.crss_mpa
                ));
            }
        }

        // Measured curves.
        let pb = ctx.progress(p.curves.len() as u64, "curves");
        let mut results = Vec::new();
        let mut analyses = Vec::new();
        for c in &p.curves {
            let path = scene.input_path("tensile.curves.file", &c.file)?;
            let loaded = load_curve(&path, &c.columns)?;
            let curve = Curve::loading_envelope(&loaded.strain, &loaded.stress_pa, loaded.time_s.as_deref())
                .map_err(|e| Error::input(&path, None, None, format!("curve `{}`: {e}", c.name)))?;
            let a = analyse_curve(&curve, &p.analysis)
                .map_err(|e| Error::input(&path, None, None, format!("curve `{}`: {e}", c.name)))?;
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
            write_curve_outputs(&out, &c.name, &curve, &a)?;
            analyses.push(a);
            pb.inc(1);
        }
        pb.finish_and_clear();
        let groups = group_stats(&results);
        write_group_table(&out, &groups)?;
        write_properties_table(&out, &results)?;

        // Serration map over the curves (type vs strain and rate).
        let mut map = Vec::new();
        for r in &results {
            for (a, b, k) in &r.properties.serrations.segments {
                map.push(serde_json::json!({"curve": r.name, "strain_rate_per_s": r.strain_rate_per_s, "from_strain": a, "to_strain": b, "type": k}));
            }
        }
        plot_serration_map(&out, &results)?;
        let sensitivity = rate_sensitivity(&out, &t2, &t3, &results)?;

        // Creep.
        let mut creep = Vec::new();
        let mut norton_pairs = Vec::new();
        for c in &p.creep {
            let path = scene.input_path("tensile.creep.file", &c.file)?;
            let (cc, s, j) = analyse_creep(&path, c)?;
            norton_pairs.push((c.stress_MPa * 1e6, s.min_rate_per_s));
            plot_creep(&out, c, &cc, &j)?;
            creep.push(j);
        }
        let norton_fit = if norton_pairs.len() >= 2 { norton(&norton_pairs).ok() } else { None };
        let table5: Vec<Table5Row> = t5;

        write_json(
            &out.join("results.json"),
            &serde_json::json!({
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

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    (m, sd)
}

fn props_of(r: &CurveResult) -> Vec<(&'static str, Option<f64>)> {
    let p = &r.properties;
    vec![
        ("E_GPa", Some(p.E_GPa)),
        ("proportional_limit_MPa", Some(p.proportional_limit_MPa)),
        ("crss_MPa", Some(r.crss_MPa)),
        ("yield_0p2_MPa", p.yield_0p2_MPa),
        ("uts_MPa", Some(p.uts_MPa)),
        ("uniform_elongation", Some(p.uniform_elongation)),
        ("fracture_stress_MPa", p.fracture_stress_MPa),
        ("fracture_strain", p.fracture_strain),
        ("plateau_stress_MPa", p.plateau_stress_MPa),
        ("plateau_strain_range_percent", p.plateau_strain_range_percent),
    ]
}

/// Mean and spread of every property per group.
pub fn group_stats(results: &[CurveResult]) -> Vec<GroupStat> {
    let mut order: Vec<String> = Vec::new();
    for r in results {
        if !order.contains(&r.group) {
            order.push(r.group.clone());
        }
    }
    order
        .into_iter()
        .map(|g| {
            let members: Vec<&CurveResult> = results.iter().filter(|r| r.group == g).collect();
            let mut stats = BTreeMap::new();
            for (k, _) in props_of(members[0]) {
                let v: Vec<f64> = members
                    .iter()
                    .filter_map(|r| props_of(r).into_iter().find(|x| x.0 == k).and_then(|x| x.1))
                    .collect();
                if !v.is_empty() {
                    stats.insert(k.to_owned(), mean_sd(&v));
                }
            }
            let rates: Vec<f64> = members.iter().filter_map(|r| r.strain_rate_per_s).collect();
            GroupStat {
                group: g,
                n: members.len(),
                rate_per_s: (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64),
                stats,
            }
        })
        .collect()
}

fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn write_properties_table(out: &Path, results: &[CurveResult]) -> Result<()> {
    let col = |f: &dyn Fn(&CurveResult) -> Option<f64>| results.iter().map(|r| opt(f(r))).collect::<Vec<f64>>();
    let t = Table::new()
        .str("curve", results.iter().map(|r| r.name.clone()).collect())
        .str("group", results.iter().map(|r| r.group.clone()).collect())
        .f64("strain_rate_per_s", col(&|r| r.strain_rate_per_s))
        .f64("E_GPa", col(&|r| Some(r.properties.E_GPa)))
        .f64("proportional_limit_MPa", col(&|r| Some(r.properties.proportional_limit_MPa)))
        .f64("r2_max", col(&|r| Some(r.properties.r2_max)))
        .f64("crss_MPa", col(&|r| Some(r.crss_MPa)))
        .f64("yield_0p2_MPa", col(&|r| r.properties.yield_0p2_MPa))
        .f64("uts_MPa", col(&|r| Some(r.properties.uts_MPa)))
        .f64("uniform_elongation", col(&|r| Some(r.properties.uniform_elongation)))
        .f64("fracture_stress_MPa", col(&|r| r.properties.fracture_stress_MPa))
        .f64("fracture_strain", col(&|r| r.properties.fracture_strain))
        .f64("plateau_stress_MPa", col(&|r| r.properties.plateau_stress_MPa))
        .f64("plateau_strain_range_percent", col(&|r| r.properties.plateau_strain_range_percent))
        .f64("km_theta0_MPa", col(&|r| r.properties.km_theta0_MPa))
        .f64("km_saturation_MPa", col(&|r| r.properties.km_saturation_MPa))
        .f64("ro_n", col(&|r| r.properties.ro_n))
        .i64("serration_count", results.iter().map(|r| r.properties.serrations.count as i64).collect())
        .str("serration_type", results.iter().map(|r| r.properties.serrations.kind.clone()).collect());
    write_table(&out.join("properties"), &t)
}

fn write_group_table(out: &Path, groups: &[GroupStat]) -> Result<()> {
    let keys = ["E_GPa", "proportional_limit_MPa", "yield_0p2_MPa", "uts_MPa", "fracture_strain"];
    let mut t = Table::new()
        .str("group", groups.iter().map(|g| g.group.clone()).collect())
        .i64("n", groups.iter().map(|g| g.n as i64).collect())
        .f64("strain_rate_per_s", groups.iter().map(|g| opt(g.rate_per_s)).collect());
    for k in keys {
        t = t
            .f64(&format!("{k}_mean"), groups.iter().map(|g| g.stats.get(k).map_or(f64::NAN, |s| s.0)).collect())
            .f64(&format!("{k}_sd"), groups.iter().map(|g| g.stats.get(k).map_or(f64::NAN, |s| s.1)).collect());
    }
    write_table(&out.join("groups"), &t)
}

fn write_curve_outputs(out: &Path, name: &str, c: &Curve, a: &CurveAnalysis) -> Result<()> {
    let m = &a.modulus;
    let e = m.e_pa;
    let sc = c.shifted(m.strain_shift);
    let mpa = |v: &[f64]| v.iter().map(|x| x / 1e6).collect::<Vec<f64>>();
    // R² curve.
    write_table(
        &out.join(format!("r2_{name}")),
        &Table::new()
            .f64("high_bound_MPa", m.r2_curve.iter().map(|p| p.bound_pa / 1e6).collect())
            .f64("r2", m.r2_curve.iter().map(|p| p.r2).collect())
            .f64("slope_GPa", m.r2_curve.iter().map(|p| p.slope_pa / 1e9).collect()),
    )?;
    Plot::new(&format!("{name}: R² against the high-bound stress (Eq. 3)"), "high-bound stress (MPa)", "R²")
        .with(Series::line(
            "R²",
            m.r2_curve.iter().map(|p| p.bound_pa / 1e6).collect(),
            m.r2_curve.iter().map(|p| p.r2).collect(),
        ))
        .with(Series::points(
            &format!("max R² = {:.5} at {:.1} MPa", m.r2_max, m.proportional_limit_pa / 1e6),
            vec![m.proportional_limit_pa / 1e6],
            vec![m.r2_max],
        ))
        .save(&out.join(format!("r2_{name}")))?;
    // Curve with fitted line, proportional limit, offset yield, UTS, fracture.
    let iu = super::properties::uts_index(&sc.stress);
    let e_pl = m.proportional_limit_pa / e;
    let line_x = vec![0.0, 1.4 * e_pl];
    let mut plot = Plot::new(
        &format!("{name}: engineering stress–strain"),
        "engineering strain (toe-compensated)",
        "engineering stress (MPa)",
    )
    .with(Series::line("measured", sc.strain.clone(), mpa(&sc.stress)))
    .with(Series::thin(
        &format!("E = {:.1} GPa", e / 1e9),
        line_x.clone(),
        line_x.iter().map(|x| e * x / 1e6).collect(),
    ))
    .with(Series::points(
        &format!("proportional limit {:.1} MPa", m.proportional_limit_pa / 1e6),
        vec![m.proportional_limit_strain - m.strain_shift],
        vec![m.proportional_limit_pa / 1e6],
    ));
    if let (Some(sy), Some(ey)) = (a.yield_pa, a.yield_strain) {
        let ox = vec![0.002, ey * 1.1];
        plot = plot
            .with(Series::thin("0.2 % offset line", ox.clone(), ox.iter().map(|x| e * (x - 0.002) / 1e6).collect()))
            .with(Series::points(&format!("0.2 % yield {:.1} MPa", sy / 1e6), vec![ey], vec![sy / 1e6]));
    }
    plot =
        plot.with(Series::points(&format!("UTS {:.1} MPa", a.uts_pa / 1e6), vec![sc.strain[iu]], vec![a.uts_pa / 1e6]));
    if let Some(f) = &a.fracture {
        plot =
            plot.with(Series::points(&format!("fracture ({:.3})", f.strain), vec![f.strain], vec![f.stress_pa / 1e6]));
    }
    plot.save(&out.join(format!("curve_{name}")))?;
    // Inset-like zoom of the elastic region.
    let nz = sc.strain.iter().position(|&x| x > 3.0 * e_pl).unwrap_or(sc.len());
    Plot::new(
        &format!("{name}: elastic region and R² fit"),
        "engineering strain (toe-compensated)",
        "engineering stress (MPa)",
    )
    .with(Series::points("measured", sc.strain[..nz].to_vec(), mpa(&sc.stress[..nz])))
    .with(Series::thin(
        &format!("E = {:.1} GPa", e / 1e9),
        line_x.clone(),
        line_x.iter().map(|x| e * x / 1e6).collect(),
    ))
    .with(Series::points("proportional limit", vec![e_pl], vec![m.proportional_limit_pa / 1e6]))
    .save(&out.join(format!("elastic_{name}")))?;
    // Hardening: θ vs σ with the Kocks–Mecking line, σ vs ε_p with Voce and Ramberg–Osgood.
    if !a.theta.is_empty() {
        let mut p =
            Plot::new(&format!("{name}: hardening rate (Kocks–Mecking)"), "true stress (MPa)", "θ = dσ/dε_p (MPa)")
                .with(Series::points(
                    "θ",
                    a.theta.iter().map(|t| t.stress_pa / 1e6).collect(),
                    a.theta.iter().map(|t| t.theta_pa / 1e6).collect(),
                ));
        if let Some(k) = &a.kocks_mecking {
            let xs = vec![a.theta[0].stress_pa / 1e6, k.saturation_pa / 1e6];
            p = p.with(Series::thin(
                &format!("θ0 = {:.0} MPa, σs = {:.1} MPa", k.theta0_pa / 1e6, k.saturation_pa / 1e6),
                xs.clone(),
                xs.iter().map(|s| k.theta0_pa / 1e6 * (1.0 - s / (k.saturation_pa / 1e6))).collect(),
            ));
        }
        p.save(&out.join(format!("hardening_{name}")))?;
        if let Some((ep0, _)) = a.stage2_plastic_strain {
            let st: Vec<&super::hardening::ThetaSample> = a.theta.iter().filter(|t| t.plastic_strain >= ep0).collect();
            let xs: Vec<f64> = st.iter().map(|t| t.plastic_strain).collect();
            let mut p = Plot::new(
                &format!("{name}: Stage II, true stress against true plastic strain"),
                "true plastic strain",
                "true stress (MPa)",
            )
            .with(Series::points("measured", xs.clone(), st.iter().map(|t| t.stress_pa / 1e6).collect()));
            if let (Some(k), Some(first)) = (&a.kocks_mecking, st.first()) {
                p = p.with(Series::line(
                    "Kocks–Mecking (Voce)",
                    xs.clone(),
                    xs.iter()
                        .map(|x| {
                            (k.saturation_pa
                                - (k.saturation_pa - first.stress_pa)
                                    * (-k.theta0_pa * (x - first.plastic_strain) / k.saturation_pa).exp())
                                / 1e6
                        })
                        .collect(),
                ));
            }
            if let Some(r) = &a.ramberg_osgood {
                p = p.with(Series::thin(
                    &format!("Ramberg–Osgood n = {:.1}", r.n),
                    xs.clone(),
                    xs.iter().map(|x| r.sigma0_pa * (x.max(1e-12) / 0.002).powf(1.0 / r.n) / 1e6).collect(),
                ));
            }
            p.save(&out.join(format!("stage2_{name}")))?;
        }
    }
    // Serrations.
    let s = &a.serrations;
    write_table(
        &out.join(format!("drops_{name}")),
        &Table::new()
            .f64("strain", s.drops.iter().map(|d| d.strain).collect())
            .f64("drop_MPa", s.drops.iter().map(|d| d.drop_pa / 1e6).collect())
            .i64("primary", s.drops.iter().map(|d| d.primary as i64).collect())
            .f64("position", s.drops.iter().map(|d| d.position).collect()),
    )?;
    if !s.drops.is_empty() {
        // Drops of one class (primary or secondary) and their moving average.
        let class = |p: Plot, primary: bool, label: &str, trend: &[(f64, f64)]| -> Plot {
            let d: Vec<_> = s.drops.iter().filter(|d| d.primary == primary).collect();
            if d.is_empty() {
                return p;
            }
            p.with(Series::points(label, d.iter().map(|d| d.strain).collect(), d.iter().map(|d| d.drop_pa / 1e6).collect()))
                .with(Series::line(
                    &format!("{label}, moving average"),
                    trend.iter().map(|x| x.0).collect(),
                    trend.iter().map(|x| x.1 / 1e6).collect(),
                ))
        };
        let p = Plot::new(&format!("{name}: stress drops ({})", s.kind), "engineering strain", "Δσ_drop (MPa)");
        let p = class(p, true, "primary", &s.trend_primary);
        let p = class(p, false, "secondary", &s.trend_secondary);
        p.save(&out.join(format!("serrations_{name}")))?;
    }
    Ok(())
}

fn plot_serration_map(out: &Path, results: &[CurveResult]) -> Result<()> {
    let kinds = ["A", "B", "C", "A+B", "C+B"];
    let mut p = Plot::new(
        "Serration map: type against strain and strain rate",
        "engineering strain",
        "log10 strain rate (1/s)",
    );
    let mut any = false;
    for k in kinds {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for r in results {
            let Some(rate) = r.strain_rate_per_s else { continue };
            for (a, b, kind) in &r.properties.serrations.segments {
                if kind == k {
                    for i in 0..=10 {
                        xs.push(a + (b - a) * i as f64 / 10.0);
                        ys.push(rate.log10());
                    }
                }
            }
        }
        if !xs.is_empty() {
            any = true;
            p = p.with(Series::points(&format!("Type {k}"), xs, ys));
        }
    }
    if any {
        p.save(&out.join("serration_map"))?;
    }
    Ok(())
}

fn log_slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    if lx.len() < 2 {
        return None;
    }
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxx: f64 = lx.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Strain-rate sensitivity m = d ln σ / d ln ε̇ of the seed's tables, and the plot of
/// the seed's and the measured curves' strengths against rate (Figures 14, 16).
fn rate_sensitivity(
    out: &Path,
    t2: &[Table2Row],
    t3: &[Table3Row],
    results: &[CurveResult],
) -> Result<serde_json::Value> {
    let r2: Vec<f64> = t2.iter().map(|r| r.rate_per_s).collect();
    let r3: Vec<f64> = t3.iter().map(|r| r.rate_per_s).collect();
    let m_pl = log_slope(&r2, &t2.iter().map(|r| r.proportional_limit_mpa).collect::<Vec<_>>());
    let m_e = log_slope(&r2, &t2.iter().map(|r| r.e_gpa).collect::<Vec<_>>());
    let m_plat = log_slope(&r3, &t3.iter().map(|r| r.plateau_stress_mpa).collect::<Vec<_>>());
    let mut p = Plot::new(
        "Strain-rate sensitivity (seed Tables 2–3; measured curves)",
        "log10 strain rate (1/s)",
        "stress (MPa)",
    )
    .with(Series::line(
        "proportional limit (Table 2)",
        r2.iter().map(|r| r.log10()).collect(),
        t2.iter().map(|r| r.proportional_limit_mpa).collect(),
    ))
    .with(Series::line(
        "plateau stress (Table 3)",
        r3.iter().map(|r| r.log10()).collect(),
        t3.iter().map(|r| r.plateau_stress_mpa).collect(),
    ));
    let with_rate: Vec<&CurveResult> = results.iter().filter(|r| r.strain_rate_per_s.is_some()).collect();
    if !with_rate.is_empty() {
        p = p
            .with(Series::points(
                "measured curves: proportional limit",
                with_rate.iter().map(|r| r.strain_rate_per_s.unwrap_or(1.0).log10()).collect(),
                with_rate.iter().map(|r| r.properties.proportional_limit_MPa).collect(),
            ))
            .with(Series::points(
                "measured curves: 0.2 % yield",
                with_rate.iter().map(|r| r.strain_rate_per_s.unwrap_or(1.0).log10()).collect(),
                with_rate.iter().map(|r| opt(r.properties.yield_0p2_MPa)).collect(),
            ));
    }
    p.save(&out.join("rate_sensitivity"))?;
    Ok(serde_json::json!({"m_proportional_limit": m_pl, "m_E": m_e, "m_plateau": m_plat}))
}

fn analyse_creep(path: &Path, c: &CreepEntry) -> Result<(CreepCurve, super::creep::CreepSummary, serde_json::Value)> {
    let t = RawTable::read(path, c.columns.separator.as_deref())?;
    let tc = c
        .columns
        .time_col
        .as_deref()
        .ok_or_else(|| Error::input(path, None, None, "creep curve: set columns.time_col"))?;
    let ec = c
        .columns
        .strain_col
        .as_deref()
        .ok_or_else(|| Error::input(path, None, None, "creep curve: set columns.strain_col"))?;
    let ti = t.column_index(tc)?;
    let ei = t.column_index(ec)?;
    let tu = c.columns.time_unit.as_deref().and_then(time_factor).ok_or_else(|| {
        Error::input(
            path,
            t.header_line,
            Some(tc),
            "time unit not declared or unknown: set columns.time_unit = s|min|h",
        )
    })?;
    let eu = c.columns.strain_unit.as_deref().and_then(strain_factor).ok_or_else(|| {
        Error::input(
            path,
            t.header_line,
            Some(ec),
            "strain unit not declared or unknown: set columns.strain_unit = fraction|percent",
        )
    })?;
    let (tv, ev) = (t.values(ti)?, t.values(ei)?);
    let (mut ts, mut es) = (Vec::new(), Vec::new());
    for (a, b) in tv.iter().zip(&ev) {
        if let (Some(a), Some(b)) = (a, b) {
            ts.push(a * tu);
            es.push(b * eu);
        }
    }
    let cc = CreepCurve::new(ts, es)
        .map_err(|e| Error::input(path, None, None, format!("creep curve `{}`: {e}", c.name)))?;
    let s = cc.summary().map_err(|e| Error::input(path, None, None, format!("creep curve `{}`: {e}", c.name)))?;
    let h = 3600.0;
    let rates: Vec<serde_json::Value> = c
        .rate_at_h
        .iter()
        .map(|&th| {
            let r = cc.rate_at(th * h, &s);
            serde_json::json!({"time_h": th, "rate_per_h": r.rate_per_s * h, "extrapolated": r.extrapolated})
        })
        .collect();
    let mut times = Vec::new();
    for &e in &c.time_to_strain {
        let r = cc.time_to(e, &s)?;
        times.push(serde_json::json!({"strain": e, "time_h": r.time_s / h, "extrapolated": r.extrapolated}));
    }
    let j = serde_json::json!({
        "name": c.name, "file": c.file, "stress_MPa": c.stress_MPa,
        "min_rate_per_h": s.min_rate_per_s * h, "min_rate_time_h": s.min_rate_time_s / h,
        "steady_rate_per_h": s.steady_rate_per_s * h, "steady_range_h": [s.steady_range_s.0 / h, s.steady_range_s.1 / h],
        "rate_at": rates, "time_to_strain": times,
    });
    Ok((cc, s, j))
}

fn plot_creep(out: &Path, c: &CreepEntry, cc: &CreepCurve, j: &serde_json::Value) -> Result<()> {
    let h = 3600.0;
    let mut p = Plot::new(&format!("{}: creep curve at {} MPa", c.name, c.stress_MPa), "time (h)", "creep strain (%)")
        .with(Series::line(
            "measured",
            cc.time_s.iter().map(|t| t / h).collect(),
            cc.strain.iter().map(|e| 100.0 * e).collect(),
        ));
    if let Some(tt) = j["time_to_strain"].as_array() {
        let (mut xs, mut ys, mut xe, mut ye) = (vec![], vec![], vec![], vec![]);
        for t in tt {
            let (x, y) = (t["time_h"].as_f64().unwrap_or(f64::NAN), 100.0 * t["strain"].as_f64().unwrap_or(f64::NAN));
            if t["extrapolated"].as_bool().unwrap_or(false) {
                xe.push(x);
                ye.push(y);
            } else {
                xs.push(x);
                ys.push(y);
            }
        }
        if !xs.is_empty() {
            p = p.with(Series::points("time to strain", xs, ys));
        }
        if !xe.is_empty() {
            p = p.with(Series::points("time to strain (extrapolated)", xe, ye));
        }
    }
    p.save(&out.join(format!("creep_{}", c.name)))
}

fn f(x: f64) -> String {
    fmt_sig(x, 4)
}
fn f4(x: f64) -> String {
    fmt_sig(x, 4)
}
fn fo(x: Option<f64>) -> String {
    x.map_or("—".into(), f)
}

/// The calibration targets beside the Tables 2–4 targets (and the seed's own DEM row).
fn calibration_blocks(c: &CalibrationTargets, t: &Targets) -> Vec<Block> {
    let range = |r: Option<[f64; 2]>, k: f64| r.map_or("—".into(), |[a, b]| format!("{}–{}", f(a * k), f(b * k)));
    let num = c.numerical.as_ref();
    let rows = vec![
        ("E (GPa)", c.E_GPa, c.spread.E_GPa, 1.0, Some(t.E_GPa), num.map(|n| n.E_GPa)),
        ("0.2 % yield (MPa)", c.yield_0p2_MPa, c.spread.yield_0p2_MPa, 1.0, Some(t.yield_0p2_MPa), num.map(|n| n.yield_0p2_MPa)),
        ("UTS (MPa)", c.uts_MPa, c.spread.uts_MPa, 1.0, Some(t.uts_MPa), num.map(|n| n.uts_MPa)),
        ("strain to failure (%)", c.failure_strain.map(|x| 100.0 * x), c.spread.failure_strain, 100.0, Some(100.0 * t.failure_strain), num.map(|n| 100.0 * n.failure_strain)),
        ("proportional limit (MPa)", c.proportional_limit_MPa, None, 1.0, Some(t.proportional_limit_MPa), None),
    ];
    let n_exp = c.experiments.len();
    vec![
        Block::Heading(format!("Calibration targets of the plastic DEM ({})", c.source)),
        Block::Text(format!(
            "The calibrate and dem stages calibrate to these ({}{}); the Tables 2–4 targets above are the second, independent comparison (scene key tensile.calibration = \"table14\" or \"tables2-4\").",
            c.file,
            if n_exp > 0 { format!(", mean of {n_exp} experiments") } else { String::new() }
        )),
        Block::Table {
            caption: format!("Calibration targets ({}) beside the Tables 2–4 targets at ε̇ = {:.2e} /s", c.source, t.strain_rate_per_s),
            header: ["quantity", "calibration target", "range", "Tables 2–4", "seed DEM (Table 14, Numerical)"].map(String::from).to_vec(),
            rows: rows
                .into_iter()
                .map(|(name, val, sp, k, t24, dem)| vec![name.to_owned(), fo(val), range(sp, k), fo(t24), fo(dem)])
                .collect(),
        },
    ]
}

/// Build the report section from `results.json` and the plots in `dir`.
pub fn report_blocks(dir: &Path) -> Result<Vec<Block>> {
    let v: serde_json::Value = read_json(&dir.join("results.json"))?;
    let mut b = Vec::new();
    let targets: Targets = serde_json::from_value(v["targets"].clone())
        .map_err(|e| Error::input(dir.join("results.json"), None, Some("targets"), e.to_string()))?;
    let cal: CrssCalibration = serde_json::from_value(v["crss_calibration"].clone())
        .map_err(|e| Error::input(dir.join("results.json"), None, Some("crss_calibration"), e.to_string()))?;
    b.push(Block::Heading("DEM targets at 600 °C (from the seed's Tables 2–4)".into()));
    let src = &v["targets_source"];
    b.push(Block::Table {
        caption: format!("Targets at ε̇ = {:.2e} /s", targets.strain_rate_per_s),
        header: vec!["target".into(), "value".into(), "derived from".into()],
        rows: vec![
            vec!["E_GPa".into(), f(targets.E_GPa), src["E_GPa"].as_str().unwrap_or("").into()],
            vec![
                "proportional_limit_MPa".into(),
                f(targets.proportional_limit_MPa),
                src["proportional_limit_MPa"].as_str().unwrap_or("").into(),
            ],
            vec!["crss_MPa".into(), f(targets.crss_MPa), src["crss_MPa"].as_str().unwrap_or("").into()],
            vec!["yield_0p2_MPa".into(), f(targets.yield_0p2_MPa), src["yield_0p2_MPa"].as_str().unwrap_or("").into()],
            vec!["uts_MPa".into(), f(targets.uts_MPa), src["uts_MPa"].as_str().unwrap_or("").into()],
            vec![
                "failure_strain".into(),
                f(targets.failure_strain),
                src["failure_strain"].as_str().unwrap_or("").into(),
            ],
        ],
    });
    b.push(Block::Warning(
        "The seed tabulates no UTS at 600 °C: the UTS target is Table 4's fracture stress, a lower bound of the UTS."
            .into(),
    ));
    if let Some(c) = v.get("calibration").filter(|c| !c.is_null()) {
        let c: CalibrationTargets = serde_json::from_value(c.clone())
            .map_err(|e| Error::input(dir.join("results.json"), None, Some("calibration"), e.to_string()))?;
        b.extend(calibration_blocks(&c, &targets));
    }
    b.push(Block::Heading("CRSS by Eq. 4".into()));
    b.push(Block::Text(format!(
        "M = {} ({}), M·F = σ_P,ref/τ_ref = {:.2}/{:.1} = {:.3}, F = {:.3}; reference rate {:.2e} /s.",
        f(cal.taylor_factor),
        cal.taylor_source,
        cal.sigma_p_ref_pa / 1e6,
        cal.tau_ref_pa / 1e6,
        cal.mf,
        cal.strengthening_factor,
        cal.rate_ref_per_s
    )));
    let mut rows = vec![Comparison::new("M·F", "", cal.mf, Some(9.04), "seed section 2.1.6.3")];
    for r in v["seed_table2_check"].as_array().into_iter().flatten() {
        rows.push(Comparison::new(
            &format!("CRSS at {:.2e} /s", r["strain_rate_per_s"].as_f64().unwrap_or(f64::NAN)),
            "MPa",
            r["crss_eq4_MPa"].as_f64().unwrap_or(f64::NAN),
            r["crss_table_MPa"].as_f64(),
            "seed Table 2",
        ));
    }
    b.push(Block::Comparisons {
        caption: "Eq. 4 on Table 2's proportional limits against Table 2's CRSS column".into(),
        rows,
    });
    for w in v["warnings"].as_array().into_iter().flatten() {
        b.push(Block::Warning(w.as_str().unwrap_or("").into()));
    }
    if let Some(rs) = v.get("rate_sensitivity") {
        b.push(Block::Text(format!(
            "Strain-rate sensitivity of the seed's data, m = d ln σ/d ln ε̇: proportional limit {}, plateau stress {} (negative: the PLC regime), E {}.",
            fo(rs["m_proportional_limit"].as_f64()),
            fo(rs["m_plateau"].as_f64()),
            fo(rs["m_E"].as_f64())
        )));
    }
    if dir.join("rate_sensitivity.png").exists() {
        b.push(Block::Image {
            path: "rate_sensitivity.png".into(),
            caption: "Strength against strain rate (Figures 14a, 16)".into(),
        });
    }
    // Seed tables.
    let seed = &v["seed"];
    let t3: Vec<Table3Row> = serde_json::from_value(seed["table3"].clone()).unwrap_or_default();
    let t4: Vec<Table4Row> = serde_json::from_value(seed["table4"].clone()).unwrap_or_default();
    b.push(Block::Table {
        caption: "Seed Table 3: Stage-I plateau (reference values)".into(),
        header: vec!["rate (1/s)".into(), "σ_plateau (MPa)".into(), "Δε_plateau (%)".into()],
        rows: t3
            .iter()
            .map(|r| vec![format!("{:.2e}", r.rate_per_s), f(r.plateau_stress_mpa), f(r.plateau_range_percent)])
            .collect(),
    });
    b.push(Block::Table {
        caption: "Seed Table 4: fracture (reference values)".into(),
        header: vec![
            "rate (1/s)".into(),
            "fracture stress (MPa)".into(),
            "fracture strain".into(),
            "reduction of area".into(),
        ],
        rows: t4
            .iter()
            .map(|r| {
                vec![
                    format!("{:.2e}", r.rate_per_s),
                    f(r.fracture_stress_mpa),
                    f(r.fracture_strain),
                    f(r.reduction_of_area),
                ]
            })
            .collect(),
    });
    let mut rates4: Vec<f64> = t4.iter().map(|r| r.rate_per_s).collect();
    rates4.sort_by(|a, b| a.total_cmp(b));
    rates4.dedup();
    b.push(Block::Table {
        caption: "Seed Table 4 per rate: mean ± sample standard deviation of the three specimens".into(),
        header: vec![
            "rate (1/s)".into(),
            "n".into(),
            "fracture stress (MPa)".into(),
            "fracture strain".into(),
            "reduction of area".into(),
        ],
        rows: rates4
            .iter()
            .map(|&r| {
                let g: Vec<&Table4Row> = t4.iter().filter(|x| x.rate_per_s == r).collect();
                let ms = |f: &dyn Fn(&Table4Row) -> f64| {
                    let (m, s) = mean_sd(&g.iter().map(|x| f(x)).collect::<Vec<_>>());
                    format!("{} ± {}", f4(m), fmt_sig(s, 2))
                };
                vec![
                    format!("{r:.2e}"),
                    g.len().to_string(),
                    ms(&|x| x.fracture_stress_mpa),
                    ms(&|x| x.fracture_strain),
                    ms(&|x| x.reduction_of_area),
                ]
            })
            .collect(),
    });
    // Curves.
    let curves: Vec<CurveResult> = serde_json::from_value(v["curves"].clone()).unwrap_or_default();
    if !curves.is_empty() {
        b.push(Block::Heading("Measured curves".into()));
        b.push(Block::Table {
            caption: "Properties per curve (E and proportional limit by the R² procedure; CRSS by Eq. 4 with the calibration above)".into(),
            header: [
                "curve", "rate (1/s)", "E (GPa)", "σ_P (MPa)", "R²max", "CRSS (MPa)", "σ0.2 (MPa)", "UTS (MPa)", "e_u", "σ_f (MPa)", "e_f",
                "σ_plateau (MPa)", "Δε_plateau (%)", "serrations",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows: curves
                .iter()
                .map(|r| {
                    let p = &r.properties;
                    vec![
                        r.name.clone(),
                        r.strain_rate_per_s.map_or("—".into(), |x| format!("{x:.2e}")),
                        f(p.E_GPa),
                        f(p.proportional_limit_MPa),
                        format!("{:.5}", p.r2_max),
                        f(r.crss_MPa),
                        fo(p.yield_0p2_MPa),
                        f(p.uts_MPa),
                        f(p.uniform_elongation),
                        fo(p.fracture_stress_MPa),
                        fo(p.fracture_strain),
                        fo(p.plateau_stress_MPa),
                        fo(p.plateau_strain_range_percent),
                        format!("{} ({})", p.serrations.count, p.serrations.kind),
                    ]
                })
                .collect(),
        });
        let mut cmp = Vec::new();
        for r in &curves {
            for (k, refv) in &r.reference {
                let val = props_of(r).into_iter().find(|x| x.0 == k).and_then(|x| x.1);
                if let Some(val) = val {
                    let unit = if k.ends_with("_GPa") {
                        "GPa"
                    } else if k.ends_with("_MPa") {
                        "MPa"
                    } else {
                        ""
                    };
                    cmp.push(Comparison::new(&format!("{}: {k}", r.name), unit, val, Some(*refv), &r.reference_source));
                }
            }
        }
        if !cmp.is_empty() {
            b.push(Block::Comparisons {
                caption: "Measured curves against their source notes and handbook values".into(),
                rows: cmp,
            });
        }
        let groups: Vec<GroupStat> = serde_json::from_value(v["groups"].clone()).unwrap_or_default();
        let keys = ["E_GPa", "proportional_limit_MPa", "yield_0p2_MPa", "uts_MPa", "fracture_strain"];
        b.push(Block::Table {
            caption: "Mean ± sample standard deviation per group (rate, material, temperature)".into(),
            header: std::iter::once("group".to_string())
                .chain(std::iter::once("n".into()))
                .chain(keys.iter().map(|s| s.to_string()))
                .collect(),
            rows: groups
                .iter()
                .map(|g| {
                    let mut row = vec![g.group.clone(), g.n.to_string()];
                    for k in keys {
                        row.push(g.stats.get(k).map_or("—".into(), |(m, s)| format!("{} ± {}", f(*m), fmt_sig(*s, 2))));
                    }
                    row
                })
                .collect(),
        });
        b.push(Block::Table {
            caption:
                "Stage-II hardening: Kocks–Mecking (θ = θ0(1 − σ/σs)) beside Ramberg–Osgood (ε = σ/E + 0.002(σ/σ0)^n)"
                    .into(),
            header: [
                "curve",
                "θ0 (MPa)",
                "σs (MPa)",
                "R² θ(σ)",
                "RMS Voce (MPa)",
                "n",
                "σ0 (MPa)",
                "RMS R–O (MPa)",
                "notes",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows: curves
                .iter()
                .map(|r| {
                    let p = &r.properties;
                    vec![
                        r.name.clone(),
                        fo(p.km_theta0_MPa),
                        fo(p.km_saturation_MPa),
                        fo(p.km_r2),
                        fo(p.km_rms_MPa),
                        fo(p.ro_n),
                        fo(p.ro_sigma0_MPa),
                        fo(p.ro_rms_MPa),
                        p.hardening_notes.join("; "),
                    ]
                })
                .collect(),
        });
        for r in &curves {
            b.push(Block::Heading(format!("{} — {}", r.name, r.material)));
            b.push(Block::Text(format!(
                "{}; {} points in the loading envelope ({} removed as unloading/duplicates, {} unloading segment(s)); toe/preload shift {:.2e}; rate {} ({}).",
                r.provenance,
                r.properties.points,
                r.properties.removed_points,
                r.properties.unloading_segments,
                r.properties.strain_shift,
                r.strain_rate_per_s.map_or("—".into(), |x| format!("{x:.2e} /s")),
                r.rate_source
            )));
            for (stem, cap) in [
                ("curve", "stress–strain curve with the fitted line, proportional limit, 0.2 % offset yield, UTS and fracture"),
                ("elastic", "elastic region and the R² fit"),
                ("r2", "R² against the high-bound stress (Figure 12)"),
                ("hardening", "hardening rate against stress with the Kocks–Mecking line"),
                ("stage2", "Stage II: Kocks–Mecking (Voce) and Ramberg–Osgood (Figure 15)"),
                ("serrations", "stress drops and their moving averages (Figure 18)"),
            ] {
                let pth = format!("{stem}_{}.png", r.name);
                if dir.join(&pth).exists() {
                    b.push(Block::Image { path: pth.into(), caption: format!("{}: {cap}", r.name) });
                }
            }
        }
        if dir.join("serration_map.png").exists() {
            b.push(Block::Image { path: "serration_map.png".into(), caption: "Serration map (Figure 17b)".into() });
        }
    }
    // Creep.
    if let Some(cs) = v["creep"].as_array().filter(|a| !a.is_empty()) {
        b.push(Block::Heading("Creep".into()));
        let t5: Vec<Table5Row> = serde_json::from_value(seed["table5"].clone()).unwrap_or_default();
        let find = |k: &str| t5.iter().find(|r| r.property == k);
        for c in cs {
            let name = c["name"].as_str().unwrap_or("");
            b.push(Block::Text(format!(
                "{name} at {} MPa: minimum creep rate {} /h at {} h, steady-state rate {} /h.",
                fo(c["stress_MPa"].as_f64()),
                fo(c["min_rate_per_h"].as_f64()),
                fo(c["min_rate_time_h"].as_f64()),
                fo(c["steady_rate_per_h"].as_f64())
            )));
            let mut rows = Vec::new();
            for r in c["rate_at"].as_array().into_iter().flatten() {
                let th = r["time_h"].as_f64().unwrap_or(f64::NAN);
                let val = r["rate_per_h"].as_f64().unwrap_or(f64::NAN);
                let refv =
                    if (th - 400.0).abs() < 1e-9 { find("creep_rate_400h").map(|x| x.netl / 100.0) } else { None };
                let ex = if r["extrapolated"].as_bool().unwrap_or(false) { " (extrapolated)" } else { "" };
                rows.push(Comparison::new(
                    &format!("creep rate at {th} h{ex}"),
                    "1/h",
                    val,
                    refv,
                    "seed Table 5, NETL (printed %/h)",
                ));
            }
            for r in c["time_to_strain"].as_array().into_iter().flatten() {
                let e = r["strain"].as_f64().unwrap_or(f64::NAN);
                let val = r["time_h"].as_f64().unwrap_or(f64::NAN);
                let key = if (e - 0.02).abs() < 1e-12 {
                    "time_to_2pct"
                } else if (e - 0.04).abs() < 1e-12 {
                    "time_to_4pct"
                } else {
                    ""
                };
                let ex = if r["extrapolated"].as_bool().unwrap_or(false) { " (extrapolated)" } else { "" };
                rows.push(Comparison::new(
                    &format!("time to {}% creep strain{ex}", fmt_sig(100.0 * e, 3)),
                    "h",
                    val,
                    find(key).map(|x| x.netl),
                    "seed Table 5, NETL",
                ));
            }
            b.push(Block::Comparisons { caption: format!("{name}: creep summary against Table 5"), rows });
            let pth = format!("creep_{name}.png");
            if dir.join(&pth).exists() {
                b.push(Block::Image { path: pth.into(), caption: format!("{name}: creep curve (Figure 21a)") });
            }
        }
        match v["norton"].as_object() {
            Some(n) => b.push(Block::Comparisons {
                caption: "Norton exponent from the creep curves' minimum rates".into(),
                rows: vec![Comparison::new("n", "", n["n"].as_f64().unwrap_or(f64::NAN), Some(6.0), "seed section 2.1.9, Figure 21b")],
            }),
            None => b.push(Block::Text(
                "Norton exponent: the scene's creep curves cover fewer than two stresses; the seed reads n ≈ 6 from Figure 21b (data not tabulated).".into(),
            )),
        }
        b.push(Block::Table {
            caption: "Seed Table 5: certified creep properties (Gould and Loveday 1990) and NETL results".into(),
            header: vec!["property".into(), "unit (as printed)".into(), "certified".into(), "S".into(), "NETL".into()],
            rows: t5
                .iter()
                .map(|r| {
                    vec![
                        r.property.clone(),
                        r.unit.clone(),
                        f(r.certified),
                        f(r.std_dev),
                        format!("{}{}", f(r.netl), if r.extrapolated { " (extrapolated)" } else { "" }),
                    ]
                })
                .collect(),
        });
    }
    Ok(b)
}
