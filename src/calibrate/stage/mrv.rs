//! Step 5 of the stage: the minimum-representative-volume study
//! ([`crate::calibrate::cubic::mrv`]): constants against element count with wall time,
//! normalised by the largest assembly (`mrv.csv`, `mrv.png`, Figure 48a), and
//! reproducibility over assembly seeds at the calibration size (Table 9).

use serde_json::{json, Value};

use crate::calibrate::cubic::dem_run::{six_paths, DemOracle};
use crate::calibrate::cubic::mrv;
use crate::calibrate::cubic::tensor::Path as StrainPath;
use crate::dem::anisotropy::{Cubic, Family, StiffnessModel};
use crate::error::Result;
use crate::io::{write_table, Table};
use crate::pipeline::RunContext;
use crate::plot::{Plot, Series};

use super::params::{run_cfg, MrvParams, MrvPaths};
use super::Setup;

/// Step 5: the MRV runs of the scene's model (the calibrated one or the seed's MRV set)
/// over the sizes and seeds, their table and plot; `results.json → mrv`. The
/// calibration assembly is reused for its own size and seed.
pub(super) fn mrv_study(s: &Setup, final_model: &StiffnessModel, oracle: &mut DemOracle, ctx: &RunContext<'_>) -> Result<Value> {
    let p = &s.p;
    let mrv_model = match p.mrv_params {
        MrvParams::Calibrated => final_model.clone(),
        MrvParams::Seed => StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, p.k0_Pa_per_m)?,
    };
    let mrv_path = match p.mrv_paths {
        MrvPaths::Combined => vec![StrainPath::Combined],
        MrvPaths::Six => six_paths(),
    };
    let mut mrv_rows: Vec<mrv::Row> = Vec::new();
    if !p.mrv_elements.is_empty() || p.reproducibility_seeds > 1 {
        let jobs = mrv::jobs(&p.mrv_elements, s.seed, p.elements, p.reproducibility_seeds);
        let pb = ctx.progress(jobs.len() as u64, "MRV and reproducibility");
        for job in jobs {
            // the calibration assembly is the base-seed assembly of its size
            let reuse = job.elements == p.elements && job.seed == s.seed;
            let r = if reuse {
                mrv::run_job(job, Some(&mut oracle.asm), &mrv_model, &mrv_path, &oracle.cfg)?
            } else {
                mrv::run_job(job, None, &mrv_model, &mrv_path, &run_cfg(p, job.seed))?
            };
            mrv_rows.push(r);
            pb.inc(1);
        }
        pb.finish_and_clear();
    }
    let mrv_norm = mrv::normalised(&mrv_rows);
    let mrv_n = mrv::mrv_size(&mrv_rows, p.mrv_tol);
    let repro = mrv::reproducibility(&mrv_rows, p.elements);
    if !mrv_rows.is_empty() {
        write_mrv_table(s, &mrv_rows, &mrv_norm)?;
    }
    if mrv_norm.len() >= 2 {
        mrv_plot(s, &mrv_norm)?;
    }
    let cub_json = |c: &Cubic| json!({"C11": c.c11 * 1e-9, "C12": c.c12 * 1e-9, "C44": c.c44 * 1e-9});
    Ok(json!({
        "params": {"family": mrv_model.family.name(), "a_n": mrv_model.a_n, "a_s": mrv_model.a_s, "a_k": mrv_model.a_k, "source": p.mrv_params},
        "paths": p.mrv_paths, "tol": p.mrv_tol, "mrv_elements": mrv_n,
        "rows": mrv_rows.len(),
        "largest_elements": mrv_norm.last().map(|x| x.0),
        "total_wall_s": mrv_rows.iter().map(|r| r.wall_s()).sum::<f64>(),
        "reproducibility": repro.as_ref().map(|r| json!({
            "elements": r.elements, "seeds": r.seeds, "ratios": r.ratios,
            "mean_GPa": cub_json(&r.mean), "sd_GPa": cub_json(&r.sd), "spread_GPa": cub_json(&r.spread), "mean_se_GPa": cub_json(&r.mean_se),
            "ratio_mean": r.ratio_mean, "ratio_sd": r.ratio_sd, "ratio_spread": r.ratio_spread, "mean_ratio_se": r.mean_ratio_se,
        })),
    }))
}

/// `mrv.csv`: every run with its constants, standard errors, ratios, the constants over
/// those of the largest assembly (size-sweep rows only) and the wall times.
fn write_mrv_table(s: &Setup, rr: &[mrv::Row], mrv_norm: &[(usize, [f64; 3])]) -> Result<()> {
    let norm_of = |r: &mrv::Row, k: usize| {
        if r.job.sweep {
            mrv_norm.iter().find(|(n, _)| *n == r.job.elements).map_or(f64::NAN, |x| x.1[k])
        } else {
            f64::NAN
        }
    };
    let t = Table::new()
        .i64("elements_requested", rr.iter().map(|r| r.job.elements as i64).collect())
        .i64("assembly_seed", rr.iter().map(|r| r.job.seed as i64).collect())
        .i64("size_sweep", rr.iter().map(|r| r.job.sweep as i64).collect())
        .i64("elements", rr.iter().map(|r| r.elements as i64).collect())
        .i64("bonds", rr.iter().map(|r| r.bonds as i64).collect())
        .f64("coordination", rr.iter().map(|r| r.coordination).collect())
        .f64("C11_GPa", rr.iter().map(|r| r.cubic.c11 * 1e-9).collect())
        .f64("C12_GPa", rr.iter().map(|r| r.cubic.c12 * 1e-9).collect())
        .f64("C44_GPa", rr.iter().map(|r| r.cubic.c44 * 1e-9).collect())
        .f64("se_C11_GPa", rr.iter().map(|r| r.se.c11 * 1e-9).collect())
        .f64("se_C12_GPa", rr.iter().map(|r| r.se.c12 * 1e-9).collect())
        .f64("se_C44_GPa", rr.iter().map(|r| r.se.c44 * 1e-9).collect())
        .f64("C12_C11", rr.iter().map(|r| r.ratios()[0]).collect())
        .f64("C44_C11", rr.iter().map(|r| r.ratios()[1]).collect())
        .f64("C11_over_largest", rr.iter().map(|r| norm_of(r, 0)).collect())
        .f64("C12_over_largest", rr.iter().map(|r| norm_of(r, 1)).collect())
        .f64("C44_over_largest", rr.iter().map(|r| norm_of(r, 2)).collect())
        .f64("generation_s", rr.iter().map(|r| r.generation_s).collect())
        .f64("loading_s", rr.iter().map(|r| r.loading_s).collect());
    write_table(&s.out.join("mrv"), &t)
}

/// `mrv.png` (Figure 48a): the constants over those of the largest assembly against
/// element count, with the band of the MRV tolerance.
fn mrv_plot(s: &Setup, mrv_norm: &[(usize, [f64; 3])]) -> Result<()> {
    let tol = s.p.mrv_tol;
    let xs: Vec<f64> = mrv_norm.iter().map(|x| x.0 as f64).collect();
    let mut pl = Plot::new("Constants against assembly size (Figure 48a)", "elements", "C / C(largest assembly)");
    for (k, name) in ["C11", "C12", "C44"].iter().enumerate() {
        pl = pl.with(Series::line(name, xs.clone(), mrv_norm.iter().map(|x| x.1[k]).collect()));
    }
    let (x0, x1) = (xs[0], xs[xs.len() - 1]);
    pl = pl
        .with(Series::thin(&format!("±{} % (MRV tolerance)", tol * 100.0), vec![x0, x1], vec![1.0 + tol, 1.0 + tol]))
        .with(Series::thin("", vec![x0, x1], vec![1.0 - tol, 1.0 - tol]));
    pl.save(&s.out.join("mrv"))
}
