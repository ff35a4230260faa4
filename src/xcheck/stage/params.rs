//! `[xcheck]` parameters: the struct with its defaults, and the checks of a scene's values.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::pipeline::Scene;
use crate::xcheck::potentials::{self, Element};

/// `[xcheck]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct Params {
    /// Pure-Ni potentials for the 0 K runs (names in `xcheck::potentials`).
    pub potentials: Vec<String>,
    /// Conventional cells per edge of the pure-Ni 0 K cell.
    pub ni_cell: usize,
    /// Potential for the Ni–Cr alloy cells.
    pub alloy_potential: String,
    /// Cr mass fraction of the alloy (0.20 = Ni-20Cr).
    pub alloy_cr_mass_fraction: f64,
    /// Alloy cell sizes (conventional cells per edge: 3 → 108 atoms, 8 → 2048 atoms).
    pub alloy_cells: Vec<usize>,
    /// SQS reverse-Monte-Carlo trial swaps per atom.
    pub sqs_sweeps: usize,
    /// Neighbour shells matched by the SQS.
    pub sqs_shells: usize,
    /// Random draws the SQS is compared with.
    pub sqs_random_draws: usize,
    /// Run the 0 K LAMMPS routes on the alloy cells.
    pub alloy_zero_k: bool,
    /// Pure-Ni potentials of the finite-temperature runs (each gives its own series).
    pub md_potentials: Vec<String>,
    /// Pure-Ni MD cell sizes (conventional cells per edge).
    pub md_cells: Vec<usize>,
    /// MD temperatures, K.
    pub md_temperatures_K: Vec<f64>,
    /// Replicas per temperature.
    pub md_replicas: usize,
    /// NPT equilibration steps.
    pub md_equil_steps: u64,
    /// Steps of each deformation.
    pub md_deform_steps: u64,
    /// Largest strain of the MD deformation.
    pub md_max_strain: f64,
    /// MD time step, ps.
    pub md_timestep_ps: f64,
    /// Also run MD on the Ni–Cr SQS and random cells (with `alloy_potential`).
    pub md_alloy: bool,
    /// Timeout of one LAMMPS run, s.
    pub lammps_timeout_s: f64,
    /// PySCF: "off", "smoke" (seconds-long Al check) or "study" (Ni k-mesh/basis study).
    pub pyscf: String,
    /// k-meshes of the PySCF study's k-point sweep (k×k×k, Γ-centred).
    pub pyscf_kmeshes: Vec<usize>,
    /// Basis sets of the PySCF study's basis sweep; the first is the base setting's.
    pub pyscf_bases: Vec<String>,
    /// Density plane-wave cutoffs of the cutoff sweep, Hartree, ascending (the last is the
    /// sweep's reference).
    pub pyscf_ke_cutoffs_hartree: Vec<f64>,
    /// Cutoff of the k-point and basis sweeps, Hartree; one of `pyscf_ke_cutoffs_hartree`.
    pub pyscf_base_ke_cutoff_hartree: f64,
    /// k-mesh of the cutoff and basis sweeps.
    pub pyscf_base_kmesh: usize,
    /// Strains of the PySCF study.
    pub pyscf_strains: Vec<f64>,
    /// Fermi smearing width of the PySCF study, Hartree.
    pub pyscf_smearing_hartree: f64,
    /// Linear hydrostatic strain δ of the E(V) states (bulk modulus, residual pressure).
    pub pyscf_bulk_strain: f64,
    /// OpenMP threads of each PySCF run (0: all cores).
    pub pyscf_threads: usize,
    /// Timeout of one PySCF setting, s.
    pub pyscf_timeout_s: f64,
    /// Reuse finished PySCF settings of the previous run whose inputs and script are
    /// unchanged (blake3 key, see `xcheck::pyscf`); false recomputes every setting.
    pub pyscf_reuse: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            potentials: vec!["ni99".into(), "ni_u3".into(), "ni_smf7".into(), "meam2nn".into()],
            ni_cell: 3,
            alloy_potential: "meam2nn".into(),
            alloy_cr_mass_fraction: 0.20,
            alloy_cells: vec![3],
            sqs_sweeps: 200,
            sqs_shells: 4,
            sqs_random_draws: 20,
            alloy_zero_k: true,
            md_potentials: vec!["ni_u3".into(), "ni99".into()],
            md_cells: vec![3],
            md_temperatures_K: vec![300.0, 500.0, 700.0, 900.0],
            md_replicas: 2,
            md_equil_steps: 2000,
            md_deform_steps: 4000,
            md_max_strain: 0.015,
            md_timestep_ps: 0.002,
            md_alloy: false,
            lammps_timeout_s: 600.0,
            pyscf: "smoke".into(),
            pyscf_kmeshes: vec![2, 4, 6, 8],
            pyscf_bases: vec!["gth-szv-molopt-sr".into(), "gth-dzvp-molopt-sr".into()],
            pyscf_ke_cutoffs_hartree: vec![80.0, 120.0, 160.0],
            pyscf_base_ke_cutoff_hartree: 160.0,
            pyscf_base_kmesh: 2,
            pyscf_strains: vec![0.01, 0.02],
            pyscf_smearing_hartree: 0.005,
            pyscf_bulk_strain: 0.01,
            pyscf_threads: 0,
            pyscf_timeout_s: 3600.0,
            pyscf_reuse: true,
        }
    }
}

/// Check the scene's values, naming the key of the first one out of range, and write
/// the names (potentials, PySCF mode) as the stage spells them (see [`crate::names`]).
pub(super) fn check(scene: &Scene, p: &mut Params) -> Result<()> {
    for (i, n) in p.potentials.iter_mut().enumerate() {
        let pot = potentials::by_name(n).map_err(|e| scene.error(&format!("xcheck.potentials[{i}]"), e.to_string()))?;
        if !pot.covers(&[Element::Ni]) {
            return Err(scene.error(&format!("xcheck.potentials[{i}]"), format!("`{n}` has no Ni")));
        }
        *n = pot.name.to_owned();
    }
    let ap = potentials::by_name(&p.alloy_potential).map_err(|e| scene.error("xcheck.alloy_potential", e.to_string()))?;
    if !ap.covers(&[Element::Ni, Element::Cr]) {
        return Err(scene.error("xcheck.alloy_potential", format!("`{}` does not cover Ni and Cr (use meam2nn)", ap.name)));
    }
    p.alloy_potential = ap.name.to_owned();
    for (i, n) in p.md_potentials.iter_mut().enumerate() {
        let pot = potentials::by_name(n).map_err(|e| scene.error(&format!("xcheck.md_potentials[{i}]"), e.to_string()))?;
        if !pot.covers(&[Element::Ni]) {
            return Err(scene.error(&format!("xcheck.md_potentials[{i}]"), format!("`{n}` has no Ni")));
        }
        *n = pot.name.to_owned();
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
    p.pyscf = crate::names::resolve("PySCF mode", &p.pyscf, &["off", "smoke", "study"])
        .map_err(|e| scene.error("xcheck.pyscf", e.to_string()))?
        .to_owned();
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

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::pipeline::{Scene, Stage};
    use crate::xcheck::XcheckStage;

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
}
