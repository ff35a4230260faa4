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
    /// Plastic calibration of the isotropic dog-bone (seed §2.2.7.2.10) to tensile
    /// targets (default: the means of the seed's Table 14 experiments): the secant
    /// iteration on a small specimen, then one validation-size run that carries the
    /// model over. JSON: the calibration (runs, knobs, params, offset, predicted).
    /// Exit code 2 when the small runs do not reach every tolerance.
    Plastic {
        /// Target Young's modulus, GPa.
        #[arg(long = "E", default_value_t = 197.93)]
        e: f64,
        /// Target 0.2 % offset yield, MPa.
        #[arg(long = "yield", default_value_t = 221.57)]
        yield_mpa: f64,
        /// Target UTS, MPa.
        #[arg(long, default_value_t = 557.43)]
        uts: f64,
        /// Target strain to failure (fraction).
        #[arg(long, default_value_t = 0.24427)]
        failure_strain: f64,
        /// Elements of the small specimen.
        #[arg(long, default_value_t = 600)]
        elements: usize,
        /// Inertial number of the small specimen.
        #[arg(long, default_value_t = 2e-3)]
        inertial: f64,
        /// Small-specimen runs at most.
        #[arg(long, default_value_t = 8)]
        max_runs: usize,
        /// Relative tolerance on E, yield and UTS.
        #[arg(long, default_value_t = 0.05)]
        tol: f64,
        /// Relative tolerance on the strain to failure.
        #[arg(long, default_value_t = 0.10)]
        tol_failure: f64,
        /// Elements of the validation specimen (0: no validation-size run).
        #[arg(long, default_value_t = 2000)]
        carry_elements: usize,
        /// Inertial number of the validation specimen.
        #[arg(long, default_value_t = 2e-4)]
        carry_inertial: f64,
        /// Override a parameter of the base model (`[dem.tensile]` keys, TOML values).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Plastic { e, yield_mpa, uts, failure_strain, elements, inertial, max_runs, tol, tol_failure, carry_elements, carry_inertial, set, json } => {
            use matpipe::calibrate::plastic::{calibrate, PlasticParams, Properties, Specimen, Targets};
            use matpipe::dem::tensile::TensileParams;
            let mut t = toml::Table::new();
            for kv in set {
                let (k, v) = kv.split_once('=').ok_or_else(|| anyhow::anyhow!("--set {kv}: expected KEY=VALUE"))?;
                let val: toml::Value = format!("x = {v}").parse::<toml::Table>().map_err(|e| anyhow::anyhow!("--set {kv}: {e}"))?.remove("x").expect("parsed");
                t.insert(k.trim().to_owned(), val);
            }
            let mut base = TensileParams::from_table(&t)?;
            base.elements = (*carry_elements).max(200);
            base.inertial_number = *carry_inertial;
            let targets = Targets {
                properties: Properties { E_Pa: e * 1e9, yield_Pa: yield_mpa * 1e6, uts_Pa: uts * 1e6, failure_strain: *failure_strain },
                proportional_limit_Pa: None,
                spread: None,
                numerical: None,
                source: "command line".into(),
            };
            let p = PlasticParams { elements: *elements, inertial_number: *inertial, max_runs: *max_runs, tol: *tol, tol_failure: *tol_failure, carry: *carry_elements > 0, ..PlasticParams::default() };
            let quiet = *json;
            let cal = calibrate(&base, &targets, &p, &Specimen::Isotropic, |k, m| {
                if !quiet {
                    eprintln!("  {m} (run {k})");
                }
            })?;
            if *json {
                super::print_json(&serde_json::to_value(&cal)?)?;
            } else {
                for r in &cal.runs {
                    let m = r.measured.report();
                    println!(
                        "run {:2} {:10} {:5} el: s {:.3} τ {:.3} p {:.3} g {:.3} → E {:.1} GPa, σ_y {:.1}, UTS {:.1} MPa, ε_f {:.1} %{}; error/tol {:.2} [{:.1} s]",
                        r.run, r.specimen, r.elements, r.knobs.scale, r.knobs.strength, r.knobs.pair, r.knobs.gap, m[0], m[1], m[2], m[3], if r.failed { "" } else { " (no failure)" }, r.merit, r.wall_s
                    );
                }
                let k = &cal.knobs;
                println!("knobs for the validation specimen: s {:.4}, τ {:.4}, p {:.4}, g {:.4}; E_b {:.4e} Pa, βₛ {:.4e}, g_max {:.4} d̄, ε {:.4e} J", k.scale, k.strength, k.pair, k.gap,
                    cal.params.bond_modulus_Pa, cal.params.beta_s, cal.params.g_max_rel, cal.params.pair.map(|q| q.epsilon_J).unwrap_or(0.0));
                if let Some(pr) = &cal.predicted {
                    let m = pr.report();
                    println!("predicted at the validation size: E {:.1} GPa, σ_y {:.1}, UTS {:.1} MPa, ε_f {:.1} %", m[0], m[1], m[2], m[3]);
                }
            }
            return Ok(if cal.converged { ExitCode::SUCCESS } else { ExitCode::from(2) });
        }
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
            let crit = matpipe::names::pick(
                "--criterion",
                criterion,
                &[("least-heterogeneity", Criterion::LeastHeterogeneity), ("equal-anisotropy", Criterion::EqualAnisotropy)],
            )?;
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
