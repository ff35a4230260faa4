//! Running the PySCF part: the settings (reusing finished ones), the sweeps' rows and
//! the additive estimate of the converged constants.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde_json::{json, Value};

use super::params::Params;
use super::pyscf_plan::{smoke_setting, study_plan, scf_seconds_estimate, Sweep};
use crate::error::{Error, Result};
use crate::pipeline::RunContext;
use crate::xcheck::pyscf;

/// The PySCF part of the stage (`xcheck.pyscf`: off, smoke or study) as `results.json → pyscf`.
pub(super) fn run_pyscf(p: &Params, root: &Path, out: &Path, ctx: &RunContext<'_>) -> Result<Value> {
    if p.pyscf == "off" {
        return Ok(json!({"available": Value::Null, "mode": "off"}));
    }
    let py = match pyscf::find_python(root) {
        Some(py) => py,
        None => {
            ctx.note(pyscf::MISSING);
            return Ok(json!({"available": false, "mode": p.pyscf, "message": pyscf::MISSING}));
        }
    };
    let script = root.join("scripts/xcheck/pyscf_strain.py");
    let (settings, sweeps) = if p.pyscf == "smoke" {
        (vec![smoke_setting()], vec![])
    } else {
        study_plan(p)
    };
    // Finished settings of the previous run carry forward (see `pyscf` module docs).
    let cache = out.join("pyscf/cache");
    let mut carried = 0;
    if p.pyscf_reuse {
        if let Some(prev) = &ctx.previous {
            carried = pyscf::carry_cache(&prev.join("pyscf/cache"), &cache)?;
        }
    }
    let script_text = std::fs::read(&script).map_err(|e| Error::io(&script, e))?;
    let mut hits = vec![false; settings.len()];
    if p.pyscf_reuse {
        for (i, s) in settings.iter().enumerate() {
            hits[i] = pyscf::cached(&cache, &pyscf::cache_key(&pyscf::job_text(s)?, &script_text), pyscf::states(s).len()).is_some();
        }
    }
    let n_scf: usize = settings.iter().zip(&hits).filter(|(_, h)| !**h).map(|(s, _)| pyscf::states(s).len()).sum();
    let n_reused = hits.iter().filter(|h| **h).count();
    if p.pyscf == "study" {
        let est: f64 = settings.iter().zip(&hits).filter(|(_, h)| !**h).map(|(s, _)| pyscf::states(s).len() as f64 * scf_seconds_estimate(s)).sum();
        let reuse = if n_reused > 0 { format!(" ({n_reused} reused from the previous run)") } else { String::new() };
        ctx.note(&format!("PySCF study: {} settings{reuse}, {n_scf} SCF runs to do, estimated {:.0} min", settings.len(), est.max(0.0) / 60.0));
    }
    let pb = ctx.progress(n_scf as u64, "PySCF SCF runs");
    let mut rows = vec![];
    let mut errors = vec![];
    for (i, s) in settings.iter().enumerate() {
        // A failed DFT setting (SCF trouble, timeout) is reported, not fatal: the
        // cross-check is optional and the other settings still mean something.
        let c = p.pyscf_reuse.then_some(cache.as_path());
        let hit = hits[i];
        match pyscf::run_setting(&py, &script, &out.join("pyscf"), &format!("setting_{i}"), s, Duration::from_secs_f64(p.pyscf_timeout_s), c, |_, _| {
            if !hit {
                pb.inc(1)
            }
        }) {
            Ok(r) => rows.push((i, r)),
            Err(e) => {
                ctx.note(&format!("PySCF setting {i} failed: {e}"));
                errors.push(format!("setting {i} (k = {}, {}): {e}", s.kmesh, s.basis));
            }
        }
    }
    pb.finish_and_clear();
    let gpa = |x: Option<f64>| x.map(|v| v / 1e9);
    let row_json = |i: usize, r: &pyscf::DftResult| {
        let (c11, c12) = match r.bulk {
            Some(b) => (Some((b + 4.0 * r.cprime.0 / 3.0) / 1e9), Some((b - 2.0 * r.cprime.0 / 3.0) / 1e9)),
            None => (None, None),
        };
        json!({"setting": i, "element": r.setting.element, "kmesh": r.setting.kmesh, "basis": r.setting.basis,
               "ke_cutoff_hartree": r.setting.ke_cutoff_hartree, "spin_polarised": r.setting.spin_polarised,
               "Cprime_GPa": r.cprime.0 / 1e9, "Cprime_se_GPa": r.cprime.1 / 1e9, "C44_GPa": r.c44.0 / 1e9, "C44_se_GPa": r.c44.1 / 1e9,
               "B_GPa": gpa(r.bulk), "pressure_GPa": gpa(r.pressure), "C11_GPa": c11, "C12_GPa": c12,
               "symmetry_gap_meV": r.symmetry_gap_j / 1.602_176_634e-22, "moment_muB": r.moment_bohr_magneton,
               "scf_runs": r.scf_runs, "converged": r.converged, "wall_s": r.wall_s, "threads": pyscf::omp_threads(&r.setting), "reused": r.reused})
    };
    let out_rows: Vec<Value> = rows.iter().map(|(i, r)| row_json(*i, r)).collect();
    // Each sweep: its rows with differences from the sweep's last (most converged) setting.
    let by_setting = |i: usize| rows.iter().find(|(j, _)| *j == i).map(|(_, r)| r);
    let sweeps_json: Vec<Value> = sweeps
        .iter()
        .map(|sw| {
            let done: Vec<(usize, &pyscf::DftResult)> = sw.settings.iter().filter_map(|&i| by_setting(i).map(|r| (i, r))).collect();
            let reference = done.last().map(|(_, r)| (r.cprime.0, r.c44.0, r.bulk));
            let rs: Vec<Value> = done
                .iter()
                .map(|(i, r)| {
                    let mut v = row_json(*i, r);
                    if let Some((rc, r44, rb)) = reference {
                        v["dCprime_GPa"] = json!((r.cprime.0 - rc) / 1e9);
                        v["dC44_GPa"] = json!((r.c44.0 - r44) / 1e9);
                        v["dB_GPa"] = json!(r.bulk.zip(rb).map(|(a, b)| (a - b) / 1e9));
                    }
                    v
                })
                .collect();
            json!({"varied": sw.varied, "rows": rs, "complete": done.len() == sw.settings.len()})
        })
        .collect();
    let composite = composite_estimate(&sweeps, &|i| by_setting(i));
    Ok(json!({"available": true, "mode": p.pyscf, "python": py.display().to_string(), "settings": out_rows, "sweeps": sweeps_json,
              "composite": composite, "errors": errors, "reuse": p.pyscf_reuse, "reused": rows.iter().filter(|(_, r)| r.reused).count(), "carried_entries": carried}))
}

/// Additive (focal-point) estimate of the converged constants from one-factor sweeps:
/// X ≈ X(k_max; base cutoff, base basis) + Σ_sweeps [X(last) − X(base)] over the cutoff
/// and basis sweeps, for X = C′, C44, B (zero where the base is the sweep's last). It assumes the cutoff and basis errors do not
/// depend on the k-mesh (they come from the core region, the k error from the Fermi
/// surface). Standard errors of C′ and C44 add in quadrature. None unless the k-point
/// sweep and every other sweep completed.
pub(super) fn composite_estimate<'a>(sweeps: &[Sweep], by_setting: &dyn Fn(usize) -> Option<&'a pyscf::DftResult>) -> Value {
    let Some(ks) = sweeps.iter().find(|s| s.varied == "k-mesh") else { return Value::Null };
    let get = |i: usize| by_setting(i);
    let Some(top) = ks.settings.last().and_then(|&i| get(i)) else { return Value::Null };
    let (mut cp, mut c44, mut b) = (top.cprime.0, top.c44.0, top.bulk);
    let (mut vcp, mut v44) = (top.cprime.1.powi(2), top.c44.1.powi(2));
    let mut parts = vec![format!("k = {}", top.setting.kmesh)];
    let mut worst = 0.0f64;
    for sw in sweeps.iter().filter(|s| s.varied != "k-mesh") {
        if sw.settings.iter().any(|&i| get(i).is_none()) {
            return Value::Null;
        }
        // The base setting of this sweep is the one the k-point sweep's settings share
        // (same cutoff and basis as the top k-point setting).
        let base = sw.settings.iter().filter_map(|&i| get(i)).find(|r| r.setting.ke_cutoff_hartree == top.setting.ke_cutoff_hartree && r.setting.basis == top.setting.basis);
        let (Some(first), Some(last)) = (base, sw.settings.last().and_then(|&i| get(i))) else { return Value::Null };
        if std::ptr::eq(first, last) {
            continue;
        }
        let rel = |d: f64, x: f64| if x != 0.0 { (d / x).abs() } else { f64::INFINITY };
        worst = worst.max(rel(last.cprime.0 - first.cprime.0, top.cprime.0)).max(rel(last.c44.0 - first.c44.0, top.c44.0));
        if let (Some(l), Some(f), Some(t)) = (last.bulk, first.bulk, top.bulk) {
            worst = worst.max(rel(l - f, t));
        }
        cp += last.cprime.0 - first.cprime.0;
        c44 += last.c44.0 - first.c44.0;
        b = match (b, last.bulk, first.bulk) {
            (Some(b), Some(l), Some(f)) => Some(b + l - f),
            _ => None,
        };
        vcp += last.cprime.1.powi(2) + first.cprime.1.powi(2);
        v44 += last.c44.1.powi(2) + first.c44.1.powi(2);
        parts.push(match sw.varied {
            "cutoff" => format!("cutoff {} → {} Ha", first.setting.ke_cutoff_hartree.unwrap_or(f64::NAN), last.setting.ke_cutoff_hartree.unwrap_or(f64::NAN)),
            _ => format!("basis {} → {}", first.setting.basis, last.setting.basis),
        });
    }
    let (c11, c12) = match b {
        Some(b) => (Some((b + 4.0 * cp / 3.0) / 1e9), Some((b - 2.0 * cp / 3.0) / 1e9)),
        None => (None, None),
    };
    json!({"Cprime_GPa": cp / 1e9, "Cprime_se_GPa": vcp.sqrt() / 1e9, "C44_GPa": c44 / 1e9, "C44_se_GPa": v44.sqrt() / 1e9,
           "B_GPa": b.map(|x| x / 1e9), "C11_GPa": c11, "C12_GPa": c12, "terms": parts.join(" + "), "corrections": parts.len() - 1,
           "largest_relative_correction": worst})
}

/// `pyscf/__init__.py` inside the project's virtual environment, if installed there.
pub(super) fn pyscf_package_marker(root: &Path) -> Option<PathBuf> {
    let lib = root.join(".venv/lib");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&lib).ok()?.flatten().map(|e| e.path()).collect();
    dirs.sort();
    dirs.into_iter()
        .map(|d| d.join("site-packages/pyscf/__init__.py"))
        .find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::super::report::{num, COMPOSITE_TRUST};
    use super::*;
    use crate::xcheck::pyscf::Setting;

    #[test]
    fn composite_adds_the_cutoff_and_basis_corrections_to_the_densest_k_mesh() {
        let set = |k: usize, cut: f64, basis: &str| Setting {
            element: "Ni".into(),
            a_angstrom: 3.52,
            kmesh: k,
            basis: basis.into(),
            pseudo: "gth-pbe".into(),
            ke_cutoff_hartree: Some(cut),
            smearing_hartree: 0.005,
            spin_polarised: true,
            strains: vec![0.01],
            bulk_strain: Some(0.01),
            threads: 1,
        };
        let res = |s: Setting, cp: f64, c44: f64, b: f64| pyscf::DftResult {
            setting: s,
            cprime: (cp * 1e9, 1e9),
            c44: (c44 * 1e9, 2e9),
            bulk: Some(b * 1e9),
            pressure: Some(0.0),
            symmetry_gap_j: 0.0,
            moment_bohr_magneton: 0.6,
            scf_runs: 8,
            wall_s: 1.0,
            converged: true,
            reused: false,
        };
        // Settings: 0 = (k2, 80 Ha, SZV) base, 1 = (k4, 80, SZV), 2 = (k2, 160, SZV), 3 = (k2, 80, DZVP).
        let rows = [
            res(set(2, 80.0, "szv"), 40.0, 100.0, 180.0),
            res(set(4, 80.0, "szv"), 50.0, 120.0, 190.0),
            res(set(2, 160.0, "szv"), 45.0, 90.0, 185.0),
            res(set(2, 80.0, "dzvp"), 38.0, 110.0, 178.0),
        ];
        let sweeps = [
            Sweep { varied: "k-mesh", settings: vec![0, 1] },
            Sweep { varied: "cutoff", settings: vec![0, 2] },
            Sweep { varied: "basis", settings: vec![0, 3] },
        ];
        let c = composite_estimate(&sweeps, &|i| rows.get(i));
        // C′ = 50 + (45 − 40) + (38 − 40) = 53; C44 = 120 − 10 + 10 = 120; B = 190 + 5 − 2 = 193.
        assert!((num(&c, "Cprime_GPa") - 53.0).abs() < 1e-9, "{c}");
        assert!((num(&c, "C44_GPa") - 120.0).abs() < 1e-9);
        assert!((num(&c, "B_GPa") - 193.0).abs() < 1e-9);
        assert!((num(&c, "C11_GPa") - (193.0 + 4.0 * 53.0 / 3.0)).abs() < 1e-9);
        assert!((num(&c, "C12_GPa") - (193.0 - 2.0 * 53.0 / 3.0)).abs() < 1e-9);
        // Five independent standard errors of 1 GPa in quadrature.
        assert!((num(&c, "Cprime_se_GPa") - 5f64.sqrt()).abs() < 1e-9);
        assert_eq!(num(&c, "corrections"), 2.0);
        // The largest correction relative to the densest k-mesh's value: |45 − 40| / 50.
        assert!((num(&c, "largest_relative_correction") - 0.1).abs() < 1e-12, "{c}");
        assert!(num(&c, "largest_relative_correction") < COMPOSITE_TRUST);
        // A basis correction larger than the value it corrects is flagged (what the Ni
        // study gives at k = 2: the minimal basis's C′ there is not even positive).
        let mut wild = rows.clone();
        wild[3].cprime.0 = 120e9;
        let c = composite_estimate(&sweeps, &|i| wild.get(i));
        assert!((num(&c, "largest_relative_correction") - 1.6).abs() < 1e-12, "{c}");
        // A failed setting leaves no estimate.
        let c = composite_estimate(&sweeps, &|i| if i == 3 { None } else { rows.get(i) });
        assert!(c.is_null());
    }
}
