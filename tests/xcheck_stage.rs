//! The xcheck stage end to end on a tiny scene: symmetry and SQS always; the LAMMPS
//! 0 K routes, a short temperature series with its Wachtman fit, figures and the report
//! when LAMMPS is installed (otherwise the one-line "run scripts/setup.sh" note).
//!
//! Whether LAMMPS is installed is decided here, not by the stage: the PyPI wheel that
//! `scripts/setup.sh` puts into `.venv/` imports (`.venv/bin/python -c "import lammps"`),
//! or a Debian `lmp` on PATH starts. When it is, the LAMMPS part must have run and given
//! results; when it is not, the stage must say so with the note naming scripts/setup.sh.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use matpipe::pipeline::{ReportContext, RunContext, Scene, Stage};
use matpipe::report::Block;
use matpipe::xcheck::lammps::MISSING;
use matpipe::xcheck::XcheckStage;

/// LAMMPS as `scripts/setup.sh` installs it (the `lammps` wheel in `.venv/`), or a
/// Debian `lmp` on PATH; `Some(how)` when one is there.
fn lammps_installed(root: &Path) -> Option<String> {
    let quiet = |c: &mut Command| c.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success());
    let py = root.join(".venv/bin/python");
    if py.is_file() && quiet(Command::new(&py).args(["-c", "import lammps"])) {
        return Some(format!("{} imports lammps", py.display()));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for n in ["lmp", "lmp_serial", "lmp_mpi"] {
            let exe = dir.join(n);
            if exe.is_file() && quiet(Command::new(&exe).arg("-h")) {
                return Some(format!("{} runs", exe.display()));
            }
        }
    }
    None
}

const SCENE: &str = r#"
[scene]
stages = ["xcheck"]
seed = 5
[xcheck]
potentials = ["ni99"]
ni_cell = 2
alloy_cells = [3]
sqs_sweeps = 30
alloy_zero_k = false
md_potentials = ["ni_u3", "ni99"]
md_cells = [2]
md_temperatures_K = [300.0, 500.0, 700.0, 900.0]
md_replicas = 1
md_equil_steps = 400
md_deform_steps = 800
pyscf = "off"
"#;

#[test]
fn tiny_scene_runs_and_reports_every_part() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::parse(SCENE, Path::new("pipeline/test.toml"), &root, &["xcheck"]).unwrap();
    let cfg = XcheckStage.configure(&scene).unwrap();
    let d = tempfile::tempdir().unwrap();
    let mut ctx = RunContext { stage: "xcheck", out_dir: d.path().to_path_buf(), upstream: BTreeMap::new(), previous: None, scene: &scene, threads: 1, seed: 5, quiet: true };
    XcheckStage.run(&cfg, &mut ctx).unwrap();
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.path().join("results.json")).unwrap()).unwrap();
    // Symmetry: ideal FCC cubic; SQS lower.
    let sym = v["symmetry"].as_array().unwrap();
    assert_eq!(sym[0]["number"], 225);
    assert!(sym.iter().any(|r| r["cell"].as_str().unwrap().starts_with("SQS") && r["number"].as_i64().unwrap() < 195));
    // SQS closer to random than random draws.
    let s = &v["sqs"][0];
    assert_eq!(s["atoms"], 108);
    assert_eq!(s["n_cr"], 24);
    assert!(s["q_sqs"].as_f64().unwrap() < s["q_random_min"].as_f64().unwrap());
    let blocks = XcheckStage.report(&ReportContext { out_dir: d.path(), scene: &scene }).unwrap();
    let Some(how) = lammps_installed(&root) else {
        // not installed: the stage skips the LAMMPS part and says how to enable it
        assert_eq!(v["lammps"]["available"].as_bool(), Some(false), "{}", v["lammps"]);
        assert_eq!(v["lammps"]["message"].as_str(), Some(MISSING));
        assert!(MISSING.contains("run scripts/setup.sh to enable"));
        assert!(v.get("zero_k").is_none() && v.get("md").is_none() && !d.path().join("lammps").exists(), "LAMMPS results without LAMMPS");
        let note = format!("LAMMPS runs skipped: {MISSING}");
        assert!(blocks.iter().any(|b| matches!(b, Block::Warning(w) if *w == note)), "no skip note in the report");
        eprintln!("SKIPPED: the LAMMPS parts of this test (0 K routes, MD series, figures), LAMMPS is not installed; run scripts/setup.sh to enable them");
        return;
    };
    assert_eq!(v["lammps"]["available"].as_bool(), Some(true), "LAMMPS is installed ({how}) but the stage did not use it: {}", v["lammps"]);
    assert_eq!(v["zero_k"].as_array().map(|a| a.len()), Some(1), "one 0 K route (ni99): {}", v["zero_k"]);
    let zk = &v["zero_k"][0];
    assert!((zk["energy"]["C11_GPa"].as_f64().unwrap() / 247.0 - 1.0).abs() < 0.01);
    let series = v["md"]["series"].as_array().unwrap();
    assert_eq!(series.len(), 8);
    for r in series {
        let c11 = r["C11_GPa"].as_f64().unwrap();
        assert!(c11 > 100.0 && c11 < 400.0, "{r}");
        // The NPT box the constants are measured in: expanded, by less than 3 %.
        let (a0, a) = (r["a0_angstrom"].as_f64().unwrap(), r["a_npt_angstrom"].as_f64().unwrap());
        assert!(a > a0 && a < 1.03 * a0, "{r}");
    }
    // Foiles' Ni_u3 softens from 300 to 900 K (Alers, experiment: −60 MPa/K in C11): the
    // least-squares slope of the (noisy, 32-atom, one-replica) series is negative.
    let u3: Vec<f64> = series.iter().filter(|r| r["group"].as_str().unwrap().contains("ni_u3")).map(|r| r["C11_GPa"].as_f64().unwrap()).collect();
    let ym = u3.iter().sum::<f64>() / 4.0;
    let slope: f64 = [-1.5, -0.5, 0.5, 1.5].iter().zip(&u3).map(|(x, y)| x * (y - ym)).sum();
    assert!(slope < 0.0, "ni_u3 C11(T): {u3:?}");
    assert!(v["md"]["wachtman"].as_object().unwrap().values().next().unwrap().get("C11").is_some());
    for f in ["fig36_cij_T.png", "fig37_anisotropy_T.png", "fig37_poisson_T.png", "fig38_young_T.png", "zero_k.csv", "md_series.csv"] {
        assert!(d.path().join(f).is_file(), "{f}");
    }
    assert!(d.path().join("lammps/zero_k_ni99/log.ni.energy").is_file());
    let n_img = blocks.iter().filter(|b| matches!(b, Block::Image { .. })).count();
    assert_eq!(n_img, 4);
    assert!(blocks.iter().any(|b| matches!(b, Block::Comparisons { rows, .. } if rows.iter().any(|r| r.source.contains("Mishin")))));
    assert!(blocks.iter().any(|b| matches!(b, Block::Table { caption, .. } if caption.contains("Error against run time"))));
    assert!(blocks.iter().any(|b| matches!(b, Block::Table { caption, rows, .. } if caption.starts_with("Softening") && rows.len() == 6)));
    assert!(blocks.iter().any(|b| matches!(b, Block::Table { caption, .. } if caption.starts_with("Lattice parameter of the NPT"))));
    assert!(blocks.iter().any(|b| matches!(b, Block::Text(t) if t.contains("Ni99 stiffens"))));
}
