//! Wachtman extrapolation (seed Eq. 20): known-parameter recovery, the measured Ni
//! series (Alers 1960), stiff and extreme cases, and the direct command.

use std::fs;
use std::process::Command;

use matpipe::elastic::io::read_series;
use matpipe::elastic::wachtman::{fit_wachtman, shape};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const ALERS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/elastic/ni_alers1960.csv");

fn matpipe(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_matpipe")).args(args).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

#[test]
fn series_generated_from_known_parameters_is_recovered_with_calibrated_intervals() {
    let (c0, b, tm) = (261e9, 0.066e9, 210.0);
    let nd = Normal::new(0.0, 0.15e9).unwrap();
    let mut covered = 0;
    let n = 30;
    for seed in 0..n {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let t: Vec<f64> = (0..39).map(|i| 20.0 * i as f64).collect();
        let c: Vec<f64> = t.iter().map(|&x| c0 - b * shape(x, tm) + nd.sample(&mut rng)).collect();
        let f = fit_wachtman(&t, &c).unwrap();
        let se = f.stderr();
        assert!((f.c0 - c0).abs() < 4.0 * se[0], "C0 {} ± {}", f.c0, se[0]);
        assert!((f.b - b).abs() < 4.0 * se[1], "B {} ± {}", f.b, se[1]);
        assert!((f.tm - tm).abs() < 4.0 * se[2], "TM {} ± {}", f.tm, se[2]);
        let (lo, hi) = f.ci(873.0);
        let truth = c0 - b * shape(873.0, tm);
        if lo <= truth && truth <= hi {
            covered += 1;
        }
    }
    // 95 % intervals: coverage of the truth at the extrapolated 873 K.
    assert!(covered >= 26, "covered {covered}/{n}");
}

#[test]
fn nickel_softening_extrapolates_to_873_k_with_flagged_extrapolation() {
    let s = read_series(std::path::Path::new(ALERS)).unwrap();
    assert_eq!(s.t_k.len(), 39);
    let col = |n: &str| s.columns.iter().find(|(m, _)| m == n).unwrap().1.clone();
    let c11 = fit_wachtman(&s.t_k, &col("C11")).unwrap();
    let c44 = fit_wachtman(&s.t_k, &col("C44")).unwrap();
    let c12 = fit_wachtman(&s.t_k, &col("C12")).unwrap();
    // The fit reproduces the measurements to better than 1 GPa and C0 the 0 K value.
    assert!(c11.rms < 1e9 && c44.rms < 0.5e9 && c12.rms < 0.5e9);
    assert!((c11.c0 - 261.2e9).abs() < 1.5e9 && (c44.c0 - 131.7e9).abs() < 1e9);
    // 873 K: beyond the data (760 K), flagged, not "far".
    let x = c11.extrapolation(873.15);
    assert!(x.outside && !x.far && (x.beyond_k - 113.15).abs() < 1e-9);
    // Softening continues: below the last measurement, above a linear-in-T floor.
    let v = c11.eval(873.15);
    assert!(v < 223.2e9 && v > 200e9, "{v}");
    let (lo, hi) = c11.ci(873.15);
    assert!(lo < v && v < hi && hi - lo < 20e9);
    // C12 is nearly flat: its T_M is reported as not determined, and its band is
    // wider than its tiny residual scatter would suggest.
    assert!(!c12.tm_determined, "{:?}", c12.tm_interval);
    let (lo, hi) = c12.ci(873.15);
    assert!(hi - lo > 4.0 * c12.rms, "{lo} {hi} {}", c12.rms);
    // Correlated residuals are recognised (smooth misfit of the measured curve).
    assert!(c11.residual_autocorrelation > 0.5 && c11.variance_inflation > 3.0);
}

#[test]
fn zero_temperature_and_t_much_below_tm_give_finite_values() {
    // Stiff case: T_M huge compared with the data, all points at T ≪ T_M except two.
    let t = [0.0, 1e-6, 1.0, 5.0, 300.0, 600.0];
    let c = [100e9, 100e9, 100e9, 100e9, 99.0e9, 97.0e9];
    let f = fit_wachtman(&t, &c).unwrap();
    for x in [0.0, 1e-300, 1e-6, 1.0, 873.0] {
        assert!(f.eval(x).is_finite(), "{x}");
        let (lo, hi) = f.ci(x);
        assert!(lo.is_finite() && hi.is_finite(), "{x}");
    }
    assert_eq!(f.eval(0.0), f.c0);
}

#[test]
fn cli_wachtman_json_has_the_contract_keys_and_flags_far_extrapolation() {
    let (code, out, err) = matpipe(&["elastic", "wachtman", "--input", ALERS, "--at", "873.15", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for c in ["C11", "C12", "C44"] {
        for k in ["C0_GPa", "B_GPa_per_K", "TM_K", "rms_GPa", "at_GPa"] {
            assert!(v[c][k].as_f64().unwrap().is_finite(), "{c}.{k}");
        }
        let ci = v[c]["at_ci_GPa"].as_array().unwrap();
        let at = v[c]["at_GPa"].as_f64().unwrap();
        assert!(ci[0].as_f64().unwrap() < at && at < ci[1].as_f64().unwrap());
        assert_eq!(v[c]["extrapolated"], true);
        assert_eq!(v[c]["far_extrapolation"], false);
    }
    assert!(v["C11"]["at_GPa"].as_f64().unwrap() < v["C11"]["C0_GPa"].as_f64().unwrap());
    let (code, out, _) = matpipe(&["elastic", "wachtman", "--input", ALERS, "--at", "2500"]);
    assert_eq!(code, 0);
    assert!(out.contains("FAR EXTRAPOLATION"), "{out}");
}

#[test]
fn bad_series_are_refused_naming_file_row_and_column() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("few.csv");
    fs::write(&f, "T_K,C11_GPa\n0,261\n300,250\n600,232\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "wachtman", "--input", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("few.csv") && err.contains("C11_GPa") && err.contains("at least 4"), "{err}");
    let f = d.path().join("nan.csv");
    fs::write(&f, "T_K,C11_GPa\n0,261\n300,NaN\n600,232\n700,228\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "wachtman", "--input", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("nan.csv, line 3") && err.contains("C11_GPa"), "{err}");
    let f = d.path().join("mixed.csv");
    fs::write(&f, "T_K,C11_GPa,C11_Pa\n0,261,2.61e11\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "wachtman", "--input", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("mixed units"), "{err}");
    let f = d.path().join("mag.csv");
    fs::write(&f, "T_K,C11_GPa\n0,261\n100,259\n200,2.55e11\n300,250\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "wachtman", "--input", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("line 4") && err.contains("mixed units"), "{err}");
    let f = d.path().join("equal.csv");
    fs::write(&f, "T_K,C11_GPa\n300,250\n300,250.1\n300,249.9\n300,250\n").unwrap();
    let (code, _, err) = matpipe(&["elastic", "wachtman", "--input", f.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("equal.csv") && err.contains("distinct temperatures"), "{err}");
}
