//! The fits the cross-checks use: least-squares lines (stress–strain route, MD) and the
//! bridge to the elastic stage's energy–strain and Wachtman fitters.

use crate::error::{Error, Result};

/// Least-squares line y = a + b·x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Intercept.
    pub a: f64,
    /// Slope.
    pub b: f64,
    /// Standard error of the slope (from the residuals; 0 with two points).
    pub se_b: f64,
}

/// Ordinary least squares: b = Σ(x−x̄)(y−ȳ)/Σ(x−x̄)², s_b² = Σr²/((n−2) Σ(x−x̄)²).
pub fn line(x: &[f64], y: &[f64], context: &str) -> Result<Line> {
    let n = x.len();
    if n != y.len() || n < 2 {
        return Err(Error::numerical(context, format!("line fit needs ≥ 2 paired points, got {} and {}", x.len(), y.len())));
    }
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(Error::numerical(context, "non-finite value in line fit"));
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return Err(Error::numerical(context, "all strains equal: slope undetermined"));
    }
    let sxy: f64 = x.iter().zip(y).map(|(u, v)| (u - mx) * (v - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let se_b = if n > 2 {
        let ss: f64 = x.iter().zip(y).map(|(u, v)| (v - a - b * u).powi(2)).sum();
        (ss / ((n - 2) as f64 * sxx)).sqrt()
    } else {
        0.0
    };
    Ok(Line { a, b, se_b })
}

/// Mean and standard error of the mean (0 for one value).
pub fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_recovers_slope_and_refuses_degenerate_input() {
        let x = [-0.01, -0.005, 0.0, 0.005, 0.01];
        let y: Vec<f64> = x.iter().map(|e| 1e6 + 247e9 * e).collect();
        let l = line(&x, &y, "t").unwrap();
        assert!((l.b - 247e9).abs() < 1e-3 * 247e9 && l.se_b < 1.0);
        assert!(line(&[0.1, 0.1], &[1.0, 2.0], "t").is_err());
        assert!(line(&[0.1, f64::NAN], &[1.0, 2.0], "t").is_err());
        let (m, se) = mean_se(&[1.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((se - 1.0).abs() < 1e-12);
    }
}

/// The energy–strain fitter of the 0 K energy route: the elastic stage's (seed Eq. 9–18).
pub mod es {
    pub use crate::elastic::energy_strain::{fit_cubic, CubicFit, EnergyPoint, Estimate, FitOptions, StrainMode};
}
