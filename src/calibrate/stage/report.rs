//! The calibrate section of the report, from `results.json` and the tables and figures
//! of the stage folder: the target and the calibrated constants, the families' reach,
//! the volumetric term, the six-path tensor and its invariance, the MRV study and
//! reproducibility, the accessible domain and the slices, and the plastic step.

use std::path::Path;

use nalgebra::Matrix6;
use serde_json::Value;

use crate::calibrate::cubic::voigt::rows_str;
use crate::error::Result;
use crate::io::read_json;
use crate::report::{fmt_sig, Block, Comparison};

use super::plastic;

/// A number of `results.json` (NaN when absent or not a number).
fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// A CSV cell for a report table: integers as they are, other numbers to 4 significant digits.
fn cell(x: &str) -> String {
    if x.parse::<i64>().is_ok() {
        x.to_string()
    } else {
        x.parse::<f64>().map(|v| fmt_sig(v, 4)).unwrap_or_else(|_| x.to_string())
    }
}

/// A CSV table of the stage folder as header and cells ([`cell`]), `None` when it cannot
/// be read.
fn csv_table(dir: &Path, file: &str) -> Option<(Vec<String>, Vec<Vec<String>>)> {
    let csv = std::fs::read_to_string(dir.join(file)).ok()?;
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(cell).collect()).collect();
    Some((header, rows))
}

/// The stage's report blocks, section by section.
pub(super) fn report(dir: &Path) -> Result<Vec<Block>> {
    let r: Value = read_json(&dir.join("results.json"))?;
    let mut b = target_blocks(&r);
    b.extend(families_blocks(&r, dir));
    b.extend(volumetric_blocks(&r, dir));
    b.extend(tensor_blocks(&r));
    b.extend(mrv_blocks(&r, dir));
    b.extend(reproducibility_blocks(&r));
    b.extend(domain_blocks(&r, dir));
    if r["plastic"].is_object() {
        b.extend(plastic::report(&r["plastic"]));
    }
    Ok(b)
}

/// The target and the calibrated family's parameters, the reachability warning and the
/// calibration's flags, and the calibrated constants against the target.
fn target_blocks(r: &Value) -> Vec<Block> {
    let mut b = Vec::new();
    let t = &r["target"];
    let c = &r["calibration"];
    b.push(Block::Text(format!(
        "Target (elastic stage, {} K): C11 = {} GPa, C12 = {} GPa, C44 = {} GPa; C12/C11 = {}, C44/C11 = {}, Zener ratio {}. \
         Calibrated family {}, criterion {}: a_n = {}, a_s = {}, a_k = {}, k0 = {} Pa/m after {} DEM runs ({} s).",
        fmt_sig(f(&t["T_K"]), 4),
        fmt_sig(f(&t["C11_GPa"]), 4),
        fmt_sig(f(&t["C12_GPa"]), 4),
        fmt_sig(f(&t["C44_GPa"]), 4),
        fmt_sig(f(&t["c12_c11"]), 3),
        fmt_sig(f(&t["c44_c11"]), 3),
        fmt_sig(f(&t["zener"]), 3),
        c["space"].as_str().unwrap_or("?"),
        r["criterion"].as_str().unwrap_or("?"),
        fmt_sig(f(&c["a_n"]), 3),
        fmt_sig(f(&c["a_s"]), 3),
        fmt_sig(f(&c["a_k"]), 3),
        fmt_sig(f(&c["k0_Pa_per_m"]), 3),
        c["dem_runs"],
        fmt_sig(f(&c["wall_s"]), 3),
    )));
    if c["reachable"] == Value::Bool(false) {
        b.push(Block::Warning(format!(
            "The target lies outside what the {} family reaches: the nearest DEM point is (C12/C11, C44/C11) = ({}, {}), \
             {} from the target (tolerance {}). The mean-field model cannot give C12 > C44 (Appendix D); the table of \
             families below gives each family's nearest point.",
            c["space"].as_str().unwrap_or("?"),
            fmt_sig(f(&c["dem_ratios"][0]), 3),
            fmt_sig(f(&c["dem_ratios"][1]), 3),
            fmt_sig(f(&c["distance"]), 3),
            fmt_sig(f(&c["tol"]), 2),
        )));
    }
    for fl in c["flags"].as_array().into_iter().flatten() {
        b.push(Block::Warning(fl.as_str().unwrap_or("").to_string()));
    }
    let sd = &c["surrogate_sd"];
    b.push(Block::Comparisons {
        caption: "Calibrated DEM constants against the target".into(),
        rows: vec![
            Comparison::new("C11", "GPa", f(&c["C11_GPa"]), Some(f(&t["C11_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
            Comparison::new("C12", "GPa", f(&c["C12_GPa"]), Some(f(&t["C12_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
            Comparison::new("C44", "GPa", f(&c["C44_GPa"]), Some(f(&t["C44_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
            Comparison::new("C12/C11", "", f(&c["dem_ratios"][0]), Some(f(&t["c12_c11"])), "elastic stage target").pm(f(&sd[0])),
            Comparison::new("C44/C11", "", f(&c["dem_ratios"][1]), Some(f(&t["c44_c11"])), "elastic stage target").pm(f(&sd[1])),
            Comparison::new("Zener ratio", "", f(&c["zener"]), Some(f(&t["zener"])), "elastic stage target"),
        ],
    });
    b
}

/// How close each model gets to the target (mean-field families, DEM extensions, the
/// calibrated family), the calibration's error plot and its per-run table.
fn families_blocks(r: &Value, dir: &Path) -> Vec<Block> {
    let mut b = Vec::new();
    let c = &r["calibration"];
    let mut rows = Vec::new();
    for fam in r["families"].as_array().into_iter().flatten() {
        let pr = fam["params"].as_array().cloned().unwrap_or_default();
        let ps = pr.iter().map(|v| v.as_f64().map(|x| fmt_sig(x, 3)).unwrap_or("—".into())).collect::<Vec<_>>().join(", ");
        rows.push(vec![
            format!("{} (mean field)", fam["space"].as_str().unwrap_or("?")),
            ps,
            fmt_sig(f(&fam["mean_field_ratios"][0]), 3),
            fmt_sig(f(&fam["mean_field_ratios"][1]), 3),
            fmt_sig(f(&fam["distance"]), 3),
        ]);
    }
    for e in r["extensions"].as_array().into_iter().flatten() {
        rows.push(vec![
            format!("{} (DEM)", e["space"].as_str().unwrap_or("?")),
            "—".into(),
            fmt_sig(f(&e["dem_ratios"][0]), 3),
            fmt_sig(f(&e["dem_ratios"][1]), 3),
            fmt_sig(f(&e["distance"]), 3),
        ]);
    }
    rows.push(vec![
        format!("{} (DEM, calibrated)", c["space"].as_str().unwrap_or("?")),
        format!("{}, {}, {}", fmt_sig(f(&c["a_n"]), 3), fmt_sig(f(&c["a_s"]), 3), fmt_sig(f(&c["a_k"]), 3)),
        fmt_sig(f(&c["dem_ratios"][0]), 3),
        fmt_sig(f(&c["dem_ratios"][1]), 3),
        fmt_sig(f(&c["distance"]), 3),
    ]);
    b.push(Block::Table {
        caption: "How close each model gets to the target (params: a_n, a_s, a_k; imposed: C12*/C11*, C44*/C11*)".into(),
        header: vec!["model".into(), "params".into(), "C12/C11".into(), "C44/C11".into(), "distance".into()],
        rows,
    });
    b.push(Block::Image { path: "calibration_error.png".into(), caption: "Distance from the target against the number of DEM runs".into() });
    if let Some((header, rows)) = csv_table(dir, "calibration_steps.csv") {
        b.push(Block::Table { caption: "Calibration: error against DEM runs and wall time".into(), header, rows });
    }
    b
}

/// The volumetric term's bond model, confirmation, comparisons, invariance and runs.
fn volumetric_blocks(r: &Value, dir: &Path) -> Vec<Block> {
    let mut b = Vec::new();
    let t = &r["target"];
    let vj = &r["volumetric"];
    if !vj.is_null() {
        b.push(Block::Heading("With the volumetric many-body term".into()));
        if let Some(e) = vj["error"].as_str() {
            b.push(Block::Warning(format!("The calibration with the volumetric term failed: {e}")));
        } else {
            let se = &vj["se_GPa"];
            let rse = &vj["ratio_se"];
            b.push(Block::Text(format!(
                "Bond model: the imposed approach (Eq. 22–25) with C12*/C11* = {}, C44*/C11* = {}, C11* = {} GPa (mean field \
                 alone: C12/C11 = {}, C44/C11 = {}), plus the volumetric term with deviatoric a = {} and volumetric b = {} \
                 (mean-field inverse: a = {}, b = {}). Confirmed by six strain paths on the calibration assembly: \
                 C12 − C44 = {} ± {} GPa (block standard error), distance {} from the target (tolerance {}) after {} DEM runs \
                 in {} s.",
                fmt_sig(f(&vj["cstar_ratios"][0]), 3),
                fmt_sig(f(&vj["cstar_ratios"][1]), 3),
                fmt_sig(f(&vj["C11_star_GPa"]), 4),
                fmt_sig(f(&vj["bond_mean_field_ratios"][0]), 3),
                fmt_sig(f(&vj["bond_mean_field_ratios"][1]), 3),
                fmt_sig(f(&vj["deviatoric"]), 3),
                fmt_sig(f(&vj["volumetric"]), 3),
                fmt_sig(f(&vj["analytic_term"][0]), 3),
                fmt_sig(f(&vj["analytic_term"][1]), 3),
                fmt_sig(f(&vj["C12_minus_C44_GPa"]), 3),
                fmt_sig(f(&vj["C12_minus_C44_se_GPa"]), 2),
                fmt_sig(f(&vj["distance"]), 3),
                fmt_sig(f(&vj["tol"]), 2),
                vj["dem_runs"],
                fmt_sig(f(&vj["wall_s"]), 3),
            )));
            if vj["reached"] == Value::Bool(false) {
                b.push(Block::Warning(format!(
                    "The volumetric calibration ended {} from the target ratios (tolerance {}), C11 error {} %.{}",
                    fmt_sig(f(&vj["distance"]), 3),
                    fmt_sig(f(&vj["tol"]), 2),
                    fmt_sig(100.0 * f(&vj["C11_error"]), 3),
                    vj["refused"].as_str().map(|r| format!(" {r}")).unwrap_or_default()
                )));
            }
            b.push(Block::Comparisons {
                caption: "DEM constants with the volumetric term against the target (± block standard error)".into(),
                rows: vec![
                    Comparison::new("C11 (imposed bonds + volumetric term)", "GPa", f(&vj["C11_GPa"]), Some(f(&t["C11_GPa"])), "elastic stage target; within 2 %").pm(f(&se[0])).within(0.02),
                    Comparison::new("C12 (imposed bonds + volumetric term)", "GPa", f(&vj["C12_GPa"]), Some(f(&t["C12_GPa"])), "elastic stage target; within 2 %").pm(f(&se[1])).within(0.02),
                    Comparison::new("C44 (imposed bonds + volumetric term)", "GPa", f(&vj["C44_GPa"]), Some(f(&t["C44_GPa"])), "elastic stage target; within 2 %").pm(f(&se[2])).within(0.02),
                    Comparison::new("C12/C11", "", f(&vj["ratios"][0]), Some(f(&t["c12_c11"])), "elastic stage target").pm(f(&rse[0])),
                    Comparison::new("C44/C11", "", f(&vj["ratios"][1]), Some(f(&t["c44_c11"])), "elastic stage target").pm(f(&rse[1])),
                ],
            });
            let iv = &vj["invariance"];
            if !iv.is_null() {
                let d = &iv["delta_GPa"];
                let l = &iv["limit_3se_GPa"];
                let txt = format!(
                    "Rotational invariance with the term (seed Eq. 51–54, {} elements): the tensor measured with the crystal \
                     rotated, rotated back, differs from the unrotated one by ΔC11 = {}, ΔC12 = {}, ΔC44 = {} GPa against \
                     three standard errors of the difference {}, {}, {} GPa.",
                    iv["elements"],
                    fmt_sig(f(&d[0]), 2), fmt_sig(f(&d[1]), 2), fmt_sig(f(&d[2]), 2),
                    fmt_sig(f(&l[0]), 2), fmt_sig(f(&l[1]), 2), fmt_sig(f(&l[2]), 2),
                );
                b.push(if iv["within_3se"] == Value::Bool(true) { Block::Text(txt) } else { Block::Warning(txt) });
            }
            if let Some((header, rows)) = csv_table(dir, "volumetric_steps.csv") {
                b.push(Block::Table {
                    caption: "Volumetric calibration: each DEM run (six paths), its error and wall time; the last row is the confirmation at the scaled C11*".into(),
                    header,
                    rows,
                });
            }
        }
    }
    b
}

/// The six-path tensor against the seed's Eq. 50 and its rotational invariance.
fn tensor_blocks(r: &Value) -> Vec<Block> {
    let mut b = Vec::new();
    let tj = &r["tensor"];
    if !tj.is_null() {
        b.push(Block::Heading("Full stiffness tensor and rotational invariance".into()));
        let cm: Vec<f64> = tj["C_GPa"].as_array().into_iter().flatten().flat_map(|row| row.as_array().cloned().unwrap_or_default()).map(|v| f(&v)).collect();
        if cm.len() == 36 {
            let m = Matrix6::from_row_slice(&cm);
            b.push(Block::Table {
                caption: format!(
                    "DEM tensor (GPa) from six strain paths at the seed's MRV parameters (a_n = 4.31, a_s = 10, a_k = 0.355; {} elements, coordination {})",
                    tj["elements"],
                    fmt_sig(f(&tj["coordination"]), 3)
                ),
                header: (1..=6).map(|j| format!("j={j}")).collect(),
                rows: rows_str(&m, 1.0, 2),
            });
        }
        let u = &tj["uncertainty_GPa"];
        let ratio = |k: &str| f(&tj["cubic_GPa"][k]) / f(&tj["cubic_GPa"]["C11"]);
        b.push(Block::Comparisons {
            caption: "Six-path tensor against the seed's Eq. 50 (ratios; the seed's assembly has 30,700 elements and coordination 7.7)".into(),
            rows: vec![
                Comparison::new("C12/C11", "", ratio("C12"), Some(30.6 / 76.0), "seed Eq. 50").pm(f(&u["C12"]) / f(&tj["cubic_GPa"]["C11"])),
                Comparison::new("C44/C11", "", ratio("C44"), Some(28.6 / 76.0), "seed Eq. 50").pm(f(&u["C44"]) / f(&tj["cubic_GPa"]["C11"])),
                Comparison::new("Zener ratio", "", f(&tj["zener"]), Some(2.0 * 28.6 / (76.0 - 30.6)), "seed Eq. 50"),
                Comparison::new("mean-field C12/C11", "", f(&tj["mean_field_ratios"][0]), Some(ratio("C12")), "this DEM tensor"),
                Comparison::new("mean-field C44/C11", "", f(&tj["mean_field_ratios"][1]), Some(ratio("C44")), "this DEM tensor"),
                Comparison::new("mean |vanishing terms| / C11", "", f(&u["zero_terms_mean"]) / f(&tj["cubic_GPa"]["C11"]), Some(0.15 / 76.0), "seed §2.2.5.3.9"),
            ],
        });
        let iv = &tj["invariance"];
        b.push(Block::Text(format!(
            "Invariance (seed Eq. 51 rotation, stiffness functions rotated by R⁻¹): the measured rotated tensor differs from the \
             rotated unrotated tensor by at most {} GPa (mean {} GPa); rotated back and symmetrised, C11, C12, C44 differ from the \
             unrotated ones by {}, {}, {} GPa, against uncertainties of {}, {}, {} GPa (seed: 0.1, 0.2, 0.2 GPa of 76 GPa). {}",
            fmt_sig(f(&iv["max_abs_diff_GPa"]), 3),
            fmt_sig(f(&iv["mean_abs_diff_GPa"]), 3),
            fmt_sig(f(&iv["delta_GPa"][0]), 2),
            fmt_sig(f(&iv["delta_GPa"][1]), 2),
            fmt_sig(f(&iv["delta_GPa"][2]), 2),
            fmt_sig(f(&iv["back_uncertainty_GPa"]["C11"]), 2),
            fmt_sig(f(&iv["back_uncertainty_GPa"]["C12"]), 2),
            fmt_sig(f(&iv["back_uncertainty_GPa"]["C44"]), 2),
            if iv["within_uncertainty"] == Value::Bool(true) { "Within the uncertainty metrics." } else { "Not within the uncertainty metrics." }
        )));
        if !iv["within_standard_error"].is_null() {
            b.push(Block::Text(if iv["within_standard_error"] == Value::Bool(true) {
                "Against the statistical error of the two runs (block standard errors, 5 × the combined se of the largest constant) the rotated tensor agrees: rotational invariance holds within the packing's statistical error.".to_string()
            } else {
                "The differences exceed 5 combined block standard errors of the two runs: rotational invariance is not shown at this assembly size.".to_string()
            }));
        }
    }
    b
}

/// The MRV table (Figure 48a) with the MRV found, and its plot.
fn mrv_blocks(r: &Value, dir: &Path) -> Vec<Block> {
    let mut b = Vec::new();
    let mj = &r["mrv"];
    if let Some((header, rows)) = csv_table(dir, "mrv.csv") {
        b.push(Block::Heading("Minimum representative volume and reproducibility".into()));
        let pr = &mj["params"];
        b.push(Block::Table {
            caption: format!(
                "Constants against element count (Figure 48a) with the generation and loading wall time of each assembly (the error-against-run-time table; \
                 {} parameters a_n = {}, a_s = {}, a_k = {}, {} path; se = block standard error; size_sweep 0 = extra seeds of Table 9)",
                pr["source"].as_str().unwrap_or("?"),
                fmt_sig(f(&pr["a_n"]), 3),
                fmt_sig(f(&pr["a_s"]), 3),
                fmt_sig(f(&pr["a_k"]), 3),
                mj["paths"].as_str().unwrap_or("?"),
            ),
            header,
            rows,
        });
        b.push(Block::Text(match mj["mrv_elements"].as_u64() {
            Some(n) => format!(
                "MRV: from {n} elements on, C11, C12 and C44 stay within {} % of the largest assembly ({} elements); the whole study took {} s.",
                fmt_sig(100.0 * f(&mj["tol"]), 2),
                mj["largest_elements"],
                fmt_sig(f(&mj["total_wall_s"]), 3)
            ),
            None => format!(
                "No MRV among these sizes: the constants of the smaller assemblies are not within {} % of the largest ({} elements); the study took {} s.",
                fmt_sig(100.0 * f(&mj["tol"]), 2),
                mj["largest_elements"],
                fmt_sig(f(&mj["total_wall_s"]), 3)
            ),
        }));
        if dir.join("mrv.png").exists() {
            b.push(Block::Image { path: "mrv.png".into(), caption: "Constants normalised by those of the largest assembly against element count (Figure 48a)".into() });
        }
    }
    b
}

/// Reproducibility over assembly seeds (Table 9) and the spread against the seed's.
fn reproducibility_blocks(r: &Value) -> Vec<Block> {
    let mut b = Vec::new();
    let mj = &r["mrv"];
    let rp = &mj["reproducibility"];
    if !rp.is_null() {
        let seeds = rp["seeds"].as_array().cloned().unwrap_or_default();
        let ratios = rp["ratios"].as_array().cloned().unwrap_or_default();
        let mut header = vec!["value".to_string()];
        header.extend(seeds.iter().map(|s| format!("seed {s}")));
        header.extend(["mean".into(), "sd".into(), "spread".into(), "block se of one run".into()]);
        let mut rows = Vec::new();
        for (k, name) in ["C12/C11", "C44/C11"].iter().enumerate() {
            let mut row = vec![name.to_string()];
            row.extend(ratios.iter().map(|v| fmt_sig(f(&v[k]), 3)));
            row.extend([f(&rp["ratio_mean"][k]), f(&rp["ratio_sd"][k]), f(&rp["ratio_spread"][k]), f(&rp["mean_ratio_se"][k])].iter().map(|x| fmt_sig(*x, 2)));
            rows.push(row);
        }
        for name in ["C11", "C12", "C44"] {
            let mut row = vec![format!("{name} (GPa)")];
            row.extend(seeds.iter().map(|_| "".to_string()));
            row.extend([f(&rp["mean_GPa"][name]), f(&rp["sd_GPa"][name]), f(&rp["spread_GPa"][name]), f(&rp["mean_se_GPa"][name])].iter().map(|x| fmt_sig(*x, 3)));
            rows.push(row);
        }
        b.push(Block::Table { caption: format!("Reproducibility over assembly seeds at {} elements (Table 9)", rp["elements"]), header, rows });
        b.push(Block::Comparisons {
            caption: "Seed-to-seed spread (max − min) of the ratios against the seed's Table 9 (30,700 elements, spread ≤ 0.01)".into(),
            rows: vec![
                Comparison::new("C12/C11 spread", "", f(&rp["ratio_spread"][0]), Some(0.01), "seed Table 9"),
                Comparison::new("C44/C11 spread", "", f(&rp["ratio_spread"][1]), Some(0.01), "seed Table 9"),
            ],
        });
    }
    b
}

/// The accessible domain, the DEM samples' warnings and the surrogate slices.
fn domain_blocks(r: &Value, dir: &Path) -> Vec<Block> {
    let mut b = Vec::new();
    b.push(Block::Heading("Accessible domain and maps".into()));
    b.push(Block::Image {
        path: "domain.png".into(),
        caption: format!(
            "Accessible domain (Figure 51 / C.1): random uniform samples of the α-space with the mean-field model and with DEM runs ({} elements, combined path, whole-assembly measurement), the calibration's DEM runs, the region the volumetric term adds to imposed bonds (mean field, |a| ≤ 0.3, 0 ≤ b ≤ 2: it crosses the Cauchy line C12 = C44) with its DEM runs, literature crystals (Simmons & Wang 1971) and the target",
            r["domain"]["dem_elements"]
        ),
    });
    let dm = &r["domain"];
    for fam in dm["dem_samples"].as_array().into_iter().flatten() {
        if fam["flagged"].as_u64().unwrap_or(0) > 0 {
            b.push(Block::Warning(format!(
                "{} of {} DEM domain samples of {} have too few stiff bonds for their assembly (needle-like stiffness, seed §2.2.5.3.14).",
                fam["flagged"], fam["ran"], fam["family"].as_str().unwrap_or("?")
            )));
        }
    }
    let refused = dm["refused"].as_array().map_or(0, |v| v.len());
    if refused > 0 {
        b.push(Block::Warning(format!("{refused} DEM domain samples were refused (stiffness contrast beyond the step budget or unstable constants); see results.json.")));
    }
    for sl in dm["slices"].as_array().into_iter().flatten() {
        let name = sl["family"].as_str().unwrap_or("?");
        if dir.join(format!("slices_{name}.png")).exists() {
            b.push(Block::Image {
                path: format!("slices_{name}.png").into(),
                caption: format!(
                    "Slices of C12/C11, C44/C11 and the Zener ratio over (α_n, α_s) at α_k = 0.25, 0.5, 0.75 (Figures 52–53), {name}: mean field corrected by the Gaussian-process discrepancy of {} DEM runs (largest surrogate sd on the slices {})",
                    sl["dem_samples"],
                    fmt_sig(f(&sl["max_sd"]), 2)
                ),
            });
        }
    }
    b.push(Block::Image { path: "slices_equal_anisotropy.png".into(), caption: "Contours of the DEM surrogate (mean field + Gaussian-process discrepancy) on the a_n = a_s plane (Figure 56)".into() });
    b
}
