//! The fitted 3-D Laguerre polycrystal: sections reproduce the target distribution
//! within the reported distance, the lookup agrees with the voxel image, and the
//! saved polycrystal gives the same grains after loading.

use matpipe::micro::quat::Quat;
use matpipe::micro::stats::{ks_vs_cdf, LogNormal};
use matpipe::micro::tessellation::fit::{fit, FitParams, Target};
use matpipe::micro::tessellation::Polycrystal;

#[test]
fn fitted_tessellation_reproduces_a_lognormal_section_distribution() {
    let ln = LogNormal { mu: 1.0, sigma: 0.5 };
    let p = FitParams { grains: 120, iterations: 16, voxels_per_grain: 300, ..Default::default() };
    let f = fit(&p, &Target::LogNormal(ln), |_| {}).unwrap();
    // the reported distance is the distance to the target sample; against the exact cdf it
    // may differ by the target sample's own discretisation (2000 quantiles)
    let ks_exact = ks_vs_cdf(&f.section_ecd_um, |d| ln.cdf(d));
    assert!(ks_exact <= f.ks_distance + 0.01, "{ks_exact} vs reported {}", f.ks_distance);
    assert!(f.ks_distance < 0.08, "KS {}", f.ks_distance);
    // convergence: the best iterate is better than the first
    assert!(f.ks_distance < f.history[0].ks_distance);
    let total: f64 = f.volumes_um3.iter().sum();
    let b = f.tess.box_um;
    assert!((total - b[0] * b[1] * b[2]).abs() < 1e-6 * total);
    assert!(f.volumes_um3.iter().all(|v| *v > 0.0));
    // exact lookup agrees with the voxel labels
    let v = &f.voxels;
    for k in (0..v.labels.len()).step_by(97) {
        let (x, y, z) = (k % v.n[0], (k / v.n[0]) % v.n[1], k / (v.n[0] * v.n[1]));
        let p = [(x as f64 + 0.5) * v.h[0], (y as f64 + 0.5) * v.h[1], (z as f64 + 0.5) * v.h[2]];
        assert_eq!(f.tess.grain_at(p), v.labels[k] as usize);
    }
}

#[test]
fn polycrystal_save_load_roundtrip_and_periodic_lookup() {
    let ln = LogNormal { mu: 0.0, sigma: 0.3 };
    let p = FitParams { grains: 40, iterations: 4, voxels_per_grain: 200, ..Default::default() };
    let f = fit(&p, &Target::LogNormal(ln), |_| {}).unwrap();
    let nb: Vec<Vec<u32>> = f.voxels.neighbours(f.tess.len()).iter().map(|m| m.keys().copied().collect()).collect();
    assert!(nb.iter().all(|n| !n.is_empty()));
    let ori: Vec<Quat> = (0..40).map(|i| Quat::from_axis_angle([1.0, 2.0, 3.0], i as f64 * 0.1)).collect();
    let pc = Polycrystal::new(f.tess.clone(), ori, f.volumes_um3.clone(), nb).unwrap();
    let d = tempfile::tempdir().unwrap();
    pc.save(&d.path().join("pc.json")).unwrap();
    let back = Polycrystal::load(&d.path().join("pc.json")).unwrap();
    let l = pc.tess.box_um[0];
    for i in 0..200 {
        let x = [(i as f64 * 0.37) % l, (i as f64 * 0.71) % l, (i as f64 * 0.13) % l];
        assert_eq!(pc.grain_at(x), back.grain_at(x));
        // periodic: a shift by the box edge is the same point
        assert_eq!(pc.grain_at(x), pc.grain_at([x[0] + l, x[1] - l, x[2]]));
    }
    assert_eq!(pc.table().rows().unwrap(), 40);
    assert!(Polycrystal::new(f.tess.clone(), vec![], vec![], vec![]).is_err());
}

#[test]
fn bad_fit_requests_are_refused() {
    let ln = LogNormal { mu: 0.0, sigma: 0.3 };
    let e = fit(&FitParams { grains: 1, ..Default::default() }, &Target::LogNormal(ln), |_| {}).unwrap_err().to_string();
    assert!(e.contains("grains"), "{e}");
    let e = fit(&FitParams::default(), &Target::LogNormal(LogNormal { mu: 0.0, sigma: -1.0 }), |_| {}).unwrap_err().to_string();
    assert!(e.contains("ecd_lognormal"), "{e}");
    let e = fit(&FitParams::default(), &Target::Sample(vec![1.0]), |_| {}).unwrap_err().to_string();
    assert!(e.contains("at least 2"), "{e}");
}
