//! A Gaussian-process surrogate that reports its own uncertainty.
//!
//! The seed trained twenty small neural networks on hundreds of DEM runs and used
//! their spread as the uncertainty (section 2.2.5.3.13). We instead model the DEM as
//! the analytic mean-field model plus a *discrepancy* learned by a Gaussian process
//! over the log-normalised parameters α ∈ [0,1]³:
//!
//! ```text
//! f_DEM(α) ≈ f_MF(α) + δ(α),   δ ~ GP(m, σ_f² k(α, α')),  k = exp(−|α − α'|²/(2ℓ²))
//! ```
//!
//! with a constant mean m (the mean discrepancy), noise variance σ_n² (the DEM's
//! run-to-run scatter) and ℓ chosen by maximising the marginal likelihood on a grid.
//! Because f_MF already carries the shape of the map, a handful of DEM runs suffices;
//! the posterior variance is the surrogate's own uncertainty.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// A fitted Gaussian process with a constant mean.
#[derive(Debug, Clone)]
pub struct Gp {
    x: Vec<[f64; 3]>,
    alpha: DVector<f64>,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    mean: f64,
    signal_var: f64,
    /// Length scale ℓ (α units).
    pub length: f64,
    /// Noise variance σ_n².
    pub noise_var: f64,
}

fn kern(a: &[f64; 3], b: &[f64; 3], l: f64) -> f64 {
    let d2 = (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2);
    (-0.5 * d2 / (l * l)).exp()
}

impl Gp {
    /// Fit to `(x, y)` with noise standard deviation `noise_sd` and a prior signal
    /// standard deviation at least `min_signal_sd`. The length scale is chosen from
    /// {0.15, 0.25, 0.4, 0.6, 1.0} by marginal likelihood (0.4 with fewer than 3 points).
    pub fn fit(x: &[[f64; 3]], y: &[f64], noise_sd: f64, min_signal_sd: f64) -> Result<Gp> {
        let n = x.len();
        if n == 0 || y.len() != n {
            return Err(Error::invalid("surrogate", format!("need matching, non-empty samples ({n} inputs, {} outputs)", y.len())));
        }
        if y.iter().chain(x.iter().flatten()).any(|v| !v.is_finite()) {
            return Err(Error::numerical("surrogate", "non-finite training data"));
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let signal_var = var.max(min_signal_sd * min_signal_sd);
        let noise_var = (noise_sd * noise_sd).max(1e-12 * signal_var);
        let lengths: &[f64] = if n < 3 { &[0.4] } else { &[0.15, 0.25, 0.4, 0.6, 1.0] };
        let mut best: Option<(f64, Gp)> = None;
        for &l in lengths {
            let k = DMatrix::from_fn(n, n, |i, j| signal_var * kern(&x[i], &x[j], l) + if i == j { noise_var } else { 0.0 });
            let Some(chol) = k.cholesky() else { continue };
            let r = DVector::from_iterator(n, y.iter().map(|v| v - mean));
            let alpha = chol.solve(&r);
            let logdet: f64 = (0..n).map(|i| chol.l_dirty()[(i, i)].ln()).sum::<f64>() * 2.0;
            let lml = -0.5 * r.dot(&alpha) - 0.5 * logdet;
            let gp = Gp { x: x.to_vec(), alpha, chol, mean, signal_var, length: l, noise_var };
            if best.as_ref().map_or(true, |(b, _)| lml > *b) {
                best = Some((lml, gp));
            }
        }
        best.map(|b| b.1).ok_or_else(|| Error::numerical("surrogate", "covariance matrix not positive definite"))
    }

    /// Posterior mean and standard deviation at `x`.
    pub fn predict(&self, x: &[f64; 3]) -> (f64, f64) {
        let n = self.x.len();
        let ks = DVector::from_iterator(n, self.x.iter().map(|xi| self.signal_var * kern(xi, x, self.length)));
        let mu = self.mean + ks.dot(&self.alpha);
        let v = self.chol.solve(&ks);
        let var = (self.signal_var - ks.dot(&v)).max(0.0);
        (mu, var.sqrt())
    }

    /// Number of training points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the GP has no training points (never true for a fitted GP).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// Bounded Nelder–Mead minimisation of `f` over the unit box [0,1]^d (d ≤ 3), started
/// from `x0` with initial step `step`. Returns (x, f(x)).
pub fn nelder_mead(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: f64, iters: usize) -> (Vec<f64>, f64) {
    let d = x0.len();
    let clamp = |v: &mut Vec<f64>| v.iter_mut().for_each(|x| *x = x.clamp(0.0, 1.0));
    let mut simplex: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..d {
        let mut p = x0.to_vec();
        p[i] += if p[i] + step <= 1.0 { step } else { -step };
        clamp(&mut p);
        simplex.push(p);
    }
    let mut vals: Vec<f64> = simplex.iter().map(|p| f(p)).collect();
    for _ in 0..iters {
        let mut idx: Vec<usize> = (0..=d).collect();
        idx.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        simplex = idx.iter().map(|&i| simplex[i].clone()).collect();
        vals = idx.iter().map(|&i| vals[i]).collect();
        let spread = (vals[d] - vals[0]).abs();
        let size = simplex.iter().skip(1).map(|p| p.iter().zip(&simplex[0]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
        if size < 1e-7 || (spread < 1e-14 && size < 1e-4) {
            break;
        }
        let centroid: Vec<f64> = (0..d).map(|k| simplex[..d].iter().map(|p| p[k]).sum::<f64>() / d as f64).collect();
        let along = |t: f64| {
            let mut p: Vec<f64> = (0..d).map(|k| centroid[k] + t * (simplex[d][k] - centroid[k])).collect();
            clamp(&mut p);
            p
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        if fr < vals[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            if fe < fr {
                simplex[d] = xe;
                vals[d] = fe;
            } else {
                simplex[d] = xr;
                vals[d] = fr;
            }
        } else if fr < vals[d - 1] {
            simplex[d] = xr;
            vals[d] = fr;
        } else {
            let xc = along(if fr < vals[d] { -0.5 } else { 0.5 });
            let fc = f(&xc);
            if fc < vals[d].min(fr) {
                simplex[d] = xc;
                vals[d] = fc;
            } else {
                for i in 1..=d {
                    let p: Vec<f64> = (0..d).map(|k| simplex[0][k] + 0.5 * (simplex[i][k] - simplex[0][k])).collect();
                    vals[i] = f(&p);
                    simplex[i] = p;
                }
            }
        }
    }
    let i = (0..=d).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap_or(0);
    (simplex[i].clone(), vals[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gp_interpolates_and_its_uncertainty_grows_away_from_data() {
        let f = |x: &[f64; 3]| (3.0 * x[0]).sin() + 0.5 * x[2];
        let xs: Vec<[f64; 3]> = (0..20).map(|i| [(i as f64 * 0.37) % 1.0, (i as f64 * 0.61) % 1.0, (i as f64 * 0.83) % 1.0]).collect();
        let ys: Vec<f64> = xs.iter().map(f).collect();
        let gp = Gp::fit(&xs, &ys, 1e-4, 1e-3).unwrap();
        let (m, s) = gp.predict(&xs[3]);
        assert!((m - ys[3]).abs() < 1e-3 && s < 1e-2, "{m} {s}");
        let p = [0.52, 0.33, 0.41];
        let (m, s) = gp.predict(&p);
        assert!((m - f(&p)).abs() < 0.05 && (m - f(&p)).abs() < 4.0 * s + 1e-3, "{m} vs {} ± {s}", f(&p));
        // one point: the constant mean, with the prior uncertainty far away
        let gp1 = Gp::fit(&[[0.5, 0.5, 0.5]], &[0.02], 1e-3, 0.01).unwrap();
        let (m1, s1) = gp1.predict(&[0.0, 1.0, 0.0]);
        assert!((m1 - 0.02).abs() < 1e-3 && s1 > 0.005);
    }

    #[test]
    fn gp_refuses_bad_data() {
        assert!(Gp::fit(&[], &[], 0.1, 0.1).is_err());
        assert!(Gp::fit(&[[0.0; 3]], &[f64::NAN], 0.1, 0.1).is_err());
    }

    #[test]
    fn nelder_mead_finds_a_bounded_minimum() {
        let f = |x: &[f64]| (x[0] - 0.3).powi(2) + 2.0 * (x[1] - 0.8).powi(2) + (x[2] + 0.5).powi(2);
        let (x, v) = nelder_mead(&f, &[0.5, 0.5, 0.5], 0.2, 500);
        assert!((x[0] - 0.3).abs() < 1e-3 && (x[1] - 0.8).abs() < 1e-3 && x[2].abs() < 1e-3, "{x:?}");
        assert!((v - 0.25).abs() < 1e-5);
    }
}
