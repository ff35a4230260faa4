//! Taylor factor known answers (full constraints, FCC {111}<110>, uniaxial tension).

use matpipe::micro::orientation::{from_bunge, CUBIC};
use matpipe::micro::quat::Quat;
use matpipe::micro::taylor::{mean_taylor_factor, taylor_factor};
use rand::SeedableRng;

#[test]
fn random_texture_gives_3_06() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let qs: Vec<Quat> = (0..3000).map(|_| Quat::random(&mut rng)).collect();
    let m = mean_taylor_factor(&qs, None, [0.0, 0.0, 1.0]).unwrap();
    assert!((m - 3.06).abs() < 0.03, "M = {m}");
}

#[test]
fn single_crystals_along_100_110_111_in_the_sample_frame() {
    // cube orientation: crystal axes = sample axes
    let cube = Quat::IDENTITY;
    assert!((taylor_factor(&cube, [1.0, 0.0, 0.0]).unwrap() - 6f64.sqrt()).abs() < 1e-9);
    assert!((taylor_factor(&cube, [1.0, 1.0, 0.0]).unwrap() - 1.5 * 6f64.sqrt()).abs() < 1e-9);
    assert!((taylor_factor(&cube, [1.0, 1.0, 1.0]).unwrap() - 1.5 * 6f64.sqrt()).abs() < 1e-9);
    // the same for any symmetry-equivalent description and a rotated crystal
    let g = from_bunge(0.3, 0.8, 1.2);
    let a = g.conj().rotate([0.0, 0.0, 1.0]); // sample direction parallel to crystal [001]
    for s in &CUBIC {
        let m = taylor_factor(&s.mul(&g), a).unwrap();
        assert!((m - 6f64.sqrt()).abs() < 1e-9, "{m}");
    }
}

#[test]
fn taylor_factor_is_bounded_and_weighting_works() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let qs: Vec<Quat> = (0..200).map(|_| Quat::random(&mut rng)).collect();
    for q in &qs {
        let m = taylor_factor(q, [0.3, -0.2, 0.9]).unwrap();
        assert!(m > 2.2 && m <= 1.5 * 6f64.sqrt() + 1e-9, "{m}");
    }
    let two = [Quat::IDENTITY, from_bunge(0.0, (1.0f64 / 3f64.sqrt()).acos(), 0.0)];
    let m = mean_taylor_factor(&two, Some(&[1.0, 0.0]), [0.0, 0.0, 1.0]).unwrap();
    assert!((m - 6f64.sqrt()).abs() < 1e-9);
    assert!(mean_taylor_factor(&[], None, [0.0, 0.0, 1.0]).is_err());
    assert!(taylor_factor(&Quat::IDENTITY, [0.0, 0.0, 0.0]).is_err());
}
