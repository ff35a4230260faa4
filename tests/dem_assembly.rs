//! Assembly-level physics: generation, determinism, tension–compression symmetry,
//! Young's modulus linear in bond stiffness at a fixed strain rate, Poisson ratio,
//! measurement spheres.

use matpipe::dem::assembly::{Assembly, AssemblyParams};
use matpipe::dem::measure::{tensor_stats, MeasurementSpheres};
use matpipe::dem::{bench, isotropic, loading};
use std::sync::OnceLock;

fn small() -> &'static Assembly {
    static A: OnceLock<Assembly> = OnceLock::new();
    A.get_or_init(|| {
        let p = AssemblyParams { elements: 800, growth_steps: 2000, max_relax_steps: 2000, ..AssemblyParams::default() };
        Assembly::generate(&p, 11, |_| {}).unwrap()
    })
}

#[test]
fn generation_is_deterministic_and_meets_its_targets() {
    let a = small();
    let r = &a.report;
    assert!((r.void_fraction - 0.40).abs() < 0.01, "void fraction {}", r.void_fraction);
    assert!(r.coordination > 5.0 && r.coordination < 10.0, "coordination {}", r.coordination);
    // Coordination grows with the gap cutoff (Figure 48b).
    assert!(r.coordination_curve.windows(2).all(|w| w[1].1 >= w[0].1));
    // Same seed, other thread count: the same assembly, bit for bit.
    let p = AssemblyParams { elements: 800, growth_steps: 2000, max_relax_steps: 2000, ..AssemblyParams::default() };
    let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| Assembly::generate(&p, 11, |_| {}).unwrap());
    assert_eq!(a.sim.elements.x, b.sim.elements.x);
    assert_eq!(a.sim.bonds.i, b.sim.bonds.i);
    assert_eq!(a.sim.bonds.j, b.sim.bonds.j);
    assert_eq!(a.faces, b.faces);
}

#[test]
fn steps_are_bitwise_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let (mut sim, _) = bench::lattice(6000, 3).unwrap();
            sim.run(40).unwrap();
            (sim.elements.x.clone(), sim.elements.w.clone(), sim.bonds.state.clone(), sim.stress())
        })
    };
    let (x1, w1, s1, t1) = run(1);
    let (x2, w2, s2, t2) = run(2);
    assert!(x1 == x2 && w1 == w2 && s1 == s2, "trajectories differ");
    assert_eq!(t1, t2);
    assert!(s1.iter().any(|s| s.force.norm() > 0.0), "the bonds carry load");
}

#[test]
fn tension_and_compression_are_symmetric_with_zero_element_stiffness() {
    let a = small();
    let t = isotropic::uniaxial(a, 2, 1e-4, 1500, 1000).unwrap();
    let c = isotropic::uniaxial(a, 2, -1e-4, 1500, 1000).unwrap();
    assert!(t.stress_pa > 0.0 && c.stress_pa < 0.0);
    let asym = (t.e_pa - c.e_pa).abs() / t.e_pa;
    assert!(asym < 1e-3, "E tension {} vs compression {} ({asym:e})", t.e_pa, c.e_pa);
    assert!(t.inertial_number < 1e-3, "quasi-static: I = {}", t.inertial_number);
}

/// E(3k)/E(k) = 3 at one physical loading: the same strain rate (1/s) and time step (s)
/// for both stiffnesses, E read at the end of loading (no hold, which would relax any
/// lag away). With the rate set per step instead, Δt ∝ 1/√k makes the two runs the
/// same in dimensionless time and the ratio is 3 whatever the rate; here the softer
/// assembly is loaded √3 times faster relative to its own dynamics, so the ratio is 3
/// only when both runs are quasi-static and the response linear — and ten times the
/// rate takes it outside the bound.
#[test]
fn youngs_modulus_is_linear_in_bond_stiffness_at_a_fixed_strain_rate_and_poisson_ratio_is_in_the_seed_band() {
    const RATE_PER_S: f64 = 0.1;
    const DT_S: f64 = 4.0e-7;
    let a = small();
    let mut stiff = a.clone();
    for b in 0..stiff.sim.bonds.len() {
        stiff.sim.bonds.kn[b] = 3.0 * a.sim.bonds.kn[b];
        stiff.sim.bonds.ks[b] = 3.0 * a.sim.bonds.ks[b];
    }
    let crit = |asm: &Assembly| {
        let mut sim = asm.sim.clone();
        sim.update_dt().unwrap();
        sim.dt_critical()
    };
    let (c1, c3) = (crit(a), crit(&stiff));
    assert!(DT_S < 0.8 * c3 && c3 < c1, "Δt = {DT_S:e} s against the critical steps {c3:e} s (3k), {c1:e} s (k)");
    let pair = |rate: f64| {
        let r1 = isotropic::uniaxial_timed(a, 2, 1e-4, rate, DT_S, 0).unwrap();
        let r3 = isotropic::uniaxial_timed(&stiff, 2, 1e-4, rate, DT_S, 0).unwrap();
        assert_eq!(r1.steps, r3.steps);
        (r1, r3)
    };
    let (r1, r3) = pair(RATE_PER_S);
    assert_eq!(r1.steps, 2500);
    let ratio = r3.e_pa / r1.e_pa;
    assert!((ratio - 3.0).abs() < 3e-3, "E ratio {ratio}");
    for r in [&r1, &r3] {
        assert!(r.inertial_number < matpipe::dem::sim::Simulation::QUASI_STATIC, "quasi-static: I = {:e}", r.inertial_number);
    }
    assert!((r3.nu - r1.nu).abs() < 0.01);
    assert!(r1.nu > 0.18 && r1.nu < 0.25, "Poisson ratio {} outside the seed's 0.18–0.25 (§2.2.4.4)", r1.nu);
    // The check can fail: ten times the rate, and the softer assembly lags behind.
    let (f1, f3) = pair(10.0 * RATE_PER_S);
    let fast = f3.e_pa / f1.e_pa;
    assert!((fast - 3.0).abs() > 3.0 * 3e-3, "E ratio at {} /s: {fast}", 10.0 * RATE_PER_S);
}

#[test]
fn measurement_spheres_see_the_applied_strain_and_stress() {
    let a = small();
    let mut sim = a.sim.clone();
    sim.update_dt().unwrap();
    let steps = 1500u64;
    let strain = 1e-4;
    let rate = strain / (steps as f64 * sim.dt());
    sim.set_loading(loading::uniaxial(2, rate), a.centre(), a.all_face_grips()).unwrap();
    let rbar = sim.elements.mean_radius();
    let mut sp = MeasurementSpheres::random(&sim, 30, 3.0 * rbar, a.lo, a.hi, 5).unwrap();
    assert!(sp.counts().iter().all(|&c| c >= 10));
    let every = 10u64;
    let dt = sim.dt();
    let mut spc = sp.clone();
    sim.run_with(steps, every, |s| {
        spc.integrate(s, every as f64 * dt);
        Ok(())
    })
    .unwrap();
    sp.strain = spc.strain;
    let (eps, eps_sd) = tensor_stats(&sp.strain);
    assert!((eps[(2, 2)] - strain).abs() < 0.1 * strain, "sphere strain {} ± {}", eps[(2, 2)], eps_sd[(2, 2)]);
    assert!(eps[(0, 0)].abs() < 0.1 * strain, "lateral strain held at zero: {}", eps[(0, 0)]);
    let (sig, _) = tensor_stats(&sp.stress(&sim).unwrap());
    let whole = sim.stress();
    assert!(sig[(2, 2)] > 0.0 && (sig[(2, 2)] - whole[(2, 2)]).abs() < 0.25 * whole[(2, 2)], "sphere σzz {} vs assembly {}", sig[(2, 2)], whole[(2, 2)]);
}

/// §2.2.4.3 and Figure 42: floater removal leaves fewer under-connected elements, and
/// the locked-in force reduction lowers the element contact forces below the set
/// threshold and makes them more uniform.
#[test]
fn figure42_floater_removal_and_locked_in_force_reduction() {
    let base = AssemblyParams { elements: 800, growth_steps: 2000, max_relax_steps: 2000, ..AssemblyParams::default() };
    let p = AssemblyParams { floater_min_contacts: 3, locked_in_force_rel: 0.5, ..base.clone() };
    let a = Assembly::generate(&p, 11, |_| {}).unwrap();
    let pre = &a.report.preprocessing;
    assert!(pre.packed.below_three_contacts > 0, "the raw packing has floaters: {pre:?}");
    assert!(pre.floaters_grown > 0);
    assert!(
        pre.after_floaters.below_three_contacts < pre.packed.below_three_contacts,
        "floaters {} → {}",
        pre.packed.below_three_contacts,
        pre.after_floaters.below_three_contacts
    );
    assert!(pre.shrunk > 0);
    let threshold = 0.5 * pre.after_floaters.mean_n;
    assert!(pre.after_locked_in.max_n < pre.after_floaters.max_n, "largest force reduced: {pre:?}");
    assert!(
        pre.above_threshold_left * 20 < a.report.elements,
        "{} elements above the threshold {threshold:.3e} N remain",
        pre.above_threshold_left
    );
    assert!(pre.after_locked_in.mean_n < pre.after_floaters.mean_n);
    // Off by default: the plain generation reports no pre-processing.
    let plain = small();
    assert_eq!(plain.report.preprocessing.floaters_grown, 0);
    assert_eq!(plain.report.preprocessing.shrunk, 0);
}

/// §2.2.4.2: the engine computes the inertial number of a deformation run; fast
/// loading is above the quasi-static limit 10⁻³ (and warned about), slow loading below.
#[test]
fn inertial_number_separates_fast_from_quasi_static_loading() {
    let a = small();
    let run = |steps: u64| {
        let mut sim = a.sim.clone();
        sim.update_dt().unwrap();
        let rate = 1e-4 / (steps as f64 * sim.dt());
        sim.set_loading(loading::uniaxial(2, rate), a.centre(), a.axial_grips(2, true)).unwrap();
        sim.run(steps).unwrap();
        sim.last_inertial_number().expect("a deformation ran")
    };
    let fast = run(20);
    let slow = run(1500);
    assert!(fast > matpipe::dem::sim::Simulation::QUASI_STATIC, "fast loading: I = {fast:e}");
    assert!(slow < matpipe::dem::sim::Simulation::QUASI_STATIC, "slow loading: I = {slow:e}");
    // I ∝ rate/√P: at the same strain reached, 75× the rate gives a much larger I.
    assert!(fast > 10.0 * slow);
}

/// Out-of-range generation parameters are refused before any work, naming the key.
#[test]
fn bad_generation_parameters_are_refused_by_name() {
    for (p, key) in [
        (AssemblyParams { packing_friction: -1.0, ..AssemblyParams::default() }, "packing_friction"),
        (AssemblyParams { locked_in_force_rel: f64::NAN, ..AssemblyParams::default() }, "locked_in_force_rel"),
        (AssemblyParams { floater_force_band: -0.1, ..AssemblyParams::default() }, "floater_force_band"),
    ] {
        let e = Assembly::generate(&p, 1, |_| {}).unwrap_err().to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
}
