//! Yield, ultimate strength, elongations, fracture and the Stage-I plateau.
//!
//! All on the engineering curve with the strain origin already compensated for toe and
//! preload (see [`super::modulus`]), stress in Pa.
//!
//! * **0.2 % offset yield**: the first crossing of the curve with the line
//!   `S = E (e − 0.002)`, linearly interpolated between the two bracketing points (exact
//!   for a curve that is linear between samples).
//! * **UTS**: the maximum engineering stress (maximum force); **uniform elongation**
//!   `e_u`: the engineering strain there (total), with its plastic part `e_u − UTS/E`.
//! * **Fracture**: the point just before the largest single-step stress drop after the
//!   UTS when that drop exceeds `fracture_drop` × UTS (a specimen breaking); otherwise the
//!   last point if the curve has fallen below 90 % of the UTS by then (a test recorded to
//!   separation); otherwise none (test stopped or unloaded before fracture, like the
//!   seed's 10 % strain tests). Fracture strain is total engineering strain (seed Table 4),
//!   with its plastic part `e_f − S_f/E` (elongation after fracture).
//! * **Stage-I plateau** (seed section 2.1.6.4, Table 3): on true stress against true
//!   plastic strain, the initial plastic range in which the hardening rate θ = dσ/dε_p
//!   stays below `plateau_theta` before Stage-II hardening raises it above. The plateau
//!   stress is the mean true stress over it; the plateau strain range is its plastic
//!   strain width. A curve whose hardening rate starts high and only falls (no Stage I)
//!   has no plateau.

use serde::{Deserialize, Serialize};

/// 0.2 % offset yield (or any offset): (stress Pa, total strain), if the curve crosses.
pub fn offset_yield(strain: &[f64], stress: &[f64], e_pa: f64, offset: f64) -> Option<(f64, f64)> {
    let g = |i: usize| stress[i] - e_pa * (strain[i] - offset);
    (1..strain.len()).find_map(|i| {
        let (g0, g1) = (g(i - 1), g(i));
        if g0 > 0.0 && g1 <= 0.0 {
            let t = g0 / (g0 - g1);
            Some((stress[i - 1] + t * (stress[i] - stress[i - 1]), strain[i - 1] + t * (strain[i] - strain[i - 1])))
        } else {
            None
        }
    })
}

/// Index of the maximum stress (first one if repeated).
pub fn uts_index(stress: &[f64]) -> usize {
    stress.iter().enumerate().fold((0, f64::NEG_INFINITY), |(bi, bs), (i, &s)| if s > bs { (i, s) } else { (bi, bs) }).0
}

/// The fracture point.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Fracture {
    /// Index in the curve.
    pub index: usize,
    /// Engineering fracture stress, Pa.
    pub stress_pa: f64,
    /// Total engineering strain at fracture.
    pub strain: f64,
    /// Plastic strain at fracture, e_f − S_f/E.
    pub plastic_strain: f64,
    /// How it was found: `drop` or `end`.
    pub how: String,
}

/// Find the fracture point (see module docs). `fracture_drop` is a fraction of the UTS.
pub fn fracture(strain: &[f64], stress: &[f64], e_pa: f64, fracture_drop: f64) -> Option<Fracture> {
    let iu = uts_index(stress);
    let uts = stress[iu];
    let n = stress.len();
    let mk = |i: usize, how: &str| Fracture {
        index: i,
        stress_pa: stress[i],
        strain: strain[i],
        plastic_strain: strain[i] - stress[i] / e_pa,
        how: how.to_owned(),
    };
    let mut big: Option<(usize, f64)> = None;
    for i in iu..n.saturating_sub(1) {
        let d = stress[i] - stress[i + 1];
        if d > big.map_or(0.0, |b| b.1) {
            big = Some((i, d));
        }
    }
    if let Some((i, d)) = big {
        if d >= fracture_drop * uts {
            return Some(mk(i, "drop"));
        }
    }
    if iu < n - 1 && stress[n - 1] < 0.9 * uts {
        return Some(mk(n - 1, "end"));
    }
    None
}

/// The Stage-I plastic plateau.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Plateau {
    /// Mean true stress over the plateau, Pa.
    pub stress_pa: f64,
    /// True plastic strain where it starts.
    pub start_plastic_strain: f64,
    /// True plastic strain where Stage II begins.
    pub end_plastic_strain: f64,
}

impl Plateau {
    /// Plateau strain range Δε_plateau (plastic strain, fraction).
    pub fn range(&self) -> f64 {
        self.end_plastic_strain - self.start_plastic_strain
    }
}

/// Find the Stage-I plateau from hardening-rate samples `(ε_p, σ, θ)` (ascending ε_p,
/// plastic region only, θ smoothed): the first run with θ < `theta_max` that is followed
/// by θ ≥ `theta_max` (Stage II).
pub fn plateau(samples: &[(f64, f64, f64)], theta_max: f64) -> Option<Plateau> {
    let first_low = samples.iter().position(|s| s.2 < theta_max)?;
    let end = first_low + samples[first_low..].iter().position(|s| s.2 >= theta_max)?;
    if end - first_low < 2 {
        return None;
    }
    let run = &samples[first_low..end];
    let mean = run.iter().map(|s| s.1).sum::<f64>() / run.len() as f64;
    Some(Plateau {
        stress_pa: mean,
        start_plastic_strain: samples[first_low].0.max(0.0),
        end_plastic_strain: samples[end].0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bilinear(e: f64) -> f64 {
        if e <= 0.0015 {
            200e9 * e
        } else {
            300e6 + 2e9 * (e - 0.0015)
        }
    }

    #[test]
    fn offset_yield_of_bilinear_curve_is_exact() {
        let e: Vec<f64> = (0..400).map(|i| i as f64 * 2.5e-5).collect();
        let s: Vec<f64> = e.iter().map(|&x| bilinear(x)).collect();
        // 300e6 + 2e9 (x − 0.0015) = 200e9 (x − 0.002)  →  x = (300e6 − 3e6 + 400e6) / 198e9
        let x = (300e6 - 2e9 * 0.0015 + 200e9 * 0.002) / (200e9 - 2e9);
        let (sy, ey) = offset_yield(&e, &s, 200e9, 0.002).unwrap();
        assert!((ey - x).abs() < 1e-15, "{ey} vs {x}");
        assert!((sy - bilinear(x)).abs() < 1e-4);
    }

    #[test]
    fn brittle_curve_has_no_offset_yield_and_fracture_by_drop() {
        let mut e: Vec<f64> = (0..50).map(|i| i as f64 * 1e-5).collect();
        let mut s: Vec<f64> = e.iter().map(|&x| 100e9 * x).collect();
        e.push(5e-4);
        s.push(1e6);
        assert!(offset_yield(&e, &s, 100e9, 0.002).is_none());
        let f = fracture(&e, &s, 100e9, 0.2).unwrap();
        assert_eq!(f.index, 49);
        assert_eq!(f.how, "drop");
        assert!((f.stress_pa - 49e6).abs() < 1e-6);
    }

    #[test]
    fn unloaded_test_has_no_fracture() {
        let e: Vec<f64> = (0..100).map(|i| i as f64 * 1e-3).collect();
        let s: Vec<f64> = e.iter().map(|&x| 300e6 * (1.0 - (-x / 0.01).exp())).collect();
        assert!(fracture(&e, &s, 200e9, 0.2).is_none());
    }

    #[test]
    fn plateau_between_low_and_high_hardening() {
        let samples: Vec<(f64, f64, f64)> = (0..100)
            .map(|i| {
                let ep = i as f64 * 1e-4;
                let th = if ep < 0.004 { 500e6 } else { 5e9 };
                (ep, 220e6 + if ep < 0.004 { 500e6 * ep } else { 2e6 }, th)
            })
            .collect();
        let p = plateau(&samples, 2e9).unwrap();
        assert!((p.range() - 0.004).abs() < 1e-12);
        assert!((p.stress_pa - (220e6 + 500e6 * 0.00195)).abs() < 1.0);
        // monotonically falling θ: no Stage I
        let falling: Vec<(f64, f64, f64)> = (0..50).map(|i| (i as f64 * 1e-4, 1.0, 5e9 - i as f64 * 1e8)).collect();
        assert!(plateau(&falling, 2e9).is_none());
    }
}
