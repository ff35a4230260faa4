//! The three elastic constants of a cubic crystal, as the engine's bond-stiffness
//! functions take them ([`super::imposed`]).
//!
//! The 6×6 matrix is in Voigt notation: stress σ = (σxx, σyy, σzz, σyz, σxz, σxy),
//! strain with *engineering* shears γ = (εxx, εyy, εzz, 2εyz, 2εxz, 2εxy), so
//! σ_α = C_αβ γ_β (Eq. 21, 45).

use nalgebra::Matrix6;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The three constants of a cubic crystal (any unit; SI Pa where stored).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cubic {
    /// C11.
    pub c11: f64,
    /// C12.
    pub c12: f64,
    /// C44.
    pub c44: f64,
}

impl Cubic {
    /// The 6×6 matrix of Eq. 21.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            for j in 0..3 {
                m[(i, j)] = if i == j { self.c11 } else { self.c12 };
            }
            m[(i + 3, i + 3)] = self.c44;
        }
        m
    }
    /// Cubic symmetrisation of a general tensor (Eq. 50): means of the cubic-equivalent groups.
    pub fn symmetrise(c: &Matrix6<f64>) -> Cubic {
        Cubic {
            c11: (c[(0, 0)] + c[(1, 1)] + c[(2, 2)]) / 3.0,
            c12: (c[(0, 1)] + c[(0, 2)] + c[(1, 2)] + c[(1, 0)] + c[(2, 0)] + c[(2, 1)]) / 6.0,
            c44: (c[(3, 3)] + c[(4, 4)] + c[(5, 5)]) / 3.0,
        }
    }
    /// Zener ratio Z = 2 C44/(C11 − C12).
    pub fn zener(&self) -> f64 {
        2.0 * self.c44 / (self.c11 - self.c12)
    }
    /// ⟨100⟩ Poisson ratio C12/(C11 + C12).
    pub fn poisson100(&self) -> f64 {
        self.c12 / (self.c11 + self.c12)
    }
    /// (C12/C11, C44/C11).
    pub fn ratios(&self) -> (f64, f64) {
        (self.c12 / self.c11, self.c44 / self.c11)
    }
    /// Scaled by `f`.
    pub fn scaled(&self, f: f64) -> Cubic {
        Cubic { c11: self.c11 * f, c12: self.c12 * f, c44: self.c44 * f }
    }
    /// The sum of two sets of constants (for an added isotropic term).
    pub fn add(&self, o: &Cubic) -> Cubic {
        Cubic { c11: self.c11 + o.c11, c12: self.c12 + o.c12, c44: self.c44 + o.c44 }
    }
    /// Mechanical stability (Born): C11 > |C12|, C11 + 2C12 > 0, C44 > 0.
    pub fn check_stable(&self, what: &str) -> Result<()> {
        if !(self.c11 > self.c12.abs() && self.c11 + 2.0 * self.c12 > 0.0 && self.c44 > 0.0) {
            return Err(Error::numerical(what, format!("not positive definite: C11={:.4e}, C12={:.4e}, C44={:.4e}", self.c11, self.c12, self.c44)));
        }
        Ok(())
    }
}
