//! `matpipe dem ...`: direct commands of the DEM engine.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};

use super::dem_anisotropy;
use matpipe::dem::assembly::{Assembly, AssemblyParams};
use matpipe::dem::bench;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Generate a bonded assembly (seed §2.2.4.2) and report its statistics.
    Generate(GenerateArgs),
    /// Time bonded steps under uniaxial strain (full parallel bonds).
    Bench(BenchArgs),
    /// Tensile test of a bonded dog-bone to failure (seed §2.2.6–2.2.7, Tables 11–17).
    Tensile(super::dem_tensile::TensileArgs),
    /// Polycrystal: the micro stage's grains in the assembly, the calibrated crystal in
    /// each; E and ν along x against the DEM crystal's Voigt/Reuss/Hill values. JSON keys:
    /// `E_GPa`, `nu`, `voigt_E_GPa`, `reuss_E_GPa`, `hill_E_GPa`, `grains`, `elements`,
    /// `gb_bond_fraction`, `wall_s` (and standard errors, the crystal, the timings).
    Polycrystal(super::dem_polycrystal::PolycrystalArgs),
    /// Cubic-anisotropy commands (analytic model, stiffness tensor).
    #[command(flatten)]
    Anisotropy(dem_anisotropy::Command),
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Number of elements placed.
    #[arg(long, default_value_t = 2000)]
    pub elements: usize,
    /// Target void fraction.
    #[arg(long, default_value_t = 0.40)]
    pub void_fraction: f64,
    /// Bonding gap cutoff g_max / R̄ (Eq. 8).
    #[arg(long, default_value_t = 0.17)]
    pub gap_max_rel: f64,
    /// Mean element radius, m.
    #[arg(long, default_value_t = 1e-3)]
    pub mean_radius_m: f64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Friction coefficient of the packing contacts (switched on halfway through growth;
    /// 0 reproduces the seed's coordination 7.7 at g_max = 0.17 R̄).
    #[arg(long, default_value_t = 0.0)]
    pub packing_friction: f64,
    /// Floater removal (§2.2.4.3): grow elements touching fewer neighbours than this
    /// (0 = off; Potyondy & Cundall use 3).
    #[arg(long, default_value_t = 0)]
    pub floater_min_contacts: u32,
    /// Locked-in force reduction (§2.2.4.3): shrink elements whose mean contact force
    /// exceeds this fraction of the assembly mean (0 = off).
    #[arg(long, default_value_t = 0.0)]
    pub locked_in_force_rel: f64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write the assembly as LAMMPS data (with bonds) and VTK files into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON (keys elements, bonds, coordination, void_fraction, wall_s, ...).
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Elements of the synthetic (jittered-FCC, coordination 7.7) assembly.
    #[arg(long, default_value_t = 30700)]
    pub elements: usize,
    /// Timed steps.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// Worker threads (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run a benchmark folder instead (spheres.txt.gz, bonds.txt.gz, bench_params.json),
    /// e.g. shared/data/dem/bench30k, with its own time step and load case.
    #[arg(long)]
    pub assembly: Option<PathBuf>,
    /// Untimed warm-up steps.
    #[arg(long, default_value_t = 20)]
    pub warmup: u64,
    /// Random seed of the synthetic assembly.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the assembly as a LAMMPS data file (bpm/rotational bonds) here and exit
    /// after the run (used by scripts/bench_vs_lammps.sh).
    #[arg(long)]
    pub lammps_data: Option<PathBuf>,
    /// Physics mode: instead of timing, run `--steps` steps from rest and write the axial
    /// reaction force on the top grip every `--record-every` steps to this CSV
    /// (`step,time_s,grip_force_z_N`; the net force of the bonds on the top-grip elements,
    /// negative in tension). The step is the smaller of the case's own and
    /// `safety·Δt_crit`. Used by `scripts/bench_vs_lammps.sh --physics`.
    #[arg(long)]
    pub physics_out: Option<PathBuf>,
    /// Steps between two records of `--physics-out`.
    #[arg(long, default_value_t = 20)]
    pub record_every: u64,
    /// Switch damping off (local damping 0, viscous 0).
    #[arg(long)]
    pub no_damping: bool,
    /// Deviatoric constant a of the volumetric many-body term (0 with `--volumetric 0`:
    /// no term; k̄ = the bonds' mean kₙ).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub deviatoric: f64,
    /// Volumetric constant b of the many-body term.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub volumetric: f64,
    /// Write the assembly as a LAMMPS data file with one bond type per bond here, and the
    /// types' `bpm/rotational` coefficients as `bond_coeff` commands to FILE.coeffs (each
    /// bond's own kₙA, kₛA, kₛJ, kₙI; unbreakable, undamped), to include after
    /// `bond_style` (used by `scripts/bench_vs_lammps.sh --physics`).
    #[arg(long)]
    pub lammps_physics_data: Option<PathBuf>,
    /// Print JSON (keys elements, bonds, threads, ns_per_bond_step, steps_per_s, wall_s, simd, prefetch;
    /// with `--physics-out`: elements, bonds, steps, record_every, dt_s, dt_critical_s,
    /// local_damping, viscous_per_s, grip_force_z_N, wall_s).
    #[arg(long)]
    pub json: bool,
}

/// The kernels' instruction set, as `MATPIPE_SIMD` spells it.
fn simd_name() -> &'static str {
    match matpipe::dem::simd::level() {
        matpipe::dem::simd::Level::Portable => "portable",
        matpipe::dem::simd::Level::Avx2 => "avx2",
    }
}

fn pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    Ok(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?)
}

pub fn run(cmd: &Command) -> anyhow::Result<ExitCode> {
    match cmd {
        Command::Generate(a) => {
            let p = AssemblyParams {
                elements: a.elements,
                void_fraction: a.void_fraction,
                gap_max_rel: a.gap_max_rel,
                mean_radius_m: a.mean_radius_m,
                packing_friction: a.packing_friction,
                floater_min_contacts: a.floater_min_contacts,
                locked_in_force_rel: a.locked_in_force_rel,
                ..AssemblyParams::default()
            };
            let asm = pool(a.threads)?.install(|| Assembly::generate(&p, a.seed, |_| {}))?;
            if let Some(dir) = &a.out {
                std::fs::create_dir_all(dir)?;
                matpipe::dem::output::write_lammps_data(&dir.join("assembly.data"), &asm.sim, asm.lo, asm.hi)?;
                matpipe::dem::output::write_vtu(&dir.join("assembly.vtu"), &asm.sim)?;
            }
            let r = &asm.report;
            if a.json {
                super::print_json(&serde_json::json!({
                    "elements": r.elements,
                    "bonds": r.bonds,
                    "coordination": r.coordination,
                    "void_fraction": r.void_fraction,
                    "wall_s": r.wall_s,
                    "floaters_removed": r.floaters_removed,
                    "packing_steps": r.packing_steps,
                    "preprocessing": r.preprocessing,
                    "coordination_curve": r.coordination_curve.iter().map(|(g, z)| serde_json::json!({"gap_max_rel": g, "coordination": z})).collect::<Vec<_>>(),
                    "box_m": [asm.hi.x - asm.lo.x, asm.hi.y - asm.lo.y, asm.hi.z - asm.lo.z],
                }))?;
            } else {
                println!(
                    "elements {}  bonds {}  coordination {:.3}  void fraction {:.4}  floaters removed {}  ({:.2} s)",
                    r.elements, r.bonds, r.coordination, r.void_fraction, r.floaters_removed, r.wall_s
                );
                for (g, z) in &r.coordination_curve {
                    println!("  g_max/R = {g:<8} coordination {z:.3}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(a) if a.physics_out.is_some() => bench_physics(a),
        Command::Bench(a) => {
            let pl = pool(a.threads)?;
            let r = pl.install(|| -> anyhow::Result<bench::BenchResult> {
                let (mut sim, _case) = match &a.assembly {
                    Some(d) => bench::load_dir(d)?,
                    None => bench::lattice(a.elements, a.seed)?,
                };
                if a.no_damping {
                    bench::no_damping(&mut sim);
                }
                if a.deviatoric != 0.0 || a.volumetric != 0.0 {
                    let t = matpipe::dem::Volumetric::for_bonds(&sim.bonds, a.deviatoric, a.volumetric)?;
                    t.check(&sim.elements, &sim.bonds)?;
                    sim.many_body.push(Box::new(t));
                    sim.stiffness_changed();
                }
                if let Some(p) = &a.lammps_data {
                    let (lo, hi) = sim.elements.bounds();
                    matpipe::dem::output::write_lammps_data(p, &sim, lo, hi)?;
                }
                if let Some(p) = &a.lammps_physics_data {
                    bench::write_lammps_physics_data(p, &sim)?;
                }
                Ok(bench::run(&mut sim, a.steps, a.warmup)?)
            })?;
            if a.json {
                super::print_json(&serde_json::json!({
                    "elements": r.elements,
                    "bonds": r.bonds,
                    "threads": r.threads,
                    "steps": r.steps,
                    "ns_per_bond_step": r.ns_per_bond_step,
                    "steps_per_s": r.steps_per_s,
                    "ms_per_step": 1e3 / r.steps_per_s,
                    "wall_s": r.wall_s,
                    "dt_s": r.dt_s,
                    "stress_zz_Pa": r.stress_zz_pa,
                    "break_compact_ms": r.break_compact_ms,
                    "rescan_ms": r.rescan_ms,
                    "simd": simd_name(),
                    "prefetch": matpipe::dem::simd::prefetch_records(),
                }))?;
            } else {
                println!(
                    "{} elements, {} bonds, {} threads, {} kernels: {:.3} ms/step, {:.1} ns per bond-step ({} steps, {:.3} s); \
                     breaking 1 % of the bonds and compacting {:.2} ms, a rescan for new bonds {:.2} ms",
                    r.elements,
                    r.bonds,
                    r.threads,
                    simd_name(),
                    1e3 / r.steps_per_s,
                    r.ns_per_bond_step,
                    r.steps,
                    r.wall_s,
                    r.break_compact_ms,
                    r.rescan_ms
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Tensile(a) => super::dem_tensile::run(a),
        Command::Polycrystal(a) => super::dem_polycrystal::run(a),
        Command::Anisotropy(c) => dem_anisotropy::run(c),
    }
}

/// `matpipe dem bench --physics-out FILE`: the grip-force record of the load case.
fn bench_physics(a: &BenchArgs) -> anyhow::Result<ExitCode> {
    let out = a.physics_out.as_ref().expect("physics mode");
    let pl = pool(a.threads)?;
    let (run, sim) = pl.install(|| -> anyhow::Result<(bench::PhysicsRun, matpipe::dem::sim::Simulation)> {
        let (mut sim, case) = match &a.assembly {
            Some(d) => bench::load_dir(d)?,
            None => bench::lattice(a.elements, a.seed)?,
        };
        if a.no_damping {
            bench::no_damping(&mut sim);
        }
        bench::comparison_dt(&mut sim, &case)?;
        if let Some(p) = &a.lammps_data {
            let (lo, hi) = sim.elements.bounds();
            matpipe::dem::output::write_lammps_data(p, &sim, lo, hi)?;
        }
        if let Some(p) = &a.lammps_physics_data {
            bench::write_lammps_physics_data(p, &sim)?;
        }
        let run = bench::run_physics(&mut sim, &case, a.steps, a.record_every)?;
        bench::write_grip_csv(out, &run)?;
        Ok((run, sim))
    })?;
    let last = run.records.last().map(|r| r.force[2]).unwrap_or(0.0);
    if a.json {
        super::print_json(&serde_json::json!({
            "elements": sim.elements.len(),
            "bonds": sim.bonds.len(),
            "steps": run.steps,
            "record_every": run.every,
            "records": run.records.len(),
            "dt_s": run.dt_s,
            "dt_critical_s": run.dt_critical_s,
            "dt_safety": sim.params.dt_safety,
            "local_damping": sim.params.local_damping,
            "viscous_per_s": sim.params.viscous_per_s,
            "grip_force_z_N": last,
            "wall_s": run.wall_s,
        }))?;
    } else {
        println!(
            "{} elements, {} bonds: {} steps of {:.4e} s (critical {:.4e} s), local damping {}, top-grip force z {:.6e} N at the end; \
             {} records in {}",
            sim.elements.len(),
            sim.bonds.len(),
            run.steps,
            run.dt_s,
            run.dt_critical_s,
            sim.params.local_damping,
            last,
            run.records.len(),
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}
