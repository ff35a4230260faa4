//! The tensile section of the report, from `results.json` and the plots: the DEM
//! targets, the calibration targets beside them, Eq. 4, the seed tables, the measured
//! curves and the creep summaries.

use std::path::Path;

use crate::error::{Error, Result};
use crate::io::read_json;
use crate::report::{fmt_sig, Block, Comparison};
use crate::tensile::crss::CrssCalibration;
use crate::tensile::seed_tables::{CalibrationTargets, Table3Row, Table4Row, Table5Row, Targets};

use super::results::{mean_sd, props_of, CurveResult, GroupStat};

fn f(x: f64) -> String {
    fmt_sig(x, 4)
}
fn f4(x: f64) -> String {
    fmt_sig(x, 4)
}
fn fo(x: Option<f64>) -> String {
    x.map_or("—".into(), f)
}

/// The calibration targets beside the Tables 2–4 targets (and the seed's own DEM row).
fn calibration_blocks(c: &CalibrationTargets, t: &Targets) -> Vec<Block> {
    let range = |r: Option<[f64; 2]>, k: f64| r.map_or("—".into(), |[a, b]| format!("{}–{}", f(a * k), f(b * k)));
    let num = c.numerical.as_ref();
    let rows = vec![
        ("E (GPa)", c.E_GPa, c.spread.E_GPa, 1.0, Some(t.E_GPa), num.map(|n| n.E_GPa)),
        ("0.2 % yield (MPa)", c.yield_0p2_MPa, c.spread.yield_0p2_MPa, 1.0, Some(t.yield_0p2_MPa), num.map(|n| n.yield_0p2_MPa)),
        ("UTS (MPa)", c.uts_MPa, c.spread.uts_MPa, 1.0, Some(t.uts_MPa), num.map(|n| n.uts_MPa)),
        ("strain to failure (%)", c.failure_strain.map(|x| 100.0 * x), c.spread.failure_strain, 100.0, Some(100.0 * t.failure_strain), num.map(|n| 100.0 * n.failure_strain)),
        ("proportional limit (MPa)", c.proportional_limit_MPa, None, 1.0, Some(t.proportional_limit_MPa), None),
    ];
    let n_exp = c.experiments.len();
    vec![
        Block::Heading(format!("Calibration targets of the plastic DEM ({})", c.source)),
        Block::Text(format!(
            "The calibrate and dem stages calibrate to these ({}{}); the Tables 2–4 targets above are the second, independent comparison (scene key tensile.calibration = \"table14\" or \"tables2-4\").",
            c.file,
            if n_exp > 0 { format!(", mean of {n_exp} experiments") } else { String::new() }
        )),
        Block::Table {
            caption: format!("Calibration targets ({}) beside the Tables 2–4 targets at ε̇ = {:.2e} /s", c.source, t.strain_rate_per_s),
            header: ["quantity", "calibration target", "range", "Tables 2–4", "seed DEM (Table 14, Numerical)"].map(String::from).to_vec(),
            rows: rows
                .into_iter()
                .map(|(name, val, sp, k, t24, dem)| vec![name.to_owned(), fo(val), range(sp, k), fo(t24), fo(dem)])
                .collect(),
        },
    ]
}

/// Build the report section from `results.json` and the plots in `dir`.
pub fn report_blocks(dir: &Path) -> Result<Vec<Block>> {
    let v: serde_json::Value = read_json(&dir.join("results.json"))?;
    let mut b = target_blocks(dir, &v)?;
    b.extend(seed_table_blocks(&v));
    b.extend(curve_blocks(dir, &v));
    b.extend(creep_blocks(dir, &v));
    Ok(b)
}

/// The DEM targets from Tables 2–4, the calibration targets beside them, Eq. 4's
/// calibration against Table 2, the warnings and the rate sensitivity.
fn target_blocks(dir: &Path, v: &serde_json::Value) -> Result<Vec<Block>> {
    let mut b = Vec::new();
    let targets: Targets = serde_json::from_value(v["targets"].clone())
        .map_err(|e| Error::input(dir.join("results.json"), None, Some("targets"), e.to_string()))?;
    let cal: CrssCalibration = serde_json::from_value(v["crss_calibration"].clone())
        .map_err(|e| Error::input(dir.join("results.json"), None, Some("crss_calibration"), e.to_string()))?;
    b.push(Block::Heading("DEM targets at 600 °C (from the seed's Tables 2–4)".into()));
    let src = &v["targets_source"];
    b.push(Block::Table {
        caption: format!("Targets at ε̇ = {:.2e} /s", targets.strain_rate_per_s),
        header: vec!["target".into(), "value".into(), "derived from".into()],
        rows: vec![
            vec!["E_GPa".into(), f(targets.E_GPa), src["E_GPa"].as_str().unwrap_or("").into()],
            vec![
                "proportional_limit_MPa".into(),
                f(targets.proportional_limit_MPa),
                src["proportional_limit_MPa"].as_str().unwrap_or("").into(),
            ],
            vec!["crss_MPa".into(), f(targets.crss_MPa), src["crss_MPa"].as_str().unwrap_or("").into()],
            vec!["yield_0p2_MPa".into(), f(targets.yield_0p2_MPa), src["yield_0p2_MPa"].as_str().unwrap_or("").into()],
            vec!["uts_MPa".into(), f(targets.uts_MPa), src["uts_MPa"].as_str().unwrap_or("").into()],
            vec![
                "failure_strain".into(),
                f(targets.failure_strain),
                src["failure_strain"].as_str().unwrap_or("").into(),
            ],
        ],
    });
    b.push(Block::Warning(
        "The seed tabulates no UTS at 600 °C: the UTS target is Table 4's fracture stress, a lower bound of the UTS."
            .into(),
    ));
    if let Some(c) = v.get("calibration").filter(|c| !c.is_null()) {
        let c: CalibrationTargets = serde_json::from_value(c.clone())
            .map_err(|e| Error::input(dir.join("results.json"), None, Some("calibration"), e.to_string()))?;
        b.extend(calibration_blocks(&c, &targets));
    }
    b.push(Block::Heading("CRSS by Eq. 4".into()));
    b.push(Block::Text(format!(
        "M = {} ({}), M·F = σ_P,ref/τ_ref = {:.2}/{:.1} = {:.3}, F = {:.3}; reference rate {:.2e} /s.",
        f(cal.taylor_factor),
        cal.taylor_source,
        cal.sigma_p_ref_pa / 1e6,
        cal.tau_ref_pa / 1e6,
        cal.mf,
        cal.strengthening_factor,
        cal.rate_ref_per_s
    )));
    let mut rows = vec![Comparison::new("M·F", "", cal.mf, Some(9.04), "seed section 2.1.6.3")];
    for r in v["seed_table2_check"].as_array().into_iter().flatten() {
        rows.push(Comparison::new(
            &format!("CRSS at {:.2e} /s", r["strain_rate_per_s"].as_f64().unwrap_or(f64::NAN)),
            "MPa",
            r["crss_eq4_MPa"].as_f64().unwrap_or(f64::NAN),
            r["crss_table_MPa"].as_f64(),
            "seed Table 2",
        ));
    }
    b.push(Block::Comparisons {
        caption: "Eq. 4 on Table 2's proportional limits against Table 2's CRSS column".into(),
        rows,
    });
    for w in v["warnings"].as_array().into_iter().flatten() {
        b.push(Block::Warning(w.as_str().unwrap_or("").into()));
    }
    if let Some(rs) = v.get("rate_sensitivity") {
        b.push(Block::Text(format!(
            "Strain-rate sensitivity of the seed's data, m = d ln σ/d ln ε̇: proportional limit {}, plateau stress {} (negative: the PLC regime), E {}.",
            fo(rs["m_proportional_limit"].as_f64()),
            fo(rs["m_plateau"].as_f64()),
            fo(rs["m_E"].as_f64())
        )));
    }
    if dir.join("rate_sensitivity.png").exists() {
        b.push(Block::Image {
            path: "rate_sensitivity.png".into(),
            caption: "Strength against strain rate (Figures 14a, 16)".into(),
        });
    }
    Ok(b)
}

/// The seed's Tables 3 and 4 (reference values) and Table 4's per-rate statistics.
fn seed_table_blocks(v: &serde_json::Value) -> Vec<Block> {
    let mut b = Vec::new();
    // Seed tables.
    let seed = &v["seed"];
    let t3: Vec<Table3Row> = serde_json::from_value(seed["table3"].clone()).unwrap_or_default();
    let t4: Vec<Table4Row> = serde_json::from_value(seed["table4"].clone()).unwrap_or_default();
    b.push(Block::Table {
        caption: "Seed Table 3: Stage-I plateau (reference values)".into(),
        header: vec!["rate (1/s)".into(), "σ_plateau (MPa)".into(), "Δε_plateau (%)".into()],
        rows: t3
            .iter()
            .map(|r| vec![format!("{:.2e}", r.rate_per_s), f(r.plateau_stress_mpa), f(r.plateau_range_percent)])
            .collect(),
    });
    b.push(Block::Table {
        caption: "Seed Table 4: fracture (reference values)".into(),
        header: vec![
            "rate (1/s)".into(),
            "fracture stress (MPa)".into(),
            "fracture strain".into(),
            "reduction of area".into(),
        ],
        rows: t4
            .iter()
            .map(|r| {
                vec![
                    format!("{:.2e}", r.rate_per_s),
                    f(r.fracture_stress_mpa),
                    f(r.fracture_strain),
                    f(r.reduction_of_area),
                ]
            })
            .collect(),
    });
    let mut rates4: Vec<f64> = t4.iter().map(|r| r.rate_per_s).collect();
    rates4.sort_by(|a, b| a.total_cmp(b));
    rates4.dedup();
    b.push(Block::Table {
        caption: "Seed Table 4 per rate: mean ± sample standard deviation of the three specimens".into(),
        header: vec![
            "rate (1/s)".into(),
            "n".into(),
            "fracture stress (MPa)".into(),
            "fracture strain".into(),
            "reduction of area".into(),
        ],
        rows: rates4
            .iter()
            .map(|&r| {
                let g: Vec<&Table4Row> = t4.iter().filter(|x| x.rate_per_s == r).collect();
                let ms = |f: &dyn Fn(&Table4Row) -> f64| {
                    let (m, s) = mean_sd(&g.iter().map(|x| f(x)).collect::<Vec<_>>());
                    format!("{} ± {}", f4(m), fmt_sig(s, 2))
                };
                vec![
                    format!("{r:.2e}"),
                    g.len().to_string(),
                    ms(&|x| x.fracture_stress_mpa),
                    ms(&|x| x.fracture_strain),
                    ms(&|x| x.reduction_of_area),
                ]
            })
            .collect(),
    });
    b
}

/// The measured curves: properties, references, group statistics, hardening fits and
/// each curve's figures.
fn curve_blocks(dir: &Path, v: &serde_json::Value) -> Vec<Block> {
    let mut b = Vec::new();
    // Curves.
    let curves: Vec<CurveResult> = serde_json::from_value(v["curves"].clone()).unwrap_or_default();
    if !curves.is_empty() {
        b.push(Block::Heading("Measured curves".into()));
        b.push(Block::Table {
            caption: "Properties per curve (E and proportional limit by the R² procedure, \"unreliable\" where no section reaches r2_min; CRSS by Eq. 4 with the calibration above)".into(),
            header: [
                "curve", "rate (1/s)", "E (GPa)", "σ_P (MPa)", "R²max", "CRSS (MPa)", "σ0.2 (MPa)", "UTS (MPa)", "e_u", "σ_f (MPa)", "e_f",
                "σ_plateau (MPa)", "Δε_plateau (%)", "serrations",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows: curves
                .iter()
                .map(|r| {
                    let p = &r.properties;
                    vec![
                        r.name.clone(),
                        r.strain_rate_per_s.map_or("—".into(), |x| format!("{x:.2e}")),
                        if p.E_reliable { f(p.E_GPa) } else { format!("{} (unreliable)", f(p.E_GPa)) },
                        f(p.proportional_limit_MPa),
                        format!("{:.5}", p.r2_max),
                        f(r.crss_MPa),
                        fo(p.yield_0p2_MPa),
                        f(p.uts_MPa),
                        f(p.uniform_elongation),
                        fo(p.fracture_stress_MPa),
                        fo(p.fracture_strain),
                        fo(p.plateau_stress_MPa),
                        fo(p.plateau_strain_range_percent),
                        format!("{} ({})", p.serrations.count, p.serrations.kind),
                    ]
                })
                .collect(),
        });
        let mut cmp = Vec::new();
        for r in &curves {
            for (k, refv) in &r.reference {
                let val = props_of(r).into_iter().find(|x| x.0 == k).and_then(|x| x.1);
                if let Some(val) = val {
                    let unit = if k.ends_with("_GPa") {
                        "GPa"
                    } else if k.ends_with("_MPa") {
                        "MPa"
                    } else {
                        ""
                    };
                    cmp.push(Comparison::new(&format!("{}: {k}", r.name), unit, val, Some(*refv), &r.reference_source));
                }
            }
        }
        if !cmp.is_empty() {
            b.push(Block::Comparisons {
                caption: "Measured curves against their source notes and handbook values".into(),
                rows: cmp,
            });
        }
        let groups: Vec<GroupStat> = serde_json::from_value(v["groups"].clone()).unwrap_or_default();
        let keys = ["E_GPa", "proportional_limit_MPa", "yield_0p2_MPa", "uts_MPa", "fracture_strain"];
        b.push(Block::Table {
            caption: "Mean ± sample standard deviation per group (rate, material, temperature)".into(),
            header: std::iter::once("group".to_string())
                .chain(std::iter::once("n".into()))
                .chain(keys.iter().map(|s| s.to_string()))
                .collect(),
            rows: groups
                .iter()
                .map(|g| {
                    let mut row = vec![g.group.clone(), g.n.to_string()];
                    for k in keys {
                        row.push(g.stats.get(k).map_or("—".into(), |(m, s)| format!("{} ± {}", f(*m), fmt_sig(*s, 2))));
                    }
                    row
                })
                .collect(),
        });
        b.push(Block::Table {
            caption:
                "Stage-II hardening: Kocks–Mecking (θ = θ0(1 − σ/σs)) beside Ramberg–Osgood (ε = σ/E + 0.002(σ/σ0)^n)"
                    .into(),
            header: [
                "curve",
                "θ0 (MPa)",
                "σs (MPa)",
                "R² θ(σ)",
                "RMS Voce (MPa)",
                "n",
                "σ0 (MPa)",
                "RMS R–O (MPa)",
                "notes",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows: curves
                .iter()
                .map(|r| {
                    let p = &r.properties;
                    vec![
                        r.name.clone(),
                        fo(p.km_theta0_MPa),
                        fo(p.km_saturation_MPa),
                        fo(p.km_r2),
                        fo(p.km_rms_MPa),
                        fo(p.ro_n),
                        fo(p.ro_sigma0_MPa),
                        fo(p.ro_rms_MPa),
                        p.hardening_notes.join("; "),
                    ]
                })
                .collect(),
        });
        for r in &curves {
            b.push(Block::Heading(format!("{} — {}", r.name, r.material)));
            b.push(Block::Text(format!(
                "{}; {} points in the loading envelope ({} removed as unloading/duplicates, {} unloading segment(s)); toe/preload shift {:.2e}; rate {} ({}).",
                r.provenance,
                r.properties.points,
                r.properties.removed_points,
                r.properties.unloading_segments,
                r.properties.strain_shift,
                r.strain_rate_per_s.map_or("—".into(), |x| format!("{x:.2e} /s")),
                r.rate_source
            )));
            for (stem, cap) in [
                ("curve", "stress–strain curve with the fitted line, proportional limit, 0.2 % offset yield, UTS and fracture"),
                ("elastic", "elastic region and the R² fit"),
                ("r2", "R² against the high-bound stress (Figure 12)"),
                ("hardening", "hardening rate against stress with the Kocks–Mecking line"),
                ("stage2", "Stage II: Kocks–Mecking (Voce) and Ramberg–Osgood (Figure 15)"),
                ("serrations", "stress drops and their moving averages (Figure 18)"),
            ] {
                let pth = format!("{stem}_{}.png", r.name);
                if dir.join(&pth).exists() {
                    b.push(Block::Image { path: pth.into(), caption: format!("{}: {cap}", r.name) });
                }
            }
        }
        if dir.join("serration_map.png").exists() {
            b.push(Block::Image { path: "serration_map.png".into(), caption: "Serration map (Figure 17b)".into() });
        }
    }
    b
}

/// The creep curves against Table 5 and the Norton exponent.
fn creep_blocks(dir: &Path, v: &serde_json::Value) -> Vec<Block> {
    let mut b = Vec::new();
    let seed = &v["seed"];
    // Creep.
    if let Some(cs) = v["creep"].as_array().filter(|a| !a.is_empty()) {
        b.push(Block::Heading("Creep".into()));
        let t5: Vec<Table5Row> = serde_json::from_value(seed["table5"].clone()).unwrap_or_default();
        let find = |k: &str| t5.iter().find(|r| r.property == k);
        for c in cs {
            let name = c["name"].as_str().unwrap_or("");
            b.push(Block::Text(format!(
                "{name} at {} MPa: minimum creep rate {} /h at {} h, steady-state rate {} /h.",
                fo(c["stress_MPa"].as_f64()),
                fo(c["min_rate_per_h"].as_f64()),
                fo(c["min_rate_time_h"].as_f64()),
                fo(c["steady_rate_per_h"].as_f64())
            )));
            let mut rows = Vec::new();
            for r in c["rate_at"].as_array().into_iter().flatten() {
                let th = r["time_h"].as_f64().unwrap_or(f64::NAN);
                let val = r["rate_per_h"].as_f64().unwrap_or(f64::NAN);
                let refv =
                    if (th - 400.0).abs() < 1e-9 { find("creep_rate_400h").map(|x| x.netl / 100.0) } else { None };
                let ex = if r["extrapolated"].as_bool().unwrap_or(false) { " (extrapolated)" } else { "" };
                rows.push(Comparison::new(
                    &format!("creep rate at {th} h{ex}"),
                    "1/h",
                    val,
                    refv,
                    "seed Table 5, NETL (printed %/h)",
                ));
            }
            for r in c["time_to_strain"].as_array().into_iter().flatten() {
                let e = r["strain"].as_f64().unwrap_or(f64::NAN);
                let val = r["time_h"].as_f64().unwrap_or(f64::NAN);
                let key = if (e - 0.02).abs() < 1e-12 {
                    "time_to_2pct"
                } else if (e - 0.04).abs() < 1e-12 {
                    "time_to_4pct"
                } else {
                    ""
                };
                let ex = if r["extrapolated"].as_bool().unwrap_or(false) { " (extrapolated)" } else { "" };
                rows.push(Comparison::new(
                    &format!("time to {}% creep strain{ex}", fmt_sig(100.0 * e, 3)),
                    "h",
                    val,
                    find(key).map(|x| x.netl),
                    "seed Table 5, NETL",
                ));
            }
            b.push(Block::Comparisons { caption: format!("{name}: creep summary against Table 5"), rows });
            let pth = format!("creep_{name}.png");
            if dir.join(&pth).exists() {
                b.push(Block::Image { path: pth.into(), caption: format!("{name}: creep curve (Figure 21a)") });
            }
        }
        match v["norton"].as_object() {
            Some(n) => b.push(Block::Comparisons {
                caption: "Norton exponent from the creep curves' minimum rates".into(),
                rows: vec![Comparison::new("n", "", n["n"].as_f64().unwrap_or(f64::NAN), Some(6.0), "seed section 2.1.9, Figure 21b")],
            }),
            None => b.push(Block::Text(
                "Norton exponent: the scene's creep curves cover fewer than two stresses; the seed reads n ≈ 6 from Figure 21b (data not tabulated).".into(),
            )),
        }
        b.push(Block::Table {
            caption: "Seed Table 5: certified creep properties (Gould and Loveday 1990) and NETL results".into(),
            header: vec!["property".into(), "unit (as printed)".into(), "certified".into(), "S".into(), "NETL".into()],
            rows: t5
                .iter()
                .map(|r| {
                    vec![
                        r.property.clone(),
                        r.unit.clone(),
                        f(r.certified),
                        f(r.std_dev),
                        format!("{}{}", f(r.netl), if r.extrapolated { " (extrapolated)" } else { "" }),
                    ]
                })
                .collect(),
        });
    }
    b
}
