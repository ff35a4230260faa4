//! Known-answer curves: chosen E, proportional limit, Voce hardening and noise must come
//! back out of the R² procedure and the property extraction.

use matpipe::tensile::analysis::{analyse_curve, AnalysisOptions};
use matpipe::tensile::curve::Curve;
use matpipe::tensile::modulus::{fit_modulus, ModulusOptions};
use matpipe::tensile::properties::offset_yield;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const E: f64 = 170e9;
const SP: f64 = 210e6;
const SS: f64 = 450e6;
const TH0: f64 = 20e9;

/// Engineering curve: linear to the proportional limit SP, then Voce hardening
/// S = SP + (SS − SP)(1 − exp(−θ0 (e − e_p)/(SS − SP))).
fn voce(e: f64) -> f64 {
    let ep = SP / E;
    if e <= ep {
        E * e
    } else {
        SP + (SS - SP) * (1.0 - (-TH0 * (e - ep) / (SS - SP)).exp())
    }
}

fn sample(n: usize, de: f64, noise_pa: f64, seed: u64, f: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nd = Normal::new(0.0, noise_pa.max(1e-300)).unwrap();
    let e: Vec<f64> = (0..n).map(|i| i as f64 * de).collect();
    let s: Vec<f64> = e.iter().map(|&x| f(x) + if noise_pa > 0.0 { nd.sample(&mut rng) } else { 0.0 }).collect();
    (e, s)
}

#[test]
fn r2_procedure_recovers_modulus_within_1pct_and_proportional_limit_within_noise() {
    // 12 000 points to 6 % strain (a typical extensometer record), noise 0.5 MPa RMS.
    let noise = 0.5e6;
    let de = 5e-6;
    for seed in 0..10 {
        let (e, s) = sample(12_000, de, noise, seed, voce);
        let f = fit_modulus(&e, &s, &ModulusOptions::default()).unwrap();
        assert!((f.e_pa / E - 1.0).abs() < 0.01, "seed {seed}: E = {} GPa", f.e_pa / 1e9);
        // within the noise: 3σ, plus one sample step of the elastic line (a sampled
        // curve cannot place the bound closer than its last point on the line).
        let tol = 3.0 * noise + E * de;
        assert!((f.proportional_limit_pa - SP).abs() < tol, "seed {seed}: PL = {} MPa", f.proportional_limit_pa / 1e6);
        assert!(f.r2_max > 0.999);
        // R² curve rises to the maximum and falls after it (Figure 12's shape)
        let last = f.r2_curve.last().unwrap();
        assert!(last.r2 < f.r2_max - 0.01);
    }
}

#[test]
fn toe_region_is_excluded_and_strain_origin_compensated() {
    // Slack: quadratic toe up to e_t joining the elastic line with slope E; the line
    // extended to zero stress crosses at e_t/2 (ASTM E111 toe compensation).
    let et = 3e-4;
    let toe = |x: f64| {
        if x < et {
            E * x * x / (2.0 * et)
        } else {
            voce(x - et / 2.0)
        }
    };
    let (e, s) = sample(3000, 2e-5, 0.3e6, 7, toe);
    let none = fit_modulus(&e, &s, &ModulusOptions { toe: "none".into(), ..Default::default() }).unwrap();
    let auto = fit_modulus(&e, &s, &ModulusOptions::default()).unwrap();
    assert!(auto.start > 0 && auto.r2_max > none.r2_max);
    assert!((auto.e_pa / E - 1.0).abs() < 0.01, "E = {}", auto.e_pa / 1e9);
    assert!((auto.strain_shift - et / 2.0).abs() < 1e-5, "shift {}", auto.strain_shift);
    // after compensation the offset yield is the toe-free one
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let a = analyse_curve(&c, &AnalysisOptions::default()).unwrap();
    let (e0, s0) = sample(3000, 2e-5, 0.0, 0, voce);
    let y0 = offset_yield(&e0, &s0, E, 0.002).unwrap().0;
    assert!((a.yield_pa.unwrap() - y0).abs() < 3e6, "{} vs {}", a.yield_pa.unwrap() / 1e6, y0 / 1e6);
}

#[test]
fn preload_offset_is_removed() {
    let pre = 15e6;
    let (e, s) = sample(2000, 2e-5, 0.0, 0, |x| voce(x + pre / E));
    let f = fit_modulus(&e, &s, &ModulusOptions::default()).unwrap();
    assert!((f.e_pa / E - 1.0).abs() < 1e-9);
    assert!((f.strain_shift + pre / E).abs() < 1e-12);
}

#[test]
fn offset_yield_and_uts_exact_on_analytic_curves() {
    // Bilinear to a maximum at e_u = 0.1 then linear softening: sampled on a grid holding e_u.
    let (h, eu) = (1.5e9, 0.1);
    let f = |x: f64| {
        if x <= SP / E {
            E * x
        } else if x <= eu {
            SP + h * (x - SP / E)
        } else {
            SP + h * (eu - SP / E) - 5e9 * (x - eu)
        }
    };
    let de = 1e-4;
    let n = 1200;
    let e: Vec<f64> = (0..n).map(|i| i as f64 * de).collect();
    let s: Vec<f64> = e.iter().map(|&x| f(x)).collect();
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let a = analyse_curve(&c, &AnalysisOptions::default()).unwrap();
    let ey = (SP - h * SP / E + E * 0.002) / (E - h);
    assert!((a.modulus.e_pa / E - 1.0).abs() < 1e-12);
    assert!((a.yield_strain.unwrap() - ey).abs() < 1e-12);
    assert!((a.yield_pa.unwrap() - f(ey)).abs() < 1e-3);
    assert_eq!(a.uts_pa, f(e[1000]));
    assert!((a.uniform_elongation - eu).abs() < 1e-12);
    assert!((a.uniform_plastic_elongation - (eu - a.uts_pa / E)).abs() < 1e-15);
    // The curve ends at 87 % of the UTS without a sudden drop: recorded to separation.
    let fr = a.fracture.unwrap();
    assert_eq!((fr.index, fr.how.as_str()), (n - 1, "end"));
}

#[test]
fn offset_yield_on_smooth_voce_matches_bisection() {
    let (e, s) = sample(20000, 1e-5, 0.0, 0, voce);
    let g = |x: f64| voce(x) - E * (x - 0.002);
    let (mut lo, mut hi) = (SP / E, 0.05);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if g(m) > 0.0 {
            lo = m
        } else {
            hi = m
        }
    }
    let (sy, ey) = offset_yield(&e, &s, E, 0.002).unwrap();
    assert!((ey - lo).abs() < 1e-8 && (sy - voce(lo)).abs() < 1e3, "{ey} vs {lo}");
}

#[test]
fn voce_hardening_is_recovered_by_kocks_mecking() {
    // True-stress Voce: σ = σs − (σs − σp) exp(−θ0 εp/σs), converted to engineering.
    let (th0, ss) = (2.5e9, 500e6);
    let mut e = Vec::new();
    let mut s = Vec::new();
    for i in 0..3000 {
        let eps_total = i as f64 * 5e-5;
        // solve ε = σ/E + εp with σ(εp): fixed point on εp
        let mut ep: f64 = 0.0;
        let mut sig = E * eps_total;
        if sig > SP {
            for _ in 0..100 {
                sig = ss - (ss - SP) * (-th0 * ep / ss).exp();
                ep = (eps_total - sig / E).max(0.0);
            }
        }
        let eng_e = eps_total.exp_m1();
        e.push(eng_e);
        s.push(sig / (1.0 + eng_e));
    }
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let a = analyse_curve(&c, &AnalysisOptions { plateau_theta_MPa: 0.0, ..Default::default() }).unwrap();
    let km = a.kocks_mecking.as_ref().unwrap();
    assert!((km.theta0_pa / th0 - 1.0).abs() < 0.03, "θ0 = {}", km.theta0_pa / 1e6);
    assert!((km.saturation_pa / ss - 1.0).abs() < 0.01, "σs = {}", km.saturation_pa / 1e6);
    let ro = a.ramberg_osgood.as_ref().unwrap();
    assert!(km.rms_pa < ro.rms_pa, "KM {} vs RO {}", km.rms_pa, ro.rms_pa);
    assert!(a.plateau.is_none());
}

#[test]
fn stage_one_plateau_then_stage_two_like_table3() {
    // Elastic to 215 MPa, a plateau with θ = 1.5 GPa over 0.4 % plastic strain, then
    // Stage II with θ0 = 6 GPa (Voce) — the two-stage flow of Figure 15b.
    let (sp, thp, dp, th2, ss) = (215e6, 1.5e9, 0.004, 6e9, 520e6);
    let sig_of = |ep: f64| {
        if ep <= dp {
            sp + thp * ep
        } else {
            let s1 = sp + thp * dp;
            ss - (ss - s1) * (-th2 * (ep - dp) / ss).exp()
        }
    };
    let mut e = Vec::new();
    let mut s = Vec::new();
    for i in 0..4000 {
        let eps = i as f64 * 2.5e-5;
        let sig = if E * eps <= sp {
            E * eps
        } else {
            let (mut lo, mut hi) = (0.0, eps);
            for _ in 0..80 {
                let m = 0.5 * (lo + hi);
                if sig_of(m) / E + m > eps {
                    hi = m
                } else {
                    lo = m
                }
            }
            sig_of(lo)
        };
        let eng = eps.exp_m1();
        e.push(eng);
        s.push(sig / (1.0 + eng));
    }
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let a = analyse_curve(&c, &AnalysisOptions::default()).unwrap();
    let p = a.plateau.expect("plateau found");
    assert!((p.range() - dp).abs() < 0.0008, "Δε = {}", p.range());
    assert!((p.stress_pa - (sp + thp * dp / 2.0)).abs() < 3e6, "σ = {}", p.stress_pa / 1e6);
}

#[test]
fn bad_curves_give_clear_errors_not_nan() {
    // no linear region: a parabola from the first point
    let e: Vec<f64> = (0..300).map(|i| i as f64 * 1e-4).collect();
    let s: Vec<f64> = e.iter().map(|&x| 4e8 * (x / 0.03).sqrt()).collect();
    let c = Curve::loading_envelope(&e, &s, None).unwrap();
    let err = analyse_curve(
        &c,
        &AnalysisOptions {
            modulus: ModulusOptions { r2_min: 0.9999, toe: "none".into(), ..Default::default() },
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("no linear region"), "{err}");
    // all-zero stress
    let z = vec![0.0; 300];
    let c = Curve::loading_envelope(&e, &z, None).unwrap();
    assert!(analyse_curve(&c, &AnalysisOptions::default()).unwrap_err().to_string().contains("no positive stress"));
    // unloading segment in the middle of a measured curve: handled, same E as without
    let (mut e2, mut s2) = sample(1500, 2e-5, 0.0, 0, voce);
    let k = 900;
    let (ek, sk) = (e2[k], s2[k]);
    let unload: Vec<(f64, f64)> = (1..40).map(|j| (ek - j as f64 * 1e-5, sk - E * j as f64 * 1e-5)).collect();
    let reload: Vec<(f64, f64)> = unload.iter().rev().copied().collect();
    let tail_e = e2.split_off(k + 1);
    let tail_s = s2.split_off(k + 1);
    for (a, b) in unload.into_iter().chain(reload) {
        e2.push(a);
        s2.push(b);
    }
    e2.extend(tail_e);
    s2.extend(tail_s);
    let c = Curve::loading_envelope(&e2, &s2, None).unwrap();
    assert_eq!(c.unloading_segments, 1);
    let a = analyse_curve(&c, &AnalysisOptions::default()).unwrap();
    assert!((a.modulus.e_pa / E - 1.0).abs() < 1e-9);
    let sm = a.summary();
    for v in [sm.E_GPa, sm.proportional_limit_MPa, sm.r2_max, sm.uts_MPa, sm.uniform_elongation, sm.noise_MPa] {
        assert!(v.is_finite());
    }
}
