//! Linear least squares with parameter covariances, and Student-t quantiles.
//!
//! For a design matrix X (n × p) and data y, the estimate β̂ minimises
//! ‖y − Xβ‖². It is computed through the SVD of the column-scaled design (so that
//! polynomials in physical units stay well conditioned), and
//!
//! ```text
//!   s² = RSS / (n − p),        Cov(β̂) = s² (XᵀX)⁻¹ .
//! ```
//!
//! A design whose smallest scaled singular value is below 1e-10 of the largest is
//! refused as singular (all-equal abscissae, a polynomial order the data cannot carry).

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// Result of a linear least-squares fit.
#[derive(Debug, Clone)]
pub struct LinearFit {
    /// Estimated coefficients β̂.
    pub coef: Vec<f64>,
    /// Covariance s²(XᵀX)⁻¹ of the coefficients.
    pub cov: DMatrix<f64>,
    /// Residual sum of squares.
    pub rss: f64,
    /// Degrees of freedom n − p.
    pub dof: usize,
    /// Residuals yᵢ − (Xβ̂)ᵢ.
    pub residuals: Vec<f64>,
}

impl LinearFit {
    /// Standard error of coefficient `k`.
    pub fn se(&self, k: usize) -> f64 {
        self.cov[(k, k)].max(0.0).sqrt()
    }
    /// Root-mean-square residual.
    pub fn rms(&self) -> f64 {
        if self.residuals.is_empty() {
            0.0
        } else {
            (self.rss / self.residuals.len() as f64).sqrt()
        }
    }
}

/// Solve min ‖y − Xβ‖² with covariance. Needs n > p (at least one degree of freedom,
/// otherwise no error estimate exists). `context` names the fit in error messages.
pub fn linear_lsq(x: &DMatrix<f64>, y: &[f64], context: &str) -> Result<LinearFit> {
    let (n, p) = x.shape();
    if y.len() != n {
        return Err(Error::invalid("y", format!("{context}: {} values for {n} design rows", y.len())));
    }
    if n <= p {
        return Err(Error::numerical(
            context,
            format!("{n} points for {p} parameters: need at least {} points for a fit with an error estimate", p + 1),
        ));
    }
    if x.iter().chain(y.iter()).any(|v| !v.is_finite()) {
        return Err(Error::numerical(context, "non-finite value in the data"));
    }
    // Column scaling.
    let mut scale = vec![1.0; p];
    let mut xs = x.clone();
    for j in 0..p {
        let nrm = x.column(j).norm();
        if nrm == 0.0 {
            return Err(Error::numerical(context, format!("design column {j} is identically zero (singular fit)")));
        }
        scale[j] = nrm;
        for i in 0..n {
            xs[(i, j)] /= nrm;
        }
    }
    let svd = xs.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if !(smin > 1e-10 * smax) {
        return Err(Error::numerical(
            context,
            format!(
                "singular design (condition number {:.2e}): the abscissae do not determine {p} parameters (all-equal strains, or a polynomial order too high for the points)",
                smax / smin.max(f64::MIN_POSITIVE)
            ),
        ));
    }
    let (u, vt) = (svd.u.as_ref().expect("u"), svd.v_t.as_ref().expect("v_t"));
    let yv = DVector::from_column_slice(y);
    let uty = u.transpose() * &yv;
    let mut w = DVector::zeros(p);
    for k in 0..p {
        w[k] = uty[k] / svd.singular_values[k];
    }
    let bs = vt.transpose() * w; // scaled coefficients
    let fitted = &xs * &bs;
    let residuals: Vec<f64> = (0..n).map(|i| y[i] - fitted[i]).collect();
    let rss: f64 = residuals.iter().map(|r| r * r).sum();
    let dof = n - p;
    let s2 = rss / dof as f64;
    // (XsᵀXs)⁻¹ = V Σ⁻² Vᵀ
    let mut vs = vt.transpose();
    for k in 0..p {
        let s = svd.singular_values[k];
        for i in 0..p {
            vs[(i, k)] /= s;
        }
    }
    let inv = &vs * vs.transpose();
    let mut cov = inv * s2;
    let mut coef = vec![0.0; p];
    for i in 0..p {
        coef[i] = bs[i] / scale[i];
        for j in 0..p {
            cov[(i, j)] /= scale[i] * scale[j];
        }
    }
    if coef.iter().any(|c| !c.is_finite()) || !rss.is_finite() {
        return Err(Error::numerical(context, "fit produced non-finite coefficients"));
    }
    Ok(LinearFit { coef, cov, rss, dof, residuals })
}

/// Polynomial fit y ≈ Σₖ cₖ xᵏ, k = 0..=order (coefficients in the units of x and y).
pub fn polyfit(x: &[f64], y: &[f64], order: usize, context: &str) -> Result<LinearFit> {
    let n = x.len();
    let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let xsc = if xmax > 0.0 { xmax } else { 1.0 };
    let d = DMatrix::from_fn(n, order + 1, |i, k| (x[i] / xsc).powi(k as i32));
    let mut f = linear_lsq(&d, y, context)?;
    for k in 0..=order {
        let s = xsc.powi(k as i32);
        f.coef[k] /= s;
        for j in 0..=order {
            f.cov[(k, j)] /= s * xsc.powi(j as i32);
        }
    }
    Ok(f)
}

/// Evaluate Σₖ cₖ xᵏ and its first two derivatives.
pub fn poly_eval(c: &[f64], x: f64) -> (f64, f64, f64) {
    let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
    for &ck in c.iter().rev() {
        d2 = d2 * x + 2.0 * d1;
        d1 = d1 * x + p;
        p = p * x + ck;
    }
    (p, d1, d2)
}

/// Two-sided 97.5 % quantile of Student's t with `dof` degrees of freedom (the
/// factor for a 95 % interval). Exact table for dof ≤ 30, Cornish–Fisher expansion
/// (Abramowitz & Stegun 26.7.5) above; error < 1e-4.
pub fn t975(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010, 2.1788,
        2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860, 2.0796, 2.0739, 2.0687, 2.0639,
        2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
    ];
    if dof == 0 {
        return f64::INFINITY;
    }
    if dof <= 30 {
        return T[dof - 1];
    }
    let z: f64 = 1.959_963_984_540_054;
    let v = dof as f64;
    z + (z.powi(3) + z) / (4.0 * v)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / (384.0 * v.powi(3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyfit_recovers_exact_polynomial_with_zero_error() {
        let x: Vec<f64> = (0..9).map(|i| -0.04 + 0.01 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|v| 1.0 - 2.0 * v + 300.0 * v * v + 5e3 * v.powi(3)).collect();
        let f = polyfit(&x, &y, 3, "t").unwrap();
        for (a, b) in f.coef.iter().zip([1.0, -2.0, 300.0, 5e3]) {
            assert!((a - b).abs() < 1e-8 * b.abs().max(1.0), "{a} vs {b}");
        }
        assert!(f.se(2) < 1e-6);
        let (p, d1, d2) = poly_eval(&f.coef, 0.01);
        assert!((p - (1.0 - 0.02 + 0.03 + 5e-3)).abs() < 1e-9);
        assert!((d1 - (-2.0 + 6.0 + 1.5)).abs() < 1e-7);
        assert!((d2 - (600.0 + 300.0)).abs() < 1e-5);
    }

    #[test]
    fn all_equal_abscissae_and_too_few_points_are_refused() {
        let e = polyfit(&[0.01; 5], &[1.0, 2.0, 3.0, 4.0, 5.0], 2, "fit").unwrap_err().to_string();
        assert!(e.contains("singular"), "{e}");
        let e = polyfit(&[0.0, 0.01, 0.02], &[1.0, 2.0, 3.0], 2, "fit").unwrap_err().to_string();
        assert!(e.contains("at least 4 points"), "{e}");
    }

    #[test]
    fn t_quantiles_match_tables() {
        assert!((t975(1) - 12.706).abs() < 1e-3);
        assert!((t975(10) - 2.228).abs() < 1e-3);
        assert!((t975(40) - 2.0211).abs() < 1e-3);
        assert!((t975(120) - 1.9799).abs() < 1e-3);
    }
}
