//! Young's modulus and proportional limit by the seed's R² procedure (section 2.1.6.3).
//!
//! Least-squares lines `S = E·e + b` are fitted to the data from the start of the
//! fitting section (zero stress) up to a growing "high-bound" stress `S_k`. For each
//! bound the coefficient of determination is (Equation 3)
//!
//! ```text
//! R² = 1 − SS_res / SS_tot = 1 − Σ (y_i − f_i)² / Σ (y_i − ȳ)²
//! ```
//!
//! The bound at maximum R² is the proportional limit, the slope there is E (Figure 12).
//! For a straight-line fit `R² = S_xy² / (S_xx S_yy)`, so with running sums every bound
//! costs O(1) and the whole R² curve O(n).
//!
//! **Toe region and preload** (ASTM E111 / E8 practice): slack in the grips gives a
//! low-slope toe at the start, a preload shifts the curve up. With `toe = auto` the
//! lower end of the fitting section is tried at 0, 5, …, 30 % of the maximum stress and
//! the start with the highest maximum R² wins (a toe lowers R² of every section that
//! contains it; without a toe, the longest section wins because R² grows with the
//! range for the same noise). The fitted line is then extended to zero stress and the
//! strain origin moved there: `e0 = −b/E` (toe compensation), which also removes a
//! preload's offset.
//!
//! A curve whose best R² stays below `r2_min` has no linear region by the criterion.
//! [`fit_modulus`] refuses it (an error, not a modulus); [`best_modulus`] returns the
//! best section's fit with `reliable = false`, so that the properties that depend on E
//! only weakly (UTS, elongations, the offset yield) can still be measured on a noisy
//! curve while E itself is flagged.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Options of the R² procedure.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ModulusOptions {
    /// Minimum points in a fitting section.
    #[serde(default = "d_min_points")]
    pub min_points: usize,
    /// A best R² below this means "no linear region".
    #[serde(default = "d_r2_min")]
    pub r2_min: f64,
    /// Toe handling: `auto` (try lower bounds) or `none` (always from the first point).
    #[serde(default = "d_toe")]
    pub toe: String,
    /// Explicit lower stress bound of the fitting section, MPa (overrides `toe`).
    #[serde(default)]
    pub fit_start_MPa: Option<f64>,
}

/// The accepted values of `toe`.
pub const TOE_MODES: &[&str] = &["auto", "none"];

fn d_min_points() -> usize {
    6
}
fn d_r2_min() -> f64 {
    0.99
}
fn d_toe() -> String {
    "auto".into()
}

impl Default for ModulusOptions {
    fn default() -> Self {
        Self { min_points: d_min_points(), r2_min: d_r2_min(), toe: d_toe(), fit_start_MPa: None }
    }
}

/// One point of the R² curve (Figure 12).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct R2Point {
    /// High-bound stress, Pa.
    pub bound_pa: f64,
    /// R² of the section up to that bound.
    pub r2: f64,
    /// Slope of the section, Pa.
    pub slope_pa: f64,
}

/// Result of the R² procedure.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModulusFit {
    /// Young's modulus (slope at max R²), Pa.
    pub e_pa: f64,
    /// Intercept of the fitted line, Pa.
    pub intercept_pa: f64,
    /// Proportional limit (high bound at max R²), Pa.
    pub proportional_limit_pa: f64,
    /// Strain at the proportional limit (original origin).
    pub proportional_limit_strain: f64,
    /// Maximum R².
    pub r2_max: f64,
    /// First and last index of the best section.
    pub start: usize,
    /// Last index (the proportional-limit point).
    pub end: usize,
    /// Lower stress bound of the section, Pa.
    pub start_stress_pa: f64,
    /// Strain origin shift e0 = −b/E (toe/preload compensation).
    pub strain_shift: f64,
    /// RMS residual of the best section, Pa (noise estimate).
    pub residual_rms_pa: f64,
    /// R² against the high bound, for the chosen start.
    pub r2_curve: Vec<R2Point>,
    /// The maximum sits at the smallest admissible section (`min_points`): the curve is
    /// too coarsely sampled in its elastic part to resolve the proportional limit.
    pub at_min_section: bool,
    /// The best R² reaches `r2_min`; `false`: no section is linear by the criterion and
    /// E (with the proportional limit) is the best section's, not a reliable modulus.
    #[serde(default = "reliable_by_default")]
    pub reliable: bool,
}

fn reliable_by_default() -> bool {
    true
}

struct Sums {
    n: f64,
    x: f64,
    y: f64,
    xx: f64,
    xy: f64,
    yy: f64,
}

impl Sums {
    fn stats(&self) -> (f64, f64, f64, f64) {
        let sxx = self.xx - self.x * self.x / self.n;
        let sxy = self.xy - self.x * self.y / self.n;
        let syy = self.yy - self.y * self.y / self.n;
        (sxx, sxy, syy, self.n)
    }
}

/// R² curve and best section for a fixed start index, over ends `start+min-1 ..= last`.
fn scan(x: &[f64], y: &[f64], start: usize, last: usize, min_points: usize) -> Option<(usize, f64, Vec<R2Point>)> {
    if last + 1 < start + min_points {
        return None;
    }
    // Centre on the start point to limit cancellation.
    let (x0, y0) = (x[start], y[start]);
    let mut s = Sums { n: 0.0, x: 0.0, y: 0.0, xx: 0.0, xy: 0.0, yy: 0.0 };
    let mut curve = Vec::new();
    let mut best: Option<(usize, f64)> = None;
    for k in start..=last {
        let (dx, dy) = (x[k] - x0, y[k] - y0);
        s.n += 1.0;
        s.x += dx;
        s.y += dy;
        s.xx += dx * dx;
        s.xy += dx * dy;
        s.yy += dy * dy;
        if k + 1 < start + min_points {
            continue;
        }
        let (sxx, sxy, syy, _) = s.stats();
        if sxx <= 0.0 || syy <= 0.0 {
            continue;
        }
        let r2 = (sxy * sxy / (sxx * syy)).clamp(0.0, 1.0);
        let slope = sxy / sxx;
        curve.push(R2Point { bound_pa: y[k], r2, slope_pa: slope });
        if slope > 0.0 {
            // Ties (noise-free data): the largest bound reaching the maximum.
            match best {
                Some((_, b)) if r2 < b - 1e-12 => {}
                _ => best = Some((k, r2.max(best.map_or(0.0, |b| b.1)))),
            }
        }
    }
    best.map(|(k, r2)| (k, r2, curve))
}

fn line_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let b = my - slope * mx;
    let ss: f64 = x.iter().zip(y).map(|(a, c)| (c - (slope * a + b)).powi(2)).sum();
    (slope, b, (ss / (n - 2.0).max(1.0)).sqrt())
}

/// The R² procedure on an engineering curve (strictly increasing strain; stress in Pa):
/// an error when the best R² is below `opts.r2_min` ("no linear region").
pub fn fit_modulus(strain: &[f64], stress: &[f64], opts: &ModulusOptions) -> Result<ModulusFit> {
    let f = best_modulus(strain, stress, opts)?;
    if !f.reliable {
        return Err(Error::numerical(
            "R² procedure",
            format!("no linear region: the best R² is {:.4} < r2_min = {}", f.r2_max, opts.r2_min),
        ));
    }
    Ok(f)
}

/// The R² procedure without the `r2_min` refusal: the best section's fit, with
/// `reliable = (r2_max ≥ r2_min)`. Still an error when there is no section at all (too
/// few points, no positive stress or slope, non-finite values).
pub fn best_modulus(strain: &[f64], stress: &[f64], opts: &ModulusOptions) -> Result<ModulusFit> {
    let n = strain.len();
    if n != stress.len() {
        return Err(Error::invalid("fit_modulus", "strain and stress lengths differ"));
    }
    if opts.min_points < 3 {
        return Err(Error::invalid("min_points", "expected at least 3"));
    }
    if n < opts.min_points {
        return Err(Error::numerical(
            "R² procedure",
            format!("{n} points; at least {} are needed for a fitting section", opts.min_points),
        ));
    }
    if strain.iter().chain(stress).any(|v| !v.is_finite()) {
        return Err(Error::numerical("R² procedure", "non-finite strain or stress"));
    }
    let (i_max, s_max) = stress
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bs), (i, &s)| if s > bs { (i, s) } else { (bi, bs) });
    if s_max <= 0.0 {
        return Err(Error::numerical("R² procedure", "no positive stress in the curve"));
    }
    let toe = crate::names::resolve("toe handling", &opts.toe, TOE_MODES).map_err(|e| Error::invalid("toe", e.to_string()))?;
    let starts: Vec<usize> = if let Some(lo) = opts.fit_start_MPa {
        vec![stress.iter().position(|&s| s >= lo * 1e6).unwrap_or(n)]
    } else if toe == "auto" {
        let mut v: Vec<usize> = [0.0, 0.05, 0.10, 0.15, 0.20, 0.25, 0.30]
            .iter()
            .map(|f| if *f == 0.0 { 0 } else { stress.iter().position(|&s| s >= f * s_max).unwrap_or(n) })
            .collect();
        v.dedup();
        v
    } else {
        vec![0]
    };
    let mut best: Option<(usize, usize, f64, Vec<R2Point>)> = None;
    for &s0 in &starts {
        if s0 >= i_max {
            continue;
        }
        if let Some((k, r2, curve)) = scan(strain, stress, s0, i_max, opts.min_points) {
            if best.as_ref().is_none_or(|b| r2 > b.2 + 1e-12) {
                best = Some((s0, k, r2, curve));
            }
        }
    }
    let (start, end, r2_max, r2_curve) = best.ok_or_else(|| {
        Error::numerical(
            "R² procedure",
            format!("no fitting section of ≥ {} points with positive slope before the maximum stress", opts.min_points),
        )
    })?;
    let (e, b, rms) = line_fit(&strain[start..=end], &stress[start..=end]);
    if !(e > 0.0 && e.is_finite()) {
        return Err(Error::numerical("R² procedure", format!("fitted modulus {e} Pa is not positive")));
    }
    Ok(ModulusFit {
        e_pa: e,
        intercept_pa: b,
        proportional_limit_pa: stress[end],
        proportional_limit_strain: strain[end],
        r2_max,
        start,
        end,
        start_stress_pa: stress[start],
        strain_shift: -b / e,
        residual_rms_pa: rms,
        r2_curve,
        at_min_section: end + 1 == start + opts.min_points,
        reliable: r2_max >= opts.r2_min,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_curve_gives_exact_modulus_and_kink() {
        // E = 200 GPa to 300 MPa, then H = 2 GPa.
        let e: Vec<f64> = (0..200).map(|i| i as f64 * 5e-5).collect();
        let s: Vec<f64> = e.iter().map(|&x| if x <= 0.0015 { 200e9 * x } else { 300e6 + 2e9 * (x - 0.0015) }).collect();
        let f = fit_modulus(&e, &s, &ModulusOptions::default()).unwrap();
        assert!((f.e_pa / 200e9 - 1.0).abs() < 1e-9, "{}", f.e_pa);
        assert!((f.proportional_limit_pa - 300e6).abs() < 1.0);
        assert!(f.strain_shift.abs() < 1e-12);
    }

    #[test]
    fn curve_without_linear_region_is_an_error() {
        let e: Vec<f64> = (1..100).map(|i| i as f64 * 1e-3).collect();
        let s: Vec<f64> =
            e.iter().map(|&x| 1e8 * x.sqrt() + if (x * 1e3) as i32 % 2 == 0 { 3e7 } else { -3e7 }).collect();
        let opts = ModulusOptions { r2_min: 0.999, ..Default::default() };
        let r = fit_modulus(&e, &s, &opts);
        assert!(r.unwrap_err().to_string().contains("no linear region"));
        // the same section, flagged instead of refused
        let b = best_modulus(&e, &s, &opts).unwrap();
        assert!(!b.reliable && b.r2_max < 0.999 && b.e_pa > 0.0);
        let loose = best_modulus(&e, &s, &ModulusOptions { r2_min: b.r2_max, ..Default::default() }).unwrap();
        assert!(loose.reliable && loose.e_pa == b.e_pa);
    }

    #[test]
    fn preload_is_compensated() {
        let e: Vec<f64> = (0..100).map(|i| i as f64 * 2e-5).collect();
        let s: Vec<f64> = e.iter().map(|&x| 20e6 + 150e9 * x).map(|v: f64| v.min(250e6)).collect();
        let f = fit_modulus(&e, &s, &ModulusOptions::default()).unwrap();
        assert!((f.e_pa / 150e9 - 1.0).abs() < 1e-9);
        assert!((f.strain_shift + 20e6 / 150e9).abs() < 1e-12);
    }
}
