//! Names as users write them: potentials, units, modes, rules, families and stage names
//! are matched case-insensitively where that is unambiguous, and an unknown name's
//! error lists what is accepted — through the library, the scenes and the CLI.

use std::path::Path;
use std::process::Command;

use matpipe::dem::anisotropy::stiffness::Family;
use matpipe::dem::BoundaryRule;
use matpipe::elastic::energy_strain::BulkModel;
use matpipe::elastic::stage::AlloyShift;
use matpipe::pipeline::{Scene, Stage};
use matpipe::tensile::modulus::{fit_modulus, ModulusOptions};
use matpipe::tensile::stage::CalibrationChoice;
use matpipe::xcheck::lammps::Lammps;
use matpipe::xcheck::potentials;
use matpipe::xcheck::XcheckStage;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_matpipe"));
    c.current_dir(root());
    c
}

#[test]
fn potentials_resolve_in_any_case_and_unknown_ones_list_the_registry() {
    assert_eq!(potentials::by_name("Ni99").unwrap().name, "ni99");
    assert_eq!(potentials::by_name("NI_SMF7").unwrap().name, "ni_smf7");
    assert_eq!(potentials::by_name("MEAM2NN").unwrap().name, "meam2nn");
    let e = potentials::by_name("Ni98").unwrap_err().to_string();
    assert!(e.contains("unknown potential `Ni98`") && e.contains("ni99, ni_u3, ni_smf7, meam2nn"), "{e}");
    // nothing but case is forgiven
    assert!(potentials::by_name("ni-99").is_err());
}

#[test]
fn cli_lammps_elastic_takes_ni99_as_written() {
    let out = bin()
        .args(["xcheck", "lammps-elastic", "--potential", "Ni99", "--atoms", "32", "--json", "--root-dir"])
        .arg(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("unknown potential"), "{err}");
    if Lammps::find(root()).is_some() {
        assert!(out.status.success(), "{err}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let c11 = v["C11_GPa"].as_f64().unwrap();
        assert!((c11 / 247.0 - 1.0).abs() < 0.01, "C11 = {c11}");
    } else {
        // the name resolved; the run stops at the missing LAMMPS (scripts/setup.sh)
        eprintln!("LAMMPS not installed: checked the name resolution only");
        assert!(!out.status.success());
        assert!(err.contains("LAMMPS not found"), "{err}");
    }
    let bad = bin().args(["xcheck", "lammps-elastic", "--potential", "Ni98"]).output().unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("`Ni98`") && err.contains("ni99, ni_u3, ni_smf7, meam2nn"), "{err}");
}

#[test]
fn scene_names_are_stored_as_the_stage_spells_them() {
    let text = "[scene]\nstages = [\"XCheck\"]\n[xcheck]\npotentials = [\"NI99\", \"Ni_U3\"]\nalloy_potential = \"MEAM2NN\"\nmd_potentials = [\"Ni99\"]\npyscf = \"Off\"\n";
    let s = Scene::parse(text, Path::new("t.toml"), root(), &["elastic", "xcheck"]).unwrap();
    assert_eq!(s.meta.stages, vec!["xcheck"]);
    let p = XcheckStage.configure(&s).unwrap().params;
    assert_eq!(p["potentials"], serde_json::json!(["ni99", "ni_u3"]));
    assert_eq!(p["alloy_potential"], "meam2nn");
    assert_eq!(p["md_potentials"], serde_json::json!(["ni99"]));
    assert_eq!(p["pyscf"], "off");
    // an unknown stage lists the registry's
    let e = Scene::parse("[scene]\nstages = [\"xchek\"]\n", Path::new("t.toml"), root(), &["elastic", "xcheck"])
        .unwrap_err()
        .to_string();
    assert!(e.contains("scene.stages") && e.contains("`xchek`") && e.contains("elastic, xcheck"), "{e}");
    let e = Scene::parse(text.replace("\"Off\"", "\"sometimes\"").as_str(), Path::new("t.toml"), root(), &["xcheck"])
        .map(|s| XcheckStage.configure(&s).unwrap_err().to_string())
        .unwrap();
    assert!(e.contains("xcheck.pyscf") && e.contains("off, smoke, study"), "{e}");
}

#[test]
fn scene_enums_and_modes_in_any_case() {
    let de = |s: &str| serde_json::Value::String(s.into());
    assert_eq!(serde_json::from_value::<CalibrationChoice>(de("Table14")).unwrap(), CalibrationChoice::Table14);
    assert_eq!(serde_json::from_value::<CalibrationChoice>(de("TABLES2-4")).unwrap(), CalibrationChoice::Tables2to4);
    let e = serde_json::from_value::<CalibrationChoice>(de("table15")).unwrap_err().to_string();
    assert!(e.contains("table14, tables2-4"), "{e}");
    assert_eq!(serde_json::from_value::<AlloyShift>(de("Replace")).unwrap(), AlloyShift::Replace);
    assert_eq!(serde_json::from_value::<BulkModel>(de("Birch_Murnaghan")).unwrap(), BulkModel::BirchMurnaghan);
    assert!(serde_json::from_value::<BulkModel>(de("murnaghan")).unwrap_err().to_string().contains("polynomial, birch_murnaghan"));
    // they still write the canonical spelling
    assert_eq!(serde_json::to_value(CalibrationChoice::Tables2to4).unwrap(), de("tables2-4"));
    assert_eq!(serde_json::to_value(BulkModel::BirchMurnaghan).unwrap(), de("birch_murnaghan"));
    assert_eq!(BoundaryRule::parse("Series").unwrap(), BoundaryRule::Series);
    assert!(BoundaryRule::parse("harmonic").unwrap_err().to_string().contains("series"));
    assert_eq!(Family::parse("Z-GT-1").unwrap(), Family::ZGt1);
    assert_eq!(Family::parse("z<1").unwrap(), Family::ZLt1);
    // the R² procedure's toe handling
    let e: Vec<f64> = (0..50).map(|i| i as f64 * 1e-5).collect();
    let s: Vec<f64> = e.iter().map(|x| 200e9 * x).collect();
    assert!(fit_modulus(&e, &s, &ModulusOptions { toe: "Auto".into(), ..Default::default() }).is_ok());
    let err = fit_modulus(&e, &s, &ModulusOptions { toe: "always".into(), ..Default::default() }).unwrap_err().to_string();
    assert!(err.contains("auto, none"), "{err}");
}

#[test]
fn cli_units_in_any_case_and_unknown_units_listed() {
    let file = root().join("data/tensile/al6061_sandia/cleaned_CA-RD-01.csv");
    let run = |stress_unit: &str| {
        bin()
            .args(["tensile", "analyze", "--input"])
            .arg(&file)
            .args(["--strain-col", "Engineering_Strain", "--strain-unit", "Fraction"])
            .args(["--stress-col", "engineering_stress", "--stress-unit", stress_unit, "--json"])
            .output()
            .unwrap()
    };
    let out = run("KSI");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["uts_MPa"].as_f64().unwrap() - 47.0 * 6.894757).abs() < 0.5);
    let out = run("bar");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cleaned_CA-RD-01.csv") && err.contains("`bar`") && err.contains("Pa, kPa, MPa"), "{err}");
    // the run command's stage names
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("pipeline")).unwrap();
    std::fs::write(d.path().join("pipeline/nimonic75.toml"), "[scene]\nstages = [\"Report\"]\n").unwrap();
    let out = bin().args(["run", "--dry-run", "REPORT"]).current_dir(d.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("report"));
    let out = bin().args(["run", "--dry-run", "tensile"]).current_dir(d.path()).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown stage `tensile`") && err.contains("expected one of: report"), "{err}");
}
