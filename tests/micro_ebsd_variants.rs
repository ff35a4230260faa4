//! The EBSD readers on the variants the field's tools write: `.ang` symmetry as TSL
//! code or Hermann–Mauguin symbol and phases numbered from 0 or 1 (OIM, MTEX, orix),
//! the 8- to 14-column `.ang` layouts, `.ctf` phase lines with and without the space
//! group, column text with declared or headed columns; and damaged input (truncated,
//! BOM, CRLF, binary data) read correctly or refused naming file and line.
//!
//! Every file is written by the test in the exporter's style from one model map: an
//! 8 × 8 square grid of four grains (15, 25, 9 and 15 points) with known Euler angles.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use matpipe::micro::analysis::{analyse, AnalysisParams};
use matpipe::micro::ebsd::{self, columns, AngleUnit, EbsdMap, EulerFrame, Symmetry, TextOptions};
use matpipe::micro::orientation::from_bunge;
use matpipe::micro::quat::Quat;
use matpipe::pipeline::{registry::registry, Engine, RunOptions, Scene};

const N: usize = 8;
const STEP: f64 = 0.5;
/// The grain boundaries: columns below `CX` and rows below `RY` (grains of 15, 25, 9 and 15 points).
const CX: usize = 3;
const RY: usize = 5;
/// Bunge angles (rad) of the four grains: pairwise disorientations well above 15°.
const GRAINS: [[f64; 3]; 4] = [[0.3, 0.5, 0.2], [1.2, 0.8, 0.4], [2.0, 0.3, 1.1], [0.7, 1.1, 0.9]];

struct Pt {
    e: [f64; 3],
    x: f64,
    y: f64,
}

/// The model map, row by row, x fastest.
fn model() -> Vec<Pt> {
    let mut v = Vec::new();
    for r in 0..N {
        for c in 0..N {
            let g = (r >= RY) as usize * 2 + (c >= CX) as usize;
            v.push(Pt { e: GRAINS[g], x: c as f64 * STEP, y: r as f64 * STEP });
        }
    }
    v
}

/// Rotation angle between two orientations (no symmetry), rad.
fn angle(a: &Quat, b: &Quat) -> f64 {
    let d = a.conj().mul(b);
    2.0 * (d.x * d.x + d.y * d.y + d.z * d.z).sqrt().atan2(d.w.abs())
}

fn max_angle(a: &EbsdMap, b: &EbsdMap) -> f64 {
    assert_eq!(a.len(), b.len());
    a.q.iter().zip(&b.q).map(|(p, q)| angle(p, q)).fold(0.0, f64::max)
}

fn ang_header(phases: &[(u32, &str, &str)]) -> String {
    let mut t = String::from("# TEM_PIXperUM          1.000000\n# x-star                 0.500000\n# y-star                 0.500000\n# z-star                 0.700000\n# WorkingDistance        15.000000\n#\n");
    for (id, name, sym) in phases {
        writeln!(t, "# Phase {id}\n# MaterialName  \t{name}\n# Formula     \t{name}\n# Info          \n# Symmetry              {sym}").unwrap();
        t.push_str("# LatticeConstants      3.600 3.600 3.600  90.000  90.000  90.000\n# NumberFamilies        0\n#\n");
    }
    writeln!(t, "# GRID: SqrGrid\n# XSTEP: {STEP}\n# YSTEP: {STEP}\n# NCOLS_ODD: {N}\n# NCOLS_EVEN: {N}\n# NROWS: {N}\n#\n# OPERATOR: \n#\n# SAMPLEID: \n#\n# SCANID: \n#").unwrap();
    t
}

/// A single-phase `.ang` with `extra` columns after the eight (0: 8 columns, 2: OIM's
/// SEM + Fit, 6: OIM 8's 14 columns) and the data phase number `pid`.
fn ang_text(phases: &[(u32, &str, &str)], pid: u32, extra: usize, column_lines: bool) -> String {
    let mut t = ang_header(phases);
    if column_lines {
        let names = ["phi1", "PHI", "phi2", "x", "y", "IQ", "CI", "Phase index", "SEM", "Fit", "PRIAS Bottom Strip", "PRIAS Center Square", "PRIAS Top Strip", "Custom Value"];
        writeln!(t, "# COLUMN_COUNT: {}\n# COLUMN_HEADERS: {}", 8 + extra, names[..8 + extra].join(", ")).unwrap();
        t.push_str("# COLUMN_UNITS: radians, radians, radians, microns, microns, , , , , degrees, , , , \n");
    }
    for p in model() {
        write!(t, "{:.6} {:.6} {:.6} {:.5} {:.5} 1250.3 0.812 {pid}", p.e[0], p.e[1], p.e[2], p.x, p.y).unwrap();
        for k in 0..extra {
            write!(t, " {}", [3215.0, 0.71, 11.0, 12.0, 13.0, 0.0][k]).unwrap();
        }
        t.push('\n');
    }
    t
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    f
}

fn grains(map: &EbsdMap) -> usize {
    analyse(map, &AnalysisParams::default()).unwrap().with_twins.grains
}

#[test]
fn mtex_orix_style_ang_with_phase_0_and_symbol_m3m_reads_as_cubic_and_analyses() {
    let d = tempfile::tempdir().unwrap();
    let f = write(d.path(), "mtex.ang", &ang_text(&[(0, "Iron fcc", "m-3m")], 0, 2, false));
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.phases.len(), 1);
    assert_eq!(map.phases[0].symmetry, Symmetry::Cubic);
    assert_eq!(map.phases[0].name, "Iron fcc");
    // the header's phase 0 is the map's phase 1, and every point is on it
    assert_eq!(map.phases[0].id, 1);
    assert!(map.phase.iter().all(|&p| p == 1));
    assert_eq!(grains(&map), 4);
    // orix's 1-based data under a 0-based header: the same map
    let g = write(d.path(), "orix.ang", &ang_text(&[(0, "Iron fcc", "m-3m")], 1, 2, false));
    let m2 = ebsd::read(&g).unwrap();
    assert_eq!(m2.phase, map.phase);
    assert_eq!(map.q, m2.q);
    for sym in ["m3m", "432", "43", "-43m", "m-3m", "4/m -3 2/m"] {
        let f = write(d.path(), "s.ang", &ang_text(&[(1, "Ni", sym)], 1, 0, false));
        assert_eq!(ebsd::read(&f).unwrap().phases[0].symmetry, Symmetry::Cubic, "{sym}");
    }
}

#[test]
fn two_phase_ang_numbered_from_0_maps_data_phases_either_way() {
    let d = tempfile::tempdir().unwrap();
    let header = ang_header(&[(0, "austenite", "m-3m"), (1, "ferrite", "432")]);
    // data 0-based as the header (orix): the left half phase 0, the right half phase 1
    let data = |base: u32, unindexed_last: bool| {
        let mut t = header.clone();
        for (i, p) in model().iter().enumerate() {
            let mut pid = base + (p.x >= STEP * (N / 2) as f64) as u32;
            if unindexed_last && i == N * N - 1 {
                pid = 0;
            }
            writeln!(t, "{:.6} {:.6} {:.6} {:.5} {:.5} 1250.3 0.812 {pid}", p.e[0], p.e[1], p.e[2], p.x, p.y).unwrap();
        }
        t
    };
    let m0 = ebsd::read(&write(d.path(), "zero.ang", &data(0, false))).unwrap();
    assert_eq!(m0.phases.iter().map(|p| p.id).collect::<Vec<_>>(), [1, 2]);
    assert_eq!(m0.phase.iter().filter(|&&p| p == 1).count(), N * N / 2);
    assert_eq!(m0.phase.iter().filter(|&&p| p == 2).count(), N * N / 2);
    // 1-based data under the 0-based header, 0 = not indexed
    let m1 = ebsd::read(&write(d.path(), "one.ang", &data(1, true))).unwrap();
    assert_eq!(m1.phase[..N * N - 1], m0.phase[..N * N - 1]);
    assert_eq!(m1.phase[N * N - 1], 0);
    assert_eq!(matpipe::micro::phase_id(&m1, "ferrite").unwrap(), 2);
    // a phase number neither convention declares
    let bad = data(0, false).replacen(" 0.812 0\n", " 0.812 5\n", 1);
    let e = ebsd::read(&write(d.path(), "bad.ang", &bad)).unwrap_err().to_string();
    assert!(e.contains("bad.ang") && e.contains("line 36") && e.contains("field `phase`") && e.contains("phase id 5"), "{e}");
}

#[test]
fn hexagonal_and_lower_cubic_phases_are_kept_by_name_and_refused_without_contradiction() {
    let d = tempfile::tempdir().unwrap();
    for (code, laue) in [("6/mmm", "6/mmm"), ("62", "6/mmm"), ("622", "6/mmm"), ("6", "6/m"), ("-3m", "-3m"), ("32", "-3m"), ("4/mmm", "4/mmm"), ("42", "4/mmm"), ("22", "mmm"), ("2", "2/m"), ("20", "2/m"), ("1", "-1")] {
        let f = write(d.path(), "h.ang", &ang_text(&[(1, "Ti", code)], 1, 0, false));
        assert_eq!(ebsd::read(&f).unwrap().phases[0].symmetry, Symmetry::Other(laue.into()), "{code}");
    }
    // a Ni + Ti map: the two grains right of column CX are titanium
    let mut t = ang_header(&[(1, "Ni", "43"), (2, "Titanium alpha", "6/mmm")]);
    for p in model() {
        let pid = 1 + (p.x >= STEP * CX as f64 - 1e-9) as u32;
        writeln!(t, "{:.6} {:.6} {:.6} {:.5} {:.5} 1250.3 0.812 {pid}", p.e[0], p.e[1], p.e[2], p.x, p.y).unwrap();
    }
    let f = write(d.path(), "niti.ang", &t);
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.phases[1].symmetry, Symmetry::Other("6/mmm".into()));
    let e = analyse(&map, &AnalysisParams::default()).unwrap_err().to_string();
    assert!(e.contains("niti.ang") && e.contains("Titanium alpha") && e.contains("Laue class 6/mmm (hexagonal)") && e.contains("only the cubic Laue class m-3m"), "{e}");
    assert!(e.contains("`Ni`") && !e.contains("Other(") && !e.contains("has Laue class m-3m"), "{e}");
    // the cubic phase alone analyses: its two grains
    let mut p = AnalysisParams::default();
    p.segment.phase = Some(matpipe::micro::phase_id(&map, "Ni").unwrap());
    assert_eq!(analyse(&map, &p).unwrap().with_twins.grains, 2);
    // m-3 is cubic but not m-3m: refused, saying why
    let f = write(d.path(), "pyrite.ang", &ang_text(&[(1, "pyrite", "m-3")], 1, 0, false));
    let map = ebsd::read(&f).unwrap();
    assert_eq!(map.phases[0].symmetry, Symmetry::Other("m-3".into()));
    let e = analyse(&map, &AnalysisParams::default()).unwrap_err().to_string();
    assert!(e.contains("Laue class m-3 (cubic)") && e.contains("12 proper rotations") && e.contains("no m-3m phase"), "{e}");
    // an unknown code is refused where it is written
    let f = write(d.path(), "odd.ang", &ang_text(&[(1, "Ni", "99")], 1, 0, false));
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("odd.ang") && e.contains("line 11") && e.contains("field `Symmetry`") && e.contains("`99`") && e.contains("m-3m"), "{e}");
}

#[test]
fn ang_with_8_10_and_14_columns_reads_the_same_orientations() {
    let d = tempfile::tempdir().unwrap();
    let ph = [(1, "Ni", "43")];
    let m8 = ebsd::read(&write(d.path(), "c8.ang", &ang_text(&ph, 1, 0, false))).unwrap();
    let m10 = ebsd::read(&write(d.path(), "c10.ang", &ang_text(&ph, 1, 2, false))).unwrap();
    let m10h = ebsd::read(&write(d.path(), "c10h.ang", &ang_text(&ph, 1, 2, true))).unwrap();
    let m14 = ebsd::read(&write(d.path(), "c14.ang", &ang_text(&ph, 1, 6, true))).unwrap();
    let m14p = ebsd::read(&write(d.path(), "c14p.ang", &ang_text(&ph, 1, 6, false))).unwrap();
    for m in [&m10, &m10h, &m14, &m14p] {
        assert_eq!(m8.q, m.q);
        assert_eq!(m.phase, m8.phase);
        assert_eq!(m.x_um, m8.x_um);
        assert_eq!(m.fields["CI"], m8.fields["CI"]);
        assert!((m.fields["SEM"][0] - 3215.0).abs() < 1e-3 && (m.fields["Fit"][0] - 0.71).abs() < 1e-6);
    }
    assert!(!m8.fields.contains_key("SEM"));
    // the orientations are the file's Euler angles in the map frame (the 90° TSL rotation)
    let rot = ebsd::ang::tsl_frame_rotation();
    let g = GRAINS[0];
    assert!(angle(&m8.q[0], &from_bunge(g[0], g[1], g[2]).mul(&rot)) < 1e-12);
    // COLUMN_HEADERS are read by name: the same data in another column order
    let mut t = ang_header(&ph);
    t.push_str("# COLUMN_COUNT: 9\n# COLUMN_HEADERS: x, y, IQ, CI, Phase index, phi1, PHI, phi2, Fit\n");
    for p in model() {
        writeln!(t, "{:.5} {:.5} 1250.3 0.812 1 {:.6} {:.6} {:.6} 0.71", p.x, p.y, p.e[0], p.e[1], p.e[2]).unwrap();
    }
    let mr = ebsd::read(&write(d.path(), "reordered.ang", &t)).unwrap();
    assert_eq!(m8.q, mr.q);
    assert_eq!(mr.y_um, m8.y_um);
    // a line short of the declared columns, and one short of the first line's
    let t = ang_text(&ph, 1, 6, true).replacen(" 11 12 13 0\n", " 11 12\n", 1);
    let e = ebsd::read(&write(d.path(), "short.ang", &t)).unwrap_err().to_string();
    assert!(e.contains("short.ang") && e.contains("line 31") && e.contains("12 columns") && e.contains("COLUMN_COUNT (line 28) declares 14") && e.contains("truncated"), "{e}");
    let mut l: Vec<String> = ang_text(&ph, 1, 2, false).lines().map(String::from).collect();
    l[28] = l[28].replace(" 3215 0.71", " 3215");
    let e = ebsd::read(&write(d.path(), "short10.ang", &l.join("\n"))).unwrap_err().to_string();
    assert!(e.contains("line 29") && e.contains("9 columns") && e.contains("first data line (line 28) has 10"), "{e}");
}

fn ctf_text(phase_line: &str, sep: &str) -> String {
    let mut t = String::from("Channel Text File\nPrj\tvariant\nAuthor\t\nJobMode\tGrid\n");
    writeln!(t, "XCells\t{N}\nYCells\t{N}\nXStep\t{STEP}\nYStep\t{STEP}\nAcqE1\t0\nAcqE2\t0\nAcqE3\t0").unwrap();
    t.push_str("Euler angles refer to Sample Coordinate system (CS0)!\tMag\t100\tCoverage\t100\tDevice\t0\tKV\t20\tTiltAngle\t70\tTiltAxis\t0\n");
    writeln!(t, "Phases\t1\n{phase_line}").unwrap();
    let cols = ["Phase", "X", "Y", "Bands", "Error", "Euler1", "Euler2", "Euler3", "MAD", "BC", "BS"];
    writeln!(t, "{}", cols.join(sep)).unwrap();
    for p in model() {
        let e = p.e.map(f64::to_degrees);
        let v = [format!("1"), format!("{:.4}", p.x), format!("{:.4}", p.y), "8".into(), "0".into(), format!("{:.10}", e[0]), format!("{:.10}", e[1]), format!("{:.10}", e[2]), "0.5".into(), "150".into(), "120".into()];
        writeln!(t, "{}", v.join(sep)).unwrap();
    }
    t
}

#[test]
fn ctf_laue_group_11_with_and_without_space_group_tabs_or_spaces() {
    let d = tempfile::tempdir().unwrap();
    let variants = [
        ("3.524;3.524;3.524\t90.000;90.000;90.000\tNickel\t11\t225\t\t\tCreated from Channel 5", "\t"),
        ("3.524;3.524;3.524\t90.000;90.000;90.000\tNickel\t11", "\t"),
        ("3.524;3.524;3.524 90.000;90.000;90.000 Nickel alloy 11 225", " "),
        ("3.524;3.524;3.524  90;90;90   Nickel 11", "  "),
        ("3.524;3.524;3.524\t90;90;90\tNickel\tm-3m\t225", "\t"),
    ];
    let mut maps = Vec::new();
    for (k, (line, sep)) in variants.iter().enumerate() {
        let m = ebsd::read(&write(d.path(), &format!("v{k}.ctf"), &ctf_text(line, sep))).unwrap();
        assert_eq!(m.phases[0].symmetry, Symmetry::Cubic, "{line}");
        assert!(m.phases[0].name.starts_with("Nickel"), "{line}");
        assert_eq!(m.phases[0].lattice.unwrap()[0], 3.524);
        maps.push(m);
    }
    assert_eq!(maps[2].phases[0].name, "Nickel alloy");
    for m in &maps[1..] {
        assert!(max_angle(&maps[0], m) < 1e-12);
    }
    // Oxford's Euler angles are in the map frame: no rotation
    let g = GRAINS[3];
    assert!(angle(maps[0].q.last().unwrap(), &from_bunge(g[0], g[1], g[2])) < 1e-9);
    assert_eq!(grains(&maps[0]), 4);
    // hexagonal Laue group 9 kept by name; a space group outside the Laue group refused
    let m = ebsd::read(&write(d.path(), "ti.ctf", &ctf_text("2.95;2.95;4.68\t90;90;120\tTi\t9\t194", "\t"))).unwrap();
    assert_eq!(m.phases[0].symmetry, Symmetry::Other("6/mmm".into()));
    let e = ebsd::read(&write(d.path(), "sg.ctf", &ctf_text("3.524;3.524;3.524\t90;90;90\tNickel\t11\t194", "\t"))).unwrap_err().to_string();
    assert!(e.contains("sg.ctf") && e.contains("line 14") && e.contains("space group 194") && e.contains("6/mmm"), "{e}");
    let e = ebsd::read(&write(d.path(), "lg.ctf", &ctf_text("3.524;3.524;3.524\t90;90;90\tNickel\t12\t225", "\t"))).unwrap_err().to_string();
    assert!(e.contains("line 14") && e.contains("field `LaueGroup`") && e.contains("`12`") && e.contains("11 m-3m"), "{e}");
    let e = ebsd::read(&write(d.path(), "nl.ctf", &ctf_text("3.524;3.524\t90;90;90\tNickel\t11", "\t"))).unwrap_err().to_string();
    assert!(e.contains("line 14") && e.contains("a;b;c"), "{e}");
}

/// Column text of the model map: `cols` builds each line from (point, phase).
fn column_text(header: Option<&str>, sep: &str, row: impl Fn(&Pt) -> Vec<String>) -> String {
    let mut t = String::new();
    if let Some(h) = header {
        writeln!(t, "{h}").unwrap();
    }
    for p in model() {
        writeln!(t, "{}", row(&p).join(sep)).unwrap();
    }
    t
}

fn opts(spec: &str, unit: AngleUnit) -> TextOptions {
    TextOptions { columns: Some(columns::parse_columns(spec).unwrap()), angles: Some(unit), ..TextOptions::default() }
}

#[test]
fn column_text_gives_the_orientations_of_the_equivalent_ang() {
    let d = tempfile::tempdir().unwrap();
    let ang = ebsd::read(&write(d.path(), "ref.ang", &ang_text(&[(1, "Ni", "43")], 1, 0, false))).unwrap();
    let rad = column_text(None, " ", |p| vec![format!("{:.6}", p.e[0]), format!("{:.6}", p.e[1]), format!("{:.6}", p.e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]);
    let f = write(d.path(), "rad.txt", &rad);
    let spec = "phi1,Phi,phi2,x,y,phase";
    // OIM's frame declared: the .ang's orientations exactly
    let mut o = opts(spec, AngleUnit::Rad);
    o.frame = Some(EulerFrame::Tsl);
    let tsl = ebsd::read_with(&f, &o).unwrap();
    assert!(max_angle(&ang, &tsl) < 1e-9);
    assert_eq!((tsl.step_x_um, tsl.step_y_um, tsl.rows()), (STEP, STEP, N));
    assert_eq!(tsl.x_um, ang.x_um);
    assert_eq!(tsl.y_um, ang.y_um);
    // the default map frame: the .ang's file-frame orientations (without the 90° turn)
    let map = ebsd::read_with(&f, &opts(spec, AngleUnit::Rad)).unwrap();
    let rot = ebsd::ang::tsl_frame_rotation();
    assert!(map.q.iter().zip(&ang.q).map(|(a, b)| angle(&a.mul(&rot), b)).fold(0.0, f64::max) < 1e-9);
    assert_eq!(grains(&map), 4);
    assert_eq!(map.phases[0].symmetry, Symmetry::Cubic);
    // degrees, tab separated, agree with radians
    let deg = column_text(None, "\t", |p| {
        let e = p.e.map(f64::to_degrees);
        vec![format!("{:.12}", e[0]), format!("{:.12}", e[1]), format!("{:.12}", e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]
    });
    let md = ebsd::read_with(&write(d.path(), "deg.txt", &deg), &opts(spec, AngleUnit::Deg)).unwrap();
    assert!(max_angle(&map, &md) < 1e-9);
    // MTEX's example style: a header `Euler1 Euler2 Euler3 X Y Phase` (radians), columns from it
    let mtex = column_text(Some("Euler1 Euler2 Euler3 X Y Phase"), " ", |p| vec![format!("{:.6}", p.e[0]), format!("{:.6}", p.e[1]), format!("{:.6}", p.e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]);
    let f = write(d.path(), "mtex.txt", &mtex);
    let o = TextOptions { angles: Some(AngleUnit::Rad), ..TextOptions::default() };
    assert!(max_angle(&map, &ebsd::read_with(&f, &o).unwrap()) < 1e-9);
    // the unit from the header names; CSV with quality columns kept
    let csv = column_text(Some("phi1_deg,Phi_deg,phi2_deg,x_um,y_um,MAD,junk"), ",", |p| {
        let e = p.e.map(f64::to_degrees);
        vec![format!("{:.12}", e[0]), format!("{:.12}", e[1]), format!("{:.12}", e[2]), format!("{}", p.x), format!("{}", p.y), "0.4".into(), "x".into()]
    });
    let mc = ebsd::read(&write(d.path(), "m.csv", &csv)).unwrap();
    assert!(max_angle(&map, &mc) < 1e-9);
    assert!((mc.fields["MAD"][5] - 0.4).abs() < 1e-6);
    // undeclared angles are refused, not guessed
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("mtex.txt") && e.contains("--angles rad|deg"), "{e}");
    // degrees declared as radians are caught
    let e = ebsd::read_with(&write(d.path(), "deg2.txt", &deg), &opts(spec, AngleUnit::Rad)).unwrap_err().to_string();
    assert!(e.contains("deg2.txt") && e.contains("line 1") && e.contains("look like degrees"), "{e}");
    // a decimal comma only when declared
    let comma = column_text(None, ";", |p| {
        [p.e[0], p.e[1], p.e[2], p.x, p.y].iter().map(|v| format!("{v:.6}").replace('.', ",")).chain(["1".to_owned()]).collect()
    });
    let f = write(d.path(), "comma.txt", &comma);
    let mut o = opts(spec, AngleUnit::Rad);
    o.decimal_comma = true;
    assert!(max_angle(&map, &ebsd::read_with(&f, &o).unwrap()) < 1e-9);
    let e = ebsd::read_with(&f, &opts(spec, AngleUnit::Rad)).unwrap_err().to_string();
    assert!(e.contains("comma.txt") && e.contains("line 1") && e.contains("11 columns") && e.contains("decimal comma"), "{e}");
}

#[test]
fn column_specs_and_grids_that_are_not_maps_are_refused_clearly() {
    let e = columns::parse_columns("phi1,Phi,phi3,x,y").unwrap_err();
    assert!(e.contains("`phi1,Phi,phi3,x,y`") && e.contains("unknown column `phi3`") && e.contains("phi1 (or Euler1)") && e.contains("phase") && e.contains("_ or skip"), "{e}");
    let e = columns::parse_columns("phi1,Phi,x,y").unwrap_err();
    assert!(e.contains("missing the required column(s) phi2"), "{e}");
    let e = columns::parse_columns("phi1,Phi,phi2,x,y,x").unwrap_err();
    assert!(e.contains("`x` is given twice"), "{e}");
    let spec = "phi1,Phi,phi2,x,y,phase,_,ci";
    assert_eq!(columns::parse_columns(spec).unwrap().len(), 8);
    let d = tempfile::tempdir().unwrap();
    let line = |p: &Pt, x: f64, y: f64| format!("{:.6} {:.6} {:.6} {x} {y} 7 99 0.9", p.e[0], p.e[1], p.e[2]);
    let pts = model();
    let text = |f: &dyn Fn(usize, &Pt) -> Option<String>| pts.iter().enumerate().filter_map(|(i, p)| f(i, p)).collect::<Vec<_>>().join("\n");
    let read = |name: &str, t: String| ebsd::read_with(&write(d.path(), name, &t), &opts(spec, AngleUnit::Rad));
    // any order (5 is prime to 64: a permutation); missing nodes become not-indexed points; CI < 0 is not indexed
    let mut shuffled = Vec::new();
    for k in 0..N * N {
        let p = &pts[(k * 5) % (N * N)];
        if k % 17 != 3 {
            shuffled.push(line(p, p.x, p.y).replace(" 0.9", if k == 10 { " -1" } else { " 0.9" }));
        }
    }
    let m = read("shuffled.txt", shuffled.join("\n")).unwrap();
    assert_eq!(m.len(), N * N);
    assert_eq!(m.phase.iter().filter(|&&p| p == 0).count(), 4 + 1);
    assert_eq!(m.phase.iter().filter(|&&p| p == 7).count(), N * N - 5);
    assert_eq!(m.phases.len(), 1);
    assert_eq!(m.phases[0].name, "phase 7");
    assert_eq!(grains(&m), 4);
    // a coordinate between the nodes
    let e = read("jitter.txt", text(&|i, p| Some(line(p, if i == 20 { p.x + 0.2 } else { p.x }, p.y)))).unwrap_err().to_string();
    assert!(e.contains("jitter.txt") && e.contains("line 21") && e.contains("off the grid"), "{e}");
    // two points on one node
    let e = read("dup.txt", text(&|i, p| Some(if i == 9 { line(p, 0.0, 0.0) } else { line(p, p.x, p.y) }))).unwrap_err().to_string();
    assert!(e.contains("line 10") && e.contains("line 1 again"), "{e}");
    // a hexagonal grid written as columns (alternate rows shifted by half a step)
    let e = read("hex.txt", text(&|_, p| Some(line(p, p.x + if (p.y / STEP) as usize % 2 == 1 { STEP / 2.0 } else { 0.0 }, p.y)))).unwrap_err().to_string();
    assert!(e.contains("hexagonal grid") && e.contains("HexGrid"), "{e}");
    // a scatter of points
    let e = read("sparse.txt", text(&|i, p| Some(line(p, p.x * (1 + i) as f64, p.y)))).unwrap_err().to_string();
    assert!(e.contains("sparse.txt") && (e.contains("not a square-grid map") || e.contains("off the grid")), "{e}");
    // too few columns on a line
    let e = read("cut.txt", text(&|i, p| Some(if i == 30 { format!("{:.6} {:.6}", p.e[0], p.e[1]) } else { line(p, p.x, p.y) }))).unwrap_err().to_string();
    assert!(e.contains("cut.txt") && e.contains("line 31") && e.contains("2 columns") && e.contains("declared columns name 8") && e.contains("truncated"), "{e}");
    // declared text options on a format that has its own units
    let ang = write(d.path(), "a.ang", &ang_text(&[(1, "Ni", "43")], 1, 0, false));
    let e = ebsd::read_with(&ang, &TextOptions { angles: Some(AngleUnit::Deg), ..TextOptions::default() }).unwrap_err().to_string();
    assert!(e.contains("a.ang") && e.contains("column-text options"), "{e}");
}

#[test]
fn bom_crlf_cr_truncation_and_binary_data_are_read_or_refused_by_line() {
    let d = tempfile::tempdir().unwrap();
    let ang = ang_text(&[(1, "Ni", "43")], 1, 2, true);
    let ctf = ctf_text("3.524;3.524;3.524\t90;90;90\tNickel\t11\t225", "\t");
    let txt = column_text(Some("phi1 Phi phi2 x y phase"), " ", |p| vec![format!("{:.6}", p.e[0]), format!("{:.6}", p.e[1]), format!("{:.6}", p.e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]);
    let rad = TextOptions { angles: Some(AngleUnit::Rad), ..TextOptions::default() };
    let none = TextOptions::default();
    for (name, text) in [("m.ang", &ang), ("m.ctf", &ctf), ("m.txt", &txt)] {
        let o = if name.ends_with("txt") { &rad } else { &none };
        let plain = ebsd::read_with(&write(d.path(), name, text), o).unwrap();
        let variants = [format!("\u{feff}{text}"), text.replace('\n', "\r\n"), format!("\u{feff}{}", text.replace('\n', "\r")), text.trim_end().to_owned()];
        for (k, v) in variants.iter().enumerate() {
            let f = write(d.path(), &format!("v{k}{name}"), v);
            let m = ebsd::read_with(&f, o).unwrap_or_else(|e| panic!("{name} variant {k}: {e}"));
            assert_eq!(plain.q, m.q, "{name} variant {k}");
            assert_eq!(m.phase, plain.phase);
        }
        // cut anywhere: never a panic; a refusal names the file and a line
        let bytes = text.as_bytes();
        for cut in [40, bytes.len() / 3, bytes.len() / 2 + 7, bytes.len() - 9] {
            let f = d.path().join(format!("cut{cut}{name}"));
            std::fs::write(&f, &bytes[..cut]).unwrap();
            match ebsd::read_with(&f, o) {
                Ok(m) => {
                    // only column text can lose whole points and still be a map
                    assert!(name.ends_with("txt"), "{name} cut at {cut} read");
                    assert!(m.phase.iter().filter(|&&p| p != 0).count() < N * N);
                }
                Err(e) => {
                    let e = e.to_string();
                    assert!(e.contains(&format!("cut{cut}{name}")) && e.contains("line "), "{name} cut at {cut}: {e}");
                }
            }
        }
        // binary data under the text extension
        let mut bin = text.as_bytes()[..200].to_vec();
        bin.extend_from_slice(&[0u8, 1, 2, 3, 0xff, 0xfe, 0, 0x80, 0x3f]);
        bin.extend_from_slice(&text.as_bytes()[200..400]);
        let f = write(d.path(), &format!("bin{name}"), "");
        std::fs::write(&f, &bin).unwrap();
        let e = ebsd::read_with(&f, o).unwrap_err().to_string();
        let line = 1 + text.as_bytes()[..200].iter().filter(|&&c| c == b'\n').count();
        assert!(e.contains(&format!("bin{name}")) && e.contains(&format!("line {line}")) && e.contains("binary data"), "{name}: {e}");
    }
    // a corrupt header asking for more points than the file holds: refused, not allocated
    let e = ebsd::read(&write(d.path(), "huge.ang", &ang.replace("# NROWS: 8", "# NROWS: 800000000000000"))).unwrap_err().to_string();
    assert!(e.contains("huge.ang") && e.contains("line 30") && e.contains("NROWS 800000000000000") && e.contains("truncated"), "{e}");
    let e = ebsd::read(&write(d.path(), "huge.ctf", &ctf.replace("XCells\t8", "XCells\t4000000000000"))).unwrap_err().to_string();
    assert!(e.contains("huge.ctf") && e.contains("line 15") && e.contains("XCells 4000000000000"), "{e}");
    // a real binary (.crc) given as .ang
    let crc = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/micro/defdap_ni_superalloy/testDataEBSD.crc");
    let f = d.path().join("renamed.ang");
    std::fs::copy(&crc, &f).unwrap();
    let e = ebsd::read(&f).unwrap_err().to_string();
    assert!(e.contains("renamed.ang") && e.contains("line 1") && e.contains("not a .ang text file"), "{e}");
    // HDF5 is named, not "unknown"
    let e = ebsd::read(&d.path().join("scan.h5oina")).unwrap_err().to_string();
    assert!(e.contains("scan.h5oina") && e.contains("HDF5"), "{e}");
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_matpipe"))
}

#[test]
fn cli_reads_column_text_with_declared_columns_and_degrees() {
    let d = tempfile::tempdir().unwrap();
    let deg = column_text(None, ",", |p| {
        let e = p.e.map(f64::to_degrees);
        vec![format!("{:.8}", e[0]), format!("{:.8}", e[1]), format!("{:.8}", e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]
    });
    let f = write(d.path(), "map.dat", &deg);
    let ang = write(d.path(), "map.ang", &ang_text(&[(1, "Ni", "43")], 1, 0, false));
    let run = |args: &[&str]| bin().args(args).output().unwrap();
    let o = run(&["micro", "ebsd", "--input", f.to_str().unwrap(), "--columns", "phi1,Phi,phi2,x,y,phase", "--angles", "deg", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = run(&["micro", "ebsd", "--input", ang.to_str().unwrap(), "--json"]);
    let w: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["grains"].as_u64(), Some(4));
    assert_eq!(v["points"].as_u64(), Some((N * N) as u64));
    assert_eq!(v["grains"], w["grains"]);
    assert!((v["mean_ecd_um"].as_f64().unwrap() - w["mean_ecd_um"].as_f64().unwrap()).abs() < 1e-9);
    // the Taylor factor over the grains: a map read from column text
    let o = run(&["micro", "taylor", "--orientations", f.to_str().unwrap(), "--columns", "phi1,Phi,phi2,x,y,phase", "--angles", "deg", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(t["orientations"].as_u64(), Some(4));
    // a bad spec: non-zero exit, the spec and the accepted names
    let o = run(&["micro", "ebsd", "--input", f.to_str().unwrap(), "--columns", "phi1,Phi,phi2,x,z", "--angles", "deg"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--columns") && e.contains("phi1,Phi,phi2,x,z") && e.contains("unknown column `z`") && e.contains("phi1 (or Euler1)"), "{e}");
    // no unit: refused
    let o = run(&["micro", "ebsd", "--input", f.to_str().unwrap(), "--columns", "phi1,Phi,phi2,x,y,phase"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--angles"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn stage_reads_column_text_from_scene_keys_and_refuses_bad_ones() {
    let d = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(d.path().join("pipeline")).unwrap();
    let rad = column_text(None, "\t", |p| vec![format!("{:.6}", p.e[0]), format!("{:.6}", p.e[1]), format!("{:.6}", p.e[2]), format!("{}", p.x), format!("{}", p.y), "1".into()]);
    let f = write(d.path(), "map.tsv", &rad);
    let reg = registry();
    let names: Vec<&str> = reg.iter().map(|s| s.name()).collect();
    let scene = |extra: &str| {
        let t = format!("[scene]\nname = \"m\"\nstages = [\"micro\"]\n[micro]\nmap = \"{}\"\ntess_grains = 0\nmin_grain_px = 5\n{extra}", f.display());
        std::fs::write(d.path().join("pipeline/m.toml"), t).unwrap();
        Scene::load(&d.path().join("pipeline/m.toml"), d.path(), &names).unwrap()
    };
    let mut e = Engine::new(scene("columns = \"phi1,Phi,phi2,x,y,phase\"\nangles = \"rad\"\n"), &reg).unwrap();
    e.quiet = true;
    let s = e.run(&RunOptions::default()).unwrap();
    assert!(!s.failed(), "{:?}", s);
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(e.stage_dir("micro").join("results.json")).unwrap()).unwrap();
    let m = r["taylor_factor"].as_f64().unwrap();
    assert!(m > 2.0 && m < 3.7, "{m}");
    for (extra, key) in [("columns = \"phi1,Phi,phi2,x,y,phase\"\nangles = \"grad\"\n", "micro.angles"), ("columns = \"phi1,Phi,x,y\"\nangles = \"rad\"\n", "micro.columns")] {
        let e = Engine::new(scene(extra), &reg).unwrap();
        let err = e.configure_all().unwrap_err().to_string();
        assert!(err.contains(key), "{err}");
    }
}
