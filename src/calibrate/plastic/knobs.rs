//! The knobs of the plastic calibration and the prior Jacobian of their effects.
//!
//! Four multipliers m = eᕽ on a base model (the scene's `[dem.tensile]`, the seed's
//! Table 13 by default), chosen so that each moves one property most:
//!
//! | knob | acts on | moves most |
//! |---|---|---|
//! | s, stiffness scale | E_b (or C* of the crystal bonds) and the pair ε together | E (and every stress) |
//! | τ, bond strength | βₛ (and βₙ) at fixed g_max: τ_c = βₛkₛg_max × τ | yield |
//! | p, pair share | the pair potential's ε alone | UTS/yield (hardening) |
//! | g, removal gap | g_max at fixed strength (βₛ, βₙ ÷ g) | strain to failure |
//!
//! **The stiffness column is a scaling law.** Bonds (stiffness and, by the gap rule
//! Eq. 62, strength), the pair potential and the volumetric term (k̄ the bonds' mean
//! kₙ) all scale with s, so every force scales with s at the same positions: the
//! quasi-static curve σ(ε) scales by s and the strains do not move (seed
//! §2.2.7.2.10: "the stress-strain response can be scaled by proportionally changing
//! the parallel bond stiffnesses and potential magnitude"). Its column of
//! ∂ln(E, σ_y, UTS, ε_f)/∂ln m is (1, 1, 1, 0).
//!
//! **The other columns** are first estimates from one-at-a-time runs of the 600-element
//! specimen (docs/plastic.md; τ × ½ at I = 4·10⁻⁴: yield × 0.66, UTS × 0.63). The strain
//! to failure's row is the weakest: the same run gives ε_f × 0.26, but a prior that
//! large leaves the g column nearly dependent (det 0.01) and every first step on the
//! trust region's edge, so the row keeps the gap as its lever and lets the secant
//! learn τ's effect: the secant
//! iteration corrects them with every run ([`super::secant`]).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::dem::tensile::TensileParams;
use crate::error::{Error, Result};

/// Knob names, in the order of [`Knobs::to_log`].
pub const NAMES: [&str; 4] = ["stiffness scale s", "bond strength τ", "pair share p", "removal gap g"];

/// The knobs' multipliers on the base model (1: the base).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Knobs {
    /// Stiffness scale s (bonds and pair potential together).
    pub scale: f64,
    /// Bond strength multiplier τ at fixed g_max.
    pub strength: f64,
    /// Pair potential ε multiplier p (on top of s).
    pub pair: f64,
    /// Removal gap multiplier g at fixed strength.
    pub gap: f64,
}

impl Default for Knobs {
    fn default() -> Self {
        Knobs { scale: 1.0, strength: 1.0, pair: 1.0, gap: 1.0 }
    }
}

impl Knobs {
    /// Natural logs of the multipliers.
    pub fn to_log(&self) -> DVector<f64> {
        DVector::from_vec(vec![self.scale.ln(), self.strength.ln(), self.pair.ln(), self.gap.ln()])
    }
    /// From logs.
    pub fn from_log(x: &DVector<f64>) -> Self {
        Knobs { scale: x[0].exp(), strength: x[1].exp(), pair: x[2].exp(), gap: x[3].exp() }
    }

    /// Clamp logs `x` to what `base` allows: the removal gap no smaller than 1.05 × the
    /// bonding gap (a bond must form below the gap that removes it), every multiplier
    /// within [1/50, 50] of the base.
    pub fn clamp(x: &DVector<f64>, base: &TensileParams) -> DVector<f64> {
        let lim = 50f64.ln();
        let mut y = x.map(|v| v.clamp(-lim, lim));
        let gap_lo = (1.05 * base.bond_gap_rel / base.g_max_rel).max(1e-9).ln();
        y[3] = y[3].max(gap_lo);
        y
    }

    /// The model of `base` with these knobs. With `crystal = true` the stiffness scale
    /// is not put on E_b (the crystal bonds take it through C*: the caller scales it),
    /// only on the pair potential.
    pub fn apply(&self, base: &TensileParams, crystal: bool) -> Result<TensileParams> {
        for (k, v) in NAMES.iter().zip([self.scale, self.strength, self.pair, self.gap]) {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::numerical("plastic calibration", format!("{k} = {v}: not a positive multiplier")));
            }
        }
        let mut p = base.clone();
        if !crystal {
            p.bond_modulus_Pa *= self.scale;
        }
        if let Some(pair) = &mut p.pair {
            pair.epsilon_J *= self.scale * self.pair;
        }
        p.g_max_rel *= self.gap;
        p.beta_s *= self.strength / self.gap;
        p.beta_n *= self.strength / self.gap;
        p.validate()?;
        Ok(p)
    }
}

/// The prior Jacobian ∂ln(E, σ_y, UTS, ε_f)/∂ln(s, τ, p, g) (module docs).
pub fn prior_jacobian() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, 0.0, 0.1, 0.0, //
            1.0, 0.6, 0.15, 0.1, //
            1.0, 0.67, 0.3, 0.3, //
            0.0, 0.5, 0.3, 1.2,
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The knobs keep what they promise: the strength at fixed g_max, the gap at fixed
    /// strength, the pair ε with the stiffness.
    #[test]
    fn knobs_act_as_documented() {
        let base = TensileParams::table13();
        let k = Knobs { scale: 2.0, strength: 0.5, pair: 3.0, gap: 0.8 };
        let p = k.apply(&base, false).unwrap();
        assert!((p.bond_modulus_Pa / base.bond_modulus_Pa - 2.0).abs() < 1e-12);
        assert!((p.pair.unwrap().epsilon_J / base.pair.unwrap().epsilon_J - 6.0).abs() < 1e-12);
        // τ_c = βₛ·kₛ·g_max: ×2 (stiffness) × 0.5 (strength) = 1
        let tau = |q: &TensileParams| q.beta_s * q.bond_modulus_Pa * q.g_max_rel;
        assert!((tau(&p) / tau(&base) - 1.0).abs() < 1e-12);
        assert!((p.g_max_rel / base.g_max_rel - 0.8).abs() < 1e-12);
        let c = k.apply(&base, true).unwrap();
        assert_eq!(c.bond_modulus_Pa, base.bond_modulus_Pa);
        assert!(Knobs { gap: -1.0, ..k }.apply(&base, false).is_err());
    }

    /// Clamping keeps the removal gap above the bonding gap, and the logs round-trip.
    #[test]
    fn clamp_and_round_trip() {
        let base = TensileParams::table13();
        let x = DVector::from_vec(vec![0.3, -0.2, 0.1, -10.0]);
        let y = Knobs::clamp(&x, &base);
        let p = Knobs::from_log(&y).apply(&base, false).unwrap();
        assert!(p.g_max_rel >= 1.05 * base.bond_gap_rel * (1.0 - 1e-12));
        assert!((Knobs::from_log(&y).to_log() - &y).norm() < 1e-12);
        assert!(prior_jacobian().lu().determinant().abs() > 5e-3, "the prior is close to singular");
    }
}
