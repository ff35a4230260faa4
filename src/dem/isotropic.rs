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

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::assembly::Assembly;
use super::loading;
use super::sim::displacement_gradient;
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

/// Run a uniaxial test on a copy of `asm` (see the module docs).
pub fn uniaxial(asm: &Assembly, axis: usize, strain: f64, load_steps: u64, hold_steps: u64) -> Result<Uniaxial> {
    if axis > 2 || strain == 0.0 || !strain.is_finite() || load_steps == 0 {
        return Err(Error::invalid("uniaxial test", format!("axis {axis}, strain {strain}, {load_steps} steps")));
    }
    let mut sim = asm.sim.clone();
    let x0 = sim.elements.x.clone();
    sim.update_dt()?;
    let rate = strain / (load_steps as f64 * sim.dt());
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
