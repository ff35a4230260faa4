//! The scene's creep curves: minimum and steady rates, the rate at given times and the
//! time to given strains (against Table 5), each in `results.json → creep`.

use std::path::Path;

use crate::error::{Error, Result};
use crate::names;
use crate::tensile::creep::{CreepCurve, CreepSummary};
use crate::tensile::reader::{RawTable, STRAIN_UNITS, TIME_UNITS};

use super::params::CreepEntry;

/// One creep curve of the scene read (declared units) and summarised.
pub(super) fn analyse_creep(path: &Path, c: &CreepEntry) -> Result<(CreepCurve, CreepSummary, serde_json::Value)> {
    let t = RawTable::read(path, c.columns.separator.as_deref())?;
    let tc = c
        .columns
        .time_col
        .as_deref()
        .ok_or_else(|| Error::input(path, None, None, "creep curve: set columns.time_col"))?;
    let ec = c
        .columns
        .strain_col
        .as_deref()
        .ok_or_else(|| Error::input(path, None, None, "creep curve: set columns.strain_col"))?;
    let ti = t.column_index(tc)?;
    let ei = t.column_index(ec)?;
    let unit = |given: &Option<String>, key: &str, col: &str, units: &[(&str, f64)]| {
        let u = given.as_deref().ok_or_else(|| {
            Error::input(path, t.header_line, Some(col), format!("unit not declared: set columns.{key} to one of {}", names::listed(units)))
        })?;
        names::pick(&format!("columns.{key}"), u, units).map_err(|e| Error::input(path, t.header_line, Some(col), e.to_string()))
    };
    let tu = unit(&c.columns.time_unit, "time_unit", tc, TIME_UNITS)?;
    let eu = unit(&c.columns.strain_unit, "strain_unit", ec, STRAIN_UNITS)?;
    let (tv, ev) = (t.values(ti)?, t.values(ei)?);
    let (mut ts, mut es) = (Vec::new(), Vec::new());
    for (a, b) in tv.iter().zip(&ev) {
        if let (Some(a), Some(b)) = (a, b) {
            ts.push(a * tu);
            es.push(b * eu);
        }
    }
    let cc = CreepCurve::new(ts, es)
        .map_err(|e| Error::input(path, None, None, format!("creep curve `{}`: {e}", c.name)))?;
    let s = cc.summary().map_err(|e| Error::input(path, None, None, format!("creep curve `{}`: {e}", c.name)))?;
    let h = 3600.0;
    let rates: Vec<serde_json::Value> = c
        .rate_at_h
        .iter()
        .map(|&th| {
            let r = cc.rate_at(th * h, &s);
            serde_json::json!({"time_h": th, "rate_per_h": r.rate_per_s * h, "extrapolated": r.extrapolated})
        })
        .collect();
    let mut times = Vec::new();
    for &e in &c.time_to_strain {
        let r = cc.time_to(e, &s)?;
        times.push(serde_json::json!({"strain": e, "time_h": r.time_s / h, "extrapolated": r.extrapolated}));
    }
    let j = serde_json::json!({
        "name": c.name, "file": c.file, "stress_MPa": c.stress_MPa,
        "min_rate_per_h": s.min_rate_per_s * h, "min_rate_time_h": s.min_rate_time_s / h,
        "steady_rate_per_h": s.steady_rate_per_s * h, "steady_range_h": [s.steady_range_s.0 / h, s.steady_range_s.1 / h],
        "rate_at": rates, "time_to_strain": times,
    });
    Ok((cc, s, j))
}
