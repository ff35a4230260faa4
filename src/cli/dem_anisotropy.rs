//! `matpipe dem analytic|stiffness|mrv`: cubic bond-stiffness model commands.

use std::process::ExitCode;

use clap::{Args, Subcommand};
use serde_json::json;

use matpipe::calibrate::cubic::analytic::{analytic_with_term, appendix_d, SphereQuadrature, ACCURATE_N};
use matpipe::calibrate::cubic::dem_run::{generate, measure, six_paths, BondModel, RunConfig};
use matpipe::calibrate::cubic::mrv;
use matpipe::calibrate::cubic::tensor::Path;
use matpipe::calibrate::cubic::voigt::to_nested;
use matpipe::dem::anisotropy::{Family, StiffnessModel};

/// The model parameters shared by both commands.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Model family: `z-gt-1` (normal stiffness on ⟨111⟩ spheroids, shear on ⟨100⟩) or
    /// `z-lt-1` (normal on ⟨100⟩, shear on ⟨111⟩).
    #[arg(long, default_value = "z-gt-1")]
    pub family: String,
    /// Aspect ratio a_n of the normal-stiffness spheroids (0.01–100).
    #[arg(long = "an")]
    pub a_n: f64,
    /// Aspect ratio a_s of the shear-stiffness spheroids (0.01–100).
    #[arg(long = "as")]
    pub a_s: f64,
    /// Ratio a_k = k_s/k_n of the shear to normal stiffness magnitude (1e-4–1).
    #[arg(long = "ak")]
    pub a_k: f64,
    /// Weight of the ⟨110⟩ extension of Appendix D (0 = the seed's basic model; 0.5 in the seed).
    #[arg(long, default_value_t = 0.0)]
    pub w110: f64,
    /// Deviatoric constant a of the volumetric many-body term (0: none; a < 0 softens
    /// both shear moduli, raises ν and C12/C11; k̄ = k0).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub deviatoric: f64,
    /// Volumetric constant b of the many-body term (changes the bulk modulus only).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub volumetric: f64,
}

impl ModelArgs {
    fn model(&self, k0: f64) -> anyhow::Result<StiffnessModel> {
        let m = StiffnessModel::new(Family::parse(&self.family)?, self.a_n, self.a_s, self.a_k, k0)?;
        Ok(if self.w110 > 0.0 { m.with_110(self.w110)? } else { m })
    }

    fn term(&self) -> [f64; 2] {
        [self.deviatoric, self.volumetric]
    }
}

/// How a DEM stiffness run is driven and measured (shared by `stiffness` and `mrv`).
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Normal stiffness magnitude k0 per unit bond area, Pa/m.
    #[arg(long, default_value_t = 1e14)]
    k0: f64,
    /// Steps per path for a uniform stiffness (scaled up with the stiffness contrast).
    #[arg(long, default_value_t = 1500)]
    steps: u64,
    /// Number of measurement spheres.
    #[arg(long, default_value_t = 200)]
    spheres: usize,
    /// Measure stress and strain on the whole assembly (Love–Weber over all bonds, grip
    /// strain) instead of the measurement spheres.
    #[arg(long)]
    whole: bool,
}

impl RunArgs {
    fn config(&self, seed: u64, term: [f64; 2]) -> RunConfig {
        RunConfig { steps: self.steps, spheres: self.spheres, seed, use_spheres: !self.whole, volumetric: term, ..RunConfig::default() }
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Analytic mean-field constants (seed Appendix A): C12/C11, C44/C11, Zener ratio and
    /// the 6×6 tensor normalised by C11.
    Analytic {
        #[command(flatten)]
        model: ModelArgs,
        /// Gauss–Legendre order of the sphere quadrature (192: ratios to ~2e-5).
        #[arg(long, default_value_t = ACCURATE_N)]
        quadrature: usize,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// DEM stiffness tensor: generate an assembly, assign the bond stiffnesses, run the six
    /// strain paths (Eq. 37–42, 21 constants by least squares) or the combined path (Eq. 48).
    Stiffness {
        #[command(flatten)]
        model: ModelArgs,
        /// Elements of the generated assembly.
        #[arg(long, default_value_t = 2000)]
        elements: usize,
        /// Random seed of the assembly and the measurement spheres.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// `six` (full tensor) or `combined` (C11, C12, C44 from one path).
        #[arg(long, default_value = "six")]
        paths: String,
        #[command(flatten)]
        run: RunArgs,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// An isotropic normal/shear bond network with the volumetric term at a requested
    /// Poisson's ratio: the mean-field deviatoric constant a for ν (b = 0), corrected
    /// by DEM runs (secant on the measured ν), then kₙ scaled to E. JSON keys: `E_GPa`,
    /// `nu`, `nu_se`, `params` {`kn_Pa_per_m`, `ks_over_kn`, `deviatoric`,
    /// `volumetric`}, `analytic_deviatoric`, `runs`, `reached`, `wall_s`.
    Isotropic {
        /// Poisson's ratio to reach (0.15–0.40 is the tested range).
        #[arg(long)]
        nu: f64,
        /// Young's modulus to reach, GPa (default: the seed's Table 14 experiments, 198 GPa).
        #[arg(long = "E", alias = "e-gpa", default_value_t = 198.0)]
        e_gpa: f64,
        /// Shear to normal bond stiffness kₛ/kₙ (the seed's Table 13: 1/5).
        #[arg(long, default_value_t = 0.2)]
        ks_over_kn: f64,
        /// Elements of the generated assembly.
        #[arg(long, default_value_t = 2000)]
        elements: usize,
        /// Random seed of the assembly.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Stop when |ν − target| is within this.
        #[arg(long, default_value_t = 0.005)]
        tol: f64,
        /// DEM runs at most before the confirmation.
        #[arg(long, default_value_t = 4)]
        max_runs: usize,
        /// Steps per strain path.
        #[arg(long, default_value_t = 1500)]
        steps: u64,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Minimum representative volume (seed Figure 48a) and reproducibility over assembly
    /// seeds (Table 9): the constants of one model against element count, with the
    /// generation and loading wall time of each size and block standard errors. Each
    /// finished assembly is also printed to stderr as one JSON line (`mrv-row {...}`), so an
    /// interrupted study keeps what it measured. JSON keys: `rows` (elements, seed, bonds,
    /// coordination, C11_GPa, C12_GPa, C44_GPa, se_GPa, c12_c11, c44_c11, generation_s,
    /// loading_s), `normalised` (C/C of the largest), `mrv_elements`, `reproducibility`.
    Mrv {
        #[command(flatten)]
        model: ModelArgs,
        /// Element counts of the size sweep, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "1000,2000,4000")]
        sizes: Vec<usize>,
        /// Size of the reproducibility set (Table 9); default: the largest sweep size
        /// below or equal to the median.
        #[arg(long)]
        repro_size: Option<usize>,
        /// Assemblies in the reproducibility set (1 = none).
        #[arg(long, default_value_t = 3)]
        repro_seeds: usize,
        /// Base assembly seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// `combined` (Eq. 48, C11, C12, C44 from one path) or `six` (full tensor).
        #[arg(long, default_value = "combined")]
        paths: String,
        #[command(flatten)]
        run: RunArgs,
        /// Relative tolerance τ of the MRV rule |X(N)/X(N_max) − 1| ≤ τ.
        #[arg(long, default_value_t = 0.02)]
        tol: f64,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Analytic { model, quadrature, json } => {
            let m = model.model(1.0)?;
            let q = SphereQuadrature::new(*quadrature);
            let r = analytic_with_term(&m, &q, model.term())?;
            let (zd, _) = appendix_d(&m, &q);
            let d1244 = r.cubic.c12 - r.cubic.c44;
            if *json {
                super::print_json(&json!({
                    "family": m.family.name(), "a_n": m.a_n, "a_s": m.a_s, "a_k": m.a_k, "w110": m.w110,
                    "deviatoric": model.deviatoric, "volumetric": model.volumetric,
                    "c12_c11": r.c12_c11, "c44_c11": r.c44_c11, "zener": r.zener,
                    "poisson_100": r.cubic.poisson100(),
                    "zener_appendix_d": zd, "c12_minus_c44_over_c11": d1244,
                    "C": to_nested(&r.c_norm, 1.0), "quadrature": quadrature,
                }))?;
            } else {
                println!("mean-field model ({}, a_n = {}, a_s = {}, a_k = {}):", m.family.name(), m.a_n, m.a_s, m.a_k);
                println!("  C12/C11 = {:.4}   C44/C11 = {:.4}   Z = {:.4}   ν⟨100⟩ = {:.4}", r.c12_c11, r.c44_c11, r.zener, r.cubic.poisson100());
                println!("  C/C11 =");
                for i in 0..6 {
                    println!("    {}", (0..6).map(|j| format!("{:8.4}", r.c_norm[(i, j)])).collect::<Vec<_>>().join(" "));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Isotropic { nu, e_gpa, ks_over_kn, elements, seed, tol, max_runs, steps, json } => {
            let t0 = std::time::Instant::now();
            let mut asm = generate(*elements, *seed)?;
            let cfg = RunConfig { steps: *steps, seed: *seed, use_spheres: false, ..RunConfig::default() };
            let quiet = *json;
            let r = matpipe::calibrate::cubic::term::isotropic(&mut asm, &cfg, *ks_over_kn, *nu, e_gpa * 1e9, *tol, 0.02, *max_runs, &mut |r| {
                if !quiet {
                    eprintln!(
                        "  a = {:+.4}  kn = {:.4e} Pa/m  →  E = {:.2} GPa, ν = {:.4} ± {:.4} (mean field {:.4})  [{:.1} s]",
                        r.deviatoric, r.kn_pa_per_m, r.e_pa * 1e-9, r.nu, r.nu_se, r.nu_predicted, r.wall_s
                    );
                }
            })?;
            let wall = t0.elapsed().as_secs_f64();
            if *json {
                super::print_json(&json!({
                    "E_GPa": r.e_pa * 1e-9, "nu": r.nu, "nu_se": r.nu_se, "nu_target": nu, "E_target_GPa": e_gpa,
                    "params": {"kn_Pa_per_m": r.kn_pa_per_m, "ks_over_kn": ks_over_kn, "deviatoric": r.deviatoric, "volumetric": 0.0},
                    "analytic_deviatoric": r.analytic_a, "runs": r.runs, "reached": r.reached,
                    "elements": asm.report.elements, "bonds": asm.report.bonds, "wall_s": wall,
                }))?;
            } else {
                println!(
                    "isotropic network with the volumetric term ({} elements): a = {:.4} (mean field {:.4}), kn = {:.4e} Pa/m, kₛ/kₙ = {}",
                    asm.report.elements, r.deviatoric, r.analytic_a, r.kn_pa_per_m, ks_over_kn
                );
                println!("  E = {:.2} GPa (target {e_gpa}), ν = {:.4} ± {:.4} (target {nu}); {} runs, {wall:.1} s", r.e_pa * 1e-9, r.nu, r.nu_se, r.runs.len());
            }
            Ok(if r.reached { ExitCode::SUCCESS } else { ExitCode::from(2) })
        }
        Command::Stiffness { model, elements, seed, paths, run, json } => {
            let k0 = &run.k0;
            let m = model.model(*k0)?;
            let p = match matpipe::names::resolve("--paths", paths, &["six", "combined"])? {
                "six" => six_paths(),
                _ => vec![Path::Combined],
            };
            let t0 = std::time::Instant::now();
            let mut asm = generate(*elements, *seed)?;
            let gen_s = t0.elapsed().as_secs_f64();
            let cfg = run.config(*seed, model.term());
            let r = measure(&mut asm, &BondModel::Spheroid(m.clone()), &p, &cfg)?;
            let wall = t0.elapsed().as_secs_f64();
            let c11 = r.cubic.c11;
            let aff = matpipe::dem::anisotropy::Cubic::symmetrise(&r.affine);
            if *json {
                super::print_json(&json!({
                    "family": m.family.name(), "a_n": m.a_n, "a_s": m.a_s, "a_k": m.a_k, "w110": m.w110, "k0_Pa_per_m": k0,
                    "deviatoric": model.deviatoric, "volumetric": model.volumetric,
                    "C_GPa": to_nested(&r.c, 1e-9),
                    "C11_GPa": c11 * 1e-9, "C12_GPa": r.cubic.c12 * 1e-9, "C44_GPa": r.cubic.c44 * 1e-9,
                    "c12_c11": r.cubic.c12 / c11, "c44_c11": r.cubic.c44 / c11, "zener": r.cubic.zener(),
                    "uncertainty_GPa": {
                        "C11": r.uncertainty.c11 * 1e-9, "C12": r.uncertainty.c12 * 1e-9, "C44": r.uncertainty.c44 * 1e-9,
                        "zero_terms_mean": if r.uncertainty.zero_terms.is_finite() { json!(r.uncertainty.zero_terms * 1e-9) } else { json!(null) },
                    },
                    "standard_error_GPa": {"C11": r.standard_error.c11 * 1e-9, "C12": r.standard_error.c12 * 1e-9, "C44": r.standard_error.c44 * 1e-9},
                    "standard_error_ratios": {"c12_c11": r.ratio_se[0], "c44_c11": r.ratio_se[1], "zener": r.ratio_se[2]},
                    "residual_rel": r.residual_rel,
                    "affine_c12_c11": aff.c12 / aff.c11, "affine_c44_c11": aff.c44 / aff.c11,
                    "strain_noise": r.strain_noise,
                    "elements": asm.report.elements, "bonds": asm.report.bonds, "coordination": asm.report.coordination,
                    "steps_per_path": r.steps_per_path, "dt_s": r.dt_s, "flags": r.flags,
                    "generation_s": gen_s, "loading_s": r.wall_s, "wall_s": wall,
                }))?;
            } else {
                println!(
                    "DEM stiffness ({} elements, {} bonds, coordination {:.2}; {} steps/path, Δt = {:.3e} s):",
                    asm.report.elements, asm.report.bonds, asm.report.coordination, r.steps_per_path, r.dt_s
                );
                println!("  C (GPa) =");
                for i in 0..6 {
                    println!("    {}", (0..6).map(|j| format!("{:8.2}", r.c[(i, j)] * 1e-9)).collect::<Vec<_>>().join(" "));
                }
                println!(
                    "  C12/C11 = {:.4} ± {:.4}   C44/C11 = {:.4} ± {:.4}   Z = {:.4} ± {:.4}   (± standard error; affine bond list: {:.4}, {:.4})",
                    r.cubic.c12 / c11,
                    r.ratio_se[0],
                    r.cubic.c44 / c11,
                    r.ratio_se[1],
                    r.cubic.zener(),
                    r.ratio_se[2],
                    aff.c12 / aff.c11,
                    aff.c44 / aff.c11
                );
                println!(
                    "  uncertainty: C11 {:.3} GPa, C12 {:.3} GPa, C44 {:.3} GPa, zero terms {:.3} GPa; residual {:.2e}",
                    r.uncertainty.c11 * 1e-9,
                    r.uncertainty.c12 * 1e-9,
                    r.uncertainty.c44 * 1e-9,
                    r.uncertainty.zero_terms * 1e-9,
                    r.residual_rel
                );
                for f in &r.flags {
                    println!("  warning: {f}");
                }
                println!("  wall time {wall:.2} s (generation {gen_s:.2} s)");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Mrv { model, sizes, repro_size, repro_seeds, seed, paths, run, tol, json } => {
            let RunArgs { k0, steps, spheres, whole } = run;
            let m = model.model(*k0)?;
            let p = match matpipe::names::resolve("--paths", paths, &["six", "combined"])? {
                "six" => six_paths(),
                _ => vec![Path::Combined],
            };
            if sizes.is_empty() {
                anyhow::bail!("--sizes: give at least one element count");
            }
            mrv::check_sizes(sizes)?;
            if !(*tol > 0.0 && *tol < 1.0) {
                anyhow::bail!("--tol {tol}: expected a relative tolerance in (0, 1)");
            }
            let mut sorted = sizes.clone();
            sorted.sort_unstable();
            let rs = repro_size.unwrap_or(sorted[(sorted.len() - 1) / 2]);
            mrv::check_sizes(&[rs])?;
            let cfg = run.config(*seed, model.term());
            let mut rows = Vec::new();
            for job in mrv::jobs(sizes, *seed, rs, *repro_seeds) {
                let r = mrv::run_job(job, None, &m, &p, &cfg)?;
                eprintln!("mrv-row {}", serde_json::to_string(&row_json(&r))?);
                rows.push(r);
            }
            let norm = mrv::normalised(&rows);
            let n_star = mrv::mrv_size(&rows, *tol);
            let rep = mrv::reproducibility(&rows, rs);
            if *json {
                super::print_json(&json!({
                    "family": m.family.name(), "a_n": m.a_n, "a_s": m.a_s, "a_k": m.a_k, "w110": m.w110, "k0_Pa_per_m": k0,
                    "deviatoric": model.deviatoric, "volumetric": model.volumetric,
                    "paths": paths, "steps": steps, "spheres": if *whole { json!(null) } else { json!(spheres) },
                    "rows": rows.iter().map(row_json).collect::<Vec<_>>(),
                    "normalised": norm.iter().map(|(n, x)| json!({"elements": n, "C11": x[0], "C12": x[1], "C44": x[2]})).collect::<Vec<_>>(),
                    "tol": tol, "mrv_elements": n_star,
                    "reproducibility": rep.as_ref().map(repro_json),
                }))?;
            } else {
                println!("MRV study ({}, a_n = {}, a_s = {}, a_k = {}; {} path(s)):", m.family.name(), m.a_n, m.a_s, m.a_k, paths);
                println!("  {:>8} {:>6} {:>8} {:>6} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8}", "elements", "seed", "bonds", "coord", "C11/GPa", "C12/GPa", "C44/GPa", "C12/C11", "C44/C11", "gen/s", "load/s");
                for r in &rows {
                    println!(
                        "  {:>8} {:>6} {:>8} {:>6.3} {:>9.3} {:>9.3} {:>9.3} {:>8.4} {:>8.4} {:>8.2} {:>8.2}",
                        r.elements, r.job.seed, r.bonds, r.coordination, r.cubic.c11 * 1e-9, r.cubic.c12 * 1e-9, r.cubic.c44 * 1e-9,
                        r.ratios()[0], r.ratios()[1], r.generation_s, r.loading_s
                    );
                }
                match n_star {
                    Some(n) => println!("  MRV (all larger sizes within {:.1} % of the largest): {n} elements", tol * 100.0),
                    None => println!("  no MRV within {:.1} % among these sizes", tol * 100.0),
                }
                if let Some(r) = &rep {
                    println!(
                        "  reproducibility at {} elements over {} seeds: C12/C11 {:.4} ± {:.4} (spread {:.4}), C44/C11 {:.4} ± {:.4} (spread {:.4}); block standard error of one run {:.4}, {:.4}",
                        r.elements, r.seeds.len(), r.ratio_mean[0], r.ratio_sd[0], r.ratio_spread[0], r.ratio_mean[1], r.ratio_sd[1], r.ratio_spread[1], r.mean_ratio_se[0], r.mean_ratio_se[1]
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn row_json(r: &mrv::Row) -> serde_json::Value {
    json!({
        "elements_requested": r.job.elements, "seed": r.job.seed, "sweep": r.job.sweep,
        "elements": r.elements, "bonds": r.bonds, "coordination": r.coordination,
        "C11_GPa": r.cubic.c11 * 1e-9, "C12_GPa": r.cubic.c12 * 1e-9, "C44_GPa": r.cubic.c44 * 1e-9,
        "se_GPa": {"C11": r.se.c11 * 1e-9, "C12": r.se.c12 * 1e-9, "C44": r.se.c44 * 1e-9},
        "c12_c11": r.ratios()[0], "c44_c11": r.ratios()[1], "se_ratios": r.ratio_se,
        "steps_per_path": r.steps_per_path, "generation_s": r.generation_s, "loading_s": r.loading_s, "flags": r.flags,
    })
}

fn repro_json(r: &mrv::Reproducibility) -> serde_json::Value {
    let g = |c: &matpipe::dem::anisotropy::Cubic| json!({"C11": c.c11 * 1e-9, "C12": c.c12 * 1e-9, "C44": c.c44 * 1e-9});
    json!({
        "elements": r.elements, "seeds": r.seeds, "ratios": r.ratios,
        "mean_GPa": g(&r.mean), "sd_GPa": g(&r.sd), "spread_GPa": g(&r.spread), "mean_se_GPa": g(&r.mean_se),
        "ratio_mean": r.ratio_mean, "ratio_sd": r.ratio_sd, "ratio_spread": r.ratio_spread, "mean_ratio_se": r.mean_ratio_se,
    })
}
