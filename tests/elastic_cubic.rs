//! Derived properties of cubic crystals: the seed's Table 7, polycrystal bounds,
//! Born stability and the Mandel-notation stiffness.

use std::path::Path;

use matpipe::elastic::cubic::Cubic;
use matpipe::elastic::io::read_constants;
use rand::{Rng, SeedableRng};

const TABLE7: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/elastic/table7_dft.csv");

#[test]
fn table7_bulk_and_zener_moduli_follow_from_c11_and_c12() {
    let rows = read_constants(Path::new(TABLE7)).unwrap();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let b = r.b_pa.unwrap();
        let cp = r.cprime_pa.unwrap();
        // Table 7 prints one decimal: agreement to its rounding (0.05 GPa + 0.05 GPa).
        assert!((r.c.bulk() - b).abs() < 0.1e9, "{}: B {} vs {}", r.material, r.c.bulk(), b);
        assert!((r.c.cprime() - cp).abs() < 0.1e9, "{}: C' {} vs {}", r.material, r.c.cprime(), cp);
    }
    // Zener ratios quoted in §2.2.3.2: 2.31 (Ni), 2.20 (Ni-20Cr; 2.195 from the rounded table).
    assert!((rows[0].c.zener() - 2.31).abs() < 0.005, "{}", rows[0].c.zener());
    assert!((rows[1].c.zener() - 2.20).abs() < 0.006, "{}", rows[1].c.zener());
}

#[test]
fn voigt_bounds_hill_bounds_reuss_for_random_stable_crystals() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for _ in 0..500 {
        let c12 = rng.gen_range(-50.0..200.0);
        let c11 = c12 + rng.gen_range(1.0..200.0);
        let c44 = rng.gen_range(1.0..200.0);
        let c = Cubic::from_gpa(c11, c12, c44).unwrap();
        if !c.born_stable() {
            continue;
        }
        let (ev, gv, _) = c.voigt();
        let (eh, gh, _) = c.hill();
        let (er, gr, _) = c.reuss();
        assert!(gv >= gh - 1e-3 && gh >= gr - 1e-3, "{c:?}");
        assert!(ev >= eh - 1e-3 && eh >= er - 1e-3, "{c:?}");
        // Directional extremes bracket the Reuss and Voigt moduli.
        let x = c.young_min_max().unwrap();
        assert!(x.e_min <= er * (1.0 + 1e-9) && x.e_max >= ev * (1.0 - 1e-9), "{c:?}");
    }
}

#[test]
fn born_criteria_reject_unstable_tensors_and_agree_with_mandel_eigenvalues() {
    let cases = [
        (Cubic::from_gpa(150.0, 200.0, 100.0).unwrap(), 0), // C11 < C12: tetragonal shear unstable
        (Cubic::from_gpa(100.0, -60.0, 50.0).unwrap(), 1),  // C11 + 2C12 < 0
        (Cubic::from_gpa(250.0, 150.0, -5.0).unwrap(), 2),  // C44 < 0
    ];
    for (c, bad) in cases {
        assert!(!c.born_stable(), "{c:?}");
        let crit = c.born_criteria();
        assert!(!crit[bad].ok && crit.iter().filter(|k| !k.ok).count() == 1, "{crit:?}");
        assert!(c.eigenvalues_mandel()[0] < 0.0);
    }
    let ni = Cubic::from_gpa(274.3, 163.0, 128.8).unwrap();
    assert!(ni.born_stable() && ni.eigenvalues_mandel()[0] > 0.0);
    // Mandel matrix is symmetric with 2C44 on the shear diagonal.
    let m = ni.mandel();
    assert_eq!(m[3][3], 2.0 * ni.c44);
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(m[i][j], m[j][i]);
        }
    }
}

#[test]
fn poisson_100_and_directional_young_of_nickel() {
    let ni = Cubic::from_gpa(274.3, 163.0, 128.8).unwrap();
    assert!((ni.poisson_100() - 163.0 / 437.3).abs() < 1e-12);
    let x = ni.young_min_max().unwrap();
    // Ni is stiffest along ⟨111⟩ (Zener ratio > 1).
    assert_eq!(x.dir_min, [1.0, 0.0, 0.0]);
    let e110 = ni.young_direction([1.0, 1.0, 0.0]).unwrap();
    assert!(x.e_min < e110 && e110 < x.e_max);
    // E⟨111⟩ = 3 / (S11 + 2S12 + S44)
    let (s11, s12, s44) = ni.compliance();
    assert!((x.e_max - 3.0 / (s11 + 2.0 * s12 + s44)).abs() < 1e-6 * x.e_max);
}
