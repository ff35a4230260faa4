//! Column text EBSD maps: one point per line, the columns declared by the caller or by
//! a header line (MTEX's `export`, orix/kikuchipy text dumps, spreadsheets, OIM's
//! "export text" files).
//!
//! * Separators: whitespace, tab, comma or semicolon. With a declared decimal comma
//!   (`decimal = comma`) the comma is the decimal mark and only whitespace, tab and
//!   semicolon separate. Lines starting with `#` or `%` are comments; blank lines are
//!   skipped; `"` around a field is dropped.
//! * Columns: declared as a list (`phi1,Phi,phi2,x,y,phase`) naming every column of
//!   the file, or, when none is declared, read from the header line (the first
//!   non-comment line holding a non-number). Names are case-insensitive:
//!   `phi1`/`Euler1`, `Phi`/`Euler2`, `phi2`/`Euler3`, `x`, `y` are required; `phase`
//!   (`phase_id`) is optional; `ci`, `iq`, `mad`, `bc`, `bs`, `bands`, `error`, `fit`,
//!   `sem` are kept as quality columns (so the CI and MAD filters apply); `_` or
//!   `skip` ignores a column. A header's other names are ignored; a declared list
//!   accepts only these names. Header names may carry a unit: `phi1_deg`,
//!   `Euler1(rad)`, `x[µm]`, `x_um`.
//! * Units: Euler angles are Bunge, in the declared unit (`angles = rad|deg`, or the
//!   header's unit suffix; there is no guessing: undeclared angles are refused).
//!   Radians must lie within ±2π and degrees within ±360°, so that a wrong declaration
//!   is caught. x and y are µm.
//! * Phases: without a phase column every point is phase 1. With one, each distinct
//!   id ≥ 1 is a phase named `phase <id>`; 0 or a negative id is not indexed (MTEX's
//!   `notIndexed` is 0, orix's −1). Every phase is taken as cubic m-3m (these files
//!   carry no symmetry).
//! * Not indexed also: a non-finite angle (MTEX writes NaN), OIM's marker triple
//!   (4π, 4π, 4π), CI < 0 and Error ≠ 0 when those columns exist.
//! * Grid: square (x and y steps may differ). The steps come from the distinct x and y
//!   coordinates (their median spacing); every point must sit within 5 % of a step
//!   from a grid node, no node may hold two points, the points may come in any order.
//!   Missing nodes become not-indexed points, but at least half the nodes must be
//!   present; a checkerboard of present nodes is a hexagonal grid and is refused (write
//!   those as TSL `.ang` with `GRID: HexGrid`).
//! * Frame: the Euler angles are taken in the map frame (x right, y down, as for
//!   Oxford data) unless `euler_frame = tsl` declares OIM's frame, which gets the
//!   `.ang` reader's 90° rotation ([`super::ang::tsl_frame_rotation`]).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use super::map::{square_rows, EbsdMap, Grid, Phase, Symmetry};
use super::text;
use crate::error::{Error, Result};
use crate::micro::orientation::from_bunge;
use crate::micro::quat::Quat;

/// A column's meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Bunge φ1.
    Phi1,
    /// Bunge Φ.
    BigPhi,
    /// Bunge φ2.
    Phi2,
    /// x, µm.
    X,
    /// y, µm.
    Y,
    /// Phase id.
    Phase,
    /// A quality column kept under this name (`CI`, `MAD`, ...).
    Quality(&'static str),
    /// Not read.
    Ignore,
}

/// Unit of the Euler angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AngleUnit {
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
}

impl AngleUnit {
    /// `rad`/`radians` or `deg`/`degrees`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rad" | "radian" | "radians" => Ok(AngleUnit::Rad),
            "deg" | "degree" | "degrees" | "°" => Ok(AngleUnit::Deg),
            _ => Err(format!("`{s}` is not an angle unit; expected rad or deg")),
        }
    }
}

/// Reference frame of the Euler angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EulerFrame {
    /// The map frame (x right, y down); no rotation.
    Map,
    /// OIM's frame, 90° about the normal from the map frame (as in `.ang`).
    Tsl,
}

impl EulerFrame {
    /// `map` or `tsl`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "map" => Ok(EulerFrame::Map),
            "tsl" | "oim" | "edax" => Ok(EulerFrame::Tsl),
            _ => Err(format!("`{s}` is not an Euler frame; expected map (no rotation) or tsl (OIM's, rotated 90° as in .ang)")),
        }
    }
}

/// Parse a decimal-mark declaration: `point` (`.`) → false, `comma` (`,`) → true.
pub fn parse_decimal(s: &str) -> std::result::Result<bool, String> {
    match s.trim().to_ascii_lowercase().as_str() {
        "point" | "dot" | "." => Ok(false),
        "comma" | "," => Ok(true),
        _ => Err(format!("`{s}` is not a decimal mark; expected point or comma")),
    }
}

/// How to read a column text file. The default declares nothing: the columns come
/// from the header line.
#[derive(Debug, Clone, Default)]
pub struct TextOptions {
    /// Declared columns (every column of the file, in order).
    pub columns: Option<Vec<Column>>,
    /// Declared angle unit.
    pub angles: Option<AngleUnit>,
    /// Decimal comma.
    pub decimal_comma: bool,
    /// Declared Euler frame (default: the map frame).
    pub frame: Option<EulerFrame>,
}

impl TextOptions {
    /// Is anything declared that only column text uses?
    pub fn declares_text_options(&self) -> bool {
        self.columns.is_some() || self.angles.is_some() || self.decimal_comma || self.frame.is_some()
    }
}

/// The accepted column names, for messages.
pub const ACCEPTED_COLUMNS: &str = "phi1 (or Euler1), Phi (Euler2), phi2 (Euler3), x, y — required; phase — optional; \
     ci, iq, mad, bc, bs, bands, error, fit, sem — kept as quality columns; _ or skip — ignored";

/// A header or declared name → its column and the unit its suffix gives, if any.
pub fn column_of_name(raw: &str) -> Option<(Column, Option<AngleUnit>)> {
    let mut n = raw.trim().trim_matches('"').trim().to_lowercase().replace('µ', "u").replace('μ', "u");
    let mut unit = None;
    for (suffix, u) in [
        ("_deg", Some(AngleUnit::Deg)),
        ("(deg)", Some(AngleUnit::Deg)),
        ("[deg]", Some(AngleUnit::Deg)),
        ("_rad", Some(AngleUnit::Rad)),
        ("(rad)", Some(AngleUnit::Rad)),
        ("[rad]", Some(AngleUnit::Rad)),
        ("_um", None),
        ("(um)", None),
        ("[um]", None),
    ] {
        if let Some(s) = n.strip_suffix(suffix) {
            n = s.trim_end().to_owned();
            unit = u;
            break;
        }
    }
    let c = match n.as_str() {
        "phi1" | "euler1" | "φ1" | "phi_1" => Column::Phi1,
        "phi" | "euler2" | "φ" => Column::BigPhi,
        "phi2" | "euler3" | "φ2" | "phi_2" => Column::Phi2,
        "x" => Column::X,
        "y" => Column::Y,
        "phase" | "phase_id" | "phaseid" | "phase_index" => Column::Phase,
        "ci" => Column::Quality("CI"),
        "iq" => Column::Quality("IQ"),
        "mad" => Column::Quality("MAD"),
        "bc" => Column::Quality("BC"),
        "bs" => Column::Quality("BS"),
        "bands" => Column::Quality("Bands"),
        "error" => Column::Quality("Error"),
        "fit" => Column::Quality("Fit"),
        "sem" => Column::Quality("SEM"),
        "_" | "skip" | "-" => Column::Ignore,
        _ => return None,
    };
    let angle = matches!(c, Column::Phi1 | Column::BigPhi | Column::Phi2);
    Some((c, if angle { unit } else { None }))
}

/// Parse a declared column list (`phi1,Phi,phi2,x,y,phase`; commas or whitespace).
pub fn parse_columns(spec: &str) -> std::result::Result<Vec<Column>, String> {
    let names: Vec<&str> = spec.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
    let mut cols = Vec::with_capacity(names.len());
    for n in &names {
        let (c, _) = column_of_name(n).ok_or_else(|| format!("`{spec}`: unknown column `{n}`; accepted: {ACCEPTED_COLUMNS}"))?;
        if c != Column::Ignore && cols.contains(&c) {
            return Err(format!("`{spec}`: column `{n}` is given twice"));
        }
        cols.push(c);
    }
    check_required(&cols).map_err(|m| format!("`{spec}`: {m}; accepted: {ACCEPTED_COLUMNS}"))?;
    Ok(cols)
}

fn check_required(cols: &[Column]) -> std::result::Result<(), String> {
    let missing: Vec<&str> = [(Column::Phi1, "phi1"), (Column::BigPhi, "Phi"), (Column::Phi2, "phi2"), (Column::X, "x"), (Column::Y, "y")]
        .iter()
        .filter(|(c, _)| !cols.contains(c))
        .map(|(_, n)| *n)
        .collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!("missing the required column(s) {}", missing.join(", ")))
    }
}

/// Read a column text map.
pub fn read(path: &Path, opt: &TextOptions) -> Result<EbsdMap> {
    parse(&text::load(path, "column")?, path, opt)
}

/// One axis of a grid: origin, step, node count.
#[derive(Debug)]
struct Axis {
    origin: f64,
    step: Option<f64>,
    nodes: usize,
}

/// The grid axis of a set of coordinates: distinct values, their median spacing as the
/// step, refined over the whole range when that changes it by less than 5 %.
/// `Err((value, origin, step))`: a coordinate off the grid.
fn axis(values: &[f64]) -> std::result::Result<Axis, (f64, f64, f64)> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup();
    if v.len() == 1 {
        return Ok(Axis { origin: v[0], step: None, nodes: 1 });
    }
    let mut gaps: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_by(|a, b| a.total_cmp(b));
    let s0 = gaps[gaps.len() / 2];
    let range = v[v.len() - 1] - v[0];
    let steps = (range / s0).round().max(1.0);
    let s = if (range / steps - s0).abs() <= 0.05 * s0 { range / steps } else { s0 };
    if let Some(&bad) = v.iter().find(|&&x| {
        let k = ((x - v[0]) / s).round();
        (x - v[0] - k * s).abs() > 0.05 * s
    }) {
        return Err((bad, v[0], s));
    }
    Ok(Axis { origin: v[0], step: Some(s), nodes: (range / s).round() as usize + 1 })
}

/// Parse column text (`path` is used in messages).
pub fn parse(text: &str, path: &Path, opt: &TextOptions) -> Result<EbsdMap> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let comma = opt.decimal_comma;
    let split = |line: &str| -> Vec<String> {
        line.split(|c: char| c.is_whitespace() || c == ';' || (!comma && c == ','))
            .filter(|s| !s.is_empty())
            .map(|s| {
                let s = s.trim_matches('"');
                if comma {
                    s.replace(',', ".")
                } else {
                    s.to_owned()
                }
            })
            .collect()
    };
    let is_num = |s: &str| s.parse::<f64>().is_ok();
    let mut rows: Vec<(usize, Vec<String>)> = Vec::new();
    let mut header: Option<(usize, Vec<String>)> = None;
    for (ln, line) in text::lines(text) {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with('%') {
            continue;
        }
        let f = split(t);
        if header.is_none() && rows.is_empty() && f.iter().any(|s| !is_num(s)) {
            header = Some((ln + 1, f));
        } else {
            rows.push((ln + 1, f));
        }
    }
    // the columns and the angle unit
    let mut unit = opt.angles;
    let cols: Vec<Column> = match (&opt.columns, &header) {
        (Some(c), _) => c.clone(),
        (None, Some((hl, names))) => {
            let mut cols = Vec::with_capacity(names.len());
            for n in names {
                match column_of_name(n) {
                    Some((c, u)) => {
                        if c != Column::Ignore && cols.contains(&c) {
                            return Err(Error::input(path, Some(*hl), Some(n), "column name given twice in the header line"));
                        }
                        if let Some(u) = u {
                            match unit {
                                Some(d) if d != u && opt.angles.is_some() => {
                                    return Err(Error::input(path, Some(*hl), Some(n), format!("the header says {u:?} but the angles are declared {d:?}")))
                                }
                                _ => unit = Some(u),
                            }
                        }
                        cols.push(c);
                    }
                    None => cols.push(Column::Ignore),
                }
            }
            check_required(&cols).map_err(|m| {
                Error::input(path, Some(*hl), None, format!("header line {names:?}: {m}; accepted names: {ACCEPTED_COLUMNS} (or declare the columns)"))
            })?;
            cols
        }
        (None, None) => {
            return Err(Error::input(
                path,
                rows.first().map(|r| r.0),
                None,
                format!("no header line naming the columns; declare them (e.g. --columns phi1,Phi,phi2,x,y,phase); accepted: {ACCEPTED_COLUMNS}"),
            ))
        }
    };
    let unit = unit.ok_or_else(|| {
        Error::input(path, None, None, "the unit of the Euler angles is not declared: give --angles rad|deg (scene: [micro] angles = \"rad\"|\"deg\")")
    })?;
    if rows.is_empty() {
        return Err(Error::input(path, None, None, "no data lines"));
    }
    let frame = opt.frame.unwrap_or(EulerFrame::Map);
    let at = |c: Column| cols.iter().position(|&k| k == c);
    let (i1, i2, i3, ix, iy) = (at(Column::Phi1).unwrap_or(0), at(Column::BigPhi).unwrap_or(0), at(Column::Phi2).unwrap_or(0), at(Column::X).unwrap_or(0), at(Column::Y).unwrap_or(0));
    let iphase = at(Column::Phase);
    let quality: Vec<(&'static str, usize)> = cols.iter().enumerate().filter_map(|(i, c)| if let Column::Quality(n) = c { Some((*n, i)) } else { None }).collect();
    let label = |i: usize| -> String {
        match cols[i] {
            Column::Phi1 => "phi1".into(),
            Column::BigPhi => "Phi".into(),
            Column::Phi2 => "phi2".into(),
            Column::X => "x".into(),
            Column::Y => "y".into(),
            Column::Phase => "phase".into(),
            Column::Quality(n) => n.into(),
            Column::Ignore => format!("column {}", i + 1),
        }
    };
    let (lim, marker) = match unit {
        AngleUnit::Rad => (2.0 * std::f64::consts::PI + 1e-3, 4.0 * std::f64::consts::PI - 1e-3),
        AngleUnit::Deg => (360.0 + 1e-3, f64::INFINITY),
    };
    let rot = super::ang::tsl_frame_rotation();
    let n = rows.len();
    let (mut xs, mut ys, mut qs, mut ph) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut qual: Vec<Vec<f32>> = vec![Vec::with_capacity(n); quality.len()];
    for (ln, f) in &rows {
        let ln = *ln;
        if f.len() != cols.len() {
            let basis = if opt.columns.is_some() { "the declared columns" } else { "the header line" };
            let hint = if f.len() < cols.len() {
                " (truncated file?)"
            } else if !comma && text::lines(text).nth(ln - 1).map_or(false, |(_, l)| l.contains(',')) {
                " (a decimal comma? declare it: --decimal comma, scene [micro] decimal = \"comma\")"
            } else {
                ""
            };
            return Err(Error::input(path, Some(ln), None, format!("line has {} columns; {basis} name {}{hint}", f.len(), cols.len())));
        }
        let val = |i: usize| -> Result<f64> {
            f[i].parse::<f64>().map_err(|_| Error::input(path, Some(ln), Some(&label(i)), format!("not a number: `{}`", f[i])))
        };
        let e = [val(i1)?, val(i2)?, val(i3)?];
        let (x, y) = (val(ix)?, val(iy)?);
        if !(x.is_finite() && y.is_finite()) {
            return Err(Error::input(path, Some(ln), Some(if x.is_finite() { "y" } else { "x" }), "non-finite coordinate"));
        }
        let mut indexed = e.iter().all(|v| v.is_finite()) && !e.iter().all(|v| *v >= marker);
        if indexed {
            if let Some(k) = e.iter().position(|v| v.abs() > lim) {
                let (idx, hint) = match unit {
                    AngleUnit::Rad => ([i1, i2, i3][k], "outside ±2π: the angles look like degrees (declare deg)"),
                    AngleUnit::Deg => ([i1, i2, i3][k], "outside ±360°"),
                };
                return Err(Error::input(path, Some(ln), Some(&label(idx)), format!("Euler angle {} is {hint}", e[k])));
            }
        }
        let p = match iphase {
            Some(i) => {
                let v = val(i)?;
                if !(v.is_finite() && v.fract() == 0.0 && v.abs() < 1e9) {
                    return Err(Error::input(path, Some(ln), Some("phase"), format!("phase id `{}` is not a whole number", f[i])));
                }
                if v <= 0.0 {
                    indexed = false;
                    0
                } else {
                    v as u32
                }
            }
            None => 1,
        };
        for (k, &(name, i)) in quality.iter().enumerate() {
            let v = val(i)?;
            if (name == "CI" && v < 0.0) || (name == "Error" && v != 0.0) {
                indexed = false;
            }
            qual[k].push(v as f32);
        }
        let q = if indexed {
            let e = if unit == AngleUnit::Deg { e.map(f64::to_radians) } else { e };
            let g = from_bunge(e[0], e[1], e[2]);
            if frame == EulerFrame::Tsl { g.mul(&rot) } else { g }.positive()
        } else {
            Quat::IDENTITY
        };
        qs.push(q);
        ph.push(if indexed { p } else { 0 });
        xs.push(x);
        ys.push(y);
    }
    // the grid
    let off_grid = |what: &str, (v, origin, step): (f64, f64, f64), coords: &[f64]| {
        let i = coords.iter().position(|&c| c == v).unwrap_or(0);
        Error::input(
            path,
            Some(rows[i].0),
            Some(what),
            format!(
                "{what} = {v} µm is off the grid {what}₀ + k·step ({what}₀ = {origin} µm, step {step:.6} µm: the median spacing of the distinct {what} coordinates); the column reader needs a square grid"
            ),
        )
    };
    let ax = axis(&xs).map_err(|b| off_grid("x", b, &xs))?;
    let ay = axis(&ys).map_err(|b| off_grid("y", b, &ys))?;
    let (sx, sy) = match (ax.step, ay.step) {
        (Some(a), Some(b)) => (a, b),
        (Some(a), None) => (a, a),
        (None, Some(b)) => (b, b),
        (None, None) => return Err(Error::input(path, None, Some("x"), format!("all {n} points share one position: not a map"))),
    };
    let cells = ax.nodes.saturating_mul(ay.nodes);
    if cells > 2 * n {
        return Err(Error::input(
            path,
            None,
            Some("x"),
            format!("the {n} points fill only {n} of the {} × {} nodes of the grid their coordinates define (steps {sx:.4} × {sy:.4} µm): not a square-grid map", ax.nodes, ay.nodes),
        ));
    }
    let mut slot = vec![usize::MAX; cells];
    for i in 0..n {
        let c = ((xs[i] - ax.origin) / sx).round() as usize;
        let r = ((ys[i] - ay.origin) / sy).round() as usize;
        let k = r * ax.nodes + c;
        if slot[k] != usize::MAX {
            return Err(Error::input(
                path,
                Some(rows[i].0),
                Some("x"),
                format!("point ({}, {}) µm is the grid node of line {} again (duplicate point)", xs[i], ys[i], rows[slot[k]].0),
            ));
        }
        slot[k] = i;
    }
    if ax.nodes > 1 && ay.nodes > 1 {
        let parity: BTreeSet<usize> = (0..cells).filter(|&k| slot[k] != usize::MAX).map(|k| (k / ax.nodes + k % ax.nodes) % 2).collect();
        if parity.len() == 1 {
            return Err(Error::input(
                path,
                None,
                Some("x"),
                "alternate rows are shifted by half a step (a hexagonal grid); the column reader reads square grids — write it as a TSL .ang with `GRID: HexGrid`",
            ));
        }
    }
    let missing = cells - n;
    let mut q = vec![Quat::IDENTITY; cells];
    let mut phase = vec![0u32; cells];
    let mut fields: BTreeMap<String, Vec<f32>> = quality.iter().map(|(k, _)| (k.to_string(), vec![f32::NAN; cells])).collect();
    for (k, &i) in slot.iter().enumerate() {
        if i == usize::MAX {
            continue;
        }
        q[k] = qs[i];
        phase[k] = ph[i];
        for (j, (name, _)) in quality.iter().enumerate() {
            if let Some(v) = fields.get_mut(*name) {
                v[k] = qual[j][i];
            }
        }
    }
    let x_um: Vec<f64> = (0..cells).map(|k| ax.origin + (k % ax.nodes) as f64 * sx).collect();
    let y_um: Vec<f64> = (0..cells).map(|k| ay.origin + (k / ax.nodes) as f64 * sy).collect();
    let ids: BTreeSet<u32> = phase.iter().copied().filter(|&p| p != 0).collect();
    let mut phases: Vec<Phase> = ids.iter().map(|&id| Phase { id, name: format!("phase {id}"), symmetry: Symmetry::Cubic, lattice: None }).collect();
    if phases.is_empty() {
        phases.push(Phase { id: 1, name: "phase 1".into(), symmetry: Symmetry::Cubic, lattice: None });
    }
    let frame_note = format!(
        "column text ({}, {}): {}; phases taken as cubic m-3m{}",
        if unit == AngleUnit::Rad { "radians" } else { "degrees" },
        if opt.columns.is_some() { "declared columns" } else { "header columns" },
        if frame == EulerFrame::Tsl { "OIM Euler frame rotated by 90° about the sample normal into the map frame" } else { "Euler angles in the map frame; no rotation" },
        if missing > 0 { format!("; {missing} grid nodes without a point are not indexed") } else { String::new() },
    );
    Ok(EbsdMap {
        source: path.to_path_buf(),
        grid: Grid::Square,
        step_x_um: sx,
        step_y_um: sy,
        row_start: square_rows(ay.nodes, ax.nodes),
        x_um,
        y_um,
        q,
        phase,
        fields,
        phases,
        frame_note,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_accept_common_spellings_and_units() {
        assert_eq!(column_of_name("Euler1"), Some((Column::Phi1, None)));
        assert_eq!(column_of_name("PHI"), Some((Column::BigPhi, None)));
        assert_eq!(column_of_name("phi2_deg"), Some((Column::Phi2, Some(AngleUnit::Deg))));
        assert_eq!(column_of_name("Euler1(rad)"), Some((Column::Phi1, Some(AngleUnit::Rad))));
        assert_eq!(column_of_name("x[µm]"), Some((Column::X, None)));
        assert_eq!(column_of_name("\"Phase\""), Some((Column::Phase, None)));
        assert_eq!(column_of_name("MAD"), Some((Column::Quality("MAD"), None)));
        assert_eq!(column_of_name("phi3"), None);
    }

    #[test]
    fn grid_axis_from_rounded_coordinates() {
        // 0.15 µm steps written with 2 decimals (0.15, 0.30, 0.45, 0.60 exactly; a gap)
        let a = axis(&[0.0, 0.15, 0.3, 0.45, 0.75]).unwrap();
        assert_eq!(a.nodes, 6);
        assert!((a.step.unwrap() - 0.15).abs() < 1e-12);
        assert_eq!(axis(&[0.0, 1.0, 2.0, 2.5, 3.0, 4.0]).unwrap_err(), (2.5, 0.0, 1.0));
        // the outlier is the one named, not a regular node
        assert_eq!(axis(&[0.0, 1.0, 1.3]).unwrap_err().0, 1.3);
        assert_eq!(axis(&[3.0, 3.0]).unwrap().nodes, 1);
    }
}
