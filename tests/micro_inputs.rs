//! Readers on the real maps shipped in data/micro, and bad input of every kind: each
//! error names the file and what is wrong.

use std::path::{Path, PathBuf};

use matpipe::micro::analysis::{analyse, AnalysisParams};
use matpipe::micro::ebsd;
use matpipe::micro::phase_id;

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/micro").join(rel)
}

#[test]
fn real_ni_superalloy_cpr_map_loads_with_plausible_statistics() {
    let map = ebsd::read(&data("defdap_ni_superalloy/testDataEBSD.cpr")).unwrap();
    assert_eq!(map.len(), 359 * 243);
    assert_eq!(map.rows(), 243);
    assert_eq!(map.phases.len(), 1);
    assert_eq!(map.phases[0].symmetry, ebsd::Symmetry::Cubic);
    // 5199 points have zero bands (6.0 %): coverage 94.1 % in the header
    assert!((map.indexed_fraction() - 0.9404).abs() < 0.001, "{}", map.indexed_fraction());
    let a = analyse(&map, &AnalysisParams::default()).unwrap();
    assert!(a.with_twins.grains > 50 && a.with_twins.grains < 500, "{}", a.with_twins.grains);
    assert!(a.twins_merged.grains < a.with_twins.grains);
    assert!(a.with_twins.mean_ecd_um > 0.5 && a.with_twins.mean_ecd_um < 20.0);
    // an annealed FCC Ni alloy: a large share of Σ3 boundaries
    assert!(a.boundaries.sigma3_length_fraction > 0.3);
    assert!(a.taylor_factor > 2.6 && a.taylor_factor < 3.5, "{}", a.taylor_factor);
}

#[test]
fn real_two_phase_steel_ang_map_loads_both_phases() {
    let f = data("orix_sdss/sdss_ferrite_austenite.ang");
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.len(), 11_700);
    assert_eq!(map.phase.iter().filter(|&&p| p == 1).count(), 5657);
    assert_eq!(map.phase.iter().filter(|&&p| p == 2).count(), 6043);
    let aus = phase_id(&map, "austenite").unwrap();
    let fer = phase_id(&map, "ferrite").unwrap();
    let mut p = AnalysisParams::default();
    p.segment.phase = Some(aus);
    let a = analyse(&map, &p).unwrap();
    assert_eq!(a.seg.valid_points, 5657);
    // austenite (FCC) is twinned, ferrite (BCC) is not
    p.segment.phase = Some(fer);
    let b = analyse(&map, &p).unwrap();
    assert!(a.boundaries.sigma3_length_fraction > 3.0 * b.boundaries.sigma3_length_fraction);
    let e = phase_id(&map, "martensite").unwrap_err().to_string();
    assert!(e.contains("sdss_ferrite_austenite.ang") && e.contains("martensite"), "{e}");
}

fn ang_text(rows: usize, cols: usize, lines: usize) -> String {
    let mut t = String::from("# Phase 1\n# MaterialName Ni\n# Symmetry 43\n# GRID: SqrGrid\n# XSTEP: 1.0\n# YSTEP: 1.0\n");
    t.push_str(&format!("# NCOLS_ODD: {cols}\n# NCOLS_EVEN: {cols}\n# NROWS: {rows}\n"));
    for i in 0..lines {
        t.push_str(&format!("0.1 0.2 0.3 {} {} 50 0.9 1\n", i % cols, i / cols));
    }
    t
}

#[test]
fn bad_ang_files_are_refused_with_file_line_and_field() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("bad.ang");
    // header says 3×4 = 12 points, data has 10
    std::fs::write(&f, ang_text(3, 4, 10)).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("bad.ang") && e.contains("12 points") && e.contains("10 data lines"), "{e}");
    // more data than declared
    std::fs::write(&f, ang_text(2, 2, 5)).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("bad.ang") && e.contains("more data"), "{e}");
    // truncated last line
    let mut t = ang_text(2, 2, 4);
    t.truncate(t.len() - 8);
    std::fs::write(&f, t).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("bad.ang") && e.contains("line 13") && e.contains("truncated"), "{e}");
    // non-numeric value
    let t = ang_text(2, 2, 4).replace("0.1 0.2 0.3 1 0", "0.1 x 0.3 1 0");
    std::fs::write(&f, t).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("field `Phi`") && e.contains("`x`"), "{e}");
    // phase not declared
    let t = ang_text(2, 2, 4).replace("50 0.9 1\n0.1", "50 0.9 7\n0.1");
    std::fs::write(&f, t).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("phase id 7") && e.contains("field `phase`"), "{e}");
    // missing grid
    std::fs::write(&f, "# Phase 1\n# XSTEP: 1\n0 0 0 0 0 1 1 1\n").unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("GRID"), "{e}");
}

#[test]
fn maps_without_indexed_points_or_with_one_grain_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("none.ang");
    std::fs::write(&f, ang_text(3, 3, 9).replace(" 0.9 1\n", " -1 1\n")).unwrap();
    let map = ebsd::read(&f).unwrap();
    let e = analyse(&map, &AnalysisParams::default()).unwrap_err().to_string();
    assert!(e.contains("none.ang") && e.contains("no indexed points"), "{e}");
    let f = d.path().join("one.ang");
    std::fs::write(&f, ang_text(3, 3, 9)).unwrap();
    let map = ebsd::read(&f).unwrap();
    let e = analyse(&map, &AnalysisParams::default()).unwrap_err().to_string();
    assert!(e.contains("one.ang") && e.contains("only 1 grain"), "{e}");
}

#[test]
fn bad_ctf_and_crc_files_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let f = d.path().join("t.ctf");
    std::fs::write(&f, "Channel Text File\nXCells\t2\nYCells\t2\nXStep\t1\nYStep\t1\nPhases\t1\n3.5;3.5;3.5\t90;90;90\tNi\t11\t225\nPhase\tX\tY\tBands\tError\tEuler1\tEuler2\tEuler3\tMAD\tBC\tBS\n1\t0\t0\t8\t0\t10\t20\t30\t0.5\t100\t100\n3\t1\t0\t8\t0\t10\t20\t30\t0.5\t100\t100\n").unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("t.ctf") && e.contains("line 10") && e.contains("phase id 3"), "{e}");
    // .crc whose size disagrees with the header
    let src = data("defdap_ni_superalloy/testDataEBSD.cpr");
    std::fs::copy(&src, d.path().join("cut.cpr")).unwrap();
    let bytes = std::fs::read(src.with_extension("crc")).unwrap();
    std::fs::write(d.path().join("cut.crc"), &bytes[..bytes.len() - 100]).unwrap();
    let e = ebsd::read(&d.path().join("cut.cpr")).unwrap_err().to_string();
    assert!(e.contains("cut.crc") && e.contains("does not match the header") && e.contains("25 B per point"), "{e}");
    // unknown format
    let e = ebsd::read(&d.path().join("x.xyz")).unwrap_err().to_string();
    assert!(e.contains("x.xyz") && e.contains("unknown EBSD format"), "{e}");
}
