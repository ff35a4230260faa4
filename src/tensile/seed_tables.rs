//! The seed's Tables 2–6 and 14 (Nimonic 75 at 600 °C), shipped as CSV in `data/tensile/`
//! (see `data/tensile/SOURCE.md`), and the DEM targets derived from them.
//!
//! Targets at the target strain rate ε̇* (scene key `target_rate_per_s`; each table's row
//! at the nearest rate, within a factor 1.25, is used; Table 4 rows at that rate are
//! averaged):
//!
//! | target | from |
//! |---|---|
//! | `E_GPa` | Table 2, Young's modulus |
//! | `proportional_limit_MPa` | Table 2, proportional limit |
//! | `crss_MPa` | Eq. 4 on Table 2's proportional limit, τ = σ_P/(M·F) |
//! | `yield_0p2_MPa` | Table 3, plateau stress: the Stage-I plateau follows the initial yield immediately and spans 0.3–0.7 % plastic strain, so it contains the 0.2 % offset point; σ_0.2 = σ_plateau |
//! | `uts_MPa` | Table 4, mean fracture stress: the seed tabulates no UTS at 600 °C; the largest stress it gives is the fracture stress, a lower bound of the UTS (flagged in the report) |
//! | `failure_strain` | Table 4, mean fracture strain |
//! | `strain_rate_per_s` | ε̇* |
//!
//! Table 14 (the seed's DEM validation: its DEM model, row `Numerical`, and three
//! experiments `Exp 1–3` at 600 °C) gives the calibration targets of the plastic DEM by
//! default ([`calibration_from_table14`]: the experiments' means and ranges, the strain to
//! failure converted from percent to a fraction; Table 14 has no proportional limit); the
//! Tables 2–4 targets above can be chosen instead ([`calibration_from_targets`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::reader::RawTable;
use crate::error::{Error, Result};

/// Read a numeric column by exact name.
fn col(t: &RawTable, name: &str) -> Result<Vec<f64>> {
    let i = t.column_index(name)?;
    t.values(i)?
        .into_iter()
        .zip(&t.lines)
        .map(|(v, &l)| v.ok_or_else(|| Error::input(&t.file, Some(l), Some(name), "empty cell in a reference table")))
        .collect()
}

/// Table 2 row.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Table2Row {
    /// Strain rate, 1/s.
    pub rate_per_s: f64,
    /// Young's modulus, GPa.
    pub e_gpa: f64,
    /// Proportional limit, MPa.
    pub proportional_limit_mpa: f64,
    /// Single-crystal CRSS, MPa.
    pub crss_mpa: f64,
}

/// Table 3 row.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Table3Row {
    /// Strain rate, 1/s.
    pub rate_per_s: f64,
    /// Plateau stress, MPa.
    pub plateau_stress_mpa: f64,
    /// Plateau strain range, %.
    pub plateau_range_percent: f64,
}

/// Table 4 row.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Table4Row {
    /// Strain rate, 1/s.
    pub rate_per_s: f64,
    /// Fracture stress, MPa.
    pub fracture_stress_mpa: f64,
    /// Fracture strain.
    pub fracture_strain: f64,
    /// Reduction of area.
    pub reduction_of_area: f64,
}

/// Table 5 row (as printed; the creep rate row is in %/h, see SOURCE.md).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Table5Row {
    /// Property key.
    pub property: String,
    /// Unit.
    pub unit: String,
    /// Certified value (Gould and Loveday 1990).
    pub certified: f64,
    /// Standard deviation S.
    pub std_dev: f64,
    /// NETL result.
    pub netl: f64,
    /// NETL value extrapolated.
    pub extrapolated: bool,
}

/// Read Table 2.
pub fn read_table2(p: &Path) -> Result<Vec<Table2Row>> {
    let t = RawTable::read(p, None)?;
    let (r, e, s, c) =
        (col(&t, "strain_rate_per_s")?, col(&t, "E_GPa")?, col(&t, "proportional_limit_MPa")?, col(&t, "crss_MPa")?);
    Ok((0..r.len())
        .map(|i| Table2Row { rate_per_s: r[i], e_gpa: e[i], proportional_limit_mpa: s[i], crss_mpa: c[i] })
        .collect())
}

/// Read Table 3.
pub fn read_table3(p: &Path) -> Result<Vec<Table3Row>> {
    let t = RawTable::read(p, None)?;
    let (r, s, d) =
        (col(&t, "strain_rate_per_s")?, col(&t, "plateau_stress_MPa")?, col(&t, "plateau_strain_range_percent")?);
    Ok((0..r.len())
        .map(|i| Table3Row { rate_per_s: r[i], plateau_stress_mpa: s[i], plateau_range_percent: d[i] })
        .collect())
}

/// Read Table 4.
pub fn read_table4(p: &Path) -> Result<Vec<Table4Row>> {
    let t = RawTable::read(p, None)?;
    let (r, s, e, a) = (
        col(&t, "strain_rate_per_s")?,
        col(&t, "fracture_stress_MPa")?,
        col(&t, "fracture_strain")?,
        col(&t, "reduction_of_area")?,
    );
    Ok((0..r.len())
        .map(|i| Table4Row {
            rate_per_s: r[i],
            fracture_stress_mpa: s[i],
            fracture_strain: e[i],
            reduction_of_area: a[i],
        })
        .collect())
}

/// Read Table 5 (text columns parsed by hand after polars splits the file).
pub fn read_table5(p: &Path) -> Result<Vec<Table5Row>> {
    let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 6 {
            return Err(Error::input(p, Some(k + 1), None, format!("expected 6 fields, found {}", f.len())));
        }
        let num = |i: usize, name: &str| {
            f[i].parse::<f64>()
                .map_err(|_| Error::input(p, Some(k + 1), Some(name), format!("`{}` is not a number", f[i])))
        };
        rows.push(Table5Row {
            property: f[0].into(),
            unit: f[1].into(),
            certified: num(2, "certified")?,
            std_dev: num(3, "std_dev")?,
            netl: num(4, "netl")?,
            extrapolated: f[5] == "true",
        });
    }
    Ok(rows)
}

/// The DEM targets at 600 °C (see module docs).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct Targets {
    /// Young's modulus, GPa.
    pub E_GPa: f64,
    /// Proportional limit, MPa.
    pub proportional_limit_MPa: f64,
    /// Single-crystal CRSS, MPa.
    pub crss_MPa: f64,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: f64,
    /// Ultimate tensile strength, MPa.
    pub uts_MPa: f64,
    /// Engineering strain to failure.
    pub failure_strain: f64,
    /// Strain rate the targets belong to, 1/s.
    pub strain_rate_per_s: f64,
}

fn near(a: f64, b: f64) -> bool {
    (a / b).ln().abs() <= 1.25f64.ln()
}

/// The row of `rows` nearest (in log rate) to `rate`, if within a factor 1.25.
pub fn nearest<T: Copy>(rows: &[T], rate: f64, r: impl Fn(&T) -> f64) -> Option<T> {
    rows.iter()
        .copied()
        .min_by(|a, b| (r(a) / rate).ln().abs().total_cmp(&(r(b) / rate).ln().abs()))
        .filter(|x| near(r(x), rate))
}

/// Derive the targets at `rate` with M·F = `mf`.
pub fn derive_targets(t2: &[Table2Row], t3: &[Table3Row], t4: &[Table4Row], rate: f64, mf: f64) -> Result<Targets> {
    let msg = |t: &str| {
        Error::invalid("target_rate_per_s", format!("{rate:e} 1/s: no row of the seed's {t} within a factor 1.25"))
    };
    let r2 = nearest(t2, rate, |x| x.rate_per_s).ok_or_else(|| msg("Table 2"))?;
    let r3 = nearest(t3, rate, |x| x.rate_per_s).ok_or_else(|| msg("Table 3"))?;
    let rows4: Vec<&Table4Row> = t4.iter().filter(|x| near(x.rate_per_s, rate)).collect();
    if rows4.is_empty() {
        return Err(msg("Table 4"));
    }
    let n4 = rows4.len() as f64;
    Ok(Targets {
        E_GPa: r2.e_gpa,
        proportional_limit_MPa: r2.proportional_limit_mpa,
        crss_MPa: r2.proportional_limit_mpa / mf,
        yield_0p2_MPa: r3.plateau_stress_mpa,
        uts_MPa: rows4.iter().map(|x| x.fracture_stress_mpa).sum::<f64>() / n4,
        failure_strain: rows4.iter().map(|x| x.fracture_strain).sum::<f64>() / n4,
        strain_rate_per_s: rate,
    })
}

/// One row of the seed's Table 14 (DEM validation at 600 °C): a model, the seed's own DEM
/// (`Numerical`) or an experiment (`Exp <n>`), in the file's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Table14Row {
    /// `Numerical` or `Exp <n>`.
    pub model: String,
    /// Young's modulus, GPa.
    pub E_GPa: f64,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: f64,
    /// Ultimate tensile strength, MPa.
    pub uts_MPa: f64,
    /// Strain to failure, percent (as printed).
    pub failure_strain_percent: f64,
}

/// Columns of Table 14, in file order.
pub const TABLE14_COLUMNS: [&str; 5] = ["model", "E_GPa", "yield_0p2_MPa", "uts_MPa", "failure_strain_percent"];

/// Read Table 14 (`model,E_GPa,yield_0p2_MPa,uts_MPa,failure_strain_percent`). Errors
/// name the file, the line and the field: a missing or unknown column, a row with the
/// wrong number of fields, a cell that is not a positive finite number, a strain to
/// failure outside (0, 100] %, a yield above the UTS, a model that is neither
/// `Numerical` nor `Exp <n>`, a model given twice, a table without experiments.
pub fn read_table14(p: &Path) -> Result<Vec<Table14Row>> {
    let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| Error::input(p, None, None, "empty file: expected the header model,E_GPa,yield_0p2_MPa,uts_MPa,failure_strain_percent"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut at = [0usize; 5];
    for (k, c) in TABLE14_COLUMNS.iter().enumerate() {
        at[k] = names.iter().position(|n| n == c).ok_or_else(|| {
            Error::input(p, Some(hl + 1), Some(c), format!("column missing from the header (found {})", names.join(",")))
        })?;
    }
    if let Some(extra) = names.iter().find(|n| !TABLE14_COLUMNS.contains(n)) {
        return Err(Error::input(p, Some(hl + 1), Some(extra), "unknown column (expected model,E_GPa,yield_0p2_MPa,uts_MPa,failure_strain_percent)"));
    }
    let mut rows: Vec<Table14Row> = Vec::new();
    for (i, line) in lines {
        let l = i + 1;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(Error::input(p, Some(l), None, format!("expected {} fields, found {}", names.len(), f.len())));
        }
        let num = |k: usize| -> Result<f64> {
            let (c, s) = (TABLE14_COLUMNS[k], f[at[k]]);
            let v: f64 = s.parse().map_err(|_| Error::input(p, Some(l), Some(c), format!("`{s}` is not a number")))?;
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::input(p, Some(l), Some(c), format!("{v}: expected a positive value")));
            }
            Ok(v)
        };
        let model = f[at[0]].to_owned();
        let is_exp = model.strip_prefix("Exp").is_some_and(|n| n.trim().parse::<u32>().is_ok());
        if model != "Numerical" && !is_exp {
            return Err(Error::input(p, Some(l), Some("model"), format!("`{model}`: expected `Numerical` (the seed's DEM) or `Exp <n>`")));
        }
        if rows.iter().any(|r| r.model == model) {
            return Err(Error::input(p, Some(l), Some("model"), format!("`{model}` given twice")));
        }
        let row = Table14Row { model, E_GPa: num(1)?, yield_0p2_MPa: num(2)?, uts_MPa: num(3)?, failure_strain_percent: num(4)? };
        if row.failure_strain_percent > 100.0 {
            return Err(Error::input(p, Some(l), Some("failure_strain_percent"), format!("{} %: expected at most 100 % (the column is in percent)", row.failure_strain_percent)));
        }
        if row.yield_0p2_MPa > row.uts_MPa {
            return Err(Error::input(p, Some(l), Some("uts_MPa"), format!("{} MPa is below the 0.2 % yield {} MPa", row.uts_MPa, row.yield_0p2_MPa)));
        }
        rows.push(row);
    }
    if !rows.iter().any(|r| r.model != "Numerical") {
        return Err(Error::input(p, None, Some("model"), "no experiment rows (`Exp <n>`): nothing to calibrate to"));
    }
    Ok(rows)
}

/// One experiment (or the seed's DEM row) of the calibration targets; strain as a fraction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CalibrationPoint {
    /// Model name (`Exp 1`, ...); absent for the seed's DEM row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Young's modulus, GPa.
    pub E_GPa: f64,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: f64,
    /// Ultimate tensile strength, MPa.
    pub uts_MPa: f64,
    /// Engineering strain to failure (fraction).
    pub failure_strain: f64,
}

impl CalibrationPoint {
    fn of(r: &Table14Row, named: bool) -> CalibrationPoint {
        CalibrationPoint {
            name: named.then(|| r.model.clone()),
            E_GPa: r.E_GPa,
            yield_0p2_MPa: r.yield_0p2_MPa,
            uts_MPa: r.uts_MPa,
            failure_strain: r.failure_strain_percent / 100.0,
        }
    }
}

/// [min, max] of each calibration quantity over the rows it comes from (`None`: one row
/// or none, no spread).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CalibrationSpread {
    /// Young's modulus, GPa.
    pub E_GPa: Option<[f64; 2]>,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: Option<[f64; 2]>,
    /// Ultimate tensile strength, MPa.
    pub uts_MPa: Option<[f64; 2]>,
    /// Strain to failure (fraction).
    pub failure_strain: Option<[f64; 2]>,
}

/// The tensile stage's calibration targets (`results.json → calibration`), read by the
/// calibrate and dem stages: the seed's Table 14 experiments (default) or the stage's
/// Tables 2–4 targets. Stresses in MPa, modulus in GPa, strains as fractions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CalibrationTargets {
    /// `seed Table 14, Exp 1–3` or `tensile stage, seed Tables 2–4`.
    pub source: String,
    /// The file(s) as given in the scene.
    pub file: String,
    /// Young's modulus, GPa (mean of the experiments).
    pub E_GPa: Option<f64>,
    /// 0.2 % offset yield, MPa.
    pub yield_0p2_MPa: Option<f64>,
    /// Ultimate tensile strength, MPa.
    pub uts_MPa: Option<f64>,
    /// Engineering strain to failure (fraction).
    pub failure_strain: Option<f64>,
    /// Proportional limit, MPa (Table 14 has none).
    pub proportional_limit_MPa: Option<f64>,
    /// [min, max] over the experiments or table rows.
    pub spread: CalibrationSpread,
    /// The experiments the means are of (empty for Tables 2–4).
    pub experiments: Vec<CalibrationPoint>,
    /// The seed's own DEM row of Table 14 (`Numerical`), when present.
    pub numerical: Option<CalibrationPoint>,
}

fn mean_of(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn range_of(v: &[f64]) -> Option<[f64; 2]> {
    (v.len() >= 2).then(|| [v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max)])
}

/// "Exp 1–3" for consecutive `Exp <n>` names, else the names joined.
fn experiment_range(names: &[&str]) -> String {
    let nums: Vec<u32> = names.iter().filter_map(|n| n.strip_prefix("Exp").and_then(|x| x.trim().parse().ok())).collect();
    if names.len() > 1 && nums.len() == names.len() && nums.windows(2).all(|w| w[1] == w[0] + 1) {
        format!("Exp {}–{}", nums[0], nums[nums.len() - 1])
    } else {
        names.join(", ")
    }
}

/// Calibration targets from Table 14: means and ranges of the `Exp <n>` rows; the
/// `Numerical` row kept beside them. `file` is the path as given in the scene.
pub fn calibration_from_table14(rows: &[Table14Row], file: &str) -> CalibrationTargets {
    let exps: Vec<CalibrationPoint> = rows.iter().filter(|r| r.model != "Numerical").map(|r| CalibrationPoint::of(r, true)).collect();
    let col = |f: fn(&CalibrationPoint) -> f64| exps.iter().map(f).collect::<Vec<f64>>();
    let (e, y, u, s) = (col(|x| x.E_GPa), col(|x| x.yield_0p2_MPa), col(|x| x.uts_MPa), col(|x| x.failure_strain));
    let names: Vec<&str> = exps.iter().filter_map(|x| x.name.as_deref()).collect();
    CalibrationTargets {
        source: format!("seed Table 14, {}", experiment_range(&names)),
        file: file.to_owned(),
        E_GPa: mean_of(&e),
        yield_0p2_MPa: mean_of(&y),
        uts_MPa: mean_of(&u),
        failure_strain: mean_of(&s),
        proportional_limit_MPa: None,
        spread: CalibrationSpread { E_GPa: range_of(&e), yield_0p2_MPa: range_of(&y), uts_MPa: range_of(&u), failure_strain: range_of(&s) },
        numerical: rows.iter().find(|r| r.model == "Numerical").map(|r| CalibrationPoint::of(r, false)),
        experiments: exps,
    }
}

/// Calibration targets from the Tables 2–4 targets (see module docs), with the range of
/// the table rows each comes from where there are several (Table 4's specimens at the
/// target rate), `None` where one row gives it. `file` names the three tables as given.
pub fn calibration_from_targets(t: &Targets, t4: &[Table4Row], file: &str) -> CalibrationTargets {
    let rows4: Vec<&Table4Row> = t4.iter().filter(|x| near(x.rate_per_s, t.strain_rate_per_s)).collect();
    let fin = |x: f64| x.is_finite().then_some(x);
    CalibrationTargets {
        source: "tensile stage, seed Tables 2–4".into(),
        file: file.to_owned(),
        E_GPa: fin(t.E_GPa),
        yield_0p2_MPa: fin(t.yield_0p2_MPa),
        uts_MPa: fin(t.uts_MPa),
        failure_strain: fin(t.failure_strain),
        proportional_limit_MPa: fin(t.proportional_limit_MPa),
        spread: CalibrationSpread {
            E_GPa: None,
            yield_0p2_MPa: None,
            uts_MPa: range_of(&rows4.iter().map(|r| r.fracture_stress_mpa).collect::<Vec<_>>()),
            failure_strain: range_of(&rows4.iter().map(|r| r.fracture_strain).collect::<Vec<_>>()),
        },
        experiments: vec![],
        numerical: None,
    }
}
