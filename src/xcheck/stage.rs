//! The `xcheck` pipeline stage: LAMMPS EAM/MEAM and PySCF cross-checks of the
//! elastic constants (seed sections 2.2.3.1–2.2.3.2, Figures 33–38).
//!
//! Cross-checks only: nothing downstream reads them. Parts whose tool is missing are
//! skipped with one line saying how to enable them (`scripts/setup.sh`).

use std::path::{Path, PathBuf};
use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::cells::{atomic_fraction_cr, pair_correlations, sqs, sqs_objective, Cell};
use super::elastic_md::{deformation, replica, zero_k, Cij, Job, MdOptions, Replica, ZeroK, ZeroKOptions};
use super::fits::es::StrainMode;
use super::fits::{line, mean_se};
use super::lammps::{Lammps, MISSING};
use super::potentials::{self, Element};
use super::pyscf::{self, Setting};
use super::symmetry::{space_group, SYMPREC_A};
use crate::elastic::cubic::Cubic;
use crate::elastic::wachtman::fit_wachtman;
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

/// Seed Table 7, pure Ni (2×2×2 supercell), GPa: C11, C12, C44.
pub const SEED_DFT_NI_GPA: [f64; 3] = [274.3, 163.0, 128.8];
/// The experimental Ni series (Alers et al. 1960), shared with the elastic stage.
pub const ALERS_CSV: &str = "data/elastic/ni_alers1960.csv";
/// Mishin et al. 1999, Ni99 potential, 0 K, GPa.
pub const NI99_PUBLISHED_GPA: [f64; 3] = [247.0, 147.0, 125.0];

/// `[xcheck]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Params {
    /// Pure-Ni potentials for the 0 K runs (names in `xcheck::potentials`).
    #[serde(default = "d_pots")]
    pub potentials: Vec<String>,
    /// Conventional cells per edge of the pure-Ni 0 K cell.
    #[serde(default = "d_three")]
    pub ni_cell: usize,
    /// Potential for the Ni–Cr alloy cells.
    #[serde(default = "d_alloy_pot")]
    pub alloy_potential: String,
    /// Cr mass fraction of the alloy (0.20 = Ni-20Cr).
    #[serde(default = "d_wcr")]
    pub alloy_cr_mass_fraction: f64,
    /// Alloy cell sizes (conventional cells per edge: 3 → 108 atoms, 8 → 2048 atoms).
    #[serde(default = "d_alloy_cells")]
    pub alloy_cells: Vec<usize>,
    /// SQS reverse-Monte-Carlo trial swaps per atom.
    #[serde(default = "d_sweeps")]
    pub sqs_sweeps: usize,
    /// Neighbour shells matched by the SQS.
    #[serde(default = "d_shells")]
    pub sqs_shells: usize,
    /// Random draws the SQS is compared with.
    #[serde(default = "d_draws")]
    pub sqs_random_draws: usize,
    /// Run the 0 K LAMMPS routes on the alloy cells.
    #[serde(default = "d_true")]
    pub alloy_zero_k: bool,
    /// Pure-Ni potentials of the finite-temperature runs (each gives its own series).
    #[serde(default = "d_md_pots")]
    pub md_potentials: Vec<String>,
    /// Pure-Ni MD cell sizes (conventional cells per edge).
    #[serde(default = "d_md_cells")]
    pub md_cells: Vec<usize>,
    /// MD temperatures, K.
    #[serde(default = "d_temps")]
    pub md_temperatures_K: Vec<f64>,
    /// Replicas per temperature.
    #[serde(default = "d_reps")]
    pub md_replicas: usize,
    /// NPT equilibration steps.
    #[serde(default = "d_eq")]
    pub md_equil_steps: u64,
    /// Steps of each deformation.
    #[serde(default = "d_def")]
    pub md_deform_steps: u64,
    /// Largest strain of the MD deformation.
    #[serde(default = "d_maxs")]
    pub md_max_strain: f64,
    /// MD time step, ps.
    #[serde(default = "d_dt")]
    pub md_timestep_ps: f64,
    /// Also run MD on the Ni–Cr SQS and random cells (with `alloy_potential`).
    #[serde(default)]
    pub md_alloy: bool,
    /// Timeout of one LAMMPS run, s.
    #[serde(default = "d_timeout")]
    pub lammps_timeout_s: f64,
    /// PySCF: "off", "smoke" (seconds-long Al check) or "study" (Ni k-mesh/basis study).
    #[serde(default = "d_pyscf")]
    pub pyscf: String,
    /// k-meshes of the PySCF study's k-point sweep (k×k×k, Γ-centred).
    #[serde(default = "d_kmeshes")]
    pub pyscf_kmeshes: Vec<usize>,
    /// Basis sets of the PySCF study's basis sweep; the first is the base setting's.
    #[serde(default = "d_bases")]
    pub pyscf_bases: Vec<String>,
    /// Density plane-wave cutoffs of the cutoff sweep, Hartree, ascending (the last is the
    /// sweep's reference).
    #[serde(default = "d_cutoffs")]
    pub pyscf_ke_cutoffs_hartree: Vec<f64>,
    /// Cutoff of the k-point and basis sweeps, Hartree; one of `pyscf_ke_cutoffs_hartree`.
    #[serde(default = "d_base_cutoff")]
    pub pyscf_base_ke_cutoff_hartree: f64,
    /// k-mesh of the cutoff and basis sweeps.
    #[serde(default = "d_base_kmesh")]
    pub pyscf_base_kmesh: usize,
    /// Strains of the PySCF study.
    #[serde(default = "d_pstrains")]
    pub pyscf_strains: Vec<f64>,
    /// Fermi smearing width of the PySCF study, Hartree.
    #[serde(default = "d_smearing")]
    pub pyscf_smearing_hartree: f64,
    /// Linear hydrostatic strain δ of the E(V) states (bulk modulus, residual pressure).
    #[serde(default = "d_bulk_strain")]
    pub pyscf_bulk_strain: f64,
    /// OpenMP threads of each PySCF run (0: all cores).
    #[serde(default)]
    pub pyscf_threads: usize,
    /// Timeout of one PySCF setting, s.
    #[serde(default = "d_ptimeout")]
    pub pyscf_timeout_s: f64,
    /// Reuse finished PySCF settings of the previous run whose inputs and script are
    /// unchanged (blake3 key, see `xcheck::pyscf`); false recomputes every setting.
    #[serde(default = "d_true")]
    pub pyscf_reuse: bool,
}

fn d_pots() -> Vec<String> {
    vec!["ni99".into(), "ni_u3".into(), "ni_smf7".into(), "meam2nn".into()]
}
fn d_three() -> usize {
    3
}
fn d_alloy_pot() -> String {
    "meam2nn".into()
}
fn d_wcr() -> f64 {
    0.20
}
fn d_alloy_cells() -> Vec<usize> {
    vec![3]
}
fn d_sweeps() -> usize {
    200
}
fn d_shells() -> usize {
    4
}
fn d_draws() -> usize {
    20
}
fn d_true() -> bool {
    true
}
fn d_md_pots() -> Vec<String> {
    vec!["ni_u3".into(), "ni99".into()]
}
fn d_md_cells() -> Vec<usize> {
    vec![3]
}
fn d_temps() -> Vec<f64> {
    vec![300.0, 500.0, 700.0, 900.0]
}
fn d_reps() -> usize {
    2
}
fn d_eq() -> u64 {
    2000
}
fn d_def() -> u64 {
    4000
}
fn d_maxs() -> f64 {
    0.015
}
fn d_dt() -> f64 {
    0.002
}
fn d_timeout() -> f64 {
    600.0
}
fn d_pyscf() -> String {
    "smoke".into()
}
fn d_kmeshes() -> Vec<usize> {
    vec![2, 4, 6, 8]
}
fn d_cutoffs() -> Vec<f64> {
    vec![80.0, 120.0, 160.0]
}
fn d_base_cutoff() -> f64 {
    160.0
}
fn d_base_kmesh() -> usize {
    2
}
fn d_smearing() -> f64 {
    0.005
}
fn d_bulk_strain() -> f64 {
    0.01
}
fn d_bases() -> Vec<String> {
    vec!["gth-szv-molopt-sr".into(), "gth-dzvp-molopt-sr".into()]
}
fn d_pstrains() -> Vec<f64> {
    vec![0.01, 0.02]
}
fn d_ptimeout() -> f64 {
    3600.0
}

/// The `xcheck` stage.
pub struct XcheckStage;

fn check(scene: &Scene, p: &Params) -> Result<()> {
    for (i, n) in p.potentials.iter().enumerate() {
        let pot = potentials::by_name(n).map_err(|e| scene.error(&format!("xcheck.potentials[{i}]"), e.to_string()))?;
        if !pot.covers(&[Element::Ni]) {
            return Err(scene.error(&format!("xcheck.potentials[{i}]"), format!("`{n}` has no Ni")));
        }
    }
    let ap = potentials::by_name(&p.alloy_potential).map_err(|e| scene.error("xcheck.alloy_potential", e.to_string()))?;
    if !ap.covers(&[Element::Ni, Element::Cr]) {
        return Err(scene.error("xcheck.alloy_potential", format!("`{}` does not cover Ni and Cr (use meam2nn)", ap.name)));
    }
    for (i, n) in p.md_potentials.iter().enumerate() {
        let pot = potentials::by_name(n).map_err(|e| scene.error(&format!("xcheck.md_potentials[{i}]"), e.to_string()))?;
        if !pot.covers(&[Element::Ni]) {
            return Err(scene.error(&format!("xcheck.md_potentials[{i}]"), format!("`{n}` has no Ni")));
        }
    }
    scene.check_range("xcheck.ni_cell", p.ni_cell as f64, 1.0, 12.0, "conventional cells")?;
    scene.check_range("xcheck.alloy_cr_mass_fraction", p.alloy_cr_mass_fraction, 0.0, 0.5, "")?;
    for (i, n) in p.alloy_cells.iter().chain(&p.md_cells).enumerate() {
        scene.check_range(&format!("xcheck cell size [{i}]"), *n as f64, 2.0, 12.0, "conventional cells")?;
    }
    scene.check_range("xcheck.sqs_shells", p.sqs_shells as f64, 1.0, 4.0, "shells (fit a 3×3×3 cell)")?;
    scene.check_range("xcheck.sqs_sweeps", p.sqs_sweeps as f64, 0.0, 1e5, "swaps per atom")?;
    scene.check_each("xcheck.md_temperatures_K", p.md_temperatures_K.iter().copied(), 1.0, 3000.0, "K")?;
    scene.check_range("xcheck.md_replicas", p.md_replicas as f64, 1.0, 100.0, "")?;
    scene.check_range("xcheck.md_max_strain", p.md_max_strain, 1e-4, 0.05, "")?;
    scene.check_range("xcheck.md_timestep_ps", p.md_timestep_ps, 1e-4, 0.005, "ps")?;
    scene.check_range("xcheck.md_equil_steps", p.md_equil_steps as f64, 100.0, 1e8, "steps")?;
    scene.check_range("xcheck.md_deform_steps", p.md_deform_steps as f64, 100.0, 1e8, "steps")?;
    scene.check_range("xcheck.lammps_timeout_s", p.lammps_timeout_s, 1.0, 1e6, "s")?;
    scene.check_range("xcheck.pyscf_timeout_s", p.pyscf_timeout_s, 1.0, 1e6, "s")?;
    if !["off", "smoke", "study"].contains(&p.pyscf.as_str()) {
        return Err(scene.error("xcheck.pyscf", format!("`{}`: expected \"off\", \"smoke\" or \"study\"", p.pyscf)));
    }
    scene.check_each("xcheck.pyscf_kmeshes", p.pyscf_kmeshes.iter().map(|&k| k as f64), 1.0, 8.0, "k-points per direction")?;
    scene.check_each("xcheck.pyscf_strains", p.pyscf_strains.iter().copied(), 1e-4, 0.05, "")?;
    scene.check_each("xcheck.pyscf_ke_cutoffs_hartree", p.pyscf_ke_cutoffs_hartree.iter().copied(), 5.0, 2000.0, "Hartree")?;
    scene.check_range("xcheck.pyscf_base_kmesh", p.pyscf_base_kmesh as f64, 1.0, 8.0, "k-points per direction")?;
    scene.check_range("xcheck.pyscf_bulk_strain", p.pyscf_bulk_strain, 1e-4, 0.03, "")?;
    scene.check_range("xcheck.pyscf_smearing_hartree", p.pyscf_smearing_hartree, 1e-4, 0.1, "Hartree")?;
    scene.check_range("xcheck.pyscf_threads", p.pyscf_threads as f64, 0.0, 1024.0, "threads")?;
    if !p.pyscf_ke_cutoffs_hartree.contains(&p.pyscf_base_ke_cutoff_hartree) {
        return Err(scene.error("xcheck.pyscf_base_ke_cutoff_hartree", format!("{} Ha is not one of xcheck.pyscf_ke_cutoffs_hartree {:?}", p.pyscf_base_ke_cutoff_hartree, p.pyscf_ke_cutoffs_hartree)));
    }
    if p.pyscf_ke_cutoffs_hartree.windows(2).any(|w| w[1] <= w[0]) {
        return Err(scene.error("xcheck.pyscf_ke_cutoffs_hartree", format!("{:?}: expected ascending values (the last is the reference)", p.pyscf_ke_cutoffs_hartree)));
    }
    if p.pyscf == "study" {
        for (key, n) in [("pyscf_kmeshes", p.pyscf_kmeshes.len()), ("pyscf_bases", p.pyscf_bases.len()), ("pyscf_ke_cutoffs_hartree", p.pyscf_ke_cutoffs_hartree.len()), ("pyscf_strains", p.pyscf_strains.len())] {
            if n == 0 {
                return Err(scene.error(&format!("xcheck.{key}"), "empty: the PySCF study needs at least one value"));
            }
        }
    }
    Ok(())
}

fn gpa(c: &Cij) -> Value {
    json!({"C11_GPa": c.c11 / 1e9, "C12_GPa": c.c12 / 1e9, "C44_GPa": c.c44 / 1e9,
           "C11_se_GPa": c.se11 / 1e9, "C12_se_GPa": c.se12 / 1e9, "C44_se_GPa": c.se44 / 1e9})
}

/// The PySCF smoke setting: one-atom FCC Al, 2×2×2 k-mesh, minimal basis, coarse grid.
pub fn smoke_setting() -> Setting {
    Setting {
        element: "Al".into(),
        a_angstrom: 4.04,
        kmesh: 2,
        basis: "gth-szv".into(),
        pseudo: "gth-pbe".into(),
        ke_cutoff_hartree: Some(15.0),
        smearing_hartree: 0.02,
        spin_polarised: false,
        strains: vec![0.03],
        bulk_strain: Some(0.02),
        threads: 0,
    }
}

/// One sweep of the PySCF convergence study: the parameter varied and the settings
/// (indices into the study's settings), least to most converged.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// "k-mesh", "cutoff" or "basis".
    pub varied: &'static str,
    /// Indices into the settings list.
    pub settings: Vec<usize>,
}

/// Per-SCF wall time model of one-atom Ni on 2 cores, s, with c = E_cut/40 Ha and
/// N_k = k³ k-points:
///
/// ```text
///     t = 6.8·c^1.71 + 0.31·N_k·c^0.54·(1 + N_k·c^1.5/716)
/// ```
///
/// a k-independent part that grows with the FFT mesh, a part per k-point, and a
/// penalty once the k-point orbitals on the FFT grid (∝ N_k·c^1.5) outgrow memory and
/// PySCF works in blocks; ×3.4 for a DZVP basis, ×2/threads. Fitted (log least
/// squares) to the minimal-basis timings: 6, 10.5, 30 and 85 s at k = 1, 2, 4, 6
/// (40 Ha); 29, 53 and 76 s at k = 2 with 80, 120 and 160 Ha; 124 and 597 s at k = 4
/// and 6 with 160 Ha (the k = 6 runs shared the machine with a compiler part of the
/// time). Every point is within 18 %. DZVP: 3.4× SZV at k = 2, 80 Ha.
pub fn scf_seconds_estimate(s: &Setting) -> f64 {
    let nk = (s.kmesh.pow(3)) as f64;
    let c = s.ke_cutoff_hartree.unwrap_or(1000.0) / 40.0;
    let basis = if s.basis.contains("dzvp") { 3.4 } else if s.basis.contains("tzv") { 8.0 } else { 1.0 };
    let t = 6.8 * c.powf(1.71) + 0.31 * nk * c.powf(0.54) * (1.0 + nk * c.powf(1.5) / 716.0);
    t * basis * 2.0 / pyscf::omp_threads(s).max(1) as f64
}

/// The Ni convergence study (seed Figure 33), one factor at a time around a base
/// setting (first basis, `pyscf_base_ke_cutoff_hartree`, `pyscf_base_kmesh`): a k-point
/// sweep over `pyscf_kmeshes`, a cutoff sweep over `pyscf_ke_cutoffs_hartree` and a
/// basis sweep over `pyscf_bases`. Settings shared by sweeps run once.
pub fn study_plan(p: &Params) -> (Vec<Setting>, Vec<Sweep>) {
    let make = |k: usize, basis: &str, cut: f64| Setting {
        element: "Ni".into(),
        a_angstrom: 3.52,
        kmesh: k,
        basis: basis.into(),
        pseudo: "gth-pbe".into(),
        ke_cutoff_hartree: Some(cut),
        smearing_hartree: p.pyscf_smearing_hartree,
        spin_polarised: true,
        strains: p.pyscf_strains.clone(),
        bulk_strain: Some(p.pyscf_bulk_strain),
        threads: p.pyscf_threads,
    };
    let (b0, c0, k0) = (p.pyscf_bases[0].as_str(), p.pyscf_base_ke_cutoff_hartree, p.pyscf_base_kmesh);
    let mut settings: Vec<Setting> = vec![];
    let mut index = |s: Setting| -> usize {
        match settings.iter().position(|x| *x == s) {
            Some(i) => i,
            None => {
                settings.push(s);
                settings.len() - 1
            }
        }
    };
    let mut sweeps = vec![];
    let ks: Vec<usize> = p.pyscf_kmeshes.iter().map(|&k| index(make(k, b0, c0))).collect();
    sweeps.push(Sweep { varied: "k-mesh", settings: ks });
    let cs: Vec<usize> = p.pyscf_ke_cutoffs_hartree.iter().map(|&c| index(make(k0, b0, c))).collect();
    sweeps.push(Sweep { varied: "cutoff", settings: cs });
    let bs: Vec<usize> = p.pyscf_bases.iter().map(|b| index(make(k0, b, c0))).collect();
    sweeps.push(Sweep { varied: "basis", settings: bs });
    sweeps.retain(|s| s.settings.len() > 1);
    (settings, sweeps)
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
        let p: Params = scene.section("xcheck")?;
        check(scene, &p)?;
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

        // --- Cells and symmetry (no external tool).
        let x_cr = atomic_fraction_cr(p.alloy_cr_mass_fraction);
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
        let mut alloy_cells: Vec<(String, Cell)> = vec![];
        let mut sqs_rows = vec![];
        for &n in &p.alloy_cells {
            let mut rng = ChaCha8Rng::seed_from_u64(ctx.seed ^ 0x5157_0000 ^ n as u64);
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
        res.insert("symmetry".into(), json!(sym_rows));
        res.insert("sqs".into(), json!(sqs_rows));

        // --- LAMMPS.
        let lmp = Lammps::find(&root);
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
                    let files = pot.resolve(&root, l.potentials_dir.as_deref())?;
                    let job = Job { lmp: l, pot, files, dir: out.join("lammps").join(format!("zero_k_{name}")), timeout };
                    let cell = Cell::fcc(p.ni_cell, pot.a0_ni)?;
                    let z = zero_k(&job, &cell, "ni", &ZeroKOptions::default())?;
                    zk.push(zero_k_json(name, pot.source, "Ni FCC", cell.len(), &z));
                    c0.insert(name.clone(), z.energy.values());
                    pb.inc(1);
                }
                if p.alloy_zero_k {
                    let pot = potentials::by_name(&p.alloy_potential)?;
                    let files = pot.resolve(&root, l.potentials_dir.as_deref())?;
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
                    let md = run_md(&p, l, &root, &out, &alloy_cells, &c0, ctx, timeout)?;
                    res.insert("md".into(), md);
                }
            }
        }

        // --- PySCF.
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

fn zero_k_json(pot: &str, source: &str, cell: &str, atoms: usize, z: &ZeroK) -> Value {
    json!({"potential": pot, "source": source, "cell": cell, "atoms": atoms, "a0_angstrom": z.a0_angstrom,
           "e_atom_eV": z.e_atom_ev, "B_GPa": z.bulk / 1e9, "Cprime_GPa": z.cprime / 1e9,
           "energy": gpa(&z.energy), "stress": gpa(&z.stress), "wall_s": z.wall_s})
}

/// One MD job of the temperature series.
struct MdJob {
    group: String,
    pot: &'static potentials::Potential,
    cell: Cell,
    t_k: f64,
    index: usize,
}

#[allow(clippy::too_many_arguments)]
fn run_md(
    p: &Params,
    l: &Lammps,
    root: &Path,
    out: &Path,
    alloy: &[(String, Cell)],
    c0_known: &std::collections::BTreeMap<String, [f64; 3]>,
    ctx: &RunContext<'_>,
    timeout: Duration,
) -> Result<Value> {
    let opts = MdOptions {
        dt_ps: p.md_timestep_ps,
        equil_steps: p.md_equil_steps,
        deform_steps: p.md_deform_steps,
        max_strain: p.md_max_strain,
        sample_every: 10,
    };
    let mut groups: Vec<(String, &'static potentials::Potential, Cell)> = vec![];
    let rel_dir = out.join("lammps").join("md_relax");
    let mut a0 = serde_json::Map::new();
    // T = 0 anchors of the Wachtman fits, per group: the 0 K energy route of the same potential.
    let mut anchor: std::collections::BTreeMap<String, [f64; 3]> = Default::default();
    for name in &p.md_potentials {
        let mdpot = potentials::by_name(name)?;
        for &n in &p.md_cells {
            let files = mdpot.resolve(root, l.potentials_dir.as_deref())?;
            let job = Job { lmp: l, pot: mdpot, files, dir: rel_dir.clone(), timeout };
            let (cell, _) = job.relax(&Cell::fcc(n, mdpot.a0_ni)?, &format!("ni{n}_{name}"))?;
            let g = format!("Ni {} atoms ({})", cell.len(), mdpot.name);
            a0.insert(g.clone(), json!((cell.volume() / (cell.len() as f64 / 4.0)).cbrt()));
            let c = match c0_known.get(name) {
                Some(c) => *c,
                None => {
                    let job = Job { lmp: l, pot: mdpot, files: mdpot.resolve(root, l.potentials_dir.as_deref())?, dir: out.join("lammps").join(format!("md_zero_k_{name}")), timeout };
                    zero_k(&job, &Cell::fcc(p.ni_cell, mdpot.a0_ni)?, "ni", &ZeroKOptions::default())?.energy.values()
                }
            };
            anchor.insert(g.clone(), c);
            groups.push((g, mdpot, cell));
        }
    }
    if p.md_alloy {
        let apot = potentials::by_name(&p.alloy_potential)?;
        let files = apot.resolve(root, l.potentials_dir.as_deref())?;
        for (i, (label, c)) in alloy.iter().enumerate() {
            let job = Job { lmp: l, pot: apot, files: files.clone(), dir: rel_dir.clone(), timeout };
            let (cell, _) = job.relax(c, &format!("alloy{i}"))?;
            groups.push((format!("Ni-20Cr {label} ({})", apot.name), apot, cell));
        }
    }
    let mut jobs = vec![];
    for (g, pot, cell) in &groups {
        for &t in &p.md_temperatures_K {
            for r in 0..p.md_replicas {
                jobs.push(MdJob { group: g.clone(), pot, cell: cell.clone(), t_k: t, index: r });
            }
        }
    }
    let total_steps = opts.steps() as f64 * jobs.iter().map(|j| j.cell.len() as f64).sum::<f64>();
    if !jobs.is_empty() {
        ctx.note(&format!("MD: {} runs, {:.2e} atom-steps", jobs.len(), total_steps));
    }
    let pb = ctx.progress(jobs.len() as u64, "finite-T MD");
    let results: Vec<Result<Replica>> = jobs
        .par_iter()
        .enumerate()
        .map(|(i, j)| {
            let files = j.pot.resolve(root, l.potentials_dir.as_deref())?;
            let job = Job { lmp: l, pot: j.pot, files, dir: out.join("lammps").join(format!("md_{i:03}")), timeout };
            let seed = ctx.seed ^ (0x4d44_0000 + i as u64 * 7919);
            let r = replica(&job, &j.cell, j.t_k, j.index, seed, &opts, "md");
            pb.inc(1);
            r
        })
        .collect();
    pb.finish_and_clear();
    let mut reps = vec![];
    for (j, r) in jobs.iter().zip(results) {
        reps.push((j, r?));
    }
    // Aggregate per group and temperature.
    let mut series = vec![];
    let mut cost = vec![];
    let mut wacht = serde_json::Map::new();
    for (g, _, cell) in &groups {
        let mut ts = vec![];
        let mut cs: [Vec<f64>; 3] = [vec![], vec![], vec![]];
        let mut ses_all: [Vec<f64>; 3] = [vec![], vec![], vec![]];
        let mut wall_g = 0.0;
        for &t in &p.md_temperatures_K {
            let these: Vec<&Replica> = reps.iter().filter(|(j, _)| &j.group == g && j.t_k == t).map(|(_, r)| r).collect();
            let mut row = json!({"group": g, "atoms": cell.len(), "T_K": t, "replicas": these.len()});
            for (k, name) in ["C11", "C12", "C44"].iter().enumerate() {
                let v: Vec<f64> = these.iter().map(|r| r.c.values()[k]).collect();
                let (m, se) = mean_se(&v);
                let se = if these.len() > 1 { se } else { these[0].c.errors()[k] };
                row[format!("{name}_GPa")] = json!(m / 1e9);
                row[format!("{name}_se_GPa")] = json!(se / 1e9);
                cs[k].push(m);
                ses_all[k].push(se);
            }
            let w: f64 = these.iter().map(|r| r.wall_s).sum();
            wall_g += w;
            row["T_mean_K"] = json!(mean_se(&these.iter().map(|r| r.t_mean_k).collect::<Vec<_>>()).0);
            let (am, ase) = mean_se(&these.iter().map(|r| r.a_npt_angstrom).collect::<Vec<_>>());
            row["a_npt_angstrom"] = json!(am);
            row["a_npt_se_angstrom"] = json!(ase);
            row["a0_angstrom"] = a0.get(g).cloned().unwrap_or(Value::Null);
            row["wall_s"] = json!(w);
            ts.push(t);
            series.push(row);
        }
        // Cost: SE against replicas (sd/√k from the replica spread) and wall time.
        let nrep = p.md_replicas;
        let wall_per = wall_g / (nrep * p.md_temperatures_K.len()) as f64;
        for k in 1..=nrep.max(1) {
            let mut row = json!({"group": g, "atoms": cell.len(), "replicas": k, "steps_per_replica": opts.steps(),
                                 "atom_steps": (cell.len() as u64 * opts.steps() * k as u64), "wall_s_per_T": wall_per * k as f64});
            for (c, name) in ["C11", "C12", "C44"].iter().enumerate() {
                let mean_se_all = mean_se(&ses_all[c]).0 * (nrep as f64 / k as f64).sqrt();
                row[format!("{name}_se_GPa")] = json!(mean_se_all / 1e9);
            }
            cost.push(row);
        }
        // Wachtman fits (elastic stage) when the series is long enough.
        let mut wg = serde_json::Map::new();
        for (c, name) in ["C11", "C12", "C44"].iter().enumerate() {
            // The 0 K point of the same potential anchors C⁰ (the MD series alone, above the
            // Debye temperature, hardly separates C⁰, B and T_M).
            let (tf, cf): (Vec<f64>, Vec<f64>) = match anchor.get(g) {
                Some(a) => (std::iter::once(0.0).chain(ts.iter().cloned()).collect(), std::iter::once(a[c]).chain(cs[c].iter().cloned()).collect()),
                None => (ts.clone(), cs[c].clone()),
            };
            match fit_wachtman(&tf, &cf) {
                Ok(w) => {
                    wg.insert(name.to_string(), json!({"C0_GPa": w.c0 / 1e9, "B_GPa_per_K": w.b / 1e9, "TM_K": w.tm, "rms_GPa": w.rms / 1e9, "tm_determined": w.tm_determined, "anchored_at_0K": anchor.contains_key(g)}));
                }
                Err(e) => {
                    wg.insert(name.to_string(), json!({"error": e.to_string()}));
                }
            }
        }
        wacht.insert(g.clone(), Value::Object(wg));
    }
    let rep_rows: Vec<Value> = reps
        .iter()
        .map(|(j, r)| json!({"group": j.group, "atoms": j.cell.len(), "T_K": r.t_k, "replica": r.index, "axis": r.index % 3, "T_mean_K": r.t_mean_k, "a_npt_angstrom": r.a_npt_angstrom, "wall_s": r.wall_s, "c": gpa(&r.c)}))
        .collect();
    let pots: Vec<&str> = p.md_potentials.iter().map(|n| potentials::by_name(n).map(|x| x.source)).collect::<Result<_>>()?;
    let anchors: serde_json::Map<String, Value> = anchor.iter().map(|(g, c)| (g.clone(), json!([c[0] / 1e9, c[1] / 1e9, c[2] / 1e9]))).collect();
    Ok(json!({"potential": p.md_potentials.join(", "), "source": pots.join("; "), "zero_k_GPa": anchors, "options": opts, "rate_per_s": opts.rate_per_s(), "series": series, "replicas": rep_rows, "cost": cost, "wachtman": wacht}))
}

fn run_pyscf(p: &Params, root: &Path, out: &Path, ctx: &RunContext<'_>) -> Result<Value> {
    if p.pyscf == "off" {
        return Ok(json!({"available": Value::Null, "mode": "off"}));
    }
    let py = match pyscf::find_python(root) {
        Some(py) => py,
        None => {
            ctx.note(pyscf::MISSING);
            return Ok(json!({"available": false, "mode": p.pyscf, "message": pyscf::MISSING}));
        }
    };
    let script = root.join("scripts/xcheck/pyscf_strain.py");
    let (settings, sweeps) = if p.pyscf == "smoke" {
        (vec![smoke_setting()], vec![])
    } else {
        study_plan(p)
    };
    // Finished settings of the previous run carry forward (see `pyscf` module docs).
    let cache = out.join("pyscf/cache");
    let mut carried = 0;
    if p.pyscf_reuse {
        if let Some(prev) = &ctx.previous {
            carried = pyscf::carry_cache(&prev.join("pyscf/cache"), &cache)?;
        }
    }
    let script_text = std::fs::read(&script).map_err(|e| Error::io(&script, e))?;
    let mut hits = vec![false; settings.len()];
    if p.pyscf_reuse {
        for (i, s) in settings.iter().enumerate() {
            hits[i] = pyscf::cached(&cache, &pyscf::cache_key(&pyscf::job_text(s)?, &script_text), pyscf::states(s).len()).is_some();
        }
    }
    let n_scf: usize = settings.iter().zip(&hits).filter(|(_, h)| !**h).map(|(s, _)| pyscf::states(s).len()).sum();
    let n_reused = hits.iter().filter(|h| **h).count();
    if p.pyscf == "study" {
        let est: f64 = settings.iter().zip(&hits).filter(|(_, h)| !**h).map(|(s, _)| pyscf::states(s).len() as f64 * scf_seconds_estimate(s)).sum();
        let reuse = if n_reused > 0 { format!(" ({n_reused} reused from the previous run)") } else { String::new() };
        ctx.note(&format!("PySCF study: {} settings{reuse}, {n_scf} SCF runs to do, estimated {:.0} min", settings.len(), est.max(0.0) / 60.0));
    }
    let pb = ctx.progress(n_scf as u64, "PySCF SCF runs");
    let mut rows = vec![];
    let mut errors = vec![];
    for (i, s) in settings.iter().enumerate() {
        // A failed DFT setting (SCF trouble, timeout) is reported, not fatal: the
        // cross-check is optional and the other settings still mean something.
        let c = p.pyscf_reuse.then_some(cache.as_path());
        let hit = hits[i];
        match pyscf::run_setting(&py, &script, &out.join("pyscf"), &format!("setting_{i}"), s, Duration::from_secs_f64(p.pyscf_timeout_s), c, |_, _| {
            if !hit {
                pb.inc(1)
            }
        }) {
            Ok(r) => rows.push((i, r)),
            Err(e) => {
                ctx.note(&format!("PySCF setting {i} failed: {e}"));
                errors.push(format!("setting {i} (k = {}, {}): {e}", s.kmesh, s.basis));
            }
        }
    }
    pb.finish_and_clear();
    let gpa = |x: Option<f64>| x.map(|v| v / 1e9);
    let row_json = |i: usize, r: &pyscf::DftResult| {
        let (c11, c12) = match r.bulk {
            Some(b) => (Some((b + 4.0 * r.cprime.0 / 3.0) / 1e9), Some((b - 2.0 * r.cprime.0 / 3.0) / 1e9)),
            None => (None, None),
        };
        json!({"setting": i, "element": r.setting.element, "kmesh": r.setting.kmesh, "basis": r.setting.basis,
               "ke_cutoff_hartree": r.setting.ke_cutoff_hartree, "spin_polarised": r.setting.spin_polarised,
               "Cprime_GPa": r.cprime.0 / 1e9, "Cprime_se_GPa": r.cprime.1 / 1e9, "C44_GPa": r.c44.0 / 1e9, "C44_se_GPa": r.c44.1 / 1e9,
               "B_GPa": gpa(r.bulk), "pressure_GPa": gpa(r.pressure), "C11_GPa": c11, "C12_GPa": c12,
               "symmetry_gap_meV": r.symmetry_gap_j / 1.602_176_634e-22, "moment_muB": r.moment_bohr_magneton,
               "scf_runs": r.scf_runs, "converged": r.converged, "wall_s": r.wall_s, "threads": pyscf::omp_threads(&r.setting), "reused": r.reused})
    };
    let out_rows: Vec<Value> = rows.iter().map(|(i, r)| row_json(*i, r)).collect();
    // Each sweep: its rows with differences from the sweep's last (most converged) setting.
    let by_setting = |i: usize| rows.iter().find(|(j, _)| *j == i).map(|(_, r)| r);
    let sweeps_json: Vec<Value> = sweeps
        .iter()
        .map(|sw| {
            let done: Vec<(usize, &pyscf::DftResult)> = sw.settings.iter().filter_map(|&i| by_setting(i).map(|r| (i, r))).collect();
            let reference = done.last().map(|(_, r)| (r.cprime.0, r.c44.0, r.bulk));
            let rs: Vec<Value> = done
                .iter()
                .map(|(i, r)| {
                    let mut v = row_json(*i, r);
                    if let Some((rc, r44, rb)) = reference {
                        v["dCprime_GPa"] = json!((r.cprime.0 - rc) / 1e9);
                        v["dC44_GPa"] = json!((r.c44.0 - r44) / 1e9);
                        v["dB_GPa"] = json!(r.bulk.zip(rb).map(|(a, b)| (a - b) / 1e9));
                    }
                    v
                })
                .collect();
            json!({"varied": sw.varied, "rows": rs, "complete": done.len() == sw.settings.len()})
        })
        .collect();
    let composite = composite_estimate(&sweeps, &|i| by_setting(i));
    Ok(json!({"available": true, "mode": p.pyscf, "python": py.display().to_string(), "settings": out_rows, "sweeps": sweeps_json,
              "composite": composite, "errors": errors, "reuse": p.pyscf_reuse, "reused": rows.iter().filter(|(_, r)| r.reused).count(), "carried_entries": carried}))
}

/// Additive (focal-point) estimate of the converged constants from one-factor sweeps:
/// X ≈ X(k_max; base cutoff, base basis) + Σ_sweeps [X(last) − X(base)] over the cutoff
/// and basis sweeps, for X = C′, C44, B (zero where the base is the sweep's last). It assumes the cutoff and basis errors do not
/// depend on the k-mesh (they come from the core region, the k error from the Fermi
/// surface). Standard errors of C′ and C44 add in quadrature. None unless the k-point
/// sweep and every other sweep completed.
fn composite_estimate<'a>(sweeps: &[Sweep], by_setting: &dyn Fn(usize) -> Option<&'a pyscf::DftResult>) -> Value {
    let Some(ks) = sweeps.iter().find(|s| s.varied == "k-mesh") else { return Value::Null };
    let get = |i: usize| by_setting(i);
    let Some(top) = ks.settings.last().and_then(|&i| get(i)) else { return Value::Null };
    let (mut cp, mut c44, mut b) = (top.cprime.0, top.c44.0, top.bulk);
    let (mut vcp, mut v44) = (top.cprime.1.powi(2), top.c44.1.powi(2));
    let mut parts = vec![format!("k = {}", top.setting.kmesh)];
    let mut worst = 0.0f64;
    for sw in sweeps.iter().filter(|s| s.varied != "k-mesh") {
        if sw.settings.iter().any(|&i| get(i).is_none()) {
            return Value::Null;
        }
        // The base setting of this sweep is the one the k-point sweep's settings share
        // (same cutoff and basis as the top k-point setting).
        let base = sw.settings.iter().filter_map(|&i| get(i)).find(|r| r.setting.ke_cutoff_hartree == top.setting.ke_cutoff_hartree && r.setting.basis == top.setting.basis);
        let (Some(first), Some(last)) = (base, sw.settings.last().and_then(|&i| get(i))) else { return Value::Null };
        if std::ptr::eq(first, last) {
            continue;
        }
        let rel = |d: f64, x: f64| if x != 0.0 { (d / x).abs() } else { f64::INFINITY };
        worst = worst.max(rel(last.cprime.0 - first.cprime.0, top.cprime.0)).max(rel(last.c44.0 - first.c44.0, top.c44.0));
        if let (Some(l), Some(f), Some(t)) = (last.bulk, first.bulk, top.bulk) {
            worst = worst.max(rel(l - f, t));
        }
        cp += last.cprime.0 - first.cprime.0;
        c44 += last.c44.0 - first.c44.0;
        b = match (b, last.bulk, first.bulk) {
            (Some(b), Some(l), Some(f)) => Some(b + l - f),
            _ => None,
        };
        vcp += last.cprime.1.powi(2) + first.cprime.1.powi(2);
        v44 += last.c44.1.powi(2) + first.c44.1.powi(2);
        parts.push(match sw.varied {
            "cutoff" => format!("cutoff {} → {} Ha", first.setting.ke_cutoff_hartree.unwrap_or(f64::NAN), last.setting.ke_cutoff_hartree.unwrap_or(f64::NAN)),
            _ => format!("basis {} → {}", first.setting.basis, last.setting.basis),
        });
    }
    let (c11, c12) = match b {
        Some(b) => (Some((b + 4.0 * cp / 3.0) / 1e9), Some((b - 2.0 * cp / 3.0) / 1e9)),
        None => (None, None),
    };
    json!({"Cprime_GPa": cp / 1e9, "Cprime_se_GPa": vcp.sqrt() / 1e9, "C44_GPa": c44 / 1e9, "C44_se_GPa": v44.sqrt() / 1e9,
           "B_GPa": b.map(|x| x / 1e9), "C11_GPa": c11, "C12_GPa": c12, "terms": parts.join(" + "), "corrections": parts.len() - 1,
           "largest_relative_correction": worst})
}

fn arr<'a>(v: &'a Value, k: &str) -> &'a [Value] {
    v.get(k).and_then(|x| x.as_array()).map(|a| a.as_slice()).unwrap_or(&[])
}
fn num(v: &Value, k: &str) -> f64 {
    v.get(k).and_then(|x| x.as_f64()).unwrap_or(f64::NAN)
}
fn text(v: &Value, k: &str) -> String {
    v.get(k).map(|x| x.as_str().map(str::to_owned).unwrap_or_else(|| x.to_string())).unwrap_or_default()
}

/// Largest correction of the additive estimate, relative to the value it corrects, at
/// which the estimate is still shown: beyond it the errors are plainly not additive.
const COMPOSITE_TRUST: f64 = 0.25;

/// Alers et al. (1960) Ni: (T_K, C11, C12, C44) in Pa.
pub fn read_alers(path: &Path) -> Result<Vec<(f64, [f64; 3])>> {
    let t = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = vec![];
    let mut header = false;
    for (i, l) in t.lines().enumerate() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header {
            if l != "T_K,C11_GPa,C12_GPa,C44_GPa" {
                return Err(Error::input(path, Some(i + 1), None, "expected header T_K,C11_GPa,C12_GPa,C44_GPa"));
            }
            header = true;
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 4 {
            return Err(Error::input(path, Some(i + 1), None, format!("expected 4 fields, found {}", f.len())));
        }
        let mut v = [0.0; 4];
        for (k, s) in f.iter().enumerate() {
            v[k] = s.trim().parse().map_err(|_| Error::input(path, Some(i + 1), Some(["T_K", "C11_GPa", "C12_GPa", "C44_GPa"][k]), format!("`{s}` is not a number")))?;
        }
        out.push((v[0], [v[1] * 1e9, v[2] * 1e9, v[3] * 1e9]));
    }
    Ok(out)
}

fn alers_at(a: &[(f64, [f64; 3])], t: f64) -> Option<[f64; 3]> {
    let w = a.windows(2).find(|w| w[0].0 <= t && t <= w[1].0)?;
    let s = (t - w[0].0) / (w[1].0 - w[0].0);
    Some([0, 1, 2].map(|k| w[0].1[k] + s * (w[1].1[k] - w[0].1[k])))
}

fn write_tables(v: &Value, out: &Path) -> Result<()> {
    let zk = arr(v, "zero_k");
    if !zk.is_empty() {
        let mut t = Table::new()
            .str("potential", zk.iter().map(|r| text(r, "potential")).collect())
            .str("cell", zk.iter().map(|r| text(r, "cell")).collect())
            .f64("a0_angstrom", zk.iter().map(|r| num(r, "a0_angstrom")).collect());
        for route in ["energy", "stress"] {
            for c in ["C11", "C12", "C44"] {
                t = t.f64(&format!("{c}_{route}_GPa"), zk.iter().map(|r| num(&r[route], &format!("{c}_GPa"))).collect());
                t = t.f64(&format!("{c}_{route}_se_GPa"), zk.iter().map(|r| num(&r[route], &format!("{c}_se_GPa"))).collect());
            }
        }
        t = t.f64("wall_s", zk.iter().map(|r| num(r, "wall_s")).collect());
        write_table(&out.join("zero_k"), &t)?;
    }
    if let Some(md) = v.get("md") {
        let s = arr(md, "series");
        let mut t = Table::new()
            .str("group", s.iter().map(|r| text(r, "group")).collect())
            .f64("T_K", s.iter().map(|r| num(r, "T_K")).collect())
            .i64("replicas", s.iter().map(|r| num(r, "replicas") as i64).collect());
        for c in ["C11", "C12", "C44"] {
            t = t.f64(&format!("{c}_GPa"), s.iter().map(|r| num(r, &format!("{c}_GPa"))).collect());
            t = t.f64(&format!("{c}_se_GPa"), s.iter().map(|r| num(r, &format!("{c}_se_GPa"))).collect());
        }
        t = t.f64("wall_s", s.iter().map(|r| num(r, "wall_s")).collect());
        write_table(&out.join("md_series"), &t)?;
    }
    Ok(())
}

fn write_plots(v: &Value, root: &Path, out: &Path) -> Result<()> {
    write_dft_plots(v, out)?;
    let Some(md) = v.get("md") else { return Ok(()) };
    let alers = read_alers(&root.join(ALERS_CSV))?;
    let at: Vec<f64> = alers.iter().map(|a| a.0).collect();
    let s = arr(md, "series");
    let groups: Vec<String> = {
        let mut g: Vec<String> = s.iter().map(|r| text(r, "group")).collect();
        g.dedup();
        g
    };
    let mut p36 = Plot::new("Elastic constants against temperature (cf. seed Figure 36)", "T (K)", "C (GPa)");
    let mut p37a = Plot::new("Anisotropy ratio 2C44/(C11−C12) (cf. Figure 37)", "T (K)", "A");
    let mut p37b = Plot::new("⟨100⟩ Poisson ratio C12/(C11+C12) (cf. Figure 37)", "T (K)", "ν");
    let mut p38 = Plot::new("Polycrystal Young's modulus, Voigt and Reuss (cf. Figure 38)", "T (K)", "E (GPa)");
    for (k, c) in ["C11", "C12", "C44"].iter().enumerate() {
        p36 = p36.with(Series::thin(&format!("{c} Alers 1960"), at.clone(), alers.iter().map(|a| a.1[k] / 1e9).collect()));
    }
    let derived = |c: [f64; 3]| -> Option<(f64, f64, f64, f64)> {
        let cu = Cubic::new(c[0], c[1], c[2]).ok()?;
        Some((cu.zener(), cu.poisson_100(), cu.voigt().0 / 1e9, cu.reuss().0 / 1e9))
    };
    let ad: Vec<_> = alers.iter().filter_map(|a| derived(a.1).map(|d| (a.0, d))).collect();
    p37a = p37a.with(Series::thin("Ni, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .0).collect()));
    p37b = p37b.with(Series::thin("Ni, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .1).collect()));
    p38 = p38.with(Series::thin("Voigt, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .2).collect()));
    p38 = p38.with(Series::thin("Reuss, Alers 1960", ad.iter().map(|x| x.0).collect(), ad.iter().map(|x| x.1 .3).collect()));
    for g in &groups {
        let rows: Vec<&Value> = s.iter().filter(|r| &text(r, "group") == g).collect();
        let t: Vec<f64> = rows.iter().map(|r| num(r, "T_K")).collect();
        for c in ["C11", "C12", "C44"] {
            p36 = p36.with(Series::points(&format!("{c} MD {g}"), t.clone(), rows.iter().map(|r| num(r, &format!("{c}_GPa"))).collect()));
        }
        let d: Vec<_> = rows
            .iter()
            .filter_map(|r| derived([num(r, "C11_GPa") * 1e9, num(r, "C12_GPa") * 1e9, num(r, "C44_GPa") * 1e9]).map(|d| (num(r, "T_K"), d)))
            .collect();
        let tx: Vec<f64> = d.iter().map(|x| x.0).collect();
        p37a = p37a.with(Series::points(&format!("MD {g}"), tx.clone(), d.iter().map(|x| x.1 .0).collect()));
        p37b = p37b.with(Series::points(&format!("MD {g}"), tx.clone(), d.iter().map(|x| x.1 .1).collect()));
        p38 = p38.with(Series::points(&format!("Voigt MD {g}"), tx.clone(), d.iter().map(|x| x.1 .2).collect()));
        p38 = p38.with(Series::points(&format!("Reuss MD {g}"), tx.clone(), d.iter().map(|x| x.1 .3).collect()));
    }
    p36.save(&out.join("fig36_cij_T"))?;
    p37a.save(&out.join("fig37_anisotropy_T"))?;
    p37b.save(&out.join("fig37_poisson_T"))?;
    p38.save(&out.join("fig38_young_T"))?;
    Ok(())
}

/// Figure 33 analogues: C′, C44 and B against the k-mesh and the cutoff sweeps.
fn write_dft_plots(v: &Value, out: &Path) -> Result<()> {
    for sw in arr(&v["pyscf"], "sweeps") {
        let varied = text(sw, "varied");
        let (key, label) = match varied.as_str() {
            "k-mesh" => ("kmesh", "k-points per direction"),
            "cutoff" => ("ke_cutoff_hartree", "density cutoff (Hartree)"),
            _ => continue,
        };
        let rows = arr(sw, "rows");
        if rows.len() < 2 {
            continue;
        }
        let x: Vec<f64> = rows.iter().map(|r| num(r, key)).collect();
        let mut p = Plot::new(&format!("PySCF Ni: convergence against the {varied} (cf. seed Figure 33)"), label, "C (GPa)");
        for (c, k) in [("C′", "Cprime_GPa"), ("C44", "C44_GPa"), ("B", "B_GPa")] {
            let y: Vec<f64> = rows.iter().map(|r| num(r, k)).collect();
            if y.iter().any(|y| y.is_finite()) {
                p = p.with(Series::line(c, x.clone(), y));
            }
        }
        p.save(&out.join(format!("fig33_{}", varied.replace('-', ""))))?;
    }
    Ok(())
}

/// Report blocks from `results.json` (`v`); `t_target` is the scene's temperature.
pub fn report_blocks(v: &Value, out: &Path, t_target: f64) -> Result<Vec<Block>> {
    let mut b = vec![Block::Text(
        "Cross-checks only: LAMMPS EAM/MEAM and PySCF DFT runs beside the elastic stage's DFT constants and experiment. Nothing downstream uses them.".into(),
    )];
    // Symmetry.
    b.push(Block::Heading("Symmetry (moyo)".into()));
    b.push(Block::Table {
        caption: "Space groups of the cells and the independent elastic constants they imply; below cubic, the constants are averaged over the three ⟨100⟩ directions (seed 2.2.3.1).".into(),
        header: ["cell", "atoms", "space group", "Laue class", "independent C_ij", "⟨100⟩ averaging"].map(String::from).to_vec(),
        rows: arr(v, "symmetry")
            .iter()
            .map(|r| {
                vec![text(r, "cell"), text(r, "atoms"), format!("{} ({})", text(r, "symbol"), text(r, "number")), text(r, "laue"), text(r, "n_elastic"), if r["needs_100_average"].as_bool() == Some(true) { "needed".into() } else { "not needed".into() }]
            })
            .collect(),
    });
    // SQS.
    if !arr(v, "sqs").is_empty() {
        b.push(Block::Heading("Special quasi-random structures".into()));
        b.push(Block::Table {
            caption: "Pair correlations Π_s (σ = +1 Ni, −1 Cr) of the SQS against the random-alloy value (1−2c)² and random draws; Q = Σ(Π_s − (1−2c)²)².".into(),
            header: ["atoms", "Cr atoms", "target Π", "Π SQS (shells 1..)", "Π random draws (mean)", "Q SQS", "Q random (mean)", "Q random (best)"].map(String::from).to_vec(),
            rows: arr(v, "sqs")
                .iter()
                .map(|r| {
                    let f = |k: &str| arr(r, k).iter().map(|x| fmt_sig(x.as_f64().unwrap_or(f64::NAN), 3)).collect::<Vec<_>>().join(", ");
                    vec![text(r, "atoms"), text(r, "n_cr"), fmt_sig(num(r, "pi_target"), 4), f("pi_sqs"), f("pi_random_mean"), fmt_sig(num(r, "q_sqs"), 3), fmt_sig(num(r, "q_random_mean"), 3), fmt_sig(num(r, "q_random_min"), 3)]
                })
                .collect(),
        });
    }
    // LAMMPS.
    if v["lammps"]["available"].as_bool() != Some(true) {
        b.push(Block::Warning(format!("LAMMPS runs skipped: {}", text(&v["lammps"], "message"))));
    } else if arr(v, "zero_k").is_empty() && v.get("md").is_none() {
        b.push(Block::Text("No LAMMPS runs in this scene (xcheck.potentials and xcheck.md_potentials are empty).".into()));
    } else {
        b.push(Block::Heading("0 K constants from LAMMPS".into()));
        let mut rows = vec![];
        for r in arr(v, "zero_k") {
            let pot = text(r, "potential");
            let cell = text(r, "cell");
            for (k, c) in ["C11", "C12", "C44"].iter().enumerate() {
                let e = &r["energy"];
                let val = num(e, &format!("{c}_GPa"));
                let se = num(e, &format!("{c}_se_GPa"));
                let (rf, src) = if pot == "ni99" && cell == "Ni FCC" {
                    (Some(NI99_PUBLISHED_GPA[k]), "Mishin et al. 1999 (published Ni99 value)")
                } else if cell == "Ni FCC" {
                    (Some(SEED_DFT_NI_GPA[k]), "seed Table 7 (DFT, pure Ni)")
                } else {
                    (Some([284.1, 164.1, 131.7][k]), "seed Table 7 (DFT, Ni-20Cr SQS)")
                };
                rows.push(Comparison::new(&format!("{c} {pot}, {cell}, energy route"), "GPa", val, rf, src).pm(se));
                let s = &r["stress"];
                rows.push(
                    Comparison::new(&format!("{c} {pot}, {cell}, stress route"), "GPa", num(s, &format!("{c}_GPa")), Some(val), "energy route (same potential)")
                        .pm(num(s, &format!("{c}_se_GPa"))),
                );
            }
        }
        b.push(Block::Comparisons { caption: "0 K elastic constants: energy–strain route (elastic stage's fitter) against the published/DFT values, and the stress–strain route against the energy route.".into(), rows });
        b.push(Block::Table {
            caption: "0 K constants side by side: potentials, DFT (seed Table 7) and experiment (Alers 1960, extrapolated to 0 K).".into(),
            header: ["source", "cell", "a0 (Å)", "C11 (GPa)", "C12 (GPa)", "C44 (GPa)", "ΔC11 vs expt", "ΔC12 vs expt", "ΔC44 vs expt", "wall (s)"].map(String::from).to_vec(),
            rows: {
                let ex = [261.2, 150.8, 131.7];
                let mut rows: Vec<Vec<String>> = arr(v, "zero_k")
                    .iter()
                    .map(|r| {
                        let e = &r["energy"];
                        let c = [num(e, "C11_GPa"), num(e, "C12_GPa"), num(e, "C44_GPa")];
                        vec![format!("{} ({})", text(r, "potential"), text(r, "source")), text(r, "cell"), fmt_sig(num(r, "a0_angstrom"), 5), fmt_sig(c[0], 4), fmt_sig(c[1], 4), fmt_sig(c[2], 4), fmt_sig(c[0] - ex[0], 3), fmt_sig(c[1] - ex[1], 3), fmt_sig(c[2] - ex[2], 3), fmt_sig(num(r, "wall_s"), 3)]
                    })
                    .collect();
                let d = SEED_DFT_NI_GPA;
                rows.push(vec!["DFT, seed Table 7".into(), "Ni 2×2×2".into(), "3.518".into(), fmt_sig(d[0], 4), fmt_sig(d[1], 4), fmt_sig(d[2], 4), fmt_sig(d[0] - ex[0], 3), fmt_sig(d[1] - ex[1], 3), fmt_sig(d[2] - ex[2], 3), "".into()]);
                rows.push(vec!["DFT, seed Table 7".into(), "Ni-20Cr SQS".into(), "3.523".into(), "284.1".into(), "164.1".into(), "131.7".into(), "".into(), "".into(), "".into(), "".into()]);
                rows.push(vec!["experiment, Alers 1960 (0 K)".into(), "Ni".into(), "".into(), "261.2".into(), "150.8".into(), "131.7".into(), "0".into(), "0".into(), "0".into(), "".into()]);
                rows
            },
        });
        if let Some(md) = v.get("md") {
            b.extend(md_blocks(md, out, t_target)?);
        }
    }
    // PySCF.
    let py = &v["pyscf"];
    match py["available"].as_bool() {
        None => b.push(Block::Text("PySCF check off in this scene (xcheck.pyscf = \"off\").".into())),
        Some(false) => b.push(Block::Warning(format!("PySCF check skipped: {}", text(py, "message")))),
        Some(true) => {
            b.push(Block::Heading(format!("PySCF DFT check ({})", text(py, "mode"))));
            for e in arr(py, "errors") {
                b.push(Block::Warning(format!("PySCF: {}", e.as_str().unwrap_or(""))));
            }
            let reused = num(py, "reused");
            if reused > 0.0 {
                b.push(Block::Text(format!(
                    "{reused} of {} settings were reused from an earlier run: same job (cell, strains, k-mesh, basis, cutoff, smearing, spin) and same script, by blake3 key; their wall times, marked (reused), are those measured when they ran. Set xcheck.pyscf_reuse = false to recompute every setting.",
                    arr(py, "settings").len()
                )));
            }
            let opt = |r: &Value, k: &str, d: usize| if num(r, k).is_finite() { fmt_sig(num(r, k), d) } else { "—".into() };
            let cut = |r: &Value| if num(r, "ke_cutoff_hartree").is_finite() { fmt_sig(num(r, "ke_cutoff_hartree"), 3) } else { "default".into() };
            let row = |r: &Value, with_d: bool| {
                let mut v = vec![
                    text(r, "element"),
                    format!("{0}×{0}×{0}", text(r, "kmesh")),
                    text(r, "basis"),
                    cut(r),
                    format!("{} ± {}", fmt_sig(num(r, "Cprime_GPa"), 4), fmt_sig(num(r, "Cprime_se_GPa"), 2)),
                    format!("{} ± {}", fmt_sig(num(r, "C44_GPa"), 4), fmt_sig(num(r, "C44_se_GPa"), 2)),
                    opt(r, "B_GPa", 4),
                    opt(r, "C11_GPa", 4),
                    opt(r, "C12_GPa", 4),
                    opt(r, "pressure_GPa", 3),
                ];
                if with_d {
                    v.extend([opt(r, "dCprime_GPa", 3), opt(r, "dC44_GPa", 3), opt(r, "dB_GPa", 3)]);
                }
                v.extend([fmt_sig(num(r, "symmetry_gap_meV"), 2), fmt_sig(num(r, "moment_muB"), 3), text(r, "scf_runs"), format!("{}{}", fmt_sig(num(r, "wall_s"), 3), if r["reused"].as_bool() == Some(true) { " (reused)" } else { "" })]);
                v
            };
            let head = |with_d: bool| {
                let mut h: Vec<String> = ["element", "k-mesh", "basis", "cutoff (Ha)", "C′ (GPa)", "C44 (GPa)", "B (GPa)", "C11 (GPa)", "C12 (GPa)", "P (GPa)"].map(String::from).to_vec();
                if with_d {
                    h.extend(["ΔC′ (GPa)", "ΔC44 (GPa)", "ΔB (GPa)"].map(String::from));
                }
                h.extend(["symmetry gap (meV)", "moment (μB)", "SCF runs", "wall (s)"].map(String::from));
                h
            };
            let sweeps = arr(py, "sweeps");
            if sweeps.is_empty() {
                b.push(Block::Table {
                    caption: "PBE/GTH energy–strain runs on a one-atom FCC cell: C′ (Eq. 15) and C44 (Eq. 18) from volume-conserving strains, B from E(V) at ±δ with the residual pressure P of the cell, C11 = B + 4C′/3 and C12 = B − 2C′/3, the cubic-symmetry gap |E(tetragonal ∥x) − E(∥y)| and the wall time.".into(),
                    header: head(false),
                    rows: arr(py, "settings").iter().map(|r| row(r, false)).collect(),
                });
            }
            for sw in sweeps {
                let varied = text(sw, "varied");
                b.push(Block::Table {
                    caption: format!(
                        "Convergence against the {varied} (cf. seed Figure 33), other settings at the base values: constants per setting, their difference Δ from the last (most converged) setting of this sweep, and the wall time of the setting{}.",
                        if sw["complete"].as_bool() == Some(false) { " — incomplete: a setting failed (see the warnings above)" } else { "" }
                    ),
                    header: head(true),
                    rows: arr(sw, "rows").iter().map(|r| row(r, true)).collect(),
                });
                if varied == "k-mesh" {
                    if let Some(last) = arr(sw, "rows").last() {
                        // What denser meshes would cost at the same cutoff and basis (the
                        // cost model of `scf_seconds_estimate`, 8 SCF runs per setting).
                        let mut s = smoke_setting();
                        s.basis = text(last, "basis");
                        s.ke_cutoff_hartree = Some(num(last, "ke_cutoff_hartree")).filter(|c| c.is_finite());
                        s.threads = num(last, "threads").max(1.0) as usize;
                        let runs = num(last, "scf_runs").max(1.0);
                        let k0 = num(last, "kmesh") as usize;
                        let proj: Vec<String> = [k0 + 2, k0 + 4, 12.max(k0 + 6)]
                            .iter()
                            .map(|&k| {
                                s.kmesh = k;
                                format!("{k}×{k}×{k}: {:.1} h", runs * scf_seconds_estimate(&s) / 3600.0)
                            })
                            .collect();
                        b.push(Block::Text(format!(
                            "Cost of denser k-meshes at the same cutoff and basis ({} threads, {} SCF runs per setting, from the cost model fitted to the measured runs; beyond 6×6×6 it extrapolates its memory term, so read these as orders of magnitude): {}. Metallic Ni needs about 12×12×12 or more for C′ to within a few GPa.",
                            s.threads, runs, proj.join("; ")
                        )));
                    }
                }
                let f = format!("fig33_{}.png", varied.replace('-', ""));
                if out.join(&f).is_file() {
                    b.push(Block::Image { path: PathBuf::from(f), caption: format!("C′, C44 and B against the {varied}, cf. seed Figure 33.") });
                }
            }
            if text(py, "mode") == "study" {
                let cp_seed = (SEED_DFT_NI_GPA[0] - SEED_DFT_NI_GPA[1]) / 2.0;
                let b_seed = (SEED_DFT_NI_GPA[0] + 2.0 * SEED_DFT_NI_GPA[1]) / 3.0;
                let compare = |r: &Value, caption: String| Block::Comparisons {
                    caption,
                    rows: vec![
                        Comparison::new("C11 PySCF", "GPa", num(r, "C11_GPa"), Some(SEED_DFT_NI_GPA[0]), "seed Table 7"),
                        Comparison::new("C12 PySCF", "GPa", num(r, "C12_GPa"), Some(SEED_DFT_NI_GPA[1]), "seed Table 7"),
                        Comparison::new("C44 PySCF", "GPa", num(r, "C44_GPa"), Some(SEED_DFT_NI_GPA[2]), "seed Table 7").pm(num(r, "C44_se_GPa")),
                        Comparison::new("C′ PySCF", "GPa", num(r, "Cprime_GPa"), Some(cp_seed), "seed Table 7 (C11 − C12)/2").pm(num(r, "Cprime_se_GPa")),
                        Comparison::new("B PySCF", "GPa", num(r, "B_GPa"), Some(b_seed), "seed Table 7 (C11 + 2C12)/3"),
                    ],
                };
                // The densest k-mesh as run, then the additive estimate with the cutoff and
                // basis corrections.
                let best = sweeps.iter().find(|s| text(s, "varied") == "k-mesh").and_then(|s| arr(s, "rows").last()).or_else(|| arr(py, "settings").last());
                if let Some(last) = best {
                    b.push(compare(last, format!("Densest k-mesh of the study as run ({0}×{0}×{0}, {1}, {2} Ha) against the seed's VASP values for pure Ni (Table 7).", text(last, "kmesh"), text(last, "basis"), cut(last))));
                }
                let comp = &py["composite"];
                let worst = num(comp, "largest_relative_correction");
                if comp.is_object() && num(comp, "corrections") > 0.0 && worst > COMPOSITE_TRUST {
                    // A correction as large as the value it corrects: the cutoff or basis
                    // error measured at the base k-mesh does not carry over to the densest one.
                    b.push(Block::Warning(format!(
                        "Additive estimate withheld: a correction ({}) measured at the base k-mesh is {:.0} % of the constant it would correct (limit {:.0} %), so the k-point and {} errors are not independent there and their sum means nothing (it would give C′ = {} GPa, C44 = {} GPa, B = {} GPa). Run the basis and cutoff sweeps at a denser base mesh (xcheck.pyscf_base_kmesh).",
                        text(comp, "terms"), 100.0 * worst, 100.0 * COMPOSITE_TRUST, if text(comp, "terms").contains("basis") { "basis" } else { "cutoff" },
                        fmt_sig(num(comp, "Cprime_GPa"), 3), fmt_sig(num(comp, "C44_GPa"), 3), fmt_sig(num(comp, "B_GPa"), 3)
                    )));
                } else if comp.is_object() && num(comp, "corrections") > 0.0 {
                    b.push(compare(comp, format!(
                        "Additive estimate of the converged values ({}: the cutoff and basis corrections measured at the base k-mesh, assumed independent of k) against the seed's Table 7. PySCF's Gaussian basis sets and GTH pseudopotential are not VASP's PAW set, so a residual difference of the order of the basis correction is expected.",
                        text(comp, "terms")
                    )));
                }
            } else {
                b.push(Block::Text("Smoke case (Al, coarse settings) checks the DFT energy–strain path end to end; its constants are not converged. Set xcheck.pyscf = \"study\" (or run pipeline/ni-dft-study.toml) for the Ni convergence study.".into()));
            }
        }
    }
    Ok(b)
}

fn md_blocks(md: &Value, out: &Path, t_target: f64) -> Result<Vec<Block>> {
    let mut b = vec![Block::Heading(format!("Finite temperature: NPT then NVE deformation ({})", text(md, "source")))];
    let o = &md["options"];
    b.push(Block::Text(format!(
        "Each replica: NPT at P = 0 for {} steps of {} ps, then NVE deformation from −{} to +{} strain over {} steps (engineering rate {:.2e} 1/s), uniaxial and shear, axis = replica mod 3. Adiabatic constants; standard errors over replicas.",
        text(o, "equil_steps"), text(o, "dt_ps"), text(o, "max_strain"), text(o, "max_strain"), text(o, "deform_steps"), num(md, "rate_per_s")
    )));
    let s = arr(md, "series");
    let mut rows = vec![];
    for r in s {
        let t = num(r, "T_K");
        let ex = alers_interp(t);
        for (k, c) in ["C11", "C12", "C44"].iter().enumerate() {
            rows.push(
                Comparison::new(&format!("{c} {} at {t} K", text(r, "group")), "GPa", num(r, &format!("{c}_GPa")), ex.map(|e| e[k]), "Alers et al. 1960 (Ni, experiment)")
                    .pm(num(r, &format!("{c}_se_GPa"))),
            );
        }
    }
    b.push(Block::Comparisons { caption: "MD elastic constants against experiment (Alers 1960 data end at 760 K).".into(), rows });
    // Softening: slope dC/dT of MD against Alers over the common range.
    let mut soft = vec![];
    let groups: Vec<String> = {
        let mut g: Vec<String> = s.iter().map(|r| text(r, "group")).collect();
        g.dedup();
        g
    };
    for g in &groups {
        let rr: Vec<&Value> = s.iter().filter(|r| &text(r, "group") == g).collect();
        let t: Vec<f64> = rr.iter().map(|r| num(r, "T_K")).collect();
        if t.len() < 2 {
            continue;
        }
        for c in ["C11", "C12", "C44"] {
            let y: Vec<f64> = rr.iter().map(|r| num(r, &format!("{c}_GPa"))).collect();
            let Ok(fm) = line(&t, &y, "MD softening") else { continue };
            let lo = t.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = t.iter().cloned().fold(f64::NEG_INFINITY, f64::max).min(760.0);
            let ta: Vec<f64> = (0..=20).map(|i| lo + (hi - lo) * i as f64 / 20.0).collect();
            let k = ["C11", "C12", "C44"].iter().position(|x| *x == c).unwrap_or(0);
            let ya: Vec<f64> = ta.iter().filter_map(|&x| alers_interp(x).map(|e| e[k])).collect();
            let verdict = match line(&ta[..ya.len()], &ya, "Alers softening") {
                Ok(fa) if hi > lo => {
                    let r = fm.b / fa.b;
                    let v = if (fm.b - fa.b).abs() < 2.0 * fm.se_b {
                        "agrees within 2σ".to_string()
                    } else if fa.b < 0.0 && fm.b > 2.0 * fm.se_b {
                        "stiffens with temperature (opposite sign to experiment)".to_string()
                    } else if fa.b < 0.0 && fm.b.abs() <= 2.0 * fm.se_b {
                        "no softening resolved (underestimates it)".to_string()
                    } else if r > 1.0 {
                        format!("overestimates the softening ({:.1}×)", r)
                    } else {
                        format!("underestimates the softening ({:.1}×)", r)
                    };
                    vec![g.clone(), c.to_string(), format!("{} ± {}", fmt_sig(fm.b * 1e3, 3), fmt_sig(fm.se_b * 1e3, 2)), fmt_sig(fa.b * 1e3, 3), v]
                }
                _ => vec![g.clone(), c.to_string(), format!("{} ± {}", fmt_sig(fm.b * 1e3, 3), fmt_sig(fm.se_b * 1e3, 2)), "".into(), "no experimental overlap".into()],
            };
            // From 0 K (the potential's static constant) to the lowest MD temperature,
            // against experiment over the same interval.
            let mut verdict = verdict;
            let z = md["zero_k_GPa"][g.as_str()][k].as_f64();
            let (d_md, d_ex) = match (z, alers_interp(lo), alers_interp(0.0)) {
                (Some(z), Some(e1), Some(e0)) => {
                    let (dm, de) = (y[t.iter().position(|&x| x == lo).unwrap_or(0)] - z, e1[k] - e0[k]);
                    if de < 0.0 && dm > 5.0 {
                        verdict[4] = format!("stiffens from 0 K to {lo} K (opposite sign to experiment); {}", verdict[4]);
                    }
                    (fmt_sig(dm, 3), fmt_sig(de, 3))
                }
                _ => (String::new(), String::new()),
            };
            verdict.insert(4, d_md);
            verdict.insert(5, d_ex);
            soft.push(verdict);
        }
    }
    // Lattice parameter against temperature: the state the constants are measured in.
    let arows: Vec<Vec<String>> = s
        .iter()
        .filter(|r| r.get("a_npt_angstrom").is_some())
        .map(|r| {
            let a0 = num(r, "a0_angstrom");
            let a = num(r, "a_npt_angstrom");
            vec![text(r, "group"), text(r, "T_K"), fmt_sig(a0, 5), format!("{} ± {}", fmt_sig(a, 5), fmt_sig(num(r, "a_npt_se_angstrom"), 2)), fmt_sig((a / a0 - 1.0) * 100.0, 3)]
        })
        .collect();
    if !arows.is_empty() {
        b.push(Block::Table {
            caption: "Lattice parameter of the NPT-averaged box (P = 0) the constants are measured at, against the relaxed 0 K value: the thermal expansion of each potential (experiment, Ni: +0.33 % from 0 to 300 K).".into(),
            header: ["cell", "T (K)", "a(0 K) (Å)", "a(T) (Å)", "expansion (%)"].map(String::from).to_vec(),
            rows: arows,
        });
    }
    if groups.iter().any(|g| g.contains("(ni99)")) {
        b.push(Block::Text(
            "Mishin's Ni99 stiffens with temperature in these runs (C11 ≈ 295 GPa at 300 K against 249 GPa at 0 K), and this is the potential, not the runs:              the same decks soften Foiles' Ni_u3 as expected; at 1 K they give the static constants of the same strain range; the NPT box at 300 K is expanded (a ≈ 3.533 Å), not compressed;              and a static (0 K) calculation with Ni99 already gives C11 rising with lattice expansion (≈ 250 GPa at 3.52 Å, 265 GPa at 3.533 Å, 276 GPa at 3.54 Å, while Ni_u3 falls from 233 to 218 GPa),              i.e. dC11/dP < 0, where real Ni has dC11/dP ≈ +6. Its tabulated embedding function has F″ dropping from 4.4 eV below ρ̄ = 1 to ≈ 0 at ρ̄ = 1.02 and −17 eV at 1.1,              so the thermal motion about ρ̄ = 1 adds to the anomaly. Ni99 is fitted to 0 K properties and is not usable for the temperature dependence; the Ni_u3 series is the one to compare with experiment."
                .into(),
        ));
    }
    b.push(Block::Table {
        caption: "Softening dC/dT (MPa/K) of the potential against experiment over the common temperature range, and the change from the potential's 0 K constant to the lowest MD temperature T₁ (the seed found EAM overestimates the softening of C12 and underestimates that of C11 and C44).".into(),
        header: ["cell", "constant", "MD dC/dT (MPa/K)", "Alers dC/dT (MPa/K)", "MD C(T₁) − C(0 K) (GPa)", "Alers C(T₁) − C(0 K) (GPa)", "verdict"].map(String::from).to_vec(),
        rows: soft,
    });
    // Wachtman.
    let mut wr = vec![];
    if let Some(w) = md["wachtman"].as_object() {
        for (g, cs) in w {
            for c in ["C11", "C12", "C44"] {
                let x = &cs[c];
                if let Some(e) = x.get("error") {
                    wr.push(vec![g.clone(), c.into(), "".into(), "".into(), "".into(), "".into(), e.as_str().unwrap_or("").into()]);
                } else {
                    let c0 = num(x, "C0_GPa");
                    let bb = num(x, "B_GPa_per_K");
                    let tm = num(x, "TM_K");
                    let at = c0 - bb * t_target * (-tm / t_target).exp();
                    wr.push(vec![g.clone(), c.into(), fmt_sig(c0, 4), fmt_sig(bb * 1e3, 3), fmt_sig(tm, 3), fmt_sig(at, 4), if x["tm_determined"].as_bool() == Some(true) { "".into() } else { "T_M not determined by the data".into() }]);
                }
            }
        }
    }
    b.push(Block::Table {
        caption: format!("Wachtman fits C(T) = C⁰ − B·T·exp(−T_M/T) (elastic stage's fitter, seed Eq. 20) to the MD series with the potential's 0 K constant as the T = 0 point (pure Ni), evaluated at {t_target} K; a negative B means the potential stiffens with temperature."),
        header: ["cell", "constant", "C⁰ (GPa)", "B (MPa/K)", "T_M (K)", &format!("C({t_target} K) (GPa)"), "note"].map(String::from).to_vec(),
        rows: wr,
    });
    for (f, cap) in [
        ("fig36_cij_T.png", "C11, C12, C44 from MD (points) and experiment (Alers 1960, lines), cf. seed Figure 36."),
        ("fig37_anisotropy_T.png", "Anisotropy ratio 2C44/(C11−C12), cf. seed Figure 37 (left)."),
        ("fig37_poisson_T.png", "⟨100⟩ Poisson ratio C12/(C11+C12), cf. seed Figure 37 (right)."),
        ("fig38_young_T.png", "Voigt and Reuss polycrystal Young's modulus from the MD and experimental constants, cf. seed Figure 38."),
    ] {
        if out.join(f).is_file() {
            b.push(Block::Image { path: PathBuf::from(f), caption: cap.into() });
        }
    }
    // Cost.
    b.push(Block::Table {
        caption: "Error against run time (MD): standard error of the constants per temperature against replicas (σ/√k from the measured replica spread) and wall time.".into(),
        header: ["cell", "atoms", "replicas", "steps/replica", "atom-steps", "wall per T (s)", "SE C11 (GPa)", "SE C12 (GPa)", "SE C44 (GPa)"].map(String::from).to_vec(),
        rows: arr(md, "cost")
            .iter()
            .map(|r| vec![text(r, "group"), text(r, "atoms"), text(r, "replicas"), text(r, "steps_per_replica"), text(r, "atom_steps"), fmt_sig(num(r, "wall_s_per_T"), 3), fmt_sig(num(r, "C11_se_GPa"), 3), fmt_sig(num(r, "C12_se_GPa"), 3), fmt_sig(num(r, "C44_se_GPa"), 3)])
            .collect(),
    });
    Ok(b)
}

/// Alers 1960 data embedded for the report (same numbers as data/elastic/ni_alers1960.csv,
/// read at run time for the plots): linear interpolation, GPa; `None` outside 0–760 K.
fn alers_interp(t: f64) -> Option<[f64; 3]> {
    const A: &[(f64, [f64; 3])] = &[
        (0.0, [261.2, 150.8, 131.7]),
        (100.0, [259.5, 150.7, 130.4]),
        (200.0, [255.3, 150.1, 127.0]),
        (300.0, [250.8, 150.0, 123.5]),
        (400.0, [245.4, 149.6, 119.8]),
        (500.0, [239.6, 149.0, 115.9]),
        (600.0, [232.2, 147.8, 111.8]),
        (700.0, [226.1, 147.3, 107.9]),
        (760.0, [223.2, 146.4, 105.8]),
    ];
    alers_at(A, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_params_are_valid_and_unknown_keys_refused() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        XcheckStage.configure(&s).unwrap();
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npotentials=[\"ni00\"]\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        let e = XcheckStage.configure(&s).unwrap_err().to_string();
        assert!(e.contains("xcheck.potentials[0]"), "{e}");
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\nalloy_potential=\"ni99\"\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        assert!(XcheckStage.configure(&s).unwrap_err().to_string().contains("Cr"));
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"maybe\"\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        assert!(XcheckStage.configure(&s).unwrap_err().to_string().contains("xcheck.pyscf"));
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"study\"\npyscf_bases=[]\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        assert!(XcheckStage.configure(&s).unwrap_err().to_string().contains("xcheck.pyscf_bases"));
        // A list entry out of range is named with its index.
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf_strains=[0.01, 0.5]\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        let e = XcheckStage.configure(&s).unwrap_err().to_string();
        assert!(e.contains("xcheck.pyscf_strains[1]") && e.contains("t.toml"), "{e}");
    }

    #[test]
    fn composite_adds_the_cutoff_and_basis_corrections_to_the_densest_k_mesh() {
        let set = |k: usize, cut: f64, basis: &str| Setting {
            element: "Ni".into(),
            a_angstrom: 3.52,
            kmesh: k,
            basis: basis.into(),
            pseudo: "gth-pbe".into(),
            ke_cutoff_hartree: Some(cut),
            smearing_hartree: 0.005,
            spin_polarised: true,
            strains: vec![0.01],
            bulk_strain: Some(0.01),
            threads: 1,
        };
        let res = |s: Setting, cp: f64, c44: f64, b: f64| pyscf::DftResult {
            setting: s,
            cprime: (cp * 1e9, 1e9),
            c44: (c44 * 1e9, 2e9),
            bulk: Some(b * 1e9),
            pressure: Some(0.0),
            symmetry_gap_j: 0.0,
            moment_bohr_magneton: 0.6,
            scf_runs: 8,
            wall_s: 1.0,
            converged: true,
            reused: false,
        };
        // Settings: 0 = (k2, 80 Ha, SZV) base, 1 = (k4, 80, SZV), 2 = (k2, 160, SZV), 3 = (k2, 80, DZVP).
        let rows = [
            res(set(2, 80.0, "szv"), 40.0, 100.0, 180.0),
            res(set(4, 80.0, "szv"), 50.0, 120.0, 190.0),
            res(set(2, 160.0, "szv"), 45.0, 90.0, 185.0),
            res(set(2, 80.0, "dzvp"), 38.0, 110.0, 178.0),
        ];
        let sweeps = [
            Sweep { varied: "k-mesh", settings: vec![0, 1] },
            Sweep { varied: "cutoff", settings: vec![0, 2] },
            Sweep { varied: "basis", settings: vec![0, 3] },
        ];
        let c = composite_estimate(&sweeps, &|i| rows.get(i));
        // C′ = 50 + (45 − 40) + (38 − 40) = 53; C44 = 120 − 10 + 10 = 120; B = 190 + 5 − 2 = 193.
        assert!((num(&c, "Cprime_GPa") - 53.0).abs() < 1e-9, "{c}");
        assert!((num(&c, "C44_GPa") - 120.0).abs() < 1e-9);
        assert!((num(&c, "B_GPa") - 193.0).abs() < 1e-9);
        assert!((num(&c, "C11_GPa") - (193.0 + 4.0 * 53.0 / 3.0)).abs() < 1e-9);
        assert!((num(&c, "C12_GPa") - (193.0 - 2.0 * 53.0 / 3.0)).abs() < 1e-9);
        // Five independent standard errors of 1 GPa in quadrature.
        assert!((num(&c, "Cprime_se_GPa") - 5f64.sqrt()).abs() < 1e-9);
        assert_eq!(num(&c, "corrections"), 2.0);
        // The largest correction relative to the densest k-mesh's value: |45 − 40| / 50.
        assert!((num(&c, "largest_relative_correction") - 0.1).abs() < 1e-12, "{c}");
        assert!(num(&c, "largest_relative_correction") < COMPOSITE_TRUST);
        // A basis correction larger than the value it corrects is flagged (what the Ni
        // study gives at k = 2: the minimal basis's C′ there is not even positive).
        let mut wild = rows.clone();
        wild[3].cprime.0 = 120e9;
        let c = composite_estimate(&sweeps, &|i| wild.get(i));
        assert!((num(&c, "largest_relative_correction") - 1.6).abs() < 1e-12, "{c}");
        // A failed setting leaves no estimate.
        let c = composite_estimate(&sweeps, &|i| if i == 3 { None } else { rows.get(i) });
        assert!(c.is_null());
    }

    #[test]
    fn figure33_study_varies_one_factor_at_a_time_around_the_base_setting() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"study\"\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        let p: Params = s.section("xcheck").unwrap();
        let (set, sweeps) = study_plan(&p);
        // k sweep 2,4,6,8 at (SZV, 160 Ha); cutoff sweep 80,120,160 Ha at k = 2; basis sweep
        // SZV, DZVP at (k = 2, 160 Ha). The base (k = 2, SZV, 160 Ha) is shared: 4 + 2 + 1 settings.
        assert_eq!(set.len(), 7);
        assert_eq!(sweeps.iter().map(|s| s.varied).collect::<Vec<_>>(), ["k-mesh", "cutoff", "basis"]);
        let base = sweeps[0].settings[0];
        assert_eq!(*sweeps[1].settings.last().unwrap(), base);
        assert_eq!(sweeps[2].settings[0], base);
        for sw in &sweeps {
            // exactly one parameter changes along a sweep
            for w in sw.settings.windows(2) {
                let (a, b) = (&set[w[0]], &set[w[1]]);
                let changed = [a.kmesh != b.kmesh, a.ke_cutoff_hartree != b.ke_cutoff_hartree, a.basis != b.basis];
                assert_eq!(changed.iter().filter(|c| **c).count(), 1, "{}", sw.varied);
            }
        }
        // The cost model reproduces the measured 2-core timings it was built from (±20 %).
        let mut t = set[base].clone();
        t.threads = 2;
        for (k, cut, secs) in [(1, 40.0, 6.0), (2, 40.0, 10.5), (4, 40.0, 30.0), (6, 40.0, 84.6), (2, 80.0, 29.1), (2, 120.0, 52.8), (2, 160.0, 76.0), (4, 160.0, 124.1), (6, 160.0, 597.0)] {
            t.kmesh = k;
            t.ke_cutoff_hartree = Some(cut);
            let e = scf_seconds_estimate(&t);
            assert!((e / secs - 1.0).abs() < 0.2, "k = {k}, {cut} Ha: {e} s against {secs} s");
        }
        // A base cutoff outside the sweep is refused by name.
        let s = Scene::parse("[scene]\nstages=[\"xcheck\"]\n[xcheck]\npyscf=\"study\"\npyscf_base_ke_cutoff_hartree=100.0\n", Path::new("t.toml"), root, &["xcheck"]).unwrap();
        assert!(XcheckStage.configure(&s).unwrap_err().to_string().contains("xcheck.pyscf_base_ke_cutoff_hartree"));
    }

    #[test]
    fn alers_table_matches_the_shipped_csv() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let a = read_alers(&root.join(ALERS_CSV)).unwrap();
        for t in [0.0, 300.0, 500.0, 760.0] {
            let x = alers_at(&a, t).unwrap();
            let y = alers_interp(t).unwrap();
            for k in 0..3 {
                assert!((x[k] / 1e9 - y[k]).abs() < 1e-9, "{t} {k}");
            }
        }
        assert!(alers_interp(900.0).is_none());
    }
}

/// `pyscf/__init__.py` inside the project's virtual environment, if installed there.
fn pyscf_package_marker(root: &Path) -> Option<PathBuf> {
    let lib = root.join(".venv/lib");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&lib).ok()?.flatten().map(|e| e.path()).collect();
    dirs.sort();
    dirs.into_iter()
        .map(|d| d.join("site-packages/pyscf/__init__.py"))
        .find(|p| p.is_file())
}
