//! Unit quaternions for rotations.
//!
//! A quaternion `q = (w, x, y, z) = (cos θ/2, n sin θ/2)` is the rotation by θ about
//! the unit axis `n`. It acts on a vector by `v' = q v q*` (active rotation) and
//! composes as `(p ⊗ q) v = p (q v)`. The matrix of `q` is
//!
//! ```text
//! R = [ 1−2(y²+z²)  2(xy−wz)    2(xz+wy)  ]
//!     [ 2(xy+wz)    1−2(x²+z²)  2(yz−wx)  ]
//!     [ 2(xz−wy)    2(yz+wx)    1−2(x²+y²) ]
//! ```
//!
//! `q` and `−q` are the same rotation; angles are taken as `θ = 2 acos |w|` ∈ [0, π].

use rand::Rng;

/// A (unit) quaternion `w + x i + y j + z k`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Quat {
    pub w: f64,
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };

    /// From components (not normalised).
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quat { w, x, y, z }
    }

    /// Rotation by `angle` (rad) about `axis` (any non-zero length).
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Self {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if n == 0.0 {
            return Quat::IDENTITY;
        }
        let (s, c) = (0.5 * angle).sin_cos();
        Quat::new(c, s * axis[0] / n, s * axis[1] / n, s * axis[2] / n)
    }

    /// Hamilton product `self ⊗ o`.
    #[inline]
    pub fn mul(&self, o: &Quat) -> Quat {
        Quat {
            w: self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            x: self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            y: self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            z: self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        }
    }

    /// Conjugate (the inverse of a unit quaternion).
    #[inline]
    pub fn conj(&self) -> Quat {
        Quat::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Four-dimensional dot product.
    #[inline]
    pub fn dot(&self, o: &Quat) -> f64 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Euclidean norm.
    pub fn norm(&self) -> f64 {
        self.dot(self).sqrt()
    }

    /// Unit quaternion in the same direction (identity for a zero quaternion).
    pub fn normalize(&self) -> Quat {
        let n = self.norm();
        if n == 0.0 || !n.is_finite() {
            Quat::IDENTITY
        } else {
            Quat::new(self.w / n, self.x / n, self.y / n, self.z / n)
        }
    }

    /// Representative with `w ≥ 0`.
    pub fn positive(&self) -> Quat {
        if self.w < 0.0 {
            Quat::new(-self.w, -self.x, -self.y, -self.z)
        } else {
            *self
        }
    }

    /// Rotation angle θ = 2 acos|w| ∈ [0, π] (rad).
    #[inline]
    pub fn angle(&self) -> f64 {
        2.0 * self.w.abs().min(1.0).acos()
    }

    /// Unit rotation axis (for `w ≥ 0`); `[0, 0, 1]` for the identity.
    pub fn axis(&self) -> [f64; 3] {
        let p = self.positive();
        let s = (p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
        if s < 1e-12 {
            [0.0, 0.0, 1.0]
        } else {
            [p.x / s, p.y / s, p.z / s]
        }
    }

    /// Rotate a vector: `q v q*`.
    #[inline]
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let m = self.matrix();
        [
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ]
    }

    /// Rotation matrix (see the module docs).
    #[inline]
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let Quat { w, x, y, z } = *self;
        [
            [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
        ]
    }

    /// Uniformly distributed random rotation (Shoemake 1992, "Uniform random rotations").
    pub fn random<R: Rng + ?Sized>(rng: &mut R) -> Quat {
        let u1: f64 = rng.gen();
        let u2: f64 = rng.gen::<f64>() * std::f64::consts::TAU;
        let u3: f64 = rng.gen::<f64>() * std::f64::consts::TAU;
        let a = (1.0 - u1).sqrt();
        let b = u1.sqrt();
        Quat::new(a * u2.sin(), a * u2.cos(), b * u3.sin(), b * u3.cos()).positive()
    }

    /// All components finite?
    pub fn is_finite(&self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn composition_matches_matrix_product() {
        let p = Quat::from_axis_angle([1.0, 2.0, 3.0], 0.7);
        let q = Quat::from_axis_angle([-1.0, 0.5, 0.2], 1.9);
        let v = [0.3, -0.4, 0.9];
        let a = p.mul(&q).rotate(v);
        let b = p.rotate(q.rotate(v));
        for i in 0..3 {
            assert!((a[i] - b[i]).abs() < 1e-12);
        }
        let r = Quat::from_axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2).rotate([1.0, 0.0, 0.0]);
        assert!((r[1] - 1.0).abs() < 1e-12 && r[0].abs() < 1e-12);
    }

    #[test]
    fn angle_and_axis_roundtrip() {
        let q = Quat::from_axis_angle([1.0, 1.0, 1.0], 1.0471975511965976);
        assert!((q.angle() - 1.0471975511965976).abs() < 1e-12);
        let a = q.conj().conj().axis();
        assert!((a[0] - 1.0 / 3f64.sqrt()).abs() < 1e-12);
    }
}
