//! Oxford Channel-5 / AZtec binary maps: `.cpr` (INI-style text header) + `.crc`
//! (binary data).
//!
//! The `.cpr` gives `[Job] xCells, yCells, GridDistX, GridDistY` (µm), `[Phases] Count`
//! with `[PhaseN] StructureName, a, b, c, alpha, beta, gamma, LaueGroup`, and
//! `[Fields] Count, Field1..FieldN` (field ids). The `.crc` has no header: one record
//! per point, x fastest, little-endian, a phase byte followed by the listed fields:
//!
//! | id | field | type |
//! |---|---|---|
//! | 3, 4, 5 | Euler1–3 (rad, Bunge) | f32 |
//! | 6 | MAD (°) | f32 |
//! | 7 | band contrast | u8 |
//! | 8 | band slope | u8 |
//! | 9 | (unnamed) | u8 |
//! | 10 | number of bands | u8 |
//! | 11 | error code (0 = indexed) | u8 |
//! | 12 | (unnamed) | f32 |
//!
//! (layout as read by DefDAP's Oxford binary loader; see `data/micro/SOURCE.md`). A
//! point is not indexed when its phase byte is 0, its error code is non-zero or it
//! has zero bands. The file size must equal points × record size. Euler angles are in
//! the map frame (as for `.ctf`); no rotation is applied.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::ctf::{laue_symmetry, LAUE_ACCEPTED};
use super::map::{square_rows, EbsdMap, Grid, Phase};
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

type Ini = BTreeMap<String, BTreeMap<String, (usize, String)>>;

fn parse_ini(text: &str) -> Ini {
    let mut out: Ini = BTreeMap::new();
    let mut sec = String::new();
    for (ln, line) in super::text::lines(text.strip_prefix('\u{feff}').unwrap_or(text)) {
        let t = line.trim();
        if let Some(s) = t.strip_prefix('[').and_then(|s| s.strip_suffix(']')) {
            sec = s.to_owned();
            out.entry(sec.clone()).or_default();
        } else if let Some((k, v)) = t.split_once('=') {
            out.entry(sec.clone()).or_default().insert(k.trim().to_owned(), (ln + 1, v.trim().to_owned()));
        }
    }
    out
}

/// Size in bytes and name of a `.crc` field id.
fn field_spec(id: u32) -> Option<(usize, &'static str)> {
    Some(match id {
        3 => (4, "Euler1"),
        4 => (4, "Euler2"),
        5 => (4, "Euler3"),
        6 => (4, "MAD"),
        7 => (1, "BC"),
        8 => (1, "BS"),
        9 => (1, "Field9"),
        10 => (1, "Bands"),
        11 => (1, "Error"),
        12 => (4, "Field12"),
        _ => return None,
    })
}

/// Read a map given either its `.cpr` or its `.crc` path (the other is found beside it
/// with the same stem).
pub fn read(path: &Path) -> Result<EbsdMap> {
    let cpr = path.with_extension("cpr");
    let crc = path.with_extension("crc");
    let text = std::fs::read(&cpr).map_err(|e| Error::io(&cpr, e))?;
    let data = std::fs::read(&crc).map_err(|e| Error::io(&crc, e))?;
    parse(&super::text::decode(&text, &cpr, ".cpr")?, &cpr, &data, &crc)
}

/// Parse a `.cpr` header and `.crc` bytes.
pub fn parse(cpr_text: &str, cpr: &Path, data: &[u8], crc: &Path) -> Result<EbsdMap> {
    let ini = parse_ini(cpr_text);
    let get = |sec: &str, key: &str| -> Result<(usize, String)> {
        ini.get(sec).and_then(|s| s.get(key)).cloned().ok_or_else(|| {
            Error::input(cpr, None, Some(&format!("[{sec}] {key}")), "missing from the header")
        })
    };
    let num = |sec: &str, key: &str| -> Result<f64> {
        let (ln, v) = get(sec, key)?;
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| Error::input(cpr, Some(ln), Some(key), format!("expected a number, found `{v}`")))
    };
    let nx = num("Job", "xCells")? as usize;
    let ny = num("Job", "yCells")? as usize;
    let dx = num("Job", "GridDistX")?;
    let dy = num("Job", "GridDistY")?;
    if nx == 0 || ny == 0 || dx <= 0.0 || dy <= 0.0 {
        return Err(Error::input(cpr, None, Some("[Job]"), "xCells, yCells, GridDistX and GridDistY must be positive"));
    }
    let np = num("Phases", "Count")? as usize;
    let mut phases = Vec::new();
    for k in 1..=np {
        let sec = format!("Phase{k}");
        let name = get(&sec, "StructureName")?.1;
        let (lln, laue) = get(&sec, "LaueGroup")?;
        let symmetry = laue_symmetry(&laue).ok_or_else(|| {
            Error::input(cpr, Some(lln), Some(&format!("[{sec}] LaueGroup")), format!("Laue group `{laue}` is not recognised; accepted: {LAUE_ACCEPTED}"))
        })?;
        let lat: Vec<f64> = ["a", "b", "c", "alpha", "beta", "gamma"].iter().filter_map(|key| num(&sec, key).ok()).collect();
        phases.push(Phase {
            id: k as u32,
            name,
            symmetry,
            lattice: (lat.len() == 6).then(|| [lat[0], lat[1], lat[2], lat[3], lat[4], lat[5]]),
        });
    }
    if phases.is_empty() {
        return Err(Error::input(cpr, None, Some("[Phases] Count"), "no phases declared"));
    }
    let nf = num("Fields", "Count")? as usize;
    let mut layout = Vec::new(); // (offset, size, name)
    let mut off = 1usize;
    for k in 1..=nf {
        let (ln, v) = get("Fields", &format!("Field{k}"))?;
        let id: u32 = v.parse().map_err(|_| Error::input(cpr, Some(ln), Some(&format!("Field{k}")), format!("not a field id: `{v}`")))?;
        let (size, name) = field_spec(id).ok_or_else(|| {
            Error::input(cpr, Some(ln), Some(&format!("Field{k}")), format!("field id {id} is not supported (known: 3–12)"))
        })?;
        layout.push((off, size, name));
        off += size;
    }
    let rec = off;
    for e in ["Euler1", "Euler2", "Euler3"] {
        if !layout.iter().any(|l| l.2 == e) {
            return Err(Error::input(cpr, None, Some("[Fields]"), format!("no {e} field listed")));
        }
    }
    // The size check below then bounds the count by the .crc before anything is allocated.
    let n = super::check_declared(cpr, "[Job] xCells", nx.checked_mul(ny))?;
    if data.len() != n * rec {
        let at = data.len().min(n * rec);
        return Err(Error::input(
            crc,
            None,
            Some(&format!("record {} (byte {at})", at / rec)),
            format!(
                "size {} B does not match the header {}: xCells {nx} × yCells {ny} × {rec} B per point = {} B",
                data.len(),
                cpr.display(),
                n.saturating_mul(rec)
            ),
        ));
    }
    let pos = |name: &str| layout.iter().find(|l| l.2 == name).map(|l| (l.0, l.1));
    let f32_at = |b: &[u8], o: usize| f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
    let euler = |name: &str| {
        pos(name).map(|p| p.0).ok_or_else(|| {
            Error::input(cpr, None, Some(name), "the [Fields] list has no such field; a .crc needs Euler1, Euler2 and Euler3")
        })
    };
    let (e1, e2, e3) = (euler("Euler1")?, euler("Euler2")?, euler("Euler3")?);
    let (perr, pbands) = (pos("Error"), pos("Bands"));
    let mut fields: BTreeMap<String, Vec<f32>> = BTreeMap::new();
    for l in &layout {
        if !l.2.starts_with("Euler") {
            fields.insert(l.2.to_owned(), Vec::with_capacity(n));
        }
    }
    let (mut x, mut y, mut q, mut ph) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let b = &data[i * rec..(i + 1) * rec];
        let p = b[0] as u32;
        if p as usize > phases.len() {
            return Err(Error::input(crc, None, Some("phase"), format!("point {i} (byte {}) has phase {p}, but the header lists {} phases", i * rec, phases.len())));
        }
        let err = perr.map(|(o, _)| b[o]).unwrap_or(0);
        let bands = pbands.map(|(o, _)| b[o]).unwrap_or(1);
        let e = [f32_at(b, e1), f32_at(b, e2), f32_at(b, e3)].map(|v| v as f64);
        let indexed = p > 0 && err == 0 && bands > 0;
        if indexed && !e.iter().all(|v| v.is_finite()) {
            return Err(Error::input(crc, None, Some("Euler1"), format!("point {i}: non-finite Euler angle")));
        }
        q.push(if indexed { from_bunge(e[0], e[1], e[2]) } else { Quat::IDENTITY });
        ph.push(if indexed { p } else { 0 });
        x.push((i % nx) as f64 * dx);
        y.push((i / nx) as f64 * dy);
        for &(o, size, name) in &layout {
            if let Some(v) = fields.get_mut(name) {
                v.push(if size == 4 { f32_at(b, o) } else { b[o] as f32 });
            }
        }
    }
    Ok(EbsdMap {
        source: PathBuf::from(crc),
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
        frame_note: "Oxford .cpr/.crc: Euler angles already in the map frame; no rotation".into(),
    })
}
