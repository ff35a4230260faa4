//! The seed's Tables 2–6 (Nimonic 75 at 600 °C), shipped as CSV in `data/tensile/`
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
