//! Rotational invariance of the stiffness tensor (seed section 2.2.5.3.10, Eq. 51–54).
//!
//! Given the tensor C⁰ of an assembly whose crystal axes coincide with the assembly
//! axes, and the tensor C^Q measured on the *same* assembly after rotating the
//! stiffness functions (crystal axes Q; the seed's R⁻¹ for its Eq. 51 R), invariance
//! means C^Q = Q⊗Q⊗Q⊗Q : C⁰ ([`super::voigt::rotate`], Eq. 52 vs Eq. 53). We report
//! the largest and the mean absolute difference of the 21 constants, and, as in
//! Eq. 54, rotate C^Q back, symmetrise it and compare its C11, C12, C44 (with their
//! uncertainty metrics) with those of C⁰.

use nalgebra::{Matrix3, Matrix6};
use serde::{Deserialize, Serialize};

use super::voigt::{rotate, Uncertainty};
use crate::dem::anisotropy::Cubic;

/// The comparison of Eq. 52–54.
#[derive(Debug, Clone)]
pub struct Invariance {
    /// Q⊗Q⊗Q⊗Q : C⁰ (Eq. 52).
    pub predicted: Matrix6<f64>,
    /// C^Q as measured (Eq. 53).
    pub measured: Matrix6<f64>,
    /// Summary figures.
    pub summary: InvarianceSummary,
}

/// Summary figures of the invariance test (units of the tensors).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct InvarianceSummary {
    /// max |C^Q − predicted| over the 21 constants.
    pub max_abs_diff: f64,
    /// mean |C^Q − predicted| over the 21 constants.
    pub mean_abs_diff: f64,
    /// Cubic constants of C⁰ (Eq. 50).
    pub unrotated: Cubic,
    /// Cubic constants of C^Q rotated back (Eq. 54).
    pub back_rotated: Cubic,
    /// Uncertainty metrics of C^Q rotated back.
    pub back_uncertainty: Uncertainty,
    /// Uncertainty metrics of C⁰.
    pub unrotated_uncertainty: Uncertainty,
}

impl InvarianceSummary {
    /// |ΔC11|, |ΔC12|, |ΔC44| between Eq. 50 and Eq. 54.
    pub fn delta(&self) -> [f64; 3] {
        [
            (self.back_rotated.c11 - self.unrotated.c11).abs(),
            (self.back_rotated.c12 - self.unrotated.c12).abs(),
            (self.back_rotated.c44 - self.unrotated.c44).abs(),
        ]
    }
    /// Whether the differences are within `k` times the combined uncertainty metrics
    /// (plus an absolute floor `floor`).
    pub fn within(&self, k: f64, floor: f64) -> bool {
        let u = self.unrotated_uncertainty.max() + self.back_uncertainty.max();
        self.delta().iter().all(|d| *d <= k * u + floor)
    }
}

/// Compare `c_rot` (crystal axes `q`) with the rotated `c0`.
pub fn compare(c0: &Matrix6<f64>, c_rot: &Matrix6<f64>, q: &Matrix3<f64>) -> Invariance {
    let predicted = rotate(c0, q);
    let mut mx: f64 = 0.0;
    let mut sum = 0.0;
    for i in 0..6 {
        for j in i..6 {
            let d = (c_rot[(i, j)] - predicted[(i, j)]).abs();
            mx = mx.max(d);
            sum += d;
        }
    }
    let back = rotate(c_rot, &q.transpose());
    Invariance {
        predicted,
        measured: *c_rot,
        summary: InvarianceSummary {
            max_abs_diff: mx,
            mean_abs_diff: sum / 21.0,
            unrotated: Cubic::symmetrise(c0),
            back_rotated: Cubic::symmetrise(&back),
            back_uncertainty: Uncertainty::of(&back),
            unrotated_uncertainty: Uncertainty::of(c0),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::cubic::analytic::{model_tensor, SphereQuadrature};
    use crate::dem::anisotropy::stiffness::{seed_rotation_eq51, Family, StiffnessModel};

    #[test]
    fn eq51_rotation_of_the_mean_field_model_is_invariant() {
        let q = SphereQuadrature::new(160);
        let r = seed_rotation_eq51();
        let qrot = r.transpose(); // stiffness functions rotated by R⁻¹
        let m0 = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, 1.0).unwrap();
        let m = m0.clone().with_orientation(qrot).unwrap();
        let inv = compare(&model_tensor(&m0, &q), &model_tensor(&m, &q), &qrot);
        let c11 = inv.summary.unrotated.c11;
        assert!(inv.summary.max_abs_diff < 1e-4 * c11, "{}", inv.summary.max_abs_diff / c11);
        assert!(inv.summary.delta().iter().all(|d| *d < 1e-4 * c11));
        // the rotated tensor is far from cubic in the assembly axes (Eq. 52 has |C15| ≈ 3 GPa of 80)
        assert!(Uncertainty::of(&inv.measured).zero_terms_max > 0.01 * c11);
    }

    #[test]
    fn a_wrong_rotation_is_detected() {
        let q = SphereQuadrature::new(96);
        let r = seed_rotation_eq51();
        let m0 = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, 1.0).unwrap();
        let m = m0.clone().with_orientation(r.transpose()).unwrap();
        // compare against the rotation in the wrong sense
        let inv = compare(&model_tensor(&m0, &q), &model_tensor(&m, &q), &r);
        assert!(inv.summary.max_abs_diff > 1e-3 * inv.summary.unrotated.c11);
    }
}
