//! Voigt notation, tensor rotation and the uncertainty metrics of a fitted tensor
//! against cubic symmetry (the cubic constants themselves are the engine's
//! [`Cubic`]).
//!
//! Stress σ = (σxx, σyy, σzz, σyz, σxz, σxy); strain with *engineering* shears
//! γ = (εxx, εyy, εzz, 2εyz, 2εxz, 2εxy), so σ_α = C_αβ γ_β (Eq. 21, 45).
//! The Voigt pair of index α is (i, j) = (0,0), (1,1), (2,2), (1,2), (0,2), (0,1).

use nalgebra::{Matrix3, Matrix6, Vector6};
use serde::{Deserialize, Serialize};

use crate::dem::anisotropy::Cubic;

/// Voigt index pairs.
pub const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Voigt index of the pair (i, j).
#[inline]
pub fn voigt_index(i: usize, j: usize) -> usize {
    match (i.min(j), i.max(j)) {
        (0, 0) => 0,
        (1, 1) => 1,
        (2, 2) => 2,
        (1, 2) => 3,
        (0, 2) => 4,
        _ => 5,
    }
}

/// Stress tensor → Voigt 6-vector.
pub fn stress_to_voigt(s: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::new(s[(0, 0)], s[(1, 1)], s[(2, 2)], 0.5 * (s[(1, 2)] + s[(2, 1)]), 0.5 * (s[(0, 2)] + s[(2, 0)]), 0.5 * (s[(0, 1)] + s[(1, 0)]))
}

/// Strain tensor (symmetric part used) → Voigt 6-vector with engineering shears.
pub fn strain_to_voigt(e: &Matrix3<f64>) -> Vector6<f64> {
    Vector6::new(e[(0, 0)], e[(1, 1)], e[(2, 2)], e[(1, 2)] + e[(2, 1)], e[(0, 2)] + e[(2, 0)], e[(0, 1)] + e[(1, 0)])
}

/// Full 4th-order tensor element C_ijkl of a Voigt matrix.
#[inline]
pub fn cijkl(c: &Matrix6<f64>, i: usize, j: usize, k: usize, l: usize) -> f64 {
    c[(voigt_index(i, j), voigt_index(k, l))]
}

/// Active rotation of a stiffness tensor: C'_ijkl = Q_ia Q_jb Q_kc Q_ld C_abcd — the
/// stiffness, in the assembly frame, of a material whose crystal axes are the columns
/// of `q`.
pub fn rotate(c: &Matrix6<f64>, q: &Matrix3<f64>) -> Matrix6<f64> {
    let mut full = [[[[0.0f64; 3]; 3]; 3]; 3];
    for (a, fa) in full.iter_mut().enumerate() {
        for (b, fb) in fa.iter_mut().enumerate() {
            for (cc, fc) in fb.iter_mut().enumerate() {
                for (d, fd) in fc.iter_mut().enumerate() {
                    *fd = cijkl(c, a, b, cc, d);
                }
            }
        }
    }
    let mut out = Matrix6::zeros();
    for (al, &(i, j)) in PAIRS.iter().enumerate() {
        for (be, &(k, l)) in PAIRS.iter().enumerate() {
            let mut s = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    let qab = q[(i, a)] * q[(j, b)];
                    if qab == 0.0 {
                        continue;
                    }
                    for cc in 0..3 {
                        for d in 0..3 {
                            s += qab * q[(k, cc)] * q[(l, d)] * full[a][b][cc][d];
                        }
                    }
                }
            }
            out[(al, be)] = s;
        }
    }
    out
}

/// Uncertainty metrics of section 2.2.5.3.9: the largest deviation of each
/// cubic-equivalent group from its mean, and the mean magnitude of the twelve terms
/// that vanish for a cubic crystal (upper triangle outside the two 3×3 blocks, plus
/// the off-diagonal shear terms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// max |C_ii − C̄11|, i = 1..3.
    pub c11: f64,
    /// max |C_ij − C̄12|, i < j ≤ 3.
    pub c12: f64,
    /// max |C_ii − C̄44|, i = 4..6.
    pub c44: f64,
    /// mean |C_ij| over the terms that must vanish.
    pub zero_terms: f64,
    /// max |C_ij| over the terms that must vanish.
    pub zero_terms_max: f64,
}

impl Uncertainty {
    /// Metrics of `c` (which should be symmetric; its upper triangle is used).
    pub fn of(c: &Matrix6<f64>) -> Uncertainty {
        let s = Cubic::symmetrise(c);
        let d11 = (0..3).map(|i| (c[(i, i)] - s.c11).abs()).fold(0.0, f64::max);
        let d12 = [(0, 1), (0, 2), (1, 2)].iter().map(|&(i, j)| (c[(i, j)] - s.c12).abs()).fold(0.0, f64::max);
        let d44 = (3..6).map(|i| (c[(i, i)] - s.c44).abs()).fold(0.0, f64::max);
        let z = vanishing_terms(c);
        Uncertainty {
            c11: d11,
            c12: d12,
            c44: d44,
            zero_terms: z.iter().map(|x| x.abs()).sum::<f64>() / z.len() as f64,
            zero_terms_max: z.iter().map(|x| x.abs()).fold(0.0, f64::max),
        }
    }
    /// The largest of the four figures.
    pub fn max(&self) -> f64 {
        self.c11.max(self.c12).max(self.c44).max(self.zero_terms_max)
    }
    /// Scaled by `f`.
    pub fn scaled(&self, f: f64) -> Uncertainty {
        Uncertainty { c11: self.c11 * f, c12: self.c12 * f, c44: self.c44 * f, zero_terms: self.zero_terms * f, zero_terms_max: self.zero_terms_max * f }
    }
}

/// The twelve upper-triangle terms that vanish for a cubic crystal in its axes.
pub fn vanishing_terms(c: &Matrix6<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(12);
    for i in 0..6 {
        for j in (i + 1)..6 {
            let in_normal_block = i < 3 && j < 3;
            if !in_normal_block {
                v.push(c[(i, j)]);
            }
        }
    }
    v
}

/// Format a 6×6 matrix as rows of strings with `dec` decimals (for reports).
pub fn rows_str(c: &Matrix6<f64>, scale: f64, dec: usize) -> Vec<Vec<String>> {
    (0..6).map(|i| (0..6).map(|j| format!("{:.*}", dec, c[(i, j)] * scale)).collect()).collect()
}

/// A 6×6 matrix as nested `Vec`s (JSON output).
pub fn to_nested(c: &Matrix6<f64>, scale: f64) -> Vec<Vec<f64>> {
    (0..6).map(|i| (0..6).map(|j| c[(i, j)] * scale).collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::anisotropy::stiffness::rotation_xyz;

    #[test]
    fn isotropic_tensor_is_rotation_invariant_and_cubic_is_not() {
        let iso = Cubic { c11: 3.0, c12: 1.0, c44: 1.0 }.matrix();
        let q = rotation_xyz(0.4, 1.0, -0.3);
        assert!((rotate(&iso, &q) - iso).abs().max() < 1e-12);
        let ni = Cubic { c11: 246.5, c12: 147.3, c44: 124.7 }.matrix();
        let r = rotate(&ni, &q);
        assert!((r - ni).abs().max() > 1.0);
        // rotating back recovers it; the invariants C11+C22+C33+2(C12+C13+C23) are kept
        assert!((rotate(&r, &q.transpose()) - ni).abs().max() < 1e-9);
        let inv = |c: &Matrix6<f64>| c[(0, 0)] + c[(1, 1)] + c[(2, 2)] + 2.0 * (c[(0, 1)] + c[(0, 2)] + c[(1, 2)]);
        assert!((inv(&r) - inv(&ni)).abs() < 1e-9);
    }

    #[test]
    fn ninety_degree_rotation_about_a_cube_axis_keeps_a_cubic_tensor() {
        let ni = Cubic { c11: 246.5, c12: 147.3, c44: 124.7 }.matrix();
        let q = rotation_xyz(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((rotate(&ni, &q) - ni).abs().max() < 1e-9);
    }

    #[test]
    fn uniaxial_stiffness_along_111_for_z_gt_1() {
        // E⟨111⟩ > E⟨100⟩ when Z > 1: check through the rotated compliance.
        let ni = Cubic { c11: 246.5, c12: 147.3, c44: 124.7 }.matrix();
        let e100 = 1.0 / ni.try_inverse().unwrap()[(0, 0)];
        // rotate so that [111] becomes x
        let a = nalgebra::Vector3::new(1.0, 1.0, 1.0).normalize();
        let b = nalgebra::Vector3::new(1.0, -1.0, 0.0).normalize();
        let c = a.cross(&b);
        let q = Matrix3::from_rows(&[a.transpose(), b.transpose(), c.transpose()]);
        let e111 = 1.0 / rotate(&ni, &q).try_inverse().unwrap()[(0, 0)];
        // Ni: E100 ≈ 136 GPa, E111 ≈ 303 GPa
        assert!((e100 - 136.0).abs() < 3.0 && (e111 - 303.0).abs() < 5.0, "{e100} {e111}");
    }

    #[test]
    fn eq49_uncertainties_match_the_seed() {
        // The seed's Eq. 49 tensor gives C11, C12 spread ≈ 0.3–0.5 GPa, C44 ≈ 0.1, zero terms ≈ 0.15.
        let c = Matrix6::from_row_slice(&[
            75.5, 30.4, 30.4, 0.05, -0.3, 0.4, 30.4, 76.3, 30.9, 0.2, 0.05, 0.2, 30.4, 30.9, 76.1, 0.2, 0.05, 0.0, 0.05,
            0.2, 0.2, 28.7, 0.0, 0.05, -0.3, 0.05, 0.05, 0.0, 28.5, 0.05, 0.4, 0.2, 0.0, 0.05, 0.05, 28.6,
        ]);
        let s = Cubic::symmetrise(&c);
        assert!((s.c11 - 76.0).abs() < 0.05 && (s.c12 - 30.6).abs() < 0.05 && (s.c44 - 28.6).abs() < 0.05, "{s:?}");
        let u = Uncertainty::of(&c);
        assert!(u.c11 <= 0.5 && u.c12 <= 0.35 && (u.c44 - 0.1).abs() < 0.01 + 1e-9, "{u:?}");
        assert!((u.zero_terms - 0.15).abs() < 0.03, "{u:?}");
    }
}
