//! Isotropic elastic checks of a bonded assembly (seed §2.2.4.4, Figure 43).
//!
//! A uniaxial test along `axis`: the two faces normal to it are grips driven by
//! `L = ε̇·e_a⊗e_a` with the lateral motion free (uniaxial stress), the other faces
//! are free surfaces. After loading to `strain` the grips are held and the assembly
//! relaxes (local damping); then
//!
//! ```text
//!     E = σ_aa / ε_aa,        ν = −½(ε_bb + ε_cc) / ε_aa
//! ```
//!
//! with σ the Love–Weber stress of the whole assembly, ε_aa the grips' strain and the
//! lateral strains from the least-squares displacement gradient of the interior
//! elements (farther than 2R̄ from the grip faces).
//!
//! Two ways to set the loading:
//!
//! - [`uniaxial`]: a number of loading steps at the automatic time step, so the strain
//!   rate is set per step (ε̇ = ε/(n·Δt)). Since Δt ∝ 1/√k, scaling every bond
//!   stiffness by c scales the rate by √c and the whole run is the same in
//!   dimensionless time: E ∝ k then holds whatever the rate, and comparing two
//!   stiffnesses this way tests nothing.
//! - [`uniaxial_timed`]: a physical strain rate (1/s) and time step (s), the same for
//!   any stiffness. Then a stiffer assembly is loaded more slowly relative to its own
//!   dynamics and a softer one faster, and E(c·k) = c·E(k) holds only when both are
//!   quasi-static and linear. Read E at the end of loading (`hold_steps` = 0) for such
//!   a comparison: holding relaxes the assembly to its static state whatever the rate.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::assembly::Assembly;
use super::loading;
use super::sim::{displacement_gradient, Simulation};
use crate::error::{Error, Result};

/// Result of a uniaxial test.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Uniaxial {
    /// Applied axial strain (grips), signed.
    pub strain: f64,
    /// Axial Love–Weber stress, Pa.
    pub stress_pa: f64,
    /// Young's modulus, Pa.
    pub e_pa: f64,
    /// Poisson ratio.
    pub nu: f64,
    /// Largest inertial number during loading.
    pub inertial_number: f64,
    /// Steps run.
    pub steps: u64,
    /// (strain, stress Pa) samples during loading and holding.
    pub curve: Vec<(f64, f64)>,
}

/// Run a uniaxial test on a copy of `asm` (see the module docs): `load_steps` steps
/// to `strain` at the automatic time step, then `hold_steps` steps held.
pub fn uniaxial(asm: &Assembly, axis: usize, strain: f64, load_steps: u64, hold_steps: u64) -> Result<Uniaxial> {
    if axis > 2 || strain == 0.0 || !strain.is_finite() || load_steps == 0 {
        return Err(Error::invalid("uniaxial test", format!("axis {axis}, strain {strain}, {load_steps} steps")));
    }
    let mut sim = asm.sim.clone();
    sim.update_dt()?;
    let rate = strain / (load_steps as f64 * sim.dt());
    run(asm, sim, axis, rate, load_steps, hold_steps)
}

/// Run a uniaxial test on a copy of `asm` at a physical loading: the strain rate
/// `|rate_per_s|` (1/s, in the direction of `strain`) until `strain` is reached, with
/// the time step `dt_s` (s), then `hold_steps` steps held at the same step. A `dt_s`
/// above the assembly's critical step is refused (see the module docs for why
/// comparisons across stiffnesses need this variant).
pub fn uniaxial_timed(asm: &Assembly, axis: usize, strain: f64, rate_per_s: f64, dt_s: f64, hold_steps: u64) -> Result<Uniaxial> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if axis > 2 || strain == 0.0 || !strain.is_finite() || !ok(rate_per_s.abs()) || !ok(dt_s) {
        return Err(Error::invalid("uniaxial test", format!("axis {axis}, strain {strain}, rate {rate_per_s} /s, Δt {dt_s} s")));
    }
    let rate = rate_per_s.abs().copysign(strain);
    let n = (strain / (rate * dt_s)).round();
    if !(1.0..=1e9).contains(&n) {
        return Err(Error::invalid(
            "uniaxial test",
            format!("strain {strain} at {rate_per_s} /s and Δt = {dt_s:.3e} s takes {n} steps: expected 1 to 10⁹"),
        ));
    }
    let mut sim = asm.sim.clone();
    sim.params.dt = Some(dt_s);
    sim.params.reduce_dt = false;
    sim.update_dt()?;
    run(asm, sim, axis, rate, n as u64, hold_steps)
}

/// Load `sim` (a copy of `asm`'s, its time step chosen) along `axis` at `rate` for
/// `load_steps`, hold for `hold_steps`, and measure.
fn run(asm: &Assembly, mut sim: Simulation, axis: usize, rate: f64, load_steps: u64, hold_steps: u64) -> Result<Uniaxial> {
    let x0 = sim.elements.x.clone();
    sim.set_loading(loading::uniaxial(axis, rate), asm.centre(), asm.axial_grips(axis, true))?;
    let mut curve = vec![(0.0, 0.0)];
    let mut inertial: f64 = 0.0;
    let every = (load_steps / 20).max(1);
    sim.run_with(load_steps, every, |s| {
        let st = s.stress();
        curve.push((s.grip_strain()[(axis, axis)], st[(axis, axis)]));
        if let Some(i) = s.inertial_number() {
            inertial = inertial.max(i);
        }
        Ok(())
    })?;
    sim.set_velocity_gradient(Matrix3::zeros());
    let every = (hold_steps / 10).max(1);
    sim.run_with(hold_steps, every, |s| {
        curve.push((s.grip_strain()[(axis, axis)], s.stress()[(axis, axis)]));
        Ok(())
    })?;
    let eps = sim.grip_strain()[(axis, axis)];
    let sig = sim.stress()[(axis, axis)];
    let rbar = sim.elements.mean_radius();
    let (lo, hi) = (asm.lo[axis] + 2.0 * rbar, asm.hi[axis] - 2.0 * rbar);
    let pts: Vec<(Vector3<f64>, Vector3<f64>)> = (0..sim.elements.len())
        .filter(|&k| x0[k][axis] > lo && x0[k][axis] < hi)
        .map(|k| (x0[k], sim.elements.x[k] - x0[k]))
        .collect();
    let h = displacement_gradient(&pts).ok_or_else(|| Error::numerical("uniaxial test", "interior elements do not span 3-D"))?;
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let nu = -0.5 * (h[(b, b)] + h[(c, c)]) / eps;
    let e_pa = sig / eps;
    crate::error::ensure_finite("uniaxial test", "Young's modulus", e_pa)?;
    Ok(Uniaxial { strain: eps, stress_pa: sig, e_pa, nu, inertial_number: inertial, steps: sim.steps(), curve })
}
