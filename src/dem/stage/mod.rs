//! The `dem` pipeline stage: generate the scene's assembly and run the isotropic
//! elastic checks of seed §2.2.4 (Figures 39–43, 48b).
//!
//! 1. Generate the assembly (§2.2.4.2); its coordination against g_max (Fig. 48b).
//! 2. Scale the bond modulus so that the assembly's Young's modulus matches the
//!    `tensile` stage's `targets.E_GPa` when that stage is in the scene (E is linear in
//!    the bond stiffness), else use `bond_modulus_GPa`.
//! 3. Uniaxial tension and compression (lateral faces free): E, ν, and the
//!    tension–compression symmetry (Fig. 40–41, 43); the inertial numbers
//!    (quasi-static < 10⁻³). Linearity in the bond stiffness: E(2k)/E(k) from two runs
//!    at one physical loading — the tension test's strain rate (1/s) and the doubled
//!    assembly's automatic time step (s, below both critical steps) — read at the end
//!    of loading. (At a rate set per step the ratio is 2 by dimensional invariance,
//!    Δt ∝ 1/√k, whatever the rate; at one rate and step it is 2 only when both runs
//!    are quasi-static.)
//! 4. A small benchmark (ns per bond-step against N).
//!
//! Outputs: `results.json`, `coordination.{csv,parquet,png,svg}`,
//! `stress_strain.{csv,parquet,png,svg}`, `series_tension.{csv,parquet}`,
//! `bench.{csv,parquet,png,svg}`, and the assembly as `assembly.vtu` (ParaView),
//! `assembly.data` (LAMMPS data with bonds) and `assembly.dump` (OVITO).

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::assembly::{Assembly, AssemblyParams};
use super::tensile::{self as dogbone, analysis::TensileSummary, TensileParams};
use super::{bench, isotropic, output};
use crate::calibrate::cubic::polycrystal as pcx;

pub mod polycrystal;
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

/// `[dem]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct Params {
    /// Elements placed.
    pub elements: usize,
    /// Target void fraction (seed 0.40).
    pub void_fraction: f64,
    /// Bonding gap cutoff g_max/R̄ (seed MRV 0.17).
    pub gap_max_rel: f64,
    /// Mean element radius, m (mass-scaled elements).
    pub mean_radius_m: f64,
    /// Element density, kg/m³ (Nimonic 75: 8370).
    pub density_kg_m3: f64,
    /// Bond modulus E_b (kₙ = E_b/(Rᵢ + Rⱼ)), GPa, used without a tensile target.
    pub bond_modulus_GPa: f64,
    /// Bond kₛ/kₙ.
    pub ks_over_kn: f64,
    /// Axial strain of the elastic tests.
    pub strain: f64,
    /// Loading steps of each elastic test.
    pub load_steps: u64,
    /// Holding (relaxation) steps after loading.
    pub hold_steps: u64,
    /// Radius-growth steps of the packing.
    pub growth_steps: u64,
    /// Largest number of relaxation steps of the packing.
    pub max_relax_steps: u64,
    /// Floater removal before bonding (§2.2.4.3): least touching neighbours (0 = off).
    pub floater_min_contacts: u32,
    /// Locked-in force reduction before bonding (§2.2.4.3): threshold on an element's
    /// mean contact force relative to the assembly mean (0 = off).
    pub locked_in_force_rel: f64,
    /// Element counts of the benchmark (empty: none).
    pub bench_elements: Vec<usize>,
    /// Timed steps per benchmark point.
    pub bench_steps: u64,
    /// The dog-bone tensile test to failure (`[dem.tensile]`, seed §2.2.6–2.2.7): its
    /// `preset` (`table13`, the default, or `table11`) with the table's other keys set
    /// ([`TensileParams::from_table`]); absent: not run.
    pub tensile: Option<toml::Table>,
    /// Element counts of further dog-bone runs of the `[dem.tensile]` model (calibrated,
    /// when the scene calibrates it): the seed's Table 16 sizes (806, 4,394, 15,512,
    /// 35,878). Empty: none.
    pub tensile_sizes: Vec<usize>,
    /// Packing seeds of further runs at `[dem.tensile]`'s size (the seed's Table 17:
    /// three more seeds). Empty: none.
    pub tensile_seeds: Vec<u64>,
    /// The polycrystal (`[dem.polycrystal]`, [`polycrystal::PolyParams`]): the micro
    /// stage's grains with the calibrate stage's crystal; absent: not run.
    pub polycrystal: Option<toml::Table>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            elements: 2000,
            void_fraction: 0.40,
            gap_max_rel: 0.17,
            mean_radius_m: 1e-3,
            density_kg_m3: 8370.0,
            bond_modulus_GPa: 200.0,
            ks_over_kn: 0.2,
            strain: 1e-4,
            load_steps: 1500,
            hold_steps: 1000,
            growth_steps: 3000,
            max_relax_steps: 4000,
            floater_min_contacts: 0,
            locked_in_force_rel: 0.0,
            bench_elements: vec![5000, 20000],
            bench_steps: 100,
            tensile: None,
            tensile_sizes: vec![],
            tensile_seeds: vec![],
            polycrystal: None,
        }
    }
}

/// The `dem` stage.
pub struct DemStage;

const SEED_NU: (f64, f64) = (0.18, 0.25);
const SEED_COORD: f64 = 7.7;

fn tensile_target(dir: &Path) -> Result<Option<f64>> {
    let p = dir.join("results.json");
    if !p.is_file() {
        return Ok(None);
    }
    let v: serde_json::Value = read_json(&p)?;
    match v.get("targets").and_then(|t| t.get("E_GPa")) {
        None => Ok(None),
        Some(x) => match x.as_f64() {
            Some(e) if e > 0.0 && e.is_finite() => Ok(Some(e)),
            _ => Err(Error::input(&p, None, Some("targets.E_GPa"), format!("expected a positive number, got {x}"))),
        },
    }
}

impl Stage for DemStage {
    fn name(&self) -> &'static str {
        "dem"
    }
    fn summary(&self) -> &'static str {
        "bonded-particle DEM: assembly generation, isotropic elastic checks, benchmark"
    }
    fn deps(&self) -> &'static [Dep] {
        &[Dep { stage: "tensile", required: false }, Dep { stage: "micro", required: false }, Dep { stage: "calibrate", required: false }]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("dem")?;
        scene.check_range("dem.elements", p.elements as f64, 50.0, 5e6, "elements")?;
        scene.check_range("dem.void_fraction", p.void_fraction, 0.3, 0.6, "")?;
        scene.check_range("dem.gap_max_rel", p.gap_max_rel, 0.0, 1.0, "× R̄")?;
        scene.check_range("dem.mean_radius_m", p.mean_radius_m, 1e-9, 10.0, "m")?;
        scene.check_range("dem.density_kg_m3", p.density_kg_m3, 1.0, 1e6, "kg/m³")?;
        scene.check_range("dem.bond_modulus_GPa", p.bond_modulus_GPa, 1e-9, 1e4, "GPa")?;
        scene.check_range("dem.ks_over_kn", p.ks_over_kn, 0.0, 10.0, "")?;
        scene.check_range("dem.strain", p.strain, 1e-7, 1e-2, "")?;
        scene.check_range("dem.load_steps", p.load_steps as f64, 10.0, 1e8, "steps")?;
        scene.check_range("dem.floater_min_contacts", p.floater_min_contacts as f64, 0.0, 12.0, "contacts")?;
        scene.check_range("dem.locked_in_force_rel", p.locked_in_force_rel, 0.0, 100.0, "× mean contact force")?;
        for &n in &p.bench_elements {
            scene.check_range("dem.bench_elements", n as f64, 32.0, 1e7, "elements")?;
        }
        if let Some(t) = &p.tensile {
            let t = TensileParams::from_table(t).map_err(|e| Error::scene(&scene.file, "dem.tensile", e.to_string()))?;
            scene.check_range("dem.tensile.elements", t.elements as f64, 200.0, 5e6, "elements")?;
        }
        scene.check_each("dem.tensile_sizes", p.tensile_sizes.iter().map(|&n| n as f64), 200.0, 5e6, "elements")?;
        if p.tensile.is_none() && !(p.tensile_sizes.is_empty() && p.tensile_seeds.is_empty()) {
            return Err(Error::scene(&scene.file, "dem.tensile_sizes", "tensile_sizes and tensile_seeds need a [dem.tensile] table (the model they run)"));
        }
        if let Some(t) = &p.polycrystal {
            let pp = polycrystal::PolyParams::from_table(t, &scene.file)?;
            if !scene.has_stage("calibrate") {
                return Err(Error::scene(&scene.file, "dem.polycrystal", "needs the calibrate stage in [scene].stages (the crystal in every grain)"));
            }
            if pp.tensile && p.tensile.is_none() {
                return Err(Error::scene(&scene.file, "dem.polycrystal.tensile", "needs a [dem.tensile] table (the dog-bone run with grains)"));
            }
        }
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }

    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone()).map_err(|e| Error::stage("dem", e.to_string()))?;
        let out = ctx.out_dir.clone();
        let mut warnings: Vec<String> = vec![];
        // 1. Generation.
        let ap = AssemblyParams {
            elements: p.elements,
            mean_radius_m: p.mean_radius_m,
            void_fraction: p.void_fraction,
            density_kg_m3: p.density_kg_m3,
            gap_max_rel: p.gap_max_rel,
            bond_modulus_Pa: p.bond_modulus_GPa * 1e9,
            ks_over_kn: p.ks_over_kn,
            growth_steps: p.growth_steps,
            max_relax_steps: p.max_relax_steps,
            floater_min_contacts: p.floater_min_contacts,
            locked_in_force_rel: p.locked_in_force_rel,
            ..AssemblyParams::default()
        };
        let pb = ctx.progress(100, "generating assembly");
        let mut asm = Assembly::generate(&ap, ctx.seed ^ 0xd3e0_0001, |f| pb.set_position((100.0 * f) as u64))?;
        pb.finish_and_clear();
        let r = asm.report.clone();
        let (gs, zs): (Vec<f64>, Vec<f64>) = r.coordination_curve.iter().cloned().unzip();
        write_table(&out.join("coordination"), &Table::new().f64("gap_max_rel", gs.clone()).f64("coordination", zs.clone()))?;
        Plot::new("Coordination against the gap cutoff (Fig. 48b)", "g_max / R̄", "coordination number")
            .with(Series::line("this assembly", gs, zs))
            .with(Series::points("seed MRV (0.17 R̄, 7.7)", vec![0.17], vec![SEED_COORD]))
            .save(&out.join("coordination"))?;
        // 2. Bond modulus from the tensile target.
        let target = match ctx.upstream_dir("tensile") {
            Some(d) => tensile_target(d)?,
            None => None,
        };
        let t_tests = Instant::now();
        let pb = ctx.progress(6, "elastic checks");
        let mut scale = 1.0;
        let mut tension = isotropic::uniaxial(&asm, 2, p.strain, p.load_steps, p.hold_steps)?;
        if let Some(e_target) = target {
            scale = e_target * 1e9 / tension.e_pa;
            for b in 0..asm.sim.bonds.len() {
                asm.sim.bonds.kn[b] *= scale;
                asm.sim.bonds.ks[b] *= scale;
            }
            tension = isotropic::uniaxial(&asm, 2, p.strain, p.load_steps, p.hold_steps)?;
        }
        pb.inc(1);
        let compression = isotropic::uniaxial(&asm, 2, -p.strain, p.load_steps, p.hold_steps)?;
        pb.inc(1);
        let lateral = isotropic::uniaxial(&asm, 0, p.strain, p.load_steps, p.hold_steps)?;
        pb.inc(1);
        let mut stiff = asm.clone();
        for b in 0..stiff.sim.bonds.len() {
            stiff.sim.bonds.kn[b] *= 2.0;
            stiff.sim.bonds.ks[b] *= 2.0;
        }
        let (rate, dt) = {
            let mut s = asm.sim.clone();
            let rate = p.strain / (p.load_steps as f64 * s.update_dt()?);
            let mut s = stiff.sim.clone();
            (rate, s.update_dt()?)
        };
        let single = isotropic::uniaxial_timed(&asm, 2, p.strain, rate, dt, 0)?;
        pb.inc(1);
        let doubled = isotropic::uniaxial_timed(&stiff, 2, p.strain, rate, dt, 0)?;
        pb.finish_and_clear();
        let tests_s = t_tests.elapsed().as_secs_f64();
        for (name, t) in [("tension", &tension), ("compression", &compression)] {
            if t.inertial_number > 1e-3 {
                warnings.push(format!(
                    "{name} test: inertial number {:.2e} above 10⁻³ (not quasi-static, §2.2.4.2): use more load_steps",
                    t.inertial_number
                ));
            }
        }
        let e_ratio_doubled = doubled.e_pa / single.e_pa;
        if (e_ratio_doubled - 2.0).abs() > 0.01 {
            warnings.push(format!(
                "E(2·k_bond)/E(k_bond) = {e_ratio_doubled:.4} at one strain rate ({rate:.3e} /s) and Δt ({dt:.3e} s): \
                 off 2 by more than 0.5 %, the loading is not quasi-static: use more load_steps"
            ));
        }
        let nu_mean = (tension.nu + compression.nu) / 2.0;
        if nu_mean < SEED_NU.0 || nu_mean > SEED_NU.1 {
            warnings.push(format!("Poisson ratio {nu_mean:.3} outside the seed's 0.18–0.25 band (§2.2.4.4)"));
        }
        let curve = |t: &isotropic::Uniaxial| -> (Vec<f64>, Vec<f64>) { t.curve.iter().map(|&(e, s)| (e, s / 1e6)).unzip() };
        let (te, ts) = curve(&tension);
        let (ce, cs) = curve(&compression);
        write_table(
            &out.join("stress_strain"),
            &Table::new()
                .str("test", te.iter().map(|_| "tension".to_string()).chain(ce.iter().map(|_| "compression".to_string())).collect())
                .f64("strain_zz", te.iter().chain(&ce).cloned().collect())
                .f64("stress_zz_MPa", ts.iter().chain(&cs).cloned().collect()),
        )?;
        Plot::new("Uniaxial tension and compression (Fig. 43)", "strain ε_zz", "stress σ_zz (MPa)")
            .with(Series::line("tension", te, ts))
            .with(Series::line("compression", ce, cs))
            .save(&out.join("stress_strain"))?;
        // Snapshot outputs.
        output::write_vtu(&out.join("assembly.vtu"), &asm.sim)?;
        output::write_lammps_data(&out.join("assembly.data"), &asm.sim, asm.lo, asm.hi)?;
        output::write_lammps_dump(&out.join("assembly.dump"), &asm.sim, asm.lo, asm.hi)?;
        // Short recorded run (time series).
        {
            let mut sim = asm.sim.clone();
            sim.update_dt()?;
            let rate = p.strain / (p.load_steps as f64 * sim.dt());
            sim.set_loading(super::loading::uniaxial(2, rate), asm.centre(), asm.axial_grips(2, true))?;
            let mut series = output::Series::default();
            let every = (p.load_steps / 50).max(1);
            sim.run_with(p.load_steps, every, |s| {
                series.record(s, &s.grip_strain(), &s.stress(), 0);
                Ok(())
            })?;
            series.write(&out.join("series_tension"))?;
        }
        // 4. Benchmark.
        let mut bench_rows: Vec<bench::BenchResult> = vec![];
        if !p.bench_elements.is_empty() {
            let pb = ctx.progress(p.bench_elements.len() as u64, "benchmark");
            for &n in &p.bench_elements {
                let (mut sim, _) = bench::lattice(n, ctx.seed)?;
                bench_rows.push(bench::run(&mut sim, p.bench_steps, 10)?);
                pb.inc(1);
            }
            pb.finish_and_clear();
            let ns: Vec<f64> = bench_rows.iter().map(|b| b.elements as f64).collect();
            let ms: Vec<f64> = bench_rows.iter().map(|b| 1e3 / b.steps_per_s).collect();
            write_table(
                &out.join("bench"),
                &Table::new()
                    .i64("elements", bench_rows.iter().map(|b| b.elements as i64).collect())
                    .i64("bonds", bench_rows.iter().map(|b| b.bonds as i64).collect())
                    .i64("threads", bench_rows.iter().map(|b| b.threads as i64).collect())
                    .f64("ms_per_step", ms.clone())
                    .f64("ns_per_bond_step", bench_rows.iter().map(|b| b.ns_per_bond_step).collect()),
            )?;
            Plot::new(&format!("Step time against size ({} threads)", ctx.threads), "elements", "ms per step")
                .with(Series::line("matpipe dem bench", ns, ms))
                .save(&out.join("bench"))?;
        }
        // 5. The dog-bone tensile test.
        let tp = p.tensile.as_ref().map(TensileParams::from_table).transpose()?;
        let (tensile, iso_curve) = match &tp {
            Some(tp) => {
                let (mut v, c) = run_tensile(tp, &out, ctx)?;
                if !(p.tensile_sizes.is_empty() && p.tensile_seeds.is_empty()) {
                    v["variants"] = run_variants(tp, &p.tensile_sizes, &p.tensile_seeds, &out, ctx)?;
                }
                (Some(v), Some(c))
            }
            None => (None, None),
        };
        // 6. The polycrystal.
        let poly = match &p.polycrystal {
            Some(t) => {
                let file = ctx.scene.file.clone();
                Some(polycrystal::run(t, &file, tp.as_ref().zip(iso_curve.as_ref()), &out, ctx)?)
            }
            None => None,
        };
        let res = serde_json::json!({
            "tensile": tensile,
            "polycrystal": poly,
            "assembly": {
                "elements": r.elements, "bonds": r.bonds, "coordination": r.coordination,
                "void_fraction": r.void_fraction, "floaters_removed": r.floaters_removed,
                "packing_steps": r.packing_steps, "generation_wall_s": r.wall_s,
                "preprocessing": r.preprocessing,
                "box_m": [asm.hi.x - asm.lo.x, asm.hi.y - asm.lo.y, asm.hi.z - asm.lo.z],
            },
            "bond_modulus_GPa": p.bond_modulus_GPa * scale,
            "E_target_GPa": target,
            "tension": {"E_GPa": tension.e_pa / 1e9, "nu": tension.nu, "stress_MPa": tension.stress_pa / 1e6, "strain": tension.strain, "inertial_number": tension.inertial_number},
            "compression": {"E_GPa": compression.e_pa / 1e9, "nu": compression.nu, "stress_MPa": compression.stress_pa / 1e6, "strain": compression.strain, "inertial_number": compression.inertial_number},
            "lateral_x": {"E_GPa": lateral.e_pa / 1e9, "nu": lateral.nu},
            "doubled_bond_stiffness": {
                "E_GPa": doubled.e_pa / 1e9, "nu": doubled.nu, "E_GPa_single": single.e_pa / 1e9,
                "strain_rate_per_s": rate, "dt_s": dt, "steps": single.steps,
                "inertial_number": single.inertial_number.max(doubled.inertial_number),
            },
            "E_ratio_doubled": e_ratio_doubled,
            "tension_compression_asymmetry": (tension.e_pa - compression.e_pa).abs() / tension.e_pa,
            "elastic_tests_wall_s": tests_s,
            "bench": bench_rows,
            "warnings": warnings,
        });
        write_json(&out.join("results.json"), &res)
    }

    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        let v: serde_json::Value = read_json(&ctx.out_dir.join("results.json"))?;
        let f = |path: &[&str]| -> f64 {
            let mut x = &v;
            for k in path {
                x = &x[*k];
            }
            x.as_f64().unwrap_or(f64::NAN)
        };
        let mut blocks = vec![Block::Text(format!(
            "Assembly of {} elements and {} bonds (void fraction {:.3}, coordination {:.2}), generated in {:.1} s; \
             bond modulus {:.4} GPa, kₛ/kₙ from the scene. Elastic tests (tension, compression, lateral, k and 2k at one strain rate) {:.1} s.",
            f(&["assembly", "elements"]),
            f(&["assembly", "bonds"]),
            f(&["assembly", "void_fraction"]),
            f(&["assembly", "coordination"]),
            f(&["assembly", "generation_wall_s"]),
            f(&["bond_modulus_GPa"]),
            f(&["elastic_tests_wall_s"]),
        ))];
        for w in v["warnings"].as_array().into_iter().flatten() {
            blocks.push(Block::Warning(w.as_str().unwrap_or_default().to_string()));
        }
        let mut rows = vec![
            Comparison::new("void fraction", "", f(&["assembly", "void_fraction"]), Some(0.40), "seed §2.2.4.2"),
            Comparison::new("coordination at g_max = 0.17 R̄", "", f(&["assembly", "coordination"]), Some(SEED_COORD), "seed Fig. 48b (MRV)"),
            Comparison::new("Poisson ratio (tension)", "", f(&["tension", "nu"]), Some(0.215), "seed §2.2.4.4: 0.18–0.25"),
            Comparison::new("Poisson ratio (compression)", "", f(&["compression", "nu"]), Some(0.215), "seed §2.2.4.4: 0.18–0.25"),
            Comparison::new("E_compression / E_tension", "", f(&["compression", "E_GPa"]) / f(&["tension", "E_GPa"]), Some(1.0), "seed Fig. 40–41 (symmetry)"),
            Comparison::new("E_x / E_z (isotropy)", "", f(&["lateral_x", "E_GPa"]) / f(&["tension", "E_GPa"]), Some(1.0), "isotropic assembly"),
            Comparison::new("E(2·k_bond) / E(k_bond), one strain rate and Δt", "", f(&["E_ratio_doubled"]), Some(2.0), "seed §2.2.4.4 (E adjustable by bond stiffness); quasi-static linear response"),
        ];
        let et = v["E_target_GPa"].as_f64();
        rows.push(Comparison::new(
            "Young's modulus (tension)",
            "GPa",
            f(&["tension", "E_GPa"]),
            et,
            if et.is_some() { "tensile stage target" } else { "no tensile target in the scene" },
        ));
        blocks.push(Block::Comparisons { caption: "Isotropic elasticity of the bonded assembly".into(), rows });
        let pre = &v["assembly"]["preprocessing"];
        if pre["floaters_grown"].as_u64().unwrap_or(0) > 0 || pre["shrunk"].as_u64().unwrap_or(0) > 0 {
            let row = |name: &str, k: &str| {
                let s = &pre[k];
                vec![
                    name.to_string(),
                    fmt_sig(s["mean_n"].as_f64().unwrap_or(f64::NAN), 3),
                    fmt_sig(s["max_n"].as_f64().unwrap_or(f64::NAN), 3),
                    fmt_sig(s["cv"].as_f64().unwrap_or(f64::NAN), 3),
                    s["below_three_contacts"].to_string(),
                ]
            };
            blocks.push(Block::Table {
                caption: format!(
                    "Pre-processing before bonding (§2.2.4.3, Fig. 42): {} floaters grown ({} left), {} elements shrunk ({} above the threshold left)",
                    pre["floaters_grown"], pre["floaters_left"], pre["shrunk"], pre["above_threshold_left"]
                ),
                header: vec!["step".into(), "mean |F| per element (N)".into(), "largest (N)".into(), "CV".into(), "elements with < 3 contacts".into()],
                rows: vec![row("packed", "packed"), row("after floater removal", "after_floaters"), row("after locked-in reduction", "after_locked_in")],
            });
        }
        blocks.push(Block::Image { path: "stress_strain.png".into(), caption: "Stress–strain in tension and compression (cf. Fig. 43)".into() });
        blocks.push(Block::Image { path: "coordination.png".into(), caption: "Coordination against the gap cutoff (cf. Fig. 48b)".into() });
        if let Some(b) = v["bench"].as_array().filter(|b| !b.is_empty()) {
            let rows: Vec<Vec<String>> = b
                .iter()
                .map(|r| {
                    vec![
                        r["elements"].to_string(),
                        r["bonds"].to_string(),
                        r["threads"].to_string(),
                        fmt_sig(1e3 / r["steps_per_s"].as_f64().unwrap_or(f64::NAN), 3),
                        fmt_sig(r["ns_per_bond_step"].as_f64().unwrap_or(f64::NAN), 3),
                    ]
                })
                .collect();
            blocks.push(Block::Table {
                caption: "Benchmark (cost): uniaxial strain, full parallel bonds".into(),
                header: vec!["elements".into(), "bonds".into(), "threads".into(), "ms/step".into(), "ns/bond-step".into()],
                rows,
            });
            blocks.push(Block::Image { path: "bench.png".into(), caption: "Step time against the number of elements".into() });
        }
        if !v["tensile"].is_null() {
            blocks.extend(tensile_report(&v["tensile"])?);
        }
        if !v["polycrystal"].is_null() {
            blocks.extend(polycrystal::report(&v["polycrystal"]));
        }
        Ok(blocks)
    }
}

/// The seed's Table 14 rows (model, E GPa, yield MPa, UTS MPa, failure %), from the
/// shipped data (built into the binary).
pub fn table14() -> Result<Vec<(String, [f64; 4])>> {
    let path = Path::new("data/tensile/table14_dem_validation.csv");
    let text = include_str!("../../../data/tensile/table14_dem_validation.csv");
    let mut rows = vec![];
    for (n, line) in text.lines().enumerate().skip(1).filter(|(_, l)| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 5 {
            return Err(Error::input(path, Some(n + 1), None, format!("expected 5 fields, got {}", f.len())));
        }
        let mut v = [0.0; 4];
        for k in 0..4 {
            v[k] = f[k + 1].trim().parse().map_err(|_| Error::input(path, Some(n + 1), Some(["E_GPa", "yield_0p2_MPa", "uts_MPa", "failure_strain_percent"][k]), format!("'{}' is not a number", f[k + 1])))?;
        }
        rows.push((f[0].trim().to_owned(), v));
    }
    Ok(rows)
}

/// The calibrate stage's plastic calibration (`results.json → plastic`), when the
/// scene has that stage and it ran one: the model and, for a grains specimen, its
/// crystal and grains.
struct Calibrated {
    params: TensileParams,
    grains: Option<(pcx::Crystal, f64, usize, u64)>,
    knobs: serde_json::Value,
    specimen: String,
}

fn calibrated(ctx: &RunContext<'_>) -> Result<Option<Calibrated>> {
    let Some(d) = ctx.upstream_dir("calibrate") else { return Ok(None) };
    let path = d.join("results.json");
    if !path.is_file() {
        return Ok(None);
    }
    let v: serde_json::Value = read_json(&path)?;
    let pl = &v["plastic"];
    if !pl.is_object() {
        return Ok(None);
    }
    let params: TensileParams = serde_json::from_value(pl["params"].clone()).map_err(|e| Error::input(&path, None, Some("plastic.params"), e.to_string()))?;
    params.validate().map_err(|e| Error::input(&path, None, Some("plastic.params"), e.to_string()))?;
    let specimen = pl["specimen"].as_str().unwrap_or("isotropic").to_owned();
    let grains = if specimen == "grains" {
        let num = |k: &str| pl[k].as_f64().ok_or_else(|| Error::input(&path, None, Some(&format!("plastic.{k}")), "expected a number"));
        Some((pcx::Crystal::from_calibrate(&path)?, num("crystal_prefactor")?, num("grains")? as usize, pl["grain_seed"].as_u64().unwrap_or(0)))
    } else {
        None
    };
    Ok(Some(Calibrated { params, grains, knobs: pl["knobs"].clone(), specimen }))
}

/// Run the scene's tensile test; write its curve, plot and snapshots. With the
/// calibrate stage's plastic calibration the run is its validation: the calibrated
/// model (in the micro stage's grains for a grains specimen) replaces `[dem.tensile]`.
fn run_tensile(tp: &TensileParams, out: &Path, ctx: &mut RunContext<'_>) -> Result<(serde_json::Value, polycrystal::Curve)> {
    let cal = calibrated(ctx)?;
    let (run, tp) = run_model(tp, cal.as_ref(), None, Some(&out.join("tensile")), ctx)?;
    let tp = &tp;
    finish_tensile(run, tp, cal.as_ref(), out, ctx)
}

/// The seed's Tables 16–17: the same model at other sizes and packing seeds.
fn run_variants(tp: &TensileParams, sizes: &[usize], seeds: &[u64], out: &Path, ctx: &mut RunContext<'_>) -> Result<serde_json::Value> {
    let cal = calibrated(ctx)?;
    let base = cal.as_ref().map(|c| c.params.clone()).unwrap_or_else(|| tp.clone());
    let mut rows = vec![];
    let mut t = Table::new();
    let (mut lab, mut xs, mut ys) = (vec![], vec![], vec![]);
    let variants: Vec<(String, usize, u64)> =
        sizes.iter().map(|&n| (format!("{n} elements"), n, base.seed)).chain(seeds.iter().map(|&s| (format!("seed {s}"), base.elements, s))).collect();
    for (label, n, seed) in variants {
        let (run, _) = run_model(tp, cal.as_ref(), Some((n, seed)), None, ctx)?;
        let s = dogbone::analysis::analyse(&run)?;
        let mut v = serde_json::to_value(&s).map_err(|e| Error::stage("dem", e.to_string()))?;
        v["label"] = label.clone().into();
        v["seed"] = seed.into();
        v["max_gauge_strain"] = serde_json::json!(run.records.iter().map(|r| r.gauge_strain).fold(0.0, f64::max));
        for r in &run.records {
            lab.push(label.clone());
            xs.push(r.gauge_strain);
            ys.push(r.stress_Pa * 1e-6);
        }
        rows.push(v);
    }
    t = t.str("run", lab).f64("gauge_strain", xs).f64("stress_MPa", ys);
    write_table(&out.join("tensile_variants"), &t)?;
    Ok(serde_json::json!(rows))
}

/// Run the `[dem.tensile]` model, or the calibrated one; `variant` = (elements, seed).
fn run_model(tp: &TensileParams, cal: Option<&Calibrated>, variant: Option<(usize, u64)>, dir: Option<&Path>, ctx: &mut RunContext<'_>) -> Result<(dogbone::TensileRun, TensileParams)> {
    let vary = |p: &TensileParams| match variant {
        Some((n, seed)) => TensileParams { elements: n, seed, ..p.clone() },
        None => p.clone(),
    };
    let label = match variant {
        Some((n, seed)) => format!("dog-bone tensile test, {n} elements, seed {seed}"),
        None => "dog-bone tensile test".into(),
    };
    let pb = ctx.progress(1000, &label);
    let prog = |f: f64, m: &str| {
        pb.set_message(m.to_owned());
        pb.set_position((1000.0 * f) as u64);
    };
    let r = match cal {
        None => {
            let p = vary(tp);
            (dogbone::run(&p, dir, prog)?, p)
        }
        Some(c) => match &c.grains {
            None => {
                let p = vary(&c.params);
                (dogbone::run(&p, dir, prog)?, p)
            }
            Some((crystal, prefactor, grains, seed)) => {
                let pcf = ctx.upstream_dir("micro").map(|d| d.join("polycrystal.json")).filter(|f| f.is_file()).ok_or_else(|| {
                    Error::stage("dem", "the calibrated model is a polycrystal: the scene needs the micro stage (its polycrystal.json)")
                })?;
                let pc = crate::micro::tessellation::Polycrystal::load(&pcf)?;
                let p = vary(&c.params);
                // the same grain size at another size
                let g = ((*grains as f64 * p.elements as f64 / c.params.elements as f64).round() as usize).max(2);
                let tg = pcx::TensileGrains {
                    crystal: *crystal,
                    calibration_prefactor: *prefactor,
                    grains: Some((&pc, g.min(pc.tess.len()))),
                    textured: true,
                    rule: crate::dem::laws::BoundaryRule::Series,
                    strength: pcx::BoundaryStrength::default(),
                    seed: *seed,
                };
                (pcx::tensile(&p, &tg, dir, prog)?.0, p)
            }
        },
    };
    pb.finish_and_clear();
    Ok(r)
}

/// Analyse, tabulate and plot the validation run.
fn finish_tensile(run: dogbone::TensileRun, tp: &TensileParams, cal: Option<&Calibrated>, out: &Path, ctx: &mut RunContext<'_>) -> Result<(serde_json::Value, polycrystal::Curve)> {

    let s: TensileSummary = dogbone::analysis::analyse(&run)?;
    write_table(&out.join("tensile_curve"), &dogbone::curve_table(&run))?;
    let (e, st): (Vec<f64>, Vec<f64>) = run.records.iter().map(|r| (100.0 * r.gauge_strain, r.stress_Pa * 1e-6)).unzip();
    let t14 = table14()?;
    let mut plot = Plot::new("Simulated tensile test against the seed's Table 14 (Fig. 79)", "engineering strain (%)", "engineering stress (MPa)")
        .with(Series::line(&format!("matpipe DEM ({} elements)", run.elements), e.clone(), st.clone()));
    for (name, v) in &t14 {
        plot = plot.with(Series::points(&format!("{name}: UTS at failure strain"), vec![v[3]], vec![v[2]]));
    }
    plot.save(&out.join("tensile_curve"))?;
    let mut v = serde_json::to_value(&s).map_err(|e| Error::stage("dem", e.to_string()))?;
    v["table14"] = serde_json::json!(t14.iter().map(|(n, x)| serde_json::json!({"model": n, "E_GPa": x[0], "yield_0p2_MPa": x[1], "uts_MPa": x[2], "failure_strain_percent": x[3]})).collect::<Vec<_>>());
    v["preprocessing_final_stress_Pa"] = serde_json::json!(run.preprocessing.as_ref().map(|p| p.final_stress_Pa));
    v["max_gauge_strain"] = serde_json::json!(run.records.iter().map(|r| r.gauge_strain).fold(0.0, f64::max));
    v["volumetric"] = serde_json::json!(tp.volumetric);
    v["calibrated"] = serde_json::json!(cal.map(|c| serde_json::json!({"specimen": c.specimen, "knobs": c.knobs, "grains": c.grains.as_ref().map(|g| g.2)})));
    // The tensile stage's targets (seed Tables 2–4), when that stage is in the scene.
    if let Some(d) = ctx.upstream_dir("tensile") {
        let p = d.join("results.json");
        if p.is_file() {
            let r: serde_json::Value = read_json(&p)?;
            v["tensile_targets"] = r["targets"].clone();
        }
    }
    Ok((v, (e, st)))
}

/// The report blocks of the tensile test.
fn tensile_report(t: &serde_json::Value) -> Result<Vec<Block>> {
    let g = |k: &str| t[k].as_f64().unwrap_or(f64::NAN);
    let rows14: Vec<(String, [f64; 4])> = t["table14"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| (r["model"].as_str().unwrap_or("").to_owned(), [r["E_GPa"].as_f64().unwrap_or(f64::NAN), r["yield_0p2_MPa"].as_f64().unwrap_or(f64::NAN), r["uts_MPa"].as_f64().unwrap_or(f64::NAN), r["failure_strain_percent"].as_f64().unwrap_or(f64::NAN)]))
        .collect();
    let numerical = rows14.iter().find(|r| r.0 == "Numerical").map(|r| r.1);
    let exp: Vec<[f64; 4]> = rows14.iter().filter(|r| r.0.starts_with("Exp")).map(|r| r.1).collect();
    let mean = |k: usize| (!exp.is_empty()).then(|| exp.iter().map(|r| r[k]).sum::<f64>() / exp.len() as f64);
    let vals = [g("E_GPa"), g("yield_0p2_MPa"), g("uts_MPa"), 100.0 * g("failure_strain")];
    let names = [("Young's modulus (R² procedure)", "GPa"), ("0.2 % offset yield", "MPa"), ("UTS", "MPa"), ("strain to failure", "%")];
    let mut rows = vec![];
    let failed = t["failure_strain"].as_f64().is_some();
    if !failed {
        rows.push(Comparison::new("strain to failure vs experiments (did not fail)", "%", f64::NAN, mean(3), "seed Table 14, mean of Exp 1–3: the specimen did not fail").within(0.15));
    }
    for k in 0..4 {
        if k == 3 && !failed {
            continue;
        }
        rows.push(Comparison::new(&format!("{} vs the seed's model", names[k].0), names[k].1, vals[k], numerical.map(|n| n[k]), "seed Table 14, numerical row"));
        // the validation: each property within 5 % of the experiments (the Table 14 goal);
        // the strain to failure within 15 % (its scatter, seed Table 16)
        let tol = if k == 3 { 0.15 } else { 0.05 };
        rows.push(Comparison::new(&format!("{} vs experiments", names[k].0), names[k].1, vals[k], mean(k), &format!("seed Table 14, mean of Exp 1–3; within {} %", 100.0 * tol)).within(tol));
    }
    let term = t["volumetric"].as_array().map(|v| [v[0].as_f64().unwrap_or(0.0), v[1].as_f64().unwrap_or(0.0)]).unwrap_or([0.0; 2]);
    rows.push(Comparison::new("Poisson's ratio vs the seed's model", "", g("nu"), Some(0.21), "seed §2.2.7.2.5 (bonds only)"));
    rows.push(Comparison::new("Poisson's ratio vs the alloy", "", g("nu"), Some(0.30), "Nimonic 75 (handbook 0.30; elastic stage Hill ≈ 0.32); within 10 %").within(0.10));
    let tt = &t["tensile_targets"];
    if tt.is_object() {
        let keys = ["E_GPa", "yield_0p2_MPa", "uts_MPa", "failure_strain"];
        for k in 0..4 {
            if k == 3 && !failed {
                continue;
            }
            let scale = if k == 3 { 100.0 } else { 1.0 };
            let src = if k == 2 { "tensile stage target (Table 4 fracture stress: a lower bound of the UTS)" } else { "tensile stage target (seed Tables 2–4)" };
            rows.push(Comparison::new(&format!("{} vs the tensile stage", names[k].0), names[k].1, vals[k], tt[keys[k]].as_f64().map(|x| x * scale), src));
        }
    }
    let term_text = if term == [0.0; 2] {
        "No volumetric term (bonds and the pair potential only: ν stays near the Cauchy-type limit).".to_owned()
    } else {
        format!("Volumetric many-body term on: deviatoric a = {}, volumetric b = {} (k̄ = the bonds' mean kₙ).", term[0], term[1])
    };
    let cal = &t["calibrated"];
    let cal_text = if cal.is_object() {
        let k = &cal["knobs"];
        let kf = |n: &str| fmt_sig(k[n].as_f64().unwrap_or(f64::NAN), 4);
        format!(
            "Validation run of the calibrate stage's plastic calibration ({} bonds{}): the model of [dem.tensile] with stiffness ×{}, bond strength ×{}, pair share ×{}, removal gap ×{}, at [dem.tensile]'s size and rate.",
            cal["specimen"].as_str().unwrap_or("?"),
            if cal["grains"].is_null() { String::new() } else { format!(", the calibrated crystal in {} grains of the micro stage's polycrystal", cal["grains"]) },
            kf("scale"), kf("strength"), kf("pair"), kf("gap")
        )
    } else {
        "The model of [dem.tensile] as given (no plastic calibration in the scene).".to_owned()
    };
    let mut b = vec![
        Block::Heading("Dog-bone tensile test to failure (seed §2.2.6–2.2.7)".into()),
        Block::Text(cal_text),
        Block::Text(term_text),
        Block::Text(format!(
            "Preset {}: {} elements, {} bonds after preprocessing (coordination {:.2}), {} at the end; {} failures in shear and {} in tension, {} re-formations, {} bonds removed for good, {} formed by rescans. Strain to failure is the extensometer strain where the stress, past the UTS, falls below {} of it. ν_xx {}, ν_yy {}; α (Eq. 67, yield to UTS, layered envelope) {}, convex hull {}. Loaded at ε̇ = {:.3e} /s (largest inertial number {:.1e}); {} steps in {:.1} s ({:.1} s in all, {} threads); stop: {}.",
            t["preset"].as_str().unwrap_or(""),
            t["elements"], t["bonds_initial"], g("coordination"), t["bonds_final"], t["breaks_shear"], t["breaks_tension"], t["reformed"], t["removed"], t["formed"],
            g("failure_fraction"),
            fmt_sig(g("nu_xx"), 3), fmt_sig(g("nu_yy"), 3), fmt_sig(g("alpha"), 3), fmt_sig(g("alpha_hull"), 3),
            g("strain_rate_per_s"), g("inertial_number_max"), t["steps"], g("loading_s"), g("wall_s"), t["threads"], t["stop"].as_str().unwrap_or(""),
        )),
        Block::Comparisons { caption: "Simulated tensile properties against the seed's Table 14".into(), rows },
        Block::Image { path: "tensile_curve.png".into(), caption: "Engineering stress–strain of the simulated dog-bone (cf. Fig. 79)".into() },
    ];
    if let Some(vs) = t["variants"].as_array().filter(|v| !v.is_empty()) {
        // the seed's Tables 16 (sizes) and 17 (seeds), for comparison beside each row
        let seed16 = [(806usize, [117.4, -0.04, 0.08, 0.02, 160.7, 639.2, 46.0]), (4394, [172.8, 0.32, 0.48, 0.40, 133.3, 510.3, 29.1]), (15512, [136.2, 0.23, 0.18, 0.21, 162.1, 544.2, 22.5]), (35878, [151.5, 0.18, 0.18, 0.18, 131.1, 539.5, 23.6])];
        let opt = |x: &serde_json::Value| x.as_f64().map(|v| fmt_sig(v, 3)).unwrap_or_else(|| "–".into());
        let mut rows = vec![vec![
            format!("this model, {} elements (validation run)", t["elements"]),
            opt(&t["E_GPa"]), opt(&t["nu_xx"]), opt(&t["nu_yy"]), opt(&t["nu"]), opt(&t["yield_0p2_MPa"]), opt(&t["uts_MPa"]),
            t["failure_strain"].as_f64().map(|v| fmt_sig(100.0 * v, 3)).unwrap_or_else(|| "no failure".into()),
            fmt_sig(g("wall_s"), 3),
        ]];
        for v in vs {
            rows.push(vec![
                v["label"].as_str().unwrap_or("").to_owned(),
                opt(&v["E_GPa"]), opt(&v["nu_xx"]), opt(&v["nu_yy"]), opt(&v["nu"]), opt(&v["yield_0p2_MPa"]), opt(&v["uts_MPa"]),
                v["failure_strain"].as_f64().map(|x| fmt_sig(100.0 * x, 3)).unwrap_or_else(|| "no failure".into()),
                opt(&v["wall_s"]),
            ]);
        }
        for (n, r) in seed16 {
            rows.push(std::iter::once(format!("seed Table 16, {n} elements")).chain(r.iter().map(|x| fmt_sig(*x, 3))).chain(std::iter::once("–".to_owned())).collect());
        }
        b.push(Block::Table {
            caption: "The model at other sizes and packing seeds (cf. seed Tables 16–17; the seed's σ_Y is its proportional yield, ours the 0.2 % offset)".into(),
            header: ["run", "E (GPa)", "ν_xx", "ν_yy", "ν", "σ_y (MPa)", "UTS (MPa)", "ε_f (%)", "wall (s)"].iter().map(|s| s.to_string()).collect(),
            rows,
        });
    }
    if !failed {
        b.push(Block::Warning(format!(
            "the specimen did not fail by the largest strain reached ({:.1} %): no strain to failure (seed Table 14: 22.47 %, experiments 23.1–25.8 %)",
            100.0 * t["max_gauge_strain"].as_f64().unwrap_or(f64::NAN)
        )));
    }
    if t["E_reliable"].as_bool() == Some(false) {
        b.push(Block::Warning(format!("the simulated curve has no elastic section with R² ≥ 0.99 (best {:.4}): E is not reliable", g("E_r2"))));
    }
    if g("strain_per_transit") > 1e-4 {
        b.push(Block::Warning(format!(
            "{:.1e} strain is applied while a wave crosses the specimen once (> 10⁻⁴): the yield and the early plastic curve carry inertia; lower dem.tensile.inertial_number",
            g("strain_per_transit")
        )));
    }
    if g("inertial_number_max") > 1e-3 {
        b.push(Block::Warning(format!("the tensile test's inertial number reached {:.1e} (> 10⁻³): not quasi-static", g("inertial_number_max"))));
    }
    Ok(b)
}
