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

/// The energy–strain fitter used by the 0 K energy route. This is the elastic stage's
/// API (`crate::elastic::energy_strain`); until that module lands, a minimal local
/// version with the same names stands in, and switching is this one module.
pub mod es {
    use crate::error::{Error, Result};

    /// Strain modes of seed Eq. 11, 13, 16.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum StrainMode {
        /// Hydrostatic (Eq. 11).
        Volume,
        /// Volume-conserving tetragonal (Eq. 13).
        Tetragonal,
        /// Volume-conserving orthorhombic (Eq. 16).
        Orthorhombic,
    }
    /// One energy–strain point (SI).
    #[derive(Debug, Clone, Copy)]
    pub struct EnergyPoint {
        /// Mode.
        pub mode: StrainMode,
        /// ⟨100⟩ axis.
        pub axis: usize,
        /// Strain δ.
        pub strain: f64,
        /// Cell volume, m³.
        pub volume_m3: f64,
        /// Cell energy, J.
        pub energy_j: f64,
    }
    /// Fit options.
    #[derive(Debug, Clone, Default)]
    pub struct FitOptions {
        /// Polynomial order (0: default 4).
        pub poly_order: usize,
        /// Largest strain used.
        pub max_strain: Option<f64>,
    }
    /// A value with its standard error.
    #[derive(Debug, Clone, Copy)]
    pub struct Estimate {
        /// Value.
        pub value: f64,
        /// Standard error.
        pub stderr: f64,
    }
    /// Cubic constants.
    #[derive(Debug, Clone)]
    pub struct CubicFit {
        /// B.
        pub b: Estimate,
        /// C′.
        pub cprime: Estimate,
        /// C44.
        pub c44: Estimate,
        /// C11.
        pub c11: Estimate,
        /// C12.
        pub c12: Estimate,
    }

    fn polyfit(x: &[f64], y: &[f64], order: usize) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = x.len();
        let m = order + 1;
        if n <= m {
            return Err(Error::numerical("energy–strain fit", format!("{n} points for {m} coefficients")));
        }
        let a = nalgebra::DMatrix::from_fn(n, m, |i, j| x[i].powi(j as i32));
        let yv = nalgebra::DVector::from_column_slice(y);
        let ata = a.transpose() * &a;
        let inv = ata.try_inverse().ok_or_else(|| Error::numerical("energy–strain fit", "singular normal matrix"))?;
        let c = &inv * a.transpose() * &yv;
        let r = &yv - &a * &c;
        let s2 = r.norm_squared() / (n - m) as f64;
        let se = (0..m).map(|j| (s2 * inv[(j, j)]).sqrt()).collect();
        Ok((c.iter().copied().collect(), se))
    }

    /// Fit B (Eq. 12), C′ (Eq. 15), C44 (Eq. 18); C11 = B + 4C′/3, C12 = B − 2C′/3.
    pub fn fit_cubic(points: &[EnergyPoint], opts: &FitOptions) -> Result<CubicFit> {
        let order = if opts.poly_order == 0 { 4 } else { opts.poly_order };
        let sel = |m: StrainMode| points.iter().filter(move |p| p.mode == m && opts.max_strain.map(|s| p.strain.abs() <= s + 1e-15).unwrap_or(true));
        // B = V0 E''(V0), with E a polynomial in x = V/Vref − 1.
        let vol: Vec<_> = sel(StrainMode::Volume).collect();
        let vref = vol.iter().map(|p| p.volume_m3).sum::<f64>() / vol.len().max(1) as f64;
        let x: Vec<f64> = vol.iter().map(|p| p.volume_m3 / vref - 1.0).collect();
        let y: Vec<f64> = vol.iter().map(|p| p.energy_j).collect();
        let (c, se) = polyfit(&x, &y, order.min(3))?;
        let d1 = |x: f64| (1..c.len()).map(|j| j as f64 * c[j] * x.powi(j as i32 - 1)).sum::<f64>();
        let d2 = |x: f64| (2..c.len()).map(|j| (j * (j - 1)) as f64 * c[j] * x.powi(j as i32 - 2)).sum::<f64>();
        let mut x0 = 0.0;
        for _ in 0..50 {
            x0 -= d1(x0) / d2(x0);
        }
        let v0 = vref * (1.0 + x0);
        let b = v0 * d2(x0) / (vref * vref);
        let b_se = v0 * 2.0 * se[2] / (vref * vref);
        let shear = |m: StrainMode| -> Result<Estimate> {
            let mut vals = vec![];
            let mut errs = vec![];
            for axis in 0..3 {
                let ps: Vec<_> = sel(m).filter(|p| p.axis == axis).collect();
                if ps.is_empty() {
                    continue;
                }
                let v = ps.iter().map(|p| p.volume_m3).sum::<f64>() / ps.len() as f64;
                let x: Vec<f64> = ps.iter().map(|p| p.strain).collect();
                let y: Vec<f64> = ps.iter().map(|p| p.energy_j).collect();
                let (c, se) = polyfit(&x, &y, order)?;
                vals.push(c[2] / (2.0 * v));
                errs.push(se[2] / (2.0 * v));
            }
            let (m_, s_) = super::mean_se(&vals);
            let e = errs.iter().fold(0.0f64, |a, b| a.max(*b));
            Ok(Estimate { value: m_, stderr: (s_ * s_ + e * e).sqrt() })
        };
        let cp = shear(StrainMode::Tetragonal)?;
        let c44 = shear(StrainMode::Orthorhombic)?;
        let c11 = Estimate { value: b + 4.0 * cp.value / 3.0, stderr: (b_se.powi(2) + (4.0 * cp.stderr / 3.0).powi(2)).sqrt() };
        let c12 = Estimate { value: b - 2.0 * cp.value / 3.0, stderr: (b_se.powi(2) + (2.0 * cp.stderr / 3.0).powi(2)).sqrt() };
        Ok(CubicFit { b: Estimate { value: b, stderr: b_se }, cprime: cp, c44, c11, c12 })
    }
}
