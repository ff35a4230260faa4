//! `[dem.polycrystal]`: the micro stage's polycrystal in the DEM with the calibrate
//! stage's crystal in every grain (the measurement is [`crate::calibrate::cubic::polycrystal`]).
//!
//! 1. The DEM single crystal on the assembly (six paths): its cubic tensor, the
//!    isotropic Voigt/Reuss/Hill bounds of an untextured aggregate.
//! 2. Untextured polycrystals of `grains` grains (uniformly random orientations on the
//!    micro stage's tessellation): E and ν along x against the bounds of their own
//!    grains — the convergence table.
//! 3. The grain-boundary rules of `rules` compared at the largest grain count.
//! 4. A textured polycrystal (the micro stage's orientations) of `textured_grains`.
//! 5. With `tensile = true`, the dog-bone of `[dem.tensile]` with the crystal's bonds in
//!    one ⟨100⟩ crystal and in `tensile_grains` grains (boundary strength by
//!    misorientation), against the isotropic run: curves, where bonds fail.
//!
//! Outputs: `polycrystal.{csv,parquet}` (one row per measurement), `polycrystal_E.{png,svg}`,
//! `polycrystal.vtu` (grain id and Bunge angles per element, boundary flag per bond), and
//! with `tensile`: `polycrystal_tensile.{csv,parquet,png,svg}`, `polycrystal_breaks.{csv,parquet,png,svg}`.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::calibrate::cubic::dem_run::{generate, RunConfig};
use crate::calibrate::cubic::polycrystal::{
    self as pcx, bond_prefactor, isotropic_bounds, measure_crystal, run_one, vtu_fields, BoundaryStrength, Crystal, CrystalRun, PolyResult, TensileGrains,
};
use crate::dem::anisotropy::Cubic;
use crate::dem::laws::BoundaryRule;
use crate::dem::tensile::{self as dogbone, TensileParams};
use crate::error::{Error, Result};
use crate::io::{read_json, write_table, Table};
use crate::micro::tessellation::Polycrystal;
use crate::pipeline::RunContext;
use crate::plot::{Plot, Series};
use crate::report::{fmt_sig, Block, Comparison};

/// A stress–strain curve: engineering strain (%), engineering stress (MPa).
pub type Curve = (Vec<f64>, Vec<f64>);

/// `[dem.polycrystal]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PolyParams {
    /// Elements of the assembly (generated as the calibrate stage's).
    pub elements: usize,
    /// Grain counts of the untextured convergence table.
    pub grains: Vec<usize>,
    /// Grains of the textured polycrystal (0: none).
    pub textured_grains: usize,
    /// Grain-boundary rules (`series`, `mean`): the first is used throughout, the others
    /// are compared with it at the largest grain count.
    pub rules: Vec<String>,
    /// Steps per strain path.
    pub steps: u64,
    /// Strength factor of random high-angle boundaries.
    pub high_angle_strength: f64,
    /// Disorientation from which a boundary is high-angle, degrees.
    pub low_angle_deg: f64,
    /// Strength factor of Σ3 twin boundaries.
    pub twin_strength: f64,
    /// Run the dog-bone of `[dem.tensile]` as one crystal and as a polycrystal.
    pub tensile: bool,
    /// Grains of the tensile polycrystal.
    pub tensile_grains: usize,
}

impl Default for PolyParams {
    fn default() -> Self {
        PolyParams {
            elements: 2000,
            grains: vec![8, 27, 64],
            textured_grains: 64,
            rules: vec!["series".into(), "mean".into()],
            steps: 1000,
            high_angle_strength: 0.7,
            low_angle_deg: 15.0,
            twin_strength: 1.0,
            tensile: false,
            tensile_grains: 50,
        }
    }
}

impl PolyParams {
    /// Parse and check a `[dem.polycrystal]` table.
    pub fn from_table(t: &toml::Table, file: &Path) -> Result<Self> {
        let p: PolyParams = crate::pipeline::scene::deserialize_value(toml::Value::Table(t.clone()), file, "dem.polycrystal")?;
        let bad = |k: &str, m: String| Error::scene(file, format!("dem.polycrystal.{k}"), m);
        if !(50..=2_000_000).contains(&p.elements) {
            return Err(bad("elements", format!("{}: expected 50 to 2,000,000", p.elements)));
        }
        if p.grains.is_empty() || p.grains.iter().any(|&g| g == 0 || g > 100_000) {
            return Err(bad("grains", format!("{:?}: expected a non-empty list of counts from 1 to 100,000", p.grains)));
        }
        if p.rules.is_empty() {
            return Err(bad("rules", "expected at least one of \"series\", \"mean\"".into()));
        }
        for r in &p.rules {
            BoundaryRule::parse(r).map_err(|e| bad("rules", e.to_string()))?;
        }
        if !(100..=1_000_000).contains(&p.steps) {
            return Err(bad("steps", format!("{}: expected 100 to 1,000,000", p.steps)));
        }
        for (k, v, hi) in [("high_angle_strength", p.high_angle_strength, 10.0), ("twin_strength", p.twin_strength, 10.0), ("low_angle_deg", p.low_angle_deg, 62.8)] {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return Err(bad(k, format!("{v}: expected a value in (0, {hi}]")));
            }
        }
        if p.tensile && p.tensile_grains == 0 {
            return Err(bad("tensile_grains", "0: expected at least one grain".into()));
        }
        Ok(p)
    }

    fn strength(&self) -> BoundaryStrength {
        BoundaryStrength { high_angle: self.high_angle_strength, low_angle_deg: self.low_angle_deg, twin: self.twin_strength }
    }
}

fn row_json(r: &PolyResult, label: &str) -> serde_json::Value {
    let g = |x: f64| x * 1e-9;
    serde_json::json!({
        "label": label, "grains": r.grains, "grains_requested": r.grains_requested, "elements": r.elements,
        "textured": r.textured, "rule": r.rule.name(),
        "E_GPa": g(r.e_pa), "E_se_GPa": g(r.e_se_pa), "nu": r.nu, "nu_se": r.nu_se,
        "E_axes_GPa": r.e_axes_pa.map(g), "E_mean_GPa": g(r.e_mean_pa), "hill_mean_E_GPa": g(r.hill_mean_pa),
        "voigt_E_GPa": g(r.bounds.voigt.e_pa), "reuss_E_GPa": g(r.bounds.reuss.e_pa), "hill_E_GPa": g(r.bounds.hill.e_pa),
        "voigt_nu": r.bounds.voigt.nu, "reuss_nu": r.bounds.reuss.nu, "hill_nu": r.bounds.hill.nu,
        "gb_bond_fraction": r.gb_bond_fraction, "wall_s": r.wall_s,
    })
}

/// Run `[dem.polycrystal]` into `out`; the results' JSON.
pub fn run(t: &toml::Table, file: &Path, tensile: Option<(&TensileParams, &Curve)>, out: &Path, ctx: &mut RunContext<'_>) -> Result<serde_json::Value> {
    let p = PolyParams::from_table(t, file)?;
    let t0 = Instant::now();
    let cal = ctx.upstream_dir("calibrate").map(|d| d.join("results.json")).ok_or_else(|| {
        Error::scene(file, "dem.polycrystal", "needs the calibrate stage in the scene (its volumetric calibration is the crystal in every grain)")
    })?;
    let crystal = Crystal::from_calibrate(&cal)?;
    // the elastic stage's target the crystal was calibrated to
    let target: Option<Cubic> = read_json::<serde_json::Value>(&cal).ok().and_then(|v| {
        let c = &v["target"];
        match (c["C11_GPa"].as_f64(), c["C12_GPa"].as_f64(), c["C44_GPa"].as_f64()) {
            (Some(a), Some(b), Some(d)) => Some(Cubic { c11: a * 1e9, c12: b * 1e9, c44: d * 1e9 }),
            _ => None,
        }
    });
    let mut warnings: Vec<String> = vec![];
    let micro = ctx.upstream_dir("micro").map(|d| d.join("polycrystal.json")).filter(|f| f.is_file());
    let gmax = p.grains.iter().copied().max().unwrap_or(1).max(p.textured_grains).max(if p.tensile { p.tensile_grains } else { 0 });
    let (pc, source, measured) = match &micro {
        Some(f) => {
            let shown = f.strip_prefix(&ctx.scene.root).unwrap_or(f).display().to_string();
            (Polycrystal::load(f)?, format!("the micro stage's Laguerre polycrystal ({shown})"), true)
        }
        None => {
            warnings.push("no micro stage polycrystal in the scene: a Poisson–Voronoi polycrystal is used and the textured run is skipped".into());
            (pcx::voronoi(gmax, [1.0; 3], ctx.seed ^ 0x9c)?, format!("a Poisson–Voronoi polycrystal of {gmax} grains"), false)
        }
    };
    let seed = ctx.seed ^ 0x90_1c;
    let cfg = RunConfig { steps: p.steps, seed, use_spheres: false, ..RunConfig::default() };
    let pb = ctx.progress((2 + p.grains.len() + p.rules.len()) as u64, "polycrystal");
    let tg = Instant::now();
    let mut asm = generate(p.elements, seed)?;
    let generation_s = tg.elapsed().as_secs_f64();
    let xr = measure_crystal(&mut asm, &crystal, &cfg)?;
    let cr = CrystalRun::of(&xr);
    pb.inc(1);
    let rule0 = BoundaryRule::parse(&p.rules[0])?;
    let mut rows: Vec<serde_json::Value> = vec![];
    let mut last_map = None;
    for &g in &p.grains {
        let (r, map) = run_one(&mut asm, &crystal, &xr.c, &pc, g.min(pc.tess.len()), false, rule0, seed ^ g as u64, &cfg)?;
        rows.push(row_json(&r, "untextured"));
        last_map = Some(map);
        pb.inc(1);
    }
    let glast = *p.grains.last().expect("validated non-empty");
    for name in p.rules.iter().skip(1) {
        let rule = BoundaryRule::parse(name)?;
        let (r, _) = run_one(&mut asm, &crystal, &xr.c, &pc, glast.min(pc.tess.len()), false, rule, seed ^ glast as u64, &cfg)?;
        rows.push(row_json(&r, "untextured"));
        pb.inc(1);
    }
    if p.textured_grains > 0 && measured {
        let (r, map) = run_one(&mut asm, &crystal, &xr.c, &pc, p.textured_grains.min(pc.tess.len()), true, rule0, seed ^ 0x7e, &cfg)?;
        rows.push(row_json(&r, "textured"));
        last_map = Some(map);
    }
    pb.finish_and_clear();
    if let Some(map) = &last_map {
        // the bonds of the last mapping are on the assembly (`measure` keeps the assignment)
        let (pt, bd) = vtu_fields(map, &asm.sim.bonds);
        crate::dem::output::write_vtu_with(&out.join("polycrystal.vtu"), &asm.sim, &pt, &bd)?;
    }
    let col = |k: &str| rows.iter().map(|r| r[k].as_f64().unwrap_or(f64::NAN)).collect::<Vec<f64>>();
    write_table(
        &out.join("polycrystal"),
        &Table::new()
            .str("label", rows.iter().map(|r| r["label"].as_str().unwrap_or("").to_owned()).collect())
            .str("rule", rows.iter().map(|r| r["rule"].as_str().unwrap_or("").to_owned()).collect())
            .i64("grains", rows.iter().map(|r| r["grains"].as_i64().unwrap_or(0)).collect())
            .i64("grains_requested", rows.iter().map(|r| r["grains_requested"].as_i64().unwrap_or(0)).collect())
            .i64("elements", rows.iter().map(|r| r["elements"].as_i64().unwrap_or(0)).collect())
            .f64("E_GPa", col("E_GPa"))
            .f64("E_se_GPa", col("E_se_GPa"))
            .f64("nu", col("nu"))
            .f64("nu_se", col("nu_se"))
            .f64("voigt_E_GPa", col("voigt_E_GPa"))
            .f64("reuss_E_GPa", col("reuss_E_GPa"))
            .f64("hill_E_GPa", col("hill_E_GPa"))
            .f64("E_mean_xyz_GPa", col("E_mean_GPa"))
            .f64("hill_mean_xyz_E_GPa", col("hill_mean_E_GPa"))
            .f64("gb_bond_fraction", col("gb_bond_fraction"))
            .f64("wall_s", col("wall_s")),
    )?;
    // E against grains (untextured, first rule) with the bounds of each set of grains
    let conv: Vec<&serde_json::Value> = rows.iter().filter(|r| r["label"] == "untextured" && r["rule"] == rule0.name()).collect();
    let x: Vec<f64> = conv.iter().map(|r| r["grains"].as_f64().unwrap_or(f64::NAN)).collect();
    let y = |k: &str| conv.iter().map(|r| r[k].as_f64().unwrap_or(f64::NAN)).collect::<Vec<f64>>();
    let iso = cr.isotropic;
    let xs = [x.first().copied().unwrap_or(1.0), x.last().copied().unwrap_or(1.0)].to_vec();
    Plot::new("Polycrystal Young's modulus along x against the grains in the assembly", "grains holding elements", "E (GPa)")
        .with(Series::points("DEM polycrystal (untextured)", x.clone(), y("E_GPa")))
        .with(Series::line("Voigt of these grains", x.clone(), y("voigt_E_GPa")))
        .with(Series::line("Reuss of these grains", x.clone(), y("reuss_E_GPa")))
        .with(Series::line("Hill of these grains", x.clone(), y("hill_E_GPa")))
        .with(Series::line("isotropic Hill of the DEM crystal", xs.clone(), vec![iso.hill.e_pa * 1e-9; 2]))
        .with(Series::line("Table 14 experiments (mean)", xs, vec![197.5; 2]))
        .save(&out.join("polycrystal_E"))?;
    let tens = match (p.tensile, tensile) {
        (true, Some((tp, iso))) => Some(run_tensile(&p, tp, iso, &crystal, &pc, measured, seed, out, ctx)?),
        (true, None) => return Err(Error::scene(file, "dem.polycrystal.tensile", "needs a [dem.tensile] table (the dog-bone to run with grains)")),
        _ => None,
    };
    let target_hill = target.map(|c| isotropic_bounds(&c).hill.e_pa * 1e-9);
    Ok(serde_json::json!({
        "params": p, "source": source, "measured_polycrystal": measured,
        "crystal": cr, "crystal_C_target_hill_E_GPa": target_hill,
        "cstar_GPa": [crystal.cstar.c11 * 1e-9, crystal.cstar.c12 * 1e-9, crystal.cstar.c44 * 1e-9], "term": crystal.term,
        "rows": rows, "generation_s": generation_s, "tensile": tens, "warnings": warnings,
        "wall_s": t0.elapsed().as_secs_f64(),
    }))
}

#[allow(clippy::too_many_arguments)]
fn run_tensile(p: &PolyParams, tp: &TensileParams, iso: &Curve, crystal: &Crystal, pc: &Polycrystal, measured: bool, seed: u64, out: &Path, ctx: &mut RunContext<'_>) -> Result<serde_json::Value> {
    let cal = generate(1000, seed)?;
    let pref = bond_prefactor(&cal.sim.bonds, cal.sim.reference_volume);
    let rule = BoundaryRule::parse(&p.rules[0])?;
    let mut summaries = vec![];
    let mut curves: Vec<(String, Vec<f64>, Vec<f64>)> = vec![];
    let mut sites = None;
    // without a measured polycrystal, a Voronoi one in the dog-bone's proportions (about 1:1:2)
    let own;
    let pc = if measured {
        pc
    } else {
        own = pcx::voronoi(p.tensile_grains, [1.0, 1.0, 2.0], seed ^ 0x7e)?;
        &own
    };
    for (label, grains) in [("single crystal ⟨100⟩", None), ("polycrystal", Some((pc, p.tensile_grains.min(pc.tess.len()))))] {
        let tg = TensileGrains { crystal: *crystal, calibration_prefactor: pref, grains, textured: measured, rule, strength: p.strength(), seed };
        let pb = ctx.progress(1000, &format!("dog-bone, {label}"));
        let (run, map) = pcx::tensile(tp, &tg, None, |f, m| {
            pb.set_message(m.to_owned());
            pb.set_position((1000.0 * f) as u64);
        })?;
        pb.finish_and_clear();
        let s = dogbone::analysis::analyse(&run)?;
        let mut v = serde_json::to_value(&s).map_err(|e| Error::stage("dem", e.to_string()))?;
        v["label"] = label.into();
        if let (Some(st), Some(m)) = (&run.sites, &map) {
            let (fail, rem) = st.totals();
            v["grains"] = m.field.len().into();
            v["failures_interior"] = fail[0].into();
            v["failures_boundary"] = fail[1].into();
            v["removals_interior"] = rem[0].into();
            v["removals_boundary"] = rem[1].into();
            v["fracture_z_rel"] = serde_json::json!(run.fracture_z_rel);
            sites = Some(st.clone());
        }
        let (e, st): (Vec<f64>, Vec<f64>) = run.records.iter().map(|r| (100.0 * r.gauge_strain, r.stress_Pa * 1e-6)).unzip();
        curves.push((label.to_owned(), e, st));
        summaries.push(v);
    }
    let mut plot = Plot::new("Dog-bone tensile test: isotropic, single-crystal and polycrystal bonds", "engineering strain (%)", "engineering stress (MPa)");
    plot = plot.with(Series::line("isotropic bonds ([dem.tensile])", iso.0.clone(), iso.1.clone()));
    let mut t = Table::new();
    let (mut lab, mut xs, mut ys) = (vec![], vec![], vec![]);
    for (l, e, s) in &curves {
        plot = plot.with(Series::line(l, e.clone(), s.clone()));
        lab.extend(e.iter().map(|_| l.clone()));
        xs.extend(e.iter().map(|x| x / 100.0));
        ys.extend(s.iter().copied());
    }
    t = t.str("run", lab).f64("gauge_strain", xs).f64("stress_MPa", ys);
    write_table(&out.join("polycrystal_tensile"), &t)?;
    plot.save(&out.join("polycrystal_tensile"))?;
    if let Some(st) = &sites {
        let n = st.failures[0].len();
        let z: Vec<f64> = (0..n).map(|k| (k as f64 + 0.5) / n as f64).collect();
        let f = |v: &Vec<u64>| v.iter().map(|&c| c as f64).collect::<Vec<f64>>();
        write_table(
            &out.join("polycrystal_breaks"),
            &Table::new()
                .f64("z_rel", z.clone())
                .f64("failures_interior", f(&st.failures[0]))
                .f64("failures_boundary", f(&st.failures[1]))
                .f64("removals_interior", f(&st.removals[0]))
                .f64("removals_boundary", f(&st.removals[1])),
        )?;
        Plot::new("Where bonds fail along the polycrystal dog-bone", "height z / specimen height", "bonds")
            .with(Series::line("failures, grain interiors", z.clone(), f(&st.failures[0])))
            .with(Series::line("failures, grain boundaries", z.clone(), f(&st.failures[1])))
            .with(Series::line("removed for good, interiors", z.clone(), f(&st.removals[0])))
            .with(Series::line("removed for good, boundaries", z, f(&st.removals[1])))
            .save(&out.join("polycrystal_breaks"))?;
    }
    Ok(serde_json::json!({"runs": summaries, "calibration_prefactor": pref}))
}

/// The report blocks.
pub fn report(v: &serde_json::Value) -> Vec<Block> {
    let f = |x: &serde_json::Value| x.as_f64().unwrap_or(f64::NAN);
    let cr = &v["crystal"];
    let mut b = vec![
        Block::Heading("Polycrystal: the micro stage's grains in the DEM".into()),
        Block::Text(format!(
            "Grains from {}; in every grain the calibrate stage's crystal (imposed bonds, C11* = {}·10⁹ Pa/m; volumetric term a = {}, b = {}) in the grain's axes; boundary bonds by the first rule of {:?}. \
             The DEM single crystal on the same assembly: C11 {}, C12 {}, C44 {} GPa (E⟨100⟩ {}, E⟨111⟩ {} GPa); an untextured aggregate of it lies between Voigt {} and Reuss {} GPa (Hill {} GPa). \
             E is along x (the map's loading axis), from the six-path tensor (E = 1/S_xx); ± block standard errors.",
            v["source"].as_str().unwrap_or(""),
            fmt_sig(f(&v["cstar_GPa"][0]), 4),
            fmt_sig(f(&v["term"][0]), 3),
            fmt_sig(f(&v["term"][1]), 3),
            v["params"]["rules"].as_array().map(|a| a.iter().filter_map(|x| x.as_str()).collect::<Vec<_>>()).unwrap_or_default(),
            fmt_sig(f(&cr["C_GPa"][0]), 4),
            fmt_sig(f(&cr["C_GPa"][1]), 4),
            fmt_sig(f(&cr["C_GPa"][2]), 4),
            fmt_sig(f(&cr["E100_GPa"]), 4),
            fmt_sig(f(&cr["E111_GPa"]), 4),
            fmt_sig(f(&cr["isotropic"]["voigt"]["e_pa"]) * 1e-9, 4),
            fmt_sig(f(&cr["isotropic"]["reuss"]["e_pa"]) * 1e-9, 4),
            fmt_sig(f(&cr["isotropic"]["hill"]["e_pa"]) * 1e-9, 4),
        )),
    ];
    for w in v["warnings"].as_array().into_iter().flatten() {
        b.push(Block::Warning(w.as_str().unwrap_or_default().to_owned()));
    }
    let rows = v["rows"].as_array().cloned().unwrap_or_default();
    b.push(Block::Table {
        caption: "Polycrystal E and ν along x (convergence with the grains; rules compared at the largest count; textured)".into(),
        header: ["run", "rule", "grains (asked)", "elements", "E_x (GPa)", "ν", "Voigt E_x", "Reuss E_x", "Hill E_x", "E mean x, y, z (Hill)", "boundary bonds", "wall (s)"].map(String::from).to_vec(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r["label"].as_str().unwrap_or("").to_owned(),
                    r["rule"].as_str().unwrap_or("").to_owned(),
                    format!("{} ({})", r["grains"], r["grains_requested"]),
                    r["elements"].to_string(),
                    format!("{} ± {}", fmt_sig(f(&r["E_GPa"]), 4), fmt_sig(f(&r["E_se_GPa"]), 2)),
                    format!("{} ± {}", fmt_sig(f(&r["nu"]), 3), fmt_sig(f(&r["nu_se"]), 2)),
                    fmt_sig(f(&r["voigt_E_GPa"]), 4),
                    fmt_sig(f(&r["reuss_E_GPa"]), 4),
                    fmt_sig(f(&r["hill_E_GPa"]), 4),
                    format!("{} ({})", fmt_sig(f(&r["E_mean_GPa"]), 4), fmt_sig(f(&r["hill_mean_E_GPa"]), 4)),
                    format!("{:.1} %", 100.0 * f(&r["gb_bond_fraction"])),
                    fmt_sig(f(&r["wall_s"]), 3),
                ]
            })
            .collect(),
    });
    let mut cmp = vec![];
    for r in &rows {
        let name = format!("E, {} {} grains ({} rule)", r["label"].as_str().unwrap_or(""), r["grains"], r["rule"].as_str().unwrap_or(""));
        cmp.push(Comparison::new(&format!("{name} vs Hill of its grains"), "GPa", f(&r["E_GPa"]), r["hill_E_GPa"].as_f64(), "DEM crystal, Voigt–Reuss–Hill of these grains"));
    }
    let first = v["params"]["rules"][0].as_str().unwrap_or("series");
    if let Some(r) = rows.iter().rfind(|r| r["label"] == "untextured" && r["rule"] == first) {
        let em = f(&r["E_mean_GPa"]);
        cmp.push(Comparison::new("untextured E (mean of x, y, z) vs its Hill", "GPa", em, r["hill_mean_E_GPa"].as_f64(), "DEM crystal, Hill of these grains along x, y, z"));
        cmp.push(Comparison::new("untextured E (mean of x, y, z) vs the seed's experiments", "GPa", em, Some(197.5), "seed Table 14: 194.8–200.2 GPa (mean 197.5); within 5 %").within(0.05));
        cmp.push(Comparison::new("untextured E (mean of x, y, z) vs the elastic stage's Hill estimate", "GPa", em, v["crystal_C_target_hill_E_GPa"].as_f64(), "Hill of the calibration target (elastic stage)"));
        cmp.push(Comparison::new("untextured E (mean of x, y, z) vs the seed's isotropic DEM", "GPa", em, Some(136.0), "seed Table 14, numerical row (136 GPa)"));
        cmp.push(Comparison::new("untextured ν vs Hill of its grains", "", f(&r["nu"]), r["hill_nu"].as_f64(), "DEM crystal"));
    }
    if let Some(r) = rows.iter().find(|r| r["label"] == "textured") {
        let (e, lo, hi) = (f(&r["E_GPa"]), f(&r["reuss_E_GPa"]), f(&r["voigt_E_GPa"]));
        cmp.push(Comparison::new("textured E vs the Table 2 tests", "GPa", e, Some(164.0), "seed Table 2: 152–176 GPa (mid 164)"));
        if !(e + 3.0 * f(&r["E_se_GPa"]) >= lo && e - 3.0 * f(&r["E_se_GPa"]) <= hi) {
            b.push(Block::Warning(format!("textured E {e:.1} GPa lies outside its Voigt–Reuss interval [{lo:.1}, {hi:.1}] GPa by more than 3 standard errors")));
        }
    }
    b.push(Block::Comparisons { caption: "Polycrystal elasticity against its bounds and the experiments".into(), rows: cmp });
    b.push(Block::Image { path: "polycrystal_E.png".into(), caption: "E along x against the grains, with the Voigt, Reuss and Hill values of the same grains".into() });
    let t = &v["tensile"];
    if let Some(runs) = t["runs"].as_array() {
        b.push(Block::Table {
            caption: "Dog-bone with the crystal's bonds (same bond strengths as the isotropic run; boundaries weaker by misorientation)".into(),
            header: ["run", "E (GPa)", "0.2 % yield (MPa)", "UTS (MPa)", "failure strain (%)", "failures: interior / boundary", "removed: interior / boundary"].map(String::from).to_vec(),
            rows: runs
                .iter()
                .map(|r| {
                    vec![
                        r["label"].as_str().unwrap_or("").to_owned(),
                        fmt_sig(f(&r["E_GPa"]), 4),
                        fmt_sig(f(&r["yield_0p2_MPa"]), 4),
                        fmt_sig(f(&r["uts_MPa"]), 4),
                        fmt_sig(100.0 * f(&r["failure_strain"]), 3),
                        format!("{} / {}", r["failures_interior"], r["failures_boundary"]),
                        format!("{} / {}", r["removals_interior"], r["removals_boundary"]),
                    ]
                })
                .collect(),
        });
        b.push(Block::Image { path: "polycrystal_tensile.png".into(), caption: "Engineering stress–strain: isotropic, single-crystal and polycrystal bonds".into() });
        b.push(Block::Image { path: "polycrystal_breaks.png".into(), caption: "Bond failures along the polycrystal specimen, grain interiors against boundaries".into() });
    }
    b
}
