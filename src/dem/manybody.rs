//! Many-body terms: interactions that are not a sum over independent pairs (for
//! example a volumetric term that depends on each element's bonds together).
//!
//! A term implements [`ManyBody`]; the simulation calls it once per step after the
//! bonds, contacts and pair forces, with a zeroed per-element load buffer that the
//! element pass then gathers (after the pair forces, before the walls). The term also
//! reports its contribution to the Love–Weber stress moment, to the energy and to the
//! element stiffness used by the time-step guard, so the same checks hold for it as
//! for the built-in lists. It must give the same bits for any number of threads
//! (fixed chunks, no atomics: [`super::par`]).

use nalgebra::{Matrix3, Vector3};

use super::bonds::Bonds;
use super::elements::Elements;

/// A per-element many-body term.
pub trait ManyBody: Send + Sync + std::fmt::Debug {
    /// Name, for diagnostics.
    fn name(&self) -> &str;

    /// Add this term's force and torque on every element (N, N·m: `[Fx, Fy, Fz, Tx, Ty,
    /// Tz]`) to `loads`, for the current positions.
    fn compute(&mut self, e: &Elements, bonds: &Bonds, loads: &mut [[f64; 6]]);

    /// Its stress moment `Σ −sym(F ⊗ d)` (N·m), as the bonds' in
    /// [`super::sim::Simulation::stress_moment`].
    fn stress_moment(&self, e: &Elements, bonds: &Bonds) -> Matrix3<f64>;

    /// When the term is a sum of central forces along the bonds (as the volumetric
    /// term): the force on each bond's `j` end of the last [`ManyBody::compute`], N,
    /// indexed like the bonds, so that a stress over a subset of bonds (measurement
    /// spheres, blocks) can include it. `None` (the default) for any other term.
    fn bond_forces(&self) -> Option<&[Vector3<f64>]> {
        None
    }

    /// Its energy, J.
    fn energy(&self, e: &Elements, bonds: &Bonds) -> f64;

    /// Add its translational (N/m) and rotational (N·m/rad) stiffness on each element
    /// to `k` (for the critical time step).
    fn stiffness(&self, e: &Elements, bonds: &Bonds, k: &mut [(f64, f64)]);

    /// A boxed copy (a simulation is `Clone`).
    fn clone_box(&self) -> Box<dyn ManyBody>;
}

impl Clone for Box<dyn ManyBody> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}
