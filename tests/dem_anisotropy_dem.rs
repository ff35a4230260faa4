//! DEM runs of the cubic bond-stiffness model on small assemblies (a few hundred to a
//! thousand elements): cubic symmetry of the six-path tensor within its uncertainty,
//! rotational invariance (seed Eq. 51–54), reproducibility over assembly seeds
//! (Table 9), the Table 10 contour, isotropy, the imposed 3×3 bonds, and the extremes.

use matpipe::dem::anisotropy::dem_run::{generate, measure, six_paths, BondModel, RunConfig};
use matpipe::dem::anisotropy::invariance::compare;
use matpipe::dem::anisotropy::stiffness::seed_rotation_eq51;
use matpipe::dem::anisotropy::tensor::Path;
use matpipe::dem::anisotropy::{Cubic, Family, StiffnessModel};

fn cfg(seed: u64) -> RunConfig {
    RunConfig { steps: 600, spheres: 60, seed, ..RunConfig::default() }
}

/// Whole-assembly measurement (less noisy than spheres on a few hundred elements).
fn whole(seed: u64) -> RunConfig {
    RunConfig { use_spheres: false, ..cfg(seed) }
}

fn mrv_model() -> StiffnessModel {
    // seed §2.2.5.3.7: a_n = 4.31, a_s = 10, k_s/k_n = 0.355 (Z > 1 model)
    StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, 1e14).unwrap()
}

#[test]
fn six_path_tensor_is_cubic_and_rotation_invariant() {
    let mut asm = generate(700, 11).unwrap();
    let m = mrv_model();
    let r0 = measure(&mut asm, &BondModel::Spheroid(m.clone()), &six_paths(), &cfg(1)).unwrap();
    let c11 = r0.cubic.c11;
    let u = r0.uncertainty;
    // cubic symmetry: equivalent constants agree and vanishing terms are small
    assert!(u.c11 < 0.06 * c11 && u.c12 < 0.06 * c11 && u.c44 < 0.06 * c11, "{u:?} of C11 = {c11:.3e}");
    assert!(u.zero_terms < 0.03 * c11, "mean vanishing term {:.3e} of C11 {c11:.3e}", u.zero_terms);
    assert!(r0.residual_rel < 0.1, "residual {}", r0.residual_rel);
    // the Z > 1 family gives Z > 1 (seed Eq. 50: Z = 1.26)
    assert!(r0.cubic.zener() > 1.1, "Z = {}", r0.cubic.zener());
    // Eq. 51: stiffness functions rotated by R⁻¹ on the same assembly
    let q = seed_rotation_eq51().transpose();
    let r1 = measure(&mut asm, &BondModel::Spheroid(m.with_orientation(q).unwrap()), &six_paths(), &cfg(1)).unwrap();
    let inv = compare(&r0.c, &r1.c, &q);
    let s = inv.summary;
    // Eq. 52 vs 53: the rotated tensor is far from cubic in the assembly axes, yet the
    // measured and predicted tensors agree to the size of the uncertainty
    assert!(matpipe::dem::anisotropy::Uncertainty::of(&inv.measured).zero_terms_max > 2.0 * u.zero_terms);
    assert!(s.max_abs_diff < 3.0 * (u.max() + r1.uncertainty.max()), "max diff {:.3e}", s.max_abs_diff);
    assert!(s.within(2.0, 0.0), "Eq. 54 deltas {:?} vs uncertainties {:?} / {:?}", s.delta(), s.unrotated_uncertainty, s.back_uncertainty);
}

#[test]
fn table9_constants_reproducible_over_assembly_seeds() {
    // Table 9: three assemblies give C12/C11 and C44/C11 within ±0.01 at 30,700 elements.
    // At 700 elements the assembly-to-assembly scatter is several times larger
    // (C12/C11 0.21–0.28, C44/C11 0.46–0.49 measured); we bound it at 0.08 and 0.05.
    let m = mrv_model();
    let mut r = Vec::new();
    for seed in [23, 31, 51] {
        let mut asm = generate(700, seed).unwrap();
        let x = measure(&mut asm, &BondModel::Spheroid(m.clone()), &[Path::Combined], &whole(seed)).unwrap();
        r.push([x.cubic.c12 / x.cubic.c11, x.cubic.c44 / x.cubic.c11]);
    }
    for (k, bound) in [(0, 0.08), (1, 0.05)] {
        let lo = r.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
        let hi = r.iter().map(|v| v[k]).fold(0.0, f64::max);
        assert!(hi - lo < bound, "ratio {k} spread {lo}–{hi}: {r:?}");
    }
}

#[test]
fn table10_set_i_lands_on_the_seed_contour() {
    // Table 10 set i (Z<1: a_n = 1.30, a_s = 0.03, a_k = 0.33): the seed's DEM gives
    // C12/C11 = 0.20, C44/C11 = 0.35; its mean-field model 0.172, 0.367. Our DEM must
    // be nearer the seed's DEM than the mean field is, and the mean field (affine bond
    // list) must differ from the DEM in the seed's direction (C12 lower, C44 higher).
    let m = StiffnessModel::new(Family::ZLt1, 1.30, 0.03, 0.33, 1e14).unwrap();
    // (1,000 elements: 0.194, 0.359 measured; small assemblies scatter by ±0.05)
    let mut asm = generate(1000, 1).unwrap();
    let r = measure(&mut asm, &BondModel::Spheroid(m), &[Path::Combined], &RunConfig { spheres: 80, ..cfg(1) }).unwrap();
    let (c12, c44) = (r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11);
    assert!((c12 - 0.20).abs() < 0.05 && (c44 - 0.35).abs() < 0.04, "DEM {c12:.3} {c44:.3}");
    let aff = Cubic::symmetrise(&r.affine);
    assert!(aff.c12 / aff.c11 < c12 && aff.c44 / aff.c11 > c44 - 0.01, "affine {:?}", aff);
    // the measurement-sphere strain noise is a few per cent (Table 10: 5–6 %; larger here for small spheres)
    assert!(r.strain_noise[0] > 0.0 && r.strain_noise[0] < 0.5, "{:?}", r.strain_noise);
}

#[test]
fn isotropic_bond_stiffness_gives_an_isotropic_assembly() {
    let m = StiffnessModel::new(Family::ZGt1, 1.0, 1.0, 0.3, 1e14).unwrap();
    let mut asm = generate(700, 41).unwrap();
    let r = measure(&mut asm, &BondModel::Spheroid(m), &[Path::Combined], &whole(4)).unwrap();
    assert!((r.cubic.zener() - 1.0).abs() < 0.15, "Z = {}", r.cubic.zener());
}

#[test]
fn imposed_three_by_three_bonds_run_and_give_z_above_one_for_nickel() {
    let mut asm = generate(700, 51).unwrap();
    let c = Cubic { c11: 246.5e9, c12: 147.3e9, c44: 124.7e9 }.scaled(2e-1);
    let r = measure(&mut asm, &BondModel::Imposed(c, nalgebra::Matrix3::identity()), &[Path::Combined], &whole(5)).unwrap();
    assert!(r.cubic.zener() > 1.2, "Z = {}", r.cubic.zener());
    let iso = Cubic { c11: 3.0e10, c12: 1.0e10, c44: 1.0e10 };
    let r = measure(&mut asm, &BondModel::Imposed(iso, nalgebra::Matrix3::identity()), &[Path::Combined], &whole(5)).unwrap();
    assert!((r.cubic.zener() - 1.0).abs() < 0.15, "Z = {}", r.cubic.zener());
}

#[test]
fn extreme_parameters_run_with_a_safe_step_or_are_refused() {
    let mut asm = generate(500, 61).unwrap();
    // a = 100 needles and k_s/k_n = 1e-4: either a stable run with finite constants or a
    // refusal that says why; never NaN
    for (an, as_, ak) in [(100.0, 1.0, 1e-4), (0.01, 100.0, 1.0), (1.0, 1.0, 1e-4)] {
        let m = StiffnessModel::new(Family::ZGt1, an, as_, ak, 1e15).unwrap();
        match measure(&mut asm, &BondModel::Spheroid(m), &[Path::Combined], &RunConfig { max_steps: 8000, ..cfg(6) }) {
            Ok(r) => {
                assert!(r.cubic.c11.is_finite() && r.cubic.c11 > 0.0 && r.cubic.c44 > 0.0, "{:?}", r.cubic);
                if an == 100.0 {
                    assert!(!r.flags.is_empty(), "needle-like distribution not flagged");
                }
            }
            Err(e) => {
                let s = e.to_string();
                assert!(s.contains("too extreme") || s.contains("not positive definite"), "{s}");
            }
        }
    }
    // an impossible step budget is refused with the reason
    let m = StiffnessModel::new(Family::ZGt1, 100.0, 1.0, 0.3, 1e14).unwrap();
    let e = measure(&mut asm, &BondModel::Spheroid(m), &[Path::Combined], &RunConfig { max_steps: 700, ..cfg(6) }).unwrap_err();
    assert!(e.to_string().contains("contrast"), "{e}");
}

#[test]
fn packings_that_trip_the_runaway_guard_are_repacked_gently() {
    // These seeds left deep overlaps after random placement; their first packing
    // steps moved an element by more than half a radius and the guard stopped them.
    for (n, seed) in [(700, 22), (600, 51)] {
        let a = generate(n, seed).unwrap();
        let again = generate(n, seed).unwrap();
        assert_eq!(a.sim.elements.x, again.sim.elements.x, "deterministic");
        let r = &a.report;
        assert!((r.void_fraction - 0.40).abs() < 0.02, "void fraction {}", r.void_fraction);
        assert!(r.coordination > 5.5 && r.coordination < 8.5, "coordination {}", r.coordination);
    }
}
