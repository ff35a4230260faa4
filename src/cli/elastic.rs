//! `matpipe elastic ...`: direct commands of the elastic stage.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Subcommand, ValueEnum};
use serde_json::json;

use matpipe::elastic::cubic::Cubic;
use matpipe::elastic::energy_strain::{fit_cubic_located, BulkModel, FitOptions};
use matpipe::elastic::io::{read_energies, read_series};
use matpipe::elastic::stage::derived_json;
use matpipe::elastic::wachtman::fit_wachtman;
use matpipe::Error;

/// Which bulk modulus enters C11 and C12.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum Bulk {
    /// The seed's V0·d²E/dV² of a polynomial E(V) (Eq. 12).
    Polynomial,
    /// Third-order Birch–Murnaghan B0.
    BirchMurnaghan,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Fit B, C′, C44 (and C11, C12) to energy–strain data (seed Eq. 9–18).
    ///
    /// FILE is a CSV (columns mode, axis, strain, volume_<unit>, energy_<unit>; see
    /// data/elastic/SOURCE.md) or a folder of VASP runs with a runs.csv index.
    /// Output in GPa; `stderr` holds the 1σ fit errors under the same keys.
    Fit {
        /// Energy–strain CSV or folder of VASP runs.
        #[arg(long)]
        energies: PathBuf,
        /// Polynomial order of E(δ) and E(V).
        #[arg(long, default_value_t = 4)]
        order: usize,
        /// Largest |strain| used (default: all points).
        #[arg(long)]
        max_strain: Option<f64>,
        /// Bulk modulus entering C11 and C12.
        #[arg(long, value_enum, ignore_case = true, default_value_t = Bulk::Polynomial)]
        bulk: Bulk,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Fit Wachtman's C(T) = C0 − B·T·exp(−T_M/T) (seed Eq. 20) to each constant.
    ///
    /// FILE.csv has a column T_K and one column per constant, e.g. C11_GPa.
    /// Output: C0_GPa, B_GPa_per_K, TM_K, rms_GPa and, with --at, at_GPa and the
    /// 95 % interval at_ci_GPa.
    Wachtman {
        /// Temperature series CSV.
        #[arg(long)]
        input: PathBuf,
        /// Evaluate at this temperature, K.
        #[arg(long)]
        at: Option<f64>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Derived properties of a cubic stiffness: B, C′, Zener ratio, ⟨100⟩ Poisson
    /// ratio, Voigt/Reuss/Hill E, G, ν, directional E extremes, Born stability and
    /// Mandel eigenvalues.
    Derive {
        /// C11, GPa.
        #[arg(long)]
        c11: f64,
        /// C12, GPa.
        #[arg(long)]
        c12: f64,
        /// C44, GPa.
        #[arg(long)]
        c44: f64,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Fit { energies, order, max_strain, bulk, json } => {
            let data = read_energies(energies)?;
            let opts = FitOptions {
                poly_order: *order,
                max_strain: *max_strain,
                bulk: match bulk {
                    Bulk::Polynomial => BulkModel::Polynomial,
                    Bulk::BirchMurnaghan => BulkModel::BirchMurnaghan,
                },
                convergence: true,
            };
            let f = fit_cubic_located(&data.points, &opts, Some(&data.origin))?;
            let g = 1e-9;
            let out = json!({
                "B_GPa": f.b.value * g, "B_bm3_GPa": f.b_bm3.value * g, "Bprime_bm3": f.eos_bm3.b_prime,
                "Cprime_GPa": f.cprime.value * g, "C44_GPa": f.c44.value * g,
                "C11_GPa": f.c11.value * g, "C12_GPa": f.c12.value * g,
                "stderr": {
                    "B_GPa": f.b.stderr * g, "B_bm3_GPa": f.b_bm3.stderr * g, "Cprime_GPa": f.cprime.stderr * g,
                    "C44_GPa": f.c44.stderr * g, "C11_GPa": f.c11.stderr * g, "C12_GPa": f.c12.stderr * g,
                },
                "V0_A3": f.eos_poly.v0 * 1e30,
                "axis_spread_GPa": {"Cprime": f.cprime_axis_spread * g, "C44": f.c44_axis_spread * g},
                "convergence": f.convergence_summary,
                "points": data.points.len(),
                "poly_order": order,
            });
            if *json {
                super::print_json(&out)?;
            } else {
                println!("{}: {} points, polynomial order {order}", energies.display(), data.points.len());
                for (k, e, s) in [
                    ("B (Eq. 12)", f.b.value, f.b.stderr),
                    ("B (Birch–Murnaghan)", f.b_bm3.value, f.b_bm3.stderr),
                    ("C′ (Eq. 15)", f.cprime.value, f.cprime.stderr),
                    ("C44 (Eq. 18)", f.c44.value, f.c44.stderr),
                    ("C11", f.c11.value, f.c11.stderr),
                    ("C12", f.c12.value, f.c12.stderr),
                ] {
                    println!("  {k:22} {:9.2} ± {:.2} GPa", e * g, s * g);
                }
                for c in &f.convergence_summary {
                    println!(
                        "  convergence {:7} {:6.2} % {}",
                        c.quantity,
                        100.0 * c.variation_rel,
                        if c.converged { "converged" } else { "NOT converged" }
                    );
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Wachtman { input, at, json } => {
            if let Some(t) = at {
                if !(t.is_finite() && *t >= 0.0) {
                    anyhow::bail!("--at {t}: expected a temperature in K, ≥ 0");
                }
            }
            let s = read_series(input)?;
            let mut out = serde_json::Map::new();
            let mut text = Vec::new();
            for (name, v) in &s.columns {
                let w = fit_wachtman(&s.t_k, v).map_err(|e| {
                    Error::input(input, s.lines.first().copied(), Some(&format!("{name}_GPa")), e.to_string())
                })?;
                let se = w.stderr();
                let mut o = json!({
                    "C0_GPa": w.c0 * 1e-9, "C0_se_GPa": se[0] * 1e-9,
                    "B_GPa_per_K": w.b * 1e-9, "B_se_GPa_per_K": se[1] * 1e-9,
                    "TM_K": w.tm, "TM_se_K": se[2], "TM_interval_K": [w.tm_interval.0, w.tm_interval.1],
                    "TM_determined": w.tm_determined, "B_determined": w.b_determined,
                    "rms_GPa": w.rms * 1e-9, "n": w.n, "T_range_K": [w.t_range.0, w.t_range.1],
                    "residual_autocorrelation": w.residual_autocorrelation,
                });
                let mut line = format!(
                    "  {name:5} C0 = {:.2} ± {:.2} GPa, B = {:.4} ± {:.4} MPa/K, T_M = {} K, rms {:.3} GPa",
                    w.c0 * 1e-9,
                    se[0] * 1e-9,
                    w.b * 1e-6,
                    se[1] * 1e-6,
                    if w.tm_determined {
                        format!("{:.0} ± {:.0}", w.tm, se[2])
                    } else {
                        format!("{:.0} (not determined: 95 % range {:.0}–{:.0})", w.tm, w.tm_interval.0, w.tm_interval.1)
                    },
                    w.rms * 1e-9
                );
                if let Some(t) = at {
                    let (lo, hi) = w.ci(*t);
                    let x = w.extrapolation(*t);
                    let m = o.as_object_mut().expect("object");
                    m.insert("at_K".into(), json!(t));
                    m.insert("at_GPa".into(), json!(w.eval(*t) * 1e-9));
                    m.insert("at_ci_GPa".into(), json!([lo * 1e-9, hi * 1e-9]));
                    m.insert("extrapolated".into(), json!(x.outside));
                    m.insert("extrapolation_beyond_K".into(), json!(x.beyond_k));
                    m.insert("far_extrapolation".into(), json!(x.far));
                    line.push_str(&format!(
                        "\n        at {t} K: {:.2} GPa, 95 % [{:.2}, {:.2}]{}",
                        w.eval(*t) * 1e-9,
                        lo * 1e-9,
                        hi * 1e-9,
                        if x.far {
                            format!("  FAR EXTRAPOLATION ({:.0} K beyond the data)", x.beyond_k)
                        } else if x.outside {
                            format!("  extrapolated ({:.0} K beyond the data)", x.beyond_k)
                        } else {
                            String::new()
                        }
                    ));
                }
                out.insert(name.clone(), o);
                text.push(line);
            }
            if *json {
                super::print_json(&serde_json::Value::Object(out))?;
            } else {
                println!("{}: Wachtman fits (Eq. 20)", input.display());
                for l in text {
                    println!("{l}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Derive { c11, c12, c44, json } => {
            let c = Cubic::from_gpa(*c11, *c12, *c44)?;
            let d = derived_json(&c)?;
            if *json {
                super::print_json(&d)?;
            } else {
                println!("{}", serde_json::to_string_pretty(&d)?);
            }
            Ok(if c.born_stable() { ExitCode::SUCCESS } else { ExitCode::from(2) })
        }
    }
}
