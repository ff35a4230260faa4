//! Spherical elements, stored as a structure of arrays.
//!
//! Each element has a centre `x`, a velocity `v`, an angular velocity `w`, a radius
//! `R`, a mass `m = ρ·(4/3)πR³·s` (density ρ, mass-scaling factor `s`, seed §2.2.4.2)
//! and the moment of inertia of a solid sphere (seed Eq. 6):
//!
//! ```text
//!     I = (2/5)·m·R²
//! ```
//!
//! Every quantity is its own `Vec` so that the step loops stream only what they use.
//! `id` keeps each element's original index when the arrays are re-ordered along a
//! space-filling curve ([`crate::dem::neighbor::morton_order`]).

use nalgebra::Vector3;

/// Spherical elements (SI units: m, m/s, rad/s, kg, kg·m²).
#[derive(Debug, Clone, Default)]
pub struct Elements {
    /// Centres, m.
    pub x: Vec<Vector3<f64>>,
    /// Velocities, m/s (in the centred-difference integrator: at the half step t − Δt/2).
    pub v: Vec<Vector3<f64>>,
    /// Angular velocities, rad/s (half step, as `v`).
    pub w: Vec<Vector3<f64>>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Masses (mass scaling included), kg.
    pub mass: Vec<f64>,
    /// Moments of inertia (2/5)·m·R² (mass scaling included), kg·m².
    pub inertia: Vec<f64>,
    /// Original index of each element (stable across re-ordering).
    pub id: Vec<u32>,
    /// Material density ρ, kg/m³.
    pub density: f64,
    /// Mass-scaling factor applied to every mass and inertia (1 = none).
    pub mass_scale: f64,
}

impl Elements {
    /// Elements at rest at centres `x` with radii `radius`, density `density` (kg/m³)
    /// and mass-scaling factor `mass_scale`.
    pub fn new(x: Vec<Vector3<f64>>, radius: Vec<f64>, density: f64, mass_scale: f64) -> Self {
        let n = x.len();
        assert_eq!(n, radius.len(), "one radius per element");
        let mut e = Elements {
            x,
            v: vec![Vector3::zeros(); n],
            w: vec![Vector3::zeros(); n],
            radius,
            mass: vec![0.0; n],
            inertia: vec![0.0; n],
            id: (0..n as u32).collect(),
            density,
            mass_scale,
        };
        e.update_masses();
        e
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// `true` when there is no element.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Recompute masses and inertias from radii, density and mass scaling (Eq. 6).
    pub fn update_masses(&mut self) {
        let c = self.density * self.mass_scale * 4.0 / 3.0 * std::f64::consts::PI;
        for k in 0..self.len() {
            let r = self.radius[k];
            self.mass[k] = c * r * r * r;
            self.inertia[k] = 0.4 * self.mass[k] * r * r;
        }
    }

    /// Solid volume Σ (4/3)πR³ (overlaps not removed), m³.
    pub fn solid_volume(&self) -> f64 {
        self.radius.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum()
    }

    /// Mean radius R̄, m.
    pub fn mean_radius(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        self.radius.iter().sum::<f64>() / self.len() as f64
    }

    /// Kinetic energy Σ ½m|v|² + ½I|ω|² of the stored (half-step) velocities, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|k| 0.5 * self.mass[k] * self.v[k].norm_squared() + 0.5 * self.inertia[k] * self.w[k].norm_squared())
            .sum()
    }

    /// Axis-aligned bounding box of the spheres (min, max), m.
    pub fn bounds(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for (x, r) in self.x.iter().zip(&self.radius) {
            for a in 0..3 {
                lo[a] = lo[a].min(x[a] - r);
                hi[a] = hi[a].max(x[a] + r);
            }
        }
        (lo, hi)
    }

    /// Apply the permutation `perm` (new index k holds old element `perm[k]`).
    pub fn permute(&mut self, perm: &[u32]) {
        fn p<T: Clone>(v: &[T], perm: &[u32]) -> Vec<T> {
            perm.iter().map(|&o| v[o as usize].clone()).collect()
        }
        self.x = p(&self.x, perm);
        self.v = p(&self.v, perm);
        self.w = p(&self.w, perm);
        self.radius = p(&self.radius, perm);
        self.mass = p(&self.mass, perm);
        self.inertia = p(&self.inertia, perm);
        self.id = p(&self.id, perm);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_mass_and_inertia_follow_eq6() {
        let e = Elements::new(vec![Vector3::zeros()], vec![0.5], 8000.0, 10.0);
        let m = 8000.0 * 10.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.125;
        assert!((e.mass[0] - m).abs() < 1e-9 * m);
        assert!((e.inertia[0] - 0.4 * m * 0.25).abs() < 1e-9 * m);
    }
}
