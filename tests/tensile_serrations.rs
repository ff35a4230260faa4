//! Synthetic serrations of each type (seed section 2.1.7) are classified correctly, and
//! their drops, onset and trends are measured.

use matpipe::tensile::serrations::{analyse, SerrationOptions};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const NOISE: f64 = 0.05e6;
const ONSET: f64 = 0.004;

/// Type A tooth: flat at the level for 70 % of the period, a rise above it over 27 %,
/// an abrupt drop back to the level over the last 3 %.
fn tooth_a(phi: f64, d: f64) -> f64 {
    if phi < 0.7 {
        0.0
    } else if phi < 0.97 {
        d * (phi - 0.7) / 0.27
    } else {
        d * (1.0 - (phi - 0.97) / 0.03)
    }
}

/// Type C tooth: an abrupt drop below the level over 3 %, a rise back over 30 %, then flat.
fn tooth_c(phi: f64, d: f64) -> f64 {
    if phi < 0.03 {
        -d * phi / 0.03
    } else if phi < 0.33 {
        -d * (1.0 - (phi - 0.03) / 0.3)
    } else {
        0.0
    }
}

/// Type B: rises and drops of the same rate, oscillating about the level.
fn tooth_b(phi: f64, d: f64) -> f64 {
    if phi < 0.5 {
        d * (2.0 * phi - 0.5)
    } else {
        d * (1.5 - 2.0 * phi)
    }
}

/// A hardening curve from ONSET to 5 % strain with serrations `f(strain)` after ONSET.
fn curve(f: impl Fn(f64) -> f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nd = Normal::new(0.0, NOISE).unwrap();
    let n = 6000;
    let e: Vec<f64> = (0..n).map(|i| 0.002 + i as f64 * 8e-6).collect();
    let s: Vec<f64> = e
        .iter()
        .map(|&x| 300e6 + 2e9 * x + if x >= ONSET { f(x - ONSET) } else { 0.0 } + nd.sample(&mut rng))
        .collect();
    (e, s)
}

fn phase(x: f64, period: f64) -> f64 {
    (x / period).fract()
}

fn run(e: &[f64], s: &[f64]) -> matpipe::tensile::serrations::Serrations {
    analyse(e, s, 0, e.len(), NOISE, &SerrationOptions::default())
}

#[test]
fn type_a_is_classified_a() {
    let (e, s) = curve(|x| tooth_a(phase(x, 0.002), 8e6), 1);
    let r = run(&e, &s);
    assert_eq!(r.kind, "A", "{:?}", r.segments);
    let med = r.median_drop_pa.unwrap();
    assert!((med / 8e6 - 1.0).abs() < 0.05, "median drop {med}");
    assert!((r.onset_strain.unwrap() - (ONSET + 0.97 * 0.002)).abs() < 5e-5);
}

#[test]
fn type_b_is_classified_b() {
    let (e, s) = curve(|x| tooth_b(phase(x, 0.0005), 3e6), 2);
    let r = run(&e, &s);
    assert_eq!(r.kind, "B", "{:?}", r.segments);
    // peak to following minimum: the 3 MPa amplitude less the hardening over half a period
    let expect = 3e6 - 2e9 * 0.00025;
    assert!((r.median_drop_pa.unwrap() / expect - 1.0).abs() < 0.1, "{}", r.median_drop_pa.unwrap());
    assert!(r.drops.iter().all(|d| d.primary));
}

#[test]
fn type_c_is_classified_c() {
    let (e, s) = curve(|x| tooth_c(phase(x, 0.002), 8e6), 3);
    let r = run(&e, &s);
    assert_eq!(r.kind, "C", "{:?}", r.segments);
    assert!((r.median_drop_pa.unwrap() / 8e6 - 1.0).abs() < 0.05);
}

#[test]
fn mixed_a_plus_b_has_primary_and_secondary_drops() {
    let (e, s) = curve(|x| tooth_a(phase(x, 0.002), 8e6) + tooth_b(phase(x, 0.0002), 1e6), 4);
    let r = run(&e, &s);
    assert_eq!(r.kind, "A+B", "{:?}", r.segments);
    let p = r.median_primary_pa.unwrap();
    let q = r.median_secondary_pa.unwrap();
    assert!(p > 6e6 && q < 1.5e6 && q > 0.5e6, "primary {p}, secondary {q}");
    assert!(!r.trend_primary.is_empty() && !r.trend_secondary.is_empty());
}

#[test]
fn mixed_c_plus_b_has_primary_and_secondary_drops() {
    let (e, s) = curve(|x| tooth_c(phase(x, 0.002), 8e6) + tooth_b(phase(x, 0.0002), 1e6), 5);
    let r = run(&e, &s);
    assert_eq!(r.kind, "C+B", "{:?}", r.segments);
}

#[test]
fn type_change_along_strain_is_mapped_b_then_c_plus_b() {
    // Seed, Figure 17d (1.43e-3 /s): Type B up to a transition strain, then C+B.
    let xt = 0.02;
    let (e, s) = curve(
        |x| {
            if x < xt {
                tooth_b(phase(x, 0.0005), 3e6)
            } else {
                tooth_c(phase(x - xt, 0.002), 9e6) + tooth_b(phase(x, 0.0002), 0.8e6)
            }
        },
        6,
    );
    let r = run(&e, &s);
    assert_eq!(r.kind, "B → C+B", "{:?}", r.segments);
    let t = r.segments[1].from_strain;
    assert!((t - (ONSET + xt)).abs() < 0.003, "transition at {t}");
}

#[test]
fn noise_alone_and_smooth_hardening_give_no_serrations() {
    let (e, s) = curve(|_| 0.0, 7);
    let r = run(&e, &s);
    assert_eq!(r.kind, "none");
    assert!(r.drops.len() < SerrationOptions::default().min_drops, "{} drops in pure noise", r.drops.len());
}

#[test]
fn drop_trend_follows_growing_drops() {
    // Primary drop growing from 6 to 11 MPa with strain (seed, Figure 18b).
    let (e, s) = curve(|x| tooth_a(phase(x, 0.002), 6e6 + 5e6 * (x / 0.046).min(1.0)), 8);
    let r = run(&e, &s);
    let t = &r.trend_primary;
    assert!(t.len() > 5);
    assert!(t.last().unwrap().1 > t[0].1 + 3e6, "{:?}", t);
}
