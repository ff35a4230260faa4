//! Bulk modulus from energy–volume data: the seed's polynomial curvature (Eq. 12)
//! and a third-order Birch–Murnaghan equation of state, side by side.
//!
//! **Polynomial (seed Eq. 12).** E(V) is fitted by a polynomial of order p in
//! u = V/V_r − 1 (V_r the mean volume); V₀ is the minimum (E′(V₀) = 0, E″ > 0) and
//!
//! ```text
//!   B = V₀ · d²E/dV² |_{V₀}                                          (Eq. 12)
//! ```
//!
//! **Birch–Murnaghan, third order.**
//!
//! ```text
//!   E(V) = E₀ + (9 V₀ B₀ / 16) { [η − 1]³ B₀′ + [η − 1]² (6 − 4η) },   η = (V₀/V)^{2/3}
//! ```
//!
//! is a cubic polynomial in V^{−2/3}, so it is fitted *linearly* as
//! E = Σₖ pₖ yᵏ (k ≤ 3) with y = (V_r/V)^{2/3} − 1, and V₀, B₀ = V₀E″(V₀) and
//! B₀′ = dB/dP follow from the polynomial. Both standard errors come from the
//! coefficient covariance by the delta method (numerical gradient of B with respect
//! to the coefficients, V₀ re-solved each time).

use serde::Serialize;

use super::energy_strain::Estimate;
use super::lsq::{poly_eval, polyfit, LinearFit};
use crate::error::{Error, Result};

/// Which equation of state a fit used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum EosKind {
    /// Polynomial in V (seed Eq. 12).
    Polynomial,
    /// Third-order Birch–Murnaghan.
    BirchMurnaghan3,
}

/// An E(V) fit.
#[derive(Debug, Clone, Serialize)]
pub struct EosFit {
    /// Which form.
    pub kind: EosKind,
    /// Equilibrium volume, m³.
    pub v0: f64,
    /// Energy at V₀, J.
    pub e0: f64,
    /// Bulk modulus at V₀, Pa.
    pub b: Estimate,
    /// Pressure derivative of B at V₀ (dimensionless).
    pub b_prime: f64,
    /// Residuals E_i − E_fit(V_i), J.
    pub residuals: Vec<f64>,
    /// RMS residual, J.
    pub rms: f64,
    /// Polynomial order used.
    pub order: usize,
    /// Fitted energies on the data volumes, J (for plots).
    pub fitted: Vec<f64>,
}

/// Internal representation: E = e_ref + poly(c, t(V)).
struct Curve {
    kind: EosKind,
    vr: f64,
    e_ref: f64,
}

impl Curve {
    fn t(&self, v: f64) -> f64 {
        match self.kind {
            EosKind::Polynomial => v / self.vr - 1.0,
            EosKind::BirchMurnaghan3 => (self.vr / v).powf(2.0 / 3.0) - 1.0,
        }
    }
    fn v_of_t(&self, t: f64) -> f64 {
        match self.kind {
            EosKind::Polynomial => self.vr * (1.0 + t),
            EosKind::BirchMurnaghan3 => self.vr * (1.0 + t).powf(-1.5),
        }
    }
    /// (E, dE/dV, d²E/dV²) at V.
    fn eval(&self, c: &[f64], v: f64) -> (f64, f64, f64) {
        let t = self.t(v);
        let (p, d1, d2) = poly_eval(c, t);
        match self.kind {
            EosKind::Polynomial => (self.e_ref + p, d1 / self.vr, d2 / (self.vr * self.vr)),
            EosKind::BirchMurnaghan3 => {
                let tv = -(2.0 / 3.0) * (1.0 + t) / v;
                let tvv = (10.0 / 9.0) * (1.0 + t) / (v * v);
                (self.e_ref + p, d1 * tv, d2 * tv * tv + d1 * tvv)
            }
        }
    }
    /// Minimum of E in t over [lo, hi] (E′ changes sign − → +), nearest to `near`.
    fn minimum(&self, c: &[f64], lo: f64, hi: f64, near: f64) -> Option<f64> {
        let n = 400;
        let d = |t: f64| poly_eval(c, t).1;
        let mut best: Option<f64> = None;
        let mut a = lo;
        let mut da = d(a);
        for i in 1..=n {
            let b = lo + (hi - lo) * i as f64 / n as f64;
            let db = d(b);
            if da < 0.0 && db >= 0.0 {
                let (mut x0, mut x1) = (a, b);
                for _ in 0..100 {
                    let m = 0.5 * (x0 + x1);
                    if d(m) < 0.0 {
                        x0 = m
                    } else {
                        x1 = m
                    }
                }
                let r = 0.5 * (x0 + x1);
                if best.is_none_or(|bb| (r - near).abs() < (bb - near).abs()) {
                    best = Some(r);
                }
            }
            a = b;
            da = db;
        }
        best
    }
    /// (V₀, E₀, B) for coefficients `c`.
    fn bulk(&self, c: &[f64], lo: f64, hi: f64, near: f64) -> Option<(f64, f64, f64)> {
        let t0 = self.minimum(c, lo, hi, near)?;
        let v0 = self.v_of_t(t0);
        let (e0, _, evv) = self.eval(c, v0);
        Some((v0, e0, v0 * evv))
    }
}

/// Fit E(V): `kind` selects the form; `order` is the polynomial order for
/// [`EosKind::Polynomial`] (ignored for Birch–Murnaghan, which is cubic in V^{−2/3}).
/// Volumes in m³, energies in J. Refuses non-finite data, too few points, all-equal
/// volumes, and curves without a minimum or with negative curvature there.
pub fn fit_eos(v: &[f64], e: &[f64], kind: EosKind, order: usize) -> Result<EosFit> {
    let ctx = match kind {
        EosKind::Polynomial => "E(V) polynomial fit (seed Eq. 12)",
        EosKind::BirchMurnaghan3 => "E(V) Birch–Murnaghan fit",
    };
    if v.len() != e.len() {
        return Err(Error::invalid("energies", format!("{ctx}: {} volumes, {} energies", v.len(), e.len())));
    }
    if let Some(i) = v.iter().chain(e.iter()).position(|x| !x.is_finite()) {
        return Err(Error::numerical(ctx, format!("non-finite value at point {}", i % v.len().max(1))));
    }
    if v.iter().any(|&x| x <= 0.0) {
        return Err(Error::numerical(ctx, "non-positive volume"));
    }
    let order = match kind {
        EosKind::Polynomial => order.max(2),
        EosKind::BirchMurnaghan3 => 3,
    };
    let n = v.len();
    if n < order + 2 {
        return Err(Error::numerical(
            ctx,
            format!("{n} points for {} parameters: need at least {} volumes", order + 1, order + 2),
        ));
    }
    let vr = v.iter().sum::<f64>() / n as f64;
    let imin = (0..n).min_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap_or(0);
    let e_ref = e[imin];
    let curve = Curve { kind, vr, e_ref };
    let t: Vec<f64> = v.iter().map(|&x| curve.t(x)).collect();
    let y: Vec<f64> = e.iter().map(|&x| x - e_ref).collect();
    let fit: LinearFit = polyfit(&t, &y, order, ctx)?;
    let (tlo, thi) = t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let w = thi - tlo;
    let (lo, hi) = (tlo - 0.25 * w, thi + 0.25 * w);
    let near = t[imin];
    let (v0, e0, b) = curve.bulk(&fit.coef, lo, hi, near).ok_or_else(|| {
        Error::numerical(
            ctx,
            "the fitted E(V) has no minimum near the data (energy falls monotonically or curves downwards: an unstable lattice or volumes that do not bracket V₀)",
        )
    })?;
    if !(b > 0.0) {
        return Err(Error::numerical(ctx, format!("negative curvature at V₀: B = {b:.4e} Pa (unstable lattice)")));
    }
    // Delta method.
    let p = fit.coef.len();
    let mut g = vec![0.0; p];
    for k in 0..p {
        let h = if fit.se(k) > 0.0 { 1e-3 * fit.se(k) } else { 1e-9 * fit.coef[k].abs().max(1e-30) };
        let mut cp = fit.coef.clone();
        cp[k] += h;
        let mut cm = fit.coef.clone();
        cm[k] -= h;
        match (curve.bulk(&cp, lo, hi, near), curve.bulk(&cm, lo, hi, near)) {
            (Some(a), Some(bm)) => g[k] = (a.2 - bm.2) / (2.0 * h),
            _ => return Err(Error::numerical(ctx, "minimum is not stable under coefficient perturbation")),
        }
    }
    let mut var = 0.0;
    for i in 0..p {
        for j in 0..p {
            var += g[i] * fit.cov[(i, j)] * g[j];
        }
    }
    // B′ = dB/dP = (dB/dV)/(dP/dV) = −(V/B) dB/dV.
    let bv = |vv: f64| vv * curve.eval(&fit.coef, vv).2;
    let hv = 1e-4 * v0;
    let dbdv = (bv(v0 + hv) - bv(v0 - hv)) / (2.0 * hv);
    let b_prime = -v0 / b * dbdv;
    let fitted: Vec<f64> = v.iter().map(|&x| curve.eval(&fit.coef, x).0).collect();
    let rms = fit.rms();
    Ok(EosFit {
        kind,
        v0,
        e0,
        b: Estimate { value: b, stderr: var.max(0.0).sqrt() },
        b_prime,
        residuals: fit.residuals.clone(),
        rms,
        order,
        fitted,
    })
}

/// Third-order Birch–Murnaghan energy at V (for generating and checking data).
pub fn birch_murnaghan_energy(v: f64, e0: f64, v0: f64, b0: f64, b0p: f64) -> f64 {
    let eta = (v0 / v).powf(2.0 / 3.0);
    e0 + 9.0 * v0 * b0 / 16.0 * ((eta - 1.0).powi(3) * b0p + (eta - 1.0).powi(2) * (6.0 - 4.0 * eta))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(b0: f64, b0p: f64) -> (Vec<f64>, Vec<f64>) {
        let v0 = 43.6e-30; // Ni, 4 atoms, m³
        let v: Vec<f64> = (0..11).map(|i| v0 * (0.94 + 0.012 * i as f64)).collect();
        let e: Vec<f64> = v.iter().map(|&x| birch_murnaghan_energy(x, -8.8e-19, v0, b0, b0p)).collect();
        (v, e)
    }

    #[test]
    fn birch_murnaghan_fit_recovers_b0_and_b0prime_exactly() {
        let (v, e) = data(200e9, 5.0);
        let f = fit_eos(&v, &e, EosKind::BirchMurnaghan3, 0).unwrap();
        assert!((f.b.value / 200e9 - 1.0).abs() < 1e-6, "{}", f.b.value);
        assert!((f.b_prime - 5.0).abs() < 1e-3, "{}", f.b_prime);
        assert!((f.v0 / 43.6e-30 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn polynomial_curvature_converges_to_birch_murnaghan_b0() {
        let (v, e) = data(200e9, 5.0);
        let f = fit_eos(&v, &e, EosKind::Polynomial, 5).unwrap();
        assert!((f.b.value / 200e9 - 1.0).abs() < 2e-3, "{}", f.b.value);
    }

    #[test]
    fn downward_curving_energy_is_refused_as_unstable() {
        let v: Vec<f64> = (0..7).map(|i| 40e-30 + 1e-30 * i as f64).collect();
        let e: Vec<f64> = v.iter().map(|&x| -1e-18 - 1e39 * (x - 43e-30).powi(2)).collect();
        let err = fit_eos(&v, &e, EosKind::Polynomial, 3).unwrap_err().to_string();
        assert!(err.contains("unstable"), "{err}");
    }
}
