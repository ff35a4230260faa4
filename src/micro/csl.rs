//! Coincidence-site-lattice (CSL) boundaries in cubic crystals and the Brandon criterion.
//!
//! Σ3 is the 60° rotation about ⟨111⟩ (the coherent annealing twin), Σ9 the 38.94°
//! rotation about ⟨110⟩ (a second-order twin, Σ3·Σ3). A boundary of misorientation `Δg`
//! is Σn when its deviation from the CSL rotation `c`,
//!
//! ```text
//! δ = min_{i,j} angle(c⁻¹ S_i Δg S_j),
//! ```
//!
//! is at most the Brandon (1966) limit `δ_max = 15° Σ^(−1/2)` (8.66° for Σ3, 5° for Σ9).
//! Because `|w(c⁻¹ X)| = |c·X|` and left/right multiplication by a unit quaternion is
//! orthogonal in ℝ⁴, `δ = 2 acos max_v |v·Δq|` over the set `v = S_i⁻¹ c S_j⁻¹`, which is
//! precomputed once.

use std::sync::OnceLock;

use super::orientation::{misorientation, CUBIC};
use super::quat::Quat;

/// A CSL boundary type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Csl {
    /// 60° ⟨111⟩.
    Sigma3,
    /// 38.94° ⟨110⟩.
    Sigma9,
}

impl Csl {
    /// Σ value.
    pub fn sigma(self) -> u32 {
        match self {
            Csl::Sigma3 => 3,
            Csl::Sigma9 => 9,
        }
    }
    /// The CSL rotation (one representative).
    pub fn rotation(self) -> Quat {
        match self {
            Csl::Sigma3 => Quat::from_axis_angle([1.0, 1.0, 1.0], 60f64.to_radians()),
            Csl::Sigma9 => Quat::from_axis_angle([1.0, 1.0, 0.0], 2.0 * (1.0 / 8f64.sqrt()).atan()),
        }
    }
    /// Brandon limit 15° Σ^(−1/2), rad.
    pub fn brandon_rad(self) -> f64 {
        15f64.to_radians() / (self.sigma() as f64).sqrt()
    }
    fn variants(self) -> &'static [Quat] {
        static V3: OnceLock<Vec<Quat>> = OnceLock::new();
        static V9: OnceLock<Vec<Quat>> = OnceLock::new();
        let cell = match self {
            Csl::Sigma3 => &V3,
            Csl::Sigma9 => &V9,
        };
        cell.get_or_init(|| {
            let c = self.rotation();
            let mut out: Vec<Quat> = Vec::new();
            for si in &CUBIC {
                for sj in &CUBIC {
                    let v = si.conj().mul(&c).mul(&sj.conj());
                    if !out.iter().any(|u| (u.dot(&v).abs() - 1.0).abs() < 1e-9) {
                        out.push(v);
                    }
                }
            }
            out
        })
    }
    /// Deviation angle δ (rad) of misorientation `dq` from this CSL rotation.
    pub fn deviation(self, dq: &Quat) -> f64 {
        let m = self.variants().iter().fold(0.0f64, |m, v| m.max(v.dot(dq).abs()));
        2.0 * m.min(1.0).acos()
    }
}

/// The CSL type of the boundary between orientations `q1` and `q2` under the Brandon
/// criterion (Σ3 checked first), or `None`.
pub fn classify(q1: &Quat, q2: &Quat) -> Option<Csl> {
    let dq = misorientation(q1, q2);
    [Csl::Sigma3, Csl::Sigma9].into_iter().find(|c| c.deviation(&dq) <= c.brandon_rad())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::micro::orientation::{disorientation, from_bunge};

    #[test]
    fn sigma3_and_sigma9_rotations_are_recognised_from_any_variant() {
        let g = from_bunge(0.2, 0.9, 1.4);
        for c in [Csl::Sigma3, Csl::Sigma9] {
            for s in &CUBIC {
                let g2 = s.mul(&c.rotation()).mul(&g);
                assert_eq!(classify(&g, &g2), Some(c));
            }
        }
        let (ang, ax) = disorientation(&g, &Csl::Sigma9.rotation().mul(&g));
        assert!((ang.to_degrees() - 38.94).abs() < 0.01, "{}", ang.to_degrees());
        assert!((ax[1] - ax[2]).abs() < 1e-9 && ax[0].abs() < 1e-9);
    }

    #[test]
    fn brandon_limit_is_respected() {
        let g = from_bunge(0.2, 0.9, 1.4);
        let c = Csl::Sigma3.rotation();
        let inside = Quat::from_axis_angle([1.0, -1.0, 0.0], 8.0f64.to_radians()).mul(&c).mul(&g);
        let outside = Quat::from_axis_angle([1.0, -1.0, 0.0], 9.5f64.to_radians()).mul(&c).mul(&g);
        assert_eq!(classify(&g, &inside), Some(Csl::Sigma3));
        assert_eq!(classify(&g, &outside), None);
        assert_eq!(classify(&g, &g), None);
    }
}
