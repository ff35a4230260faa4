//! Stored bond laws: what a bond's stiffness and strength are, kept as data.
//!
//! Every bond refers to a [`BondMaterial`] of its [`super::Bonds`] table. The material
//! holds a [`StiffnessLaw`] — a function of the bond's direction — and a
//! [`StrengthLaw`], so that a bond formed or re-formed in the middle of a run gets
//! the stiffness its orientation and material call for (a calibrated anisotropy is
//! kept), and its strength.
//!
//! **Strength** (seed Eq. 56–62): a bond fails when its normal stress reaches σ_c or
//! its shear stress reaches τ_c ([`super::Bonds::stresses`]). Either as given
//! stresses, or from the gap rule of the seed: `σ_c = βₙ·kₙ·g_max`,
//! `τ_c = βₛ·kₛ·g_max` (Eq. 60–62), with the bond's own kₙ, kₛ.

use nalgebra::{Matrix3, Vector3};

use super::anisotropy::imposed;
use super::anisotropy::stiffness::StiffnessModel;
use super::anisotropy::Cubic;
use crate::error::{Error, Result};

/// A bond's translational stiffness as a function of its direction `n` (unit, from `i`
/// to `j`, assembly frame), per unit bond area (Pa/m).
#[derive(Debug, Clone, PartialEq)]
pub enum StiffnessLaw {
    /// The same kₙ, kₛ in every direction.
    Isotropic { kn: f64, ks: f64 },
    /// The spheroid (and ⟨110⟩) envelopes of a cubic crystal (seed Eq. 26–35):
    /// kₙ(n), kₛ(n) of [`StiffnessModel::kn_ks`].
    Spheroid(StiffnessModel),
    /// The imposed approach (Eq. 22–25): the full 3×3 K(n) of fitted constants C*
    /// (Pa) for crystal axes `axes` (columns, assembly frame) and contact radius `rc`
    /// (m); bending kₙ = nᵀKn, twisting kₛ = kₙ·C44*/C11*.
    Imposed { constants: Cubic, axes: Matrix3<f64>, rc: f64 },
    /// A fixed 3×3 K (global frame, Pa/m) for every direction, with kₙ, kₛ for the moments.
    Matrix { k: Matrix3<f64>, kn: f64, ks: f64 },
    /// A grain-boundary bond: the laws of the grains on its two sides
    /// ([`super::grains`]), combined by `rule` along the bond's direction.
    Boundary { sides: Box<[StiffnessLaw; 2]>, rule: BoundaryRule },
    /// Values assigned bond by bond by the caller ([`super::Bonds::set_stiffness_with`],
    /// [`super::Bonds::set_matrix_with`]): not a function of direction, so no bond can
    /// be formed under it.
    PerBond,
}

/// How a grain-boundary bond combines the stiffnesses K_a, K_b (Pa/m) that the grains
/// on its two sides give its direction.
///
/// * `Series`: each half of the bond belongs to one grain, the halves in series. A half
///   of a bond is twice as stiff as the whole, so K = 2·(K_a⁻¹ + K_b⁻¹)⁻¹, the matrix
///   harmonic mean (K_a = K_b gives K). The moment stiffnesses combine the same way.
/// * `Mean`: the arithmetic mean ½(K_a + K_b), as if both grains spanned the whole
///   bond (an upper, Voigt-like estimate of the boundary).
///
/// For symmetric positive-definite K_a, K_b the series value never exceeds the mean
/// (the matrix harmonic–arithmetic mean inequality), and both are symmetric in a, b.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoundaryRule {
    Series,
    Mean,
}

impl BoundaryRule {
    /// Parse `series` or `mean`.
    pub fn parse(s: &str) -> Result<Self> {
        match crate::names::resolve("grain-boundary rule", s, &["series", "mean"]).unwrap_or(s) {
            "series" => Ok(BoundaryRule::Series),
            "mean" => Ok(BoundaryRule::Mean),
            _ => Err(Error::invalid("grain-boundary rule", format!("{s:?}: expected \"series\" or \"mean\""))),
        }
    }

    /// The rule's name.
    pub fn name(self) -> &'static str {
        match self {
            BoundaryRule::Series => "series",
            BoundaryRule::Mean => "mean",
        }
    }

    /// Combine two stiffnesses of one direction `n`.
    pub fn combine(self, a: &Stiffness, b: &Stiffness, n: &Vector3<f64>) -> Result<Stiffness> {
        let (kna, ksa) = a.moments();
        let (knb, ksb) = b.moments();
        let scalar = |x: f64, y: f64| match self {
            BoundaryRule::Series => {
                if x + y > 0.0 {
                    2.0 * x * y / (x + y)
                } else {
                    0.0
                }
            }
            BoundaryRule::Mean => 0.5 * (x + y),
        };
        if let (Stiffness::Scalar { .. }, Stiffness::Scalar { .. }) = (a, b) {
            return Ok(Stiffness::Scalar { kn: scalar(kna, knb), ks: scalar(ksa, ksb) });
        }
        let (ka, kb) = (a.translational(n), b.translational(n));
        let k = match self {
            BoundaryRule::Series => {
                let (ia, ib) = (ka.try_inverse(), kb.try_inverse());
                match (ia, ib) {
                    (Some(ia), Some(ib)) => (ia + ib).try_inverse().map(|m| 2.0 * m),
                    _ => None,
                }
                .ok_or_else(|| Error::numerical("grain-boundary bond", "a side's stiffness matrix is singular: the series rule needs both positive definite"))?
            }
            BoundaryRule::Mean => 0.5 * (ka + kb),
        };
        let k = 0.5 * (k + k.transpose());
        Ok(Stiffness::Matrix { k, kn: scalar(kna, knb), ks: scalar(ksa, ksb) })
    }
}

/// A stiffness evaluated for one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    /// kₙ, kₛ (Pa/m).
    Scalar { kn: f64, ks: f64 },
    /// K in the global frame (Pa/m) and the moment stiffnesses kₙ, kₛ.
    Matrix { k: Matrix3<f64>, kn: f64, ks: f64 },
}

impl StiffnessLaw {
    /// Whether the law needs the 3×3 bond representation.
    pub fn is_matrix(&self) -> bool {
        match self {
            StiffnessLaw::Imposed { .. } | StiffnessLaw::Matrix { .. } => true,
            StiffnessLaw::Boundary { sides, .. } => sides.iter().any(|s| s.is_matrix()),
            _ => false,
        }
    }

    /// The stiffness of a bond along unit `n`.
    pub fn evaluate(&self, n: &Vector3<f64>) -> Result<Stiffness> {
        let s = match self {
            StiffnessLaw::Isotropic { kn, ks } => Stiffness::Scalar { kn: *kn, ks: *ks },
            StiffnessLaw::Spheroid(m) => {
                let (kn, ks) = m.kn_ks(n);
                Stiffness::Scalar { kn, ks }
            }
            StiffnessLaw::Imposed { constants, axes, rc } => {
                let nc = axes.transpose() * n;
                let k = axes * imposed::k_global_per_area(&nc, *rc, constants)? * axes.transpose();
                let kn = (n.transpose() * k * n)[(0, 0)];
                Stiffness::Matrix { k, kn, ks: kn * constants.c44 / constants.c11 }
            }
            StiffnessLaw::Matrix { k, kn, ks } => Stiffness::Matrix { k: *k, kn: *kn, ks: *ks },
            StiffnessLaw::Boundary { sides, rule } => rule.combine(&sides[0].evaluate(n)?, &sides[1].evaluate(n)?, n)?,
            StiffnessLaw::PerBond => {
                return Err(Error::invalid(
                    "bond stiffness law",
                    "the material's stiffness was assigned bond by bond; give it a stored law (isotropic, spheroid, imposed \
                     or matrix) to form or re-form bonds under it",
                ))
            }
        };
        s.check()?;
        Ok(s)
    }
}

impl Stiffness {
    /// The moment stiffnesses kₙ, kₛ (Pa/m).
    pub fn moments(&self) -> (f64, f64) {
        match *self {
            Stiffness::Scalar { kn, ks } | Stiffness::Matrix { kn, ks, .. } => (kn, ks),
        }
    }

    /// The translational 3×3 stiffness (global frame, Pa/m) along unit `n`: K itself,
    /// or kₙ·nnᵀ + kₛ·(I − nnᵀ) for a scalar law.
    pub fn translational(&self, n: &Vector3<f64>) -> Matrix3<f64> {
        match *self {
            Stiffness::Matrix { k, .. } => k,
            Stiffness::Scalar { kn, ks } => {
                let nn = n * n.transpose();
                nn * kn + (Matrix3::identity() - nn) * ks
            }
        }
    }

    /// Finite and non-negative (K symmetric positive semi-definite).
    pub fn check(&self) -> Result<()> {
        let ok = |k: f64| k.is_finite() && k >= 0.0;
        match self {
            Stiffness::Scalar { kn, ks } => {
                if !(ok(*kn) && ok(*ks)) {
                    return Err(Error::invalid("bond stiffness", format!("kn = {kn}, ks = {ks} (need finite, ≥ 0)")));
                }
            }
            Stiffness::Matrix { k, kn, ks } => {
                let sym = (k - k.transpose()).norm() <= 1e-9 * k.norm();
                if !sym || !k.iter().all(|v| v.is_finite()) {
                    return Err(Error::invalid("bond stiffness matrix", "K must be finite and symmetric"));
                }
                let ev = k.symmetric_eigenvalues();
                if ev.min() < -1e-12 * ev.max().abs() {
                    return Err(Error::numerical(
                        "bond stiffness matrix",
                        format!("K is not positive semi-definite (eigenvalues {:?})", ev.as_slice()),
                    ));
                }
                if !(ok(*kn) && ok(*ks)) {
                    return Err(Error::invalid("bond stiffness", format!("kn = {kn}, ks = {ks} (need finite, ≥ 0)")));
                }
            }
        }
        Ok(())
    }
}

/// When a bond fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StrengthLaw {
    /// Never.
    Unbreakable,
    /// Normal strength σ_c and shear strength τ_c, Pa.
    Stress { sigma_c: f64, tau_c: f64 },
    /// The gap rule (Eq. 60–62): σ_c = βₙ·kₙ·g_max, τ_c = βₛ·kₛ·g_max (g_max in m).
    Gap { beta_n: f64, beta_s: f64, g_max: f64 },
}

impl StrengthLaw {
    /// (σ_c, τ_c) in Pa of a bond with stiffnesses kₙ, kₛ (Pa/m); ∞ when unbreakable.
    pub fn strengths(&self, kn: f64, ks: f64) -> (f64, f64) {
        match *self {
            StrengthLaw::Unbreakable => (f64::INFINITY, f64::INFINITY),
            StrengthLaw::Stress { sigma_c, tau_c } => (sigma_c, tau_c),
            StrengthLaw::Gap { beta_n, beta_s, g_max } => (beta_n * kn * g_max, beta_s * ks * g_max),
        }
    }

    fn check(&self) -> Result<()> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let good = match *self {
            StrengthLaw::Unbreakable => true,
            StrengthLaw::Stress { sigma_c, tau_c } => pos(sigma_c) && pos(tau_c),
            StrengthLaw::Gap { beta_n, beta_s, g_max } => pos(beta_n) && pos(beta_s) && pos(g_max),
        };
        if good {
            Ok(())
        } else {
            Err(Error::invalid("bond strength", format!("{self:?}: every parameter must be positive and finite")))
        }
    }
}

/// A bond material: stiffness and strength laws and the bond radius R̄ = λ·min(Rᵢ, Rⱼ).
#[derive(Debug, Clone, PartialEq)]
pub struct BondMaterial {
    pub stiffness: StiffnessLaw,
    pub strength: StrengthLaw,
    /// Radius multiplier λ (> 0).
    pub lambda: f64,
}

impl BondMaterial {
    /// An unbreakable isotropic material.
    pub fn isotropic(kn: f64, ks: f64, lambda: f64) -> Self {
        BondMaterial { stiffness: StiffnessLaw::Isotropic { kn, ks }, strength: StrengthLaw::Unbreakable, lambda }
    }

    /// Check the parameters that do not depend on direction.
    pub fn validate(&self) -> Result<()> {
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return Err(Error::invalid("bond radius multiplier", format!("λ = {} (need > 0)", self.lambda)));
        }
        if let StiffnessLaw::Isotropic { kn, ks } = self.stiffness {
            Stiffness::Scalar { kn, ks }.check()?;
        }
        if let StiffnessLaw::Matrix { k, kn, ks } = self.stiffness {
            Stiffness::Matrix { k, kn, ks }.check()?;
        }
        self.strength.check()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gap_rule_strengths_follow_the_bond_stiffness() {
        let s = StrengthLaw::Gap { beta_n: 1e25, beta_s: 1.2032e-3, g_max: 2e-6 };
        let (sc, tc) = s.strengths(3e15, 6e14);
        assert_eq!(sc, 1e25 * 3e15 * 2e-6);
        assert_eq!(tc, 1.2032e-3 * 6e14 * 2e-6);
        assert_eq!(StrengthLaw::Unbreakable.strengths(1.0, 1.0).0, f64::INFINITY);
    }

    #[test]
    fn per_bond_law_cannot_form_bonds_and_bad_laws_are_refused() {
        assert!(StiffnessLaw::PerBond.evaluate(&Vector3::x()).is_err());
        assert!(StiffnessLaw::Isotropic { kn: -1.0, ks: 1.0 }.evaluate(&Vector3::x()).is_err());
        let k = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        assert!(StiffnessLaw::Matrix { k, kn: 1.0, ks: 1.0 }.evaluate(&Vector3::x()).is_err());
        assert!(BondMaterial { lambda: 0.0, ..BondMaterial::isotropic(1.0, 1.0, 1.0) }.validate().is_err());
        let bad = StrengthLaw::Gap { beta_n: 1.0, beta_s: 0.0, g_max: 1.0 };
        assert!(BondMaterial { strength: bad, ..BondMaterial::isotropic(1.0, 1.0, 1.0) }.validate().is_err());
    }
}
