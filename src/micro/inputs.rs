//! Small text inputs of the direct commands: orientation lists and diameter lists.
//!
//! Both are CSV or whitespace-separated text, `#` comments allowed, with an optional
//! header line.
//!
//! * Orientations: columns `q_w q_x q_y q_z` (sample → crystal quaternion, normalised on
//!   reading) or `phi1_deg Phi_deg phi2_deg` (Bunge, degrees; `phi1`, `Phi`, `phi2`
//!   accepted); optional weight column `weight`, `area_um2` or `volume_um3`. Without a
//!   header, 4 numbers per line are a quaternion and 3 are Bunge angles in degrees.
//! * Diameters: the column `ecd_um` (or the first column), µm, positive.

use std::path::Path;

use super::orientation::from_bunge;
use super::quat::Quat;
use crate::error::{Error, Result};

fn rows(path: &Path) -> Result<(Option<Vec<String>>, Vec<(usize, Vec<String>)>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut header = None;
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let f: Vec<String> = t.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|s| !s.is_empty()).map(str::to_owned).collect();
        if header.is_none() && out.is_empty() && f.iter().any(|s| s.parse::<f64>().is_err()) {
            header = Some(f);
        } else {
            out.push((ln + 1, f));
        }
    }
    Ok((header, out))
}

fn num(path: &Path, ln: usize, f: &[String], i: usize, name: &str) -> Result<f64> {
    let s = f.get(i).ok_or_else(|| Error::input(path, Some(ln), Some(name), "missing value"))?;
    s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| Error::input(path, Some(ln), Some(name), format!("not a finite number: `{s}`")))
}

/// Read an orientation list: orientations and optional weights.
pub fn read_orientations(path: &Path) -> Result<(Vec<Quat>, Option<Vec<f64>>)> {
    let (header, data) = rows(path)?;
    let pos = |names: &[&str]| header.as_ref().and_then(|h| h.iter().position(|c| names.iter().any(|n| c.eq_ignore_ascii_case(n))));
    let quat_cols = [pos(&["q_w", "qw"]), pos(&["q_x", "qx"]), pos(&["q_y", "qy"]), pos(&["q_z", "qz"])];
    let eul_cols = [pos(&["phi1_deg", "phi1"]), pos(&["Phi_deg", "Phi"]), pos(&["phi2_deg", "phi2"])];
    let wcol = pos(&["weight", "area_um2", "volume_um3"]);
    let mode_q = if header.is_some() {
        if quat_cols.iter().all(|c| c.is_some()) {
            true
        } else if eul_cols.iter().all(|c| c.is_some()) {
            false
        } else {
            return Err(Error::input(path, Some(1), None, "header needs q_w,q_x,q_y,q_z or phi1_deg,Phi_deg,phi2_deg"));
        }
    } else {
        data.first().map(|r| r.1.len() >= 4).unwrap_or(false)
    };
    let (mut qs, mut ws) = (Vec::new(), Vec::new());
    for (ln, f) in &data {
        let q = if mode_q {
            let c = quat_cols.map(|c| c.unwrap_or(0));
            let idx = if header.is_some() { c } else { [0, 1, 2, 3] };
            let q = Quat::new(num(path, *ln, f, idx[0], "q_w")?, num(path, *ln, f, idx[1], "q_x")?, num(path, *ln, f, idx[2], "q_y")?, num(path, *ln, f, idx[3], "q_z")?);
            if q.norm() < 1e-6 {
                return Err(Error::input(path, Some(*ln), Some("q_w"), "zero quaternion"));
            }
            q.normalize()
        } else {
            let idx = if header.is_some() { eul_cols.map(|c| c.unwrap_or(0)) } else { [0, 1, 2] };
            let e = [num(path, *ln, f, idx[0], "phi1_deg")?, num(path, *ln, f, idx[1], "Phi_deg")?, num(path, *ln, f, idx[2], "phi2_deg")?];
            from_bunge(e[0].to_radians(), e[1].to_radians(), e[2].to_radians())
        };
        qs.push(q);
        if let Some(w) = wcol {
            let v = num(path, *ln, f, w, "weight")?;
            if v < 0.0 {
                return Err(Error::input(path, Some(*ln), Some("weight"), "negative weight"));
            }
            ws.push(v);
        }
    }
    if qs.is_empty() {
        return Err(Error::input(path, None, None, "no orientations in the file"));
    }
    Ok((qs, wcol.map(|_| ws)))
}

/// Read a list of diameters (µm).
pub fn read_diameters(path: &Path) -> Result<Vec<f64>> {
    let (header, data) = rows(path)?;
    let col = header.as_ref().and_then(|h| h.iter().position(|c| c.eq_ignore_ascii_case("ecd_um"))).unwrap_or(0);
    let mut out = Vec::new();
    for (ln, f) in &data {
        let v = num(path, *ln, f, col, "ecd_um")?;
        if v <= 0.0 {
            return Err(Error::input(path, Some(*ln), Some("ecd_um"), format!("diameter must be positive, got {v}")));
        }
        out.push(v);
    }
    if out.len() < 2 {
        return Err(Error::input(path, None, Some("ecd_um"), format!("needs at least 2 diameters, found {}", out.len())));
    }
    Ok(out)
}
