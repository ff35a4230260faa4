//! `matpipe dem polycrystal`: the micro stage's grains in the bonded assembly, the
//! calibrated crystal in each, E and ν against the DEM crystal's Voigt/Reuss bounds.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use serde_json::json;

use matpipe::calibrate::cubic::dem_run::{generate, RunConfig};
use matpipe::calibrate::cubic::polycrystal::{measure_crystal, run_one, voronoi, vtu_fields, Crystal, CrystalRun};
use matpipe::calibrate::cubic::term::{calibrate, TermOptions};
use matpipe::dem::anisotropy::Cubic;
use matpipe::dem::BoundaryRule;
use matpipe::micro::tessellation::Polycrystal;

#[derive(Args, Debug)]
pub struct PolycrystalArgs {
    /// Grains in the assembly (a sub-box of the polycrystal holding this many on average);
    /// a comma-separated list measures each on the same assembly and crystal (the JSON's
    /// top-level keys are then the last one's, `rows` holds all).
    #[arg(long, value_delimiter = ',', default_value = "50")]
    pub grains: Vec<usize>,
    /// Elements of the generated assembly.
    #[arg(long, default_value_t = 30000)]
    pub elements: usize,
    /// Random seed of the assembly, the sub-box and the untextured orientations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Orientations from the micro stage (the measured texture); default: uniformly random.
    #[arg(long)]
    pub textured: bool,
    /// Grain-boundary bonds: `series` (the two grains' half-bonds in series) or `mean`.
    #[arg(long, default_value = "series")]
    pub rule: String,
    /// The calibrate stage's results.json (the crystal: imposed C* and the volumetric term).
    #[arg(long, default_value = "runs/nimonic75/calibrate/results.json")]
    pub crystal: PathBuf,
    /// Calibrate the crystal to these constants (GPa) instead, on a 1,000-element assembly.
    #[arg(long = "C11", requires_all = ["c12", "c44"])]
    pub c11: Option<f64>,
    #[arg(long = "C12")]
    pub c12: Option<f64>,
    #[arg(long = "C44")]
    pub c44: Option<f64>,
    /// The micro stage's polycrystal.json; when it does not exist and the run is
    /// untextured, a Poisson–Voronoi polycrystal of `--grains` grains is used.
    #[arg(long, default_value = "runs/nimonic75/micro/polycrystal.json")]
    pub polycrystal: PathBuf,
    /// Steps per strain path.
    #[arg(long, default_value_t = 1000)]
    pub steps: u64,
    /// Write the polycrystal as .vtu (grain id and Bunge angles per element, grain-boundary flag per bond).
    #[arg(long)]
    pub vtu: Option<PathBuf>,
    /// Also run the dog-bone tensile test of the scene's `[dem.tensile]` with the crystal's
    /// bonds, as one ⟨100⟩ crystal and as a polycrystal of `--grains` grains (boundary
    /// strength 0.7 on random high-angle boundaries, Σ3 as the interior).
    #[arg(long)]
    pub tensile: bool,
    /// Scene whose `[dem.tensile]` table the dog-bone takes.
    #[arg(long, default_value = "pipeline/nimonic75.toml")]
    pub scene: PathBuf,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &PolycrystalArgs) -> anyhow::Result<ExitCode> {
    let t0 = Instant::now();
    let rule = BoundaryRule::parse(&a.rule)?;
    let cfg = RunConfig { steps: a.steps, seed: a.seed, use_spheres: false, ..RunConfig::default() };
    let crystal = match (a.c11, a.c12, a.c44) {
        (Some(c11), Some(c12), Some(c44)) => {
            let target = Cubic { c11: c11 * 1e9, c12: c12 * 1e9, c44: c44 * 1e9 };
            let mut small = generate(1000, a.seed ^ 0xca1)?;
            let quiet = a.json;
            let tc = calibrate(&mut small, &cfg, &target, &TermOptions::default(), &mut |s| {
                if !quiet {
                    eprintln!("  crystal run {}: distance {:.4} [{:.1} s]", s.run, s.distance, s.wall_s);
                }
            })?;
            Crystal { cstar: tc.choice.cstar_scaled(tc.k0_pa_per_m), term: tc.term }
        }
        _ => Crystal::from_calibrate(&a.crystal).with_context(|| {
            format!("the crystal: run `matpipe run calibrate` (with calibrate.volumetric = true), or give --C11 --C12 --C44; tried {}", a.crystal.display())
        })?,
    };
    let tg = Instant::now();
    let mut asm = generate(a.elements, a.seed)?;
    let generation_s = tg.elapsed().as_secs_f64();
    let side = asm.hi - asm.lo;
    let (pc, source) = if a.polycrystal.is_file() {
        (Polycrystal::load(&a.polycrystal)?, a.polycrystal.display().to_string())
    } else if a.textured {
        anyhow::bail!("--textured needs the micro stage's polycrystal ({} not found: run `matpipe run micro`)", a.polycrystal.display());
    } else {
        let n = a.grains.iter().copied().max().unwrap_or(1);
        (voronoi(n, [side.x, side.y, side.z], a.seed)?, format!("Poisson–Voronoi, {n} grains ({} not found)", a.polycrystal.display()))
    };
    let xr = measure_crystal(&mut asm, &crystal, &cfg)?;
    let cr = CrystalRun::of(&xr);
    if a.grains.is_empty() {
        anyhow::bail!("--grains: give at least one count");
    }
    let g = |x: f64| x * 1e-9;
    let rbar = asm.sim.elements.mean_radius();
    let mut rows = vec![];
    let mut last = None;
    for &n in &a.grains {
        let (r, map) = run_one(&mut asm, &crystal, &xr.c, &pc, n, a.textured, rule, a.seed ^ n as u64, &cfg)?;
        rows.push(json!({
            "grains": r.grains, "grains_requested": n, "elements": r.elements, "E_GPa": g(r.e_pa), "E_se_GPa": g(r.e_se_pa), "nu": r.nu, "nu_se": r.nu_se,
            "E_axes_GPa": r.e_axes_pa.map(g), "E_mean_GPa": g(r.e_mean_pa), "hill_mean_E_GPa": g(r.hill_mean_pa), "voigt_E_GPa": g(r.bounds.voigt.e_pa), "reuss_E_GPa": g(r.bounds.reuss.e_pa), "hill_E_GPa": g(r.bounds.hill.e_pa),
            "gb_bond_fraction": r.gb_bond_fraction, "element_diameter_um": 2.0 * rbar * map.um_per_m, "wall_s": r.wall_s,
        }));
        if !a.json {
            eprintln!("  {} grains ({n} asked): E_x = {:.1} ± {:.1} GPa (Voigt {:.1}, Reuss {:.1}, Hill {:.1}), ν = {:.3}  [{:.1} s]", r.grains, g(r.e_pa), g(r.e_se_pa), g(r.bounds.voigt.e_pa), g(r.bounds.reuss.e_pa), g(r.bounds.hill.e_pa), r.nu, r.wall_s);
        }
        last = Some((r, map, n));
    }
    let (r, map, asked) = last.expect("one count at least");
    if let Some(p) = &a.vtu {
        let (pt, bd) = vtu_fields(&map, &asm.sim.bonds);
        matpipe::dem::output::write_vtu_with(p, &asm.sim, &pt, &bd)?;
    }
    let tensile = if a.tensile { Some(run_tensile(a, &crystal, &pc)?) } else { None };
    let wall = t0.elapsed().as_secs_f64();
    if a.json {
        super::print_json(&json!({
            "E_GPa": g(r.e_pa), "E_se_GPa": g(r.e_se_pa), "nu": r.nu, "nu_se": r.nu_se,
            "voigt_E_GPa": g(r.bounds.voigt.e_pa), "reuss_E_GPa": g(r.bounds.reuss.e_pa), "hill_E_GPa": g(r.bounds.hill.e_pa),
            "voigt_nu": r.bounds.voigt.nu, "reuss_nu": r.bounds.reuss.nu, "hill_nu": r.bounds.hill.nu,
            "E_axes_GPa": r.e_axes_pa.map(g), "E_mean_GPa": g(r.e_mean_pa), "hill_mean_E_GPa": g(r.hill_mean_pa),
            "isotropic_E_GPa": {"voigt": g(cr.isotropic.voigt.e_pa), "reuss": g(cr.isotropic.reuss.e_pa), "hill": g(cr.isotropic.hill.e_pa)},
            "crystal_GPa": {"C11": cr.C_GPa[0], "C12": cr.C_GPa[1], "C44": cr.C_GPa[2], "se": cr.se_GPa, "E100": cr.E100_GPa, "E111": cr.E111_GPa},
            "grains": r.grains, "grains_requested": asked, "elements": r.elements, "textured": a.textured, "rule": rule.name(),
            "gb_bond_fraction": r.gb_bond_fraction, "polycrystal": source,
            "generation_s": generation_s, "crystal_s": cr.wall_s, "polycrystal_s": r.wall_s, "wall_s": wall,
            "C_GPa": r.C_GPa, "tensile": tensile, "rows": rows,
        }))?;
    } else {
        println!("polycrystal: {} grains ({} asked) in {} elements, {}; boundary bonds {:.1} % ({} rule); {source}", r.grains, asked, r.elements, if a.textured { "textured" } else { "untextured" }, 100.0 * r.gb_bond_fraction, rule.name());
        println!("  DEM crystal: C11 {:.1}, C12 {:.1}, C44 {:.1} GPa (E⟨100⟩ {:.1}, E⟨111⟩ {:.1})", cr.C_GPa[0], cr.C_GPa[1], cr.C_GPa[2], cr.E100_GPa, cr.E111_GPa);
        println!("  E_x = {:.1} ± {:.1} GPa, ν = {:.3} ± {:.3}   (E along x, y, z: {:.1}, {:.1}, {:.1})", g(r.e_pa), g(r.e_se_pa), r.nu, r.nu_se, g(r.e_axes_pa[0]), g(r.e_axes_pa[1]), g(r.e_axes_pa[2]));
        println!("  these grains: Voigt {:.1}, Reuss {:.1}, Hill {:.1} GPa; untextured limit: Voigt {:.1}, Reuss {:.1}, Hill {:.1} GPa", g(r.bounds.voigt.e_pa), g(r.bounds.reuss.e_pa), g(r.bounds.hill.e_pa), g(cr.isotropic.voigt.e_pa), g(cr.isotropic.reuss.e_pa), g(cr.isotropic.hill.e_pa));
        println!("  wall {wall:.1} s (generation {generation_s:.1} s, crystal {:.1} s, polycrystal {:.1} s)", cr.wall_s, r.wall_s);
        if let Some(t) = &tensile {
            println!("{}", serde_json::to_string_pretty(t)?);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The scene's dog-bone with the crystal's bonds: one ⟨100⟩ crystal and the last `--grains` count.
fn run_tensile(a: &PolycrystalArgs, crystal: &Crystal, pc: &Polycrystal) -> anyhow::Result<serde_json::Value> {
    use matpipe::calibrate::cubic::polycrystal::{bond_prefactor, tensile, BoundaryStrength, TensileGrains};
    let text = std::fs::read_to_string(&a.scene).with_context(|| format!("reading {}", a.scene.display()))?;
    let scene: toml::Table = text.parse().with_context(|| format!("parsing {}", a.scene.display()))?;
    let t = scene.get("dem").and_then(|d| d.get("tensile")).and_then(|t| t.as_table()).with_context(|| format!("{}: no [dem.tensile] table", a.scene.display()))?;
    let tp = matpipe::dem::tensile::TensileParams::from_table(t)?;
    let cal = generate(1000, a.seed)?;
    let pref = bond_prefactor(&cal.sim.bonds, cal.sim.reference_volume);
    let mut out = vec![];
    let n = *a.grains.last().expect("checked non-empty");
    for grains in [None, Some((pc, n))] {
        let tg = TensileGrains { crystal: *crystal, calibration_prefactor: pref, grains, textured: a.textured, rule: BoundaryRule::parse(&a.rule)?, strength: BoundaryStrength::default(), seed: a.seed };
        let (run, map) = tensile(&tp, &tg, None, |_, _| {})?;
        let s = matpipe::dem::tensile::analysis::analyse(&run)?;
        let mut v = serde_json::to_value(&s)?;
        v["grains"] = json!(map.as_ref().map(|m| m.field.len()).unwrap_or(1));
        if let Some(st) = &run.sites {
            let (f, r) = st.totals();
            v["failures_interior_boundary"] = json!(f);
            v["removals_interior_boundary"] = json!(r);
        }
        out.push(v);
    }
    Ok(json!(out))
}
