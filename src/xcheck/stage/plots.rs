//! The stage's tables (`zero_k`, `md_series`) and figures (36–38 for the MD series, 33
//! for the PySCF sweeps), from `results.json`'s values.

use std::path::Path;

use serde_json::Value;

use super::alers::read_alers;
use super::report::{arr, num, text};
use super::ALERS_CSV;
use crate::elastic::cubic::Cubic;
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::plot::{Plot, Series};

pub(super) fn write_tables(v: &Value, out: &Path) -> Result<()> {
    let zk = arr(v, "zero_k");
    if !zk.is_empty() {
        let mut t = Table::new()
            .str("potential", zk.iter().map(|r| text(r, "potential")).collect())
            .str("cell", zk.iter().map(|r| text(r, "cell")).collect())
            .f64("a0_angstrom", zk.iter().map(|r| num(r, "a0_angstrom")).collect());
        for route in ["energy", "stress"] {
            for c in ["C11", "C12", "C44"] {
                t = t.f64(&format!("{c}_{route}_GPa"), zk.iter().map(|r| num(&r[route], &format!("{c}_GPa"))).collect());
                t = t.f64(&format!("{c}_{route}_se_GPa"), zk.iter().map(|r| num(&r[route], &format!("{c}_se_GPa"))).collect());
            }
        }
        t = t.f64("wall_s", zk.iter().map(|r| num(r, "wall_s")).collect());
        write_table(&out.join("zero_k"), &t)?;
    }
    if let Some(md) = v.get("md") {
        let s = arr(md, "series");
        let mut t = Table::new()
            .str("group", s.iter().map(|r| text(r, "group")).collect())
            .f64("T_K", s.iter().map(|r| num(r, "T_K")).collect())
            .i64("replicas", s.iter().map(|r| num(r, "replicas") as i64).collect());
        for c in ["C11", "C12", "C44"] {
            t = t.f64(&format!("{c}_GPa"), s.iter().map(|r| num(r, &format!("{c}_GPa"))).collect());
            t = t.f64(&format!("{c}_se_GPa"), s.iter().map(|r| num(r, &format!("{c}_se_GPa"))).collect());
        }
        t = t.f64("wall_s", s.iter().map(|r| num(r, "wall_s")).collect());
        write_table(&out.join("md_series"), &t)?;
    }
    Ok(())
}

pub(super) fn write_plots(v: &Value, root: &Path, out: &Path) -> Result<()> {
    write_dft_plots(v, out)?;
    let Some(md) = v.get("md") else { return Ok(()) };
    let alers = read_alers(&root.join(ALERS_CSV))?;
    let at: Vec<f64> = alers.iter().map(|a| a.0).collect();
    let s = arr(md, "series");
    let groups: Vec<String> = {
        let mut g: Vec<String> = s.iter().map(|r| text(r, "group")).collect();
        g.dedup();
        g
    };
    let mut p36 = Plot::new("Elastic constants against temperature (cf. seed Figure 36)", "T (K)", "C (GPa)");
    let mut p37a = Plot::new("Anisotropy ratio 2C44/(C11−C12) (cf. Figure 37)", "T (K)", "A");
    let mut p37b = Plot::new("⟨100⟩ Poisson ratio C12/(C11+C12) (cf. Figure 37)", "T (K)", "ν");
    let mut p38 = Plot::new("Polycrystal Young's modulus, Voigt and Reuss (cf. Figure 38)", "T (K)", "E (GPa)");
    for (k, c) in ["C11", "C12", "C44"].iter().enumerate() {
        p36 = p36.with(Series::thin(&format!("{c} Alers 1960"), at.clone(), alers.iter().map(|a| a.1[k] / 1e9).collect()));
    }
    let derived = |c: [f64; 3]| -> Option<(f64, f64, f64, f64)> {
        let cu = Cubic::new(c[0], c[1], c[2]).ok()?;
        Some((cu.zener(), cu.poisson_100(), cu.voigt().0 / 1e9, cu.reuss().0 / 1e9))
    };
    let ad: Vec<_> = alers.iter().filter_map(|a| derived(a.1).map(|d| (a.0, d))).collect();
    p37a = p37a.with(Series::thin("Ni, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .0).collect()));
    p37b = p37b.with(Series::thin("Ni, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .1).collect()));
    p38 = p38.with(Series::thin("Voigt, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .2).collect()));
    p38 = p38.with(Series::thin("Reuss, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .3).collect()));
    for g in &groups {
        let rows: Vec<&Value> = s.iter().filter(|r| &text(r, "group") == g).collect();
        let t: Vec<f64> = rows.iter().map(|r| num(r, "T_K")).collect();
        for c in ["C11", "C12", "C44"] {
            p36 = p36.with(Series::points(&format!("{c} MD {g}"), t.clone(), rows.iter().map(|r| num(r, &format!("{c}_GPa"))).collect()));
        }
        let d: Vec<_> = rows
            .iter()
            .filter_map(|r| derived([num(r, "C11_GPa") * 1e9, num(r, "C12_GPa") * 1e9, num(r, "C44_GPa") * 1e9]).map(|d| (num(r, "T_K"), d)))
            .collect();
        let tx: Vec<f64> = d.iter().map(|x| x.0).collect();
        p37a = p37a.with(Series::points(&format!("MD {g}"), tx.clone(), d.iter().map(|x| x.1 .0).collect()));
        p37b = p37b.with(Series::points(&format!("MD {g}"), tx.clone(), d.iter().map(|x| x.1 .1).collect()));
        p38 = p38.with(Series::points(&format!("Voigt MD {g}"), tx.clone(), d.iter().map(|x| x.1 .2).collect()));
        p38 = p38.with(Series::points(&format!("Reuss MD {g}"), tx.clone(), d.iter().map(|x| x.1 .3).collect()));
    }
    p36.save(&out.join("fig36_cij_T"))?;
    p37a.save(&out.join("fig37_anisotropy_T"))?;
    p37b.save(&out.join("fig37_poisson_T"))?;
    p38.save(&out.join("fig38_young_T"))?;
    Ok(())
}

/// Figure 33 analogues: C′, C44 and B against the k-mesh and the cutoff sweeps.
fn write_dft_plots(v: &Value, out: &Path) -> Result<()> {
    for sw in arr(&v["pyscf"], "sweeps") {
        let varied = text(sw, "varied");
        let (key, label) = match varied.as_str() {
            "k-mesh" => ("kmesh", "k-points per direction"),
            "cutoff" => ("ke_cutoff_hartree", "density cutoff (Hartree)"),
            _ => continue,
        };
        let rows = arr(sw, "rows");
        if rows.len() < 2 {
            continue;
        }
        let x: Vec<f64> = rows.iter().map(|r| num(r, key)).collect();
        let mut p = Plot::new(&format!("PySCF Ni: convergence against the {varied} (cf. seed Figure 33)"), label, "C (GPa)");
        for (c, k) in [("C′", "Cprime_GPa"), ("C44", "C44_GPa"), ("B", "B_GPa")] {
            let y: Vec<f64> = rows.iter().map(|r| num(r, k)).collect();
            if y.iter().any(|y| y.is_finite()) {
                p = p.with(Series::line(c, x.clone(), y));
            }
        }
        p.save(&out.join(format!("fig33_{}", varied.replace('-', ""))))?;
    }
    Ok(())
}
