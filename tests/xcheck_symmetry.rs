//! Space groups from moyo against Python spglib (when installed) for the ideal, strained
//! and SQS cells; the number of independent elastic constants they imply.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use matpipe::xcheck::cells::{atomic_fraction_cr, sqs, Cell};
use matpipe::xcheck::elastic_md::deformation;
use matpipe::xcheck::fits::es::StrainMode;
use matpipe::xcheck::symmetry::{space_group, SYMPREC_A};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn cells() -> Vec<(&'static str, Cell)> {
    let c = Cell::fcc(1, 3.52).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let s = sqs(3, 3.52, atomic_fraction_cr(0.2), 4, 30, &mut rng).unwrap();
    vec![
        ("ideal", c.clone()),
        ("tetragonal", c.deformed(&deformation(StrainMode::Tetragonal, 0.01, 0))),
        ("orthorhombic", c.deformed(&deformation(StrainMode::Orthorhombic, 0.01, 0))),
        ("orthorhombic axis 1", c.deformed(&deformation(StrainMode::Orthorhombic, 0.01, 1))),
        ("sqs", s.cell),
    ]
}

#[test]
fn ideal_fcc_is_fm3m_and_sqs_is_lower() {
    let cs = cells();
    let ideal = space_group(&cs[0].1, SYMPREC_A).unwrap();
    assert_eq!((ideal.number, ideal.n_elastic), (225, 3));
    assert!(!ideal.needs_100_average());
    let big = space_group(&Cell::fcc(3, 3.52).unwrap(), SYMPREC_A).unwrap();
    assert_eq!(big.number, 225);
    let sq = space_group(&cs[4].1, SYMPREC_A).unwrap();
    assert!(sq.number < 195, "SQS gave {} {}", sq.number, sq.symbol);
    assert!(sq.n_elastic > 3 && sq.needs_100_average());
    for (name, c) in &cs[1..4] {
        let s = space_group(c, SYMPREC_A).unwrap();
        assert_eq!(s.n_elastic, 9, "{name}: {} is orthorhombic", s.symbol);
    }
}

#[test]
fn moyo_agrees_with_spglib() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let py = root.join(".venv/bin/python");
    let ok = Command::new(&py).args(["-c", "import spglib"]).status().map(|s| s.success()).unwrap_or(false);
    if !ok {
        eprintln!("SKIPPED: spglib not found in .venv; run scripts/setup.sh to enable");
        return;
    }
    let cs = cells();
    let input: Vec<serde_json::Value> = cs
        .iter()
        .map(|(_, c)| {
            let h = c.h;
            serde_json::json!({
                "lattice": [[h[(0,0)], h[(1,0)], h[(2,0)]], [h[(0,1)], h[(1,1)], h[(2,1)]], [h[(0,2)], h[(1,2)], h[(2,2)]]],
                "positions": c.frac.iter().map(|f| [f.x, f.y, f.z]).collect::<Vec<_>>(),
                "numbers": c.species.iter().map(|e| e.z()).collect::<Vec<_>>(),
                "symprec": SYMPREC_A,
            })
        })
        .collect();
    let mut child = Command::new(&py)
        .arg(root.join("scripts/xcheck/spglib_group.py"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(serde_json::to_string(&input).unwrap().as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let nums: Vec<i32> = serde_json::from_slice(&out.stdout).unwrap();
    for ((name, c), n) in cs.iter().zip(nums) {
        assert_eq!(space_group(c, SYMPREC_A).unwrap().number, n, "{name}");
    }
}
