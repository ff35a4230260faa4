//! The per-curve results and the per-group statistics of `results.json`, and their
//! tables (`properties`, `groups`, CSV + Parquet).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::io::{write_table, Table};
use crate::tensile::analysis::CurveSummary;

/// One curve's results in `results.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CurveResult {
    /// Name.
    pub name: String,
    /// File as given in the scene.
    pub file: String,
    /// Material.
    pub material: String,
    /// Temperature, °C.
    pub temperature_C: Option<f64>,
    /// Strain rate used for grouping, 1/s.
    pub strain_rate_per_s: Option<f64>,
    /// `scene`, `measured` or `unknown`.
    pub rate_source: String,
    /// Group label.
    pub group: String,
    /// How strain and stress were read.
    pub provenance: String,
    /// Metadata lines of the file.
    pub metadata: Vec<String>,
    /// Rows dropped for blank/NaN cells.
    pub dropped_rows: usize,
    /// Single-crystal CRSS by Eq. 4, MPa.
    pub crss_MPa: f64,
    /// Properties.
    pub properties: CurveSummary,
    /// Reference values and their source.
    pub reference: BTreeMap<String, f64>,
    /// Source of the references.
    pub reference_source: String,
}

/// Mean and spread of one property over a group.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GroupStat {
    /// Group label.
    pub group: String,
    /// Curves in the group.
    pub n: usize,
    /// Mean strain rate, 1/s.
    pub rate_per_s: Option<f64>,
    /// Property → (mean, sample standard deviation; 0 for one curve).
    pub stats: BTreeMap<String, (f64, f64)>,
}
pub(super) fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    (m, sd)
}

pub(super) fn props_of(r: &CurveResult) -> Vec<(&'static str, Option<f64>)> {
    let p = &r.properties;
    vec![
        ("E_GPa", Some(p.E_GPa)),
        ("proportional_limit_MPa", Some(p.proportional_limit_MPa)),
        ("crss_MPa", Some(r.crss_MPa)),
        ("yield_0p2_MPa", p.yield_0p2_MPa),
        ("uts_MPa", Some(p.uts_MPa)),
        ("uniform_elongation", Some(p.uniform_elongation)),
        ("fracture_stress_MPa", p.fracture_stress_MPa),
        ("fracture_strain", p.fracture_strain),
        ("plateau_stress_MPa", p.plateau_stress_MPa),
        ("plateau_strain_range_percent", p.plateau_strain_range_percent),
    ]
}

/// Mean and spread of every property per group.
pub fn group_stats(results: &[CurveResult]) -> Vec<GroupStat> {
    let mut order: Vec<String> = Vec::new();
    for r in results {
        if !order.contains(&r.group) {
            order.push(r.group.clone());
        }
    }
    order
        .into_iter()
        .map(|g| {
            let members: Vec<&CurveResult> = results.iter().filter(|r| r.group == g).collect();
            let mut stats = BTreeMap::new();
            for (k, _) in props_of(members[0]) {
                let v: Vec<f64> = members
                    .iter()
                    .filter_map(|r| props_of(r).into_iter().find(|x| x.0 == k).and_then(|x| x.1))
                    .collect();
                if !v.is_empty() {
                    stats.insert(k.to_owned(), mean_sd(&v));
                }
            }
            let rates: Vec<f64> = members.iter().filter_map(|r| r.strain_rate_per_s).collect();
            GroupStat {
                group: g,
                n: members.len(),
                rate_per_s: (!rates.is_empty()).then(|| rates.iter().sum::<f64>() / rates.len() as f64),
                stats,
            }
        })
        .collect()
}

pub(super) fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

pub(super) fn write_properties_table(out: &Path, results: &[CurveResult]) -> Result<()> {
    let col = |f: &dyn Fn(&CurveResult) -> Option<f64>| results.iter().map(|r| opt(f(r))).collect::<Vec<f64>>();
    let t = Table::new()
        .str("curve", results.iter().map(|r| r.name.clone()).collect())
        .str("group", results.iter().map(|r| r.group.clone()).collect())
        .f64("strain_rate_per_s", col(&|r| r.strain_rate_per_s))
        .f64("E_GPa", col(&|r| Some(r.properties.E_GPa)))
        .i64("E_reliable", results.iter().map(|r| r.properties.E_reliable as i64).collect())
        .f64("proportional_limit_MPa", col(&|r| Some(r.properties.proportional_limit_MPa)))
        .f64("r2_max", col(&|r| Some(r.properties.r2_max)))
        .f64("crss_MPa", col(&|r| Some(r.crss_MPa)))
        .f64("yield_0p2_MPa", col(&|r| r.properties.yield_0p2_MPa))
        .f64("uts_MPa", col(&|r| Some(r.properties.uts_MPa)))
        .f64("uniform_elongation", col(&|r| Some(r.properties.uniform_elongation)))
        .f64("fracture_stress_MPa", col(&|r| r.properties.fracture_stress_MPa))
        .f64("fracture_strain", col(&|r| r.properties.fracture_strain))
        .f64("plateau_stress_MPa", col(&|r| r.properties.plateau_stress_MPa))
        .f64("plateau_strain_range_percent", col(&|r| r.properties.plateau_strain_range_percent))
        .f64("km_theta0_MPa", col(&|r| r.properties.km_theta0_MPa))
        .f64("km_saturation_MPa", col(&|r| r.properties.km_saturation_MPa))
        .f64("ro_n", col(&|r| r.properties.ro_n))
        .i64("serration_count", results.iter().map(|r| r.properties.serrations.count as i64).collect())
        .str("serration_type", results.iter().map(|r| r.properties.serrations.kind.clone()).collect());
    write_table(&out.join("properties"), &t)
}

pub(super) fn write_group_table(out: &Path, groups: &[GroupStat]) -> Result<()> {
    let keys = ["E_GPa", "proportional_limit_MPa", "yield_0p2_MPa", "uts_MPa", "fracture_strain"];
    let mut t = Table::new()
        .str("group", groups.iter().map(|g| g.group.clone()).collect())
        .i64("n", groups.iter().map(|g| g.n as i64).collect())
        .f64("strain_rate_per_s", groups.iter().map(|g| opt(g.rate_per_s)).collect());
    for k in keys {
        t = t
            .f64(&format!("{k}_mean"), groups.iter().map(|g| g.stats.get(k).map_or(f64::NAN, |s| s.0)).collect())
            .f64(&format!("{k}_sd"), groups.iter().map(|g| g.stats.get(k).map_or(f64::NAN, |s| s.1)).collect());
    }
    write_table(&out.join("groups"), &t)
}
