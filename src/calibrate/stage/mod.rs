//! The `calibrate` pipeline stage: target cubic constants (from `elastic`) → DEM
//! bond-stiffness parameters (seed sections 2.2.5.3.4–2.2.5.3.16).
//!
//! Steps, each written to the stage folder:
//!
//! 1. read the target C11, C12, C44 from `elastic/results.json` (`"target"`, GPa);
//! 2. mean-field nearest solution of each model family (Z > 1, Z < 1, both with the
//!    ⟨110⟩ extension) and of the imposed approach (`families.csv`);
//! 3. surrogate-corrected DEM calibration of the best family
//!    ([`super::cubic::calibration`]): error against DEM runs and wall time
//!    (`calibration_steps.csv`, `calibration_error.png`), one DEM run at the mean-field
//!    optimum of the ⟨110⟩ extension and one with the imposed 3×3 bonds at C* = target;
//!    then (`volumetric = true`) the imposed bonds with the volumetric many-body term
//!    ([`super::cubic::term`]), which reaches C12 > C44: six-path DEM runs to the
//!    target, each with its error and wall time (`volumetric_steps.csv`);
//! 4. the full tensor from six strain paths at the seed's MRV parameter set (a_n = 4.31,
//!    a_s = 10, a_k = 0.355; Eq. 49–50), its uncertainty, and the rotational-invariance
//!    test with the seed's rotation (Eq. 51–54) (`tensor.csv`, `invariance.csv`);
//! 5. the minimum-representative-volume study ([`super::cubic::mrv`]):
//!    constants against element count with wall time, normalised by the largest
//!    assembly (`mrv.csv`, `mrv.png`, Figure 48a), and reproducibility over assembly
//!    seeds at the calibration size (Table 9);
//! 6. the accessible domain: random α samples of both families with the mean-field
//!    model and with DEM runs on a small assembly (`domain_dem.csv`), the calibration
//!    runs, the region the volumetric term adds and its DEM runs, the literature
//!    crystals, the target (`domain.png`, Figures 51 and C.1);
//!    slices at fixed α_k of each family's DEM surrogate (mean field + GP discrepancy,
//!    `slices_<family>.png`, `slices.csv`, Figures 52–53) and of the calibrated family
//!    on the equal-anisotropy plane a_n = a_s (Figure 56; `slices_equal_anisotropy.png`).
//! 7. with `[calibrate.plastic]`, the plastic calibration to the tensile stage's targets
//!    (`plastic.rs`, after `results.json` is written: a grains specimen reads its crystal).
//!
//! | file | concept |
//! |---|---|
//! | `mod.rs` | the `Stage` impl: configure, `run` as its steps, `results.json` |
//! | `params.rs` | `[calibrate]` parameters, defaults and scene checks |
//! | `cubic.rs` | steps 2–3: the families' mean-field reach, the DEM calibration, the ⟨110⟩ and imposed runs |
//! | `volumetric.rs` | step 3b: the imposed bonds with the volumetric term |
//! | `tensor.rs` | step 4: the six-path tensor and its invariance |
//! | `mrv.rs` | step 5: MRV and reproducibility |
//! | `domain.rs` | step 6: the domain samples and plot, the surrogate slices |
//! | `plastic.rs` | step 7: the plastic calibration |
//! | `report.rs` | the report section |

mod cubic;
mod domain;
mod mrv;
mod params;
mod plastic;
mod report;
mod tensor;
mod volumetric;

pub use params::Params;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

use super::cubic::analytic::{OctantQuadrature, OCTANT_N};
use super::cubic::calibration::Space;
use super::cubic::domain::read_crystals;
use crate::dem::anisotropy::{AlphaBox, Cubic};
use crate::dem::tensile::TensileParams;
use crate::error::{Error, Result};
use crate::io::{read_json, write_json};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

use self::cubic::{DemCalibration, ExtRow, Families};

/// The `calibrate` stage.
pub struct CalibrateStage;

/// Read the target constants (Pa) and temperature from `elastic/results.json`.
pub fn read_target(path: &Path) -> Result<(Cubic, Option<f64>)> {
    let v: Value = read_json(path)?;
    let t = v.get("target").ok_or_else(|| Error::input(path, None, Some("target"), "missing object `target` with C11_GPa, C12_GPa, C44_GPa"))?;
    let get = |k: &str| -> Result<f64> {
        t.get(k)
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
            .ok_or_else(|| Error::input(path, None, Some(&format!("target.{k}")), "missing or not a finite number (GPa)"))
    };
    let c = Cubic { c11: get("C11_GPa")? * 1e9, c12: get("C12_GPa")? * 1e9, c44: get("C44_GPa")? * 1e9 };
    c.check_stable(&format!("{}: target", path.display()))?;
    Ok((c, t.get("T_K").and_then(Value::as_f64)))
}

/// What every step reads: the parameters, the target, the stage's seed and folder, the
/// quadrature of the calibration and the model spaces.
struct Setup {
    p: Params,
    target: Cubic,
    /// The target's (C12/C11, C44/C11).
    tr: [f64; 2],
    /// The stage's seed (the run's seed with the stage's own bits).
    seed: u64,
    out: PathBuf,
    oq: OctantQuadrature,
    bx: AlphaBox,
    /// [`cubic::spaces`]: Z > 1, Z < 1, then both with the ⟨110⟩ extension.
    spaces: [Space; 4],
}

/// The results of steps 2–6 that `results.json` gathers.
struct Steps {
    families: Families,
    dem: DemCalibration,
    extensions: Vec<ExtRow>,
    tensor: Value,
    volumetric: Value,
    mrv: Value,
    domain: Value,
}

/// The parameters of `run`: the `[calibrate]` table, and the plastic step's base model
/// that `configure` adds under `plastic_base` (absent without `[calibrate.plastic]`).
fn run_params(cfg: &Configured) -> Result<(Params, Option<TensileParams>)> {
    let mut pj = cfg.params.clone();
    let base: Option<TensileParams> = match pj.as_object_mut().and_then(|o| o.remove("plastic_base")) {
        Some(b) => Some(serde_json::from_value(b).map_err(|e| Error::stage("calibrate", e.to_string()))?),
        None => None,
    };
    let p: Params = serde_json::from_value(pj).map_err(|e| Error::stage("calibrate", e.to_string()))?;
    Ok((p, base))
}

impl Stage for CalibrateStage {
    fn name(&self) -> &'static str {
        "calibrate"
    }
    fn summary(&self) -> &'static str {
        "target cubic constants → DEM bond-stiffness parameters (mean-field guess, surrogate-corrected DEM runs, tensor, MRV)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[Dep { stage: "elastic", required: true }, Dep { stage: "tensile", required: false }, Dep { stage: "micro", required: false }]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("calibrate")?;
        let crystals = params::check(scene, &p)?;
        let mut params = normalise(&p);
        if let Some(pp) = &p.plastic {
            plastic::check(scene, pp)?;
            // the model calibrated is the dem stage's: its parameters key this stage too
            params["plastic_base"] = normalise(&plastic::base_model(scene)?);
        }
        Ok(Configured { params, inputs: vec![crystals] })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let (p, base) = run_params(cfg)?;
        let up = ctx.upstream_dir("elastic").ok_or_else(|| Error::stage("calibrate", "needs the `elastic` stage's outputs"))?;
        let (target, t_k) = read_target(&up.join("results.json"))?;
        let tr = [target.c12 / target.c11, target.c44 / target.c11];
        let crystals = read_crystals(&cfg.inputs[0])?;
        let bx = AlphaBox::seed();
        let s = Setup { p, target, tr, seed: ctx.seed ^ 0xca11_b4a7, out: ctx.out_dir.clone(), oq: OctantQuadrature::new(OCTANT_N), bx, spaces: cubic::spaces(bx) };
        let t_stage = Instant::now();

        let families = cubic::mean_field_reach(&s, ctx)?;
        let mut dem = cubic::dem_calibration(&s, &families, ctx)?;
        let extensions = cubic::extensions(&s, &families, &mut dem, ctx)?;
        let vol = volumetric::volumetric(&s, &mut dem.oracle, ctx)?;
        let tensor = tensor::tensor(&s, ctx)?;
        let final_model = dem.final_model(&s.bx)?;
        let mrv = mrv::mrv_study(&s, &final_model, &mut dem.oracle, ctx)?;
        cubic::write_calibration_steps(&s, &dem.cal)?;
        let domain = domain::domain(&s, &crystals, &dem, &vol.points, &final_model, ctx)?;

        let steps = Steps { families, dem, extensions, tensor, volumetric: vol.json, mrv, domain };
        let mut results = results_json(&s, t_k, steps, &t_stage);
        let out = &s.out;
        write_json(&out.join("results.json"), &results)?;
        // 7. the plastic calibration (reads the crystal just written for a grains specimen)
        if let (Some(pp), Some(base)) = (&s.p.plastic, &base) {
            results["plastic"] = plastic::run(pp, base, &out.join("results.json"), s.seed, out, ctx)?;
            results["wall_s"] = json!(t_stage.elapsed().as_secs_f64());
            write_json(&out.join("results.json"), &results)?;
        }
        Ok(())
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        report::report(ctx.out_dir)
    }
}

/// `results.json`: the target, the criterion, every step's results and the wall time.
fn results_json(s: &Setup, t_k: Option<f64>, st: Steps, t_stage: &Instant) -> Value {
    let (target, tr) = (&s.target, s.tr);
    json!({
        "target": {"T_K": t_k, "C11_GPa": target.c11 * 1e-9, "C12_GPa": target.c12 * 1e-9, "C44_GPa": target.c44 * 1e-9,
                    "c12_c11": tr[0], "c44_c11": tr[1], "zener": target.zener()},
        "criterion": s.p.criterion,
        "families": st.families.json(),
        "imposed_mean_field_at_target": st.families.imposed_at_target,
        "calibration": st.dem.json(s),
        "extensions": cubic::extensions_json(&st.extensions),
        "tensor": st.tensor,
        "volumetric": st.volumetric,
        "mrv": st.mrv,
        "domain": st.domain,
        "wall_s": t_stage.elapsed().as_secs_f64(),
    })
}
