//! `[tensile]` parameters: the measured and creep curves of the scene, the seed tables,
//! the calibration choice, their defaults and the checks of a scene's values.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::names;
use crate::pipeline::Scene;
use crate::tensile::analysis::AnalysisOptions;
use crate::tensile::crss::TAYLOR_RANDOM_FCC;
use crate::tensile::modulus::TOE_MODES;
use crate::tensile::reader::{ColumnSpec, FORCE_UNITS, LENGTH_UNITS, STRAIN_UNITS, STRESS_UNITS, TIME_UNITS};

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
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct Params {
    /// Seed Table 2 (modulus, proportional limit, CRSS).
    pub table2: String,
    /// Seed Table 3 (plateau).
    pub table3: String,
    /// Seed Table 4 (fracture).
    pub table4: String,
    /// Seed Table 5 (creep, certified vs NETL).
    pub table5: String,
    /// Seed Table 14 (the seed's DEM and three experiments at 600 °C).
    pub table14: String,
    /// Which set is the calibration target (`results.json → calibration`).
    pub calibration: CalibrationChoice,
    /// Rate of the DEM targets, 1/s.
    pub target_rate_per_s: f64,
    /// Reference single-crystal CRSS, MPa.
    pub crss_reference_MPa: f64,
    /// Rate of the reference, 1/s.
    pub crss_reference_rate_per_s: f64,
    /// Polycrystal proportional limit at the reference rate, MPa (default: Table 2).
    pub reference_proportional_limit_MPa: Option<f64>,
    /// Taylor factor without a micro stage.
    pub taylor_factor_default: f64,
    /// Curve analysis options.
    pub analysis: AnalysisOptions,
    /// Measured tensile curves.
    pub curves: Vec<CurveEntry>,
    /// Creep curves.
    pub creep: Vec<CreepEntry>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            table2: "data/tensile/table2_modulus_crss.csv".into(),
            table3: "data/tensile/table3_plateau.csv".into(),
            table4: "data/tensile/table4_fracture.csv".into(),
            table5: "data/tensile/table5_creep_certified.csv".into(),
            table14: "data/tensile/table14_dem_validation.csv".into(),
            calibration: CalibrationChoice::Table14,
            target_rate_per_s: 1.43e-3,
            crss_reference_MPa: 23.1,
            crss_reference_rate_per_s: 1.45e-4,
            reference_proportional_limit_MPa: None,
            taylor_factor_default: TAYLOR_RANDOM_FCC,
            analysis: AnalysisOptions::default(),
            curves: Vec::new(),
            creep: Vec::new(),
        }
    }
}

/// `tensile.calibration`: the set of calibration targets (names as in
/// [`CalibrationChoice::NAMES`], matched by [`crate::names`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum CalibrationChoice {
    /// The seed's Table 14 experiments (Exp 1–3).
    #[default]
    #[serde(rename = "table14")]
    Table14,
    /// The stage's targets from the seed's Tables 2–4.
    #[serde(rename = "tables2-4")]
    Tables2to4,
}

impl CalibrationChoice {
    /// The scene's names.
    pub const NAMES: &'static [(&'static str, CalibrationChoice)] =
        &[("table14", CalibrationChoice::Table14), ("tables2-4", CalibrationChoice::Tables2to4)];
}

impl<'de> Deserialize<'de> for CalibrationChoice {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        names::deserialize(d, "calibration source", Self::NAMES)
    }
}

fn check_name(scene: &Scene, key: &str, name: &str) -> Result<()> {
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(scene.error(key, format!("`{name}`: expected letters, digits, '-' or '_' (used in file names)")));
    }
    Ok(())
}

fn check_units(scene: &Scene, key: &str, c: &ColumnSpec) -> Result<()> {
    let checks: [(&str, &Option<String>, &[(&str, f64)]); 6] = [
        ("strain_unit", &c.strain_unit, STRAIN_UNITS),
        ("extension_unit", &c.extension_unit, LENGTH_UNITS),
        ("geometry_unit", &c.geometry_unit, LENGTH_UNITS),
        ("time_unit", &c.time_unit, TIME_UNITS),
        ("stress_unit", &c.stress_unit, STRESS_UNITS),
        ("load_unit", &c.load_unit, FORCE_UNITS),
    ];
    for (k, v, units) in checks {
        if let Some(u) = v {
            names::pick("unit", u, units).map_err(|e| scene.error(&format!("{key}.columns.{k}"), e.to_string()))?;
        }
    }
    Ok(())
}

/// Check the scene's values, naming the key of the first one out of range, and return
/// the stage's input files (the seed tables, Table 14 when it is the calibration source,
/// every curve's file); a mode written in another case (`toe = "Auto"`) is stored as
/// the stage spells it.
pub(super) fn validate(scene: &Scene, p: &mut Params) -> Result<Vec<PathBuf>> {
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
    p.analysis.modulus.toe = names::resolve("toe handling", &p.analysis.modulus.toe, TOE_MODES)
        .map_err(|e| scene.error("tensile.analysis.modulus.toe", e.to_string()))?
        .to_owned();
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
    Ok(inputs)
}
