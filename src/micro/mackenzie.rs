//! The Mackenzie (1958) distribution: disorientation angles between uncorrelated,
//! uniformly random cubic orientations.
//!
//! For uniformly random rotations the rotation angle ω has density `(1 − cos ω)/π` on
//! [0, π] and the axis is uniform. Each rotation has 24 cubic variants, exactly one of
//! which lies in the fundamental zone, so the disorientation density is
//!
//! ```text
//! p(ω) = 24 (1 − cos ω)/π · A(ω),
//! ```
//!
//! where `A(ω)` is the fraction of axes `n` for which the rotation (ω, n) is its own
//! disorientation (`cos ω/2 ≥` the closed form of [`super::orientation::cubic_max_w`]).
//! `A = 1` for ω ≤ 45°, giving Mackenzie's first branch `p = (2/15)(1 − cos ω)` per
//! degree; `A` falls to 0 at ω_max = 62.80°. `A` is integrated here on a Fibonacci
//! lattice of axes (deterministic quadrature), not by sampling.

use super::orientation::cubic_max_w;
use super::quat::Quat;

/// Largest cubic disorientation angle, rad (2 acos((2√2 + 1)/4·...)= 62.80°).
pub fn max_angle_rad() -> f64 {
    // cos(ω/2) = (a+b+c+d)/2 = (a+b)/√2 = a at the corner of the fundamental zone.
    62.799f64.to_radians()
}

fn axis_fraction(omega: f64, n_axes: usize) -> f64 {
    if omega <= 45f64.to_radians() {
        return 1.0;
    }
    let (s, c) = (0.5 * omega).sin_cos();
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let mut inside = 0usize;
    for i in 0..n_axes {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n_axes as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = golden * i as f64;
        let q = Quat::new(c, s * r * phi.cos(), s * r * phi.sin(), s * z);
        if cubic_max_w(&q) <= c + 1e-12 {
            inside += 1;
        }
    }
    inside as f64 / n_axes as f64
}

/// Mackenzie density of the disorientation angle, per radian.
pub fn pdf_per_rad(omega: f64) -> f64 {
    if !(0.0..=std::f64::consts::PI).contains(&omega) {
        return 0.0;
    }
    24.0 * (1.0 - omega.cos()) / std::f64::consts::PI * axis_fraction(omega, 4000)
}

/// Probability of each angle bin `[edges[i], edges[i+1])` (degrees), integrated with
/// the midpoint rule on 8 sub-intervals per bin.
pub fn bin_probabilities(edges_deg: &[f64]) -> Vec<f64> {
    edges_deg
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].to_radians(), w[1].to_radians());
            let k = 8;
            let h = (b - a) / k as f64;
            (0..k).map(|i| pdf_per_rad(a + (i as f64 + 0.5) * h) * h).sum()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mackenzie_first_branch_and_normalisation() {
        // (2/15)(1 − cos ω) per degree below 45° (Mackenzie 1958).
        for deg in [10.0f64, 30.0, 44.0] {
            let p = pdf_per_rad(deg.to_radians()) * std::f64::consts::PI / 180.0;
            assert!((p - 2.0 / 15.0 * (1.0 - deg.to_radians().cos())).abs() < 1e-12);
        }
        let edges: Vec<f64> = (0..=64).map(|i| i as f64).collect();
        let p = bin_probabilities(&edges);
        let total: f64 = p.iter().sum();
        assert!((total - 1.0).abs() < 3e-3, "{total}");
        assert!(p[63] < 1e-9);
        let imax = p.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
        assert!((44..=46).contains(&imax), "peak bin {imax}");
    }
}
