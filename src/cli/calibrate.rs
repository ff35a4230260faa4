//! `matpipe calibrate ...`: direct commands of the calibrate stage.

use std::process::ExitCode;

use clap::Subcommand;
use serde_json::json;

use matpipe::calibrate::cubic::analytic::{OctantQuadrature, OCTANT_N};
use matpipe::calibrate::cubic::calibration::{analytic_solution, Criterion, Space};
use matpipe::dem::anisotropy::{AlphaBox, Cubic, Family};

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Mean-field calibration (seed Appendix A): the model parameters of each family
    /// (Z > 1, Z < 1, with and without the ⟨110⟩ extension) nearest to target constants.
    Analytic {
        /// Target C11, GPa.
        #[arg(long)]
        c11: f64,
        /// Target C12, GPa.
        #[arg(long)]
        c12: f64,
        /// Target C44, GPa.
        #[arg(long)]
        c44: f64,
        /// `least-heterogeneity` (a_n, a_s nearest one) or `equal-anisotropy` (a_n = a_s).
        #[arg(long, default_value = "least-heterogeneity")]
        criterion: String,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// DEM calibration of the imposed bond model (Eq. 22–25) with the volumetric many-body
    /// term to any cubic crystal (constants in GPa): the bond model needing the smallest
    /// deviatoric term, the mean-field inverse, DEM runs corrected by output space mapping, k0 scaled to
    /// C11, and a six-path confirmation. JSON keys: `C11_GPa`, `C12_GPa`, `C44_GPa`
    /// (DEM-measured, with `se_GPa`), `distance`, `C11_error`, `params`, `runs`,
    /// `reached`, `wall_s`. Exit code 2 when the tolerance is not reached.
    Crystal {
        /// Target C11, GPa.
        #[arg(long = "C11", alias = "c11")]
        c11: f64,
        /// Target C12, GPa.
        #[arg(long = "C12", alias = "c12")]
        c12: f64,
        /// Target C44, GPa.
        #[arg(long = "C44", alias = "c44")]
        c44: f64,
        /// Elements of the calibration assembly.
        #[arg(long, default_value_t = 2000)]
        elements: usize,
        /// Random seed of the assembly.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Stop within this distance in (C12/C11, C44/C11).
        #[arg(long, default_value_t = 0.01)]
        tol: f64,
        /// DEM runs at most before the confirmation.
        #[arg(long, default_value_t = 5)]
        max_runs: usize,
        /// Steps per strain path.
        #[arg(long, default_value_t = 1500)]
        steps: u64,
        /// Also test rotational invariance (seed Eq. 51–54): two more six-path runs with
        /// the crystal unrotated and rotated; JSON key `invariance`.
        #[arg(long)]
        invariance: bool,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Crystal { c11, c12, c44, elements, seed, tol, max_runs, steps, invariance, json } => {
            use matpipe::calibrate::cubic::dem_run::{generate, RunConfig};
            use matpipe::calibrate::cubic::term::{calibrate, TermOptions};
            let t = Cubic { c11: c11 * 1e9, c12: c12 * 1e9, c44: c44 * 1e9 };
            t.check_stable("target (--C11, --C12, --C44)")?;
            let t0 = std::time::Instant::now();
            let mut asm = generate(*elements, *seed)?;
            let cfg = RunConfig { steps: *steps, seed: *seed, use_spheres: false, ..RunConfig::default() };
            let opts = TermOptions { tol: *tol, max_runs: *max_runs, ..TermOptions::default() };
            let quiet = *json;
            let r = calibrate(&mut asm, &cfg, &t, &opts, &mut |s| {
                if !quiet {
                    eprintln!(
                        "  run {}: a = {:+.4}, b = {:+.4}, k0 = {:.4e} → C12/C11 = {:.4} ± {:.4}, C44/C11 = {:.4} ± {:.4}, C11 = {:.2} GPa; distance {:.4} (mean field ({:.4}, {:.4})) [{:.1} s]",
                        s.run, s.term[0], s.term[1], s.k0_pa_per_m, s.measured[0], s.measured_se[0], s.measured[1], s.measured_se[1],
                        s.cubic_pa[0] * 1e-9, s.distance, s.predicted[0], s.predicted[1], s.wall_s
                    );
                }
            })?;
            let inv = if *invariance { Some(matpipe::calibrate::cubic::term::invariance(&mut asm, &cfg, &r)?) } else { None };
            let wall = t0.elapsed().as_secs_f64();
            let p = &r.choice.cstar;
            if *json {
                super::print_json(&json!({
                    "C11_GPa": r.reached_pa[0] * 1e-9, "C12_GPa": r.reached_pa[1] * 1e-9, "C44_GPa": r.reached_pa[2] * 1e-9,
                    "se_GPa": {"C11": r.reached_se_pa[0] * 1e-9, "C12": r.reached_se_pa[1] * 1e-9, "C44": r.reached_se_pa[2] * 1e-9},
                    "target_GPa": {"C11": c11, "C12": c12, "C44": c44},
                    "distance": r.distance, "C11_error": r.c11_error, "reached": r.reached, "refused": r.refused,
                    "params": {"bond_model": "imposed", "C11_star_GPa": r.k0_pa_per_m * 1e-9, "C12_star_over_C11_star": p[1],
                               "C44_star_over_C11_star": p[2], "deviatoric": r.term[0], "volumetric": r.term[1]},
                    "bond_model_ratios": r.choice.bond_ratios, "bond_eigenvalue_margin": r.choice.eig_margin,
                    "runs": r.steps, "elements": asm.report.elements, "bonds": asm.report.bonds, "wall_s": wall,
                    "invariance": inv,
                }))?;
            } else {
                println!(
                    "imposed bonds C* = ({:.2} GPa, C12*/C11* = {:.4}, C44*/C11* = {:.4}), term a = {:.4}, b = {:.4} ({} elements)",
                    r.k0_pa_per_m * 1e-9, p[1], p[2], r.term[0], r.term[1], asm.report.elements
                );
                println!(
                    "  DEM C11 = {:.2} ± {:.2}, C12 = {:.2} ± {:.2}, C44 = {:.2} ± {:.2} GPa (target {c11}, {c12}, {c44}); distance {:.4}, C11 error {:+.2} %; {} runs, {wall:.1} s",
                    r.reached_pa[0] * 1e-9, r.reached_se_pa[0] * 1e-9, r.reached_pa[1] * 1e-9, r.reached_se_pa[1] * 1e-9,
                    r.reached_pa[2] * 1e-9, r.reached_se_pa[2] * 1e-9, r.distance, 100.0 * r.c11_error, r.steps.len()
                );
                if let Some(v) = &inv {
                    println!(
                        "  rotational invariance (Eq. 51–54): ΔC11, ΔC12, ΔC44 = {:.3}, {:.3}, {:.3} GPa against 3 se {:.3}, {:.3}, {:.3} GPa: {}",
                        v.delta_GPa[0], v.delta_GPa[1], v.delta_GPa[2], v.limit_3se_GPa[0], v.limit_3se_GPa[1], v.limit_3se_GPa[2],
                        if v.within_3se { "invariant within the statistical error" } else { "NOT within the statistical error" }
                    );
                }
            }
            Ok(if r.reached { ExitCode::SUCCESS } else { ExitCode::from(2) })
        }
        Command::Analytic { c11, c12, c44, criterion, json } => {
            let t = Cubic { c11: *c11, c12: *c12, c44: *c44 };
            t.check_stable("target")?;
            let crit = match criterion.as_str() {
                "least-heterogeneity" => Criterion::LeastHeterogeneity,
                "equal-anisotropy" => Criterion::EqualAnisotropy,
                o => anyhow::bail!("--criterion `{o}`: expected `least-heterogeneity` or `equal-anisotropy`"),
            };
            let tr = [t.c12 / t.c11, t.c44 / t.c11];
            let q = OctantQuadrature::new(OCTANT_N);
            let bx = AlphaBox::seed();
            let mut rows = Vec::new();
            for fam in [Family::ZGt1, Family::ZLt1] {
                for w in [0.0, 0.5] {
                    let s = Space { family: fam, w110: w, bx };
                    let (al, r, d) = analytic_solution(&s, crit, tr, &q);
                    let a = bx.from_alpha(al);
                    rows.push(json!({"space": s.name(), "a_n": a[0], "a_s": a[1], "a_k": a[2], "alpha": al,
                                      "c12_c11": r[0], "c44_c11": r[1], "distance": d}));
                }
            }
            if *json {
                super::print_json(&json!({"target": {"c12_c11": tr[0], "c44_c11": tr[1], "zener": t.zener()}, "families": rows}))?;
            } else {
                println!("target C12/C11 = {:.4}, C44/C11 = {:.4}, Z = {:.3}", tr[0], tr[1], t.zener());
                for r in rows {
                    println!(
                        "  {:12} a_n = {:7.4} a_s = {:7.4} a_k = {:7.4} → ({:.4}, {:.4}), distance {:.4}",
                        r["space"].as_str().unwrap_or(""),
                        r["a_n"].as_f64().unwrap_or(f64::NAN),
                        r["a_s"].as_f64().unwrap_or(f64::NAN),
                        r["a_k"].as_f64().unwrap_or(f64::NAN),
                        r["c12_c11"].as_f64().unwrap_or(f64::NAN),
                        r["c44_c11"].as_f64().unwrap_or(f64::NAN),
                        r["distance"].as_f64().unwrap_or(f64::NAN)
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
