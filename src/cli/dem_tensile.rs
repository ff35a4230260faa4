//! `matpipe dem tensile`: the dog-bone tensile test to failure (seed §2.2.6–2.2.7).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use matpipe::dem::tensile::{self, analysis, TensileParams};

#[derive(Args, Debug)]
pub struct TensileArgs {
    /// Parameter set: `table13` (the seed's Nimonic 75 model, Tables 13–14) or `table11`
    /// (non-hardening plasticity, Table 11).
    #[arg(long, default_value = "table13")]
    pub preset: String,
    /// Elements in the specimen (the shape scales with the cube root; preset: 15,512).
    #[arg(long)]
    pub elements: Option<usize>,
    /// Random seed of the packing.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Grip speed in the seed's units, d̄/s (0.083, 0.42, 0.83, §2.2.7.2.5), mapped to the
    /// inertial number I = 10⁻⁴·R/0.083: the seed's rates are quasi-static at its
    /// element size, and at fixed I the step count does not depend on the size.
    #[arg(long)]
    pub rate: Option<f64>,
    /// Target inertial number of the loading (overrides --rate; preset: 1e-4).
    #[arg(long)]
    pub inertial: Option<f64>,
    /// Override any parameter of `[dem.tensile]`, as TOML: `--set beta_s=2e-3`,
    /// `--set 'hardening={kind="local",c2=0.05}'`, `--set pair=none` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write the curve (CSV and Parquet), the summary JSON, `.vtu` snapshots and a LAMMPS
    /// dump of the final state into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object (E_GPa, nu, nu_xx, nu_yy, yield_0p2_MPa, uts_MPa,
    /// failure_strain, breaks_tension, breaks_shear, reformed, bonds_final, alpha, steps,
    /// wall_s, ...).
    #[arg(long)]
    pub json: bool,
}

/// The parameters the arguments ask for.
pub fn params(a: &TensileArgs) -> anyhow::Result<TensileParams> {
    let mut p = TensileParams::preset(&a.preset)?;
    if !a.set.is_empty() {
        let mut t = toml::Table::new();
        for kv in &a.set {
            let (k, val) = kv.split_once('=').with_context(|| format!("--set {kv}: expected KEY=VALUE"))?;
            let val = if k.trim() == "pair" && val.trim() == "none" { "\"none\"" } else { val };
            let parsed: toml::Table =
                toml::from_str(&format!("v = {val}")).with_context(|| format!("--set {kv}: '{val}' is not a TOML value"))?;
            t.insert(k.trim().to_owned(), parsed["v"].clone());
        }
        p = p.overlay(&t)?;
    }
    if let Some(n) = a.elements {
        p.elements = n;
    }
    if let Some(s) = a.seed {
        p.seed = s;
    }
    if let Some(r) = a.rate {
        anyhow::ensure!(r > 0.0 && r.is_finite(), "--rate {r}: must be positive (d̄/s)");
        p.inertial_number = 1e-4 * r / 0.083;
    }
    if let Some(i) = a.inertial {
        p.inertial_number = i;
    }
    p.validate()?;
    Ok(p)
}

pub fn run(a: &TensileArgs) -> anyhow::Result<ExitCode> {
    let p = params(a)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(a.threads).build()?;
    let bar = (!a.json).then(|| {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(indicatif::ProgressStyle::with_template("{msg:24} [{bar:40}] {percent:>3}% {elapsed}").expect("a valid template"));
        b
    });
    let run = pool.install(|| {
        tensile::run(&p, a.out.as_deref(), |f, m| {
            if let Some(b) = &bar {
                b.set_message(m.to_owned());
                b.set_position((f * 1000.0) as u64);
            }
        })
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let s = analysis::analyse(&run)?;
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)?;
        matpipe::io::write_table(&dir.join("curve"), &tensile::curve_table(&run))?;
        matpipe::io::atomic_write(&dir.join("summary.json"), serde_json::to_string_pretty(&s)?.as_bytes())?;
        matpipe::io::atomic_write(&dir.join("run.json"), serde_json::to_string(&run)?.as_bytes())?;
    }
    if a.json {
        let mut v = serde_json::to_value(&s)?;
        if let Some(o) = v.as_object_mut() {
            o.remove("volume");
        }
        super::print_json(&v)?;
    } else {
        let f = |v: Option<f64>, k: f64| v.map_or("—".to_owned(), |x| format!("{:.3}", x * k));
        println!(
            "{} ({} elements, {} bonds → {}): E {:.1} GPa, ν {} (xx {}, yy {}), 0.2 % yield {} MPa, UTS {:.1} MPa, failure strain {} %",
            s.preset,
            s.elements,
            s.bonds_initial,
            s.bonds_final,
            s.E_GPa,
            f(s.nu, 1.0),
            f(s.nu_xx, 1.0),
            f(s.nu_yy, 1.0),
            f(s.yield_0p2_MPa, 1.0),
            s.uts_MPa,
            f(s.failure_strain, 100.0)
        );
        if !s.E_reliable {
            println!("warning: no elastic section reaches R² = 0.99 (best {:.4}): E is not reliable", s.E_r2);
        }
        println!(
            "breaks: tension {}, shear {}; re-formed {}, removed {}, formed {}; α {}; {} steps (Δt {:.3e} s, I ≤ {:.1e}), {:.1} s ({})",
            s.breaks_tension,
            s.breaks_shear,
            s.reformed,
            s.removed,
            s.formed,
            f(s.alpha, 1.0),
            s.steps,
            s.dt_s,
            s.inertial_number_max,
            s.wall_s,
            s.stop
        );
    }
    Ok(ExitCode::SUCCESS)
}
