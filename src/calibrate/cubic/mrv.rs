//! Minimum representative volume and reproducibility over assembly seeds (seed section
//! 2.2.5.3.4, Figure 48a, section 2.2.5.3.11, Table 9).
//!
//! One model is measured on assemblies of increasing element count N (one assembly
//! seed per size) and on several assemblies of one size generated from different
//! seeds. Each run reports C11, C12, C44, their block standard errors
//! ([`super::dem_run`]), the generation and loading wall times: the study is the
//! model's error-against-run-time table.
//!
//! # Convergence (Figure 48a)
//!
//! As in the seed, every constant is normalised by that of the largest assembly,
//! X(N)/X(N_max). The MRV reported here is the smallest size N* from which on every
//! measured size stays within a relative tolerance τ of the largest:
//!
//! ```text
//! N* = min { N : |X(N')/X(N_max) − 1| ≤ τ  for X ∈ {C11, C12, C44} and all N' ≥ N }.
//! ```
//!
//! (The seed chose "the next-to-smallest size in which the variation from one assembly
//! to another originated solely from the measurement spheres"; τ makes that choice
//! explicit.) With fewer than two sizes, or when only the largest qualifies, no MRV is
//! claimed.
//!
//! # Reproducibility (Table 9)
//!
//! For the assemblies of one size: mean, sample standard deviation and spread
//! (max − min) of C11, C12, C44 and of C12/C11, C44/C11 over the seeds, beside the
//! mean block standard error of one run. Agreement of the seed-to-seed sd with the
//! block standard error says the scatter is the packing's statistical error.

use serde::{Deserialize, Serialize};

use super::dem_run::{generate, measure, BondModel, RunConfig};
use super::tensor::Path;
use crate::dem::anisotropy::stiffness::StiffnessModel;
use crate::dem::anisotropy::Cubic;
use crate::dem::assembly::Assembly;
use crate::error::{Error, Result};

/// One assembly to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Job {
    /// Elements requested.
    pub elements: usize,
    /// Assembly seed.
    pub seed: u64,
    /// Part of the size sweep (`true`) or an extra seed of the reproducibility set.
    pub sweep: bool,
}

/// The k-th assembly seed of the reproducibility set (k = 0 is the base seed).
pub fn seed_k(base: u64, k: usize) -> u64 {
    base.wrapping_add(k as u64 * 7919)
}

/// The jobs of a study: the sizes of `sizes` with the base seed, and `repro_seeds`
/// assemblies of `repro_size` elements (the base seed and `repro_seeds − 1` others;
/// the base-seed one is shared with the sweep when `repro_size` is one of the sizes).
/// The order is the sizes ascending with the extra seeds right after `repro_size`, so
/// that an interrupted study has the small sizes and Table 9 first.
pub fn jobs(sizes: &[usize], base: u64, repro_size: usize, repro_seeds: usize) -> Vec<Job> {
    let mut s: Vec<usize> = sizes.to_vec();
    s.sort_unstable();
    s.dedup();
    let mut out = Vec::new();
    let extra = |out: &mut Vec<Job>| {
        for k in 1..repro_seeds {
            out.push(Job { elements: repro_size, seed: seed_k(base, k), sweep: false });
        }
    };
    let mut done_extra = repro_seeds <= 1;
    for &n in &s {
        if !done_extra && n > repro_size {
            out.push(Job { elements: repro_size, seed: base, sweep: false });
            extra(&mut out);
            done_extra = true;
        }
        out.push(Job { elements: n, seed: base, sweep: true });
        if !done_extra && n == repro_size {
            extra(&mut out);
            done_extra = true;
        }
    }
    if !done_extra {
        out.push(Job { elements: repro_size, seed: base, sweep: false });
        extra(&mut out);
    }
    out
}

/// One measured assembly.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Row {
    /// The job.
    pub job: Job,
    /// Elements kept, bonds, coordination.
    pub elements: usize,
    /// Bonds.
    pub bonds: usize,
    /// Mean coordination.
    pub coordination: f64,
    /// Constants, Pa.
    pub cubic: Cubic,
    /// Block standard errors, Pa.
    pub se: Cubic,
    /// Block standard errors of C12/C11, C44/C11, Z.
    pub ratio_se: [f64; 3],
    /// Steps per path.
    pub steps_per_path: u64,
    /// Generation wall time, s.
    pub generation_s: f64,
    /// Loading (strain paths) wall time, s.
    pub loading_s: f64,
    /// Warnings of the run.
    pub flags: Vec<String>,
}

impl Row {
    /// (C12/C11, C44/C11).
    pub fn ratios(&self) -> [f64; 2] {
        [self.cubic.c12 / self.cubic.c11, self.cubic.c44 / self.cubic.c11]
    }
    /// Total wall time, s.
    pub fn wall_s(&self) -> f64 {
        self.generation_s + self.loading_s
    }
}

/// Measure `model` on one assembly (generated here unless `asm` is given).
pub fn run_job(job: Job, asm: Option<&mut Assembly>, model: &StiffnessModel, paths: &[Path], cfg: &RunConfig) -> Result<Row> {
    let mut own;
    let a = match asm {
        Some(a) => a,
        None => {
            own = generate(job.elements, job.seed)?;
            &mut own
        }
    };
    let r = measure(a, &BondModel::Spheroid(model.clone()), paths, &RunConfig { seed: job.seed, ..cfg.clone() })?;
    Ok(Row {
        job,
        elements: a.report.elements,
        bonds: a.report.bonds,
        coordination: a.report.coordination,
        cubic: r.cubic,
        se: r.standard_error,
        ratio_se: r.ratio_se,
        steps_per_path: r.steps_per_path,
        generation_s: a.report.wall_s,
        loading_s: r.wall_s,
        flags: r.flags,
    })
}

/// The rows of the size sweep (base seed), ascending in size.
pub fn sweep(rows: &[Row]) -> Vec<&Row> {
    let mut v: Vec<&Row> = rows.iter().filter(|r| r.job.sweep).collect();
    v.sort_by_key(|r| r.job.elements);
    v
}

/// X(N)/X(N_max) for C11, C12, C44 of each sweep row (Figure 48a).
pub fn normalised(rows: &[Row]) -> Vec<(usize, [f64; 3])> {
    let s = sweep(rows);
    let Some(last) = s.last() else { return vec![] };
    let l = last.cubic;
    s.iter().map(|r| (r.job.elements, [r.cubic.c11 / l.c11, r.cubic.c12 / l.c12, r.cubic.c44 / l.c44])).collect()
}

/// The MRV N* for tolerance `tol` (see the module documentation), `None` when fewer
/// than two sizes were measured or only the largest qualifies.
pub fn mrv_size(rows: &[Row], tol: f64) -> Option<usize> {
    let n = normalised(rows);
    if n.len() < 2 {
        return None;
    }
    let ok = |x: &[f64; 3]| x.iter().all(|v| (v - 1.0).abs() <= tol);
    let mut first = n.len() - 1;
    while first > 0 && ok(&n[first - 1].1) {
        first -= 1;
    }
    (first < n.len() - 1).then(|| n[first].0)
}

/// Statistics over the assemblies of one size (Table 9).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reproducibility {
    /// Elements requested.
    pub elements: usize,
    /// Assembly seeds.
    pub seeds: Vec<u64>,
    /// (C12/C11, C44/C11) of each assembly.
    pub ratios: Vec<[f64; 2]>,
    /// Mean constants, Pa.
    pub mean: Cubic,
    /// Sample standard deviation of the constants, Pa.
    pub sd: Cubic,
    /// max − min of the constants, Pa.
    pub spread: Cubic,
    /// Mean, sd and spread of C12/C11 and C44/C11.
    pub ratio_mean: [f64; 2],
    /// Sample standard deviation of the ratios.
    pub ratio_sd: [f64; 2],
    /// max − min of the ratios.
    pub ratio_spread: [f64; 2],
    /// Mean block standard error of one run: constants (Pa) and ratios.
    pub mean_se: Cubic,
    /// Mean block standard error of the ratios.
    pub mean_ratio_se: [f64; 2],
}

/// Table 9 statistics of the rows with `elements` requested (needs two or more).
pub fn reproducibility(rows: &[Row], elements: usize) -> Option<Reproducibility> {
    let mut set: Vec<&Row> = rows.iter().filter(|r| r.job.elements == elements).collect();
    set.sort_by_key(|r| r.job.seed);
    set.dedup_by_key(|r| r.job.seed);
    if set.len() < 2 {
        return None;
    }
    let n = set.len() as f64;
    let stats = |f: &dyn Fn(&Row) -> f64| {
        let v: Vec<f64> = set.iter().map(|r| f(r)).collect();
        let m = v.iter().sum::<f64>() / n;
        let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let sp = v.iter().copied().fold(f64::NEG_INFINITY, f64::max) - v.iter().copied().fold(f64::INFINITY, f64::min);
        (m, sd, sp)
    };
    let (m11, s11, p11) = stats(&|r| r.cubic.c11);
    let (m12, s12, p12) = stats(&|r| r.cubic.c12);
    let (m44, s44, p44) = stats(&|r| r.cubic.c44);
    let (r12, q12, w12) = stats(&|r| r.ratios()[0]);
    let (r44, q44, w44) = stats(&|r| r.ratios()[1]);
    let mean_of = |f: &dyn Fn(&Row) -> f64| set.iter().map(|r| f(r)).sum::<f64>() / n;
    Some(Reproducibility {
        elements,
        seeds: set.iter().map(|r| r.job.seed).collect(),
        ratios: set.iter().map(|r| r.ratios()).collect(),
        mean: Cubic { c11: m11, c12: m12, c44: m44 },
        sd: Cubic { c11: s11, c12: s12, c44: s44 },
        spread: Cubic { c11: p11, c12: p12, c44: p44 },
        ratio_mean: [r12, r44],
        ratio_sd: [q12, q44],
        ratio_spread: [w12, w44],
        mean_se: Cubic { c11: mean_of(&|r| r.se.c11), c12: mean_of(&|r| r.se.c12), c44: mean_of(&|r| r.se.c44) },
        mean_ratio_se: [mean_of(&|r| r.ratio_se[0]), mean_of(&|r| r.ratio_se[1])],
    })
}

/// Check a list of sizes (each ≥ 100 elements).
pub fn check_sizes(sizes: &[usize]) -> Result<()> {
    if let Some(n) = sizes.iter().find(|&&n| n < 100) {
        return Err(Error::invalid("MRV sizes", format!("{n} elements: need at least 100")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(n: usize, seed: u64, sweep: bool, c: [f64; 3]) -> Row {
        Row {
            job: Job { elements: n, seed, sweep },
            elements: n,
            bonds: 3 * n,
            coordination: 6.0,
            cubic: Cubic { c11: c[0], c12: c[1], c44: c[2] },
            se: Cubic { c11: 1.0, c12: 0.5, c44: 0.5 },
            ratio_se: [0.01, 0.01, 0.02],
            steps_per_path: 100,
            generation_s: 1.0,
            loading_s: 2.0,
            flags: vec![],
        }
    }

    #[test]
    fn jobs_put_the_small_sizes_and_table9_first() {
        let j = jobs(&[20, 5, 10, 80], 7, 10, 3);
        let e: Vec<(usize, bool)> = j.iter().map(|j| (j.elements, j.sweep)).collect();
        assert_eq!(e, vec![(5, true), (10, true), (10, false), (10, false), (20, true), (80, true)]);
        assert_eq!(j[2].seed, seed_k(7, 1));
        // a reproducibility size outside the sweep gets its own base-seed assembly
        let j = jobs(&[5, 80], 7, 30, 2);
        let e: Vec<(usize, u64, bool)> = j.iter().map(|j| (j.elements, j.seed, j.sweep)).collect();
        assert_eq!(e, vec![(5, 7, true), (30, 7, false), (30, seed_k(7, 1), false), (80, 7, true)]);
        assert_eq!(jobs(&[5], 7, 5, 1).len(), 1);
    }

    #[test]
    fn figure48a_normalisation_and_the_mrv_rule() {
        let rows = vec![
            row(5000, 1, true, [90.0, 30.0, 40.0]),
            row(10000, 1, true, [99.0, 30.5, 39.0]),
            row(20000, 1, true, [100.5, 30.2, 40.3]),
            row(40000, 1, true, [100.0, 30.0, 40.0]),
        ];
        let n = normalised(&rows);
        assert_eq!(n.len(), 4);
        assert!((n[0].1[0] - 0.9).abs() < 1e-12 && n[3].1 == [1.0; 3]);
        // 10,000: |ΔC12| = 1.7 % and |ΔC44| = 2.5 % → not within 2 %; 20,000 is
        assert_eq!(mrv_size(&rows, 0.02), Some(20000));
        assert_eq!(mrv_size(&rows, 0.03), Some(10000));
        assert_eq!(mrv_size(&rows, 0.001), None);
        assert_eq!(mrv_size(&rows[..1], 0.5), None);
        // a size that falls outside again after converging resets the MRV
        let mut r2 = rows.clone();
        r2[2].cubic.c11 = 110.0;
        assert_eq!(mrv_size(&r2, 0.03), None);
    }

    #[test]
    fn table9_statistics_over_seeds() {
        let rows = vec![
            row(100, 1, true, [100.0, 30.0, 43.0]),
            row(100, 2, false, [102.0, 31.0, 44.0]),
            row(100, 3, false, [98.0, 30.0, 44.0]),
            row(200, 1, true, [100.0, 30.0, 43.0]),
        ];
        let r = reproducibility(&rows, 100).unwrap();
        assert_eq!(r.seeds, vec![1, 2, 3]);
        assert!((r.mean.c11 - 100.0).abs() < 1e-12 && (r.sd.c11 - 2.0).abs() < 1e-12 && (r.spread.c11 - 4.0).abs() < 1e-12);
        assert!((r.ratio_spread[0] - (30.0 / 98.0 - 0.3)).abs() < 1e-12);
        assert!((r.mean_se.c12 - 0.5).abs() < 1e-12);
        assert!(reproducibility(&rows, 200).is_none());
        assert!(check_sizes(&[50]).is_err() && check_sizes(&[100, 5000]).is_ok());
    }
}
