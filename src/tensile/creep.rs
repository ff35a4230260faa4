//! Creep-curve summaries (seed section 2.1.9, Tables 5–6, Figure 21).
//!
//! A creep curve is creep strain ε against time t at constant stress. From it:
//!
//! * the creep rate ε̇(t): with seven or more points a local least-squares line over
//!   ±5 % of the time span (at least two neighbours each side); with fewer points the
//!   secant of each interval, placed at its midpoint;
//! * the **minimum creep rate** (smallest ε̇) and the **steady-state rate**: the slope of
//!   a straight line over the contiguous range around the minimum where ε̇ ≤ 1.25 ε̇_min;
//! * the **rate at a given time** (inside the data: the local line or the bracketing
//!   secant; outside: the steady-state rate, flagged as extrapolated);
//! * the **time to a given strain** (linear interpolation; beyond the last point the
//!   steady-state rate carries the curve on, flagged as extrapolated, as the seed's
//!   "640 hours (extrapolated)" in Table 5);
//! * the **Norton exponent** n of ε̇ = A σⁿ from rates at several stresses, by a straight
//!   line in ln ε̇ against ln σ (Figure 21b; the seed reads n ≈ 6).
//!
//! Times are in s and rates in 1/s at this interface.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A rate at a time.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct RateAt {
    /// Time, s.
    pub time_s: f64,
    /// Creep rate, 1/s.
    pub rate_per_s: f64,
    /// Outside the measured time range.
    pub extrapolated: bool,
}

/// A time to reach a strain.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct TimeTo {
    /// Creep strain (fraction).
    pub strain: f64,
    /// Time, s.
    pub time_s: f64,
    /// Beyond the last measured strain.
    pub extrapolated: bool,
}

/// Summary of one creep curve.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CreepSummary {
    /// Minimum creep rate, 1/s.
    pub min_rate_per_s: f64,
    /// Time of the minimum rate, s.
    pub min_rate_time_s: f64,
    /// Steady-state rate, 1/s.
    pub steady_rate_per_s: f64,
    /// Range used for the steady-state rate, s.
    pub steady_range_s: (f64, f64),
    /// Rate samples (time s, rate 1/s).
    pub rates: Vec<(f64, f64)>,
}

/// A creep curve with strictly increasing time.
#[derive(Debug, Clone)]
pub struct CreepCurve {
    /// Time, s.
    pub time_s: Vec<f64>,
    /// Creep strain (fraction).
    pub strain: Vec<f64>,
}

fn line(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    sxy / sxx
}

impl CreepCurve {
    /// Check and build (≥ 2 points, finite, strictly increasing time).
    pub fn new(time_s: Vec<f64>, strain: Vec<f64>) -> Result<Self> {
        if time_s.len() != strain.len() {
            return Err(Error::invalid("creep curve", "time and strain lengths differ"));
        }
        if time_s.len() < 2 {
            return Err(Error::invalid(
                "creep curve",
                format!("{} point(s); a creep curve needs at least 2", time_s.len()),
            ));
        }
        if time_s.iter().chain(&strain).any(|v| !v.is_finite()) {
            return Err(Error::numerical("creep curve", "non-finite time or strain"));
        }
        if let Some(i) = time_s.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(
                "creep curve",
                format!("time must increase strictly (point {} at {} s follows {} s)", i + 1, time_s[i + 1], time_s[i]),
            ));
        }
        Ok(Self { time_s, strain })
    }

    fn sparse(&self) -> bool {
        self.time_s.len() < 7
    }

    /// Creep-rate samples (time, rate).
    pub fn rates(&self) -> Vec<(f64, f64)> {
        let (t, e) = (&self.time_s, &self.strain);
        let n = t.len();
        if self.sparse() {
            return (0..n - 1).map(|i| (0.5 * (t[i] + t[i + 1]), (e[i + 1] - e[i]) / (t[i + 1] - t[i]))).collect();
        }
        let w = 0.05 * (t[n - 1] - t[0]);
        (0..n)
            .map(|i| {
                let mut lo = i;
                while lo > 0 && (t[i] - t[lo - 1] <= w || i - lo < 2) {
                    lo -= 1;
                }
                let mut hi = i;
                while hi + 1 < n && (t[hi + 1] - t[i] <= w || hi - i < 2) {
                    hi += 1;
                }
                (t[i], line(&t[lo..=hi], &e[lo..=hi]))
            })
            .collect()
    }

    /// Minimum and steady-state rates.
    pub fn summary(&self) -> Result<CreepSummary> {
        let rates = self.rates();
        let (imin, &(tmin, rmin)) = rates
            .iter()
            .enumerate()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .ok_or_else(|| Error::numerical("creep rate", "no rate samples"))?;
        if rmin <= 0.0 {
            return Err(Error::numerical(
                "creep rate",
                format!("the minimum creep rate {rmin:.3e} 1/s at {tmin:.4e} s is not positive (strain falls)"),
            ));
        }
        let ok = |r: f64| r <= 1.25 * rmin;
        let mut lo = imin;
        while lo > 0 && ok(rates[lo - 1].1) {
            lo -= 1;
        }
        let mut hi = imin;
        while hi + 1 < rates.len() && ok(rates[hi + 1].1) {
            hi += 1;
        }
        let (steady, range) = if self.sparse() {
            // secant intervals lo..=hi span points lo..=hi+1
            let (t0, t1) = (self.time_s[lo], self.time_s[hi + 1]);
            ((self.strain[hi + 1] - self.strain[lo]) / (t1 - t0), (t0, t1))
        } else if hi > lo {
            (line(&self.time_s[lo..=hi], &self.strain[lo..=hi]), (self.time_s[lo], self.time_s[hi]))
        } else {
            (rmin, (tmin, tmin))
        };
        Ok(CreepSummary {
            min_rate_per_s: rmin,
            min_rate_time_s: tmin,
            steady_rate_per_s: steady,
            steady_range_s: range,
            rates,
        })
    }

    /// Creep rate at time `t` (s).
    pub fn rate_at(&self, t: f64, summary: &CreepSummary) -> RateAt {
        let (t0, t1) = (self.time_s[0], *self.time_s.last().unwrap_or(&t));
        if t < t0 || t > t1 {
            return RateAt { time_s: t, rate_per_s: summary.steady_rate_per_s, extrapolated: true };
        }
        let r = if self.sparse() {
            let i = self.time_s.windows(2).position(|w| t >= w[0] && t <= w[1]).unwrap_or(0);
            (self.strain[i + 1] - self.strain[i]) / (self.time_s[i + 1] - self.time_s[i])
        } else {
            // interpolate the rate samples
            let rs = &summary.rates;
            let i = rs.windows(2).position(|w| t >= w[0].0 && t <= w[1].0).unwrap_or(0);
            let (a, b) = (rs[i], rs[(i + 1).min(rs.len() - 1)]);
            if b.0 > a.0 {
                a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
            } else {
                a.1
            }
        };
        RateAt { time_s: t, rate_per_s: r, extrapolated: false }
    }

    /// Time to reach creep strain `eps`.
    pub fn time_to(&self, eps: f64, summary: &CreepSummary) -> Result<TimeTo> {
        let (t, e) = (&self.time_s, &self.strain);
        if let Some(i) = (1..t.len()).find(|&i| e[i] >= eps && e[i - 1] < eps) {
            let f = (eps - e[i - 1]) / (e[i] - e[i - 1]);
            return Ok(TimeTo { strain: eps, time_s: t[i - 1] + f * (t[i] - t[i - 1]), extrapolated: false });
        }
        if e[0] >= eps {
            return Ok(TimeTo { strain: eps, time_s: t[0], extrapolated: e[0] > eps });
        }
        let n = t.len() - 1;
        let r = summary.steady_rate_per_s;
        if !(r > 0.0) {
            return Err(Error::numerical("time to strain", "steady-state rate is not positive; cannot extrapolate"));
        }
        Ok(TimeTo { strain: eps, time_s: t[n] + (eps - e[n]) / r, extrapolated: true })
    }
}

/// Norton law fit ε̇ = A σⁿ.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Norton {
    /// Stress exponent n.
    pub n: f64,
    /// ln A with σ in MPa and ε̇ in 1/s.
    pub ln_a: f64,
    /// R² of the log–log line.
    pub r2: f64,
}

/// Fit the Norton exponent from (stress Pa, rate 1/s) pairs (≥ 2 distinct stresses).
pub fn norton(pairs: &[(f64, f64)]) -> Result<Norton> {
    if pairs.iter().any(|(s, r)| !(*s > 0.0 && *r > 0.0)) {
        return Err(Error::invalid("norton", "stresses and rates must be positive"));
    }
    let x: Vec<f64> = pairs.iter().map(|p| (p.0 / 1e6).ln()).collect();
    let y: Vec<f64> = pairs.iter().map(|p| p.1.ln()).collect();
    let distinct = {
        let mut v = x.clone();
        v.sort_by(|a, b| a.total_cmp(b));
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        v.len()
    };
    if distinct < 2 {
        return Err(Error::invalid(
            "norton",
            format!("{distinct} distinct stress(es); the Norton exponent needs at least 2"),
        ));
    }
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    Ok(Norton { n: slope, ln_a: my - slope * mx, r2: if syy > 0.0 { sxy * sxy / (sxx * syy) } else { 1.0 } })
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 3600.0;

    #[test]
    fn table6_points_reproduce_table5_netl_results() {
        // Table 6: 0.0123 at 200 h, 0.0372 at 600 h.
        let c = CreepCurve::new(vec![200.0 * H, 600.0 * H], vec![0.0123, 0.0372]).unwrap();
        let s = c.summary().unwrap();
        let r400 = c.rate_at(400.0 * H, &s);
        // Table 5 NETL: 62e-4 %/h = 6.2e-5 /h
        assert!(((r400.rate_per_s * H) / 6.2e-5 - 1.0).abs() < 0.01);
        let t2 = c.time_to(0.02, &s).unwrap();
        assert!(!t2.extrapolated && (t2.time_s / H - 320.0).abs() < 5.0, "{}", t2.time_s / H);
        let t4 = c.time_to(0.04, &s).unwrap();
        assert!(t4.extrapolated && (t4.time_s / H - 640.0).abs() < 7.0, "{}", t4.time_s / H);
    }

    #[test]
    fn primary_secondary_curve_minimum_rate() {
        // ε = εp (1 − e^{−t/τ}) + ε̇_s t : rate falls to ε̇_s.
        let (ep, tau, rs) = (0.005, 50.0 * H, 5e-5 / H);
        let t: Vec<f64> = (0..=300).map(|i| i as f64 * 2.0 * H).collect();
        let e: Vec<f64> = t.iter().map(|&x| ep * (1.0 - (-x / tau).exp()) + rs * x).collect();
        let c = CreepCurve::new(t, e).unwrap();
        let s = c.summary().unwrap();
        assert!((s.min_rate_per_s / rs - 1.0).abs() < 0.01, "{}", s.min_rate_per_s / rs);
        assert!((s.steady_rate_per_s / rs - 1.0).abs() < 0.05);
    }

    #[test]
    fn norton_exponent_and_bad_input() {
        let pairs: Vec<(f64, f64)> =
            [120.0, 140.0, 160.0, 180.0].iter().map(|&s: &f64| (s * 1e6, 1e-20 * s.powf(6.0))).collect();
        let n = norton(&pairs).unwrap();
        assert!((n.n - 6.0).abs() < 1e-9 && n.r2 > 0.999999);
        assert!(norton(&[(160e6, 1e-8), (160e6, 2e-8)]).is_err());
        assert!(CreepCurve::new(vec![0.0, 0.0], vec![0.0, 1e-3]).is_err());
        assert!(CreepCurve::new(vec![0.0], vec![0.0]).is_err());
    }
}
