//! Stage-II hardening: Kocks–Mecking (linear Voce form) with Ramberg–Osgood beside it
//! (seed section 2.1.6.4, Figure 15).
//!
//! **Hardening rate.** θ = dσ/dε_p on true stress σ and true plastic strain
//! ε_p = ε − σ/E. Because ε_p is not monotonic on a noisy or serrated curve, θ is taken
//! from the derivative against total true strain (strictly increasing after the loading
//! envelope), θ_t = dσ/dε, by a local least-squares line over a strain window, and
//! converted with dε_p = dε − dσ/E:
//!
//! ```text
//! θ = θ_t / (1 − θ_t / E)
//! ```
//!
//! Points with θ_t ≥ E/2 are still quasi-elastic and are left out.
//!
//! **Kocks–Mecking** (dislocation storage minus dynamic recovery), in its linear (Voce)
//! form:
//!
//! ```text
//! θ = θ0 (1 − σ/σ_s)      ⇒   σ(ε_p) = σ_s − (σ_s − σ_a) exp(−θ0 (ε_p − ε_a)/σ_s)
//! ```
//!
//! fitted as a straight line θ(σ) over Stage II: intercept θ0, saturation stress
//! σ_s = −θ0/slope. A non-negative slope (no recovery) is reported as an error.
//!
//! **Ramberg–Osgood** (phenomenological, for comparison):
//!
//! ```text
//! ε = σ/E + 0.002 (σ/σ_0)^n
//! ```
//!
//! fitted as a straight line ln ε_p = a + n ln σ; σ_0 = exp((ln 0.002 − a)/n) is the
//! model's own 0.2 % proof stress. Both fits report the RMS stress error of the model
//! curve against the data over the fitted range.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One hardening-rate sample.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct ThetaSample {
    /// True plastic strain.
    pub plastic_strain: f64,
    /// True stress, Pa.
    pub stress_pa: f64,
    /// Hardening rate dσ/dε_p, Pa.
    pub theta_pa: f64,
}

/// Hardening-rate samples over the points `from..to` of a true curve (strictly increasing
/// true strain `eps`, true stress `sig` in Pa), with a local line over ±`half_window`
/// true strain (at least 2 neighbours each side).
pub fn hardening_rate(
    eps: &[f64],
    sig: &[f64],
    e_pa: f64,
    from: usize,
    to: usize,
    half_window: f64,
) -> Vec<ThetaSample> {
    let n = eps.len();
    let to = to.min(n);
    let mut out = Vec::new();
    for i in from..to {
        let mut lo = i;
        while lo > 0 && (eps[i] - eps[lo - 1] <= half_window || i - lo < 2) {
            lo -= 1;
        }
        let mut hi = i;
        while hi + 1 < to && (eps[hi + 1] - eps[i] <= half_window || hi - i < 2) {
            hi += 1;
        }
        if hi - lo < 2 {
            continue;
        }
        let xs = &eps[lo..=hi];
        let ys = &sig[lo..=hi];
        let m = xs.len() as f64;
        let mx = xs.iter().sum::<f64>() / m;
        let my = ys.iter().sum::<f64>() / m;
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        if sxx <= 0.0 {
            continue;
        }
        let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
        let th_t = sxy / sxx;
        if th_t >= 0.5 * e_pa {
            continue;
        }
        let theta = th_t / (1.0 - th_t / e_pa);
        if theta.is_finite() {
            out.push(ThetaSample { plastic_strain: eps[i] - sig[i] / e_pa, stress_pa: sig[i], theta_pa: theta });
        }
    }
    out
}

/// Kocks–Mecking / Voce fit.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct KocksMecking {
    /// Initial hardening rate θ0, Pa.
    pub theta0_pa: f64,
    /// Saturation stress σ_s, Pa.
    pub saturation_pa: f64,
    /// R² of the θ(σ) line.
    pub r2: f64,
    /// RMS stress error of the integrated Voce curve, Pa.
    pub rms_pa: f64,
    /// Points used.
    pub points: usize,
}

/// Ramberg–Osgood fit.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RambergOsgood {
    /// Exponent n.
    pub n: f64,
    /// Reference (0.2 % proof) stress σ_0, Pa.
    pub sigma0_pa: f64,
    /// R² in log–log space.
    pub r2_log: f64,
    /// RMS stress error, Pa.
    pub rms_pa: f64,
    /// Points used.
    pub points: usize,
}

fn line(xs: &[f64], ys: &[f64]) -> Option<(f64, f64, f64)> {
    let m = xs.len() as f64;
    if xs.len() < 3 {
        return None;
    }
    let mx = xs.iter().sum::<f64>() / m;
    let my = ys.iter().sum::<f64>() / m;
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let syy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r2 = if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 };
    Some((slope, my - slope * mx, r2))
}

/// Fit θ = θ0 (1 − σ/σ_s) to Stage-II samples; the model curve is integrated from the
/// first sample and compared with the samples' stresses.
pub fn fit_kocks_mecking(samples: &[ThetaSample]) -> Result<KocksMecking> {
    let xs: Vec<f64> = samples.iter().map(|s| s.stress_pa).collect();
    let ys: Vec<f64> = samples.iter().map(|s| s.theta_pa).collect();
    let (slope, theta0, r2) = line(&xs, &ys).ok_or_else(|| {
        Error::numerical(
            "Kocks–Mecking fit",
            format!("{} Stage-II points with distinct stresses; need ≥ 3", samples.len()),
        )
    })?;
    if slope >= 0.0 || theta0 <= 0.0 {
        return Err(Error::numerical(
            "Kocks–Mecking fit",
            format!(
                "θ(σ) does not fall with stress (slope {slope:.3e}, θ0 {theta0:.3e} Pa): no dynamic recovery to fit"
            ),
        ));
    }
    let sat = -theta0 / slope;
    let a = samples[0];
    let mut ss = 0.0;
    for s in samples {
        let model = sat - (sat - a.stress_pa) * (-theta0 * (s.plastic_strain - a.plastic_strain) / sat).exp();
        ss += (model - s.stress_pa).powi(2);
    }
    Ok(KocksMecking {
        theta0_pa: theta0,
        saturation_pa: sat,
        r2,
        rms_pa: (ss / samples.len() as f64).sqrt(),
        points: samples.len(),
    })
}

/// Fit Ramberg–Osgood to (ε_p, σ) pairs with ε_p > `min_plastic`.
pub fn fit_ramberg_osgood(plastic: &[f64], sig: &[f64], min_plastic: f64) -> Result<RambergOsgood> {
    let (xs, ys): (Vec<f64>, Vec<f64>) =
        plastic.iter().zip(sig).filter(|(p, s)| **p > min_plastic && **s > 0.0).map(|(p, s)| (s.ln(), p.ln())).unzip();
    let (n, a, r2) = line(&xs, &ys).ok_or_else(|| {
        Error::numerical(
            "Ramberg–Osgood fit",
            format!("{} points with plastic strain > {min_plastic}; need ≥ 3", xs.len()),
        )
    })?;
    if !(n > 0.0 && n.is_finite()) {
        return Err(Error::numerical("Ramberg–Osgood fit", format!("exponent n = {n} is not positive")));
    }
    let s0 = ((0.002f64).ln() - a) / n;
    let sigma0 = s0.exp();
    let mut ss = 0.0;
    for (lx, ly) in xs.iter().zip(&ys) {
        let model = sigma0 * (ly.exp() / 0.002).powf(1.0 / n);
        ss += (model - lx.exp()).powi(2);
    }
    Ok(RambergOsgood { n, sigma0_pa: sigma0, r2_log: r2, rms_pa: (ss / xs.len() as f64).sqrt(), points: xs.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voce_curve_recovers_theta0_and_saturation() {
        let (e, th0, sat, s0) = (160e9, 3e9, 450e6, 220e6);
        // true curve: elastic to s0, then Voce in plastic strain
        let mut eps = Vec::new();
        let mut sig = Vec::new();
        for i in 0..2000 {
            let ep = i as f64 * 5e-5;
            let s = sat - (sat - s0) * (-th0 * ep / sat).exp();
            eps.push(s / e + ep);
            sig.push(s);
        }
        let th = hardening_rate(&eps, &sig, e, 5, 1995, 5e-4);
        let km = fit_kocks_mecking(&th).unwrap();
        assert!((km.theta0_pa / th0 - 1.0).abs() < 0.01, "{}", km.theta0_pa);
        assert!((km.saturation_pa / sat - 1.0).abs() < 0.005, "{}", km.saturation_pa);
        assert!(km.rms_pa < 1e6);
        let ps: Vec<f64> = eps.iter().zip(&sig).map(|(a, b)| a - b / e).collect();
        let ro = fit_ramberg_osgood(&ps, &sig, 1e-3).unwrap();
        assert!(ro.n > 1.0 && ro.rms_pa > km.rms_pa);
    }

    #[test]
    fn ramberg_osgood_recovers_its_own_curve() {
        let (n, s0) = (8.0, 300e6);
        let sig: Vec<f64> = (1..200).map(|i| 250e6 + i as f64 * 1e6).collect();
        let ps: Vec<f64> = sig.iter().map(|s| 0.002 * (s / s0).powf(n)).collect();
        let ro = fit_ramberg_osgood(&ps, &sig, 1e-5).unwrap();
        assert!((ro.n - n).abs() < 1e-9 && (ro.sigma0_pa / s0 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn linear_hardening_has_no_recovery_and_is_reported() {
        let s: Vec<ThetaSample> = (0..10)
            .map(|i| ThetaSample { plastic_strain: i as f64 * 1e-3, stress_pa: 2e8 + i as f64 * 1e6, theta_pa: 1e9 })
            .collect();
        assert!(fit_kocks_mecking(&s).unwrap_err().to_string().contains("no dynamic recovery"));
    }
}
