//! The `xcheck` pipeline stage: LAMMPS EAM/MEAM and PySCF cross-checks of the
//! elastic constants (seed sections 2.2.3.1–2.2.3.2, Figures 33–38).
//!
//! Cross-checks only: nothing downstream reads them. Parts whose tool is missing are
//! skipped with one line saying how to enable them (`scripts/setup.sh`).
//!
//! | file | concept |
//! |---|---|
//! | `mod.rs` | the `Stage` impl: configure, and `run` as its steps (cells and symmetry, SQS, LAMMPS, PySCF, outputs) |
//! | [`params`] | `[xcheck]` parameters, defaults and scene checks |
//! | `md.rs` | the finite-temperature LAMMPS series |
//! | [`pyscf_plan`] | the PySCF settings: smoke case, convergence study, cost model |
//! | `pyscf_run.rs` | running the PySCF settings, the sweeps and the additive estimate |
//! | `alers.rs` | the Alers (1960) Ni series |
//! | `plots.rs` | tables and figures |
//! | `report.rs` | the report section |

mod alers;
mod md;
pub mod params;
pub mod pyscf_plan;
mod plots;
mod pyscf_run;
mod report;

pub use alers::read_alers;
pub use params::Params;
pub use pyscf_plan::{scf_seconds_estimate, smoke_setting, study_plan, Sweep};
pub use report::report_blocks;

use std::path::Path;
use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};

use self::md::run_md;
use self::params::check;
use self::plots::{write_plots, write_tables};
use self::pyscf_run::{pyscf_package_marker, run_pyscf};
use super::cells::{atomic_fraction_cr, pair_correlations, sqs, sqs_objective, Cell};
use super::elastic_md::{deformation, zero_k, Cij, Job, ZeroK, ZeroKOptions};
use super::fits::es::StrainMode;
use super::fits::mean_se;
use super::lammps::{Lammps, MISSING};
use super::potentials::{self, Element};
use super::symmetry::{space_group, SYMPREC_A};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// Seed Table 7, pure Ni (2×2×2 supercell), GPa: C11, C12, C44.
pub const SEED_DFT_NI_GPA: [f64; 3] = [274.3, 163.0, 128.8];
/// The experimental Ni series (Alers et al. 1960), shared with the elastic stage.
pub const ALERS_CSV: &str = "data/elastic/ni_alers1960.csv";
/// Mishin et al. 1999, Ni99 potential, 0 K, GPa.
pub const NI99_PUBLISHED_GPA: [f64; 3] = [247.0, 147.0, 125.0];

/// The `xcheck` stage.
pub struct XcheckStage;

/// Elastic constants and their standard errors in GPa, as `results.json` writes them.
fn gpa(c: &Cij) -> Value {
    json!({"C11_GPa": c.c11 / 1e9, "C12_GPa": c.c12 / 1e9, "C44_GPa": c.c44 / 1e9,
           "C11_se_GPa": c.se11 / 1e9, "C12_se_GPa": c.se12 / 1e9, "C44_se_GPa": c.se44 / 1e9})
}

impl Stage for XcheckStage {
    fn name(&self) -> &'static str {
        "xcheck"
    }
    fn summary(&self) -> &'static str {
        "cross-checks: LAMMPS EAM/MEAM elastic constants (0 K, finite T), SQS, symmetry, PySCF DFT"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let mut p: Params = scene.section("xcheck")?;
        check(scene, &mut p)?;
        let mut inputs = vec![];
        let ni99 = scene.root.join("data/xcheck/potentials/Ni99.eam.alloy");
        if ni99.is_file() {
            inputs.push(ni99);
        }
        inputs.push(scene.input_path("xcheck (Alers data)", ALERS_CSV)?);
        // The external tools count as inputs: installing (or upgrading) LAMMPS or PySCF
        // with scripts/setup.sh makes the stage stale, so the cross-checks then run.
        if let Some(l) = Lammps::find(&scene.root) {
            inputs.push(l.exe);
        }
        if p.pyscf != "off" {
            if let Some(init) = pyscf_package_marker(&scene.root) {
                inputs.push(init);
            }
        }
        Ok(Configured { params: normalise(&p), inputs })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone()).map_err(|e| Error::stage("xcheck", e.to_string()))?;
        let root = ctx.scene.root.clone();
        let out = ctx.out_dir.clone();
        let mut res = serde_json::Map::new();
        let mut sym_rows = strained_fcc_symmetry()?;
        let (sqs_rows, alloy_cells) = alloy_cells(&p, ctx.seed, &mut sym_rows)?;
        res.insert("symmetry".into(), json!(sym_rows));
        res.insert("sqs".into(), json!(sqs_rows));
        run_lammps(&p, &root, &out, &alloy_cells, ctx, &mut res)?;
        res.insert("pyscf".into(), run_pyscf(&p, &root, &out, ctx)?);
        let v = Value::Object(res);
        write_tables(&v, &out)?;
        write_plots(&v, &root, &out)?;
        write_json(&out.join("results.json"), &v)
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        let v: Value = read_json(&ctx.out_dir.join("results.json"))?;
        report_blocks(&v, ctx.out_dir, ctx.scene.meta.temperature_K)
    }
}

/// The space groups of the ideal FCC cell and of its strained states (no external tool).
fn strained_fcc_symmetry() -> Result<Vec<Value>> {
    let mut sym_rows = vec![];
    let ideal = Cell::fcc(1, 3.52)?;
    let e = 0.01;
    for (label, f) in [
        ("ideal FCC", nalgebra::Matrix3::identity()),
        ("hydrostatic (Eq. 11)", deformation(StrainMode::Volume, e, 0)),
        ("tetragonal (Eq. 13)", deformation(StrainMode::Tetragonal, e, 0)),
        ("orthorhombic (Eq. 16)", deformation(StrainMode::Orthorhombic, e, 0)),
        ("uniaxial x (stress route)", nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0 + e, 1.0, 1.0))),
    ] {
        let s = space_group(&ideal.deformed(&f), SYMPREC_A)?;
        sym_rows.push(json!({"cell": label, "atoms": 4, "number": s.number, "symbol": s.symbol, "laue": s.laue, "n_elastic": s.n_elastic, "needs_100_average": s.needs_100_average()}));
    }
    Ok(sym_rows)
}

/// The Ni–Cr SQS and random cells of each `alloy_cells` size, their pair correlations
/// against random draws (`results.json → sqs`), their space groups appended to
/// `sym_rows`, and the cells (labelled) for the LAMMPS runs.
fn alloy_cells(p: &Params, seed: u64, sym_rows: &mut Vec<Value>) -> Result<(Vec<Value>, Vec<(String, Cell)>)> {
    let x_cr = atomic_fraction_cr(p.alloy_cr_mass_fraction);
    let mut alloy_cells: Vec<(String, Cell)> = vec![];
    let mut sqs_rows = vec![];
    for &n in &p.alloy_cells {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5157_0000 ^ n as u64);
        let s = sqs(n, 3.52, x_cr, p.sqs_shells, p.sqs_sweeps, &mut rng)?;
        let shells = s.cell.shells(p.sqs_shells)?;
        let c = s.cell.count(Element::Cr) as f64 / s.cell.len() as f64;
        let mut qs = vec![];
        let mut pis = vec![vec![]; p.sqs_shells];
        let mut rcell = Cell::fcc(n, 3.52)?;
        for _ in 0..p.sqs_random_draws.max(1) {
            rcell.randomise(x_cr, &mut rng)?;
            let pi = pair_correlations(&rcell.species, &shells);
            qs.push(sqs_objective(&pi, c));
            for (k, v) in pi.iter().enumerate() {
                pis[k].push(*v);
            }
        }
        let (qm, _) = mean_se(&qs);
        sqs_rows.push(json!({"n": n, "atoms": s.cell.len(), "n_cr": s.cell.count(Element::Cr), "x_cr": c,
            "pi_target": (1.0 - 2.0 * c).powi(2), "pi_sqs": s.pi, "pi_random_mean": pis.iter().map(|v| mean_se(v).0).collect::<Vec<_>>(),
            "q_sqs": s.q_end, "q_start": s.q_start, "q_random_mean": qm, "q_random_min": qs.iter().cloned().fold(f64::INFINITY, f64::min),
            "accepted_swaps": s.accepted}));
        for (label, cell) in [(format!("SQS {n}³ ({} atoms)", s.cell.len()), s.cell.clone()), (format!("random {n}³ ({} atoms)", rcell.len()), rcell.clone())] {
            let sy = space_group(&cell, SYMPREC_A)?;
            sym_rows.push(json!({"cell": label, "atoms": cell.len(), "number": sy.number, "symbol": sy.symbol, "laue": sy.laue, "n_elastic": sy.n_elastic, "needs_100_average": sy.needs_100_average()}));
            alloy_cells.push((label, cell));
        }
    }
    Ok((sqs_rows, alloy_cells))
}

/// The LAMMPS part (`results.json → lammps`, `zero_k`, `md`): the 0 K routes per
/// potential and alloy cell, then the finite-temperature series; a note and
/// `available: false` when LAMMPS is missing.
fn run_lammps(p: &Params, root: &Path, out: &Path, alloy_cells: &[(String, Cell)], ctx: &RunContext<'_>, res: &mut serde_json::Map<String, Value>) -> Result<()> {
    let lmp = Lammps::find(root);
    let timeout = Duration::from_secs_f64(p.lammps_timeout_s);
    match &lmp {
        None => {
            ctx.note(MISSING);
            res.insert("lammps".into(), json!({"available": false, "message": MISSING}));
        }
        Some(l) => {
            res.insert("lammps".into(), json!({"available": true, "exe": l.exe.display().to_string()}));
            let mut zk = vec![];
            // 0 K energy-route constants per potential (Ni FCC): the T = 0 anchor of the
            // Wachtman fits of the MD series.
            let mut c0: std::collections::BTreeMap<String, [f64; 3]> = Default::default();
            let pb = ctx.progress((p.potentials.len() + if p.alloy_zero_k { alloy_cells.len() } else { 0 }) as u64, "0 K routes");
            for name in &p.potentials {
                let pot = potentials::by_name(name)?;
                let files = pot.resolve(root, l.potentials_dir.as_deref())?;
                let job = Job { lmp: l, pot, files, dir: out.join("lammps").join(format!("zero_k_{name}")), timeout };
                let cell = Cell::fcc(p.ni_cell, pot.a0_ni)?;
                let z = zero_k(&job, &cell, "ni", &ZeroKOptions::default())?;
                zk.push(zero_k_json(name, pot.source, "Ni FCC", cell.len(), &z));
                c0.insert(name.clone(), z.energy.values());
                pb.inc(1);
            }
            if p.alloy_zero_k {
                let pot = potentials::by_name(&p.alloy_potential)?;
                let files = pot.resolve(root, l.potentials_dir.as_deref())?;
                for (i, (label, cell)) in alloy_cells.iter().enumerate() {
                    let job = Job { lmp: l, pot, files: files.clone(), dir: out.join("lammps").join(format!("zero_k_alloy_{i}")), timeout };
                    let z = zero_k(&job, cell, "alloy", &ZeroKOptions::default())?;
                    zk.push(zero_k_json(pot.name, pot.source, label, cell.len(), &z));
                    pb.inc(1);
                }
            }
            pb.finish_and_clear();
            res.insert("zero_k".into(), json!(zk));
            // Finite temperature (none when the scene lists no MD cells).
            if !(p.md_potentials.is_empty() || p.md_cells.is_empty()) || (p.md_alloy && !alloy_cells.is_empty()) {
                let md = run_md(p, l, root, out, alloy_cells, &c0, ctx, timeout)?;
                res.insert("md".into(), md);
            }
        }
    }
    Ok(())
}

fn zero_k_json(pot: &str, source: &str, cell: &str, atoms: usize, z: &ZeroK) -> Value {
    json!({"potential": pot, "source": source, "cell": cell, "atoms": atoms, "a0_angstrom": z.a0_angstrom,
           "e_atom_eV": z.e_atom_ev, "B_GPa": z.bulk / 1e9, "Cprime_GPa": z.cprime / 1e9,
           "energy": gpa(&z.energy), "stress": gpa(&z.stress), "wall_s": z.wall_s})
}

