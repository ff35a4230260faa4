//! The stage's plots (PNG + SVG) and per-curve tables: each curve's R² table and
//! figures, the serration map, the strain-rate sensitivity, the creep curves.

use std::path::Path;

use crate::error::Result;
use crate::io::{write_table, Table};
use crate::plot::{Plot, Series};
use crate::tensile::analysis::CurveAnalysis;
use crate::tensile::creep::CreepCurve;
use crate::tensile::curve::Curve;
use crate::tensile::seed_tables::{Table2Row, Table3Row};

use super::params::CreepEntry;
use super::results::{opt, CurveResult};
/// One curve's outputs: the R² table and figure, the curve with its fitted line and
/// properties, the elastic region, the hardening figures and the stress drops.
pub(super) fn write_curve_outputs(out: &Path, name: &str, c: &Curve, a: &CurveAnalysis) -> Result<()> {
    let m = &a.modulus;
    let e = m.e_pa;
    let sc = c.shifted(m.strain_shift);
    let mpa = |v: &[f64]| v.iter().map(|x| x / 1e6).collect::<Vec<f64>>();
    // R² curve.
    write_table(
        &out.join(format!("r2_{name}")),
        &Table::new()
            .f64("high_bound_MPa", m.r2_curve.iter().map(|p| p.bound_pa / 1e6).collect())
            .f64("r2", m.r2_curve.iter().map(|p| p.r2).collect())
            .f64("slope_GPa", m.r2_curve.iter().map(|p| p.slope_pa / 1e9).collect()),
    )?;
    Plot::new(&format!("{name}: R² against the high-bound stress (Eq. 3)"), "high-bound stress (MPa)", "R²")
        .with(Series::line(
            "R²",
            m.r2_curve.iter().map(|p| p.bound_pa / 1e6).collect(),
            m.r2_curve.iter().map(|p| p.r2).collect(),
        ))
        .with(Series::points(
            &format!("max R² = {:.5} at {:.1} MPa", m.r2_max, m.proportional_limit_pa / 1e6),
            vec![m.proportional_limit_pa / 1e6],
            vec![m.r2_max],
        ))
        .save(&out.join(format!("r2_{name}")))?;
    // Curve with fitted line, proportional limit, offset yield, UTS, fracture.
    let iu = crate::tensile::properties::uts_index(&sc.stress);
    let e_pl = m.proportional_limit_pa / e;
    let line_x = vec![0.0, 1.4 * e_pl];
    let mut plot = Plot::new(
        &format!("{name}: engineering stress–strain"),
        "engineering strain (toe-compensated)",
        "engineering stress (MPa)",
    )
    .with(Series::line("measured", sc.strain.clone(), mpa(&sc.stress)))
    .with(Series::thin(
        &format!("E = {:.1} GPa", e / 1e9),
        line_x.clone(),
        line_x.iter().map(|x| e * x / 1e6).collect(),
    ))
    .with(Series::points(
        &format!("proportional limit {:.1} MPa", m.proportional_limit_pa / 1e6),
        vec![m.proportional_limit_strain - m.strain_shift],
        vec![m.proportional_limit_pa / 1e6],
    ));
    if let (Some(sy), Some(ey)) = (a.yield_pa, a.yield_strain) {
        let ox = vec![0.002, ey * 1.1];
        plot = plot
            .with(Series::thin("0.2 % offset line", ox.clone(), ox.iter().map(|x| e * (x - 0.002) / 1e6).collect()))
            .with(Series::points(&format!("0.2 % yield {:.1} MPa", sy / 1e6), vec![ey], vec![sy / 1e6]));
    }
    plot =
        plot.with(Series::points(&format!("UTS {:.1} MPa", a.uts_pa / 1e6), vec![sc.strain[iu]], vec![a.uts_pa / 1e6]));
    if let Some(f) = &a.fracture {
        plot =
            plot.with(Series::points(&format!("fracture ({:.3})", f.strain), vec![f.strain], vec![f.stress_pa / 1e6]));
    }
    plot.save(&out.join(format!("curve_{name}")))?;
    // Inset-like zoom of the elastic region.
    let nz = sc.strain.iter().position(|&x| x > 3.0 * e_pl).unwrap_or(sc.len());
    Plot::new(
        &format!("{name}: elastic region and R² fit"),
        "engineering strain (toe-compensated)",
        "engineering stress (MPa)",
    )
    .with(Series::points("measured", sc.strain[..nz].to_vec(), mpa(&sc.stress[..nz])))
    .with(Series::thin(
        &format!("E = {:.1} GPa", e / 1e9),
        line_x.clone(),
        line_x.iter().map(|x| e * x / 1e6).collect(),
    ))
    .with(Series::points("proportional limit", vec![e_pl], vec![m.proportional_limit_pa / 1e6]))
    .save(&out.join(format!("elastic_{name}")))?;
    write_hardening_plots(out, name, a)?;
    write_serration_outputs(out, name, a)
}

/// Hardening: θ against σ with the Kocks–Mecking line; Stage II σ against ε_p with Voce
/// and Ramberg–Osgood.
fn write_hardening_plots(out: &Path, name: &str, a: &CurveAnalysis) -> Result<()> {
    if !a.theta.is_empty() {
        let mut p =
            Plot::new(&format!("{name}: hardening rate (Kocks–Mecking)"), "true stress (MPa)", "θ = dσ/dε_p (MPa)")
                .with(Series::points(
                    "θ",
                    a.theta.iter().map(|t| t.stress_pa / 1e6).collect(),
                    a.theta.iter().map(|t| t.theta_pa / 1e6).collect(),
                ));
        if let Some(k) = &a.kocks_mecking {
            let xs = vec![a.theta[0].stress_pa / 1e6, k.saturation_pa / 1e6];
            p = p.with(Series::thin(
                &format!("θ0 = {:.0} MPa, σs = {:.1} MPa", k.theta0_pa / 1e6, k.saturation_pa / 1e6),
                xs.clone(),
                xs.iter().map(|s| k.theta0_pa / 1e6 * (1.0 - s / (k.saturation_pa / 1e6))).collect(),
            ));
        }
        p.save(&out.join(format!("hardening_{name}")))?;
        if let Some((ep0, _)) = a.stage2_plastic_strain {
            let st: Vec<&crate::tensile::hardening::ThetaSample> = a.theta.iter().filter(|t| t.plastic_strain >= ep0).collect();
            let xs: Vec<f64> = st.iter().map(|t| t.plastic_strain).collect();
            let mut p = Plot::new(
                &format!("{name}: Stage II, true stress against true plastic strain"),
                "true plastic strain",
                "true stress (MPa)",
            )
            .with(Series::points("measured", xs.clone(), st.iter().map(|t| t.stress_pa / 1e6).collect()));
            if let (Some(k), Some(first)) = (&a.kocks_mecking, st.first()) {
                p = p.with(Series::line(
                    "Kocks–Mecking (Voce)",
                    xs.clone(),
                    xs.iter()
                        .map(|x| {
                            (k.saturation_pa
                                - (k.saturation_pa - first.stress_pa)
                                    * (-k.theta0_pa * (x - first.plastic_strain) / k.saturation_pa).exp())
                                / 1e6
                        })
                        .collect(),
                ));
            }
            if let Some(r) = &a.ramberg_osgood {
                p = p.with(Series::thin(
                    &format!("Ramberg–Osgood n = {:.1}", r.n),
                    xs.clone(),
                    xs.iter().map(|x| r.sigma0_pa * (x.max(1e-12) / 0.002).powf(1.0 / r.n) / 1e6).collect(),
                ));
            }
            p.save(&out.join(format!("stage2_{name}")))?;
        }
    }
    Ok(())
}

/// The stress drops (table) and their plot by class with moving averages.
fn write_serration_outputs(out: &Path, name: &str, a: &CurveAnalysis) -> Result<()> {
    let s = &a.serrations;
    write_table(
        &out.join(format!("drops_{name}")),
        &Table::new()
            .f64("strain", s.drops.iter().map(|d| d.strain).collect())
            .f64("drop_MPa", s.drops.iter().map(|d| d.drop_pa / 1e6).collect())
            .i64("primary", s.drops.iter().map(|d| d.primary as i64).collect())
            .f64("position", s.drops.iter().map(|d| d.position).collect()),
    )?;
    if !s.drops.is_empty() {
        // Drops of one class (primary or secondary) and their moving average.
        let class = |p: Plot, primary: bool, label: &str, trend: &[(f64, f64)]| -> Plot {
            let d: Vec<_> = s.drops.iter().filter(|d| d.primary == primary).collect();
            if d.is_empty() {
                return p;
            }
            p.with(Series::points(label, d.iter().map(|d| d.strain).collect(), d.iter().map(|d| d.drop_pa / 1e6).collect()))
                .with(Series::line(
                    &format!("{label}, moving average"),
                    trend.iter().map(|x| x.0).collect(),
                    trend.iter().map(|x| x.1 / 1e6).collect(),
                ))
        };
        let p = Plot::new(&format!("{name}: stress drops ({})", s.kind), "engineering strain", "Δσ_drop (MPa)");
        let p = class(p, true, "primary", &s.trend_primary);
        let p = class(p, false, "secondary", &s.trend_secondary);
        p.save(&out.join(format!("serrations_{name}")))?;
    }
    Ok(())
}

/// The serration map: type against strain and strain rate (Figure 17b).
pub(super) fn plot_serration_map(out: &Path, results: &[CurveResult]) -> Result<()> {
    let kinds = ["A", "B", "C", "A+B", "C+B"];
    let mut p = Plot::new(
        "Serration map: type against strain and strain rate",
        "engineering strain",
        "log10 strain rate (1/s)",
    );
    let mut any = false;
    for k in kinds {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for r in results {
            let Some(rate) = r.strain_rate_per_s else { continue };
            for (a, b, kind) in &r.properties.serrations.segments {
                if kind == k {
                    for i in 0..=10 {
                        xs.push(a + (b - a) * i as f64 / 10.0);
                        ys.push(rate.log10());
                    }
                }
            }
        }
        if !xs.is_empty() {
            any = true;
            p = p.with(Series::points(&format!("Type {k}"), xs, ys));
        }
    }
    if any {
        p.save(&out.join("serration_map"))?;
    }
    Ok(())
}

fn log_slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    if lx.len() < 2 {
        return None;
    }
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxx: f64 = lx.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Strain-rate sensitivity m = d ln σ / d ln ε̇ of the seed's tables, and the plot of
/// the seed's and the measured curves' strengths against rate (Figures 14, 16).
pub(super) fn rate_sensitivity(
    out: &Path,
    t2: &[Table2Row],
    t3: &[Table3Row],
    results: &[CurveResult],
) -> Result<serde_json::Value> {
    let r2: Vec<f64> = t2.iter().map(|r| r.rate_per_s).collect();
    let r3: Vec<f64> = t3.iter().map(|r| r.rate_per_s).collect();
    let m_pl = log_slope(&r2, &t2.iter().map(|r| r.proportional_limit_mpa).collect::<Vec<_>>());
    let m_e = log_slope(&r2, &t2.iter().map(|r| r.e_gpa).collect::<Vec<_>>());
    let m_plat = log_slope(&r3, &t3.iter().map(|r| r.plateau_stress_mpa).collect::<Vec<_>>());
    let mut p = Plot::new(
        "Strain-rate sensitivity (seed Tables 2–3; measured curves)",
        "log10 strain rate (1/s)",
        "stress (MPa)",
    )
    .with(Series::line(
        "proportional limit (Table 2)",
        r2.iter().map(|r| r.log10()).collect(),
        t2.iter().map(|r| r.proportional_limit_mpa).collect(),
    ))
    .with(Series::line(
        "plateau stress (Table 3)",
        r3.iter().map(|r| r.log10()).collect(),
        t3.iter().map(|r| r.plateau_stress_mpa).collect(),
    ));
    let with_rate: Vec<&CurveResult> = results.iter().filter(|r| r.strain_rate_per_s.is_some()).collect();
    if !with_rate.is_empty() {
        p = p
            .with(Series::points(
                "measured curves: proportional limit",
                with_rate.iter().map(|r| r.strain_rate_per_s.unwrap_or(1.0).log10()).collect(),
                with_rate.iter().map(|r| r.properties.proportional_limit_MPa).collect(),
            ))
            .with(Series::points(
                "measured curves: 0.2 % yield",
                with_rate.iter().map(|r| r.strain_rate_per_s.unwrap_or(1.0).log10()).collect(),
                with_rate.iter().map(|r| opt(r.properties.yield_0p2_MPa)).collect(),
            ));
    }
    p.save(&out.join("rate_sensitivity"))?;
    Ok(serde_json::json!({"m_proportional_limit": m_pl, "m_E": m_e, "m_plateau": m_plat}))
}

/// A creep curve with its times to strain (extrapolated ones apart).
pub(super) fn plot_creep(out: &Path, c: &CreepEntry, cc: &CreepCurve, j: &serde_json::Value) -> Result<()> {
    let h = 3600.0;
    let mut p = Plot::new(&format!("{}: creep curve at {} MPa", c.name, c.stress_MPa), "time (h)", "creep strain (%)")
        .with(Series::line(
            "measured",
            cc.time_s.iter().map(|t| t / h).collect(),
            cc.strain.iter().map(|e| 100.0 * e).collect(),
        ));
    if let Some(tt) = j["time_to_strain"].as_array() {
        let (mut xs, mut ys, mut xe, mut ye) = (vec![], vec![], vec![], vec![]);
        for t in tt {
            let (x, y) = (t["time_h"].as_f64().unwrap_or(f64::NAN), 100.0 * t["strain"].as_f64().unwrap_or(f64::NAN));
            if t["extrapolated"].as_bool().unwrap_or(false) {
                xe.push(x);
                ye.push(y);
            } else {
                xs.push(x);
                ys.push(y);
            }
        }
        if !xs.is_empty() {
            p = p.with(Series::points("time to strain", xs, ys));
        }
        if !xe.is_empty() {
            p = p.with(Series::points("time to strain (extrapolated)", xe, ye));
        }
    }
    p.save(&out.join(format!("creep_{}", c.name)))
}
