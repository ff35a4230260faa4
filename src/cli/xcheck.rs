//! `matpipe xcheck ...`: direct commands of the xcheck stage.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Subcommand;

use matpipe::xcheck::cells::Cell;
use matpipe::xcheck::elastic_md::{replica, zero_k, Job, MdOptions, ZeroKOptions};
use matpipe::xcheck::fits::mean_se;
use matpipe::xcheck::lammps::{Lammps, MISSING};
use matpipe::xcheck::potentials;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Elastic constants of FCC Ni from a LAMMPS potential: 0 K (energy–strain route,
    /// with the stress route beside it) or, with --temperature, NPT + NVE deformation.
    /// Output: C11_GPa, C12_GPa, C44_GPa, stderr (GPa), wall_s; at finite T also
    /// a_npt_angstrom (lattice parameter of the NPT-averaged box).
    LammpsElastic {
        /// Potential: ni99 (Mishin 1999), ni_u3 (Foiles 1986), ni_smf7 (Foiles 1985), meam2nn.
        #[arg(long)]
        potential: String,
        /// Temperature, K (omit for 0 K).
        #[arg(long)]
        temperature: Option<f64>,
        /// Number of atoms (rounded to an FCC cube of 4n³ atoms; default 108).
        #[arg(long, default_value_t = 108)]
        atoms: usize,
        /// Replicas at finite temperature.
        #[arg(long, default_value_t = 3)]
        replicas: usize,
        /// Folder for LAMMPS decks and logs (default: a temporary folder, removed).
        #[arg(long)]
        workdir: Option<PathBuf>,
        /// Project root holding .venv and data/ (default: current folder).
        #[arg(long)]
        root_dir: Option<PathBuf>,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::LammpsElastic { potential, temperature, atoms, replicas, workdir, root_dir, json } => {
            let root = match root_dir {
                Some(r) => r.clone(),
                None => std::env::current_dir()?,
            };
            let pot = potentials::by_name(potential)?;
            let lmp = Lammps::find(&root).ok_or_else(|| anyhow::anyhow!(MISSING))?;
            let n = ((*atoms as f64 / 4.0).cbrt().round() as usize).max(1);
            let tmp;
            let dir = match workdir {
                Some(d) => d.clone(),
                None => {
                    tmp = std::env::temp_dir().join(format!("matpipe-xcheck-{}", std::process::id()));
                    tmp
                }
            };
            let files = pot.resolve(&root, lmp.potentials_dir.as_deref())?;
            let job = Job { lmp: &lmp, pot, files, dir: dir.clone(), timeout: Duration::from_secs(3600) };
            let t0 = Instant::now();
            let cell = Cell::fcc(n, pot.a0_ni)?;
            let mut a_npt: Option<(f64, f64)> = None;
            let (c, route) = match temperature {
                None => {
                    let z = zero_k(&job, &cell, "ni", &ZeroKOptions::default()).context("0 K energy and stress routes")?;
                    (z.energy, "0 K energy–strain route")
                }
                Some(t) => {
                    let (rel, _) = job.relax(&cell, "relax")?;
                    let o = MdOptions::default();
                    let mut v = [vec![], vec![], vec![]];
                    let mut a = vec![];
                    for r in 0..(*replicas).max(1) {
                        let rep = replica(&job, &rel, *t, r, 1000 + r as u64, &o, &format!("md{r}"))?;
                        a.push(rep.a_npt_angstrom);
                        for (k, x) in rep.c.values().iter().enumerate() {
                            v[k].push(*x);
                        }
                    }
                    a_npt = Some(mean_se(&a));
                    let m = |k: usize| mean_se(&v[k]);
                    (
                        matpipe::xcheck::elastic_md::Cij { c11: m(0).0, c12: m(1).0, c44: m(2).0, se11: m(0).1, se12: m(1).1, se44: m(2).1 },
                        "NPT + NVE deformation",
                    )
                }
            };
            let wall = t0.elapsed().as_secs_f64();
            if workdir.is_none() {
                let _ = std::fs::remove_dir_all(&dir);
            }
            if *json {
                super::print_json(&serde_json::json!({
                    "potential": pot.name, "source": pot.source, "atoms": cell.len(), "temperature_K": temperature.unwrap_or(0.0),
                    "route": route, "C11_GPa": c.c11 / 1e9, "C12_GPa": c.c12 / 1e9, "C44_GPa": c.c44 / 1e9,
                    "stderr": {"C11_GPa": c.se11 / 1e9, "C12_GPa": c.se12 / 1e9, "C44_GPa": c.se44 / 1e9},
                    "a_npt_angstrom": a_npt.map(|x| x.0), "a_npt_se_angstrom": a_npt.map(|x| x.1),
                    "wall_s": wall,
                }))?;
            } else {
                println!("{} ({}), {} atoms, {}:", pot.name, pot.source, cell.len(), route);
                println!("  C11 = {:.1} ± {:.1} GPa", c.c11 / 1e9, c.se11 / 1e9);
                println!("  C12 = {:.1} ± {:.1} GPa", c.c12 / 1e9, c.se12 / 1e9);
                println!("  C44 = {:.1} ± {:.1} GPa", c.c44 / 1e9, c.se44 / 1e9);
                if let Some((a, se)) = a_npt {
                    println!("  NPT lattice parameter a = {a:.4} ± {se:.4} Å");
                }
                println!("  wall time {wall:.1} s");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
