//! Plasticity and fracture of the bonded DEM: the pair force of Eq. 72, bond failure in
//! a run, and the dog-bone tensile test of seed §2.2.6–2.2.7 on a small specimen.

use matpipe::dem::laws::{BondMaterial, StiffnessLaw, StrengthLaw};
use matpipe::dem::loading::Grip;
use matpipe::dem::pairs::PairLaw;
use matpipe::dem::plasticity::{Hardening, Plasticity, PlasticityParams};
use matpipe::dem::tensile::{self, analysis, HardeningSpec, TensileParams, TensileRun};
use matpipe::dem::{Bonds, Elements, SimParams, Simulation};
use nalgebra::{Matrix3, Vector3};

/// Eq. 72 term by term, and zero at and beyond R_c.
#[test]
fn eq72_pair_force_and_its_cutoff() {
    let (eps, sig, rc) = (9.3176e4, 0.0923, 0.148);
    let law = PairLaw::LennardJones { epsilon: eps, sigma: sig, r_cut: rc };
    for r in [0.08f64, 0.0923, 0.1, 0.12, 0.147] {
        let want = 24.0 * eps * (2.0 * sig.powi(12) / r.powi(13) - sig.powi(6) / r.powi(7));
        assert!((law.force(r) - want).abs() <= 1e-12 * want.abs(), "r = {r}: {} vs {want}", law.force(r));
    }
    assert_eq!(law.force(rc), 0.0);
    assert_eq!(law.force(1.2 * rc), 0.0);
}

/// Two elements pulled apart at a constant speed: the bond breaks at the first step
/// whose bond stress reaches σ_c = βₙkₙg_max, and a bond without re-formation stays
/// broken (brittle).
#[test]
fn pulled_pair_breaks_when_its_stress_reaches_sigma_c() {
    let r = 1e-3;
    let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)], vec![r, r], 8000.0, 1.0);
    let (kn, g) = (1e12, 1e-4);
    let m = BondMaterial {
        stiffness: StiffnessLaw::Isotropic { kn, ks: 0.2 * kn },
        strength: StrengthLaw::Gap { beta_n: 0.01, beta_s: 10.0, g_max: g },
        lambda: 1.0,
    };
    let bonds = Bonds::with_material(&e, &[(0, 1)], m).unwrap();
    let mut sim = Simulation::new(e, bonds, SimParams { local_damping: 0.0, ..SimParams::default() });
    let v = 1e-3;
    sim.set_loading(Matrix3::zeros(), Vector3::zeros(), vec![Grip::moving(vec![0], Vector3::zeros()), Grip::moving(vec![1], Vector3::new(v, 0.0, 0.0))])
        .unwrap();
    let sc = 0.01 * kn * g;
    let mut pl = Plasticity::new(
        PlasticityParams { g_max: g, bond_gap: 0.0, reform: false, rescan: false, restore: 0.0, hardening: Hardening::None },
        1e-4,
    )
    .unwrap();
    let mut broke_at = None;
    for s in 0..100_000u64 {
        let stretch_before = sim.elements.x[1].x - 2.0 * r;
        sim.run_driven(1, &mut pl).unwrap();
        if !sim.bonds.is_alive(0) {
            broke_at = Some((s, stretch_before));
            break;
        }
    }
    let (_, stretch) = broke_at.expect("the bond broke");
    // The stress of the step it broke in is kₙ·Δℓ at the positions of that step.
    assert!(kn * stretch >= sc * (1.0 - 1e-9), "broke early: {} < {sc}", kn * stretch);
    assert!(kn * (stretch - v * sim.dt()) < sc, "broke late");
    assert_eq!(pl.counts.tension, 1);
    assert_eq!(pl.counts.removed, 1);
    assert!(pl.inspect(&sim).is_empty(), "a removed bond fails no more");
}

/// The seed's Table 11 model (no pair potential) with local hardening (Eq. 69) on a
/// small dog-bone, at a tenth of the inertial-number threshold.
fn small11(elements: usize, inertial: f64) -> TensileParams {
    TensileParams {
        elements,
        inertial_number: inertial,
        hardening: HardeningSpec::Local { c2: 0.02 },
        spheres: 40,
        sphere_elements: 40.0,
        records: 400,
        volume_every: 5,
        ..TensileParams::table11()
    }
}

fn run_on(threads: usize, p: &TensileParams) -> TensileRun {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| tensile::run(p, None, |_, _| {}).unwrap())
}

/// A 2,000-element dog-bone yields (bonds fail and re-form), hardens, fails, and fails
/// in its reduced section; one and two threads give the same curve to the bit through
/// failure.
#[test]
fn small_dogbone_yields_hardens_and_fails_in_the_gauge_on_any_thread_count() {
    let p = small11(2000, 1e-3);
    let a = run_on(2, &p);
    let s = analysis::analyse(&a).unwrap();
    let y = s.yield_0p2_MPa.expect("a 0.2 % yield");
    assert!(s.uts_MPa > 1.05 * y, "hardening: UTS {} MPa vs yield {y} MPa", s.uts_MPa);
    assert!(s.failure_strain.is_some(), "the specimen failed ({})", s.stop);
    assert!(s.breaks_shear > 0 && s.breaks_tension > 0 && s.reformed > 0 && s.removed > 0, "{s:?}");
    assert_eq!(s.fracture_in_gauge, Some(true), "fracture at z/H = {:?}", s.fracture_z_rel);
    // E of the seed's Table 11 bonds: 169 GPa in the seed; the R² procedure's fit is good.
    assert!(s.E_GPa > 120.0 && s.E_GPa < 220.0 && s.E_r2 > 0.99, "E = {} GPa (R² {})", s.E_GPa, s.E_r2);
    let nu = s.nu.expect("ν");
    assert!(nu > 0.1 && nu < 0.3, "ν = {nu}");
    assert!(s.alpha.is_some() && !s.volume.is_empty());
    let b = run_on(1, &p);
    assert_eq!(a.records.len(), b.records.len());
    for (x, y) in a.records.iter().zip(&b.records) {
        assert_eq!(x.stress_Pa.to_bits(), y.stress_Pa.to_bits(), "step {}", x.step);
        assert_eq!(x.gauge_strain.to_bits(), y.gauge_strain.to_bits(), "step {}", x.step);
        assert_eq!((x.breaks_shear, x.breaks_tension, x.reformed, x.formed, x.removed, x.bonds), (y.breaks_shear, y.breaks_tension, y.reformed, y.formed, y.removed, y.bonds));
    }
}

/// The seed's Table 13 model: preprocessing with the pair potential ends with the mean
/// axial stress in 0–0.1 MPa, and the loaded specimen's E is that of the seed's model.
#[test]
fn table13_preprocessing_ends_in_its_window() {
    let p = TensileParams { elements: 2000, inertial_number: 1e-3, spheres: 40, sphere_elements: 40.0, max_strain: 0.01, records: 500, ..TensileParams::table13() };
    let a = run_on(2, &p);
    let pre = a.preprocessing.as_ref().expect("the pair potential is on");
    assert!((0.0..=0.1e6).contains(&pre.final_stress_Pa), "preprocessing ended at {} Pa", pre.final_stress_Pa);
    assert!(pre.relax_steps > 0);
    let s = analysis::analyse(&a).unwrap();
    assert!(s.yield_0p2_MPa.is_some());
    // Seed Table 14: 136.2 GPa.
    assert!((s.E_GPa - 136.2).abs() < 0.25 * 136.2, "E = {} GPa", s.E_GPa);
}

/// Rate independence at the seed's two slower rates (0.083 and 0.42 d̄/s, five apart;
/// here the inertial numbers 10⁻⁴ and 5·10⁻⁴): E within 3 %, the UTS and the strain to
/// failure within 10 % (measured: 0.4 %, 7.5 %, 1.7 % on this 1,000-element specimen).
#[test]
fn two_slow_rates_agree() {
    let slow = analysis::analyse(&run_on(2, &small11(1000, 1e-4))).unwrap();
    let fast = analysis::analyse(&run_on(2, &small11(1000, 5e-4))).unwrap();
    assert!((fast.E_GPa / slow.E_GPa - 1.0).abs() < 0.03, "E {} vs {} GPa", fast.E_GPa, slow.E_GPa);
    assert!((fast.uts_MPa / slow.uts_MPa - 1.0).abs() < 0.10, "UTS {} vs {} MPa", fast.uts_MPa, slow.uts_MPa);
    let (ef, es) = (fast.failure_strain.unwrap(), slow.failure_strain.unwrap());
    assert!((ef / es - 1.0).abs() < 0.10, "failure strain {ef} vs {es}");
}

/// Stiff and extreme cases (βₙ = 10²⁵ is the Table 13 preset itself): bonds 100 times
/// stiffer, a pair potential 10 times stronger, the largest cut-off of Table 15. Each
/// loads stably; the time step follows the stiffness (Δt ∝ 1/√k: a tenth for 100 k).
#[test]
fn stiff_and_extreme_cases_load_stably() {
    let base = TensileParams { elements: 800, inertial_number: 1e-3, spheres: 20, sphere_elements: 30.0, max_strain: 0.003, records: 100, ..TensileParams::table13() };
    let b = run_on(2, &base);
    let pair = base.pair.unwrap();
    let cases = [
        ("kn × 100", TensileParams { bond_modulus_Pa: 100.0 * base.bond_modulus_Pa, ..base.clone() }),
        ("ε × 10", TensileParams { pair: Some(tensile::PairSpec { epsilon_J: 10.0 * pair.epsilon_J, ..pair }), ..base.clone() }),
        ("R_c = 2.5 d̄", TensileParams { pair: Some(tensile::PairSpec { r_cut_rel: 2.5, ..pair }), ..base.clone() }),
    ];
    for (name, p) in cases {
        let r = run_on(2, &p);
        assert!(r.records.iter().all(|x| x.stress_Pa.is_finite() && x.gauge_strain.is_finite()), "{name}");
        assert!(r.records.last().unwrap().grip_strain > 0.9 * p.max_strain || r.stop.contains("maximum"), "{name}: {}", r.stop);
        if name == "kn × 100" {
            let ratio = r.dt_s / b.dt_s;
            assert!((ratio - 0.1).abs() < 0.02, "{name}: Δt ratio {ratio}");
        } else {
            assert!(r.dt_s <= b.dt_s * (1.0 + 1e-12), "{name}: Δt {} above the base {}", r.dt_s, b.dt_s);
        }
    }
}

/// A time step far above the critical one is refused before the first step, with a
/// diagnostic naming the element that sets the critical step.
#[test]
fn unstable_time_step_is_refused_naming_the_element() {
    let p = TensileParams { elements: 800, ..TensileParams::table11() };
    let mut spec = tensile::Specimen::generate(&p.specimen(), 1, |_| {}).unwrap();
    let sim = &mut spec.sim;
    let dt = sim.update_dt().unwrap();
    sim.params.dt = Some(20.0 * dt);
    sim.params.reduce_dt = false;
    sim.set_loading(matpipe::dem::loading::uniaxial(2, 1.0), spec.centre, vec![Grip::axial(spec.top.clone(), 2), Grip::axial(spec.bottom.clone(), 2)])
        .unwrap();
    let err = sim.run(5000).expect_err("a step 20 times the critical one is refused").to_string();
    assert!(err.contains("above the critical step") && err.contains("set by element"), "{err}");
    assert_eq!(sim.steps(), 0, "nothing was integrated");
}

/// An element shot off at 3 km/s — far above 5 % of the bond wave speed (about 5 km/s),
/// below the runaway guard's half radius a step; what a fracture avalanche the step does
/// not resolve does — stops the loading at once, with the reason, instead of running on
/// with an extensometer whose markers fly off.
#[test]
fn an_element_shot_off_stops_the_loading_with_its_reason() {
    let p = TensileParams { elements: 800, spheres: 20, sphere_elements: 30.0, max_strain: 0.05, records: 200, ..TensileParams::table11() };
    let mut spec = tensile::Specimen::generate(&p.specimen(), 1, |_| {}).unwrap();
    let e = &spec.sim.elements;
    let k = (0..e.len()).min_by(|&a, &b| (e.x[a] - spec.centre).norm().total_cmp(&(e.x[b] - spec.centre).norm())).unwrap();
    spec.sim.elements.v[k] = nalgebra::Vector3::new(3e3, 0.0, 0.0);
    let r = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| tensile::run_on(spec, &p, None, 0.0, std::time::Instant::now(), |_, _| {}))
        .unwrap();
    assert!(r.stop.contains("bond wave speed") && r.stop.contains("numerically unstable"), "{}", r.stop);
    assert!(r.records.len() <= 2, "{} records after the ejection", r.records.len());
    // the same specimen without the kick loads to its maximum strain or fails
    let q = run_on(2, &TensileParams { max_strain: 0.004, ..p });
    assert!(!q.stop.contains("numerically unstable"), "{}", q.stop);
}

/// The unloading modulus of Figure 80 (unload to zero stress, symmetric trimming)
/// matches the loading modulus.
#[test]
fn fig80_unloading_modulus_matches_loading() {
    let p = TensileParams { unload_at: vec![0.01], max_strain: 0.012, ..small11(1000, 1e-3) };
    let r = run_on(2, &p);
    let s = analysis::analyse(&r).unwrap();
    let u = r.unloading.first().expect("an unloading branch");
    assert!(u.curve.last().unwrap().1 <= 0.0, "unloaded to zero stress");
    let eu = u.modulus_Pa.expect("a modulus") * 1e-9;
    assert!((eu / s.E_GPa - 1.0).abs() < 0.2, "unloading {eu} GPa vs loading {} GPa", s.E_GPa);
}

/// The volumetric term in the Table 13 dog-bone (pair potential, shear failure,
/// re-formation): Poisson's ratio rises from the bond model's ≈ 0.2 to the alloy's 0.30
/// (a = −0.61, the isotropic calibration's constant for kₙ/kₛ = 5), the modulus stays
/// within 10 % of the bonds-only run, and a constant that destabilises the elements is
/// refused before loading.
#[test]
fn table13_poisson_ratio_with_the_volumetric_term() {
    let base = TensileParams { elements: 1200, inertial_number: 1e-3, spheres: 30, sphere_elements: 30.0, max_strain: 0.006, records: 200, ..TensileParams::table13() };
    let s0 = analysis::analyse(&run_on(2, &base)).unwrap();
    let with = TensileParams { volumetric: [-0.61, 0.0], ..base.clone() };
    let s1 = analysis::analyse(&run_on(2, &with)).unwrap();
    let (nu0, nu1) = (s0.nu.unwrap(), s1.nu.unwrap());
    assert!(nu0 < 0.25, "bonds only: ν = {nu0}");
    assert!((nu1 - 0.30).abs() < 0.03, "with the term: ν = {nu1}");
    assert!((s1.E_GPa / s0.E_GPa - 1.0).abs() < 0.10, "E {} against {} GPa", s1.E_GPa, s0.E_GPa);
    let nan = TensileParams { volumetric: [f64::NAN, 0.0], ..base.clone() };
    let e = nan.validate().unwrap_err().to_string();
    assert!(e.contains("dem.tensile.volumetric"), "{e}");
    let bad = TensileParams { volumetric: [-2.0, 0.0], ..base };
    let e = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| tensile::run(&bad, None, |_, _| {}).unwrap_err().to_string());
    assert!(e.contains("locally unstable"), "{e}");
}
