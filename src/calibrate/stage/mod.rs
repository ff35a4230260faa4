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

mod plastic;

use std::path::Path;
use std::time::Instant;

use nalgebra::Matrix6;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::cubic::analytic::{mean_field, OctantQuadrature, SphereQuadrature, ACCURATE_N, OCTANT_N};
use super::cubic::calibration::{analytic_solution, calibrate, Calibration, Criterion, Options, Space};
use super::cubic::dem_run::{generate, measure, six_paths, BondModel, DemOracle, RunConfig};
use super::cubic::domain::{contour_points, domain_plot, read_crystals, sample_analytic, sample_dem, DemSample};
use super::cubic::invariance::compare;
use super::cubic::mrv;
use super::cubic::slices::{save_png as save_slices, slices, Surrogate};
use super::cubic::surrogate::Gp;
use super::cubic::term::{calibrate as term_calibrate, invariance as term_invariance, region as term_region, TermOptions};
use super::cubic::tensor::Path as StrainPath;
use super::cubic::voigt::{rows_str, to_nested};
use crate::calibrate::plastic::PlasticParams;
use crate::dem::anisotropy::imposed;
use crate::dem::tensile::TensileParams;
use crate::dem::anisotropy::stiffness::seed_rotation_eq51;
use crate::dem::anisotropy::{AlphaBox, Cubic, Family, StiffnessModel};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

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

/// The `calibrate` stage.
pub struct CalibrateStage;

/// A CSV cell for a report table: integers as they are, other numbers to 4 significant digits.
fn cell(x: &str) -> String {
    if x.parse::<i64>().is_ok() {
        x.to_string()
    } else {
        x.parse::<f64>().map(|v| fmt_sig(v, 4)).unwrap_or_else(|_| x.to_string())
    }
}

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

fn run_cfg(p: &Params, seed: u64) -> RunConfig {
    RunConfig { steps: p.steps, spheres: p.spheres, seed, use_spheres: p.use_spheres, ..RunConfig::default() }
}

/// Mean-field ratios of the imposed approach for constants `c`.
fn imposed_ratios(c: &Cubic, q: &SphereQuadrature) -> Result<[f64; 2]> {
    imposed::k_local_shape(0.3, 0.2, c)?;
    let t = mean_field(|n| imposed::k_global_per_area(n, 1.0, c).unwrap_or_else(|_| nalgebra::Matrix3::zeros()), q);
    let cub = Cubic::symmetrise(&t);
    Ok([cub.c12 / cub.c11, cub.c44 / cub.c11])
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
        let mut params = normalise(&p);
        if let Some(pp) = &p.plastic {
            plastic::check(scene, pp)?;
            // the model calibrated is the dem stage's: its parameters key this stage too
            params["plastic_base"] = normalise(&plastic::base_model(scene)?);
        }
        Ok(Configured { params, inputs: vec![crystals] })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let mut pj = cfg.params.clone();
        let base: Option<TensileParams> = match pj.as_object_mut().and_then(|o| o.remove("plastic_base")) {
            Some(b) => Some(serde_json::from_value(b).map_err(|e| Error::stage("calibrate", e.to_string()))?),
            None => None,
        };
        let p: Params = serde_json::from_value(pj).map_err(|e| Error::stage("calibrate", e.to_string()))?;
        let up = ctx.upstream_dir("elastic").ok_or_else(|| Error::stage("calibrate", "needs the `elastic` stage's outputs"))?;
        let (target, t_k) = read_target(&up.join("results.json"))?;
        let tr = [target.c12 / target.c11, target.c44 / target.c11];
        let crystals = read_crystals(&cfg.inputs[0])?;
        let out = ctx.out_dir.clone();
        let seed = ctx.seed ^ 0xca11_b4a7;
        let oq = OctantQuadrature::new(OCTANT_N);
        let sq = SphereQuadrature::new(48);
        let bx = AlphaBox::seed();
        let t_stage = Instant::now();

        // 2. mean-field reach of every family
        let spaces = [
            Space { family: Family::ZGt1, w110: 0.0, bx },
            Space { family: Family::ZLt1, w110: 0.0, bx },
            Space { family: Family::ZGt1, w110: 0.5, bx },
            Space { family: Family::ZLt1, w110: 0.5, bx },
        ];
        let pb = ctx.progress(4, "mean-field reach");
        let mut fam_rows = Vec::new();
        for s in &spaces {
            let (al, r, d) = analytic_solution(s, p.criterion, tr, &oq);
            fam_rows.push((s.name(), bx.from_alpha(al), r, d));
            pb.inc(1);
        }
        pb.finish_and_clear();
        // imposed approach: mean-field C* that best matches (2-D search over C12*/C11*, C44*/C11*)
        let imp_f = |v: &[f64]| -> f64 {
            let c = Cubic { c11: 1.0, c12: -0.5 + 1.45 * v[0], c44: 0.02 + 2.0 * v[1] };
            imposed_ratios(&c, &sq).map(|r| (r[0] - tr[0]).powi(2) + (r[1] - tr[1]).powi(2)).unwrap_or(1e6)
        };
        let mut imp_best = (vec![0.5, 0.5], f64::INFINITY);
        for s0 in [[0.3, 0.3], [0.7, 0.3], [0.5, 0.7], [0.8, 0.6]] {
            let r = super::cubic::surrogate::nelder_mead(&imp_f, &s0, 0.15, 200);
            if r.1 < imp_best.1 {
                imp_best = r;
            }
        }
        let imp_c = Cubic { c11: 1.0, c12: -0.5 + 1.45 * imp_best.0[0], c44: 0.02 + 2.0 * imp_best.0[1] };
        let imp_r = imposed_ratios(&imp_c, &sq)?;
        let imp_target_r = imposed_ratios(&target.scaled(1.0 / target.c11), &sq)?;
        fam_rows.push(("imposed".into(), [imp_c.c12, imp_c.c44, f64::NAN], imp_r, imp_best.1.sqrt()));

        // 3. DEM calibration of the best basic family
        let best_space = if fam_rows[0].3 <= fam_rows[1].3 { spaces[0] } else { spaces[1] };
        let pb = ctx.progress(1, "generating assembly");
        let asm = generate(p.elements, seed)?;
        pb.finish_and_clear();
        let gen_report = asm.report.clone();
        let mut oracle = DemOracle { asm, cfg: run_cfg(&p, seed), six: false, log: Vec::new() };
        let pb = ctx.progress(p.max_runs as u64, "DEM calibration");
        let cal: Calibration = calibrate(&best_space, p.criterion, &target, &mut oracle, &oq, Options { tol: p.tol, max_runs: p.max_runs, k0_pa_per_m: p.k0_Pa_per_m }, |_| pb.inc(1))?;
        pb.finish_and_clear();
        let best_dem = &oracle.log[cal.best].1;
        let scale = cal.k0_pa_per_m / p.k0_Pa_per_m;
        let final_cubic = best_dem.cubic.scaled(scale);

        // extensions with the DEM
        let mut ext_rows: Vec<(String, [f64; 2], f64, f64)> = Vec::new();
        if p.extensions {
            let pb = ctx.progress(3, "⟨110⟩ and imposed DEM runs");
            let ext_space = if best_space.family == Family::ZGt1 { spaces[2] } else { spaces[3] };
            let (al, _, _) = analytic_solution(&ext_space, p.criterion, tr, &oq);
            let m = ext_space.model(al, p.k0_Pa_per_m)?;
            let r = measure(&mut oracle.asm, &BondModel::Spheroid(m), &[StrainPath::Combined], &oracle.cfg)?;
            let rr = [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11];
            ext_rows.push((ext_space.name(), rr, ((rr[0] - tr[0]).powi(2) + (rr[1] - tr[1]).powi(2)).sqrt(), r.wall_s));
            pb.inc(1);
            // imposed: C* equal to the target (scaled down to a moderate bond stiffness)
            let cstar = target.scaled(p.k0_Pa_per_m * 2e-3 / target.c11);
            match measure(&mut oracle.asm, &BondModel::Imposed(cstar, nalgebra::Matrix3::identity()), &[StrainPath::Combined], &oracle.cfg) {
                Ok(r) => {
                    let rr = [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11];
                    ext_rows.push(("imposed (C* = target)".into(), rr, ((rr[0] - tr[0]).powi(2) + (rr[1] - tr[1]).powi(2)).sqrt(), r.wall_s));
                }
                Err(e) => ctx.note(&format!("imposed-approach DEM run failed: {e}")),
            }
            // imposed: C* fitted in the mean field so that the assembly's ratios match the target
            let cfit = imp_c.scaled(p.k0_Pa_per_m * 2e-3 / imp_c.c11);
            match measure(&mut oracle.asm, &BondModel::Imposed(cfit, nalgebra::Matrix3::identity()), &[StrainPath::Combined], &oracle.cfg) {
                Ok(r) => {
                    let rr = [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11];
                    ext_rows.push(("imposed (C* fitted in the mean field)".into(), rr, ((rr[0] - tr[0]).powi(2) + (rr[1] - tr[1]).powi(2)).sqrt(), r.wall_s));
                }
                Err(e) => ctx.note(&format!("imposed-approach DEM run (fitted C*) failed: {e}")),
            }
            pb.finish_and_clear();
        }

        // 3b. the volumetric many-body term: imposed bonds plus the term, to the target
        let mut vol_json = Value::Null;
        let mut vol_points: Vec<[f64; 2]> = Vec::new();
        if p.volumetric {
            let pb = ctx.progress(p.volumetric_max_runs as u64 + 1, "volumetric term calibration");
            let opts = TermOptions { tol: p.volumetric_tol, c11_tol: 0.02, max_runs: p.volumetric_max_runs, k0_pa_per_m: p.k0_Pa_per_m, six: true };
            match term_calibrate(&mut oracle.asm, &oracle.cfg, &target, &opts, &mut |_| pb.inc(1)) {
                Ok(tc) => {
                    let st = &tc.steps;
                    vol_points = st.iter().map(|s| s.measured).collect();
                    let mut cum = 0.0;
                    write_table(
                        &out.join("volumetric_steps"),
                        &Table::new()
                            .i64("run", st.iter().map(|s| s.run as i64).collect())
                            .f64("deviatoric_a", st.iter().map(|s| s.term[0]).collect())
                            .f64("volumetric_b", st.iter().map(|s| s.term[1]).collect())
                            .f64("C11_star_GPa", st.iter().map(|s| s.k0_pa_per_m * 1e-9).collect())
                            .f64("C12_star_over_C11_star", st.iter().map(|s| s.cstar_ratios[0]).collect())
                            .f64("C44_star_over_C11_star", st.iter().map(|s| s.cstar_ratios[1]).collect())
                            .f64("predicted_C12_C11", st.iter().map(|s| s.predicted[0]).collect())
                            .f64("predicted_C44_C11", st.iter().map(|s| s.predicted[1]).collect())
                            .f64("C12_C11", st.iter().map(|s| s.measured[0]).collect())
                            .f64("se_C12_C11", st.iter().map(|s| s.measured_se[0]).collect())
                            .f64("C44_C11", st.iter().map(|s| s.measured[1]).collect())
                            .f64("se_C44_C11", st.iter().map(|s| s.measured_se[1]).collect())
                            .f64("C11_GPa", st.iter().map(|s| s.cubic_pa[0] * 1e-9).collect())
                            .f64("distance", st.iter().map(|s| s.distance).collect())
                            .f64("wall_s", st.iter().map(|s| s.wall_s).collect())
                            .f64(
                                "cumulative_wall_s",
                                st.iter()
                                    .map(|s| {
                                        cum += s.wall_s;
                                        cum
                                    })
                                    .collect(),
                            ),
                    )?;
                    // rotational invariance with the term (Eq. 51–54) on the tensor assembly
                    let mut inv_json = Value::Null;
                    if p.tensor_elements > 0 {
                        let mut asm_t = generate(p.tensor_elements, seed ^ 0x7f)?;
                        inv_json = json!(term_invariance(&mut asm_t, &run_cfg(&p, seed), &tc)?);
                    }
                    let c12_c44 = tc.reached_pa[1] - tc.reached_pa[2];
                    let c12_c44_se = (tc.reached_se_pa[1].powi(2) + tc.reached_se_pa[2].powi(2)).sqrt();
                    vol_json = json!({
                        "bond_model": "imposed", "cstar_ratios": [tc.choice.cstar[1], tc.choice.cstar[2]],
                        "C11_star_GPa": tc.k0_pa_per_m * 1e-9, "bond_mean_field_ratios": tc.choice.bond_ratios,
                        "bond_eigenvalue_margin": tc.choice.eig_margin,
                        "deviatoric": tc.term[0], "volumetric": tc.term[1], "analytic_term": tc.choice.term,
                        "C11_GPa": tc.reached_pa[0] * 1e-9, "C12_GPa": tc.reached_pa[1] * 1e-9, "C44_GPa": tc.reached_pa[2] * 1e-9,
                        "se_GPa": [tc.reached_se_pa[0] * 1e-9, tc.reached_se_pa[1] * 1e-9, tc.reached_se_pa[2] * 1e-9],
                        "ratios": st.last().map(|s| s.measured), "ratio_se": st.last().map(|s| s.measured_se),
                        "C12_minus_C44_GPa": c12_c44 * 1e-9, "C12_minus_C44_se_GPa": c12_c44_se * 1e-9,
                        "distance": tc.distance, "C11_error": tc.c11_error, "tol": p.volumetric_tol, "reached": tc.reached,
                        "refused": tc.refused,
                        "dem_runs": st.len(), "wall_s": tc.wall_s,
                        "invariance": inv_json,
                    });
                }
                Err(e) => {
                    ctx.note(&format!("volumetric term calibration failed: {e}"));
                    vol_json = json!({"error": e.to_string()});
                }
            }
            pb.finish_and_clear();
        }

        // 4. six-path tensor and invariance at the seed's MRV parameters
        let mut tensor_json = Value::Null;
        if p.tensor_elements > 0 {
            let pb = ctx.progress(2, "six-path tensor + invariance");
            let mut asm_t = generate(p.tensor_elements, seed ^ 0x7e)?;
            let m0 = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, p.k0_Pa_per_m)?;
            let r0 = measure(&mut asm_t, &BondModel::Spheroid(m0.clone()), &six_paths(), &run_cfg(&p, seed))?;
            pb.inc(1);
            let q = seed_rotation_eq51().transpose();
            let r1 = measure(&mut asm_t, &BondModel::Spheroid(m0.clone().with_orientation(q)?), &six_paths(), &run_cfg(&p, seed))?;
            pb.finish_and_clear();
            let inv = compare(&r0.c, &r1.c, &q);
            let mf = super::cubic::analytic::analytic(&m0, &SphereQuadrature::new(ACCURATE_N))?;
            let tab = |c: &Matrix6<f64>| (0..6).map(|i| (0..6).map(|j| c[(i, j)] * 1e-9).collect::<Vec<_>>()).collect::<Vec<_>>();
            let mut t = Table::new();
            for (name, c) in [("C_Eq49", &r0.c), ("C_rotated_predicted_Eq52", &inv.predicted), ("C_rotated_measured_Eq53", &inv.measured)] {
                let rows = tab(c);
                for i in 0..6 {
                    t = t.f64(&format!("{name}_row{}_GPa", i + 1), rows[i].clone());
                }
            }
            write_table(&out.join("tensor"), &t)?;
            let s = inv.summary;
            let m0 = r0.standard_error.c11.max(r0.standard_error.c12).max(r0.standard_error.c44);
            let m1 = r1.standard_error.c11.max(r1.standard_error.c12).max(r1.standard_error.c44);
            let within_se = s.delta().iter().all(|d| *d <= 5.0 * (m0 * m0 + m1 * m1).sqrt());
            tensor_json = json!({
                "params": {"family": "z-gt-1", "a_n": 4.31, "a_s": 10.0, "a_k": 0.355, "k0_Pa_per_m": p.k0_Pa_per_m},
                "elements": asm_t.report.elements, "bonds": asm_t.report.bonds, "coordination": asm_t.report.coordination,
                "C_GPa": to_nested(&r0.c, 1e-9),
                "cubic_GPa": {"C11": r0.cubic.c11 * 1e-9, "C12": r0.cubic.c12 * 1e-9, "C44": r0.cubic.c44 * 1e-9},
                "ratios": [r0.cubic.c12 / r0.cubic.c11, r0.cubic.c44 / r0.cubic.c11], "zener": r0.cubic.zener(),
                "uncertainty_GPa": {"C11": r0.uncertainty.c11 * 1e-9, "C12": r0.uncertainty.c12 * 1e-9, "C44": r0.uncertainty.c44 * 1e-9, "zero_terms_mean": r0.uncertainty.zero_terms * 1e-9, "zero_terms_max": r0.uncertainty.zero_terms_max * 1e-9},
                "standard_error_GPa": {"C11": r0.standard_error.c11 * 1e-9, "C12": r0.standard_error.c12 * 1e-9, "C44": r0.standard_error.c44 * 1e-9},
                "standard_error_ratios": r0.ratio_se,
                "residual_rel": r0.residual_rel,
                "mean_field_ratios": [mf.c12_c11, mf.c44_c11],
                "strain_noise": r0.strain_noise,
                "wall_s": r0.wall_s,
                "invariance": {
                    "rotation": "seed Eq. 51 (stiffness functions rotated by R⁻¹)",
                    "C_rotated_predicted_GPa": to_nested(&inv.predicted, 1e-9),
                    "C_rotated_measured_GPa": to_nested(&inv.measured, 1e-9),
                    "max_abs_diff_GPa": s.max_abs_diff * 1e-9, "mean_abs_diff_GPa": s.mean_abs_diff * 1e-9,
                    "back_rotated_GPa": {"C11": s.back_rotated.c11 * 1e-9, "C12": s.back_rotated.c12 * 1e-9, "C44": s.back_rotated.c44 * 1e-9},
                    "back_uncertainty_GPa": {"C11": s.back_uncertainty.c11 * 1e-9, "C12": s.back_uncertainty.c12 * 1e-9, "C44": s.back_uncertainty.c44 * 1e-9, "zero_terms_mean": s.back_uncertainty.zero_terms * 1e-9},
                    "delta_GPa": s.delta().iter().map(|d| d * 1e-9).collect::<Vec<_>>(),
                    "within_uncertainty": s.within(1.0, 0.0),
                    "k_se": 5.0,
                    "within_standard_error": within_se,
                },
            });
        }

        // 5. MRV and reproducibility (Figure 48a, Table 9)
        let final_model = best_space.model(bx.to_alpha(cal.params), cal.k0_pa_per_m)?;
        let mrv_model = match p.mrv_params {
            MrvParams::Calibrated => final_model.clone(),
            MrvParams::Seed => StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, p.k0_Pa_per_m)?,
        };
        let mrv_path = match p.mrv_paths {
            MrvPaths::Combined => vec![StrainPath::Combined],
            MrvPaths::Six => six_paths(),
        };
        let mut mrv_rows: Vec<mrv::Row> = Vec::new();
        if !p.mrv_elements.is_empty() || p.reproducibility_seeds > 1 {
            let jobs = mrv::jobs(&p.mrv_elements, seed, p.elements, p.reproducibility_seeds);
            let pb = ctx.progress(jobs.len() as u64, "MRV and reproducibility");
            for job in jobs {
                // the calibration assembly is the base-seed assembly of its size
                let reuse = job.elements == p.elements && job.seed == seed;
                let r = if reuse {
                    mrv::run_job(job, Some(&mut oracle.asm), &mrv_model, &mrv_path, &oracle.cfg)?
                } else {
                    mrv::run_job(job, None, &mrv_model, &mrv_path, &run_cfg(&p, job.seed))?
                };
                mrv_rows.push(r);
                pb.inc(1);
            }
            pb.finish_and_clear();
        }
        let mrv_norm = mrv::normalised(&mrv_rows);
        let mrv_n = mrv::mrv_size(&mrv_rows, p.mrv_tol);
        let repro = mrv::reproducibility(&mrv_rows, p.elements);
        if !mrv_rows.is_empty() {
            let norm_of = |r: &mrv::Row, k: usize| {
                if r.job.sweep {
                    mrv_norm.iter().find(|(n, _)| *n == r.job.elements).map_or(f64::NAN, |x| x.1[k])
                } else {
                    f64::NAN
                }
            };
            let rr = &mrv_rows;
            let t = Table::new()
                .i64("elements_requested", rr.iter().map(|r| r.job.elements as i64).collect())
                .i64("assembly_seed", rr.iter().map(|r| r.job.seed as i64).collect())
                .i64("size_sweep", rr.iter().map(|r| r.job.sweep as i64).collect())
                .i64("elements", rr.iter().map(|r| r.elements as i64).collect())
                .i64("bonds", rr.iter().map(|r| r.bonds as i64).collect())
                .f64("coordination", rr.iter().map(|r| r.coordination).collect())
                .f64("C11_GPa", rr.iter().map(|r| r.cubic.c11 * 1e-9).collect())
                .f64("C12_GPa", rr.iter().map(|r| r.cubic.c12 * 1e-9).collect())
                .f64("C44_GPa", rr.iter().map(|r| r.cubic.c44 * 1e-9).collect())
                .f64("se_C11_GPa", rr.iter().map(|r| r.se.c11 * 1e-9).collect())
                .f64("se_C12_GPa", rr.iter().map(|r| r.se.c12 * 1e-9).collect())
                .f64("se_C44_GPa", rr.iter().map(|r| r.se.c44 * 1e-9).collect())
                .f64("C12_C11", rr.iter().map(|r| r.ratios()[0]).collect())
                .f64("C44_C11", rr.iter().map(|r| r.ratios()[1]).collect())
                .f64("C11_over_largest", rr.iter().map(|r| norm_of(r, 0)).collect())
                .f64("C12_over_largest", rr.iter().map(|r| norm_of(r, 1)).collect())
                .f64("C44_over_largest", rr.iter().map(|r| norm_of(r, 2)).collect())
                .f64("generation_s", rr.iter().map(|r| r.generation_s).collect())
                .f64("loading_s", rr.iter().map(|r| r.loading_s).collect());
            write_table(&out.join("mrv"), &t)?;
        }
        if mrv_norm.len() >= 2 {
            let xs: Vec<f64> = mrv_norm.iter().map(|x| x.0 as f64).collect();
            let mut pl = Plot::new("Constants against assembly size (Figure 48a)", "elements", "C / C(largest assembly)");
            for (k, name) in ["C11", "C12", "C44"].iter().enumerate() {
                pl = pl.with(Series::line(name, xs.clone(), mrv_norm.iter().map(|x| x.1[k]).collect()));
            }
            let (x0, x1) = (xs[0], xs[xs.len() - 1]);
            pl = pl
                .with(Series::thin(&format!("±{} % (MRV tolerance)", p.mrv_tol * 100.0), vec![x0, x1], vec![1.0 + p.mrv_tol, 1.0 + p.mrv_tol]))
                .with(Series::thin("", vec![x0, x1], vec![1.0 - p.mrv_tol, 1.0 - p.mrv_tol]));
            pl.save(&out.join("mrv"))?;
        }
        let cub_json = |c: &Cubic| json!({"C11": c.c11 * 1e-9, "C12": c.c12 * 1e-9, "C44": c.c44 * 1e-9});
        let mrv_json = json!({
            "params": {"family": mrv_model.family.name(), "a_n": mrv_model.a_n, "a_s": mrv_model.a_s, "a_k": mrv_model.a_k, "source": p.mrv_params},
            "paths": p.mrv_paths, "tol": p.mrv_tol, "mrv_elements": mrv_n,
            "rows": mrv_rows.len(),
            "largest_elements": mrv_norm.last().map(|x| x.0),
            "total_wall_s": mrv_rows.iter().map(|r| r.wall_s()).sum::<f64>(),
            "reproducibility": repro.as_ref().map(|r| json!({
                "elements": r.elements, "seeds": r.seeds, "ratios": r.ratios,
                "mean_GPa": cub_json(&r.mean), "sd_GPa": cub_json(&r.sd), "spread_GPa": cub_json(&r.spread), "mean_se_GPa": cub_json(&r.mean_se),
                "ratio_mean": r.ratio_mean, "ratio_sd": r.ratio_sd, "ratio_spread": r.ratio_spread, "mean_ratio_se": r.mean_ratio_se,
            })),
        });

        // calibration steps table and plot
        let st = &cal.steps;
        write_table(
            &out.join("calibration_steps"),
            &Table::new()
                .i64("run", st.iter().map(|s| s.run as i64).collect())
                .f64("a_n", st.iter().map(|s| s.params[0]).collect())
                .f64("a_s", st.iter().map(|s| s.params[1]).collect())
                .f64("a_k", st.iter().map(|s| s.params[2]).collect())
                .f64("predicted_C12_C11", st.iter().map(|s| s.predicted[0]).collect())
                .f64("predicted_C44_C11", st.iter().map(|s| s.predicted[1]).collect())
                .f64("predicted_sd_C12_C11", st.iter().map(|s| s.predicted_sd[0]).collect())
                .f64("predicted_sd_C44_C11", st.iter().map(|s| s.predicted_sd[1]).collect())
                .f64("dem_C12_C11", st.iter().map(|s| s.measured[0]).collect())
                .f64("dem_C44_C11", st.iter().map(|s| s.measured[1]).collect())
                .f64("error", st.iter().map(|s| s.error).collect())
                .f64("wall_s", st.iter().map(|s| s.wall_s).collect()),
        )?;
        Plot::new("Calibration error against DEM runs", "DEM runs", "distance from target in (C12/C11, C44/C11)")
            .with(Series::line("surrogate-corrected DEM", st.iter().map(|s| (s.run + 1) as f64).collect(), st.iter().map(|s| s.error).collect()))
            .with(Series::thin("tolerance", vec![1.0, st.len().max(2) as f64], vec![p.tol, p.tol]))
            .save(&out.join("calibration_error"))?;

        // 6. domain (Figure 51 / C.1): mean-field and DEM random sampling, the calibration runs
        let t_dom = Instant::now();
        let pb = ctx.progress(3, "domain maps");
        let mut clouds = Vec::new();
        if p.domain_samples > 0 {
            for s in &spaces[..2] {
                let pts = sample_analytic(s, p.domain_samples, seed ^ 0xd0, &OctantQuadrature::new(32), true);
                clouds.push((format!("mean field {}", s.name()), pts.iter().map(|x| x.1).collect::<Vec<_>>()));
            }
        }
        let mut dem_samples: Vec<(Space, Vec<DemSample>)> = Vec::new();
        let mut dem_refused: Vec<String> = Vec::new();
        if p.domain_dem_samples > 0 {
            let asm_d = generate(p.domain_dem_elements, seed ^ 0xd3)?;
            // whole-assembly measurement: measurement spheres are too noisy on a few hundred elements
            let cfg_d = RunConfig { steps: p.steps, use_spheres: false, spheres: 1, seed, ..RunConfig::default() };
            for (k, s) in spaces[..2].iter().enumerate() {
                let (ok, refused) = sample_dem(s, p.domain_dem_samples, seed ^ (0xd4 + k as u64), &asm_d, &cfg_d, p.k0_Pa_per_m);
                clouds.push((format!("DEM {} ({} elements)", s.name(), asm_d.report.elements), ok.iter().map(|x| x.ratios).collect()));
                dem_refused.extend(refused.into_iter().map(|e| format!("{}: {e}", s.name())));
                dem_samples.push((*s, ok));
            }
        }
        pb.inc(1);
        clouds.push(("DEM calibration runs".into(), oracle.log.iter().map(|(_, r)| [r.cubic.c12 / r.cubic.c11, r.cubic.c44 / r.cubic.c11]).collect()));
        if p.volumetric {
            clouds.push(("imposed bonds + term (mean field)".into(), term_region(seed ^ 0x51)));
            clouds.push(("DEM runs with the term".into(), vol_points.clone()));
        }
        domain_plot(&out.join("domain"), "Accessible domain (Figure 51 / C.1)", &clouds, &crystals, Some(("target".into(), tr)))?;
        if !dem_samples.is_empty() {
            let ds: Vec<(&Space, &DemSample)> = dem_samples.iter().flat_map(|(s, v)| v.iter().map(move |x| (s, x))).collect();
            write_table(
                &out.join("domain_dem"),
                &Table::new()
                    .str("family", ds.iter().map(|(s, _)| s.name()).collect())
                    .f64("alpha_n", ds.iter().map(|(_, x)| x.alpha[0]).collect())
                    .f64("alpha_s", ds.iter().map(|(_, x)| x.alpha[1]).collect())
                    .f64("alpha_k", ds.iter().map(|(_, x)| x.alpha[2]).collect())
                    .f64("C12_C11", ds.iter().map(|(_, x)| x.ratios[0]).collect())
                    .f64("C44_C11", ds.iter().map(|(_, x)| x.ratios[1]).collect())
                    .f64("se_C12_C11", ds.iter().map(|(_, x)| x.ratio_se[0]).collect())
                    .f64("se_C44_C11", ds.iter().map(|(_, x)| x.ratio_se[1]).collect())
                    .i64("flagged", ds.iter().map(|(_, x)| x.flagged as i64).collect())
                    .f64("loading_wall_s", ds.iter().map(|(_, x)| x.wall_s).collect()),
            )?;
        }
        pb.inc(1);
        // slices of the DEM surrogate of each family (Figures 52–53)
        let ak_slices = [0.25, 0.5, 0.75];
        let mut slice_json = Vec::new();
        let mut slice_rows: Vec<(String, f64, f64, f64, [f64; 5])> = Vec::new();
        for s in &spaces[..2] {
            let mut data: Vec<([f64; 3], [f64; 2])> = Vec::new();
            let mut se = Vec::new();
            if let Some((_, v)) = dem_samples.iter().find(|(sp, _)| sp == s) {
                data.extend(v.iter().map(|x| (x.alpha, x.ratios)));
                se.extend(v.iter().map(|x| 0.5 * (x.ratio_se[0] + x.ratio_se[1])));
            }
            if *s == best_space {
                data.extend(cal.steps.iter().map(|st| (st.alpha, st.measured)));
            }
            let noise = if se.is_empty() { 5e-3 } else { (se.iter().sum::<f64>() / se.len() as f64).max(2e-3) };
            let sur = Surrogate::fit(*s, &data, noise, OctantQuadrature::new(24))?;
            let sl = slices(&sur, &ak_slices, 30);
            let name = s.name();
            save_slices(
                &out.join(format!("slices_{name}")),
                &format!("{name}: DEM surrogate (mean field + GP discrepancy from {} DEM runs) at fixed α_k", sur.samples),
                &sl,
            )?;
            let sd_max = sl.iter().flat_map(|x| x.values.iter().map(|v| v[3].max(v[4]))).filter(|v| v.is_finite()).fold(0.0, f64::max);
            slice_json.push(json!({"family": name, "dem_samples": sur.samples, "alpha_k": ak_slices, "noise_sd": noise, "max_sd": sd_max}));
            for x in &sl {
                for i in 0..=x.n {
                    for j in 0..=x.n {
                        slice_rows.push((name.to_string(), i as f64 / x.n as f64, j as f64 / x.n as f64, x.alpha_k, x.values[i * (x.n + 1) + j]));
                    }
                }
            }
        }
        write_table(
            &out.join("slices"),
            &Table::new()
                .str("family", slice_rows.iter().map(|r| r.0.clone()).collect())
                .f64("alpha_n", slice_rows.iter().map(|r| r.1).collect())
                .f64("alpha_s", slice_rows.iter().map(|r| r.2).collect())
                .f64("alpha_k", slice_rows.iter().map(|r| r.3).collect())
                .f64("C12_C11", slice_rows.iter().map(|r| r.4[0]).collect())
                .f64("C44_C11", slice_rows.iter().map(|r| r.4[1]).collect())
                .f64("zener", slice_rows.iter().map(|r| r.4[2]).collect())
                .f64("sd_C12_C11", slice_rows.iter().map(|r| r.4[3]).collect())
                .f64("sd_C44_C11", slice_rows.iter().map(|r| r.4[4]).collect()),
        )?;
        pb.inc(1);
        let domain_s = t_dom.elapsed().as_secs_f64();
        // surrogate on the a_n = a_s plane: mean field + GP discrepancy from the DEM runs
        let xs: Vec<[f64; 3]> = cal.steps.iter().map(|s| s.alpha).collect();
        let d12: Vec<f64> = cal.steps.iter().map(|s| s.measured[0] - super::cubic::analytic::ratios_fast(&best_space.model(s.alpha, 1.0).unwrap_or_else(|_| final_model.clone()), &oq)[0]).collect();
        let d44: Vec<f64> = cal.steps.iter().map(|s| s.measured[1] - super::cubic::analytic::ratios_fast(&best_space.model(s.alpha, 1.0).unwrap_or_else(|_| final_model.clone()), &oq)[1]).collect();
        let g12 = Gp::fit(&xs, &d12, 5e-3, 0.01)?;
        let g44 = Gp::fit(&xs, &d44, 5e-3, 0.01)?;
        let oq24 = OctantQuadrature::new(24);
        let sur = |u: f64, v: f64, which: usize| -> f64 {
            let al = [u, u, v];
            let Ok(m) = best_space.model(al, 1.0) else { return f64::NAN };
            let r = super::cubic::analytic::ratios_fast(&m, &oq24);
            if which == 0 {
                r[0] + g12.predict(&al).0
            } else {
                r[1] + g44.predict(&al).0
            }
        };
        let mut sp = Plot::new(
            &format!("Surrogate on the a_n = a_s plane ({})", best_space.name()),
            "α_n = α_s (Eq. 36)",
            "α_k (Eq. 36)",
        );
        sp.x_range = Some((0.0, 1.0));
        sp.y_range = Some((0.0, 1.0));
        for (which, name, levels) in [(0usize, "C12/C11", [0.15, 0.25, 0.35, 0.45]), (1, "C44/C11", [0.3, 0.4, 0.5, 0.6])] {
            for lv in levels {
                let (x, y) = contour_points(&|u, v| sur(u, v, which), lv, 40);
                if !x.is_empty() {
                    sp = sp.with(Series::points(&format!("{name} = {lv}"), x, y));
                }
            }
        }
        sp = sp.with(Series::points("DEM runs", xs.iter().map(|a| 0.5 * (a[0] + a[1])).collect(), xs.iter().map(|a| a[2]).collect()));
        sp.save(&out.join("slices_equal_anisotropy"))?;
        pb.finish_and_clear();

        let fm = cal.final_measurement.clone();
        let results = json!({
            "target": {"T_K": t_k, "C11_GPa": target.c11 * 1e-9, "C12_GPa": target.c12 * 1e-9, "C44_GPa": target.c44 * 1e-9,
                        "c12_c11": tr[0], "c44_c11": tr[1], "zener": target.zener()},
            "criterion": p.criterion,
            "families": fam_rows.iter().map(|(n, a, r, d)| json!({"space": n, "params": a.iter().map(|x| if x.is_finite() { json!(x) } else { json!(null) }).collect::<Vec<_>>(), "mean_field_ratios": r, "distance": d})).collect::<Vec<_>>(),
            "imposed_mean_field_at_target": imp_target_r,
            "calibration": {
                "space": cal.space, "reachable": cal.reachable, "tol": p.tol,
                "a_n": cal.params[0], "a_s": cal.params[1], "a_k": cal.params[2], "k0_Pa_per_m": cal.k0_pa_per_m,
                "analytic_first_guess": bx.from_alpha(cal.analytic_alpha), "analytic_distance": cal.analytic_error,
                "dem_ratios": st[cal.best].measured, "distance": st[cal.best].error, "surrogate_sd": cal.final_sd,
                "dem_ratio_se": [best_dem.ratio_se[0], best_dem.ratio_se[1]],
                "C11_GPa": final_cubic.c11 * 1e-9, "C12_GPa": final_cubic.c12 * 1e-9, "C44_GPa": final_cubic.c44 * 1e-9,
                "zener": final_cubic.zener(),
                "uncertainty_GPa": best_dem.uncertainty.c11 * scale * 1e-9,
                "strain_noise": fm.as_ref().and_then(|m| m.strain_noise),
                "flags": fm.as_ref().map(|m| m.flags.clone()).unwrap_or_default(),
                "dem_runs": st.len(), "wall_s": st.last().map(|s| s.wall_s),
                "assembly": {"elements": gen_report.elements, "bonds": gen_report.bonds, "coordination": gen_report.coordination, "generation_s": gen_report.wall_s},
            },
            "extensions": ext_rows.iter().map(|(n, r, d, w)| json!({"space": n, "dem_ratios": r, "distance": d, "wall_s": w})).collect::<Vec<_>>(),
            "tensor": tensor_json,
            "volumetric": vol_json,
            "mrv": mrv_json,
            "domain": {
                "dem_samples": dem_samples.iter().map(|(s, v)| json!({"family": s.name(), "ran": v.len(), "flagged": v.iter().filter(|x| x.flagged).count(),
                    "loading_wall_s": v.iter().map(|x| x.wall_s).sum::<f64>()})).collect::<Vec<_>>(),
                "dem_elements": p.domain_dem_elements, "refused": dem_refused, "wall_s": domain_s,
                "slices": slice_json,
            },
            "wall_s": t_stage.elapsed().as_secs_f64(),
        });
        let mut results = results;
        write_json(&out.join("results.json"), &results)?;
        // 7. the plastic calibration (reads the crystal just written for a grains specimen)
        if let (Some(pp), Some(base)) = (&p.plastic, &base) {
            results["plastic"] = plastic::run(pp, base, &out.join("results.json"), seed, &out, ctx)?;
            results["wall_s"] = json!(t_stage.elapsed().as_secs_f64());
            write_json(&out.join("results.json"), &results)?;
        }
        Ok(())
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        let dir = ctx.out_dir;
        let r: Value = read_json(&dir.join("results.json"))?;
        let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
        let mut b = Vec::new();
        let t = &r["target"];
        let c = &r["calibration"];
        b.push(Block::Text(format!(
            "Target (elastic stage, {} K): C11 = {} GPa, C12 = {} GPa, C44 = {} GPa; C12/C11 = {}, C44/C11 = {}, Zener ratio {}. \
             Calibrated family {}, criterion {}: a_n = {}, a_s = {}, a_k = {}, k0 = {} Pa/m after {} DEM runs ({} s).",
            fmt_sig(f(&t["T_K"]), 4),
            fmt_sig(f(&t["C11_GPa"]), 4),
            fmt_sig(f(&t["C12_GPa"]), 4),
            fmt_sig(f(&t["C44_GPa"]), 4),
            fmt_sig(f(&t["c12_c11"]), 3),
            fmt_sig(f(&t["c44_c11"]), 3),
            fmt_sig(f(&t["zener"]), 3),
            c["space"].as_str().unwrap_or("?"),
            r["criterion"].as_str().unwrap_or("?"),
            fmt_sig(f(&c["a_n"]), 3),
            fmt_sig(f(&c["a_s"]), 3),
            fmt_sig(f(&c["a_k"]), 3),
            fmt_sig(f(&c["k0_Pa_per_m"]), 3),
            c["dem_runs"],
            fmt_sig(f(&c["wall_s"]), 3),
        )));
        if c["reachable"] == Value::Bool(false) {
            b.push(Block::Warning(format!(
                "The target lies outside what the {} family reaches: the nearest DEM point is (C12/C11, C44/C11) = ({}, {}), \
                 {} from the target (tolerance {}). The mean-field model cannot give C12 > C44 (Appendix D); the table of \
                 families below gives each family's nearest point.",
                c["space"].as_str().unwrap_or("?"),
                fmt_sig(f(&c["dem_ratios"][0]), 3),
                fmt_sig(f(&c["dem_ratios"][1]), 3),
                fmt_sig(f(&c["distance"]), 3),
                fmt_sig(f(&c["tol"]), 2),
            )));
        }
        for fl in c["flags"].as_array().into_iter().flatten() {
            b.push(Block::Warning(fl.as_str().unwrap_or("").to_string()));
        }
        let sd = &c["surrogate_sd"];
        b.push(Block::Comparisons {
            caption: "Calibrated DEM constants against the target".into(),
            rows: vec![
                Comparison::new("C11", "GPa", f(&c["C11_GPa"]), Some(f(&t["C11_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
                Comparison::new("C12", "GPa", f(&c["C12_GPa"]), Some(f(&t["C12_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
                Comparison::new("C44", "GPa", f(&c["C44_GPa"]), Some(f(&t["C44_GPa"])), "elastic stage target").pm(f(&c["uncertainty_GPa"])),
                Comparison::new("C12/C11", "", f(&c["dem_ratios"][0]), Some(f(&t["c12_c11"])), "elastic stage target").pm(f(&sd[0])),
                Comparison::new("C44/C11", "", f(&c["dem_ratios"][1]), Some(f(&t["c44_c11"])), "elastic stage target").pm(f(&sd[1])),
                Comparison::new("Zener ratio", "", f(&c["zener"]), Some(f(&t["zener"])), "elastic stage target"),
            ],
        });
        let mut rows = Vec::new();
        for fam in r["families"].as_array().into_iter().flatten() {
            let pr = fam["params"].as_array().cloned().unwrap_or_default();
            let ps = pr.iter().map(|v| v.as_f64().map(|x| fmt_sig(x, 3)).unwrap_or("—".into())).collect::<Vec<_>>().join(", ");
            rows.push(vec![
                format!("{} (mean field)", fam["space"].as_str().unwrap_or("?")),
                ps,
                fmt_sig(f(&fam["mean_field_ratios"][0]), 3),
                fmt_sig(f(&fam["mean_field_ratios"][1]), 3),
                fmt_sig(f(&fam["distance"]), 3),
            ]);
        }
        for e in r["extensions"].as_array().into_iter().flatten() {
            rows.push(vec![
                format!("{} (DEM)", e["space"].as_str().unwrap_or("?")),
                "—".into(),
                fmt_sig(f(&e["dem_ratios"][0]), 3),
                fmt_sig(f(&e["dem_ratios"][1]), 3),
                fmt_sig(f(&e["distance"]), 3),
            ]);
        }
        rows.push(vec![
            format!("{} (DEM, calibrated)", c["space"].as_str().unwrap_or("?")),
            format!("{}, {}, {}", fmt_sig(f(&c["a_n"]), 3), fmt_sig(f(&c["a_s"]), 3), fmt_sig(f(&c["a_k"]), 3)),
            fmt_sig(f(&c["dem_ratios"][0]), 3),
            fmt_sig(f(&c["dem_ratios"][1]), 3),
            fmt_sig(f(&c["distance"]), 3),
        ]);
        b.push(Block::Table {
            caption: "How close each model gets to the target (params: a_n, a_s, a_k; imposed: C12*/C11*, C44*/C11*)".into(),
            header: vec!["model".into(), "params".into(), "C12/C11".into(), "C44/C11".into(), "distance".into()],
            rows,
        });
        b.push(Block::Image { path: "calibration_error.png".into(), caption: "Distance from the target against the number of DEM runs".into() });
        if let Ok(csv) = std::fs::read_to_string(dir.join("calibration_steps.csv")) {
            let mut lines = csv.lines();
            let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
            let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(cell).collect()).collect();
            b.push(Block::Table { caption: "Calibration: error against DEM runs and wall time".into(), header, rows });
        }
        let vj = &r["volumetric"];
        if !vj.is_null() {
            b.push(Block::Heading("With the volumetric many-body term".into()));
            if let Some(e) = vj["error"].as_str() {
                b.push(Block::Warning(format!("The calibration with the volumetric term failed: {e}")));
            } else {
                let se = &vj["se_GPa"];
                let rse = &vj["ratio_se"];
                b.push(Block::Text(format!(
                    "Bond model: the imposed approach (Eq. 22–25) with C12*/C11* = {}, C44*/C11* = {}, C11* = {} GPa (mean field \
                     alone: C12/C11 = {}, C44/C11 = {}), plus the volumetric term with deviatoric a = {} and volumetric b = {} \
                     (mean-field inverse: a = {}, b = {}). Confirmed by six strain paths on the calibration assembly: \
                     C12 − C44 = {} ± {} GPa (block standard error), distance {} from the target (tolerance {}) after {} DEM runs \
                     in {} s.",
                    fmt_sig(f(&vj["cstar_ratios"][0]), 3),
                    fmt_sig(f(&vj["cstar_ratios"][1]), 3),
                    fmt_sig(f(&vj["C11_star_GPa"]), 4),
                    fmt_sig(f(&vj["bond_mean_field_ratios"][0]), 3),
                    fmt_sig(f(&vj["bond_mean_field_ratios"][1]), 3),
                    fmt_sig(f(&vj["deviatoric"]), 3),
                    fmt_sig(f(&vj["volumetric"]), 3),
                    fmt_sig(f(&vj["analytic_term"][0]), 3),
                    fmt_sig(f(&vj["analytic_term"][1]), 3),
                    fmt_sig(f(&vj["C12_minus_C44_GPa"]), 3),
                    fmt_sig(f(&vj["C12_minus_C44_se_GPa"]), 2),
                    fmt_sig(f(&vj["distance"]), 3),
                    fmt_sig(f(&vj["tol"]), 2),
                    vj["dem_runs"],
                    fmt_sig(f(&vj["wall_s"]), 3),
                )));
                if vj["reached"] == Value::Bool(false) {
                    b.push(Block::Warning(format!(
                        "The volumetric calibration ended {} from the target ratios (tolerance {}), C11 error {} %.{}",
                        fmt_sig(f(&vj["distance"]), 3),
                        fmt_sig(f(&vj["tol"]), 2),
                        fmt_sig(100.0 * f(&vj["C11_error"]), 3),
                        vj["refused"].as_str().map(|r| format!(" {r}")).unwrap_or_default()
                    )));
                }
                b.push(Block::Comparisons {
                    caption: "DEM constants with the volumetric term against the target (± block standard error)".into(),
                    rows: vec![
                        Comparison::new("C11 (imposed bonds + volumetric term)", "GPa", f(&vj["C11_GPa"]), Some(f(&t["C11_GPa"])), "elastic stage target; within 2 %").pm(f(&se[0])).within(0.02),
                        Comparison::new("C12 (imposed bonds + volumetric term)", "GPa", f(&vj["C12_GPa"]), Some(f(&t["C12_GPa"])), "elastic stage target; within 2 %").pm(f(&se[1])).within(0.02),
                        Comparison::new("C44 (imposed bonds + volumetric term)", "GPa", f(&vj["C44_GPa"]), Some(f(&t["C44_GPa"])), "elastic stage target; within 2 %").pm(f(&se[2])).within(0.02),
                        Comparison::new("C12/C11", "", f(&vj["ratios"][0]), Some(f(&t["c12_c11"])), "elastic stage target").pm(f(&rse[0])),
                        Comparison::new("C44/C11", "", f(&vj["ratios"][1]), Some(f(&t["c44_c11"])), "elastic stage target").pm(f(&rse[1])),
                    ],
                });
                let iv = &vj["invariance"];
                if !iv.is_null() {
                    let d = &iv["delta_GPa"];
                    let l = &iv["limit_3se_GPa"];
                    let txt = format!(
                        "Rotational invariance with the term (seed Eq. 51–54, {} elements): the tensor measured with the crystal \
                         rotated, rotated back, differs from the unrotated one by ΔC11 = {}, ΔC12 = {}, ΔC44 = {} GPa against \
                         three standard errors of the difference {}, {}, {} GPa.",
                        iv["elements"],
                        fmt_sig(f(&d[0]), 2), fmt_sig(f(&d[1]), 2), fmt_sig(f(&d[2]), 2),
                        fmt_sig(f(&l[0]), 2), fmt_sig(f(&l[1]), 2), fmt_sig(f(&l[2]), 2),
                    );
                    b.push(if iv["within_3se"] == Value::Bool(true) { Block::Text(txt) } else { Block::Warning(txt) });
                }
                if let Ok(csv) = std::fs::read_to_string(dir.join("volumetric_steps.csv")) {
                    let mut lines = csv.lines();
                    let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
                    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(cell).collect()).collect();
                    b.push(Block::Table {
                        caption: "Volumetric calibration: each DEM run (six paths), its error and wall time; the last row is the confirmation at the scaled C11*".into(),
                        header,
                        rows,
                    });
                }
            }
        }
        let tj = &r["tensor"];
        if !tj.is_null() {
            b.push(Block::Heading("Full stiffness tensor and rotational invariance".into()));
            let cm: Vec<f64> = tj["C_GPa"].as_array().into_iter().flatten().flat_map(|row| row.as_array().cloned().unwrap_or_default()).map(|v| f(&v)).collect();
            if cm.len() == 36 {
                let m = Matrix6::from_row_slice(&cm);
                b.push(Block::Table {
                    caption: format!(
                        "DEM tensor (GPa) from six strain paths at the seed's MRV parameters (a_n = 4.31, a_s = 10, a_k = 0.355; {} elements, coordination {})",
                        tj["elements"],
                        fmt_sig(f(&tj["coordination"]), 3)
                    ),
                    header: (1..=6).map(|j| format!("j={j}")).collect(),
                    rows: rows_str(&m, 1.0, 2),
                });
            }
            let u = &tj["uncertainty_GPa"];
            let ratio = |k: &str| f(&tj["cubic_GPa"][k]) / f(&tj["cubic_GPa"]["C11"]);
            b.push(Block::Comparisons {
                caption: "Six-path tensor against the seed's Eq. 50 (ratios; the seed's assembly has 30,700 elements and coordination 7.7)".into(),
                rows: vec![
                    Comparison::new("C12/C11", "", ratio("C12"), Some(30.6 / 76.0), "seed Eq. 50").pm(f(&u["C12"]) / f(&tj["cubic_GPa"]["C11"])),
                    Comparison::new("C44/C11", "", ratio("C44"), Some(28.6 / 76.0), "seed Eq. 50").pm(f(&u["C44"]) / f(&tj["cubic_GPa"]["C11"])),
                    Comparison::new("Zener ratio", "", f(&tj["zener"]), Some(2.0 * 28.6 / (76.0 - 30.6)), "seed Eq. 50"),
                    Comparison::new("mean-field C12/C11", "", f(&tj["mean_field_ratios"][0]), Some(ratio("C12")), "this DEM tensor"),
                    Comparison::new("mean-field C44/C11", "", f(&tj["mean_field_ratios"][1]), Some(ratio("C44")), "this DEM tensor"),
                    Comparison::new("mean |vanishing terms| / C11", "", f(&u["zero_terms_mean"]) / f(&tj["cubic_GPa"]["C11"]), Some(0.15 / 76.0), "seed §2.2.5.3.9"),
                ],
            });
            let iv = &tj["invariance"];
            b.push(Block::Text(format!(
                "Invariance (seed Eq. 51 rotation, stiffness functions rotated by R⁻¹): the measured rotated tensor differs from the \
                 rotated unrotated tensor by at most {} GPa (mean {} GPa); rotated back and symmetrised, C11, C12, C44 differ from the \
                 unrotated ones by {}, {}, {} GPa, against uncertainties of {}, {}, {} GPa (seed: 0.1, 0.2, 0.2 GPa of 76 GPa). {}",
                fmt_sig(f(&iv["max_abs_diff_GPa"]), 3),
                fmt_sig(f(&iv["mean_abs_diff_GPa"]), 3),
                fmt_sig(f(&iv["delta_GPa"][0]), 2),
                fmt_sig(f(&iv["delta_GPa"][1]), 2),
                fmt_sig(f(&iv["delta_GPa"][2]), 2),
                fmt_sig(f(&iv["back_uncertainty_GPa"]["C11"]), 2),
                fmt_sig(f(&iv["back_uncertainty_GPa"]["C12"]), 2),
                fmt_sig(f(&iv["back_uncertainty_GPa"]["C44"]), 2),
                if iv["within_uncertainty"] == Value::Bool(true) { "Within the uncertainty metrics." } else { "Not within the uncertainty metrics." }
            )));
            if !iv["within_standard_error"].is_null() {
                b.push(Block::Text(if iv["within_standard_error"] == Value::Bool(true) {
                    "Against the statistical error of the two runs (block standard errors, 5 × the combined se of the largest constant) the rotated tensor agrees: rotational invariance holds within the packing's statistical error.".to_string()
                } else {
                    "The differences exceed 5 combined block standard errors of the two runs: rotational invariance is not shown at this assembly size.".to_string()
                }));
            }
        }
        let mj = &r["mrv"];
        if let Ok(csv) = std::fs::read_to_string(dir.join("mrv.csv")) {
            b.push(Block::Heading("Minimum representative volume and reproducibility".into()));
            let mut lines = csv.lines();
            let header: Vec<String> = lines.next().unwrap_or("").split(',').map(String::from).collect();
            let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(cell).collect()).collect();
            let pr = &mj["params"];
            b.push(Block::Table {
                caption: format!(
                    "Constants against element count (Figure 48a) with the generation and loading wall time of each assembly (the error-against-run-time table; \
                     {} parameters a_n = {}, a_s = {}, a_k = {}, {} path; se = block standard error; size_sweep 0 = extra seeds of Table 9)",
                    pr["source"].as_str().unwrap_or("?"),
                    fmt_sig(f(&pr["a_n"]), 3),
                    fmt_sig(f(&pr["a_s"]), 3),
                    fmt_sig(f(&pr["a_k"]), 3),
                    mj["paths"].as_str().unwrap_or("?"),
                ),
                header,
                rows,
            });
            b.push(Block::Text(match mj["mrv_elements"].as_u64() {
                Some(n) => format!(
                    "MRV: from {n} elements on, C11, C12 and C44 stay within {} % of the largest assembly ({} elements); the whole study took {} s.",
                    fmt_sig(100.0 * f(&mj["tol"]), 2),
                    mj["largest_elements"],
                    fmt_sig(f(&mj["total_wall_s"]), 3)
                ),
                None => format!(
                    "No MRV among these sizes: the constants of the smaller assemblies are not within {} % of the largest ({} elements); the study took {} s.",
                    fmt_sig(100.0 * f(&mj["tol"]), 2),
                    mj["largest_elements"],
                    fmt_sig(f(&mj["total_wall_s"]), 3)
                ),
            }));
            if dir.join("mrv.png").exists() {
                b.push(Block::Image { path: "mrv.png".into(), caption: "Constants normalised by those of the largest assembly against element count (Figure 48a)".into() });
            }
        }
        let rp = &mj["reproducibility"];
        if !rp.is_null() {
            let seeds = rp["seeds"].as_array().cloned().unwrap_or_default();
            let ratios = rp["ratios"].as_array().cloned().unwrap_or_default();
            let mut header = vec!["value".to_string()];
            header.extend(seeds.iter().map(|s| format!("seed {s}")));
            header.extend(["mean".into(), "sd".into(), "spread".into(), "block se of one run".into()]);
            let mut rows = Vec::new();
            for (k, name) in ["C12/C11", "C44/C11"].iter().enumerate() {
                let mut row = vec![name.to_string()];
                row.extend(ratios.iter().map(|v| fmt_sig(f(&v[k]), 3)));
                row.extend([f(&rp["ratio_mean"][k]), f(&rp["ratio_sd"][k]), f(&rp["ratio_spread"][k]), f(&rp["mean_ratio_se"][k])].iter().map(|x| fmt_sig(*x, 2)));
                rows.push(row);
            }
            for name in ["C11", "C12", "C44"] {
                let mut row = vec![format!("{name} (GPa)")];
                row.extend(seeds.iter().map(|_| "".to_string()));
                row.extend([f(&rp["mean_GPa"][name]), f(&rp["sd_GPa"][name]), f(&rp["spread_GPa"][name]), f(&rp["mean_se_GPa"][name])].iter().map(|x| fmt_sig(*x, 3)));
                rows.push(row);
            }
            b.push(Block::Table { caption: format!("Reproducibility over assembly seeds at {} elements (Table 9)", rp["elements"]), header, rows });
            b.push(Block::Comparisons {
                caption: "Seed-to-seed spread (max − min) of the ratios against the seed's Table 9 (30,700 elements, spread ≤ 0.01)".into(),
                rows: vec![
                    Comparison::new("C12/C11 spread", "", f(&rp["ratio_spread"][0]), Some(0.01), "seed Table 9"),
                    Comparison::new("C44/C11 spread", "", f(&rp["ratio_spread"][1]), Some(0.01), "seed Table 9"),
                ],
            });
        }
        b.push(Block::Heading("Accessible domain and maps".into()));
        b.push(Block::Image {
            path: "domain.png".into(),
            caption: format!(
                "Accessible domain (Figure 51 / C.1): random uniform samples of the α-space with the mean-field model and with DEM runs ({} elements, combined path, whole-assembly measurement), the calibration's DEM runs, the region the volumetric term adds to imposed bonds (mean field, |a| ≤ 0.3, 0 ≤ b ≤ 2: it crosses the Cauchy line C12 = C44) with its DEM runs, literature crystals (Simmons & Wang 1971) and the target",
                r["domain"]["dem_elements"]
            ),
        });
        let dm = &r["domain"];
        for fam in dm["dem_samples"].as_array().into_iter().flatten() {
            if fam["flagged"].as_u64().unwrap_or(0) > 0 {
                b.push(Block::Warning(format!(
                    "{} of {} DEM domain samples of {} have too few stiff bonds for their assembly (needle-like stiffness, seed §2.2.5.3.14).",
                    fam["flagged"], fam["ran"], fam["family"].as_str().unwrap_or("?")
                )));
            }
        }
        let refused = dm["refused"].as_array().map_or(0, |v| v.len());
        if refused > 0 {
            b.push(Block::Warning(format!("{refused} DEM domain samples were refused (stiffness contrast beyond the step budget or unstable constants); see results.json.")));
        }
        for sl in dm["slices"].as_array().into_iter().flatten() {
            let name = sl["family"].as_str().unwrap_or("?");
            if dir.join(format!("slices_{name}.png")).exists() {
                b.push(Block::Image {
                    path: format!("slices_{name}.png").into(),
                    caption: format!(
                        "Slices of C12/C11, C44/C11 and the Zener ratio over (α_n, α_s) at α_k = 0.25, 0.5, 0.75 (Figures 52–53), {name}: mean field corrected by the Gaussian-process discrepancy of {} DEM runs (largest surrogate sd on the slices {})",
                        sl["dem_samples"],
                        fmt_sig(f(&sl["max_sd"]), 2)
                    ),
                });
            }
        }
        b.push(Block::Image { path: "slices_equal_anisotropy.png".into(), caption: "Contours of the DEM surrogate (mean field + Gaussian-process discrepancy) on the a_n = a_s plane (Figure 56)".into() });
        if r["plastic"].is_object() {
            b.extend(plastic::report(&r["plastic"]));
        }
        Ok(b)
    }
}
