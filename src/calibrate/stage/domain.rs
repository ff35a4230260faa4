//! Step 6 of the stage: the accessible domain (Figures 51 and C.1): random α samples of
//! both families with the mean-field model and with DEM runs on a small assembly
//! (`domain_dem.csv`), the calibration runs, the region the volumetric term adds and its
//! DEM runs, the literature crystals and the target (`domain.png`); slices at fixed α_k
//! of each family's DEM surrogate (mean field + GP discrepancy, `slices_<family>.png`,
//! `slices.csv`, Figures 52–53) and of the calibrated family on the equal-anisotropy
//! plane a_n = a_s (Figure 56; `slices_equal_anisotropy.png`).

use std::time::Instant;

use serde_json::{json, Value};

use crate::calibrate::cubic::analytic::{ratios_fast, OctantQuadrature};
use crate::calibrate::cubic::calibration::Space;
use crate::calibrate::cubic::dem_run::{generate, RunConfig};
use crate::calibrate::cubic::domain::{contour_points, domain_plot, sample_analytic, sample_dem, Crystal, DemSample};
use crate::calibrate::cubic::slices::{save_png as save_slices, slices, Surrogate};
use crate::calibrate::cubic::surrogate::Gp;
use crate::calibrate::cubic::term::region as term_region;
use crate::dem::anisotropy::StiffnessModel;
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::pipeline::RunContext;
use crate::plot::{Plot, Series};

use super::cubic::DemCalibration;
use super::Setup;

/// A labelled cloud of (C12/C11, C44/C11) points of the domain plot.
type Cloud = (String, Vec<[f64; 2]>);

/// The random samples of the two basic families.
struct Samples {
    /// Mean-field and DEM clouds, in plot order.
    clouds: Vec<Cloud>,
    /// The DEM samples of each family that ran.
    dem: Vec<(Space, Vec<DemSample>)>,
    /// The DEM samples refused, each with its family and reason.
    refused: Vec<String>,
}

/// Step 6: the domain plot, the DEM samples' table and the surrogate slices;
/// `results.json → domain`.
pub(super) fn domain(s: &Setup, crystals: &[Crystal], dc: &DemCalibration, vol_points: &[[f64; 2]], final_model: &StiffnessModel, ctx: &RunContext<'_>) -> Result<Value> {
    let (p, out, seed) = (&s.p, &s.out, s.seed);
    let t_dom = Instant::now();
    let pb = ctx.progress(3, "domain maps");
    let Samples { mut clouds, dem: dem_samples, refused: dem_refused } = samples(s)?;
    pb.inc(1);
    clouds.push(("DEM calibration runs".into(), dc.run_ratios()));
    if p.volumetric {
        clouds.push(("imposed bonds + term (mean field)".into(), term_region(seed ^ 0x51)));
        clouds.push(("DEM runs with the term".into(), vol_points.to_vec()));
    }
    domain_plot(&out.join("domain"), "Accessible domain (Figure 51 / C.1)", &clouds, crystals, Some(("target".into(), s.tr)))?;
    if !dem_samples.is_empty() {
        write_domain_dem(s, &dem_samples)?;
    }
    pb.inc(1);
    let slice_json = surrogate_slices(s, dc, &dem_samples)?;
    pb.inc(1);
    let domain_s = t_dom.elapsed().as_secs_f64();
    equal_anisotropy(s, dc, final_model)?;
    pb.finish_and_clear();
    Ok(json!({
        "dem_samples": dem_samples.iter().map(|(s, v)| json!({"family": s.name(), "ran": v.len(), "flagged": v.iter().filter(|x| x.flagged).count(),
            "loading_wall_s": v.iter().map(|x| x.wall_s).sum::<f64>()})).collect::<Vec<_>>(),
        "dem_elements": p.domain_dem_elements, "refused": dem_refused, "wall_s": domain_s,
        "slices": slice_json,
    }))
}

/// Random uniform α samples of both basic families: with the mean-field model
/// (`domain_samples`) and with DEM runs on a small assembly (`domain_dem_samples`,
/// whole-assembly measurement).
fn samples(s: &Setup) -> Result<Samples> {
    let (p, seed) = (&s.p, s.seed);
    let mut clouds = Vec::new();
    if p.domain_samples > 0 {
        for sp in &s.spaces[..2] {
            let pts = sample_analytic(sp, p.domain_samples, seed ^ 0xd0, &OctantQuadrature::new(32), true);
            clouds.push((format!("mean field {}", sp.name()), pts.iter().map(|x| x.1).collect::<Vec<_>>()));
        }
    }
    let mut dem: Vec<(Space, Vec<DemSample>)> = Vec::new();
    let mut refused_all: Vec<String> = Vec::new();
    if p.domain_dem_samples > 0 {
        let asm_d = generate(p.domain_dem_elements, seed ^ 0xd3)?;
        // whole-assembly measurement: measurement spheres are too noisy on a few hundred elements
        let cfg_d = RunConfig { steps: p.steps, use_spheres: false, spheres: 1, seed, ..RunConfig::default() };
        for (k, sp) in s.spaces[..2].iter().enumerate() {
            let (ok, refused) = sample_dem(sp, p.domain_dem_samples, seed ^ (0xd4 + k as u64), &asm_d, &cfg_d, p.k0_Pa_per_m);
            clouds.push((format!("DEM {} ({} elements)", sp.name(), asm_d.report.elements), ok.iter().map(|x| x.ratios).collect()));
            refused_all.extend(refused.into_iter().map(|e| format!("{}: {e}", sp.name())));
            dem.push((*sp, ok));
        }
    }
    Ok(Samples { clouds, dem, refused: refused_all })
}

/// `domain_dem.csv`: every DEM domain sample with its family, α, ratios, standard
/// errors, flag and loading wall time.
fn write_domain_dem(s: &Setup, dem_samples: &[(Space, Vec<DemSample>)]) -> Result<()> {
    let ds: Vec<(&Space, &DemSample)> = dem_samples.iter().flat_map(|(s, v)| v.iter().map(move |x| (s, x))).collect();
    write_table(
        &s.out.join("domain_dem"),
        &Table::new()
            .str("family", ds.iter().map(|(s, _)| s.name()).collect())
            .f64("alpha_n", ds.iter().map(|(_, x)| x.alpha[0]).collect())
            .f64("alpha_s", ds.iter().map(|(_, x)| x.alpha[1]).collect())
            .f64("alpha_k", ds.iter().map(|(_, x)| x.alpha[2]).collect())
            .f64("C12_C11", ds.iter().map(|(_, x)| x.ratios[0]).collect())
            .f64("C44_C11", ds.iter().map(|(_, x)| x.ratios[1]).collect())
            .f64("se_C12_C11", ds.iter().map(|(_, x)| x.ratio_se[0]).collect())
            .f64("se_C44_C11", ds.iter().map(|(_, x)| x.ratio_se[1]).collect())
            .i64("flagged", ds.iter().map(|(_, x)| x.flagged as i64).collect())
            .f64("loading_wall_s", ds.iter().map(|(_, x)| x.wall_s).collect()),
    )
}

/// Slices of each basic family's DEM surrogate (Figures 52–53) at α_k = 0.25, 0.5, 0.75:
/// the mean field corrected by a Gaussian process fitted to the family's DEM domain
/// samples (and, for the calibrated family, the calibration runs), its noise the samples'
/// mean ratio standard error (at least 2·10⁻³; 5·10⁻³ without samples). Writes
/// `slices_<family>.png` and `slices.csv`; returns each family's `results.json` entry.
fn surrogate_slices(s: &Setup, dc: &DemCalibration, dem_samples: &[(Space, Vec<DemSample>)]) -> Result<Vec<Value>> {
    let out = &s.out;
    let ak_slices = [0.25, 0.5, 0.75];
    let mut slice_json = Vec::new();
    let mut slice_rows: Vec<(String, f64, f64, f64, [f64; 5])> = Vec::new();
    for sp in &s.spaces[..2] {
        let mut data: Vec<([f64; 3], [f64; 2])> = Vec::new();
        let mut se = Vec::new();
        if let Some((_, v)) = dem_samples.iter().find(|(x, _)| x == sp) {
            data.extend(v.iter().map(|x| (x.alpha, x.ratios)));
            se.extend(v.iter().map(|x| 0.5 * (x.ratio_se[0] + x.ratio_se[1])));
        }
        if *sp == dc.space {
            data.extend(dc.cal.steps.iter().map(|st| (st.alpha, st.measured)));
        }
        let noise = if se.is_empty() { 5e-3 } else { (se.iter().sum::<f64>() / se.len() as f64).max(2e-3) };
        let sur = Surrogate::fit(*sp, &data, noise, OctantQuadrature::new(24))?;
        let sl = slices(&sur, &ak_slices, 30);
        let name = sp.name();
        save_slices(
            &out.join(format!("slices_{name}")),
            &format!("{name}: DEM surrogate (mean field + GP discrepancy from {} DEM runs) at fixed α_k", sur.samples),
            &sl,
        )?;
        let sd_max = sl.iter().flat_map(|x| x.values.iter().map(|v| v[3].max(v[4]))).filter(|v| v.is_finite()).fold(0.0, f64::max);
        slice_json.push(json!({"family": name, "dem_samples": sur.samples, "alpha_k": ak_slices, "noise_sd": noise, "max_sd": sd_max}));
        for x in &sl {
            for i in 0..=x.n {
                for j in 0..=x.n {
                    slice_rows.push((name.to_string(), i as f64 / x.n as f64, j as f64 / x.n as f64, x.alpha_k, x.values[i * (x.n + 1) + j]));
                }
            }
        }
    }
    write_table(
        &out.join("slices"),
        &Table::new()
            .str("family", slice_rows.iter().map(|r| r.0.clone()).collect())
            .f64("alpha_n", slice_rows.iter().map(|r| r.1).collect())
            .f64("alpha_s", slice_rows.iter().map(|r| r.2).collect())
            .f64("alpha_k", slice_rows.iter().map(|r| r.3).collect())
            .f64("C12_C11", slice_rows.iter().map(|r| r.4[0]).collect())
            .f64("C44_C11", slice_rows.iter().map(|r| r.4[1]).collect())
            .f64("zener", slice_rows.iter().map(|r| r.4[2]).collect())
            .f64("sd_C12_C11", slice_rows.iter().map(|r| r.4[3]).collect())
            .f64("sd_C44_C11", slice_rows.iter().map(|r| r.4[4]).collect()),
    )?;
    Ok(slice_json)
}

/// `slices_equal_anisotropy.png` (Figure 56): contours of the calibrated family's
/// surrogate on the a_n = a_s plane, the mean field plus Gaussian-process discrepancies
/// fitted to the calibration runs, with those runs.
fn equal_anisotropy(s: &Setup, dc: &DemCalibration, final_model: &StiffnessModel) -> Result<()> {
    let (best_space, oq) = (&dc.space, &s.oq);
    let steps = &dc.cal.steps;
    let xs: Vec<[f64; 3]> = steps.iter().map(|s| s.alpha).collect();
    let d12: Vec<f64> = steps.iter().map(|s| s.measured[0] - ratios_fast(&best_space.model(s.alpha, 1.0).unwrap_or_else(|_| final_model.clone()), oq)[0]).collect();
    let d44: Vec<f64> = steps.iter().map(|s| s.measured[1] - ratios_fast(&best_space.model(s.alpha, 1.0).unwrap_or_else(|_| final_model.clone()), oq)[1]).collect();
    let g12 = Gp::fit(&xs, &d12, 5e-3, 0.01)?;
    let g44 = Gp::fit(&xs, &d44, 5e-3, 0.01)?;
    let oq24 = OctantQuadrature::new(24);
    let sur = |u: f64, v: f64, which: usize| -> f64 {
        let al = [u, u, v];
        let Ok(m) = best_space.model(al, 1.0) else { return f64::NAN };
        let r = ratios_fast(&m, &oq24);
        if which == 0 {
            r[0] + g12.predict(&al).0
        } else {
            r[1] + g44.predict(&al).0
        }
    };
    let mut sp = Plot::new(
        &format!("Surrogate on the a_n = a_s plane ({})", best_space.name()),
        "α_n = α_s (Eq. 36)",
        "α_k (Eq. 36)",
    );
    sp.x_range = Some((0.0, 1.0));
    sp.y_range = Some((0.0, 1.0));
    for (which, name, levels) in [(0usize, "C12/C11", [0.15, 0.25, 0.35, 0.45]), (1, "C44/C11", [0.3, 0.4, 0.5, 0.6])] {
        for lv in levels {
            let (x, y) = contour_points(&|u, v| sur(u, v, which), lv, 40);
            if !x.is_empty() {
                sp = sp.with(Series::points(&format!("{name} = {lv}"), x, y));
            }
        }
    }
    sp = sp.with(Series::points("DEM runs", xs.iter().map(|a| 0.5 * (a[0] + a[1])).collect(), xs.iter().map(|a| a[2]).collect()));
    sp.save(&s.out.join("slices_equal_anisotropy"))
}
