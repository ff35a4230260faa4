//! A stainless-like engineering curve with a noisy elastic part, shared by the tests of
//! the flagged modulus: E = 193 GPa to 300 MPa, then true stress by Voce hardening
//! (σ = σ0 + (σs − σ0)(1 − exp(−εp/ε0)), σs = 1100 MPa, ε0 = 0.3) as engineering stress
//! S = σ/(1 + e), which peaks near 600 MPa (Considère), and fracture at e = 0.55.
//! Gaussian noise (14 MPa RMS, seeded) on the 31 elastic points only puts the best R²
//! of every elastic section near 0.98: below the default r2_min = 0.99, above 0.95.

#![allow(dead_code)]

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

pub const E_PA: f64 = 193e9;
pub const YIELD_PA: f64 = 300e6;
pub const SATURATION_PA: f64 = 1100e6;
pub const EPS0: f64 = 0.3;
pub const FRACTURE_STRAIN: f64 = 0.55;
pub const NOISE_PA: f64 = 14e6;
const ELASTIC_POINTS: usize = 30;
const PLASTIC_STEP: f64 = 2e-4;

/// The noise-free engineering stress at engineering strain `e`, Pa.
pub fn stress(e: f64) -> f64 {
    let ey = YIELD_PA / E_PA;
    if e <= ey {
        return E_PA * e;
    }
    let ep = (1.0 + e).ln() - (1.0 + ey).ln();
    let s0 = YIELD_PA * (1.0 + ey);
    (s0 + (SATURATION_PA - s0) * (1.0 - (-ep / EPS0).exp())) / (1.0 + e)
}

/// The analytic curve's UTS (Pa) and uniform elongation, by golden-section search.
pub fn uts() -> (f64, f64) {
    let (mut lo, mut hi) = (YIELD_PA / E_PA, FRACTURE_STRAIN);
    for _ in 0..200 {
        let (a, b) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
        if stress(a) < stress(b) {
            lo = a
        } else {
            hi = b
        }
    }
    let e = 0.5 * (lo + hi);
    (stress(e), e)
}

/// The analytic 0.2 % offset yield, Pa: the root of S(e) = E (e − 0.002), by bisection.
pub fn offset_yield() -> f64 {
    let (mut lo, mut hi) = (YIELD_PA / E_PA, 0.05);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if stress(m) - E_PA * (m - 0.002) > 0.0 {
            lo = m
        } else {
            hi = m
        }
    }
    stress(lo)
}

/// The sampled curve (strain as a fraction, stress in Pa): noise on the elastic part,
/// the plastic part every 2·10⁻⁴ to the fracture strain, then one point at 5 MPa.
pub fn sample(seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, NOISE_PA).unwrap();
    let ey = YIELD_PA / E_PA;
    let (mut e, mut s) = (Vec::new(), Vec::new());
    for i in 0..=ELASTIC_POINTS {
        let x = ey * i as f64 / ELASTIC_POINTS as f64;
        e.push(x);
        s.push(E_PA * x + noise.sample(&mut rng));
    }
    let n = ((FRACTURE_STRAIN - ey) / PLASTIC_STEP).floor() as usize;
    for i in 1..=n {
        let x = ey + i as f64 * PLASTIC_STEP;
        e.push(x);
        s.push(stress(x));
    }
    e.push(e[e.len() - 1] + PLASTIC_STEP);
    s.push(5e6);
    (e, s)
}

/// The last strain before fracture in [`sample`] (the total elongation's known answer).
pub fn sampled_fracture_strain() -> f64 {
    let ey = YIELD_PA / E_PA;
    ey + ((FRACTURE_STRAIN - ey) / PLASTIC_STEP).floor() * PLASTIC_STEP
}

/// The curve as CSV text, strain as a fraction and stress in MPa.
pub fn csv(seed: u64) -> String {
    let (e, s) = sample(seed);
    let mut t = String::from("strain,stress_MPa\n");
    for (a, b) in e.iter().zip(&s) {
        t.push_str(&format!("{a:.8e},{:.6}\n", b / 1e6));
    }
    t
}
