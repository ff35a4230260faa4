//! `matpipe dem analytic|stiffness`: cubic bond-stiffness model commands.

use std::process::ExitCode;

use clap::{Args, Subcommand};
use serde_json::json;

use matpipe::dem::anisotropy::analytic::{analytic, appendix_d, SphereQuadrature, ACCURATE_N};
use matpipe::dem::anisotropy::dem_run::{generate, measure, six_paths, BondModel, RunConfig};
use matpipe::dem::anisotropy::tensor::Path;
use matpipe::dem::anisotropy::voigt::to_nested;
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
}

impl ModelArgs {
    fn model(&self, k0: f64) -> anyhow::Result<StiffnessModel> {
        let m = StiffnessModel::new(Family::parse(&self.family)?, self.a_n, self.a_s, self.a_k, k0)?;
        Ok(if self.w110 > 0.0 { m.with_110(self.w110)? } else { m })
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
        /// Normal stiffness magnitude k0 per unit bond area, Pa/m.
        #[arg(long, default_value_t = 1e14)]
        k0: f64,
        /// Steps per path for a uniform stiffness (scaled up with the stiffness contrast).
        #[arg(long, default_value_t = 1500)]
        steps: u64,
        /// Number of measurement spheres.
        #[arg(long, default_value_t = 200)]
        spheres: usize,
        /// Measure stress and strain on the whole assembly (Love–Weber over all bonds,
        /// grip strain) instead of the measurement spheres.
        #[arg(long)]
        whole: bool,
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
            let r = analytic(&m, &q)?;
            let (zd, d1244) = appendix_d(&m, &q);
            if *json {
                super::print_json(&json!({
                    "family": m.family.name(), "a_n": m.a_n, "a_s": m.a_s, "a_k": m.a_k, "w110": m.w110,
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
        Command::Stiffness { model, elements, seed, paths, k0, steps, spheres, whole, json } => {
            let m = model.model(*k0)?;
            let p = match paths.as_str() {
                "six" => six_paths(),
                "combined" => vec![Path::Combined],
                other => anyhow::bail!("--paths `{other}`: expected `six` or `combined`"),
            };
            let t0 = std::time::Instant::now();
            let mut asm = generate(*elements, *seed)?;
            let gen_s = t0.elapsed().as_secs_f64();
            let cfg = RunConfig { steps: *steps, spheres: *spheres, seed: *seed, use_spheres: !*whole, ..RunConfig::default() };
            let r = measure(&mut asm, &BondModel::Spheroid(m.clone()), &p, &cfg)?;
            let wall = t0.elapsed().as_secs_f64();
            let c11 = r.cubic.c11;
            let aff = matpipe::dem::anisotropy::Cubic::symmetrise(&r.affine);
            if *json {
                super::print_json(&json!({
                    "family": m.family.name(), "a_n": m.a_n, "a_s": m.a_s, "a_k": m.a_k, "w110": m.w110, "k0_Pa_per_m": k0,
                    "C_GPa": to_nested(&r.c, 1e-9),
                    "C11_GPa": c11 * 1e-9, "C12_GPa": r.cubic.c12 * 1e-9, "C44_GPa": r.cubic.c44 * 1e-9,
                    "c12_c11": r.cubic.c12 / c11, "c44_c11": r.cubic.c44 / c11, "zener": r.cubic.zener(),
                    "uncertainty_GPa": {
                        "C11": r.uncertainty.c11 * 1e-9, "C12": r.uncertainty.c12 * 1e-9, "C44": r.uncertainty.c44 * 1e-9,
                        "zero_terms_mean": if r.uncertainty.zero_terms.is_finite() { json!(r.uncertainty.zero_terms * 1e-9) } else { json!(null) },
                    },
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
                    "  C12/C11 = {:.4}   C44/C11 = {:.4}   Z = {:.4}   (affine bond list: {:.4}, {:.4})",
                    r.cubic.c12 / c11,
                    r.cubic.c44 / c11,
                    r.cubic.zener(),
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
    }
}
