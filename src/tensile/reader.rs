//! Reading measured curves from lab files (CSV / TSV / semicolon separated) with polars.
//!
//! Lab files are messy. This reader accepts:
//!
//! * metadata lines before the header (e.g. MatCal's `{'temperature':671.67, ...}` first
//!   line): everything before the header line is kept as `metadata` and not parsed;
//! * files with or without a header line (without one, columns are `column_1`, `column_2`, ...);
//! * columns chosen by name (exact, then case-insensitive) or by 1-based index (`"3"`);
//! * stress in Pa, kPa, MPa, GPa, ksi or psi; strain as a fraction or in percent;
//! * load + extension (or load + strain) with a specimen geometry: gauge length and
//!   cross-section area or diameter, given as numbers or read from a column (first
//!   finite value, as in files that store the geometry on the first data row).
//!
//! **Units are declared, never guessed**: a stress, strain, load, extension or time column
//! used without a declared unit is an error naming the column. When a header states a
//! unit (`Load (kN)`, `Strain (mm/mm)`) that contradicts the declared one, that is an
//! error too (ambiguous unit).
//!
//! Treatment of bad cells (documented, never silent): a row whose used cells are blank
//! or `NaN`/`NA` is dropped and counted (`dropped_rows`, with the first line numbers);
//! any other non-numeric text in a used cell is an error naming file, line and column.
//! Fewer than two usable rows is an error.
//!
//! Output is SI: engineering strain as a fraction, engineering stress in Pa, time in s.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::names;

/// How the columns of a curve file are to be read, and in which units.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ColumnSpec {
    /// Strain column (name or 1-based index).
    #[serde(default)]
    pub strain_col: Option<String>,
    /// `fraction` or `percent`.
    #[serde(default)]
    pub strain_unit: Option<String>,
    /// Stress column (name or 1-based index).
    #[serde(default)]
    pub stress_col: Option<String>,
    /// `Pa`, `kPa`, `MPa`, `GPa`, `ksi` or `psi`.
    #[serde(default)]
    pub stress_unit: Option<String>,
    /// Load column, used when there is no stress column.
    #[serde(default)]
    pub load_col: Option<String>,
    /// `N`, `kN`, `lbf` or `kip`.
    #[serde(default)]
    pub load_unit: Option<String>,
    /// Extension / displacement column, used when there is no strain column.
    #[serde(default)]
    pub extension_col: Option<String>,
    /// `m`, `mm`, `um` or `in`.
    #[serde(default)]
    pub extension_unit: Option<String>,
    /// Gauge length, mm (for extension → strain).
    #[serde(default)]
    pub gauge_length_mm: Option<f64>,
    /// Column holding the gauge length (first finite value), in `geometry_unit`.
    #[serde(default)]
    pub gauge_length_col: Option<String>,
    /// Cross-section area, mm² (for load → stress).
    #[serde(default)]
    pub area_mm2: Option<f64>,
    /// Round-specimen diameter, mm (area = π d²/4).
    #[serde(default)]
    pub diameter_mm: Option<f64>,
    /// Column holding the diameter (first finite value), in `geometry_unit`.
    #[serde(default)]
    pub diameter_col: Option<String>,
    /// Unit of geometry read from columns: `m`, `mm`, `um` or `in`.
    #[serde(default)]
    pub geometry_unit: Option<String>,
    /// Time column (optional; gives the strain rate).
    #[serde(default)]
    pub time_col: Option<String>,
    /// `s`, `min` or `h`.
    #[serde(default)]
    pub time_unit: Option<String>,
    /// Field separator: `,`, `tab` or `;` (default: detected).
    #[serde(default)]
    pub separator: Option<String>,
}

/// Stress units → Pa (names matched as users write them, see [`crate::names`]).
pub const STRESS_UNITS: &[(&str, f64)] = &[
    ("Pa", 1.0),
    ("kPa", 1e3),
    ("MPa", 1e6),
    ("N/mm2", 1e6),
    ("N/mm^2", 1e6),
    ("N/mm²", 1e6),
    ("GPa", 1e9),
    ("ksi", 6.894_757_293_168_361e6),
    ("psi", 6_894.757_293_168_361),
];
/// Strain units → fraction.
pub const STRAIN_UNITS: &[(&str, f64)] =
    &[("fraction", 1.0), ("mm/mm", 1.0), ("in/in", 1.0), ("m/m", 1.0), ("-", 1.0), ("1", 1.0), ("percent", 0.01), ("%", 0.01)];
/// Force units → N.
pub const FORCE_UNITS: &[(&str, f64)] = &[
    ("N", 1.0),
    ("kN", 1e3),
    ("lbf", 4.448_221_615_260_5),
    ("lb", 4.448_221_615_260_5),
    ("kip", 4_448.221_615_260_5),
    ("kips", 4_448.221_615_260_5),
];
/// Length units → m.
pub const LENGTH_UNITS: &[(&str, f64)] =
    &[("m", 1.0), ("mm", 1e-3), ("um", 1e-6), ("µm", 1e-6), ("micron", 1e-6), ("in", 0.0254), ("inch", 0.0254)];
/// Time units → s.
pub const TIME_UNITS: &[(&str, f64)] = &[("s", 1.0), ("sec", 1.0), ("min", 60.0), ("h", 3600.0), ("hr", 3600.0), ("hour", 3600.0)];

/// Stress unit → Pa.
pub fn stress_factor(u: &str) -> Option<f64> {
    names::pick("stress unit", u, STRESS_UNITS).ok()
}

/// Strain unit → fraction.
pub fn strain_factor(u: &str) -> Option<f64> {
    names::pick("strain unit", u, STRAIN_UNITS).ok()
}

/// Force unit → N.
pub fn force_factor(u: &str) -> Option<f64> {
    names::pick("force unit", u, FORCE_UNITS).ok()
}

/// Length unit → m.
pub fn length_factor(u: &str) -> Option<f64> {
    names::pick("length unit", u, LENGTH_UNITS).ok()
}

/// Time unit → s.
pub fn time_factor(u: &str) -> Option<f64> {
    names::pick("time unit", u, TIME_UNITS).ok()
}

/// A parsed table: column names, numeric cells (None = blank/NaN), physical line of each row.
#[derive(Debug, Clone)]
pub struct RawTable {
    /// The file.
    pub file: PathBuf,
    /// Lines before the header (metadata), verbatim.
    pub metadata: Vec<String>,
    /// Physical (1-based) line of the header, if the file has one.
    pub header_line: Option<usize>,
    /// Column names.
    pub names: Vec<String>,
    /// Cells as text, column-major (None = empty cell).
    cells: Vec<Vec<Option<String>>>,
    /// Physical (1-based) line of each data row.
    pub lines: Vec<usize>,
}

fn split(line: &str, sep: u8) -> Vec<String> {
    line.split(sep as char).map(|s| s.trim().trim_matches('"').trim().to_owned()).collect()
}

fn is_missing(s: &str) -> bool {
    let t = s.trim();
    t.is_empty() || t.eq_ignore_ascii_case("nan") || t.eq_ignore_ascii_case("na") || t.eq_ignore_ascii_case("null")
}

/// A data row: at least one number, and numbers or blank/NaN cells in at least half of
/// the cells (a text column such as a specimen label is allowed; a header is not).
fn numeric_row(fields: &[String]) -> bool {
    let (mut num, mut missing, mut text) = (0usize, 0usize, 0usize);
    for f in fields {
        if is_missing(f) {
            missing += 1;
        } else if f.parse::<f64>().is_ok() {
            num += 1;
        } else {
            text += 1;
        }
    }
    num >= 1 && num + missing >= text
}

impl RawTable {
    /// Read `path`; `separator` overrides detection (`,`, `tab`, `;`).
    pub fn read(path: &Path, separator: Option<&str>) -> Result<RawTable> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&crate::io::lossy_text(&bytes), path, separator)
    }

    /// Parse file text (`path` is used in messages).
    pub fn parse(text: &str, path: &Path, separator: Option<&str>) -> Result<RawTable> {
        let all: Vec<(usize, &str)> = text
            .split('\n')
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty())
            .collect();
        if all.is_empty() {
            return Err(Error::input(path, Some(1), None, "file is empty; expected a header line and numeric rows"));
        }
        let sep = match separator {
            Some(s) => names::pick("separator", if s == "\t" { "tab" } else { s }, &[(",", b','), (";", b';'), ("tab", b'\t'), ("\\t", b'\t')])
                .map_err(|e| Error::input(path, None, Some("separator"), e.to_string()))?,
            None => detect_separator(&all),
        };
        // First line from which this and the next (up to 3) lines are numeric with ≥ 2 fields.
        let fields: Vec<Vec<String>> = all.iter().map(|(_, l)| split(l, sep)).collect();
        let numeric: Vec<bool> = fields.iter().map(|f| f.len() >= 2 && numeric_row(f)).collect();
        let start = (0..all.len()).find(|&i| (i..all.len().min(i + 4)).all(|j| numeric[j])).ok_or_else(|| {
            Error::input(
                path,
                Some(all[0].0),
                None,
                format!(
                    "no numeric data rows from here to line {} (expected rows of at least two numbers, four in a row, after an optional header)",
                    all[all.len() - 1].0
                ),
            )
        })?;
        let ncols = fields[start].len();
        let (header_idx, names) = if start > 0 && fields[start - 1].len() >= 2 && !numeric[start - 1] {
            let mut n = fields[start - 1].clone();
            for (k, name) in n.iter_mut().enumerate() {
                if name.is_empty() {
                    *name = format!("column_{}", k + 1);
                }
            }
            (Some(start - 1), n)
        } else {
            (None, (1..=ncols).map(|k| format!("column_{k}")).collect())
        };
        let metadata: Vec<String> = all[..header_idx.unwrap_or(start)].iter().map(|(_, l)| (*l).to_owned()).collect();
        // Hand header + data rows to polars (all columns as text; we parse and report
        // bad cells ourselves, with their physical line numbers).
        let sepc = sep as char;
        let mut buf = String::new();
        let quoted: Vec<String> = names.iter().map(|n| format!("\"{}\"", n.replace('"', "'"))).collect();
        buf.push_str(&quoted.join(&sepc.to_string()));
        buf.push('\n');
        let mut lines = Vec::new();
        for (ln, l) in &all[start..] {
            buf.push_str(l);
            buf.push('\n');
            lines.push(*ln);
        }
        let df = CsvReadOptions::default()
            .with_has_header(true)
            .with_infer_schema_length(Some(0))
            .map_parse_options(|p| p.with_separator(sep).with_missing_is_null(true).with_truncate_ragged_lines(true))
            .into_reader_with_file_handle(Cursor::new(buf.into_bytes()))
            .finish();
        // Where the delimited text goes wrong: the first data line with an odd number of
        // quotes (a quoted field running over lines), else the first data line.
        let bad_line = || all[start..].iter().find(|(_, l)| l.matches('"').count() % 2 == 1).map_or(all[start].0, |(n, _)| *n);
        let df = df.map_err(|e| {
            let first: String = e.to_string().lines().next().unwrap_or("").chars().take(160).collect();
            Error::input(path, Some(bad_line()), None, format!("cannot parse as delimited text: {first}"))
        })?;
        if df.height() != lines.len() {
            return Err(Error::input(
                path,
                Some(bad_line()),
                None,
                format!("parsed {} rows but the file has {} data lines (quoted separators?)", df.height(), lines.len()),
            ));
        }
        let mut cells = Vec::with_capacity(names.len());
        for col in df.get_columns() {
            let s = col
                .as_materialized_series()
                .cast(&DataType::String)
                .map_err(|e| Error::input(path, None, Some(col.name().as_str()), e.to_string()))?;
            let ca = s.str().map_err(|e| Error::input(path, None, Some(col.name().as_str()), e.to_string()))?;
            cells.push(ca.into_iter().map(|v| v.map(str::to_owned)).collect());
        }
        let header_line = header_idx.map(|i| all[i].0);
        Ok(RawTable { file: path.to_path_buf(), metadata, header_line, names, cells, lines })
    }

    /// Index of a column given by name (exact, then case-insensitive) or 1-based index.
    pub fn column_index(&self, col: &str) -> Result<usize> {
        match names::position("column", col, &self.names) {
            Ok(i) => return Ok(i),
            Err(e) if e.candidates.len() > 1 => {
                return Err(Error::input(&self.file, self.header_line, Some(col), format!("{e} (or give a 1-based index)")))
            }
            Err(_) => {}
        }
        if let Ok(k) = col.trim().trim_start_matches('#').parse::<usize>() {
            if k >= 1 && k <= self.names.len() {
                return Ok(k - 1);
            }
        }
        Err(Error::input(
            &self.file,
            self.header_line,
            Some(col),
            format!(
                "no such column; columns are: {} (or give a 1-based index)",
                self.names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
            ),
        ))
    }

    /// Numeric values of column `i` (None = blank or NaN); other text is an error.
    pub fn values(&self, i: usize) -> Result<Vec<Option<f64>>> {
        let name = &self.names[i];
        self.cells[i]
            .iter()
            .zip(&self.lines)
            .map(|(c, &ln)| match c {
                None => Ok(None),
                Some(s) if is_missing(s) => Ok(None),
                Some(s) => s
                    .trim()
                    .parse::<f64>()
                    .map(Some)
                    .map_err(|_| Error::input(&self.file, Some(ln), Some(name), format!("`{s}` is not a number"))),
            })
            .collect()
    }

    /// First finite value of column `i` (geometry stored on one row).
    pub fn first_value(&self, i: usize) -> Result<f64> {
        self.values(i)?
            .into_iter()
            .flatten()
            .find(|v| v.is_finite())
            .ok_or_else(|| Error::input(&self.file, None, Some(&self.names[i]), "column holds no numeric value"))
    }
}

fn detect_separator(lines: &[(usize, &str)]) -> u8 {
    // The separator giving the most fields, consistently, over the last lines of the file.
    let tail: Vec<&str> = lines.iter().rev().take(30).map(|(_, l)| *l).collect();
    let mut best = (b',', 0usize);
    for sep in [b',', b'\t', b';'] {
        let counts: Vec<usize> = tail.iter().map(|l| l.split(sep as char).count()).collect();
        let mode = counts.iter().copied().max().unwrap_or(1);
        let agree = counts.iter().filter(|&&c| c == mode).count();
        if mode >= 2 && agree * 10 >= counts.len() * 8 && mode > best.1 {
            best = (sep, mode);
        }
    }
    best.0
}

/// The unit a header states in trailing parentheses or brackets: `Load (kN)` → `kN`.
pub fn header_unit(name: &str) -> Option<String> {
    let n = name.trim();
    let open = if n.ends_with(')') {
        '('
    } else if n.ends_with(']') {
        '['
    } else {
        return None;
    };
    let i = n.rfind(open)?;
    Some(n[i + 1..n.len() - 1].trim().to_owned()).filter(|s| !s.is_empty())
}

/// A measured curve in SI, in file order (not yet cleaned of unloading segments).
#[derive(Debug, Clone, Serialize)]
pub struct LoadedCurve {
    /// Source file.
    pub file: PathBuf,
    /// Engineering strain (fraction).
    pub strain: Vec<f64>,
    /// Engineering stress, Pa.
    pub stress_pa: Vec<f64>,
    /// Time, s (when a time column was given).
    pub time_s: Option<Vec<f64>>,
    /// Physical line of each point.
    pub lines: Vec<usize>,
    /// Rows dropped for blank/NaN cells.
    pub dropped_rows: usize,
    /// Up to five of their line numbers.
    pub dropped_lines: Vec<usize>,
    /// Metadata lines before the header.
    pub metadata: Vec<String>,
    /// How strain and stress were obtained (for the report).
    pub provenance: String,
}

fn need_unit<'a>(t: &RawTable, col: usize, unit: &'a Option<String>, key: &str, units: &[(&str, f64)]) -> Result<f64> {
    let name = &t.names[col];
    let u = unit.as_deref().ok_or_else(|| {
        Error::input(
            &t.file,
            t.header_line,
            Some(name),
            format!("unit not declared: set `{key}` to one of {} (units are never guessed)", names::listed(units)),
        )
    })?;
    let f = names::pick(&format!("unit for `{key}`"), u, units)
        .map_err(|e| Error::input(&t.file, t.header_line, Some(name), e.to_string()))?;
    if let Some(h) = header_unit(name) {
        if let Ok(fh) = names::pick("unit", &h, units) {
            if (fh / f - 1.0).abs() > 1e-9 {
                return Err(Error::input(
                    &t.file,
                    t.header_line,
                    Some(name),
                    format!("ambiguous unit: the header says `{h}` but `{key}` = `{u}`"),
                ));
            }
        }
    }
    Ok(f)
}

fn default_col(t: &RawTable, given: &Option<String>, candidates: &[&str]) -> Option<String> {
    if given.is_some() {
        return given.clone();
    }
    candidates.iter().find(|c| t.names.iter().any(|n| n.trim().eq_ignore_ascii_case(c))).map(|c| (*c).to_owned())
}

/// Load a curve from `path` as described by `spec`.
pub fn load_curve(path: &Path, spec: &ColumnSpec) -> Result<LoadedCurve> {
    let t = RawTable::read(path, spec.separator.as_deref())?;
    curve_from_table(&t, spec)
}

/// Build a curve from a parsed table.
pub fn curve_from_table(t: &RawTable, spec: &ColumnSpec) -> Result<LoadedCurve> {
    let geom_len = |col: &str| -> Result<f64> {
        let i = t.column_index(col)?;
        let f = need_unit(t, i, &spec.geometry_unit, "geometry_unit", LENGTH_UNITS)?;
        let v = t.first_value(i)? * f;
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::input(&t.file, None, Some(&t.names[i]), format!("{v} m: expected a positive length")));
        }
        Ok(v)
    };
    let mut prov = Vec::new();
    // Strain.
    let strain_col = default_col(t, &spec.strain_col, &["engineering_strain", "strain"]);
    let strain: Vec<Option<f64>> = if let Some(c) = &strain_col {
        let i = t.column_index(c)?;
        let f = need_unit(t, i, &spec.strain_unit, "strain_unit", STRAIN_UNITS)?;
        prov.push(format!("strain from `{}` ({})", t.names[i], spec.strain_unit.as_deref().unwrap_or("")));
        t.values(i)?.into_iter().map(|v| v.map(|x| x * f)).collect()
    } else if let Some(c) = &spec.extension_col {
        let i = t.column_index(c)?;
        let f = need_unit(t, i, &spec.extension_unit, "extension_unit", LENGTH_UNITS)?;
        let l0 = match (spec.gauge_length_mm, &spec.gauge_length_col) {
            (Some(l), _) => l * 1e-3,
            (None, Some(c)) => geom_len(c)?,
            (None, None) => {
                return Err(Error::input(
                    &t.file,
                    None,
                    Some(&t.names[i]),
                    "extension needs a gauge length: set `gauge_length_mm` or `gauge_length_col`",
                ))
            }
        };
        if !(l0 > 0.0 && l0.is_finite()) {
            return Err(Error::input(&t.file, None, Some("gauge_length_mm"), format!("{l0} m: expected a positive length")));
        }
        prov.push(format!("strain = `{}` / L0 (L0 = {:.4} mm)", t.names[i], l0 * 1e3));
        t.values(i)?.into_iter().map(|v| v.map(|x| x * f / l0)).collect()
    } else {
        return Err(Error::input(
            &t.file,
            t.header_line,
            None,
            "no strain source: set `strain_col` (with `strain_unit`) or `extension_col` (with `extension_unit` and a gauge length)",
        ));
    };
    // Stress.
    let stress_col = default_col(t, &spec.stress_col, &["engineering_stress", "stress"]);
    let stress: Vec<Option<f64>> = if let Some(c) = &stress_col {
        let i = t.column_index(c)?;
        let f = need_unit(t, i, &spec.stress_unit, "stress_unit", STRESS_UNITS)?;
        prov.push(format!("stress from `{}` ({})", t.names[i], spec.stress_unit.as_deref().unwrap_or("")));
        t.values(i)?.into_iter().map(|v| v.map(|x| x * f)).collect()
    } else if let Some(c) = &spec.load_col {
        let i = t.column_index(c)?;
        let f = need_unit(t, i, &spec.load_unit, "load_unit", FORCE_UNITS)?;
        let area = match (spec.area_mm2, spec.diameter_mm, &spec.diameter_col) {
            (Some(a), _, _) => a * 1e-6,
            (None, Some(d), _) => std::f64::consts::PI * (d * 1e-3).powi(2) / 4.0,
            (None, None, Some(c)) => std::f64::consts::PI * geom_len(c)?.powi(2) / 4.0,
            _ => {
                return Err(Error::input(
                    &t.file,
                    None,
                    Some(&t.names[i]),
                    "load needs a cross-section: set `area_mm2`, `diameter_mm` or `diameter_col`",
                ))
            }
        };
        if !(area > 0.0 && area.is_finite()) {
            return Err(Error::input(&t.file, None, Some("area_mm2"), format!("{area} m²: expected a positive area")));
        }
        prov.push(format!("stress = `{}` / A0 (A0 = {:.4} mm²)", t.names[i], area * 1e6));
        t.values(i)?.into_iter().map(|v| v.map(|x| x * f / area)).collect()
    } else {
        return Err(Error::input(
            &t.file,
            t.header_line,
            None,
            "no stress source: set `stress_col` (with `stress_unit`) or `load_col` (with `load_unit` and an area or diameter)",
        ));
    };
    let time: Option<Vec<Option<f64>>> = match &spec.time_col {
        Some(c) => {
            let i = t.column_index(c)?;
            let f = need_unit(t, i, &spec.time_unit, "time_unit", TIME_UNITS)?;
            Some(t.values(i)?.into_iter().map(|v| v.map(|x| x * f)).collect())
        }
        None => None,
    };
    let mut out = LoadedCurve {
        file: t.file.clone(),
        strain: Vec::new(),
        stress_pa: Vec::new(),
        time_s: time.as_ref().map(|_| Vec::new()),
        lines: Vec::new(),
        dropped_rows: 0,
        dropped_lines: Vec::new(),
        metadata: t.metadata.clone(),
        provenance: prov.join("; "),
    };
    for r in 0..t.lines.len() {
        let tv = time.as_ref().map(|v| v[r]);
        match (strain[r], stress[r], tv) {
            (Some(e), Some(s), None | Some(Some(_))) if e.is_finite() && s.is_finite() => {
                out.strain.push(e);
                out.stress_pa.push(s);
                if let (Some(ts), Some(Some(x))) = (out.time_s.as_mut(), tv) {
                    ts.push(x);
                }
                out.lines.push(t.lines[r]);
            }
            _ => {
                out.dropped_rows += 1;
                if out.dropped_lines.len() < 5 {
                    out.dropped_lines.push(t.lines[r]);
                }
            }
        }
    }
    if out.strain.len() < 2 {
        return Err(Error::input(
            &t.file,
            t.lines.first().copied().or(t.header_line),
            None,
            format!(
                "only {} usable row(s) (strain and stress both numeric); a curve needs at least 2",
                out.strain.len()
            ),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec_mpa() -> ColumnSpec {
        ColumnSpec {
            strain_col: Some("e".into()),
            strain_unit: Some("percent".into()),
            stress_col: Some("s".into()),
            stress_unit: Some("MPa".into()),
            ..Default::default()
        }
    }

    #[test]
    fn metadata_line_header_and_units_are_handled() {
        let text = "{'temperature':671.67}\ne,s\n0,0\n0.1,200\n0.2,400\n0.3,410\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        assert_eq!(t.metadata, vec!["{'temperature':671.67}".to_string()]);
        assert_eq!(t.header_line, Some(2));
        let c = curve_from_table(&t, &spec_mpa()).unwrap();
        assert_eq!(c.strain[2], 0.002);
        assert_eq!(c.stress_pa[1], 200e6);
        assert_eq!(c.lines, vec![3, 4, 5, 6]);
    }

    #[test]
    fn tab_separated_without_header_by_index_in_ksi() {
        let text = "0\t0\n0.001\t10\n0.002\t20\n0.003\t21\n";
        let t = RawTable::parse(text, Path::new("x.tsv"), None).unwrap();
        assert_eq!(t.header_line, None);
        let spec = ColumnSpec {
            strain_col: Some("1".into()),
            strain_unit: Some("fraction".into()),
            stress_col: Some("2".into()),
            stress_unit: Some("ksi".into()),
            ..Default::default()
        };
        let c = curve_from_table(&t, &spec).unwrap();
        assert!((c.stress_pa[1] - 68.947_572_931_683_6e6).abs() < 1.0);
    }

    #[test]
    fn missing_or_contradicting_unit_names_the_column() {
        let text = "e,Stress (MPa)\n0,0\n1,2\n2,3\n3,4\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        let mut spec =
            ColumnSpec { strain_col: Some("e".into()), stress_col: Some("Stress (MPa)".into()), ..Default::default() };
        let e = curve_from_table(&t, &spec).unwrap_err().to_string();
        assert!(e.contains("field `e`") && e.contains("strain_unit"), "{e}");
        spec.strain_unit = Some("fraction".into());
        spec.stress_unit = Some("ksi".into());
        let e = curve_from_table(&t, &spec).unwrap_err().to_string();
        assert!(e.contains("Stress (MPa)") && e.contains("ambiguous"), "{e}");
    }

    #[test]
    fn blank_and_nan_rows_are_dropped_and_text_is_an_error() {
        let text = "e,s\n0,0\n0.1,\nNaN,5\n0.2,400\n0.3,410\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        let c = curve_from_table(&t, &spec_mpa()).unwrap();
        assert_eq!(c.strain.len(), 3);
        assert_eq!(c.dropped_rows, 2);
        assert_eq!(c.dropped_lines, vec![3, 4]);
        let text = "e,s\n0,0\n0.1,1\n0.2,2\n0.3,3\n0.4,oops\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        let e = curve_from_table(&t, &spec_mpa()).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("field `s`") && e.contains("oops"), "{e}");
    }

    #[test]
    fn text_label_column_is_allowed_in_data_rows() {
        let text = "specimen,time_h,creep_strain\nA,200,0.0123\nB,600,0.0372\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        assert_eq!(t.header_line, Some(1));
        assert_eq!(t.values(t.column_index("time_h").unwrap()).unwrap(), vec![Some(200.0), Some(600.0)]);
        assert!(t.values(0).is_err());
    }

    #[test]
    fn empty_file_and_single_point_are_errors() {
        let e = RawTable::parse("", Path::new("x.csv"), None).unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
        let e = RawTable::parse("e,s\n0.1,2\n", Path::new("x.csv"), None).unwrap();
        let e = curve_from_table(&e, &spec_mpa()).unwrap_err().to_string();
        assert!(e.contains("only 1 usable"), "{e}");
    }

    #[test]
    fn load_and_extension_with_geometry_from_columns() {
        let text =
            "Ext (mm),Load (kN),L0,D0\n0,0,25,10\n0.025,7.853981633974483,,\n0.05,15.707963267948966,,\n0.075,16,,\n";
        let t = RawTable::parse(text, Path::new("x.csv"), None).unwrap();
        let spec = ColumnSpec {
            extension_col: Some("Ext (mm)".into()),
            extension_unit: Some("mm".into()),
            load_col: Some("Load (kN)".into()),
            load_unit: Some("kN".into()),
            gauge_length_col: Some("L0".into()),
            diameter_col: Some("D0".into()),
            geometry_unit: Some("mm".into()),
            ..Default::default()
        };
        let c = curve_from_table(&t, &spec).unwrap();
        assert!((c.strain[1] - 0.001).abs() < 1e-15);
        assert!((c.stress_pa[1] - 100e6).abs() < 1e-3);
    }
}
