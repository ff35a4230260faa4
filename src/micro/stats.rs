//! Grain statistics: size distributions with a log-normal fit, best-fit ellipses, and
//! distances between distributions.
//!
//! * Log-normal maximum-likelihood fit of diameters `d_i`: `μ = mean(ln d)`,
//!   `σ² = mean((ln d − μ)²)`; pdf `f(d) = exp(−(ln d − μ)²/2σ²) / (d σ √(2π))`.
//! * Best-fit ellipse of a grain (the ellipse with the grain's area and second moments):
//!   with the covariance `C` of the point positions (each point a uniform `dx × dy`
//!   cell, hence `+dx²/12`, `+dy²/12`) and eigenvalues `λ1 ≥ λ2`, the aspect ratio is
//!   `√(λ1/λ2)` and the major axis makes `θ = ½ atan2(2C_xy, C_xx − C_yy)` with the
//!   map x axis. Because map y points down, θ is reported with the sign flipped, i.e.
//!   counter-clockwise on the displayed map, in (−90°, 90°].
//! * Kolmogorov–Smirnov distance `D = sup |F1 − F2|` (two-sample, or sample vs a cdf),
//!   and the L2 distance of two histograms on the same bins, `√Σ (p_i − q_i)²`.

use crate::error::{Error, Result};

/// Log-normal parameters of a diameter distribution (ln of µm).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LogNormal {
    pub mu: f64,
    pub sigma: f64,
}

impl LogNormal {
    /// Maximum-likelihood fit. Needs ≥ 2 positive, finite values that are not all equal.
    pub fn fit(x: &[f64]) -> Result<LogNormal> {
        if x.len() < 2 {
            return Err(Error::numerical("log-normal fit", format!("needs at least 2 grains, got {}", x.len())));
        }
        if x.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(Error::numerical("log-normal fit", "sizes must be positive and finite"));
        }
        let n = x.len() as f64;
        let mu = x.iter().map(|v| v.ln()).sum::<f64>() / n;
        let var = x.iter().map(|v| (v.ln() - mu).powi(2)).sum::<f64>() / n;
        if var <= 0.0 {
            return Err(Error::numerical("log-normal fit", "all sizes are equal (σ = 0)"));
        }
        Ok(LogNormal { mu, sigma: var.sqrt() })
    }
    /// Probability density.
    pub fn pdf(&self, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        let z = (d.ln() - self.mu) / self.sigma;
        (-0.5 * z * z).exp() / (d * self.sigma * (2.0 * std::f64::consts::PI).sqrt())
    }
    /// Cumulative distribution.
    pub fn cdf(&self, d: f64) -> f64 {
        if d <= 0.0 {
            return 0.0;
        }
        0.5 * (1.0 + erf((d.ln() - self.mu) / (self.sigma * std::f64::consts::SQRT_2)))
    }
    /// Mean `exp(μ + σ²/2)`.
    pub fn mean(&self) -> f64 {
        (self.mu + 0.5 * self.sigma * self.sigma).exp()
    }
    /// Median `exp(μ)`.
    pub fn median(&self) -> f64 {
        self.mu.exp()
    }
}

/// Error function (W. J. Cody's rational approximations via erfc; |error| < 1.2e-7,
/// Numerical Recipes `erfcc`).
pub fn erf(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t * (-z * z - 1.26551223
        + t * (1.00002368
            + t * (0.37409196
                + t * (0.09678418
                    + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
        .exp();
    if x >= 0.0 {
        1.0 - r
    } else {
        r - 1.0
    }
}

/// Best-fit ellipse: (aspect ratio ≥ 1, major-axis angle in degrees, semi-axes µm).
pub fn ellipse(pixels: usize, sums: &[f64; 5], step_um: [f64; 2]) -> (f64, f64, f64, f64) {
    let n = pixels as f64;
    let (mx, my) = (sums[0] / n, sums[1] / n);
    let cxx = sums[2] / n - mx * mx + step_um[0] * step_um[0] / 12.0;
    let cyy = sums[3] / n - my * my + step_um[1] * step_um[1] / 12.0;
    let cxy = sums[4] / n - mx * my;
    let tr = cxx + cyy;
    let det = cxx * cyy - cxy * cxy;
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let l1 = 0.5 * tr + disc;
    let l2 = (0.5 * tr - disc).max(1e-300);
    let mut ang = -0.5 * (2.0 * cxy).atan2(cxx - cyy).to_degrees();
    if ang <= -90.0 {
        ang += 180.0;
    }
    // uniform ellipse: variance along a semi-axis s is s²/4
    ((l1 / l2).sqrt(), ang, 2.0 * l1.sqrt(), 2.0 * l2.sqrt())
}

/// Weighted median.
pub fn median(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Arithmetic mean (NaN for an empty slice).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Two-sample Kolmogorov–Smirnov distance.
pub fn ks_two_sample(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 1.0;
    }
    let mut x = a.to_vec();
    let mut y = b.to_vec();
    x.sort_by(|p, q| p.total_cmp(q));
    y.sort_by(|p, q| p.total_cmp(q));
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < x.len() && j < y.len() {
        let v = x[i].min(y[j]);
        while i < x.len() && x[i] <= v {
            i += 1;
        }
        while j < y.len() && y[j] <= v {
            j += 1;
        }
        d = d.max((i as f64 / x.len() as f64 - j as f64 / y.len() as f64).abs());
    }
    d
}

/// One-sample Kolmogorov–Smirnov distance against a cdf.
pub fn ks_vs_cdf(a: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    if a.is_empty() {
        return 1.0;
    }
    let mut x = a.to_vec();
    x.sort_by(|p, q| p.total_cmp(q));
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = cdf(v);
            (f - i as f64 / n).abs().max((f - (i + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

/// Histogram of `x` (weights optional) on `edges`, normalised to probabilities per bin.
pub fn histogram(x: &[f64], weights: Option<&[f64]>, edges: &[f64]) -> Vec<f64> {
    let nb = edges.len().saturating_sub(1);
    let mut h = vec![0.0; nb];
    let mut tot = 0.0;
    for (i, &v) in x.iter().enumerate() {
        let w = weights.map(|w| w[i]).unwrap_or(1.0);
        tot += w;
        if nb == 0 || !(v >= edges[0]) || v > edges[nb] {
            continue;
        }
        let k = match edges.binary_search_by(|e| e.total_cmp(&v)) {
            Ok(k) => k.min(nb - 1),
            Err(k) => k - 1,
        };
        h[k] += w;
    }
    if tot > 0.0 {
        for v in &mut h {
            *v /= tot;
        }
    }
    h
}

/// L2 distance of two histograms on the same bins.
pub fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt()
}

/// `n + 1` evenly spaced edges from `lo` to `hi`.
pub fn edges(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| lo + (hi - lo) * i as f64 / n as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lognormal_fit_recovers_parameters_and_cdf_is_consistent() {
        let mut x = Vec::new();
        // deterministic quantiles of LN(1.2, 0.4)
        let ln = LogNormal { mu: 1.2, sigma: 0.4 };
        for i in 0..2000 {
            let p = (i as f64 + 0.5) / 2000.0;
            // invert the cdf by bisection
            let (mut a, mut b) = (1e-3, 1e3);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                if ln.cdf(m) < p {
                    a = m
                } else {
                    b = m
                }
            }
            x.push(0.5 * (a + b));
        }
        let f = LogNormal::fit(&x).unwrap();
        assert!((f.mu - 1.2).abs() < 1e-3 && (f.sigma - 0.4).abs() < 5e-3, "{f:?}");
        assert!(ks_vs_cdf(&x, |d| ln.cdf(d)) < 2e-3);
        assert!(LogNormal::fit(&[2.0]).is_err());
        assert!(LogNormal::fit(&[2.0, 2.0]).is_err());
        assert!((erf(1.0) - 0.8427007929).abs() < 2e-7);
    }

    #[test]
    fn ellipse_of_a_rectangle_of_points() {
        // 20 × 5 points of unit step: aspect 4, major axis along x
        let mut s = [0.0; 5];
        for i in 0..20 {
            for j in 0..5 {
                let (x, y) = (i as f64, j as f64);
                s[0] += x;
                s[1] += y;
                s[2] += x * x;
                s[3] += y * y;
                s[4] += x * y;
            }
        }
        let (ar, ang, _, _) = ellipse(100, &s, [1.0, 1.0]);
        assert!((ar - 4.0).abs() < 1e-9 && ang.abs() < 1e-9, "{ar} {ang}");
    }

    #[test]
    fn ks_distance_of_identical_and_disjoint_samples() {
        assert_eq!(ks_two_sample(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.0);
        assert_eq!(ks_two_sample(&[1.0, 2.0], &[5.0, 6.0]), 1.0);
    }
}
