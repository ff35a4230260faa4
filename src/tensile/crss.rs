//! Single-crystal critical resolved shear stress from the polycrystal proportional limit
//! (seed section 2.1.6.3, Equation 4, Table 2, Figure 14):
//!
//! ```text
//! (σ_P)_poly = M × F × (τ_CRSS)_single        (Equation 4)
//! ```
//!
//! M is the Taylor factor (3.06 for a randomly textured FCC polycrystal, or the micro
//! stage's value from the measured texture), F a strengthening factor for grain-size
//! (Hall–Petch) and precipitation hardening. F is calibrated once from a reference: a
//! measured single-crystal CRSS τ_ref and the polycrystal proportional limit σ_P,ref at
//! the same (reference) strain rate, so that M·F = σ_P,ref / τ_ref. The seed uses
//! τ_ref = 23.1 MPa (Ni-20Cr at 873 K, Akhtar and Teghtsoonian 1971) against
//! σ_P = 208.84 MPa at 1.45×10⁻⁴ s⁻¹, M·F ≈ 9.04. Every curve's CRSS is then
//! τ = σ_P / (M·F). The product M·F, hence τ, does not depend on M; M only splits it.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Random-texture FCC Taylor factor.
pub const TAYLOR_RANDOM_FCC: f64 = 3.06;

/// A calibrated Eq. 4.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CrssCalibration {
    /// Taylor factor M.
    pub taylor_factor: f64,
    /// Where M came from (`micro` or `random FCC`).
    pub taylor_source: String,
    /// Strengthening factor F.
    pub strengthening_factor: f64,
    /// M·F.
    pub mf: f64,
    /// Reference single-crystal CRSS, Pa.
    pub tau_ref_pa: f64,
    /// Reference polycrystal proportional limit, Pa.
    pub sigma_p_ref_pa: f64,
    /// Reference strain rate, 1/s.
    pub rate_ref_per_s: f64,
}

impl CrssCalibration {
    /// Calibrate F from a reference (τ_ref, σ_P,ref) with Taylor factor `m`.
    pub fn calibrate(
        m: f64,
        taylor_source: &str,
        tau_ref_pa: f64,
        sigma_p_ref_pa: f64,
        rate_ref_per_s: f64,
    ) -> Result<Self> {
        for (name, v) in [("taylor_factor", m), ("tau_ref", tau_ref_pa), ("sigma_p_ref", sigma_p_ref_pa)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Error::invalid(name, format!("{v}: expected a positive number")));
            }
        }
        let mf = sigma_p_ref_pa / tau_ref_pa;
        Ok(Self {
            taylor_factor: m,
            taylor_source: taylor_source.to_owned(),
            strengthening_factor: mf / m,
            mf,
            tau_ref_pa,
            sigma_p_ref_pa,
            rate_ref_per_s,
        })
    }

    /// τ_CRSS = σ_P / (M·F), Pa.
    pub fn crss(&self, sigma_p_pa: f64) -> f64 {
        sigma_p_pa / self.mf
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_reference_gives_mf_9_04() {
        let c = CrssCalibration::calibrate(TAYLOR_RANDOM_FCC, "random FCC", 23.1e6, 208.84e6, 1.45e-4).unwrap();
        assert!((c.mf - 9.04).abs() < 0.005, "{}", c.mf);
        assert!((c.strengthening_factor - 9.0407 / 3.06).abs() < 1e-3);
        assert!((c.crss(208.84e6) - 23.1e6).abs() < 1e-6);
        // M from a texture changes F, not τ
        let d = CrssCalibration::calibrate(2.9, "micro", 23.1e6, 208.84e6, 1.45e-4).unwrap();
        assert_eq!(c.crss(217.6e6), d.crss(217.6e6));
        assert!(CrssCalibration::calibrate(0.0, "x", 1.0, 1.0, 1.0).is_err());
    }
}
