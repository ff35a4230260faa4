//! A cubic single crystal: derived moduli, polycrystal averages, directional Young's
//! modulus and mechanical stability.
//!
//! With C₁₁, C₁₂, C₄₄ (Pa):
//!
//! ```text
//!   B   = (C₁₁ + 2C₁₂)/3                  (seed Eq. 9)
//!   C′  = (C₁₁ − C₁₂)/2                   (seed Eq. 10)
//!   A   = 2C₄₄/(C₁₁ − C₁₂)                Zener anisotropy ratio
//!   ν₁₀₀ = C₁₂/(C₁₁ + C₁₂)                contraction along ⟨010⟩ under stress along ⟨100⟩
//! ```
//!
//! Polycrystal averages (Figure 38): the bulk modulus is the same in all three,
//!
//! ```text
//!   G_V = (C₁₁ − C₁₂ + 3C₄₄)/5                                  (Voigt, upper bound)
//!   G_R = 5(C₁₁ − C₁₂)C₄₄ / [4C₄₄ + 3(C₁₁ − C₁₂)]               (Reuss, lower bound)
//!   G_H = (G_V + G_R)/2                                          (Hill)
//!   E = 9BG/(3B + G),  ν = (3B − 2G)/[2(3B + G)] .
//! ```
//!
//! Directional Young's modulus along the unit vector n:
//!
//! ```text
//!   1/E(n) = S₁₁ − 2 S₀ (n₁²n₂² + n₂²n₃² + n₃²n₁²),   S₀ = S₁₁ − S₁₂ − S₄₄/2,
//! ```
//!
//! with S₁₁ = (C₁₁ + C₁₂)/[(C₁₁ − C₁₂)(C₁₁ + 2C₁₂)], S₁₂ = −C₁₂/[(C₁₁ − C₁₂)(C₁₁ + 2C₁₂)],
//! S₄₄ = 1/C₄₄; its extremes lie along ⟨100⟩ and ⟨111⟩.
//!
//! Stability: the Born criteria for cubic crystals, C₁₁ − C₁₂ > 0, C₁₁ + 2C₁₂ > 0,
//! C₄₄ > 0, are equivalent to a positive-definite 6×6 stiffness in Mandel notation
//! (σ = [σ₁, σ₂, σ₃, √2σ₂₃, √2σ₁₃, √2σ₁₂]), whose eigenvalues are C₁₁ + 2C₁₂ (once),
//! C₁₁ − C₁₂ (twice) and 2C₄₄ (three times).

use nalgebra::{Matrix6, SymmetricEigen};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Cubic stiffness, Pa.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cubic {
    /// C₁₁, Pa.
    pub c11: f64,
    /// C₁₂, Pa.
    pub c12: f64,
    /// C₄₄, Pa.
    pub c44: f64,
}

/// Extremes of the directional Young's modulus.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct YoungExtremes {
    /// Smallest E, Pa.
    pub e_min: f64,
    /// Its direction (unit vector).
    pub dir_min: [f64; 3],
    /// Largest E, Pa.
    pub e_max: f64,
    /// Its direction (unit vector).
    pub dir_max: [f64; 3],
}

/// One Born criterion and whether it holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BornCriterion {
    /// The inequality, e.g. "C11 − C12 > 0".
    pub name: String,
    /// Its left-hand side, Pa.
    pub value: f64,
    /// Holds.
    pub ok: bool,
}

impl Cubic {
    /// Checked constructor: the constants must be finite.
    pub fn new(c11: f64, c12: f64, c44: f64) -> Result<Cubic> {
        for (n, v) in [("C11", c11), ("C12", c12), ("C44", c44)] {
            if !v.is_finite() {
                return Err(Error::invalid(n, format!("{v} is not a finite stiffness")));
            }
        }
        Ok(Cubic { c11, c12, c44 })
    }
    /// From values in GPa.
    pub fn from_gpa(c11: f64, c12: f64, c44: f64) -> Result<Cubic> {
        Self::new(c11 * 1e9, c12 * 1e9, c44 * 1e9)
    }
    /// Zener anisotropy ratio 2C₄₄/(C₁₁ − C₁₂).
    pub fn zener(&self) -> f64 {
        2.0 * self.c44 / (self.c11 - self.c12)
    }
    /// Tetragonal shear modulus C′ = (C₁₁ − C₁₂)/2 (Eq. 10), Pa.
    pub fn cprime(&self) -> f64 {
        0.5 * (self.c11 - self.c12)
    }
    /// Bulk modulus (C₁₁ + 2C₁₂)/3 (Eq. 9), Pa.
    pub fn bulk(&self) -> f64 {
        (self.c11 + 2.0 * self.c12) / 3.0
    }
    /// ⟨100⟩ Poisson ratio C₁₂/(C₁₁ + C₁₂).
    pub fn poisson_100(&self) -> f64 {
        self.c12 / (self.c11 + self.c12)
    }
    /// Compliances (S₁₁, S₁₂, S₄₄), 1/Pa.
    pub fn compliance(&self) -> (f64, f64, f64) {
        let d = (self.c11 - self.c12) * (self.c11 + 2.0 * self.c12);
        ((self.c11 + self.c12) / d, -self.c12 / d, 1.0 / self.c44)
    }
    fn iso(b: f64, g: f64) -> (f64, f64, f64) {
        (9.0 * b * g / (3.0 * b + g), g, (3.0 * b - 2.0 * g) / (2.0 * (3.0 * b + g)))
    }
    /// Voigt shear modulus, Pa.
    pub fn g_voigt(&self) -> f64 {
        (self.c11 - self.c12 + 3.0 * self.c44) / 5.0
    }
    /// Reuss shear modulus, Pa.
    pub fn g_reuss(&self) -> f64 {
        let d = self.c11 - self.c12;
        5.0 * d * self.c44 / (4.0 * self.c44 + 3.0 * d)
    }
    /// Voigt polycrystal (E, G, ν), Pa.
    pub fn voigt(&self) -> (f64, f64, f64) {
        Self::iso(self.bulk(), self.g_voigt())
    }
    /// Reuss polycrystal (E, G, ν), Pa.
    pub fn reuss(&self) -> (f64, f64, f64) {
        Self::iso(self.bulk(), self.g_reuss())
    }
    /// Hill polycrystal (E, G, ν), Pa.
    pub fn hill(&self) -> (f64, f64, f64) {
        Self::iso(self.bulk(), 0.5 * (self.g_voigt() + self.g_reuss()))
    }
    /// Young's modulus along `dir` (need not be normalised), Pa.
    pub fn young_direction(&self, dir: [f64; 3]) -> Result<f64> {
        let n2 = dir.iter().map(|x| x * x).sum::<f64>();
        if !(n2 > 0.0) || !n2.is_finite() {
            return Err(Error::invalid("dir", format!("{dir:?} is not a direction")));
        }
        let l: Vec<f64> = dir.iter().map(|x| x * x / n2).collect();
        let j = l[0] * l[1] + l[1] * l[2] + l[2] * l[0];
        let (s11, s12, s44) = self.compliance();
        let s0 = s11 - s12 - 0.5 * s44;
        let inv = s11 - 2.0 * s0 * j;
        if !(inv > 0.0) {
            return Err(Error::numerical("directional Young's modulus", format!("1/E = {inv:e} ≤ 0 along {dir:?}: unstable stiffness")));
        }
        Ok(1.0 / inv)
    }
    /// Smallest and largest directional Young's modulus (along ⟨100⟩ and ⟨111⟩).
    pub fn young_min_max(&self) -> Result<YoungExtremes> {
        let d100 = [1.0, 0.0, 0.0];
        let s = 1.0 / 3f64.sqrt();
        let d111 = [s, s, s];
        let e100 = self.young_direction(d100)?;
        let e111 = self.young_direction(d111)?;
        Ok(if e100 <= e111 {
            YoungExtremes { e_min: e100, dir_min: d100, e_max: e111, dir_max: d111 }
        } else {
            YoungExtremes { e_min: e111, dir_min: d111, e_max: e100, dir_max: d100 }
        })
    }
    /// 6×6 stiffness in Mandel notation, Pa.
    pub fn mandel(&self) -> [[f64; 6]; 6] {
        let mut m = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = if i == j { self.c11 } else { self.c12 };
            }
            m[i + 3][i + 3] = 2.0 * self.c44;
        }
        m
    }
    /// Eigenvalues of [`Cubic::mandel`], ascending, Pa.
    pub fn eigenvalues_mandel(&self) -> [f64; 6] {
        let m = self.mandel();
        let mat = Matrix6::from_fn(|i, j| m[i][j]);
        let e = SymmetricEigen::new(mat).eigenvalues;
        let mut v: [f64; 6] = [0.0; 6];
        for (k, x) in e.iter().enumerate() {
            v[k] = *x;
        }
        v.sort_by(f64::total_cmp);
        v
    }
    /// The three Born criteria.
    pub fn born_criteria(&self) -> Vec<BornCriterion> {
        [("C11 − C12 > 0", self.c11 - self.c12), ("C11 + 2C12 > 0", self.c11 + 2.0 * self.c12), ("C44 > 0", self.c44)]
            .iter()
            .map(|(n, v)| BornCriterion { name: n.to_string(), value: *v, ok: *v > 0.0 })
            .collect()
    }
    /// All Born criteria hold (mechanically stable).
    pub fn born_stable(&self) -> bool {
        self.born_criteria().iter().all(|c| c.ok)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ni() -> Cubic {
        Cubic::from_gpa(274.3, 163.0, 128.8).unwrap()
    }

    #[test]
    fn mandel_eigenvalues_are_the_analytic_ones() {
        let c = ni();
        let e = c.eigenvalues_mandel();
        let mut want = [c.c11 - c.c12, c.c11 - c.c12, 2.0 * c.c44, 2.0 * c.c44, 2.0 * c.c44, c.c11 + 2.0 * c.c12];
        want.sort_by(f64::total_cmp);
        for (a, b) in e.iter().zip(want) {
            assert!((a - b).abs() < 1e-6 * b, "{a} {b}");
        }
    }

    #[test]
    fn isotropic_crystal_has_equal_bounds_and_no_direction_dependence() {
        // C44 = (C11 − C12)/2 is isotropic.
        let c = Cubic::from_gpa(250.0, 100.0, 75.0).unwrap();
        assert!((c.zener() - 1.0).abs() < 1e-12);
        let (ev, gv, nv) = c.voigt();
        let (er, gr, nr) = c.reuss();
        assert!((ev - er).abs() < 1e-3 && (gv - gr).abs() < 1e-3 && (nv - nr).abs() < 1e-12);
        let x = c.young_min_max().unwrap();
        assert!((x.e_max / x.e_min - 1.0).abs() < 1e-12);
        assert!((x.e_min - ev).abs() < 1e-3 * ev);
    }

    #[test]
    fn anisotropic_nickel_ordering_and_young_along_100() {
        let c = ni();
        let (s11, _, _) = c.compliance();
        let x = c.young_min_max().unwrap();
        assert_eq!(x.dir_min, [1.0, 0.0, 0.0]);
        assert!((x.e_min - 1.0 / s11).abs() < 1e-6 * x.e_min);
        // E_100 = (C11 − C12)(C11 + 2C12)/(C11 + C12)
        let e100 = (c.c11 - c.c12) * (c.c11 + 2.0 * c.c12) / (c.c11 + c.c12);
        assert!((x.e_min - e100).abs() < 1e-6 * e100);
        assert!(c.young_direction([0.0, 0.0, 0.0]).is_err());
    }
}
