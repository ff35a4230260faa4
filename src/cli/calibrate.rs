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
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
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
