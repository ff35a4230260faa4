//! Wachtman's temperature dependence of an elastic constant (seed Eq. 20):
//!
//! ```text
//!   C(T) = C⁰ − B · T · exp(−T_M / T)                                 (Eq. 20)
//! ```
//!
//! C⁰ is the 0 K constant, B (Pa/K) relates to the Grüneisen parameter and T_M (K)
//! to the Debye temperature of the mode. At T = 0 the softening term is 0 exactly
//! (evaluated as such, never as 0·exp(−∞)); for T ≪ T_M the exponential underflows
//! to 0 without producing NaN.
//!
//! **Fit.** Nonlinear least squares by variable projection: for fixed T_M the model
//! is linear in (C⁰, B), so the residual sum of squares RSS(T_M) is profiled over a
//! logarithmic grid 0, 1 K … 20·T_max and refined by golden-section search. The
//! parameter covariance is s²(JᵀJ)⁻¹ with the Jacobian
//! J = [1, −T e^{−T_M/T}, B e^{−T_M/T}] and s² = RSS/(n − 3).
//!
//! **Honest intervals.** A 95 % profile interval for T_M is the set where
//! RSS(T_M) ≤ RSS_min (1 + t²/(n − 3)). When it reaches the end of the grid, or
//! spans more than a factor of 3, the data do not determine T_M (e.g. C₁₂ of Ni,
//! which is nearly flat), and this is reported.
//! [`WachtmanFit::ci`] is the union of the delta-method interval and the envelope of
//! the linear (C⁰, B) intervals over every T_M in the profile interval, so a free T_M
//! widens the band instead of hiding behind a precise-looking number. Residuals of
//! measured series are usually correlated (smooth systematic misfit, e.g. the
//! magnetic anomaly of Ni near its Curie point); s² is therefore inflated by the
//! AR(1) factor (1 + ρ)/(1 − ρ), ρ the lag-1 autocorrelation of the residuals in
//! temperature order, both in the covariance and in the profile threshold.

use nalgebra::{DMatrix, Matrix3};
use serde::Serialize;

use super::lsq::{linear_lsq, t975};
use crate::error::{Error, Result};

/// Softening shape g(T) = T·exp(−T_M/T), 0 for T ≤ 0.
pub fn shape(t: f64, tm: f64) -> f64 {
    if t <= 0.0 {
        0.0
    } else {
        t * (-tm / t).exp()
    }
}

/// One point of the T_M profile inside the 95 % profile interval.
#[derive(Debug, Clone, Serialize)]
pub struct ProfilePoint {
    /// T_M, K.
    pub tm: f64,
    /// C⁰ at this T_M, Pa.
    pub c0: f64,
    /// B at this T_M, Pa/K.
    pub b: f64,
    /// Covariance of (C⁰, B) at fixed T_M.
    pub cov: [[f64; 2]; 2],
}

/// Where a temperature lies relative to the data.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Extrapolation {
    /// T outside [T_min, T_max] of the data.
    pub outside: bool,
    /// Distance outside the range, K (0 inside).
    pub beyond_k: f64,
    /// `beyond_k` / (T_max − T_min).
    pub ratio: f64,
    /// More than 25 % of the data's span outside: "far" extrapolation.
    pub far: bool,
}

/// A Wachtman fit.
#[derive(Debug, Clone, Serialize)]
pub struct WachtmanFit {
    /// C⁰, Pa.
    pub c0: f64,
    /// B, Pa/K.
    pub b: f64,
    /// T_M, K.
    pub tm: f64,
    /// Covariance of (C⁰, B, T_M) (SI). When JᵀJ is singular (T_M not determined)
    /// the T_M variance is taken from the profile interval and its correlations set to 0.
    pub cov: [[f64; 3]; 3],
    /// RMS residual, Pa.
    pub rms: f64,
    /// Residuals, Pa.
    pub residuals: Vec<f64>,
    /// Number of points.
    pub n: usize,
    /// 95 % profile interval of T_M, K.
    pub tm_interval: (f64, f64),
    /// T_M is determined by the data: its profile interval closes inside the grid
    /// and spans less than a factor of 3.
    pub tm_determined: bool,
    /// B is distinguishable from 0 (|B| > 2σ).
    pub b_determined: bool,
    /// Temperature range of the data, K.
    pub t_range: (f64, f64),
    /// Profile points inside the interval (for the band).
    pub profile: Vec<ProfilePoint>,
    /// t quantile used (95 %, n − 3 dof).
    pub t_factor: f64,
    /// Lag-1 autocorrelation ρ of the residuals in temperature order (clamped to
    /// [0, 0.95]): systematic misfit, not independent noise.
    pub residual_autocorrelation: f64,
    /// Variance inflation (1 + ρ)/(1 − ρ) applied to s² (AR(1) correction), so that
    /// correlated residuals do not give intervals that only look precise.
    pub variance_inflation: f64,
}

struct Lin {
    c0: f64,
    b: f64,
    rss: f64,
    cov: [[f64; 2]; 2],
}

fn lin_fit(t: &[f64], c: &[f64], tm: f64) -> Option<Lin> {
    let x = DMatrix::from_fn(t.len(), 2, |i, j| if j == 0 { 1.0 } else { -shape(t[i], tm) });
    let f = linear_lsq(&x, c, "Wachtman").ok()?;
    // `f.cov` carries s² with n − 2 dof; the caller rescales to the 3-parameter s².
    Some(Lin {
        c0: f.coef[0],
        b: f.coef[1],
        rss: f.rss,
        cov: [[f.cov[(0, 0)], f.cov[(0, 1)]], [f.cov[(1, 0)], f.cov[(1, 1)]]],
    })
}

/// Fit Eq. 20 to a temperature series (K, Pa). Needs ≥ 4 points (3 parameters and one
/// degree of freedom), T ≥ 0, finite values and at least 3 distinct temperatures.
pub fn fit_wachtman(t_k: &[f64], c_pa: &[f64]) -> Result<WachtmanFit> {
    let ctx = "Wachtman fit (Eq. 20)";
    if t_k.len() != c_pa.len() {
        return Err(Error::invalid("c_pa", format!("{} temperatures, {} values", t_k.len(), c_pa.len())));
    }
    let n = t_k.len();
    if let Some(i) = (0..n).find(|&i| !t_k[i].is_finite() || !c_pa[i].is_finite()) {
        return Err(Error::numerical(ctx, format!("non-finite value at point {i} (T = {}, C = {})", t_k[i], c_pa[i])));
    }
    if let Some(i) = (0..n).find(|&i| t_k[i] < 0.0) {
        return Err(Error::numerical(ctx, format!("negative temperature {} K at point {i}", t_k[i])));
    }
    if n < 4 {
        return Err(Error::numerical(ctx, format!("{n} points for 3 parameters: need at least 4")));
    }
    let mut ts: Vec<f64> = t_k.to_vec();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    if ts.len() < 3 {
        return Err(Error::numerical(ctx, format!("{} distinct temperatures cannot determine 3 parameters (all-equal temperatures?)", ts.len())));
    }
    let (tmin, tmax) = (ts[0], ts[ts.len() - 1]);
    let tm_hi = 20.0 * tmax;
    let mut grid = vec![0.0];
    let ng = 240;
    for k in 0..ng {
        grid.push((tm_hi.ln() * k as f64 / (ng - 1) as f64).exp()); // 1 K … 20 T_max
    }
    let prof: Vec<(f64, Option<Lin>)> = grid.iter().map(|&tm| (tm, lin_fit(t_k, c_pa, tm))).collect();
    let (ibest, _) = prof
        .iter()
        .enumerate()
        .filter_map(|(i, (_, l))| l.as_ref().map(|l| (i, l.rss)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| Error::numerical(ctx, "no temperature scale T_M gives a regular fit"))?;
    // Golden-section refinement between the neighbours.
    let (mut a, mut b) = (grid[ibest.saturating_sub(1)], grid[(ibest + 1).min(grid.len() - 1)]);
    let rss = |tm: f64| lin_fit(t_k, c_pa, tm).map_or(f64::INFINITY, |l| l.rss);
    let gr = 0.618_033_988_749_895;
    let mut x1 = b - gr * (b - a);
    let mut x2 = a + gr * (b - a);
    let (mut f1, mut f2) = (rss(x1), rss(x2));
    for _ in 0..80 {
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - gr * (b - a);
            f1 = rss(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + gr * (b - a);
            f2 = rss(x2);
        }
    }
    let mut tm = 0.5 * (a + b);
    if rss(grid[ibest]) < rss(tm) {
        tm = grid[ibest];
    }
    let best = lin_fit(t_k, c_pa, tm).ok_or_else(|| Error::numerical(ctx, "singular fit at the optimum"))?;
    let dof = n - 3;
    let residuals: Vec<f64> = (0..n).map(|i| c_pa[i] - (best.c0 - best.b * shape(t_k[i], tm))).collect();
    let rho = lag1_autocorrelation(t_k, &residuals);
    let inflation = (1.0 + rho) / (1.0 - rho);
    let s2 = inflation * best.rss / dof as f64;
    let tf = t975(dof);
    // Profile interval.
    let thresh = best.rss * (1.0 + inflation * tf * tf / dof as f64) + f64::MIN_POSITIVE;
    let mut profile = Vec::new();
    let (mut lo, mut hi) = (tm, tm);
    let mut touches_edge = false;
    let rescale = |cov: [[f64; 2]; 2], rss_k: f64| {
        // linear_lsq scaled by its own s² (dof n−2); use the global s² instead.
        let own = rss_k / (n - 2) as f64;
        let f = if own > 0.0 { s2 / own } else { 0.0 };
        [[cov[0][0] * f, cov[0][1] * f], [cov[1][0] * f, cov[1][1] * f]]
    };
    for (k, (g, l)) in prof.iter().enumerate() {
        if let Some(l) = l {
            if l.rss <= thresh {
                lo = lo.min(*g);
                hi = hi.max(*g);
                if k == 0 || k == prof.len() - 1 {
                    touches_edge = true;
                }
                profile.push(ProfilePoint { tm: *g, c0: l.c0, b: l.b, cov: rescale(l.cov, l.rss) });
            }
        }
    }
    profile.push(ProfilePoint { tm, c0: best.c0, b: best.b, cov: rescale(best.cov, best.rss) });
    // Full covariance.
    let mut jtj: Matrix3<f64> = Matrix3::zeros();
    for &ti in t_k {
        let e = if ti <= 0.0 { 0.0 } else { (-tm / ti).exp() };
        let j = [1.0, -shape(ti, tm), best.b * e];
        for r in 0..3 {
            for c in 0..3 {
                jtj[(r, c)] += j[r] * j[c];
            }
        }
    }
    let inv = jtj.try_inverse().filter(|m| m.iter().all(|v| v.is_finite()) && m[(2, 2)] >= 0.0);
    let lin_cov = rescale(best.cov, best.rss);
    let tm_var_profile = ((hi - lo) / (2.0 * tf)).powi(2);
    let mut cov = [[0.0; 3]; 3];
    let mut singular = true;
    if let Some(m) = inv {
        let var_tm = m[(2, 2)] * s2;
        if var_tm.is_finite() && !touches_edge {
            singular = false;
            for r in 0..3 {
                for c in 0..3 {
                    cov[r][c] = m[(r, c)] * s2;
                }
            }
        }
    }
    if singular {
        cov[0][0] = lin_cov[0][0];
        cov[0][1] = lin_cov[0][1];
        cov[1][0] = lin_cov[1][0];
        cov[1][1] = lin_cov[1][1];
        cov[2][2] = tm_var_profile;
    }
    let tm_determined = !touches_edge && !singular && hi < 3.0 * lo;
    let b_determined = best.b.abs() > 2.0 * cov[1][1].max(0.0).sqrt();
    let rms = (residuals.iter().map(|r| r * r).sum::<f64>() / n as f64).sqrt();
    Ok(WachtmanFit {
        c0: best.c0,
        b: best.b,
        tm,
        cov,
        rms,
        residuals,
        n,
        tm_interval: (lo, hi),
        tm_determined,
        b_determined,
        t_range: (tmin, tmax),
        profile,
        t_factor: tf,
        residual_autocorrelation: rho,
        variance_inflation: inflation,
    })
}

/// Lag-1 autocorrelation of the residuals in temperature order, clamped to [0, 0.95].
fn lag1_autocorrelation(t: &[f64], r: &[f64]) -> f64 {
    let mut idx: Vec<usize> = (0..t.len()).collect();
    idx.sort_by(|&a, &b| t[a].total_cmp(&t[b]));
    let m = r.iter().sum::<f64>() / r.len() as f64;
    let c0: f64 = r.iter().map(|x| (x - m).powi(2)).sum();
    if !(c0 > 0.0) {
        return 0.0;
    }
    let c1: f64 = idx.windows(2).map(|w| (r[w[0]] - m) * (r[w[1]] - m)).sum();
    (c1 / c0).clamp(0.0, 0.95)
}

impl WachtmanFit {
    /// C(T), Pa.
    pub fn eval(&self, t_k: f64) -> f64 {
        self.c0 - self.b * shape(t_k, self.tm)
    }

    /// Softening C⁰ − C(T) = B·T·e^{−T_M/T}, Pa.
    pub fn softening(&self, t_k: f64) -> f64 {
        self.b * shape(t_k, self.tm)
    }

    fn interval(&self, t: f64, with_c0: bool) -> (f64, f64) {
        let w = if with_c0 { 1.0 } else { 0.0 };
        let center = |c0: f64, b: f64, tm: f64| w * c0 - b * shape(t, tm);
        let f = center(self.c0, self.b, self.tm);
        let e = if t <= 0.0 { 0.0 } else { (-self.tm / t).exp() };
        let g = [w, -shape(t, self.tm), self.b * e];
        let mut var = 0.0;
        for r in 0..3 {
            for c in 0..3 {
                var += g[r] * self.cov[r][c] * g[c];
            }
        }
        let h = self.t_factor * var.max(0.0).sqrt();
        let (mut lo, mut hi) = (f - h, f + h);
        for p in &self.profile {
            let a = [w, -shape(t, p.tm)];
            let v = a[0] * a[0] * p.cov[0][0] + 2.0 * a[0] * a[1] * p.cov[0][1] + a[1] * a[1] * p.cov[1][1];
            let fc = center(p.c0, p.b, p.tm);
            let hh = self.t_factor * v.max(0.0).sqrt();
            lo = lo.min(fc - hh);
            hi = hi.max(fc + hh);
        }
        (lo, hi)
    }

    /// 95 % confidence interval of C(T), Pa (module docs).
    pub fn ci(&self, t_k: f64) -> (f64, f64) {
        self.interval(t_k, true)
    }

    /// 95 % confidence interval of −softening, i.e. of C(T) − C⁰, Pa (for shifting C⁰).
    pub fn delta_ci(&self, t_k: f64) -> (f64, f64) {
        self.interval(t_k, false)
    }

    /// Standard errors of (C⁰, B, T_M).
    pub fn stderr(&self) -> [f64; 3] {
        [self.cov[0][0].max(0.0).sqrt(), self.cov[1][1].max(0.0).sqrt(), self.cov[2][2].max(0.0).sqrt()]
    }

    /// Where `t_k` lies relative to the fitted data.
    pub fn extrapolation(&self, t_k: f64) -> Extrapolation {
        let (a, b) = self.t_range;
        let beyond = if t_k > b { t_k - b } else if t_k < a { a - t_k } else { 0.0 };
        let span = (b - a).max(1e-300);
        let ratio = beyond / span;
        Extrapolation { outside: beyond > 0.0, beyond_k: beyond, ratio, far: ratio > 0.25 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    fn series(c0: f64, b: f64, tm: f64, noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let nd = Normal::new(0.0, noise).unwrap();
        let t: Vec<f64> = (0..40).map(|i| 20.0 * i as f64).collect();
        let c = t.iter().map(|&x| c0 - b * shape(x, tm) + nd.sample(&mut rng)).collect();
        (t, c)
    }

    #[test]
    fn known_parameters_are_recovered_within_their_errors() {
        let (t, c) = series(250e9, 0.035e9, 180.0, 0.1e9, 7);
        let f = fit_wachtman(&t, &c).unwrap();
        let se = f.stderr();
        assert!((f.c0 - 250e9).abs() < 3.0 * se[0], "{} ± {}", f.c0, se[0]);
        assert!((f.b - 0.035e9).abs() < 3.0 * se[1], "{} ± {}", f.b, se[1]);
        assert!((f.tm - 180.0).abs() < 3.0 * se[2], "{} ± {}", f.tm, se[2]);
        assert!(f.tm_determined && f.b_determined);
        let truth = 250e9 - 0.035e9 * shape(873.0, 180.0);
        let (lo, hi) = f.ci(873.0);
        assert!(lo < truth && truth < hi, "{lo} {truth} {hi}");
        assert!(f.extrapolation(873.0).outside && !f.extrapolation(873.0).far);
    }

    #[test]
    fn zero_and_tiny_temperatures_do_not_produce_nan() {
        let (t, c) = series(250e9, 0.035e9, 180.0, 0.1e9, 1);
        let f = fit_wachtman(&t, &c).unwrap();
        for x in [0.0, 1e-300, 1e-3, 1.0] {
            assert!(f.eval(x).is_finite());
            let (lo, hi) = f.ci(x);
            assert!(lo.is_finite() && hi.is_finite() && lo <= hi);
        }
        assert_eq!(shape(0.0, 0.0), 0.0);
        assert_eq!(shape(1e-3, 500.0), 0.0); // underflow, not NaN
    }

    #[test]
    fn flat_series_reports_free_tm_and_a_wide_band() {
        let (t, c) = series(150e9, 0.0, 300.0, 0.2e9, 3);
        let f = fit_wachtman(&t, &c).unwrap();
        assert!(!f.tm_determined || !f.b_determined, "{f:?}");
        let (lo, hi) = f.ci(873.0);
        assert!(hi - lo > 0.4e9, "{lo} {hi}");
    }

    #[test]
    fn too_few_points_and_equal_temperatures_are_refused() {
        assert!(fit_wachtman(&[0.0, 100.0, 200.0], &[1.0, 0.9, 0.8]).unwrap_err().to_string().contains("at least 4"));
        let e = fit_wachtman(&[300.0; 5], &[1.0, 0.9, 0.8, 0.7, 0.6]).unwrap_err().to_string();
        assert!(e.contains("distinct"), "{e}");
        let e = fit_wachtman(&[0.0, 100.0, 200.0, f64::NAN], &[1.0; 4]).unwrap_err().to_string();
        assert!(e.contains("non-finite"), "{e}");
    }
}
