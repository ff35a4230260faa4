//! Oxford/HKL Channel-5 `.ctf` text files (square grid), as Channel 5, AZtec and the
//! exporters of MTEX, orix and kikuchipy write them.
//!
//! Header: `XCells`, `YCells`, `XStep`, `YStep` (µm), `Phases n` followed by n phase
//! lines, then the column header line `Phase X Y Bands Error Euler1 Euler2 Euler3 MAD
//! BC BS` (columns found by name) and one line per point, x fastest. Fields are
//! tab-separated; a line without tabs is split at whitespace. Euler angles are Bunge,
//! in degrees. Phase 0 (or Error ≠ 0) = not indexed.
//!
//! Phase lines: `a;b;c  α;β;γ  name  LaueGroup [SpaceGroup [more...]]` (Å, °). The Laue
//! group is Oxford's number 1–11 (11 = m-3m, 9 = 6/mmm; [`super::symmetry`]) or a
//! Hermann–Mauguin symbol; an unknown one is refused naming its line. The space group
//! is optional; when it is a number 1–230 it must lie in the Laue group (225 in 11).
//! With tabs the name is the third field whatever it holds; without tabs it is every
//! word between the angles and the first whole number (the Laue group).
//!
//! Reference frames: Channel 5 writes Euler angles in the map's own x–y frame ("Euler
//! angles refer to Sample Coordinate system (CS0)"), so no rotation is applied (DREAM.3D
//! documents no Euler-frame rotation for Oxford data).

use std::collections::BTreeMap;
use std::path::Path;

use super::map::{square_rows, EbsdMap, Grid, Phase, Symmetry};
use super::symmetry::{laue_of_code, laue_of_oxford, laue_of_space_group, symmetry_of};
use super::text;
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

/// Read a `.ctf` file.
pub fn read(path: &Path) -> Result<EbsdMap> {
    parse(&text::load(path, ".ctf")?, path)
}

/// What an Oxford Laue-group field accepts, for messages.
pub const LAUE_ACCEPTED: &str = "an Oxford Laue group 1–11 (1 -1, 2 2/m, 3 mmm, 4 4/m, 5 4/mmm, 6 -3, 7 -3m, 8 6/m, 9 6/mmm, \
     10 m-3, 11 m-3m) or a Hermann–Mauguin symbol";

/// Oxford Laue-group field (a number 1–11, or a Hermann–Mauguin symbol) → symmetry.
pub fn laue_symmetry(code: &str) -> Option<Symmetry> {
    laue_of_oxford(code).or_else(|| laue_of_code(code).filter(|_| code.trim().parse::<u32>().is_err())).map(symmetry_of)
}

/// The fields of a header line: tab-separated, or whitespace-separated without tabs.
fn split_fields(line: &str) -> Vec<&str> {
    if line.contains('\t') {
        line.split('\t').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Parse one phase line (`id` is the phase's 1-based number, `ln` its 1-based line).
fn phase_line(line: &str, id: u32, path: &Path, ln: usize) -> Result<Phase> {
    let f = split_fields(line);
    let err = |field: &str, msg: String| Error::input(path, Some(ln), Some(field), msg);
    let triple = |s: Option<&&str>, what: &str| -> Result<[f64; 3]> {
        let s = s.copied().unwrap_or("");
        let v: Vec<f64> = s.split(';').filter_map(|t| t.trim().parse().ok()).filter(|x: &f64| x.is_finite()).collect();
        if v.len() == 3 {
            Ok([v[0], v[1], v[2]])
        } else {
            Err(err("Phases", format!("phase {id}: expected {what} as three numbers separated by `;`, found `{s}`")))
        }
    };
    let abc = triple(f.first(), "the lattice a;b;c (Å)")?;
    let ang = triple(f.get(1), "the lattice angles α;β;γ (°)")?;
    let (name, laue, sg) = if line.contains('\t') {
        (f.get(2).copied().unwrap_or("").to_owned(), f.get(3).copied(), f.get(4).copied())
    } else {
        let rest = &f[2.min(f.len())..];
        let k = rest.iter().skip(1).position(|t| t.parse::<u32>().is_ok() || laue_symmetry(t).is_some()).map(|k| k + 1);
        match k {
            Some(k) => (rest[..k].join(" "), Some(rest[k]), rest.get(k + 1).copied()),
            None => (rest.join(" "), None, None),
        }
    };
    let laue = laue.filter(|s| !s.is_empty()).ok_or_else(|| {
        err("LaueGroup", format!("phase {id} `{name}`: the phase line needs `a;b;c`, `α;β;γ`, name and Laue group; the Laue group is missing"))
    })?;
    let symmetry = laue_symmetry(laue).ok_or_else(|| {
        err("LaueGroup", format!("phase {id} `{name}`: Laue group `{laue}` is not recognised; accepted: {LAUE_ACCEPTED}"))
    })?;
    if let Some(g) = sg.and_then(|s| s.parse::<u32>().ok()).and_then(|g| laue_of_space_group(g).map(|l| (g, l))) {
        if g.1.symbol != symmetry.laue() {
            return Err(err(
                "SpaceGroup",
                format!("phase {id} `{name}`: space group {} lies in Laue class {}, but the Laue group `{laue}` is {}", g.0, g.1.symbol, symmetry.laue()),
            ));
        }
    }
    Ok(Phase { id, name, symmetry, lattice: Some([abc[0], abc[1], abc[2], ang[0], ang[1], ang[2]]) })
}

/// Parse `.ctf` text.
pub fn parse(text: &str, path: &Path) -> Result<EbsdMap> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text::lines(text);
    let (mut xc, mut yc, mut xs, mut ys) = (None, None, None, None);
    let mut phases = Vec::new();
    let mut columns: Option<Vec<String>> = None;
    let mut header_line = 0;
    let mut last_line = 0;
    while let Some((ln, line)) = lines.next() {
        last_line = ln + 1;
        let parts = split_fields(line);
        let num = |i: usize, what: &str| -> Result<f64> {
            parts.get(i).and_then(|s| s.parse::<f64>().ok()).filter(|v| v.is_finite()).ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(what), format!("expected a number after `{what}`"))
            })
        };
        let count = |i: usize, what: &str| -> Result<usize> {
            let v = num(i, what)?;
            if v < 0.0 || v.fract() != 0.0 {
                return Err(Error::input(path, Some(ln + 1), Some(what), format!("expected a whole number ≥ 0 after `{what}`")));
            }
            Ok(v as usize)
        };
        match parts.first().copied().unwrap_or("") {
            "XCells" => xc = Some(count(1, "XCells")?),
            "YCells" => yc = Some(count(1, "YCells")?),
            "XStep" => xs = Some(num(1, "XStep")?),
            "YStep" => ys = Some(num(1, "YStep")?),
            "Phases" => {
                let np = count(1, "Phases")?;
                for k in 0..np {
                    let (pl, pline) = lines.next().filter(|(_, l)| !l.trim().is_empty()).ok_or_else(|| {
                        Error::input(path, Some(ln + 2 + k), Some("Phases"), format!("header declares {np} phases, the phase lines end after {k} (truncated file?)"))
                    })?;
                    phases.push(phase_line(pline, k as u32 + 1, path, pl + 1)?);
                }
            }
            "Phase" => {
                columns = Some(parts.iter().map(|s| s.to_string()).collect());
                header_line = ln;
                break;
            }
            _ => {}
        }
    }
    let cols = columns.ok_or_else(|| {
        Error::input(path, Some(last_line), Some("Phase"), "no data column header (`Phase\\tX\\tY\\t...`) before the end of the file (truncated, or not a .ctf?)")
    })?;
    let need = |v: Option<f64>, k: &str| {
        v.filter(|x| *x > 0.0 && x.is_finite())
            .ok_or_else(|| Error::input(path, Some(header_line + 1), Some(k), "missing or non-positive in the header above this line"))
    };
    let nx = need(xc.map(|v| v as f64), "XCells")? as usize;
    let ny = need(yc.map(|v| v as f64), "YCells")? as usize;
    let dx = need(xs, "XStep")?;
    let dy = need(ys, "YStep")?;
    if phases.is_empty() {
        return Err(Error::input(path, Some(header_line + 1), Some("Phases"), "no phases declared in the header above this line"));
    }
    let idx = |name: &str| cols.iter().position(|c| c.eq_ignore_ascii_case(name));
    let ie = [idx("Euler1"), idx("Euler2"), idx("Euler3")];
    let (ip, ix, iy) = (idx("Phase"), idx("X"), idx("Y"));
    let col = |i: Option<usize>, name: &str| {
        i.ok_or_else(|| Error::input(path, Some(header_line + 1), Some(name), "column missing from the data header"))
    };
    let (ie0, ie1, ie2) = (col(ie[0], "Euler1")?, col(ie[1], "Euler2")?, col(ie[2], "Euler3")?);
    let (ixc, iyc) = (col(ix, "X")?, col(iy, "Y")?);
    let extra: Vec<(String, usize)> = ["Bands", "Error", "MAD", "BC", "BS"]
        .iter()
        .filter_map(|n| idx(n).map(|i| (n.to_string(), i)))
        .collect();
    let line_count = text::lines(text).count();
    let n = match nx.checked_mul(ny) {
        Some(n) if n <= line_count => super::check_declared(path, "XCells", Some(n))?,
        _ => {
            return Err(Error::input(
                path,
                Some(header_line + 1),
                Some("XCells"),
                format!(
                    "the header declares XCells {nx} × YCells {ny} points, more than the file's {line_count} lines (truncated file?){}",
                    super::beyond_limit(nx.checked_mul(ny))
                ),
            ))
        }
    };
    let (mut x, mut y, mut q, mut ph) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut fields: BTreeMap<String, Vec<f32>> = extra.iter().map(|(k, _)| (k.clone(), Vec::with_capacity(n))).collect();
    let ncol = cols.len();
    let mut buf = vec![0.0f64; ncol];
    let mut data_line = header_line + 1;
    for (ln, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        data_line = ln + 1;
        if q.len() == n {
            return Err(Error::input(path, Some(ln + 1), None, format!("more data than the header declares (XCells×YCells = {n})")));
        }
        let mut it = line.split(|c: char| c == '\t' || c == ' ').filter(|s| !s.is_empty());
        for (k, slot) in buf.iter_mut().enumerate() {
            let s = it.next().ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(&cols[k]), format!("line has {k} columns; expected {ncol} (truncated file?)"))
            })?;
            *slot = s.parse().map_err(|_| Error::input(path, Some(ln + 1), Some(&cols[k]), format!("not a number: `{s}`")))?;
        }
        if let Some(s) = it.next() {
            return Err(Error::input(path, Some(ln + 1), None, format!("line has more than the {ncol} columns of the header line {} (`{s}` ...)", header_line + 1)));
        }
        let pv = buf[ip.unwrap_or(0)];
        if pv.fract() != 0.0 {
            return Err(Error::input(path, Some(ln + 1), Some("Phase"), format!("phase id `{pv}` is not a whole number")));
        }
        let p = pv as i64;
        if p < 0 || p as usize > phases.len() {
            return Err(Error::input(path, Some(ln + 1), Some("Phase"), format!("phase id {p} is not declared (the header lists {} phases)", phases.len())));
        }
        let err_code = extra.iter().find(|(k, _)| k == "Error").map(|(_, i)| buf[*i]).unwrap_or(0.0);
        let indexed = p > 0 && err_code == 0.0;
        let e = [buf[ie0], buf[ie1], buf[ie2]].map(f64::to_radians);
        if indexed && !e.iter().all(|v| v.is_finite()) {
            return Err(Error::input(path, Some(ln + 1), Some("Euler1"), "non-finite Euler angle"));
        }
        q.push(if indexed { from_bunge(e[0], e[1], e[2]) } else { Quat::IDENTITY });
        ph.push(if indexed { p as u32 } else { 0 });
        x.push(buf[ixc]);
        y.push(buf[iyc]);
        for (k, i) in &extra {
            if let Some(v) = fields.get_mut(k) {
                v.push(buf[*i] as f32);
            }
        }
    }
    if q.len() != n {
        return Err(Error::input(
            path,
            Some(data_line + 1),
            Some("XCells"),
            format!("header declares {n} points (XCells {nx} × YCells {ny}) but the file has {} data lines (truncated?)", q.len()),
        ));
    }
    Ok(EbsdMap {
        source: path.to_path_buf(),
        grid: Grid::Square,
        step_x_um: dx,
        step_y_um: dy,
        row_start: square_rows(ny, nx),
        x_um: x,
        y_um: y,
        q,
        phase: ph,
        fields,
        phases,
        frame_note: "Oxford .ctf: Euler angles already in the map frame (CS0); no rotation".into(),
    })
}
