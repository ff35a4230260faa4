//! Oxford/HKL Channel-5 `.ctf` text files (square grid).
//!
//! Tab-separated header: `XCells`, `YCells`, `XStep`, `YStep` (µm), `Phases n`
//! followed by n phase lines `a;b;c  α;β;γ  name  LaueGroup  SpaceGroup ...`, then the
//! column header line `Phase X Y Bands Error Euler1 Euler2 Euler3 MAD BC BS` (columns
//! found by name) and one line per point, x fastest. Euler angles are Bunge, in
//! degrees. Phase 0 (or Error ≠ 0) = not indexed. Laue group 11 (m-3m) is cubic.
//!
//! Reference frames: Channel 5 writes Euler angles in the map's own x–y frame ("Euler
//! angles refer to Sample Coordinate system (CS0)"), so no rotation is applied (DREAM.3D
//! documents no Euler-frame rotation for Oxford data).

use std::collections::BTreeMap;
use std::path::Path;

use super::map::{square_rows, EbsdMap, Grid, Phase, Symmetry};
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

/// Read a `.ctf` file.
pub fn read(path: &Path) -> Result<EbsdMap> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&String::from_utf8_lossy(&bytes), path)
}

/// Oxford Laue-group code → symmetry.
pub fn laue_symmetry(code: &str) -> Symmetry {
    if code.trim() == "11" {
        Symmetry::Cubic
    } else {
        Symmetry::Other(format!("Laue group {}", code.trim()))
    }
}

/// Parse `.ctf` text.
pub fn parse(text: &str, path: &Path) -> Result<EbsdMap> {
    let mut lines = text.lines().enumerate();
    let (mut xc, mut yc, mut xs, mut ys) = (None, None, None, None);
    let mut phases = Vec::new();
    let mut columns: Option<Vec<String>> = None;
    let mut header_line = 0;
    while let Some((ln, line)) = lines.next() {
        let parts: Vec<&str> = line.split('\t').map(str::trim).collect();
        let num = |i: usize, what: &str| -> Result<f64> {
            parts.get(i).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(what), format!("expected a number after `{what}`"))
            })
        };
        match parts[0] {
            "XCells" => xc = Some(num(1, "XCells")? as usize),
            "YCells" => yc = Some(num(1, "YCells")? as usize),
            "XStep" => xs = Some(num(1, "XStep")?),
            "YStep" => ys = Some(num(1, "YStep")?),
            "Phases" => {
                let np = num(1, "Phases")? as usize;
                for k in 0..np {
                    let (pl, pline) = lines.next().ok_or_else(|| {
                        Error::input(path, Some(ln + 2 + k), Some("Phases"), format!("header declares {np} phases, file ends after {k}"))
                    })?;
                    let f: Vec<&str> = pline.split('\t').map(str::trim).collect();
                    if f.len() < 4 {
                        return Err(Error::input(path, Some(pl + 1), Some("Phases"), "phase line needs `a;b;c`, `α;β;γ`, name and Laue group"));
                    }
                    let abc: Vec<f64> = f[0].split(';').filter_map(|s| s.trim().parse().ok()).collect();
                    let ang: Vec<f64> = f[1].split(';').filter_map(|s| s.trim().parse().ok()).collect();
                    let lattice = (abc.len() == 3 && ang.len() == 3).then(|| [abc[0], abc[1], abc[2], ang[0], ang[1], ang[2]]);
                    phases.push(Phase { id: k as u32 + 1, name: f[2].to_owned(), symmetry: laue_symmetry(f[3]), lattice });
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
    let cols = columns.ok_or_else(|| Error::input(path, None, Some("Phase"), "no data column header (`Phase\\tX\\tY\\t...`) found"))?;
    let need = |v: Option<f64>, k: &str| {
        v.filter(|x| *x > 0.0 && x.is_finite()).ok_or_else(|| Error::input(path, None, Some(k), "missing or non-positive in the header"))
    };
    let nx = need(xc.map(|v| v as f64), "XCells")? as usize;
    let ny = need(yc.map(|v| v as f64), "YCells")? as usize;
    let dx = need(xs, "XStep")?;
    let dy = need(ys, "YStep")?;
    if phases.is_empty() {
        return Err(Error::input(path, None, Some("Phases"), "no phases declared"));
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
    let n = super::check_declared(path, "XCells", nx.checked_mul(ny))?;
    // Room for the points the file holds, not for what its header claims.
    let cap = n.min(text.lines().skip(header_line + 1).filter(|l| !l.trim().is_empty()).count());
    let (mut x, mut y, mut q, mut ph) = (Vec::with_capacity(cap), Vec::with_capacity(cap), Vec::with_capacity(cap), Vec::with_capacity(cap));
    let mut fields: BTreeMap<String, Vec<f32>> = extra.iter().map(|(k, _)| (k.clone(), Vec::with_capacity(cap))).collect();
    let ncol = cols.len();
    let mut buf = vec![0.0f64; ncol];
    for (ln, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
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
        let p = buf[ip.unwrap_or(0)] as i64;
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
            Some(text.lines().count().max(1)),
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
