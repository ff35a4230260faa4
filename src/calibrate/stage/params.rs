//! `[calibrate]` parameters: the calibration, tensor, MRV, domain and volumetric
//! settings, their defaults, the checks of a scene's values and the DEM run settings
//! they give.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::calibrate::cubic::calibration::Criterion;
use crate::calibrate::cubic::dem_run::RunConfig;
use crate::calibrate::plastic::PlasticParams;
use crate::error::Result;
use crate::pipeline::Scene;

/// `[calibrate]` parameters.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Elements of the calibration assembly.
    pub elements: usize,
    /// `least-heterogeneity` or `equal-anisotropy`.
    pub criterion: Criterion,
    /// DEM runs at most in the calibration loop.
    pub max_runs: usize,
    /// Stop when the DEM ratios are within this distance of the target.
    pub tol: f64,
    /// Steps per strain path (uniform stiffness; scaled with the stiffness contrast).
    pub steps: u64,
    /// Measurement spheres per run.
    pub spheres: usize,
    /// Initial stiffness magnitude k0, Pa/m.
    pub k0_Pa_per_m: f64,
    /// Elements of the six-path tensor and invariance runs (0 = skip them).
    pub tensor_elements: usize,
    /// Element counts of the MRV table (empty = skip).
    pub mrv_elements: Vec<usize>,
    /// Assembly seeds per MRV size at the calibration size (reproducibility, Table 9).
    pub reproducibility_seeds: usize,
    /// Mean-field samples per family for the domain plot.
    pub domain_samples: usize,
    /// DEM samples per family for the domain plot and the slices' surrogate (0 = none).
    pub domain_dem_samples: usize,
    /// Elements of the small assembly of the DEM domain samples.
    pub domain_dem_elements: usize,
    /// Literature cubic crystals.
    pub crystals: String,
    /// Also run the ⟨110⟩ extension and the imposed approach with the DEM.
    pub extensions: bool,
    /// Measure with measurement spheres (seed) or, `false`, on the whole assembly
    /// (Love–Weber over all bonds and the grip strain; less noisy on small assemblies).
    pub use_spheres: bool,
    /// Model of the MRV study: the calibrated parameters or the seed's MRV set
    /// (Z > 1, a_n = 4.31, a_s = 10, a_k = 0.355; Figure 48a).
    pub mrv_params: MrvParams,
    /// Strain paths of each MRV run: `combined` (Eq. 48, one path) or `six`.
    pub mrv_paths: MrvPaths,
    /// Relative tolerance τ of the MRV rule (all larger sizes within τ of the largest).
    pub mrv_tol: f64,
    /// Calibrate the imposed bonds with the volumetric many-body term to the target
    /// (`calibrate::cubic::term`), on the calibration assembly.
    pub volumetric: bool,
    /// Stop within this distance in (C12/C11, C44/C11) (six-path runs).
    pub volumetric_tol: f64,
    /// DEM runs at most before the confirmation run.
    pub volumetric_max_runs: usize,
    /// The plastic calibration to the tensile stage's targets (`[calibrate.plastic]`,
    /// [`crate::calibrate::plastic`]); absent: not run.
    pub plastic: Option<PlasticParams>,
}

/// Which model the MRV study measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MrvParams {
    /// The calibrated parameters.
    Calibrated,
    /// The seed's MRV parameter set (section 2.2.5.3.4).
    Seed,
}

/// Strain paths of the MRV runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MrvPaths {
    /// The combined deformation of Eq. 48 (one path; C11, C12, C44).
    Combined,
    /// The six paths of Eq. 37–42 (full tensor; six times the cost).
    Six,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            elements: 1500,
            criterion: Criterion::LeastHeterogeneity,
            max_runs: 4,
            tol: 0.01,
            steps: 1000,
            spheres: 100,
            k0_Pa_per_m: 1e14,
            tensor_elements: 1000,
            mrv_elements: vec![750, 1500, 3000],
            reproducibility_seeds: 3,
            domain_samples: 1500,
            domain_dem_samples: 12,
            domain_dem_elements: 400,
            crystals: "data/calibrate/cubic_crystals.csv".into(),
            extensions: true,
            use_spheres: true,
            mrv_params: MrvParams::Calibrated,
            mrv_paths: MrvPaths::Combined,
            mrv_tol: 0.02,
            volumetric: true,
            volumetric_tol: 0.01,
            volumetric_max_runs: 4,
            plastic: None,
        }
    }
}

/// The scene's values checked against their ranges (naming the dotted key); returns the
/// crystals file.
pub(super) fn check(scene: &Scene, p: &Params) -> Result<PathBuf> {
    let crystals = scene.input_path("calibrate.crystals", &p.crystals)?;
    scene.check_range("calibrate.elements", p.elements as f64, 100.0, 1e6, "elements")?;
    scene.check_range("calibrate.max_runs", p.max_runs as f64, 1.0, 50.0, "runs")?;
    scene.check_range("calibrate.tol", p.tol, 1e-4, 0.5, "")?;
    scene.check_range("calibrate.volumetric_tol", p.volumetric_tol, 1e-4, 0.5, "")?;
    scene.check_range("calibrate.volumetric_max_runs", p.volumetric_max_runs as f64, 1.0, 50.0, "runs")?;
    scene.check_range("calibrate.steps", p.steps as f64, 100.0, 1e6, "steps")?;
    scene.check_range("calibrate.spheres", p.spheres as f64, 1.0, 1e5, "spheres")?;
    scene.check_range("calibrate.k0_Pa_per_m", p.k0_Pa_per_m, 1e6, 1e20, "Pa/m")?;
    scene.check_range("calibrate.reproducibility_seeds", p.reproducibility_seeds as f64, 0.0, 20.0, "seeds")?;
    scene.check_range("calibrate.domain_samples", p.domain_samples as f64, 0.0, 1e6, "samples")?;
    scene.check_range("calibrate.mrv_tol", p.mrv_tol, 1e-4, 0.5, "")?;
    scene.check_range("calibrate.domain_dem_samples", p.domain_dem_samples as f64, 0.0, 1e5, "samples")?;
    if p.domain_dem_samples > 0 {
        scene.check_range("calibrate.domain_dem_elements", p.domain_dem_elements as f64, 100.0, 1e6, "elements")?;
    }
    if p.tensor_elements != 0 {
        scene.check_range("calibrate.tensor_elements", p.tensor_elements as f64, 100.0, 1e6, "elements")?;
    }
    scene.check_each("calibrate.mrv_elements", p.mrv_elements.iter().map(|&n| n as f64), 100.0, 1e6, "elements")?;
    Ok(crystals)
}

/// The DEM run settings of the calibration assembly for assembly seed `seed`.
pub(super) fn run_cfg(p: &Params, seed: u64) -> RunConfig {
    RunConfig { steps: p.steps, spheres: p.spheres, seed, use_spheres: p.use_spheres, ..RunConfig::default() }
}
