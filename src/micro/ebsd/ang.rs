//! EDAX/TSL `.ang` text files (square and hexagonal grids), as OIM and the exporters
//! of MTEX, orix, kikuchipy, EMsoft and Kanapy write them.
//!
//! Header lines start with `#`: `# Phase n` blocks (`MaterialName`, `Symmetry`,
//! `LatticeConstants`), `GRID: SqrGrid|HexGrid`, `XSTEP`, `YSTEP` (µm), `NCOLS_ODD`,
//! `NCOLS_EVEN`, `NROWS`, and from OIM 8 on `COLUMN_COUNT` and `COLUMN_HEADERS`.
//!
//! * Symmetry: a TSL code (`43`) or a Hermann–Mauguin symbol (`m-3m`, `m3m`, `432`,
//!   `6/mmm`, ...), reduced to the Laue class ([`super::symmetry`]); an unknown code is
//!   refused naming its line. m-3m is cubic; other classes are kept by symbol.
//! * Columns: with `COLUMN_HEADERS` the columns are found by name (`phi1`, `PHI`,
//!   `phi2`, `x`, `y`, `IQ`, `CI`, `Phase index`, `SEM`, `Fit`; others are skipped) and
//!   every data line must have the `COLUMN_COUNT` (or header) number of columns.
//!   Without them the columns are by position, 8 to 14 (and more) of them:
//!   `φ1 Φ φ2 (rad, Bunge) x y (µm) IQ CI phase [SEM signal [Fit [more...]]]`; every
//!   line must have as many columns as the first data line (a shorter one is a
//!   truncated file).
//! * Phase numbering: header phases are numbered as written, from 0 or from 1, and
//!   renumbered 1, 2, ... in header order in the map. The data's phase column maps to
//!   them by these rules, in order:
//!   1. one phase in the header: data phase 0, 1 or the header's number all mean it
//!      (OIM writes 0 in single-phase maps, 1-based exporters 1);
//!   2. every data phase is a header number or 0: taken as written, 0 being not
//!      indexed unless the header has a phase 0 (multi-phase OIM maps);
//!   3. the header numbers its n phases 0…n−1 and the data's run 0…n: the data is
//!      1-based, 0 = not indexed (exporters that 0-base the header only);
//!   4. otherwise the first point with an undeclared phase is refused.
//! * Not indexed: CI < 0 or the Euler triple (4π, 4π, 4π) that OIM writes for
//!   unindexed points; such points get phase 0.
//! * Reference frames: OIM's Euler reference frame is rotated by 90° about the sample
//!   normal from the map's x–y frame (the default OIM setting, as documented for
//!   DREAM.3D's "Read EDAX .ang": crystal/Euler reference frame 90° about ⟨001⟩).
//!   The reader brings orientations into the map frame: `g_map = g_file · R_z(90°)`,
//!   `R_z(90°)` the active rotation taking map x to map y. Pixel coordinates are kept
//!   as written (x right, y down).

use std::collections::BTreeMap;
use std::path::Path;

use super::map::{hex_rows, square_rows, EbsdMap, Grid, Phase, Symmetry};
use super::symmetry::{laue_of_code, symmetry_of, ACCEPTED};
use super::text;
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

/// The 90° frame rotation applied to TSL orientations (see the module docs).
pub fn tsl_frame_rotation() -> Quat {
    Quat::from_axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2)
}

/// Read an `.ang` file.
pub fn read(path: &Path) -> Result<EbsdMap> {
    parse(&text::load(path, ".ang")?, path)
}

/// Where the columns of a data line are.
struct Layout {
    euler: [usize; 3],
    x: usize,
    y: usize,
    iq: Option<usize>,
    ci: Option<usize>,
    phase: Option<usize>,
    sem: Option<usize>,
    fit: Option<usize>,
    /// Column names, for messages.
    names: Vec<String>,
    /// Columns every data line must have, and where that number comes from.
    count: Option<(usize, String)>,
}

/// The positional layout of OIM files without `COLUMN_HEADERS`.
fn positional() -> Layout {
    let names = ["phi1", "Phi", "phi2", "x", "y", "IQ", "CI", "phase", "SEM", "Fit"];
    Layout {
        euler: [0, 1, 2],
        x: 3,
        y: 4,
        iq: Some(5),
        ci: Some(6),
        phase: Some(7),
        sem: Some(8),
        fit: Some(9),
        names: names.iter().map(|s| s.to_string()).collect(),
        count: None,
    }
}

/// The layout named by `COLUMN_HEADERS` (comma separated).
fn from_headers(val: &str, path: &Path, ln: usize) -> Result<Layout> {
    let names: Vec<String> = val.split(',').map(|s| s.trim().to_owned()).collect();
    let key = |s: &str| s.chars().filter(|c| c.is_ascii_alphanumeric()).collect::<String>().to_ascii_lowercase();
    let find = |alts: &[&str]| names.iter().position(|n| alts.contains(&key(n).as_str()));
    let need = |alts: &[&str], what: &str| {
        find(alts).ok_or_else(|| {
            Error::input(
                path,
                Some(ln),
                Some("COLUMN_HEADERS"),
                format!("no `{what}` column among {names:?}; an .ang needs phi1, PHI, phi2, x and y"),
            )
        })
    };
    Ok(Layout {
        euler: [need(&["phi1"], "phi1")?, need(&["phi"], "PHI")?, need(&["phi2"], "phi2")?],
        x: need(&["x"], "x")?,
        y: need(&["y"], "y")?,
        iq: find(&["iq", "imagequality"]),
        ci: find(&["ci", "confidenceindex"]),
        phase: find(&["phaseindex", "phase", "phaseid"]),
        sem: find(&["sem", "semsignal", "detectorintensity"]),
        fit: find(&["fit"]),
        count: Some((names.len(), format!("COLUMN_HEADERS (line {ln}) names"))),
        names,
    })
}

/// Map the data's raw phase numbers to the map's phase ids (1-based, 0 = not indexed)
/// by the rules of the module docs. `Err(i)`: point `i` has an undeclared phase.
fn phase_numbering(header: &[u32], raw: &[u32]) -> std::result::Result<Vec<u32>, usize> {
    let pos = |v: u32| header.iter().position(|&h| h == v).map(|i| i as u32 + 1);
    if header.len() == 1 {
        let h = header[0];
        return raw.iter().enumerate().map(|(i, &v)| if v == 0 || v == 1 || v == h { Ok(1) } else { Err(i) }).collect();
    }
    if raw.iter().all(|&v| v == 0 || pos(v).is_some()) {
        return Ok(raw.iter().map(|&v| pos(v).unwrap_or(0)).collect());
    }
    let n = header.len() as u32;
    let zero_based = (0..n).all(|k| header.contains(&k));
    if zero_based && raw.iter().all(|&v| v <= n) {
        return Ok(raw.iter().map(|&v| if v == 0 { 0 } else { pos(v - 1).unwrap_or(0) }).collect());
    }
    Err(raw.iter().position(|&v| v != 0 && pos(v).is_none()).unwrap_or(0))
}

/// Parse `.ang` text (`path` is used in messages).
pub fn parse(text: &str, path: &Path) -> Result<EbsdMap> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut phases: Vec<Phase> = Vec::new();
    let mut phase_lines: Vec<usize> = Vec::new();
    let mut has_symmetry: Vec<bool> = Vec::new();
    let mut grid = None;
    let (mut xstep, mut ystep) = (None, None);
    let (mut ncols_odd, mut ncols_even, mut nrows) = (None, None, None);
    let (mut column_count, mut headers) = (None, None);
    let mut data_start_line = 0usize;
    let mut lines = text::lines(text).peekable();
    while let Some((ln, line)) = lines.peek().copied() {
        let Some(h) = line.trim_start().strip_prefix('#') else {
            if line.trim().is_empty() {
                lines.next();
                data_start_line = ln + 1;
                continue;
            }
            break;
        };
        lines.next();
        data_start_line = ln + 1;
        let h = h.trim();
        let (key, val) = match h.find(|c: char| c == ':' || c.is_whitespace()) {
            Some(k) => (&h[..k], h[k..].trim_start_matches(':').trim()),
            None => (h, ""),
        };
        let num = |v: &str, what: &str| -> Result<f64> {
            v.split_whitespace().next().and_then(|s| s.parse::<f64>().ok()).filter(|x| x.is_finite()).ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(what), format!("expected a number, found `{v}`"))
            })
        };
        let count = |v: &str, what: &str| -> Result<usize> {
            let x = num(v, what)?;
            if x < 0.0 || x.fract() != 0.0 {
                return Err(Error::input(path, Some(ln + 1), Some(what), format!("expected a whole number ≥ 0, found `{v}`")));
            }
            Ok(x as usize)
        };
        match key {
            "Phase" => {
                let id = count(val, "Phase")? as u32;
                if phases.iter().any(|p| p.id == id) {
                    return Err(Error::input(path, Some(ln + 1), Some("Phase"), format!("phase {id} is declared twice")));
                }
                phases.push(Phase { id, name: String::new(), symmetry: Symmetry::Other("not given".into()), lattice: None });
                phase_lines.push(ln + 1);
                has_symmetry.push(false);
            }
            "MaterialName" => {
                if let Some(p) = phases.last_mut() {
                    p.name = val.to_owned();
                }
            }
            "Symmetry" => {
                if let Some(p) = phases.last_mut() {
                    let first = val.split_whitespace().next().unwrap_or("");
                    let laue = laue_of_code(val).or_else(|| laue_of_code(first)).ok_or_else(|| {
                        Error::input(
                            path,
                            Some(ln + 1),
                            Some("Symmetry"),
                            format!("symmetry `{val}` of phase {} is not recognised; accepted: {ACCEPTED}", p.id),
                        )
                    })?;
                    p.symmetry = symmetry_of(laue);
                    if let Some(s) = has_symmetry.last_mut() {
                        *s = true;
                    }
                }
            }
            "LatticeConstants" => {
                if let Some(p) = phases.last_mut() {
                    let v: Vec<f64> = val.split_whitespace().filter_map(|s| s.parse().ok()).collect();
                    if v.len() == 6 {
                        p.lattice = Some([v[0], v[1], v[2], v[3], v[4], v[5]]);
                    }
                }
            }
            "GRID" => {
                grid = Some(match val {
                    "SqrGrid" => Grid::Square,
                    "HexGrid" => Grid::Hex,
                    other => {
                        return Err(Error::input(path, Some(ln + 1), Some("GRID"), format!("unknown grid `{other}`; expected SqrGrid or HexGrid")))
                    }
                })
            }
            "XSTEP" => xstep = Some(num(val, "XSTEP")?),
            "YSTEP" => ystep = Some(num(val, "YSTEP")?),
            "NCOLS_ODD" => ncols_odd = Some(count(val, "NCOLS_ODD")?),
            "NCOLS_EVEN" => ncols_even = Some(count(val, "NCOLS_EVEN")?),
            "NROWS" => nrows = Some(count(val, "NROWS")?),
            "COLUMN_COUNT" => column_count = Some((count(val, "COLUMN_COUNT")?, ln + 1)),
            "COLUMN_HEADERS" => headers = Some(from_headers(val, path, ln + 1)?),
            _ => {}
        }
    }
    // header errors name the header's last line (where a truncated header ends)
    let end = Some(data_start_line.max(1));
    let need = |v: Option<f64>, k: &str| {
        v.filter(|x| *x > 0.0 && x.is_finite())
            .ok_or_else(|| Error::input(path, end, Some(k), "missing or non-positive in the header, which ends at this line (truncated file?)"))
    };
    let grid = grid.ok_or_else(|| {
        Error::input(path, end, Some("GRID"), "missing in the header, which ends at this line (truncated file?); expected `# GRID: SqrGrid` or `HexGrid`")
    })?;
    let xstep = need(xstep, "XSTEP")?;
    let ystep = need(ystep, "YSTEP")?;
    let nrows = need(nrows.map(|v| v as f64), "NROWS")? as usize;
    let ncols_odd = need(ncols_odd.map(|v| v as f64), "NCOLS_ODD")? as usize;
    let ncols_even = ncols_even.unwrap_or(ncols_odd);
    if phases.is_empty() {
        return Err(Error::input(path, end, Some("Phase"), "no `# Phase` block in the header, which ends at this line"));
    }
    if let Some(k) = has_symmetry.iter().position(|s| !s) {
        return Err(Error::input(
            path,
            Some(phase_lines[k]),
            Some("Symmetry"),
            format!("phase {} `{}` has no `# Symmetry` line; accepted: {ACCEPTED}", phases[k].id, phases[k].name),
        ));
    }
    let mut layout = headers.unwrap_or_else(positional);
    if let Some((c, ln)) = column_count {
        if let Some((h, _)) = &layout.count {
            if *h != c {
                return Err(Error::input(path, Some(ln), Some("COLUMN_COUNT"), format!("{c} disagrees with the {h} names of COLUMN_HEADERS")));
            }
        }
        if layout.count.is_none() && c < 8 {
            return Err(Error::input(
                path,
                Some(ln),
                Some("COLUMN_COUNT"),
                format!("{c} columns without COLUMN_HEADERS; the positional layout needs at least 8: phi1 Phi phi2 x y IQ CI phase"),
            ));
        }
        layout.count = Some((c, format!("COLUMN_COUNT (line {ln}) declares")));
    }
    // a corrupt header must not ask for more points than the file has lines
    let declared = match grid {
        Grid::Square => nrows.checked_mul(ncols_odd),
        Grid::Hex => (nrows / 2).checked_mul(ncols_even).and_then(|e| ((nrows + 1) / 2).checked_mul(ncols_odd).and_then(|o| o.checked_add(e))),
    };
    let line_count = text::lines(text).count();
    if declared.map_or(true, |d| d > line_count) {
        return Err(Error::input(
            path,
            end,
            Some("NROWS"),
            format!(
                "the header declares NROWS {nrows} × NCOLS_ODD {ncols_odd} points, more than the file's {line_count} lines (truncated file?){}",
                super::beyond_limit(declared)
            ),
        ));
    }
    super::check_declared(path, "NROWS", declared)?;
    let row_start = match grid {
        Grid::Square => {
            if ncols_even != ncols_odd {
                return Err(Error::input(path, None, Some("NCOLS_EVEN"), "differs from NCOLS_ODD on a square grid"));
            }
            square_rows(nrows, ncols_odd)
        }
        Grid::Hex => hex_rows(nrows, ncols_odd, ncols_even),
    };
    let n = *row_start.last().unwrap_or(&0);
    let rot = tsl_frame_rotation();
    let (mut x, mut y, mut q) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let (mut raw_phase, mut indexed, mut point_line) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut fields: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    let quality: Vec<(&str, usize)> =
        [("IQ", layout.iq), ("CI", layout.ci), ("SEM", layout.sem), ("Fit", layout.fit)].iter().filter_map(|(k, i)| i.map(|i| (*k, i))).collect();
    let mut used: Vec<(&str, usize)> = Vec::new();
    let mut cells: Vec<&str> = Vec::new();
    for (ln, line) in lines {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if t.starts_with('#') {
            return Err(Error::input(path, Some(ln + 1), None, "a `#` header line among the data lines (two files joined?)"));
        }
        if q.len() == n {
            return Err(Error::input(
                path,
                Some(ln + 1),
                None,
                format!("more data than the header declares ({n} points from NROWS/NCOLS)"),
            ));
        }
        cells.clear();
        cells.extend(t.split_ascii_whitespace());
        let k = cells.len();
        let expected = match &layout.count {
            Some((c, _)) => *c,
            None => {
                if k < 8 {
                    return Err(Error::input(
                        path,
                        Some(ln + 1),
                        Some(layout.names.get(k).map_or("phase", |s| s.as_str())),
                        format!("line has {k} columns; expected at least 8: phi1 Phi phi2 x y IQ CI phase (truncated file?)"),
                    ));
                }
                layout.count = Some((k, format!("the first data line (line {}) has", ln + 1)));
                k
            }
        };
        if q.is_empty() {
            // the quality columns this file has (positional ones past its last column are absent)
            used = quality.iter().copied().filter(|(_, i)| *i < expected).collect();
        }
        if k != expected {
            let (c, basis) = layout.count.as_ref().map(|(c, b)| (*c, b.clone())).unwrap_or_default();
            let hint = if k < expected { " (truncated file?)" } else { "" };
            let field = layout.names.get(k.min(expected)).cloned().unwrap_or_else(|| format!("column {}", k.min(expected) + 1));
            return Err(Error::input(path, Some(ln + 1), Some(&field), format!("line has {k} columns; {basis} {c}{hint}")));
        }
        let val = |i: usize| -> Result<f64> {
            cells[i].parse::<f64>().map_err(|_| {
                let name = layout.names.get(i).cloned().unwrap_or_else(|| format!("column {}", i + 1));
                Error::input(path, Some(ln + 1), Some(&name), format!("not a number: `{}`", cells[i]))
            })
        };
        let e = [val(layout.euler[0])?, val(layout.euler[1])?, val(layout.euler[2])?];
        let ci = layout.ci.map(val).transpose()?;
        let p = match layout.phase {
            Some(i) => {
                let v = val(i)?;
                if !(v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64) {
                    return Err(Error::input(path, Some(ln + 1), Some("phase"), format!("phase id `{}` is not a whole number ≥ 0", cells[i])));
                }
                v as u32
            }
            None => 0,
        };
        let unindexed = ci.map_or(false, |c| c < 0.0) || (e[0] > 12.0 && e[1] > 12.0 && e[2] > 12.0);
        if !unindexed && !e.iter().all(|v| v.is_finite()) {
            return Err(Error::input(path, Some(ln + 1), Some("phi1"), "non-finite Euler angle"));
        }
        let (xv, yv) = (val(layout.x)?, val(layout.y)?);
        if !(xv.is_finite() && yv.is_finite()) {
            return Err(Error::input(path, Some(ln + 1), Some("x"), "non-finite coordinate"));
        }
        q.push(if unindexed { Quat::IDENTITY } else { from_bunge(e[0], e[1], e[2]).mul(&rot).positive() });
        raw_phase.push(p);
        indexed.push(!unindexed);
        point_line.push(ln + 1);
        x.push(xv);
        y.push(yv);
        for &(name, i) in &used {
            let v = val(i)?;
            fields.entry(name.to_owned()).or_insert_with(|| Vec::with_capacity(n)).push(v as f32);
        }
    }
    if q.len() != n {
        return Err(Error::input(
            path,
            Some(data_start_line + q.len() + 1),
            None,
            format!("header declares {n} points (NROWS {nrows}, NCOLS_ODD {ncols_odd}, NCOLS_EVEN {ncols_even}) but the file has {} data lines (truncated?)", q.len()),
        ));
    }
    let header_ids: Vec<u32> = phases.iter().map(|p| p.id).collect();
    let mapped = phase_numbering(&header_ids, &raw_phase).map_err(|i| {
        Error::input(
            path,
            Some(point_line[i]),
            Some("phase"),
            format!("phase id {} is not declared in the header (phases: {header_ids:?})", raw_phase[i]),
        )
    })?;
    let ph: Vec<u32> = mapped.iter().zip(&indexed).map(|(&m, &ok)| if ok { m } else { 0 }).collect();
    for (k, p) in phases.iter_mut().enumerate() {
        p.id = k as u32 + 1;
    }
    Ok(EbsdMap {
        source: path.to_path_buf(),
        grid,
        step_x_um: xstep,
        step_y_um: ystep,
        row_start,
        x_um: x,
        y_um: y,
        q,
        phase: ph,
        fields,
        phases,
        frame_note: "TSL .ang: Euler frame rotated by 90° about the sample normal into the map frame".into(),
    })
}

#[cfg(test)]
mod tests {
    use super::phase_numbering;

    #[test]
    fn phase_numbers_from_zero_or_one_map_to_the_header() {
        // one phase: OIM's 0, the header's number or 1
        assert_eq!(phase_numbering(&[1], &[0, 1, 0]), Ok(vec![1, 1, 1]));
        assert_eq!(phase_numbering(&[0], &[0, 1]), Ok(vec![1, 1]));
        assert_eq!(phase_numbering(&[1], &[2]), Err(0));
        // multi-phase, as written (0 = not indexed when the header has no phase 0)
        assert_eq!(phase_numbering(&[1, 2], &[1, 2, 0]), Ok(vec![1, 2, 0]));
        assert_eq!(phase_numbering(&[0, 1], &[0, 1]), Ok(vec![1, 2]));
        // header from 0, data from 1 (0 = not indexed)
        assert_eq!(phase_numbering(&[0, 1], &[1, 2, 0]), Ok(vec![1, 2, 0]));
        assert_eq!(phase_numbering(&[1, 2], &[1, 3]), Err(1));
        assert_eq!(phase_numbering(&[0, 1], &[1, 3]), Err(1));
    }
}
