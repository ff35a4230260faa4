//! EDAX/TSL `.ang` text files (square and hexagonal grids).
//!
//! Header lines start with `#`: `# Phase n` blocks (`MaterialName`, `Symmetry`,
//! `LatticeConstants`), `GRID: SqrGrid|HexGrid`, `XSTEP`, `YSTEP` (µm), `NCOLS_ODD`,
//! `NCOLS_EVEN`, `NROWS`. Each data line has at least eight columns
//! `φ1 Φ φ2 (rad, Bunge) x y (µm) IQ CI phase`, optionally followed by `SEM signal`,
//! `Fit` and more, which are ignored.
//!
//! * Not indexed: CI < 0 or the Euler triple (4π, 4π, 4π) that OIM writes for
//!   unindexed points; such points get phase 0.
//! * Single-phase files written by older OIM versions use phase id 0 for the one
//!   phase; it is mapped to phase 1.
//! * TSL symmetry code 43 (m-3m) and 432 are cubic; others are kept by name.
//! * Reference frames: OIM's Euler reference frame is rotated by 90° about the sample
//!   normal from the map's x–y frame (the default OIM setting, as documented for
//!   DREAM.3D's "Read EDAX .ang": crystal/Euler reference frame 90° about ⟨001⟩).
//!   The reader brings orientations into the map frame: `g_map = g_file · R_z(90°)`,
//!   `R_z(90°)` the active rotation taking map x to map y. Pixel coordinates are kept
//!   as written (x right, y down).

use std::path::Path;

use super::map::{hex_rows, square_rows, EbsdMap, Grid, Phase, Symmetry};
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

/// The 90° frame rotation applied to TSL orientations (see the module docs).
pub fn tsl_frame_rotation() -> Quat {
    Quat::from_axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2)
}

/// Read an `.ang` file.
pub fn read(path: &Path) -> Result<EbsdMap> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8_lossy(&bytes);
    parse(&text, path)
}

/// Parse `.ang` text (`path` is used in messages).
pub fn parse(text: &str, path: &Path) -> Result<EbsdMap> {
    let mut phases: Vec<Phase> = Vec::new();
    let mut grid = None;
    let (mut xstep, mut ystep) = (None, None);
    let (mut ncols_odd, mut ncols_even, mut nrows) = (None, None, None);
    let mut data_start_line = 0usize;
    let mut lines = text.lines().enumerate().peekable();
    while let Some((ln, line)) = lines.peek().copied() {
        let Some(h) = line.trim_start().strip_prefix('#') else { break };
        lines.next();
        data_start_line = ln + 1;
        let h = h.trim();
        let (key, val) = match h.find(|c: char| c == ':' || c.is_whitespace()) {
            Some(k) => (&h[..k], h[k..].trim_start_matches(':').trim()),
            None => (h, ""),
        };
        let num = |v: &str, what: &str| -> Result<f64> {
            v.split_whitespace().next().and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(what), format!("expected a number, found `{v}`"))
            })
        };
        match key {
            "Phase" => {
                let id = num(val, "Phase")? as u32;
                phases.push(Phase { id, name: String::new(), symmetry: Symmetry::Other("?".into()), lattice: None });
            }
            "MaterialName" => {
                if let Some(p) = phases.last_mut() {
                    p.name = val.to_owned();
                }
            }
            "Symmetry" => {
                if let Some(p) = phases.last_mut() {
                    let code = val.split_whitespace().next().unwrap_or("");
                    p.symmetry = if code == "43" || code == "432" { Symmetry::Cubic } else { Symmetry::Other(code.into()) };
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
            "NCOLS_ODD" => ncols_odd = Some(num(val, "NCOLS_ODD")? as usize),
            "NCOLS_EVEN" => ncols_even = Some(num(val, "NCOLS_EVEN")? as usize),
            "NROWS" => nrows = Some(num(val, "NROWS")? as usize),
            _ => {}
        }
    }
    let need = |v: Option<f64>, k: &str| {
        v.filter(|x| *x > 0.0 && x.is_finite())
            .ok_or_else(|| Error::input(path, None, Some(k), "missing or non-positive in the header"))
    };
    let grid = grid.ok_or_else(|| Error::input(path, None, Some("GRID"), "missing in the header"))?;
    let xstep = need(xstep, "XSTEP")?;
    let ystep = need(ystep, "YSTEP")?;
    let nrows = need(nrows.map(|v| v as f64), "NROWS")? as usize;
    let ncols_odd = need(ncols_odd.map(|v| v as f64), "NCOLS_ODD")? as usize;
    let ncols_even = ncols_even.unwrap_or(ncols_odd);
    if phases.is_empty() {
        return Err(Error::input(path, None, Some("Phase"), "no `# Phase` block in the header"));
    }
    if matches!(grid, Grid::Square) && ncols_even != ncols_odd {
        return Err(Error::input(path, None, Some("NCOLS_EVEN"), "differs from NCOLS_ODD on a square grid"));
    }
    let declared = match grid {
        Grid::Square => nrows.checked_mul(ncols_odd),
        Grid::Hex => nrows.div_ceil(2).checked_mul(ncols_odd).zip((nrows / 2).checked_mul(ncols_even)).and_then(|(a, b)| a.checked_add(b)),
    };
    let n = super::check_declared(path, "NROWS", declared)?;
    // Room for the points the file holds, not for what its header claims.
    let cap = n.min(text.lines().skip(data_start_line).filter(|l| !l.trim().is_empty()).count());
    let single = phases.len() == 1;
    let known: Vec<u32> = phases.iter().map(|p| p.id).collect();
    let rot = tsl_frame_rotation();
    let (mut x, mut y, mut q, mut ph) = (Vec::with_capacity(cap), Vec::with_capacity(cap), Vec::with_capacity(cap), Vec::with_capacity(cap));
    let (mut iq, mut ci) = (Vec::with_capacity(cap), Vec::with_capacity(cap));
    const NAMES: [&str; 8] = ["phi1", "Phi", "phi2", "x", "y", "IQ", "CI", "phase"];
    for (ln, line) in lines {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if q.len() == n {
            return Err(Error::input(
                path,
                Some(ln + 1),
                None,
                format!("more data than the header declares ({n} points from NROWS/NCOLS)"),
            ));
        }
        let mut v = [0.0f64; 8];
        let mut it = t.split_ascii_whitespace();
        for (k, slot) in v.iter_mut().enumerate() {
            let s = it.next().ok_or_else(|| {
                Error::input(path, Some(ln + 1), Some(NAMES[k]), format!("line has {k} columns; expected at least 8 (truncated file?)"))
            })?;
            *slot = s.parse().map_err(|_| Error::input(path, Some(ln + 1), Some(NAMES[k]), format!("not a number: `{s}`")))?;
        }
        let mut p = v[7] as i64;
        if p == 0 && single {
            p = known[0] as i64;
        }
        if p < 0 || p > u32::MAX as i64 || !known.contains(&(p as u32)) {
            return Err(Error::input(
                path,
                Some(ln + 1),
                Some("phase"),
                format!("phase id {p} is not declared in the header (phases: {known:?})"),
            ));
        }
        let unindexed = v[6] < 0.0 || (v[0] > 12.0 && v[1] > 12.0 && v[2] > 12.0);
        if !unindexed && !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()) {
            return Err(Error::input(path, Some(ln + 1), Some("phi1"), "non-finite Euler angle"));
        }
        q.push(if unindexed { Quat::IDENTITY } else { from_bunge(v[0], v[1], v[2]).mul(&rot).positive() });
        ph.push(if unindexed { 0 } else { p as u32 });
        x.push(v[3]);
        y.push(v[4]);
        iq.push(v[5] as f32);
        ci.push(v[6] as f32);
    }
    if q.len() != n {
        return Err(Error::input(
            path,
            Some(data_start_line + q.len() + 1),
            None,
            format!("header declares {n} points (NROWS {nrows}, NCOLS_ODD {ncols_odd}, NCOLS_EVEN {ncols_even}) but the file has {} data lines (truncated?)", q.len()),
        ));
    }
    let row_start = match grid {
        Grid::Square => square_rows(nrows, ncols_odd),
        Grid::Hex => hex_rows(nrows, ncols_odd, ncols_even),
    };
    let mut fields = std::collections::BTreeMap::new();
    fields.insert("IQ".to_owned(), iq);
    fields.insert("CI".to_owned(), ci);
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
