//! The elastic stage's report section, built from its outputs (`results.json`,
//! tables and plots in the stage folder).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::Result;
use crate::report::{fmt_sig, Block, Comparison};

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

fn s3(x: f64) -> String {
    fmt_sig(x, 4)
}

fn ci(v: &Value) -> String {
    format!("[{}, {}]", s3(f(&v[0])), s3(f(&v[1])))
}

/// Report blocks from the stage folder.
pub fn blocks(out: &Path) -> Result<Vec<Block>> {
    let r = super::stage::read_results(out)?;
    let mut b = Vec::new();
    let base = r["base"].as_str().unwrap_or("base").to_string();
    let alloy = r["alloy"].as_str().unwrap_or("alloy").to_string();
    let t = &r["target"];
    let tk = f(&t["T_K"]);

    // Target first: what the pipeline uses downstream.
    b.push(Block::Heading(format!("{alloy} at {tk:.0} K (used downstream)")));
    b.push(Block::Text(format!(
        "Reading `{}` of the seed's alloy shift (§2.2.3.2); 95 % intervals from the Wachtman fits of the {base} series (profile envelope) and the stated DFT errors. C11 = {} GPa {}, C12 = {} GPa {}, C44 = {} GPa {}; Hill E = {} GPa, ν = {}.",
        t["reading"].as_str().unwrap_or(""),
        s3(f(&t["C11_GPa"])), ci(&t["C11_ci_GPa"]),
        s3(f(&t["C12_GPa"])), ci(&t["C12_ci_GPa"]),
        s3(f(&t["C44_GPa"])), ci(&t["C44_ci_GPa"]),
        s3(f(&t["E_hill_GPa"])), fmt_sig(f(&t["nu_hill"]), 3),
    )));
    if t["extrapolated"].as_bool().unwrap_or(false) {
        let far = t["far_extrapolation"].as_bool().unwrap_or(false);
        b.push(Block::Warning(format!(
            "{}extrapolation: {tk:.0} K lies {:.0} K beyond the temperature range of the fitted data ({:.0} % of its span); the band widens accordingly{}.",
            if far { "Far " } else { "" },
            f(&t["extrapolation_beyond_K"]),
            100.0 * f(&t["extrapolation_ratio"]),
            if far { " and the values should be treated as estimates only" } else { "" }
        )));
    }
    if let Some(u) = t["TM_undetermined"].as_array() {
        for n in u.iter().filter_map(|x| x.as_str()) {
            let w = &r["wachtman"][n];
            b.push(Block::Warning(format!(
                "T_M of {n} is not determined by the {base} data: its 95 % profile interval [{}, {}] K is open or spans more than a factor of 3 (best fit {} K). The interval shown for {n} is the envelope over all admissible T_M, not a single fit's error.",
                fmt_sig(f(&w["TM_interval_K"][0]), 3),
                fmt_sig(f(&w["TM_interval_K"][1]), 3),
                fmt_sig(f(&w["TM_K"]), 3),
            )));
        }
    }
    let no_dft_err = ["base", "alloy"].iter().all(|k| {
        r["zero_K"][*k]["stderr_GPa"].as_array().is_some_and(|a| a.iter().all(|x| f(x) == 0.0))
    });
    if no_dft_err {
        b.push(Block::Text(
            "The 0 K DFT constants carry no stated uncertainty, so the intervals reflect the temperature fit only.".into(),
        ));
    }
    // Both readings side by side.
    let at = &r["at_temperature"];
    let mut rows = Vec::new();
    for (label, key) in [
        (format!("{base} (Wachtman fit)"), "base"),
        (format!("{alloy}, replace C⁰"), "alloy_replace"),
        (format!("{alloy}, add DFT difference"), "alloy_difference"),
    ] {
        let a = &at[key];
        let mut row = vec![label];
        for n in ["C11", "C12", "C44"] {
            row.push(format!("{} {}", s3(f(&a[format!("{n}_GPa")])), ci(&a[format!("{n}_ci_GPa")])));
        }
        row.push(format!("{} ± {}", s3(f(&a["hill"]["E_GPa"])), fmt_sig(f(&a["hill_E_se_GPa"]), 2)));
        row.push(fmt_sig(f(&a["zener"]), 3));
        rows.push(row);
    }
    b.push(Block::Table {
        caption: format!("Constants at {tk:.0} K, GPa, with 95 % intervals; both readings of the alloy shift (default: {})", t["reading"].as_str().unwrap_or("")),
        header: vec!["case".into(), "C11".into(), "C12".into(), "C44".into(), "E Hill".into(), "Zener".into()],
        rows,
    });

    // 0 K constants beside Table 7.
    b.push(Block::Heading("0 K single-crystal constants (seed Table 7)".into()));
    let mut cmp = Vec::new();
    for (key, name) in [("base", &base), ("alloy", &alloy)] {
        let z = &r["zero_K"][key];
        let tab = &z["table"];
        let src = if z["fitted"].as_bool().unwrap_or(false) { "seed Table 7 (our fit vs DFT)" } else { "seed Table 7" };
        let se = &z["stderr_GPa"];
        // Tolerances: 5 % on C11, C12, C44 and B, the usual agreement of converged GGA
        // constants of an fcc metal between setups (k-mesh, cutoff, strain range, fit
        // order); 10 % on C′, a difference of two constants, whose relative error is
        // about twice theirs.
        for (k, n) in ["C11", "C12", "C44"].iter().enumerate() {
            let mut c = Comparison::new(&format!("{name} {n}"), "GPa", f(&z[format!("{n}_GPa")]), tab[format!("{n}_GPa")].as_f64(), &format!("{src}; within 5 % (spread of converged DFT setups)")).within(0.05);
            if f(&se[k]) > 0.0 {
                c = c.pm(f(&se[k]));
            }
            cmp.push(c);
        }
        cmp.push(Comparison::new(&format!("{name} B = (C11+2C12)/3 (Eq. 9)"), "GPa", f(&z["B_GPa"]), tab["B_GPa"].as_f64(), "seed Table 7; within 5 % (as the constants)").within(0.05));
        cmp.push(Comparison::new(&format!("{name} C′ = (C11−C12)/2 (Eq. 10)"), "GPa", f(&z["Cprime_GPa"]), tab["Cprime_GPa"].as_f64(), "seed Table 7; within 10 % (a difference of two constants)").within(0.10));
    }
    // The Zener ratio is a ratio of C44 to C′: 10 %, the constants' 5 % each compounded.
    cmp.push(Comparison::new(&format!("{base} Zener ratio 2C44/(C11−C12), 0 K"), "", f(&r["zero_K"]["base"]["zener"]), Some(2.31), "seed §2.2.3.2; within 10 % (ratio of C44 to C′)").within(0.10));
    cmp.push(Comparison::new(&format!("{alloy} Zener ratio, 0 K"), "", f(&r["zero_K"]["alloy"]["zener"]), Some(2.20), "seed §2.2.3.2; within 10 % (ratio of C44 to C′)").within(0.10));
    b.push(Block::Comparisons { caption: "0 K constants and the moduli Table 7 derives from them".into(), rows: cmp });

    // Energy–strain fits.
    if let Some(list) = r["energy_fits"].as_array() {
        for e in list {
            let m = e["material"].as_str().unwrap_or("");
            let tag = e["tag"].as_str().unwrap_or("");
            let se = &e["stderr"];
            b.push(Block::Heading(format!("Energy–strain fits: {m}")));
            let q = |k: &str| format!("{} ± {}", s3(f(&e[k])), fmt_sig(f(&se[k]), 2));
            b.push(Block::Table {
                caption: format!("{m}: moduli from the energy–strain data (GPa, ± 1 standard error), polynomial order {}", e["poly_order"]),
                header: vec!["B (Eq. 12)".into(), "B (Birch–Murnaghan)".into(), "B′ (BM)".into(), "C′ (Eq. 15)".into(), "C44 (Eq. 18)".into(), "C11".into(), "C12".into()],
                rows: vec![vec![q("B_GPa"), q("B_bm3_GPa"), fmt_sig(f(&e["Bprime_bm3"]), 3), q("Cprime_GPa"), q("C44_GPa"), q("C11_GPa"), q("C12_GPa")]],
            });
            if let Some(ax) = e["axes"].as_array() {
                if ax.len() > 2 {
                    b.push(Block::Table {
                        caption: format!("{m}: per-axis moduli (⟨100⟩ averaging for broken cubic symmetry); spread C′ {} GPa, C44 {} GPa", fmt_sig(f(&e["cprime_axis_spread_GPa"]), 2), fmt_sig(f(&e["c44_axis_spread_GPa"]), 2)),
                        header: vec!["mode".into(), "axis".into(), "modulus (GPa)".into(), "stderr (GPa)".into(), "points".into()],
                        rows: ax.iter().map(|a| vec![a["mode"].as_str().unwrap_or("").into(), a["axis"].to_string(), s3(f(&a["modulus_GPa"])), fmt_sig(f(&a["stderr_GPa"]), 2), a["n"].to_string()]).collect(),
                    });
                }
            }
            for (file, cap) in [("eos", "E(V) with the polynomial (Eq. 12) and Birch–Murnaghan fits"), ("tetragonal", "tetragonal strain (Eq. 13–15)"), ("orthorhombic", "orthorhombic strain (Eq. 16–18)"), ("residuals", "residuals of all energy–strain fits")] {
                b.push(Block::Image { path: PathBuf::from(format!("{file}_{tag}.png")), caption: format!("{m}: {cap}") });
            }
            if let Some(grid) = e["convergence_grid"].as_array() {
                let mut ranges: Vec<f64> = grid.iter().map(|x| f(&x["max_strain"])).collect();
                ranges.sort_by(f64::total_cmp);
                ranges.dedup();
                let mut rows = Vec::new();
                for q in ["B", "Cprime", "C44"] {
                    for order in 2..=6u64 {
                        let cells: Vec<String> = ranges
                            .iter()
                            .map(|&m| {
                                grid.iter()
                                    .find(|x| x["quantity"].as_str() == Some(q) && x["order"].as_u64() == Some(order) && f(&x["max_strain"]) == m)
                                    .map(|x| format!("{} ± {}", s3(f(&x["value_GPa"])), fmt_sig(f(&x["stderr_GPa"]), 2)))
                                    .unwrap_or_else(|| "—".into())
                            })
                            .collect();
                        if cells.iter().any(|c| c != "—") {
                            let mut row = vec![q.to_string(), order.to_string()];
                            row.extend(cells);
                            rows.push(row);
                        }
                    }
                }
                let mut header = vec!["modulus".to_string(), "order".to_string()];
                header.extend(ranges.iter().map(|m| format!("|δ| ≤ {}", fmt_sig(*m, 2))));
                b.push(Block::Table {
                    caption: format!("{m}: modulus (GPa, ± 1σ) against polynomial order and strain range (ElaStic-style check; — = too few points)"),
                    header,
                    rows,
                });
            }
            if let Some(cv) = e["convergence"].as_array() {
                let rows: Vec<Vec<String>> = cv
                    .iter()
                    .map(|c| vec![c["quantity"].as_str().unwrap_or("").into(), format!("{:.2} %", 100.0 * f(&c["variation_rel"])), if c["converged"].as_bool().unwrap_or(false) { "yes".into() } else { "NO".into() }])
                    .collect();
                b.push(Block::Table {
                    caption: format!("{m}: convergence with polynomial order and strain range (largest change against the chosen fit over orders ≥ the chosen one and all strain ranges; full grid in convergence_{tag}.csv)"),
                    header: vec!["modulus".into(), "variation".into(), "converged".into()],
                    rows,
                });
                for c in cv {
                    if !c["converged"].as_bool().unwrap_or(true) {
                        b.push(Block::Warning(format!("{m}: {} is not converged with respect to polynomial order / strain range ({:.1} % variation).", c["quantity"].as_str().unwrap_or(""), 100.0 * f(&c["variation_rel"]))));
                    }
                }
            }
        }
    }

    // Wachtman fits.
    b.push(Block::Heading(format!("Wachtman extrapolation of {base} (Eq. 20)")));
    let w = &r["wachtman"];
    let mut rows = Vec::new();
    for n in ["C11", "C12", "C44"] {
        let x = &w[n];
        let det = x["TM_determined"].as_bool().unwrap_or(false);
        rows.push(vec![
            n.to_string(),
            format!("{} ± {}", s3(f(&x["C0_GPa"])), fmt_sig(f(&x["C0_se_GPa"]), 2)),
            format!("{} ± {}", fmt_sig(f(&x["B_GPa_per_K"]) * 1e3, 3), fmt_sig(f(&x["B_se_GPa_per_K"]) * 1e3, 2)),
            if det { format!("{} ± {}", fmt_sig(f(&x["TM_K"]), 3), fmt_sig(f(&x["TM_se_K"]), 2)) } else { format!("not determined (best {})", fmt_sig(f(&x["TM_K"]), 3)) },
            format!("[{}, {}]", fmt_sig(f(&x["TM_interval_K"][0]), 3), fmt_sig(f(&x["TM_interval_K"][1]), 3)),
            fmt_sig(f(&x["rms_GPa"]), 2),
            fmt_sig(f(&x["residual_autocorrelation"]), 2),
            x["n"].to_string(),
        ]);
    }
    b.push(Block::Table {
        caption: format!(
            "Wachtman parameters (± 1 standard error) fitted to {} by nonlinear least squares; errors inflated by (1+ρ₁)/(1−ρ₁) for the lag-1 autocorrelation ρ₁ of the residuals",
            r["wachtman_source"].as_str().unwrap_or("the series")
        ),
        header: vec!["constant".into(), "C⁰ (GPa)".into(), "B (MPa/K)".into(), "T_M (K)".into(), "T_M 95 % profile".into(), "rms (GPa)".into(), "ρ₁ (residuals)".into(), "points".into()],
        rows,
    });
    for n in ["C11", "C12", "C44"] {
        b.push(Block::Image { path: PathBuf::from(format!("wachtman_{n}.png")), caption: format!("{n}(T): data, fit, 95 % band, alloy in both readings, target") });
    }
    b.push(Block::Image { path: PathBuf::from("wachtman_residuals.png"), caption: "Residuals of the Wachtman fits".into() });
    b.push(Block::Image { path: PathBuf::from("zener_T.png"), caption: "Zener anisotropy ratio against temperature (seed Figure 37; 0 K DFT: 2.31 Ni, 2.20 Ni-20Cr)".into() });
    b.push(Block::Image { path: PathBuf::from("poisson100_T.png"), caption: "⟨100⟩ Poisson ratio against temperature (seed Figure 37)".into() });

    // Polycrystal.
    b.push(Block::Heading(format!("Polycrystal moduli of {alloy} (Figure 38)")));
    let a = &at[format!("alloy_{}", t["reading"].as_str().unwrap_or("difference"))];
    let refs = r["polycrystal_reference"].as_array().cloned().unwrap_or_default();
    let mean_of = |src: &str| {
        let v: Vec<f64> = refs.iter().filter(|x| x["source"].as_str() == Some(src)).map(|x| f(&x["E_GPa"])).collect();
        if v.is_empty() {
            None
        } else {
            Some(v.iter().sum::<f64>() / v.len() as f64)
        }
    };
    let mut cmp = Vec::new();
    for (avg, label) in [("voigt", "Voigt"), ("hill", "Hill"), ("reuss", "Reuss")] {
        for src in ["Table 2", "Table 14"] {
            if let Some(m) = mean_of(src) {
                let c = Comparison::new(&format!("E {label}, {tk:.0} K"), "GPa", f(&a[avg]["E_GPa"]), Some(m), &format!("seed {src} (mean of measurements)"))
                    .pm(f(&a[format!("{avg}_E_se_GPa")]));
                // The Hill average is the single estimate held against the measurements: 10 %,
                // the scatter of polycrystal E between specimens and methods (the two tables
                // themselves differ by about 20 %). Voigt and Reuss are bounds, not estimates.
                cmp.push(if avg == "hill" {
                    Comparison { source: format!("{}; within 10 % (specimen and method scatter of measured E)", c.source), ..c }.within(0.10)
                } else {
                    c
                });
            }
        }
    }
    cmp.push(Comparison::new(&format!("ν Hill, {tk:.0} K"), "", f(&a["hill"]["nu"]), None, ""));
    b.push(Block::Comparisons { caption: "Polycrystal Young's modulus beside the measured values".into(), rows: cmp });
    b.push(Block::Text(
        "The two sets of measurements differ: Table 2 (tensile curves, R² procedure, four strain rates) gives 152–176 GPa, Table 14 (experiments 1–3) 195–200 GPa. The Voigt and Reuss averages bound an untextured polycrystal; the Hill average is the usual single estimate.".into(),
    ));
    b.push(Block::Image { path: PathBuf::from("polycrystal_E.png"), caption: "Voigt, Hill and Reuss E(T) of the alloy with the measured polycrystal E".into() });

    // Derived properties and stability.
    b.push(Block::Heading("Derived properties and stability".into()));
    let mut rows = Vec::new();
    let cases = [
        (format!("{base} 0 K"), &r["zero_K"]["base"]),
        (format!("{alloy} 0 K"), &r["zero_K"]["alloy"]),
        (format!("{base} {tk:.0} K"), &at["base"]),
        (format!("{alloy} {tk:.0} K"), a),
    ];
    for (label, d) in cases {
        let eig: Vec<f64> = d["mandel_eigenvalues_GPa"].as_array().map(|v| v.iter().map(f).collect()).unwrap_or_default();
        rows.push(vec![
            label,
            s3(f(&d["B_GPa"])),
            s3(f(&d["Cprime_GPa"])),
            fmt_sig(f(&d["zener"]), 3),
            fmt_sig(f(&d["poisson_100"]), 3),
            format!("{} ⟨100⟩ … {} ⟨111⟩", s3(f(&d["young_min_GPa"])), s3(f(&d["young_max_GPa"]))),
            format!("{} / {} / {}", s3(f(&d["voigt"]["E_GPa"])), s3(f(&d["hill"]["E_GPa"])), s3(f(&d["reuss"]["E_GPa"]))),
            if d["born_stable"].as_bool().unwrap_or(false) { "stable".into() } else { "UNSTABLE".into() },
            eig.first().map(|x| s3(*x)).unwrap_or_default(),
        ]);
    }
    b.push(Block::Table {
        caption: "Bulk and shear moduli, Zener ratio, ⟨100⟩ Poisson ratio, directional and polycrystal Young's modulus (GPa), Born criteria and the smallest Mandel eigenvalue".into(),
        header: vec!["case".into(), "B".into(), "C′".into(), "Zener".into(), "ν⟨100⟩".into(), "E(n) min … max".into(), "E V/H/R".into(), "Born".into(), "λ_min (Mandel)".into()],
        rows,
    });
    for (label, d) in [(format!("{base} 0 K"), &r["zero_K"]["base"]), (format!("{alloy} {tk:.0} K"), a)] {
        if !d["born_stable"].as_bool().unwrap_or(true) {
            b.push(Block::Warning(format!("{label}: the stiffness violates the Born stability criteria.")));
        }
    }
    Ok(b)
}
