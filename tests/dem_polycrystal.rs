//! The polycrystal DEM: grains of a tessellation on the elements, the calibrated
//! crystal in every grain, E against the Voigt/Reuss bounds of the DEM crystal.

use std::process::Command;

use nalgebra::{Matrix3, Vector3};

use matpipe::calibrate::cubic::dem_run::{generate, measure, six_paths, BondModel, RunConfig};
use matpipe::calibrate::cubic::polycrystal::{
    bond_prefactor, map_grains, measure_crystal, measure_polycrystal, tensile, voronoi, BoundaryStrength, Crystal, GrainMap, TensileGrains, FRACTION_GRID,
};
use matpipe::dem::anisotropy::{imposed, Cubic};
use matpipe::dem::tensile::{HardeningSpec, TensileParams};
use matpipe::dem::BoundaryRule;

/// Nimonic 75 at 873 K as the calibrate stage reaches it (imposed C* and the term).
fn crystal() -> Crystal {
    let c11 = 54.59e9;
    Crystal { cstar: Cubic { c11, c12: 0.19615 * c11, c44: 3.79744 * c11 }, term: [-0.1404, 1.7358] }
}

fn cfg(steps: u64) -> RunConfig {
    RunConfig { steps, seed: 3, use_spheres: false, volumetric: crystal().term, ..RunConfig::default() }
}

fn map(asm: &matpipe::dem::assembly::Assembly, grains: usize, seed: u64) -> GrainMap {
    let side = asm.hi - asm.lo;
    let pc = voronoi(grains, [side.x, side.y, side.z], seed).unwrap();
    map_grains(&asm.sim.elements.x, &asm.sim.elements.radius, &asm.lo, &asm.hi, &pc, grains, false, seed).unwrap()
}

/// A one-grain polycrystal is the single crystal in that orientation, to the bit.
#[test]
fn one_grain_polycrystal_is_the_single_crystal_bit_for_bit() {
    let mut asm = generate(400, 5).unwrap();
    let m = map(&asm, 1, 9);
    assert_eq!(m.field.len(), 1);
    let q = m.field.axes[0];
    assert!((q - Matrix3::identity()).abs().max() > 0.1, "a non-trivial orientation");
    let single = measure(&mut asm, &BondModel::Imposed(crystal().cstar, q), &six_paths(), &cfg(300)).unwrap();
    for rule in [BoundaryRule::Series, BoundaryRule::Mean] {
        let (p, r) = measure_polycrystal(&mut asm, &crystal(), &m, rule, false, 1, &cfg(300), &single.c).unwrap();
        assert_eq!(r.c, single.c, "{rule:?}");
        assert_eq!(p.gb_bond_fraction, 0.0);
        // one grain: Voigt = Reuss = the crystal's own directional modulus
        assert!((p.bounds.voigt.e_pa / p.bounds.reuss.e_pa - 1.0).abs() < 1e-12);
    }
}

/// Rotating every grain by one cubic symmetry operation of the crystal changes nothing:
/// the imposed law is cubic, K(S m) = S K(m) Sᵀ, and so is every grain's and boundary's.
#[test]
fn a_common_cubic_symmetry_rotation_of_every_grain_changes_nothing() {
    let c = crystal().cstar;
    let ops = [
        Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0),  // 120° about [111]
        Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0), // 90° about [001]
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0), // 180° about [011]
    ];
    for s in &ops {
        for k in 0..30 {
            let n = Vector3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), 0.3 + (k as f64 * 0.4).sin()).normalize();
            let a = imposed::k_global_per_area(&(s * n), 1e-3, &c).unwrap();
            let b = s * imposed::k_global_per_area(&n, 1e-3, &c).unwrap() * s.transpose();
            assert!((a - b).abs().max() <= 1e-9 * a.abs().max(), "op {s}, n {n}: {a} vs {b}");
        }
    }
    let mut asm = generate(400, 6).unwrap();
    let m = map(&asm, 6, 4);
    let base = measure_polycrystal(&mut asm, &crystal(), &m, BoundaryRule::Series, false, 6, &cfg(300), &Cubic { c11: 2e11, c12: 1.2e11, c44: 1e11 }.matrix()).unwrap().1;
    for s in &ops {
        let mut r = m.clone();
        r.field.axes.iter_mut().for_each(|q| *q *= s);
        let rot = measure_polycrystal(&mut asm, &crystal(), &r, BoundaryRule::Series, false, 6, &cfg(300), &Cubic { c11: 2e11, c12: 1.2e11, c44: 1e11 }.matrix()).unwrap().1;
        let d = (rot.c - base.c).abs().max() / base.c.abs().max();
        assert!(d < 1e-9, "relative change {d:e}");
    }
}

/// The untextured polycrystal's E and ν along x lie between the Voigt and Reuss values
/// of its own grains (DEM crystal), within three block standard errors.
#[test]
fn untextured_e_lies_between_voigt_and_reuss() {
    let mut asm = generate(1500, 7).unwrap();
    let x = measure_crystal(&mut asm, &crystal(), &cfg(600)).unwrap();
    let m = map(&asm, 20, 8);
    let (p, _) = measure_polycrystal(&mut asm, &crystal(), &m, BoundaryRule::Series, false, 20, &cfg(600), &x.c).unwrap();
    let (e, se, b) = (p.e_pa, p.e_se_pa, p.bounds);
    eprintln!("E = {:.1} ± {:.1} GPa, Voigt {:.1}, Reuss {:.1}, Hill {:.1}; ν = {:.3} ± {:.3}", e * 1e-9, se * 1e-9, b.voigt.e_pa * 1e-9, b.reuss.e_pa * 1e-9, b.hill.e_pa * 1e-9, p.nu, p.nu_se);
    assert!(b.reuss.e_pa < b.hill.e_pa && b.hill.e_pa < b.voigt.e_pa);
    assert!(b.voigt.e_pa / b.reuss.e_pa > 1.1, "a real interval: {:e}..{:e}", b.reuss.e_pa, b.voigt.e_pa);
    assert!(e >= b.reuss.e_pa - 3.0 * se && e <= b.voigt.e_pa + 3.0 * se, "E {e:e} ± {se:e} outside [{:e}, {:e}]", b.reuss.e_pa, b.voigt.e_pa);
    let (nlo, nhi) = (b.voigt.nu.min(b.reuss.nu), b.voigt.nu.max(b.reuss.nu));
    assert!(p.nu >= nlo - 3.0 * p.nu_se && p.nu <= nhi + 3.0 * p.nu_se, "ν {} ± {} outside [{nlo}, {nhi}]", p.nu, p.nu_se);
    assert!(p.gb_bond_fraction > 0.05 && p.gb_bond_fraction < 0.9, "{}", p.gb_bond_fraction);
}

/// Every element lies in the grain the tessellation gives its mapped position, and the
/// grains' element volume fractions match their tessellation fractions within the
/// sampling error of the elements.
#[test]
fn grain_assignment_matches_the_tessellation() {
    let asm = generate(2000, 11).unwrap();
    let side = asm.hi - asm.lo;
    let pc = voronoi(40, [side.x, side.y, side.z], 12).unwrap();
    let m = map_grains(&asm.sim.elements.x, &asm.sim.elements.radius, &asm.lo, &asm.hi, &pc, 40, false, 13).unwrap();
    let s = m.um_per_m;
    for (e, x) in asm.sim.elements.x.iter().enumerate() {
        let p = [m.origin_um[0] + s * (x.x - asm.lo.x), m.origin_um[1] + s * (x.y - asm.lo.y), m.origin_um[2] + s * (x.z - asm.lo.z)];
        assert_eq!(m.tess_ids[m.field.grain[e] as usize], pc.grain_at(p), "element {e}");
    }
    let fe: f64 = m.element_fraction.iter().sum();
    let ft: f64 = m.tess_fraction.iter().sum::<f64>() + m.tess_fraction_unsampled;
    assert!((fe - 1.0).abs() < 1e-12 && (ft - 1.0).abs() < 1e-12);
    assert!(m.tess_fraction_unsampled < 0.01, "grains the elements missed: {}", m.tess_fraction_unsampled);
    // χ² of the element fractions against the tessellation's, per grain
    let n = asm.sim.elements.len() as f64;
    let chi2: f64 = m.element_fraction.iter().zip(&m.tess_fraction).map(|(a, b)| (a - b).powi(2) / (b * (1.0 - b) / n)).sum::<f64>() / m.field.len() as f64;
    eprintln!("χ²/grain = {chi2:.3}");
    assert!(chi2 < 3.0 && chi2 > 1e-3, "χ²/grain = {chi2} ({} grains, grid {FRACTION_GRID}³)", m.field.len());
}

/// Weaker grain boundaries draw the failures: with high-angle boundaries at 0.3 of the
/// interior's strength a larger share of the failures lies on boundaries than with
/// boundaries as strong as the interior.
#[test]
fn weak_grain_boundaries_draw_the_failures() {
    let tp = TensileParams { elements: 800, inertial_number: 1e-3, hardening: HardeningSpec::Local { c2: 0.02 }, spheres: 20, sphere_elements: 30.0, records: 200, max_strain: 0.06, ..TensileParams::table11() };
    let cal = generate(600, 1).unwrap();
    let pref = bond_prefactor(&cal.sim.bonds, cal.sim.reference_volume);
    let pc = voronoi(12, [1.0, 1.0, 2.0], 2).unwrap();
    let share = |high: f64| {
        let g = TensileGrains {
            crystal: crystal(),
            calibration_prefactor: pref,
            grains: Some((&pc, 12)),
            textured: false,
            rule: BoundaryRule::Series,
            strength: BoundaryStrength { high_angle: high, ..BoundaryStrength::default() },
            seed: 3,
        };
        let (run, map) = tensile(&tp, &g, None, |_, _| {}).unwrap();
        let (f, _) = run.sites.expect("sites are counted").totals();
        assert!(f[0] + f[1] > 100, "bonds failed: {f:?}");
        (f[1] as f64 / (f[0] + f[1]) as f64, map.unwrap().field.len())
    };
    let (strong, g) = share(1.0);
    let (weak, _) = share(0.3);
    eprintln!("boundary share of the failures: {weak:.3} (weak) vs {strong:.3} (strong), {g} grains");
    assert!(g >= 8, "{g} grains");
    assert!(weak > strong + 0.05, "boundary share of the failures: {weak:.3} (weak) vs {strong:.3} (as strong as the interior)");
}

/// `matpipe dem polycrystal --json` prints its keys; a bad rule is refused.
#[test]
fn dem_polycrystal_command_prints_its_keys() {
    let dir = std::env::temp_dir().join(format!("matpipe-pc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cal = dir.join("results.json");
    let c = crystal();
    std::fs::write(
        &cal,
        serde_json::json!({"volumetric": {"C11_star_GPa": c.cstar.c11 * 1e-9, "cstar_ratios": [c.cstar.c12 / c.cstar.c11, c.cstar.c44 / c.cstar.c11], "deviatoric": c.term[0], "volumetric": c.term[1]}}).to_string(),
    )
    .unwrap();
    let vtu = dir.join("pc.vtu");
    let run = |extra: &[&str]| {
        let mut a = vec!["dem", "polycrystal", "--grains", "4", "--elements", "300", "--steps", "200", "--json", "--crystal", cal.to_str().unwrap(), "--polycrystal", "/nonexistent.json"];
        a.extend_from_slice(extra);
        Command::new(env!("CARGO_BIN_EXE_matpipe")).args(&a).output().unwrap()
    };
    let o = run(&["--vtu", vtu.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in ["E_GPa", "nu", "voigt_E_GPa", "reuss_E_GPa", "hill_E_GPa", "grains", "elements", "gb_bond_fraction", "wall_s"] {
        assert!(v[k].is_number(), "{k}: {}", v[k]);
    }
    assert!(v["grains"].as_u64().unwrap() >= 2);
    let text = std::fs::read_to_string(&vtu).unwrap();
    assert!(text.contains("Name=\"grain_id\"") && text.contains("Name=\"bunge_deg\"") && text.contains("Name=\"grain_boundary\""));
    let o = run(&["--rule", "harmonic"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("harmonic"));
    let o = run(&["--textured"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("micro"));
    std::fs::remove_dir_all(&dir).ok();
}

/// A polycrystal with boundaries gives the same tensor to the bit on one and two threads.
#[test]
fn polycrystal_tensor_is_the_same_on_one_and_two_threads() {
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let mut asm = generate(400, 8).unwrap();
            let m = map(&asm, 6, 2);
            measure_polycrystal(&mut asm, &crystal(), &m, BoundaryRule::Series, false, 6, &cfg(200), &Cubic { c11: 2e11, c12: 1.2e11, c44: 1e11 }.matrix()).unwrap().1.c
        })
    };
    assert_eq!(on(1), on(2));
}

/// Bad `[dem.polycrystal]` values are refused naming the scene file and the key.
#[test]
fn bad_polycrystal_tables_are_refused_by_key() {
    use matpipe::dem::stage::polycrystal::PolyParams;
    let file = std::path::Path::new("pipeline/t.toml");
    let parse = |s: &str| PolyParams::from_table(&s.parse::<toml::Table>().unwrap(), file);
    assert!(parse("grains = [8, 27]").is_ok());
    for (text, key) in [
        ("grains = []", "dem.polycrystal.grains"),
        ("rules = [\"harmonic\"]", "dem.polycrystal.rules"),
        ("high_angle_strength = 0.0", "dem.polycrystal.high_angle_strength"),
        ("steps = 5", "dem.polycrystal.steps"),
        ("grain = [8]", "grain"),
        ("elements = \"many\"", "dem.polycrystal.elements"),
    ] {
        let e = parse(text).unwrap_err().to_string();
        assert!(e.contains(key) && e.contains("t.toml"), "{text}: {e}");
    }
}
