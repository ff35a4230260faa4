//! Engineering and true stress–strain curves.
//!
//! True stress and true strain from engineering stress `S` and engineering strain `e`
//! (seed, section 2.1.6.2):
//!
//! ```text
//! σ = S (1 + e)        (Equation 1)
//! ε = ln(1 + e)        (Equation 2)
//! ```
//!
//! Both assume uniform deformation (constant volume, no necking): they hold up to the
//! uniform elongation (maximum force) and are reported only up to there.
//!
//! Measured files contain unloading–reloading segments (preload cycles, unload at the
//! end of a test) and repeated strain readings. [`Curve::loading_envelope`] keeps the
//! *monotonic loading envelope*: a point is kept when its strain exceeds every strain
//! kept before it. Unloading and the reloading back up to the previous maximum strain
//! are removed (and counted), duplicate strains (zero-length steps) are dropped (the
//! first reading is kept), so every derivative downstream has strictly positive steps.

use serde::Serialize;

use crate::error::{Error, Result};

/// A monotonic engineering curve (strictly increasing strain).
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Engineering strain (fraction), strictly increasing.
    pub strain: Vec<f64>,
    /// Engineering stress, Pa.
    pub stress: Vec<f64>,
    /// Time, s, when known.
    pub time: Option<Vec<f64>>,
    /// Points removed as unloading/reloading or duplicate strain.
    pub removed: usize,
    /// Number of unloading segments found (strain falling after rising).
    pub unloading_segments: usize,
}

impl Curve {
    /// The monotonic loading envelope of a measured sequence (see module docs).
    pub fn loading_envelope(strain: &[f64], stress: &[f64], time: Option<&[f64]>) -> Result<Curve> {
        if strain.len() != stress.len() || time.is_some_and(|t| t.len() != strain.len()) {
            return Err(Error::invalid("curve", "strain, stress and time must have the same length"));
        }
        for (i, (&e, &s)) in strain.iter().zip(stress).enumerate() {
            if !e.is_finite() || !s.is_finite() {
                return Err(Error::numerical("loading envelope", format!("point {i} is not finite ({e}, {s})")));
            }
        }
        let mut out = Curve {
            strain: Vec::with_capacity(strain.len()),
            stress: Vec::with_capacity(strain.len()),
            time: time.map(|_| Vec::with_capacity(strain.len())),
            removed: 0,
            unloading_segments: 0,
        };
        let mut falling = false;
        for i in 0..strain.len() {
            if i > 0 {
                let d = strain[i] - strain[i - 1];
                if d < 0.0 && !falling {
                    falling = true;
                    out.unloading_segments += 1;
                } else if d > 0.0 {
                    falling = false;
                }
            }
            if out.strain.last().is_none_or(|&last| strain[i] > last) {
                out.strain.push(strain[i]);
                out.stress.push(stress[i]);
                if let (Some(t), Some(ts)) = (out.time.as_mut(), time) {
                    t.push(ts[i]);
                }
            } else {
                out.removed += 1;
            }
        }
        if out.strain.len() < 3 {
            return Err(Error::numerical(
                "loading envelope",
                format!("only {} point(s) with increasing strain; a curve needs at least 3", out.strain.len()),
            ));
        }
        Ok(out)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.strain.len()
    }

    /// `true` when there are no points.
    pub fn is_empty(&self) -> bool {
        self.strain.is_empty()
    }

    /// Shift the strain origin by `e0` (toe / preload compensation): `e ← e − e0`.
    pub fn shifted(&self, e0: f64) -> Curve {
        let mut c = self.clone();
        for e in &mut c.strain {
            *e -= e0;
        }
        c
    }
}

/// True stress, Eq. 1: σ = S (1 + e).
pub fn true_stress(eng_stress: f64, eng_strain: f64) -> f64 {
    eng_stress * (1.0 + eng_strain)
}

/// True strain, Eq. 2: ε = ln(1 + e).
pub fn true_strain(eng_strain: f64) -> f64 {
    eng_strain.ln_1p()
}

/// True stress and true strain of the first `n` points (n ≤ len; use the index of
/// maximum force: Eq. 1–2 hold only for uniform deformation).
pub fn to_true(c: &Curve, n: usize) -> (Vec<f64>, Vec<f64>) {
    let n = n.min(c.len());
    let eps = c.strain[..n].iter().map(|&e| true_strain(e)).collect();
    let sig = c.strain[..n].iter().zip(&c.stress[..n]).map(|(&e, &s)| true_stress(s, e)).collect();
    (eps, sig)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equations_1_and_2() {
        assert!((true_stress(100.0, 0.1) - 110.0).abs() < 1e-12);
        assert!((true_strain(0.1) - 1.1f64.ln()).abs() < 1e-15);
        // small strains: true ≈ engineering
        assert!((true_strain(1e-6) - 1e-6).abs() < 1e-12);
    }

    #[test]
    fn envelope_removes_unloading_and_duplicates() {
        // load to 0.003, unload to 0.001, reload past 0.003, duplicate reading at 0.005
        let e = [0.0, 0.001, 0.002, 0.003, 0.002, 0.001, 0.002, 0.003, 0.004, 0.005, 0.005, 0.006];
        let s = [0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 2.0, 3.0, 3.5, 3.8, 3.7, 3.9];
        let c = Curve::loading_envelope(&e, &s, None).unwrap();
        assert_eq!(c.strain, vec![0.0, 0.001, 0.002, 0.003, 0.004, 0.005, 0.006]);
        assert_eq!(c.stress, vec![0.0, 1.0, 2.0, 3.0, 3.5, 3.8, 3.9]);
        assert_eq!(c.removed, 5);
        assert_eq!(c.unloading_segments, 1);
        assert!(c.strain.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn envelope_refuses_nan_and_too_few_points() {
        assert!(Curve::loading_envelope(&[0.0, f64::NAN, 1.0], &[0.0, 1.0, 2.0], None).is_err());
        let e = Curve::loading_envelope(&[0.0, 0.0, 0.0], &[0.0, 1.0, 2.0], None).unwrap_err().to_string();
        assert!(e.contains("only 1"), "{e}");
    }
}
