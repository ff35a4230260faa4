//! Input files of the elastic stage.
//!
//! All three are comma-separated text with `#` comment lines; the first
//! non-comment line is the header, and units are part of the column names.
//!
//! **Energy–strain data** ([`read_energies`]):
//!
//! ```text
//! # Ni-20Cr SQS, 32 atoms, PBE
//! # atoms = 32                       (needed only for per-atom columns)
//! mode,axis,strain,volume_A3,energy_eV
//! volume,0,0,346.9,-190.1234
//! tetragonal,0,0.01,349.7,-190.1201
//! orthorhombic,2,-0.02,349.7,-190.1189
//! ```
//!
//! * `mode`: `volume` (hydrostatic, Eq. 11), `tetragonal` (Eq. 13) or `orthorhombic` (Eq. 16).
//! * `axis` (optional, default 0): the ⟨100⟩ direction 0, 1, 2 (SQS averaging).
//! * `strain` (optional for volume rows, default 0): δ, dimensionless.
//! * exactly one volume column: `volume_A3`, `volume_m3`, `volume_bohr3`, or the same
//!   with `_per_atom`;
//! * exactly one energy column: `energy_eV`, `energy_J`, `energy_Ry`, `energy_Ha`, or the
//!   same with `_per_atom`. Per-atom columns need `# atoms = N`.
//!
//! Two volume or two energy columns (mixed units) are refused, and so is a row whose
//! value differs from the column's median by a factor that only a unit mix-up explains
//! (10² for volumes, 10⁸ for energies).
//!
//! **Direct constants** ([`read_constants`]), e.g. the seed's Table 7:
//! `material,C11_GPa,C12_GPa,C44_GPa` and optionally `a_A`, `B_GPa`, `Cprime_GPa`
//! and standard errors `C11_err_GPa`, `C12_err_GPa`, `C44_err_GPa`.
//!
//! **Temperature series** ([`read_series`]): `T_K` and one column per constant,
//! `<name>_GPa` (or `<name>_Pa`), e.g. `T_K,C11_GPa,C12_GPa,C44_GPa`.

use std::path::{Path, PathBuf};

use super::cubic::Cubic;
use super::energy_strain::{EnergyPoint, Origin, StrainMode};
use crate::error::{Error, Result};

/// 1 eV in J.
pub const EV: f64 = 1.602_176_634e-19;
/// 1 Rydberg in J.
pub const RY: f64 = 2.179_872_361_103_5e-18;
/// 1 Hartree in J.
pub const HA: f64 = 4.359_744_722_207_1e-18;
/// 1 Å³ in m³.
pub const A3: f64 = 1e-30;
/// 1 bohr³ in m³.
pub const BOHR3: f64 = 1.481_847_096e-31;

/// A parsed CSV: header, rows (with their 1-based line numbers), `key = value` comments.
pub struct Csv {
    /// File.
    pub file: PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// Line of the header.
    pub header_line: usize,
    /// (line, fields).
    pub rows: Vec<(usize, Vec<String>)>,
    /// `# key = value` comment entries.
    pub meta: Vec<(String, String)>,
}

impl Csv {
    /// Read and split a file.
    pub fn read(file: &Path) -> Result<Csv> {
        let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
        Self::parse(&text, file)
    }
    /// Split text (`file` is used in messages).
    pub fn parse(text: &str, file: &Path) -> Result<Csv> {
        let mut header: Option<(usize, Vec<String>)> = None;
        let mut rows = Vec::new();
        let mut meta = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let l = raw.trim();
            if l.is_empty() {
                continue;
            }
            if let Some(c) = l.strip_prefix('#') {
                if let Some((a, b)) = c.split_once('=') {
                    let key = a.trim();
                    if !key.is_empty() && key.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_') {
                        let val = b.split_whitespace().next().unwrap_or("").to_string();
                        meta.push((key.to_ascii_lowercase(), val));
                    }
                }
                continue;
            }
            let f: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            match &header {
                None => header = Some((line, f)),
                Some((_, h)) => {
                    if f.len() != h.len() {
                        return Err(Error::input(file, Some(line), None, format!("{} fields, the header has {}", f.len(), h.len())));
                    }
                    rows.push((line, f));
                }
            }
        }
        let (header_line, header) = header.ok_or_else(|| Error::input(file, None, None, "no header line (all lines empty or comments)"))?;
        Ok(Csv { file: file.to_path_buf(), header, header_line, rows, meta })
    }
    /// Index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h.eq_ignore_ascii_case(name))
    }
    /// Parse a finite number at (row, column).
    pub fn num(&self, row: usize, col: usize) -> Result<f64> {
        let (line, f) = &self.rows[row];
        let s = &f[col];
        let v: f64 = s
            .parse()
            .map_err(|_| Error::input(&self.file, Some(*line), Some(&self.header[col]), format!("`{s}` is not a number")))?;
        if !v.is_finite() {
            return Err(Error::input(&self.file, Some(*line), Some(&self.header[col]), format!("`{s}` is not finite")));
        }
        Ok(v)
    }
    /// A `# key = value` entry.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.meta.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

/// Find the one column among `prefix_<unit>` names (as users write them: `energy_ev` is
/// `energy_eV`, see [`crate::names`]); refuse several (mixed units).
fn unit_column(csv: &Csv, prefix: &str, units: &[(&str, f64)]) -> Result<(usize, f64, bool)> {
    let mut cands = Vec::new();
    for (u, f) in units {
        for per_atom in [false, true] {
            let name = if per_atom { format!("{prefix}_{u}_per_atom") } else { format!("{prefix}_{u}") };
            cands.push((name, *f, per_atom));
        }
    }
    let cand_names: Vec<&str> = cands.iter().map(|c| c.0.as_str()).collect();
    let mut found = Vec::new();
    for (k, h) in csv.header.iter().enumerate() {
        if let Ok(i) = crate::names::position("column", h, &cand_names) {
            found.push((k, cands[i].1, cands[i].2));
        }
    }
    match found.len() {
        1 => Ok(found[0]),
        0 => Err(Error::input(
            &csv.file,
            Some(csv.header_line),
            Some(prefix),
            format!(
                "no `{prefix}` column with a unit; expected one of {}",
                units.iter().map(|(u, _)| format!("{prefix}_{u}")).collect::<Vec<_>>().join(", ")
            ),
        )),
        _ => Err(Error::input(
            &csv.file,
            Some(csv.header_line),
            Some(prefix),
            format!(
                "mixed units: {} columns give the {prefix}; keep one",
                found.iter().map(|(k, _, _)| format!("`{}`", csv.header[*k])).collect::<Vec<_>>().join(" and ")
            ),
        )),
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().map(|x| x.abs()).filter(|x| *x > 0.0).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

fn check_magnitudes(csv: &Csv, col: usize, vals: &[f64], factor: f64) -> Result<()> {
    let m = median(vals);
    if m == 0.0 {
        return Ok(());
    }
    for (i, v) in vals.iter().enumerate() {
        let a = v.abs();
        if a > 0.0 && (a / m > factor || m / a > factor) {
            return Err(Error::input(
                &csv.file,
                Some(csv.rows[i].0),
                Some(&csv.header[col]),
                format!("{v} differs from the column's typical {m:.4e} by more than ×{factor:e}: mixed units?"),
            ));
        }
    }
    Ok(())
}

/// Energy–strain points with their origin (file and line of each point).
#[derive(Debug, Clone)]
pub struct EnergyData {
    /// Points, SI.
    pub points: Vec<EnergyPoint>,
    /// Where each point came from.
    pub origin: Origin,
}

/// Read an energy–strain CSV (module docs) or a folder of VASP runs ([`super::vasp::read_runs`]).
pub fn read_energies(path: &Path) -> Result<EnergyData> {
    if path.is_dir() {
        return super::vasp::read_runs(path);
    }
    let csv = Csv::read(path)?;
    parse_energies(&csv)
}

/// Parse energy–strain rows from a split CSV.
pub fn parse_energies(csv: &Csv) -> Result<EnergyData> {
    let cm = csv
        .col("mode")
        .ok_or_else(|| Error::input(&csv.file, Some(csv.header_line), Some("mode"), "missing column `mode`"))?;
    let ca = csv.col("axis");
    let cs = csv.col("strain");
    let (cv, fv, va) = unit_column(csv, "volume", &[("A3", A3), ("m3", 1.0), ("bohr3", BOHR3)])?;
    let (ce, fe, ea) = unit_column(csv, "energy", &[("eV", EV), ("J", 1.0), ("Ry", RY), ("Ha", HA)])?;
    let atoms = if va || ea {
        let s = csv.meta("atoms").ok_or_else(|| {
            Error::input(&csv.file, Some(csv.header_line), Some("atoms"), "per-atom columns need a `# atoms = N` header line")
        })?;
        let n: usize = s
            .parse()
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| Error::input(&csv.file, None, Some("atoms"), format!("`{s}`: expected a positive integer")))?;
        n as f64
    } else {
        1.0
    };
    let mut pts = Vec::new();
    let mut lines = Vec::new();
    let mut vols = Vec::new();
    let mut ens = Vec::new();
    for r in 0..csv.rows.len() {
        let (line, f) = &csv.rows[r];
        let mode = StrainMode::parse(&f[cm]).ok_or_else(|| {
            Error::input(&csv.file, Some(*line), Some("mode"), format!("`{}`: expected volume, tetragonal or orthorhombic", f[cm]))
        })?;
        let axis = match ca {
            Some(c) => {
                let a = csv.num(r, c)?;
                if !(a == 0.0 || a == 1.0 || a == 2.0) {
                    return Err(Error::input(&csv.file, Some(*line), Some("axis"), format!("{a}: expected 0, 1 or 2")));
                }
                a as usize
            }
            None => 0,
        };
        let strain = match cs {
            Some(c) => csv.num(r, c)?,
            None if mode == StrainMode::Volume => 0.0,
            None => return Err(Error::input(&csv.file, Some(*line), Some("strain"), "missing column `strain` for a strain-mode row")),
        };
        let v = csv.num(r, cv)?;
        let e = csv.num(r, ce)?;
        if v <= 0.0 {
            return Err(Error::input(&csv.file, Some(*line), Some(&csv.header[cv]), format!("{v}: a volume must be positive")));
        }
        vols.push(v);
        ens.push(e);
        pts.push(EnergyPoint {
            mode,
            axis,
            strain,
            volume_m3: v * fv * if va { atoms } else { 1.0 },
            energy_j: e * fe * if ea { atoms } else { 1.0 },
        });
        lines.push(*line);
    }
    if pts.is_empty() {
        return Err(Error::input(&csv.file, None, None, "no data rows"));
    }
    check_magnitudes(csv, cv, &vols, 1e2)?;
    check_magnitudes(csv, ce, &ens, 1e8)?;
    Ok(EnergyData { points: pts, origin: Origin { file: csv.file.clone(), lines } })
}

/// One row of a direct-constants file.
#[derive(Debug, Clone)]
pub struct ConstantsRow {
    /// Material name.
    pub material: String,
    /// C₁₁, C₁₂, C₄₄, Pa.
    pub c: Cubic,
    /// Standard errors of C₁₁, C₁₂, C₄₄, Pa (0 when not given).
    pub err: [f64; 3],
    /// Lattice parameter, m, if given.
    pub a_m: Option<f64>,
    /// Tabulated B, Pa, if given.
    pub b_pa: Option<f64>,
    /// Tabulated C′, Pa, if given.
    pub cprime_pa: Option<f64>,
    /// Line in the file.
    pub line: usize,
}

fn gpa_col(csv: &Csv, name: &str) -> Result<Option<(usize, f64)>> {
    let g = csv.col(&format!("{name}_GPa"));
    let p = csv.col(&format!("{name}_Pa"));
    match (g, p) {
        (Some(_), Some(_)) => Err(Error::input(&csv.file, Some(csv.header_line), Some(name), format!("mixed units: both `{name}_GPa` and `{name}_Pa`"))),
        (Some(c), None) => Ok(Some((c, 1e9))),
        (None, Some(c)) => Ok(Some((c, 1.0))),
        (None, None) => Ok(None),
    }
}

/// Read a direct-constants file (module docs).
pub fn read_constants(path: &Path) -> Result<Vec<ConstantsRow>> {
    let csv = Csv::read(path)?;
    let cm = csv
        .col("material")
        .ok_or_else(|| Error::input(path, Some(csv.header_line), Some("material"), "missing column `material`"))?;
    let need = |n: &str| {
        gpa_col(&csv, n)?.ok_or_else(|| Error::input(path, Some(csv.header_line), Some(n), format!("missing column `{n}_GPa`")))
    };
    let (c11, c12, c44) = (need("C11")?, need("C12")?, need("C44")?);
    let errs = [gpa_col(&csv, "C11_err")?, gpa_col(&csv, "C12_err")?, gpa_col(&csv, "C44_err")?];
    let cb = gpa_col(&csv, "B")?;
    let cc = gpa_col(&csv, "Cprime")?;
    let ca = csv.col("a_A");
    let mut out = Vec::new();
    for r in 0..csv.rows.len() {
        let line = csv.rows[r].0;
        let g = |c: (usize, f64)| csv.num(r, c.0).map(|v| v * c.1);
        let c = Cubic::new(g(c11)?, g(c12)?, g(c44)?).map_err(|e| Error::input(path, Some(line), None, e.to_string()))?;
        let mut err = [0.0; 3];
        for k in 0..3 {
            if let Some(col) = errs[k] {
                err[k] = g(col)?;
                if err[k] < 0.0 {
                    return Err(Error::input(path, Some(line), Some(&csv.header[col.0]), "a standard error cannot be negative"));
                }
            }
        }
        out.push(ConstantsRow {
            material: csv.rows[r].1[cm].clone(),
            c,
            err,
            a_m: ca.map(|c| csv.num(r, c).map(|v| v * 1e-10)).transpose()?,
            b_pa: cb.map(g).transpose()?,
            cprime_pa: cc.map(g).transpose()?,
            line,
        });
    }
    if out.is_empty() {
        return Err(Error::input(path, None, None, "no data rows"));
    }
    Ok(out)
}

/// A temperature series: T (K) and named constants (Pa).
#[derive(Debug, Clone)]
pub struct Series {
    /// File.
    pub file: PathBuf,
    /// Temperatures, K.
    pub t_k: Vec<f64>,
    /// (name without unit, values in Pa).
    pub columns: Vec<(String, Vec<f64>)>,
    /// Line of each row.
    pub lines: Vec<usize>,
}

/// Read a temperature series (module docs). Negative temperatures are refused.
pub fn read_series(path: &Path) -> Result<Series> {
    let csv = Csv::read(path)?;
    let ct = csv
        .col("T_K")
        .ok_or_else(|| Error::input(path, Some(csv.header_line), Some("T_K"), "missing column `T_K` (temperature in K)"))?;
    let mut cols: Vec<(String, usize, f64)> = Vec::new();
    for (k, h) in csv.header.iter().enumerate() {
        if k == ct {
            continue;
        }
        let (name, f) = if let Some(n) = h.strip_suffix("_GPa") {
            (n, 1e9)
        } else if let Some(n) = h.strip_suffix("_Pa") {
            (n, 1.0)
        } else {
            return Err(Error::input(path, Some(csv.header_line), Some(h), "expected a column named `<constant>_GPa` or `<constant>_Pa`"));
        };
        if cols.iter().any(|(n, _, _)| n == name) {
            return Err(Error::input(path, Some(csv.header_line), Some(h), format!("mixed units: `{name}` is given twice")));
        }
        cols.push((name.to_string(), k, f));
    }
    if cols.is_empty() {
        return Err(Error::input(path, Some(csv.header_line), None, "no constant columns besides `T_K`"));
    }
    let mut t = Vec::new();
    let mut vals: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    let mut lines = Vec::new();
    for r in 0..csv.rows.len() {
        let tk = csv.num(r, ct)?;
        if tk < 0.0 {
            return Err(Error::input(path, Some(csv.rows[r].0), Some("T_K"), format!("{tk}: a temperature in K cannot be negative")));
        }
        t.push(tk);
        for (j, (_, c, f)) in cols.iter().enumerate() {
            vals[j].push(csv.num(r, *c)? * f);
        }
        lines.push(csv.rows[r].0);
    }
    for (j, (_, c, _)) in cols.iter().enumerate() {
        check_magnitudes(&csv, *c, &vals[j], 1e2)?;
    }
    Ok(Series {
        file: path.to_path_buf(),
        t_k: t,
        columns: cols.into_iter().zip(vals).map(|((n, _, _), v)| (n, v)).collect(),
        lines,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(s: &str) -> Csv {
        Csv::parse(s, Path::new("e.csv")).unwrap()
    }

    #[test]
    fn energies_in_ev_and_a3_per_atom_are_converted_to_cell_si() {
        let d = parse_energies(&csv("# atoms = 4\nmode,strain,volume_A3_per_atom,energy_eV_per_atom\nvolume,0,10.9,-5.5\ntetragonal,0.01,10.9,-5.49\n")).unwrap();
        assert!((d.points[0].volume_m3 - 43.6e-30).abs() < 1e-40);
        assert!((d.points[0].energy_j - (-22.0 * EV)).abs() < 1e-28);
        assert_eq!(d.points[1].mode, StrainMode::Tetragonal);
        assert_eq!(d.origin.lines, vec![3, 4]);
    }

    #[test]
    fn mixed_units_are_refused_naming_file_and_row() {
        let e = parse_energies(&csv("mode,volume_A3,volume_m3,energy_eV\nvolume,1,1e-30,1\n")).unwrap_err().to_string();
        assert!(e.contains("mixed units") && e.contains("e.csv"), "{e}");
        let e = parse_energies(&csv("mode,volume_A3,energy_eV\nvolume,43.6,-22\nvolume,4.36e-29,-22.1\nvolume,44,-22\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("volume_A3") && e.contains("mixed units"), "{e}");
    }

    #[test]
    fn non_finite_value_names_line_and_field() {
        let e = parse_energies(&csv("mode,volume_A3,energy_eV\nvolume,43.6,-22\nvolume,44,nan\n")).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("energy_eV") && e.contains("not finite"), "{e}");
    }
}
