//! Grip elements driven by a prescribed homogeneous velocity field.
//!
//! A grip is a set of elements whose velocity components along its *fixed* axes are
//! prescribed by the field
//!
//! ```text
//!     v(x) = L·(x − x_c)
//! ```
//!
//! (`L` any 3×3 velocity gradient, `x_c` the centre of the assembly), while the other
//! components move freely under the bond forces ("laterally free"). Angular velocity
//! is, by default, prescribed too, as the spin of the field, `ω = axial((L − Lᵀ)/2)`.
//! The seed's strain paths are special cases: uniaxial `L = −γ̇·e_a⊗e_a` (Eq. 37–39),
//! shear `L = γ̇·(e_a⊗e_b + e_b⊗e_a)` (Eq. 40–42), combined paths such as Eq. 48.

use nalgebra::{Matrix3, Vector3};

/// Bit of [`Grip::mask`] prescribing the angular velocity.
pub const FIX_ROTATION: u8 = 8;
/// Bit of [`Grip::mask`]: the grip moves with its own constant velocity instead of the field.
pub const OWN_VELOCITY: u8 = 16;

/// A set of grip elements and which velocity components are prescribed.
#[derive(Debug, Clone, PartialEq)]
pub struct Grip {
    /// Element indices (current order of the simulation).
    pub elements: Vec<u32>,
    /// Prescribed translational axes (x, y, z); the others are free.
    pub fixed: [bool; 3],
    /// Prescribe the angular velocity (spin of the field) as well.
    pub fix_rotation: bool,
    /// A constant velocity (m/s) for the prescribed axes instead of the field `L·(x − x_c)`
    /// (e.g. a fixed base: zero; a pulled top layer).
    pub velocity: Option<Vector3<f64>>,
}

impl Grip {
    /// Grip with all three translational axes and the rotation prescribed.
    pub fn fixed(elements: Vec<u32>) -> Self {
        Grip { elements, fixed: [true; 3], fix_rotation: true, velocity: None }
    }

    /// Grip moving with the constant velocity `v` (all axes and the rotation prescribed;
    /// the angular velocity is then zero).
    pub fn moving(elements: Vec<u32>, v: Vector3<f64>) -> Self {
        Grip { elements, fixed: [true; 3], fix_rotation: true, velocity: Some(v) }
    }

    /// Grip with only `axis` prescribed (laterally free), rotation prescribed.
    pub fn axial(elements: Vec<u32>, axis: usize) -> Self {
        let mut fixed = [false; 3];
        fixed[axis] = true;
        Grip { elements, fixed, fix_rotation: true, velocity: None }
    }

    /// Bit mask of the prescribed components (bits 0–2 axes, bit 3 rotation).
    pub fn mask(&self) -> u8 {
        let mut m = 0u8;
        for a in 0..3 {
            if self.fixed[a] {
                m |= 1 << a;
            }
        }
        if self.fix_rotation {
            m |= FIX_ROTATION;
        }
        if self.velocity.is_some() {
            m |= OWN_VELOCITY;
        }
        m
    }
}

/// Velocity gradient of uniaxial straining along `axis` at rate `rate` (1/s,
/// positive in tension): `L = rate·e_a⊗e_a` (seed Eq. 37–39 have rate = −γ̇).
pub fn uniaxial(axis: usize, rate: f64) -> Matrix3<f64> {
    let mut l = Matrix3::zeros();
    l[(axis, axis)] = rate;
    l
}

/// Velocity gradient of the seed's shear paths (Eq. 40–42, e.g. `v = γ̇·[0, z, y]`):
/// `L_ab = L_ba = rate` (1/s), i.e. a tensor shear-strain rate `rate` and an
/// engineering shear-strain rate `2·rate`.
pub fn shear(a: usize, b: usize, rate: f64) -> Matrix3<f64> {
    let mut l = Matrix3::zeros();
    l[(a, b)] = rate;
    l[(b, a)] = rate;
    l
}

/// Spin vector of a velocity gradient, `axial((L − Lᵀ)/2)`.
pub fn spin_of(l: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(0.5 * (l[(2, 1)] - l[(1, 2)]), 0.5 * (l[(0, 2)] - l[(2, 0)]), 0.5 * (l[(1, 0)] - l[(0, 1)]))
}
