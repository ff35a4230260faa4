//! The volumetric many-body term in the DEM: conservation, determinism, Poisson's ratio
//! against the mean field, C12 > C44 and the calibration to Nimonic 75's cubic tensor,
//! and the refusal of locally unstable constants.

use matpipe::calibrate::cubic::analytic::{deviatoric_for_poisson, isotropic_with_term, volumetric_cubic, SphereQuadrature};
use matpipe::calibrate::cubic::dem_run::{generate, measure, six_paths, BondModel, RunConfig};
use matpipe::calibrate::cubic::tensor::Path;
use matpipe::calibrate::cubic::term::{self, choose, isotropic_of, TermOptions};
use matpipe::dem::anisotropy::{Cubic, Family, StiffnessModel};
use matpipe::dem::bench::lattice;
use matpipe::dem::{Simulation, Volumetric};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

/// Nimonic 75 at 873 K as the elastic stage gives it (ratios 0.652, 0.462; GPa).
const NIMONIC_873: [f64; 3] = [205.6, 134.0, 95.0];

/// A lattice with random element velocities, no damping, and the term.
fn shaken(n: usize, a: f64, b: f64, seed: u64) -> Simulation {
    let (mut sim, _) = lattice(n, seed).unwrap();
    sim.params.local_damping = 0.0;
    // free: no grips, no applied strain rate
    sim.set_loading(nalgebra::Matrix3::zeros(), Vector3::zeros(), vec![]).unwrap();
    let t = Volumetric::for_bonds(&sim.bonds, a, b).unwrap();
    t.check(&sim.elements, &sim.bonds).unwrap();
    sim.many_body.push(Box::new(t));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let v = 1e-3;
    for x in &mut sim.elements.v {
        *x = Vector3::new(rng.gen_range(-v..v), rng.gen_range(-v..v), rng.gen_range(-v..v));
    }
    sim
}

fn total_energy(sim: &Simulation) -> f64 {
    sim.kinetic_energy() + sim.potential_energy()
}

/// Undamped, the energy of a shaken network with the term is conserved over 10⁵ steps:
/// centred differences keep it in a bounded band (O(Δt²), as without the term) with no
/// drift, at the softening and at the stiffening end of the constants, each at the
/// guard's own time step.
#[test]
fn undamped_energy_is_conserved_over_1e5_steps() {
    for (a, b) in [(-0.6, 0.5), (10.0, 5.0)] {
        let mut sim = shaken(256, a, b, 3);
        sim.run(1000).unwrap();
        let mut e = vec![];
        for _ in 0..100 {
            sim.run(1000).unwrap();
            e.push(total_energy(&sim));
        }
        let mean = e.iter().sum::<f64>() / e.len() as f64;
        let (lo, hi) = e.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        let first = e[..25].iter().sum::<f64>() / 25.0;
        let last = e[75..].iter().sum::<f64>() / 25.0;
        assert!((hi - lo) / mean < 0.03, "a = {a}, b = {b}: energy band {:.3e} of the mean over 10⁵ steps", (hi - lo) / mean);
        assert!((last - first).abs() / mean < 0.005, "a = {a}, b = {b}: drift {:.3e}", (last - first) / mean);
    }
}

/// One and two threads give the same bits with the term (enough elements for the
/// parallel chunks).
#[test]
fn one_and_two_threads_give_identical_bits_with_the_term() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let mut sim = shaken(6000, -0.5, 0.7, 5);
            sim.run(60).unwrap();
            (sim.elements.x.clone(), sim.elements.v.clone())
        })
    };
    assert_eq!(run(1), run(2));
}

/// An isotropic normal/shear network: Poisson's ratio follows the mean field's
/// dependence on the deviatoric constant within 0.04 (the packing's non-affine
/// relaxation takes part of the term's effect), and ν ≥ 0.29 is reached.
#[test]
fn isotropic_poisson_ratio_against_the_mean_field() {
    let mut asm = generate(1000, 2).unwrap();
    let cfg = RunConfig { steps: 1000, use_spheres: false, ..RunConfig::default() };
    let ks = 0.2;
    let mut nus = vec![];
    for a in [0.0, -0.4, -0.75] {
        let m = StiffnessModel::new(Family::ZGt1, 1.0, 1.0, ks, 1e14).unwrap();
        let r = measure(&mut asm, &BondModel::Spheroid(m), &[Path::Combined], &RunConfig { volumetric: [a, 0.0], ..cfg.clone() }).unwrap();
        let (_, nu) = isotropic_of(&r.cubic);
        let (_, nu_mf) = isotropic_with_term(1.0, ks, a, 0.0);
        assert!((nu - nu_mf).abs() < 0.04, "a = {a}: DEM ν = {nu:.4}, mean field {nu_mf:.4}");
        nus.push(nu);
    }
    assert!(nus[0] < 0.25 && nus[1] > nus[0] + 0.02 && nus[2] > nus[1] + 0.02, "ν rises as a falls: {nus:?}");
    assert!(nus[2] >= 0.29, "ν = {:.4} at a = −0.75", nus[2]);
    // the mean-field inverse is the exact inverse of the mean field
    let a = deviatoric_for_poisson(1.0, ks, 0.3).unwrap();
    assert!((isotropic_with_term(1.0, ks, a, 0.0).1 - 0.3).abs() < 1e-12);
}

/// The term's mean-field constants equal the orientation average of its tensor
/// (independent quadrature of ⟨a(nn − δ/3)⊗(nn − δ/3)⟩ + b/9 δ⊗δ).
#[test]
fn the_terms_mean_field_constants_are_its_orientation_average() {
    let q = SphereQuadrature::new(32);
    let (a, b) = (-0.7, 1.3);
    let (mut c11, mut c12, mut c44) = (0.0, 0.0, 0.0);
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let d = |i: usize, j: usize| n[i] * n[j] - if i == j { 1.0 / 3.0 } else { 0.0 };
        c11 += w * (a * d(0, 0) * d(0, 0) + b / 9.0);
        c12 += w * (a * d(0, 0) * d(1, 1) + b / 9.0);
        c44 += w * a * d(1, 2) * d(1, 2);
    }
    let c = volumetric_cubic(a, b);
    for (x, y) in [(c11, c.c11), (c12, c.c12), (c44, c.c44)] {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

/// The imposed bonds with the term chosen for Nimonic 75 give C12 > C44 in the DEM:
/// mean − 3 block standard errors above zero (six paths), which no bond model alone can
/// (Appendix D).
#[test]
fn a_dem_assembly_with_c12_above_c44() {
    let t = Cubic { c11: NIMONIC_873[0], c12: NIMONIC_873[1], c44: NIMONIC_873[2] };
    let ch = choose([t.c12 / t.c11, t.c44 / t.c11], &SphereQuadrature::new(32)).unwrap();
    let mut asm = generate(800, 4).unwrap();
    let cfg = RunConfig { steps: 1000, use_spheres: false, volumetric: ch.term, ..RunConfig::default() };
    let r = measure(&mut asm, &BondModel::Imposed(ch.cstar_scaled(2e11), nalgebra::Matrix3::identity()), &six_paths(), &cfg).unwrap();
    let d = r.cubic.c12 - r.cubic.c44;
    let se = (r.standard_error.c12.powi(2) + r.standard_error.c44.powi(2)).sqrt();
    assert!(d - 3.0 * se > 0.0, "C12 − C44 = {:.3e} ± {:.3e} Pa", d, se);
    // without the term the same bonds keep C12 < C44
    let r0 = measure(&mut asm, &BondModel::Imposed(ch.cstar_scaled(2e11), nalgebra::Matrix3::identity()), &six_paths(), &RunConfig { volumetric: [0.0; 2], ..cfg }).unwrap();
    assert!(r0.cubic.c12 < r0.cubic.c44, "{:?}", r0.cubic);
}

/// The calibration reaches Nimonic 75 at 873 K: within 0.02 of (C12/C11, C44/C11) and
/// C11 within 2 % in the confirming six-path run, in at most five DEM runs.
#[test]
fn nimonic75_cubic_tensor_is_reached() {
    let t = Cubic { c11: NIMONIC_873[0] * 1e9, c12: NIMONIC_873[1] * 1e9, c44: NIMONIC_873[2] * 1e9 };
    let mut asm = generate(1000, 1).unwrap();
    let cfg = RunConfig { steps: 1000, use_spheres: false, ..RunConfig::default() };
    let r = term::calibrate(&mut asm, &cfg, &t, &TermOptions { tol: 0.01, max_runs: 4, ..TermOptions::default() }, &mut |_| {}).unwrap();
    assert!(r.distance < 0.02, "distance {:.4}", r.distance);
    assert!(r.c11_error.abs() < 0.02, "C11 error {:.4}", r.c11_error);
    assert!(r.steps.len() <= 5, "{} runs", r.steps.len());
    let c12_c44 = r.reached_pa[1] - r.reached_pa[2];
    assert!(c12_c44 > 0.0, "C12 − C44 = {c12_c44:.3e}");
}

/// Constants that make elements locally unstable are refused before a step is taken,
/// with the reason; the largest constants accepted are bounded.
#[test]
fn locally_unstable_constants_are_refused() {
    let (sim, _) = lattice(400, 2).unwrap();
    let err = Volumetric::for_bonds(&sim.bonds, -1.8, 0.0).unwrap().check(&sim.elements, &sim.bonds).unwrap_err().to_string();
    assert!(err.contains("locally unstable") && err.contains("element"), "{err}");
    assert!(Volumetric::for_bonds(&sim.bonds, 60.0, 0.0).is_err(), "|a| above the limit");
    // the isotropic calibration refuses a ν that needs a destabilising term
    let mut asm = generate(300, 1).unwrap();
    let cfg = RunConfig { steps: 500, use_spheres: false, ..RunConfig::default() };
    let e = term::isotropic(&mut asm, &cfg, 0.2, 0.49, 198e9, 0.005, 0.02, 2, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("own stiffness"), "{e}");
}

