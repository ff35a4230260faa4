//! Parallel-bond law against closed-form answers (two elements), rigid-body motion,
//! end swapping, the 3×3 law, energy conservation, wave speed and the stability guard.

use matpipe::dem::bonds::disc;
use matpipe::dem::{Bonds, ContactModel, Contacts, Elements, Grip, SimParams, Simulation};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

const R: f64 = 1e-3;
const KN: f64 = 2e13;
const KS: f64 = 7e12;

/// Two touching elements along x, bonded.
fn pair() -> (Elements, Bonds) {
    let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * R, 0.0, 0.0)], vec![R, R], 8000.0, 1.0);
    let b = Bonds::from_pairs(&e, &[(0, 1)], 1.0, KN, KS).unwrap();
    (e, b)
}

/// Move element 1 kinematically with velocity `v` and spin `w` for `n` steps of `dt`,
/// updating the bond each step as the engine does (x(t) = x(t−Δt) + v·Δt).
fn drive(e: &mut Elements, b: &mut Bonds, v: Vector3<f64>, w: Vector3<f64>, n: usize, dt: f64) {
    e.v[1] = v;
    e.w[1] = w;
    for _ in 0..n {
        e.x[1] += v * dt;
        b.compute(e, dt);
    }
    e.v[1] = Vector3::zeros();
    e.w[1] = Vector3::zeros();
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn axial_mode_gives_kn_a_delta() {
    let (mut e, mut b) = pair();
    let (a, _, _) = disc(R);
    let delta = 1e-9;
    drive(&mut e, &mut b, Vector3::new(delta / 100.0, 0.0, 0.0), Vector3::zeros(), 100, 1.0);
    let (fnn, fs, mt, mb) = b.components(&e, 0);
    // Rounding of the 2 mm positions limits the relative accuracy of a 1 nm stretch to ~1e-7.
    assert!(close(fnn, KN * a * delta, 1e-6), "tension {fnn} vs {}", KN * a * delta);
    assert!(fs.norm() < 1e-12 * fnn && mt == 0.0 && mb.norm() == 0.0);
    // Force on j points back to i.
    assert!(b.state.get(0).force.x < 0.0);
    assert!(close(b.energy(&e, 0), 0.5 * KN * a * delta * delta, 1e-6));
    // Compression is the mirror image (zero element stiffness: symmetric, Fig. 40–41).
    drive(&mut e, &mut b, Vector3::new(-2.0 * delta / 100.0, 0.0, 0.0), Vector3::zeros(), 100, 1.0);
    let (fc, _, _, _) = b.components(&e, 0);
    assert!(close(fc, -KN * a * delta, 1e-6), "compression {fc}");
}

#[test]
fn shear_mode_gives_ks_a_delta() {
    let (mut e, mut b) = pair();
    let (a, _, _) = disc(R);
    let delta = 1e-9; // δ/ℓ = 5e-7: the bond turns by a negligible angle
    drive(&mut e, &mut b, Vector3::new(0.0, delta / 100.0, 0.0), Vector3::zeros(), 100, 1.0);
    let (fnn, fs, mt, mb) = b.components(&e, 0);
    assert!(close(fs.norm(), KS * a * delta, 1e-6), "shear {} vs {}", fs.norm(), KS * a * delta);
    assert!(b.state.get(0).force.y < 0.0, "shear force on j opposes its motion");
    assert!(fnn.abs() < 1e-6 * fs.norm() && mt == 0.0 && mb.norm() < 1e-20);
}

#[test]
fn twist_mode_gives_ks_j_theta() {
    let (mut e, mut b) = pair();
    let (_, _, j) = disc(R);
    let theta = 1e-6;
    drive(&mut e, &mut b, Vector3::zeros(), Vector3::new(theta / 100.0, 0.0, 0.0), 100, 1.0);
    let (fnn, fs, mt, mb) = b.components(&e, 0);
    assert!(close(mt, -KS * j * theta, 1e-6), "twist {mt} vs {}", -KS * j * theta);
    assert!(fnn == 0.0 && fs.norm() == 0.0 && mb.norm() < 1e-12 * mt.abs());
}

#[test]
fn bending_mode_gives_kn_i_theta_and_contact_point_shear() {
    let (mut e, mut b) = pair();
    let (a, i, _) = disc(R);
    let theta = 1e-6;
    drive(&mut e, &mut b, Vector3::zeros(), Vector3::new(0.0, 0.0, theta / 100.0), 100, 1.0);
    let (_, fs, mt, mb) = b.components(&e, 0);
    // Bending moment of a beam: M = kₙ·I·θ (kₙ = E/ℓ: M = E·I·θ/ℓ).
    assert!(close(mb.z, -KN * i * theta, 1e-6), "bending {} vs {}", mb.z, -KN * i * theta);
    assert!(mt.abs() < 1e-12 * mb.norm());
    // Turning j about z moves its contact point (arm R) by −R·θ along y.
    assert!(close(fs.y, KS * a * R * theta, 1e-6), "shear {} vs {}", fs.y, KS * a * R * theta);
}

#[test]
fn large_rigid_rotation_carries_bond_forces_without_drift() {
    let (mut e, mut b) = pair();
    // Preload in every mode (strains ~1e-4).
    drive(&mut e, &mut b, Vector3::new(1e-7, 2e-7, -1e-7) / 10.0, Vector3::new(3e-5, -2e-5, 4e-5) / 10.0, 10, 1.0);
    let (f0, fs0, mt0, mb0) = b.components(&e, 0);
    let state0 = b.state.get(0);
    let c = (e.x[0] + e.x[1]) * 0.5;
    let axis = Unit::new_normalize(Vector3::new(0.3, 0.5, 0.8));
    let phi = 1e-4;
    let steps = 78_540; // 7.85 rad = 450°
    let dt = 1e-6;
    let rot = Rotation3::from_axis_angle(&axis, phi);
    for _ in 0..steps {
        for k in 0..2 {
            let xn = c + rot * (e.x[k] - c);
            e.v[k] = (xn - e.x[k]) / dt;
            e.w[k] = axis.into_inner() * (phi / dt);
            e.x[k] = xn;
        }
        b.compute(&e, dt);
    }
    let total = Rotation3::from_axis_angle(&axis, phi * steps as f64);
    let (f1, fs1, mt1, mb1) = b.components(&e, 0);
    assert!(close(f1, f0, 1e-6), "normal force {f1} vs {f0}");
    // The kinematic driver moves the elements along chords, not arcs: a shear
    // displacement of order θ·φ²·ℓ/6 ≈ 3e-11 m is real, about 1e-4 of the preload.
    let rel = (fs1.norm() - fs0.norm()).abs() / fs0.norm();
    assert!(rel < 1e-3, "shear magnitude changed by {rel:e}");
    assert!((fs1 - total * fs0).norm() < 1e-3 * fs0.norm(), "shear force turned with the bond");
    assert!(close(mt1, mt0, 1e-6) && close(mb1.norm(), mb0.norm(), 1e-6), "moments {mt1} {mt0} {} {}", mb1.norm(), mb0.norm());
    assert!((b.state.get(0).moment - total * state0.moment).norm() < 1e-3 * state0.moment.norm());
}

#[test]
fn rigid_translation_gives_no_force() {
    let (mut e, mut b) = pair();
    let v = Vector3::new(3.0, -1.0, 2.0);
    for _ in 0..1000 {
        for k in 0..2 {
            e.v[k] = v;
            e.x[k] += v * 1e-6;
        }
        b.compute(&e, 1e-6);
    }
    // Zero up to the rounding of the positions (a 1e-15 m stretch).
    assert!(b.state.get(0).force.norm() < KN * disc(R).0 * 1e-15);
    assert_eq!(b.state.get(0).moment.norm(), 0.0);
}

#[test]
fn swapping_the_two_elements_gives_identical_forces() {
    // Same physical pair, element order swapped in memory.
    let xa = Vector3::new(0.1e-3, -0.2e-3, 0.05e-3);
    let xb = xa + Vector3::new(1.3e-3, 1.1e-3, -0.7e-3);
    let (ra, rb) = (0.9e-3, 1.05e-3);
    let mut e1 = Elements::new(vec![xa, xb], vec![ra, rb], 8000.0, 1.0);
    let mut e2 = Elements::new(vec![xb, xa], vec![rb, ra], 8000.0, 1.0);
    let mut b1 = Bonds::from_pairs(&e1, &[(0, 1)], 1.0, KN, KS).unwrap();
    let mut b2 = Bonds::from_pairs(&e2, &[(1, 0)], 1.0, KN, KS).unwrap();
    let (vb, wb, wa) = (Vector3::new(1e-3, 4e-4, -2e-3), Vector3::new(0.3, -0.1, 0.2), Vector3::new(-0.2, 0.5, 0.1));
    for _ in 0..200 {
        e1.v[1] = vb;
        e1.w[1] = wb;
        e1.w[0] = wa;
        e2.v[0] = vb;
        e2.w[0] = wb;
        e2.w[1] = wa;
        e1.x[1] += vb * 1e-6;
        e2.x[0] += vb * 1e-6;
        b1.compute(&e1, 1e-6);
        b2.compute(&e2, 1e-6);
    }
    // Force on element b: +F in pair 1 (b is j), −F in pair 2 (b is i).
    let (f1, f2) = (b1.state.get(0).force, -b2.state.get(0).force);
    let (m1, m2) = (b1.state.get(0).moment, -b2.state.get(0).moment);
    assert!((f1 - f2).norm() <= 1e-12 * f1.norm(), "{f1} vs {f2}");
    assert!((m1 - m2).norm() <= 1e-12 * m1.norm(), "{m1} vs {m2}");
}

#[test]
fn matrix_law_with_diagonal_k_equals_scalar_law_and_couples_when_asked() {
    let (mut e1, mut b1) = pair();
    let (mut e2, mut b2) = pair();
    b2.set_matrix_with(|n0| (Matrix3::from_diagonal_element(KS) + n0 * n0.transpose() * (KN - KS), (KN, KS))).unwrap();
    let v = Vector3::new(1e-11, 2e-11, -1.5e-11);
    let w = Vector3::new(1e-9, -2e-9, 3e-9);
    drive(&mut e1, &mut b1, v, w, 100, 1.0);
    drive(&mut e2, &mut b2, v, w, 100, 1.0);
    let (f1, f2) = (b1.state.get(0).force, b2.state.get(0).force);
    assert!((f1 - f2).norm() <= 1e-9 * f1.norm(), "{f1} vs {f2}");
    assert!(close(b1.energy(&e1, 0), b2.energy(&e2, 0), 1e-6));
    // Off-diagonal coupling: normal stretch produces a t₁ shear force F_t1 = −A·K_t1,n·δ.
    let (mut e3, mut b3) = pair();
    let kc = 1e12;
    b3.set_matrix_with(|n0| {
        let t1 = matpipe::dem::bonds::perpendicular(n0);
        let mut k = Matrix3::from_diagonal_element(KS) + n0 * n0.transpose() * (KN - KS);
        k += (n0 * t1.transpose() + t1 * n0.transpose()) * kc;
        (k, (KN, KS))
    })
    .unwrap();
    let delta = 1e-10;
    drive(&mut e3, &mut b3, Vector3::new(delta / 10.0, 0.0, 0.0), Vector3::zeros(), 10, 1.0);
    let t1 = b3.matrices.as_ref().unwrap().frame[0].t1;
    let (a, _, _) = disc(R);
    assert!(close(b3.state.get(0).force.dot(&t1), -a * kc * delta, 1e-6));
}

#[test]
fn undamped_vibration_conserves_energy_over_1e5_steps() {
    // A bonded tetrahedron plus one, with random initial velocities and spins.
    let s = 2.02 * R;
    let x = vec![
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(s, 0.0, 0.0),
        Vector3::new(0.5 * s, 0.866 * s, 0.0),
        Vector3::new(0.5 * s, 0.289 * s, 0.816 * s),
        Vector3::new(0.5 * s, 0.289 * s, -0.816 * s),
    ];
    let e = Elements::new(x, vec![R, 0.95 * R, 1.05 * R, R, 0.98 * R], 8000.0, 1.0);
    let pairs = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3), (2, 3), (0, 4), (1, 4), (2, 4)];
    let b = Bonds::from_pairs(&e, &pairs, 1.0, KN, KS).unwrap();
    let mut sim = Simulation::new(e, b, SimParams { local_damping: 0.0, dt_safety: 0.2, ..SimParams::default() });
    let vs = [[1.0, -0.5, 0.2], [-0.3, 0.4, 0.1], [0.2, 0.1, -0.6], [-0.4, 0.2, 0.3], [0.5, -0.2, 0.0]];
    for k in 0..5 {
        sim.elements.v[k] = Vector3::from(vs[k]) * 1e-3;
        sim.elements.w[k] = Vector3::new(vs[k][2], vs[k][0], vs[k][1]) * 0.5;
    }
    // Remove net momentum so that the energy stays in the vibration.
    let mtot: f64 = sim.elements.mass.iter().sum();
    let p: Vector3<f64> = (0..5).map(|k| sim.elements.v[k] * sim.elements.mass[k]).sum();
    for k in 0..5 {
        sim.elements.v[k] -= p / mtot;
    }
    sim.update_dt().unwrap();
    // Energy at step t: bond energy of the state computed from x(t) (the positions
    // before the step) plus the kinetic energy from the two half-step velocities.
    let mut xprev = sim.elements.x.clone();
    let mut vprev = sim.elements.v.clone();
    let mut wprev = sim.elements.w.clone();
    let energy_after_step = |sim: &mut Simulation, xprev: &mut Vec<Vector3<f64>>, vprev: &[Vector3<f64>], wprev: &[Vector3<f64>]| -> f64 {
        let e = &sim.elements;
        let ke: f64 = (0..e.len())
            .map(|k| 0.5 * e.mass[k] * vprev[k].dot(&e.v[k]) + 0.5 * e.inertia[k] * wprev[k].dot(&e.w[k]))
            .sum();
        std::mem::swap(&mut sim.elements.x, xprev);
        let pe = sim.bond_energy();
        std::mem::swap(&mut sim.elements.x, xprev);
        ke + pe
    };
    sim.step();
    let e0 = energy_after_step(&mut sim, &mut xprev, &vprev, &wprev);
    let (mut lo, mut hi) = (e0, e0);
    for s in 0..100_000 {
        let record = s % 10 == 0;
        if record {
            xprev.clone_from(&sim.elements.x);
            vprev.clone_from(&sim.elements.v);
            wprev.clone_from(&sim.elements.w);
        }
        sim.step();
        if record {
            let en = energy_after_step(&mut sim, &mut xprev, &vprev, &wprev);
            lo = lo.min(en);
            hi = hi.max(en);
        }
    }
    let drift = (hi - lo) / e0;
    assert!(drift < 2e-3, "energy varies by {drift:e} of {e0:e} J over 1e5 steps");
    assert!(sim.bond_energy() > 0.05 * e0, "energy is exchanged with the bonds");
}

#[test]
fn p_wave_speed_in_a_bonded_bar_is_sqrt_e_over_rho() {
    // A straight chain: E = kₙ·ℓ (bond law per unit area over the spacing ℓ = 2R) and
    // ρ = m/(A·ℓ) on the bond section A = πR².
    let n = 300;
    let x: Vec<Vector3<f64>> = (0..n).map(|k| Vector3::new(2.0 * R * k as f64, 0.0, 0.0)).collect();
    let e = Elements::new(x, vec![R; n], 8000.0, 1.0);
    let pairs: Vec<(u32, u32)> = (0..n as u32 - 1).map(|k| (k, k + 1)).collect();
    let b = Bonds::from_pairs(&e, &pairs, 1.0, KN, KS).unwrap();
    let mut sim = Simulation::new(e, b, SimParams { local_damping: 0.0, dt_safety: 0.3, ..SimParams::default() });
    let u0 = 1e-9;
    let v0 = 0.05;
    sim.set_loading(Matrix3::zeros(), Vector3::zeros(), vec![Grip::moving(vec![0], Vector3::new(v0, 0.0, 0.0))]).unwrap();
    sim.update_dt().unwrap();
    let (a, _, _) = disc(R);
    let e_mod = KN * 2.0 * R;
    let rho = sim.elements.mass[0] / (a * 2.0 * R);
    let c = (e_mod / rho).sqrt();
    // Particle velocity behind the front is v0; detect the front at element 200 when its
    // speed reaches v0/2.
    let probe = 200;
    let mut t_arr = None;
    while sim.time() < 2.0 * probe as f64 * 2.0 * R / c {
        sim.step();
        if sim.elements.v[probe].x >= 0.5 * v0 {
            t_arr = Some(sim.time());
            break;
        }
    }
    let _ = u0;
    let t = t_arr.expect("front arrives");
    let dist = sim.elements.x[probe].x - sim.elements.x[0].x;
    let speed = dist / t;
    assert!((speed - c).abs() < 0.03 * c, "front speed {speed} vs sqrt(E/rho) = {c}");
}

#[test]
fn time_step_above_the_limit_is_refused_and_divergence_is_caught() {
    let (e, b) = pair();
    let mut sim = Simulation::new(e, b, SimParams::default());
    let crit = {
        sim.update_dt().unwrap();
        sim.dt_critical()
    };
    assert!((sim.dt() - 0.8 * crit).abs() < 1e-15 * crit);
    sim.params.dt = Some(1.5 * crit);
    let err = sim.run(10).unwrap_err().to_string();
    assert!(err.contains("above the critical step"), "{err}");
    sim.params.dt = Some(0.9 * crit);
    sim.run(10).unwrap();
    // Stiffen the bond 10⁴× behind the guard's back: the run must stop, not produce NaN.
    sim.params.dt = None;
    sim.update_dt().unwrap();
    sim.bonds.kn[0] *= 1e4;
    sim.bonds.ks[0] *= 1e4;
    sim.elements.v[1] = Vector3::new(1e-3, 2e-3, 0.0);
    let mut caught = false;
    for _ in 0..20_000 {
        sim.step();
        if sim.check_health().is_err() {
            caught = true;
            break;
        }
    }
    assert!(caught, "divergence detected");
}

#[test]
fn element_stiffness_breaks_tension_compression_symmetry() {
    // Fig. 40–41: with a contact stiffness as well as the bond, compression is stiffer.
    let (e, b) = pair();
    let (a, _, _) = disc(R);
    let kc = KN * a; // contact as stiff as the bond
    let mut sim = Simulation::new(e, b, SimParams { local_damping: 0.0, ..SimParams::default() });
    sim.contacts = Some(Contacts::new(ContactModel { kn: kc, ks: 0.0, friction: 0.0 }, 0.1 * R));
    let probe = |dx: f64| {
        let mut s = sim.clone();
        s.elements.x[1].x += 0.0;
        s.elements.v[1] = Vector3::new(dx / 1e-6 / 100.0, 0.0, 0.0);
        s.params.dt = Some(1e-6 * 1e-3);
        s.set_loading(Matrix3::zeros(), Vector3::zeros(), vec![Grip::moving(vec![1], Vector3::new(dx / 1e-7, 0.0, 0.0)), Grip::moving(vec![0], Vector3::zeros())]).unwrap();
        s.params.dt = Some(1e-9);
        s.run(100).unwrap();
        let f = s.bonds.state.get(0).force.x + s.contacts.as_ref().map(|c| c.force.first().map(|f| f.x).unwrap_or(0.0)).unwrap_or(0.0);
        // The forces of the last step were computed from the positions before it: 99 of
        // the 100 displacement increments.
        -f / (0.99 * dx)
    };
    let kt = probe(1e-10);
    let kcmp = probe(-1e-10);
    assert!(close(kt, KN * a, 1e-3), "tension stiffness {kt}");
    assert!(close(kcmp, KN * a + kc, 1e-3), "compression stiffness {kcmp}");
}
