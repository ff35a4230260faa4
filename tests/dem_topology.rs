//! Changing bond networks: breaking, re-forming and forming bonds inside a run, the
//! time-step guard, stale index holders, stored 3×3 laws.

use matpipe::dem::anisotropy::Cubic;
use matpipe::dem::bench::lattice;
use matpipe::dem::hooks::Driver;
use matpipe::dem::measure::MeasurementSpheres;
use matpipe::dem::{BondMaterial, Bonds, Elements, PairForces, PairLaw, Rest, Simulation, StiffnessLaw, StrengthLaw, TopologyEdit};
use matpipe::Result;
use nalgebra::{Matrix3, Vector3};

/// A lattice pulled along z for `warm` steps (every bond loaded), fixed Δt.
fn loaded(n: usize, warm: u64) -> Simulation {
    let (mut sim, _) = lattice(n, 11).unwrap();
    // One stored law, so that bonds can be formed under it.
    let kn = sim.bonds.kn[0];
    sim.set_bond_material(BondMaterial::isotropic(kn, 0.25 * kn, 1.0)).unwrap();
    sim.params.local_damping = 0.0;
    sim.update_dt().unwrap();
    sim.params.dt = Some(sim.dt());
    sim.run(warm).unwrap();
    sim
}

fn same_elements(a: &Elements, b: &Elements) -> bool {
    a.x == b.x && a.v == b.v && a.w == b.w
}

/// Breaks one bond and forms one pair after the forces of its first step.
struct OneEdit {
    brk: u32,
    form: (u32, u32),
    done: bool,
}

impl Driver for OneEdit {
    fn after_forces(&mut self, sim: &mut Simulation) -> Result<()> {
        if !self.done {
            self.done = true;
            let edit = TopologyEdit { breaks: vec![self.brk], forms: vec![(self.form.0, self.form.1, 0, Rest::Current)], ..Default::default() };
            sim.edit_topology(&edit)?;
        }
        Ok(())
    }
}

/// A fresh simulation of `sim`'s elements, grips and the given bonds (state copied).
fn rebuilt(sim: &Simulation, keep: &[usize], extra: Option<(u32, u32)>) -> Simulation {
    let b = &sim.bonds;
    let mut pairs: Vec<(u32, u32)> = keep.iter().map(|&k| (b.i[k], b.j[k])).collect();
    pairs.extend(extra);
    let mut fresh = Bonds::with_material(&sim.elements, &pairs, b.materials[0].clone()).unwrap();
    for &k in keep {
        let f = fresh.live_bond(b.i[k], b.j[k]).unwrap();
        fresh.n0[f] = b.n0[k];
        fresh.radius[f] = b.radius[k];
        fresh.len0[f] = b.len0[k];
        (fresh.kn[f], fresh.ks[f]) = (b.kn[k], b.ks[k]);
        fresh.state.set(f, b.state.get(k));
    }
    let mut s = Simulation::new(sim.elements.clone(), fresh, sim.params);
    s.set_loading(sim.velocity_gradient, sim.centre, sim.grips().to_vec()).unwrap();
    s.update_dt().unwrap();
    s
}

/// A bond broken and a pair bonded in the same step give, in that step and the 100
/// after it, bitwise the loads and motion of a network built fresh with the
/// resulting bonds.
#[test]
fn break_and_form_in_one_step_equals_a_freshly_built_network() {
    let mut a = loaded(3000, 30);
    let nb = a.bonds.len();
    let brk = (nb / 2) as u32;
    let form = a.bond_candidates(0.6e-3)[7];
    let keep: Vec<usize> = (0..nb).filter(|&k| k != brk as usize).collect();
    // B: the same state without the broken bond, built from scratch.
    let mut b = rebuilt(&a, &keep, None);
    a.run_driven(1, &mut OneEdit { brk, form, done: false }).unwrap();
    b.run(1).unwrap();
    assert!(same_elements(&a.elements, &b.elements), "the step in which the bond broke");
    assert_eq!(a.bonds.dead(), 1);
    assert!(a.bonds.live_bond(form.0, form.1).is_some(), "the new bond was formed at the end of the step");
    // B again, now with the new bond, from scratch.
    let keep_a: Vec<usize> = (0..a.bonds.len()).filter(|&k| a.bonds.is_alive(k) && (a.bonds.i[k], a.bonds.j[k]) != form).collect();
    let mut b = rebuilt(&a, &keep_a, Some(form));
    let g0 = a.topology_generation();
    a.run(100).unwrap();
    b.run(100).unwrap();
    assert!(a.topology_generation() > g0, "the dead bond was compacted away in the run");
    assert_eq!(a.bonds.len(), b.bonds.len());
    assert!(same_elements(&a.elements, &b.elements), "100 steps after the edit");
    for k in 0..a.bonds.len() {
        assert_eq!(a.bonds.state.get(k), b.bonds.state.get(k), "bond {k}");
    }
    assert!(a.elements.v.iter().any(|v| v.norm() > 0.0));
}

/// Breaks the most stretched bonds (about 1 %), re-forms some and forms new ones.
struct Churn {
    threshold: f64,
    broken: usize,
    reformed: usize,
    formed: usize,
}

impl Driver for Churn {
    fn period(&self) -> u64 {
        20
    }

    fn after_forces(&mut self, sim: &mut Simulation) -> Result<()> {
        let b = &sim.bonds;
        let brk: Vec<u32> = (0..b.len()).filter(|&k| b.is_alive(k) && b.stresses(&sim.elements, k).0 > self.threshold).map(|k| k as u32).collect();
        self.broken += sim.edit_topology(&TopologyEdit { breaks: brk, ..Default::default() })?.broken;
        Ok(())
    }

    fn periodic(&mut self, sim: &mut Simulation) -> Result<()> {
        let b = &sim.bonds;
        let dead: Vec<u32> = (0..b.len()).filter(|&k| !b.is_alive(k)).map(|k| k as u32).collect();
        let reforms: Vec<(u32, Rest)> = dead.iter().step_by(2).map(|&k| (k, Rest::Current)).collect();
        let taken: Vec<(u32, u32)> = reforms.iter().map(|r| (b.i[r.0 as usize], b.j[r.0 as usize])).collect();
        let forms: Vec<(u32, u32, u16, Rest)> = sim
            .bond_candidates(0.3e-3)
            .into_iter()
            .filter(|p| !taken.contains(p))
            .step_by(50)
            .map(|(i, j)| (i, j, 0, Rest::Current))
            .collect();
        let c = sim.edit_topology(&TopologyEdit { reforms, forms, ..Default::default() })?;
        self.reformed += c.reformed;
        self.formed += c.formed;
        Ok(())
    }
}

fn churn_run(threads: usize) -> (Simulation, usize, usize, usize) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = loaded(6000, 40);
        let mut s: Vec<f64> = (0..sim.bonds.len()).map(|k| sim.bonds.stresses(&sim.elements, k).0).collect();
        s.sort_by(f64::total_cmp);
        let threshold = s[s.len() * 99 / 100];
        let mut d = Churn { threshold, broken: 0, reformed: 0, formed: 0 };
        sim.params.compact_every = 30;
        sim.run_driven(120, &mut d).unwrap();
        (sim, d.broken, d.reformed, d.formed)
    })
}

/// A run in which about 1 % of the bonds break, some re-form and new ones are found by
/// a rescan gives the same bits on one and on two threads.
#[test]
fn churning_network_is_bitwise_the_same_on_one_and_two_threads() {
    let (a, broken, reformed, formed) = churn_run(1);
    let (b, ..) = churn_run(2);
    let nb = a.bonds.len();
    assert!(broken * 200 > nb && reformed > 0 && formed > 0, "broken {broken}, re-formed {reformed}, formed {formed} of {nb}");
    assert!(same_elements(&a.elements, &b.elements));
    assert_eq!((a.bonds.i.clone(), a.bonds.j.clone()), (b.bonds.i.clone(), b.bonds.j.clone()));
    for k in 0..nb {
        assert_eq!(a.bonds.state.get(k), b.bonds.state.get(k), "bond {k}");
    }
}

/// Stiffens the bonds, then adds a stiff pair interaction, recording the time step.
struct Stiffen {
    dts: Vec<f64>,
    kn: f64,
}

impl Driver for Stiffen {
    fn period(&self) -> u64 {
        5
    }

    fn periodic(&mut self, sim: &mut Simulation) -> Result<()> {
        self.dts.push(sim.dt());
        match self.dts.len() {
            1 => sim.set_bond_material(BondMaterial::isotropic(4.0 * self.kn, 4.0 * 0.2 * self.kn, 1.0))?,
            2 => {
                let law = PairLaw::LennardJones { epsilon: 50.0, sigma: 1.89e-3, r_cut: 2.4e-3 };
                sim.set_pairs(Some(PairForces::new(law, 2e-4, true)?));
            }
            _ => {}
        }
        Ok(())
    }
}

#[test]
fn time_step_shrinks_when_bonds_stiffen_or_a_stiff_pair_force_appears() {
    let (mut sim, _) = lattice(2000, 3).unwrap();
    let kn = sim.bonds.kn[0];
    sim.set_bond_material(BondMaterial::isotropic(kn, 0.2 * kn, 1.0)).unwrap();
    let mut d = Stiffen { dts: vec![], kn };
    sim.run_driven(15, &mut d).unwrap();
    let dts = d.dts;
    assert!((dts[1] / dts[0] - 0.5).abs() < 0.02, "four times stiffer bonds halve Δt: {dts:?}");
    assert!(dts[2] < 0.9 * dts[1], "a stiff pair force lowers Δt: {dts:?}");
    // A requested step above the new limit is refused inside the run.
    let (mut s2, _) = lattice(2000, 3).unwrap();
    s2.update_dt().unwrap();
    s2.params.dt = Some(0.9 * s2.dt_critical());
    s2.params.reduce_dt = false;
    let err = s2.run_driven(15, &mut Stiffen { dts: vec![], kn }).unwrap_err().to_string();
    assert!(err.contains("critical step"), "{err}");
}

#[test]
fn stale_measurement_spheres_are_refused_by_name() {
    let mut sim = loaded(2000, 5);
    let (lo, hi) = sim.elements.bounds();
    let sp = MeasurementSpheres::random(&sim, 5, 3e-3, lo, hi, 1).unwrap();
    assert!(sp.stress(&sim).is_ok());
    sim.edit_topology(&TopologyEdit { breaks: vec![3, 9], ..Default::default() }).unwrap();
    assert!(sp.stress(&sim).is_ok(), "a break keeps the indices");
    assert_eq!(sim.compact_bonds(), 2);
    let err = sp.stress(&sim).unwrap_err().to_string();
    assert!(err.contains("measurement spheres") && err.contains("generation"), "{err}");
}

/// A bond re-formed in a new direction under the imposed 3×3 law answers a stretch with
/// the normal stiffness nᵀK(n)n of its new direction, not of the old one.
#[test]
fn reformed_matrix_bond_has_the_stiffness_of_its_orientation() {
    let r = 1e-3;
    let e0 = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)], vec![r, r], 8000.0, 1.0);
    let law = StiffnessLaw::Imposed { constants: Cubic { c11: 250e9, c12: 160e9, c44: 120e9 }, axes: Matrix3::identity(), rc: r };
    let mat = BondMaterial { stiffness: law.clone(), strength: StrengthLaw::Unbreakable, lambda: 1.0 };
    let mut sim = Simulation::new(e0, Bonds::with_material(&Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)], vec![r, r], 8000.0, 1.0), &[(0, 1)], mat).unwrap(), Default::default());
    sim.edit_topology(&TopologyEdit { breaks: vec![0], ..Default::default() }).unwrap();
    let n = Vector3::new(1.0, 1.0, 1.0).normalize();
    sim.elements.x[1] = n * (2.0 * r);
    sim.edit_topology(&TopologyEdit { reforms: vec![(0, Rest::Current)], ..Default::default() }).unwrap();
    // Stretch by δ along n (the normal force is in total form: ℓ − ℓ₀).
    let (dt, delta) = (1e-9, 1e-9);
    sim.elements.x[1] += n * delta;
    sim.params.dt = Some(dt);
    sim.bonds.compute(&sim.elements, dt);
    let knn = |m: &Vector3<f64>| match law.evaluate(m).unwrap() {
        matpipe::dem::laws::Stiffness::Matrix { k, .. } => (m.transpose() * k * m)[(0, 0)],
        _ => unreachable!(),
    };
    let a = std::f64::consts::PI * r * r;
    let fnn = -sim.bonds.state.get(0).force.dot(&n);
    let (want, old) = (knn(&n) * a * delta, knn(&Vector3::x()) * a * delta);
    assert!((want - old).abs() > 0.05 * want, "the law is anisotropic: {want} vs {old}");
    assert!((fnn - want).abs() <= 1e-6 * want, "normal force {fnn} N against nᵀK(n)n·A·δ = {want} N");
}

/// A test many-body term: every element tied to its reference position by a spring
/// of stiffness k (N/m).
#[derive(Debug, Clone)]
struct Tether {
    k: f64,
    x0: Vec<Vector3<f64>>,
}

impl matpipe::dem::ManyBody for Tether {
    fn name(&self) -> &str {
        "tether"
    }
    fn compute(&mut self, e: &Elements, _: &Bonds, loads: &mut [[f64; 6]]) {
        for (q, l) in loads.iter_mut().enumerate() {
            let f = (e.x[q] - self.x0[q]) * (-self.k);
            l[0] += f.x;
            l[1] += f.y;
            l[2] += f.z;
        }
    }
    fn stress_moment(&self, e: &Elements, _: &Bonds) -> Matrix3<f64> {
        let mut s = Matrix3::zeros();
        for q in 0..e.len() {
            let f = (e.x[q] - self.x0[q]) * (-self.k);
            s -= f * self.x0[q].transpose();
        }
        (s + s.transpose()) * 0.5
    }
    fn energy(&self, e: &Elements, _: &Bonds) -> f64 {
        (0..e.len()).map(|q| 0.5 * self.k * (e.x[q] - self.x0[q]).norm_squared()).sum()
    }
    fn stiffness(&self, e: &Elements, _: &Bonds, k: &mut [(f64, f64)]) {
        for q in k.iter_mut().take(e.len()) {
            q.0 += self.k;
        }
    }
    fn clone_box(&self) -> Box<dyn matpipe::dem::ManyBody> {
        Box::new(self.clone())
    }
}

/// A many-body term's loads reach the elements (one step of a tethered, displaced
/// element: Δv = −k·u·Δt/m), its energy is counted, and its stiffness sets Δt.
#[test]
fn many_body_terms_enter_forces_energy_and_the_time_step() {
    let r = 1e-3;
    let x0 = vec![Vector3::zeros(), Vector3::new(10.0 * r, 0.0, 0.0)];
    let e = Elements::new(x0.clone(), vec![r, r], 8000.0, 1.0);
    let mut sim = Simulation::new(e, Bonds::default(), Default::default());
    sim.params.local_damping = 0.0;
    let k = 1e6;
    sim.many_body.push(Box::new(Tether { k, x0: x0.clone() }));
    let u = 1e-6;
    sim.elements.x[0].y += u;
    sim.run(1).unwrap();
    let m = sim.elements.mass[0];
    let dt = sim.dt();
    assert!((dt - 0.8 * (m / k).sqrt()).abs() <= 1e-12 * dt, "Δt {dt} from the term's stiffness");
    let want = -k * u * dt / m;
    assert!((sim.elements.v[0].y - want).abs() <= 1e-9 * want.abs(), "Δv {} vs {want}", sim.elements.v[0].y);
    assert_eq!(sim.elements.v[1], Vector3::zeros());
    let y = sim.elements.x[0].y - x0[0].y;
    assert!((sim.potential_energy() - 0.5 * k * y * y).abs() <= 1e-12 * k * y * y);
}
