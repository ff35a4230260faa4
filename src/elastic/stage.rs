//! The `elastic` pipeline stage: 0 K constants (direct or from energy–strain fits),
//! Wachtman extrapolation of the measured Ni softening to the scene's temperature,
//! the alloy shift, derived properties and stability.
//!
//! Scene table (all keys optional; defaults shown):
//!
//! ```toml
//! [elastic]
//! constants = "data/elastic/table7_dft.csv"      # 0 K DFT constants (seed Table 7)
//! base = "Ni"                                     # row of the base metal
//! alloy = "Ni-20Cr"                               # row of the alloy
//! series = "data/elastic/ni_alers1960.csv"        # C_ij(T) of the base metal
//! alloy_shift = "difference"                      # or "replace" (see below)
//! polycrystal_reference = "data/elastic/polycrystal_E_reference.csv"
//! energies = []     # [{ material = "Ni-20Cr", path = "data/.../sqs.csv" }]: fitted 0 K
//!                   # constants replace that material's row of `constants`
//! poly_order = 4                                  # energy–strain polynomial order
//! # max_strain = 0.03                             # |δ| limit of the energy–strain fits
//! bulk = "polynomial"                             # or "birch_murnaghan": B entering C11, C12
//! curve_T_max_K = 1000.0                          # end of the C(T) curves in plots and tables
//! ```
//!
//! **Alloy at temperature** (seed §2.2.3.2: "shifting the C⁰ for pure Ni to that for
//! Ni-20Cr"), two readings:
//!
//! * `replace`: C_alloy(T) = C⁰_alloy,DFT − B·T·e^{−T_M/T} (Ni's fitted softening on the
//!   alloy's DFT C⁰);
//! * `difference` (default): C_alloy(T) = C_Ni,fit(T) + (C_alloy,DFT − C_Ni,DFT), which keeps
//!   the measured Ni C⁰ and transfers only the DFT alloying effect, so the DFT's
//!   systematic error on Ni (274.3 vs 261.2 GPa for C₁₁) cancels.
//!
//! Both are computed and reported; `results.json` → `target` holds the chosen one.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::cubic::Cubic;
use super::energy_strain::{fit_cubic_located, BulkModel, CubicFit, FitOptions, StrainMode};
use super::io::{read_constants, read_energies, read_series, ConstantsRow};
use super::wachtman::{fit_wachtman, WachtmanFit};
use crate::error::{Error, Result};
use crate::io::{read_json, write_json, write_table, Table};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::plot::{Plot, Series as PSeries};
use crate::report::Block;

/// How the alloy's constants at temperature are obtained from the base metal's fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum AlloyShift {
    /// Add the DFT difference C_alloy − C_base to the base metal's C(T).
    #[default]
    Difference,
    /// Replace the base metal's C⁰ by the alloy's DFT C⁰.
    Replace,
}

impl AlloyShift {
    /// The scene's names (matched by [`crate::names`]).
    pub const NAMES: &'static [(&'static str, AlloyShift)] =
        &[("difference", AlloyShift::Difference), ("replace", AlloyShift::Replace)];

    fn name(self) -> &'static str {
        match self {
            AlloyShift::Difference => "difference",
            AlloyShift::Replace => "replace",
        }
    }
}

impl<'de> Deserialize<'de> for AlloyShift {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        crate::names::deserialize(d, "alloy shift", Self::NAMES)
    }
}

/// An energy–strain data set for one material.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnergySet {
    /// Material (a row name of `constants`).
    pub material: String,
    /// CSV file or folder of VASP runs (root-relative).
    pub path: String,
}

/// `[elastic]` parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct Params {
    /// Direct 0 K constants (CSV).
    #[serde(default = "d_constants")]
    pub constants: String,
    /// Base metal row name.
    #[serde(default = "d_base")]
    pub base: String,
    /// Alloy row name.
    #[serde(default = "d_alloy")]
    pub alloy: String,
    /// Temperature series of the base metal (CSV).
    #[serde(default = "d_series")]
    pub series: String,
    /// Reading of the alloy shift.
    #[serde(default)]
    pub alloy_shift: AlloyShift,
    /// Measured polycrystal Young's modulus (CSV).
    #[serde(default = "d_polyref")]
    pub polycrystal_reference: String,
    /// Energy–strain data sets.
    #[serde(default)]
    pub energies: Vec<EnergySet>,
    /// Polynomial order of the energy–strain fits.
    #[serde(default = "d_order")]
    pub poly_order: usize,
    /// Maximum |δ| of the energy–strain fits.
    #[serde(default)]
    pub max_strain: Option<f64>,
    /// Bulk modulus entering C₁₁, C₁₂.
    #[serde(default)]
    pub bulk: BulkModel,
    /// End of the C(T) curves, K.
    #[serde(default = "d_tmax")]
    pub curve_T_max_K: f64,
}

fn d_constants() -> String {
    "data/elastic/table7_dft.csv".into()
}
fn d_base() -> String {
    "Ni".into()
}
fn d_alloy() -> String {
    "Ni-20Cr".into()
}
fn d_series() -> String {
    "data/elastic/ni_alers1960.csv".into()
}
fn d_polyref() -> String {
    "data/elastic/polycrystal_E_reference.csv".into()
}
fn d_order() -> usize {
    4
}
fn d_tmax() -> f64 {
    1000.0
}

/// The `elastic` stage.
pub struct ElasticStage;

fn inputs_of(p: &Path) -> Result<Vec<PathBuf>> {
    if p.is_dir() {
        Ok(crate::io::list_files(p)?.into_iter().map(|r| p.join(r)).collect())
    } else {
        Ok(vec![p.to_path_buf()])
    }
}

/// Resolved input paths, in the order of [`Params`].
struct Paths {
    constants: PathBuf,
    series: PathBuf,
    polyref: PathBuf,
    energies: Vec<PathBuf>,
}

fn resolve(scene: &Scene, p: &Params) -> Result<Paths> {
    Ok(Paths {
        constants: scene.input_path("elastic.constants", &p.constants)?,
        series: scene.input_path("elastic.series", &p.series)?,
        polyref: scene.input_path("elastic.polycrystal_reference", &p.polycrystal_reference)?,
        energies: p
            .energies
            .iter()
            .enumerate()
            .map(|(i, e)| scene.input_path(&format!("elastic.energies[{i}].path"), &e.path))
            .collect::<Result<_>>()?,
    })
}

impl Stage for ElasticStage {
    fn name(&self) -> &'static str {
        "elastic"
    }
    fn summary(&self) -> &'static str {
        "single-crystal C11, C12, C44 (DFT energy–strain fits or direct), Wachtman extrapolation to temperature, polycrystal averages, stability"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let mut p: Params = scene.section("elastic")?;
        let paths = resolve(scene, &p)?;
        if !(2..=8).contains(&p.poly_order) {
            return Err(scene.error("elastic.poly_order", format!("{}: expected 2 ≤ poly_order ≤ 8", p.poly_order)));
        }
        if let Some(m) = p.max_strain {
            scene.check_range("elastic.max_strain", m, 1e-4, 0.3, "(dimensionless)")?;
        }
        scene.check_range("elastic.curve_T_max_K", p.curve_T_max_K, 1.0, 5000.0, "K")?;
        if p.base == p.alloy {
            return Err(scene.error("elastic.alloy", "the alloy and the base metal must be different rows"));
        }
        let rows = [p.base.clone(), p.alloy.clone()];
        for (i, e) in p.energies.iter_mut().enumerate() {
            let k = crate::names::position("material (the base or the alloy)", &e.material, &rows)
                .map_err(|err| scene.error(&format!("elastic.energies[{i}].material"), err.to_string()))?;
            e.material = rows[k].clone();
        }
        let mut inputs = vec![paths.constants, paths.series, paths.polyref];
        for e in &paths.energies {
            inputs.extend(inputs_of(e)?);
        }
        Ok(Configured { params: normalise(&p), inputs })
    }
    fn run(&self, cfg: &Configured, ctx: &mut RunContext<'_>) -> Result<()> {
        let p: Params = serde_json::from_value(cfg.params.clone())
            .map_err(|e| Error::stage("elastic", format!("parameters: {e}")))?;
        let paths = resolve(ctx.scene, &p)?;
        run_stage(&p, &paths, ctx.scene.meta.temperature_K, &ctx.out_dir, ctx)
    }
    fn report(&self, ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        super::report::blocks(ctx.out_dir)
    }
}

/// 0 K constants of one material and where they come from.
struct Zero {
    c: Cubic,
    err: [f64; 3],
    source: String,
    fit: Option<CubicFit>,
    table: ConstantsRow,
}

/// The row of material `name` (as users write it, see [`crate::names`]).
fn row<'a>(rows: &'a [ConstantsRow], name: &str, file: &Path) -> Result<&'a ConstantsRow> {
    let names: Vec<&str> = rows.iter().map(|r| r.material.as_str()).collect();
    crate::names::position("material row", name, &names)
        .map(|i| &rows[i])
        .map_err(|e| Error::input(file, None, Some("material"), e.to_string()))
}

/// Derived properties of a stiffness as JSON (GPa, directions as unit vectors).
pub fn derived_json(c: &Cubic) -> Result<Value> {
    let (ev, gv, nv) = c.voigt();
    let (er, gr, nr) = c.reuss();
    let (eh, gh, nh) = c.hill();
    let y = c.young_min_max().ok();
    let g = 1e-9;
    Ok(json!({
        "C11_GPa": c.c11 * g, "C12_GPa": c.c12 * g, "C44_GPa": c.c44 * g,
        "B_GPa": c.bulk() * g, "Cprime_GPa": c.cprime() * g,
        "zener": c.zener(), "poisson_100": c.poisson_100(),
        "voigt": {"E_GPa": ev * g, "G_GPa": gv * g, "nu": nv},
        "reuss": {"E_GPa": er * g, "G_GPa": gr * g, "nu": nr},
        "hill": {"E_GPa": eh * g, "G_GPa": gh * g, "nu": nh},
        "young_min_GPa": y.map(|y| y.e_min * g), "young_min_dir": y.map(|y| y.dir_min),
        "young_max_GPa": y.map(|y| y.e_max * g), "young_max_dir": y.map(|y| y.dir_max),
        "born": c.born_criteria().iter().map(|b| json!({"criterion": b.name, "value_GPa": b.value * g, "ok": b.ok})).collect::<Vec<_>>(),
        "born_stable": c.born_stable(),
        "mandel_eigenvalues_GPa": c.eigenvalues_mandel().iter().map(|v| v * g).collect::<Vec<_>>(),
    }))
}

/// Standard deviation of a function of (C₁₁, C₁₂, C₄₄) by the delta method.
fn propagate(c: &Cubic, sig: [f64; 3], f: impl Fn(&Cubic) -> f64) -> f64 {
    let mut var = 0.0;
    for k in 0..3 {
        let h = 1e-6 * c.c11.abs().max(1.0);
        let mut a = *c;
        let mut b = *c;
        match k {
            0 => {
                a.c11 += h;
                b.c11 -= h
            }
            1 => {
                a.c12 += h;
                b.c12 -= h
            }
            _ => {
                a.c44 += h;
                b.c44 -= h
            }
        }
        let d = (f(&a) - f(&b)) / (2.0 * h);
        var += (d * sig[k]).powi(2);
    }
    var.sqrt()
}

const NAMES: [&str; 3] = ["C11", "C12", "C44"];

/// Constants at temperature with 95 % intervals, Pa.
#[derive(Debug, Clone, Copy)]
struct AtT {
    c: Cubic,
    ci: [(f64, f64); 3],
}

fn energy_outputs(out: &Path, material: &str, f: &CubicFit) -> Result<Value> {
    let tag: String = material.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    let g = 1e-9;
    // Data with fits and residuals.
    let mut mode = Vec::new();
    let mut axis = Vec::new();
    let mut strain = Vec::new();
    let mut vol = Vec::new();
    let mut de = Vec::new();
    let mut fit = Vec::new();
    let mut res = Vec::new();
    let e0 = f.eos_poly.e0;
    for i in 0..f.eos_volume_m3.len() {
        mode.push("volume".to_string());
        axis.push(0);
        strain.push(0.0);
        vol.push(f.eos_volume_m3[i] * 1e30);
        de.push((f.eos_energy_j[i] - e0) / super::io::EV * 1e3);
        fit.push((f.eos_poly.fitted[i] - e0) / super::io::EV * 1e3);
        res.push(f.eos_poly.residuals[i] / super::io::EV * 1e3);
    }
    for m in &f.modes {
        for i in 0..m.strain.len() {
            mode.push(m.mode.name().to_string());
            axis.push(m.axis as i64);
            strain.push(m.strain[i]);
            vol.push(m.volume_m3 * 1e30);
            de.push((m.energy_j[i] - m.coef[0]) / super::io::EV * 1e3);
            fit.push((m.energy_j[i] - m.residuals[i] - m.coef[0]) / super::io::EV * 1e3);
            res.push(m.residuals[i] / super::io::EV * 1e3);
        }
    }
    write_table(
        &out.join(format!("energy_{tag}")),
        &Table::new()
            .str("mode", mode)
            .i64("axis", axis)
            .f64("strain", strain)
            .f64("volume_A3", vol)
            .f64("dE_meV", de)
            .f64("fit_dE_meV", fit)
            .f64("residual_meV", res),
    )?;
    let cv = &f.convergence;
    write_table(
        &out.join(format!("convergence_{tag}")),
        &Table::new()
            .str("quantity", cv.iter().map(|r| r.quantity.clone()).collect())
            .i64("order", cv.iter().map(|r| r.order as i64).collect())
            .f64("max_strain", cv.iter().map(|r| r.max_strain).collect())
            .i64("n", cv.iter().map(|r| r.n as i64).collect())
            .f64("value_GPa", cv.iter().map(|r| r.value * g).collect())
            .f64("stderr_GPa", cv.iter().map(|r| r.stderr * g).collect()),
    )?;
    // Plots: E(V) with both fits; strain modes.
    let vv: Vec<f64> = f.eos_volume_m3.iter().map(|v| v * 1e30).collect();
    let dev: Vec<f64> = f.eos_energy_j.iter().map(|e| (e - e0) / super::io::EV * 1e3).collect();
    let mut order: Vec<usize> = (0..vv.len()).collect();
    order.sort_by(|&a, &b| vv[a].total_cmp(&vv[b]));
    let sx: Vec<f64> = order.iter().map(|&i| vv[i]).collect();
    Plot::new(&format!("{material}: E(V) (seed Eq. 12)"), "cell volume (Å³)", "E − E₀ (meV)")
        .with(PSeries::points("DFT", vv.clone(), dev))
        .with(PSeries::line(
            &format!("polynomial, B = {:.1} GPa", f.b.value * g),
            sx.clone(),
            order.iter().map(|&i| (f.eos_poly.fitted[i] - e0) / super::io::EV * 1e3).collect(),
        ))
        .with(PSeries::thin(
            &format!("Birch–Murnaghan, B = {:.1} GPa", f.b_bm3.value * g),
            sx,
            order.iter().map(|&i| (f.eos_bm3.fitted[i] - e0) / super::io::EV * 1e3).collect(),
        ))
        .save(&out.join(format!("eos_{tag}")))?;
    for (mode, q) in [(StrainMode::Tetragonal, "C′"), (StrainMode::Orthorhombic, "C44")] {
        let mut pl = Plot::new(&format!("{material}: {} strain ({q})", mode.name()), "strain δ", "ΔE (meV)");
        for m in f.modes.iter().filter(|m| m.mode == mode) {
            pl = pl.with(PSeries::points(&format!("axis {}", m.axis), m.strain.clone(), m.energy_j.iter().map(|e| (e - m.coef[0]) / super::io::EV * 1e3).collect()));
            let (lo, hi) = m.strain.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
            let xs: Vec<f64> = (0..=60).map(|k| lo + (hi - lo) * k as f64 / 60.0).collect();
            let ys = xs.iter().map(|&x| (super::lsq::poly_eval(&m.coef, x).0 - m.coef[0]) / super::io::EV * 1e3).collect();
            pl = pl.with(PSeries::line(&format!("fit, {q} = {:.1} GPa", m.modulus.value * g), xs, ys));
        }
        pl.save(&out.join(format!("{}_{tag}", mode.name())))?;
    }
    {
        let mut pl = Plot::new(&format!("{material}: energy–strain fit residuals"), "strain δ (volume: (V/V₀)^{1/3} − 1)", "data − fit (meV)");
        let v0 = f.eos_poly.v0;
        pl = pl.with(PSeries::points(
            "volume",
            f.eos_volume_m3.iter().map(|v| (v / v0).cbrt() - 1.0).collect(),
            f.eos_poly.residuals.iter().map(|r| r / super::io::EV * 1e3).collect(),
        ));
        for m in &f.modes {
            pl = pl.with(PSeries::points(
                &format!("{} axis {}", m.mode.name(), m.axis),
                m.strain.clone(),
                m.residuals.iter().map(|r| r / super::io::EV * 1e3).collect(),
            ));
        }
        pl.save(&out.join(format!("residuals_{tag}")))?;
    }
    let est = |e: &super::energy_strain::Estimate| json!(e.value * g);
    let se = |e: &super::energy_strain::Estimate| json!(e.stderr * g);
    Ok(json!({
        "material": material, "tag": tag,
        "B_GPa": est(&f.b), "B_bm3_GPa": est(&f.b_bm3), "Bprime_bm3": f.eos_bm3.b_prime,
        "Cprime_GPa": est(&f.cprime), "C44_GPa": est(&f.c44), "C11_GPa": est(&f.c11), "C12_GPa": est(&f.c12),
        "stderr": {"B_GPa": se(&f.b), "B_bm3_GPa": se(&f.b_bm3), "Cprime_GPa": se(&f.cprime), "C44_GPa": se(&f.c44), "C11_GPa": se(&f.c11), "C12_GPa": se(&f.c12)},
        "V0_A3": f.eos_poly.v0 * 1e30,
        "cprime_axis_spread_GPa": f.cprime_axis_spread * g, "c44_axis_spread_GPa": f.c44_axis_spread * g,
        "axes": f.modes.iter().map(|m| json!({"mode": m.mode.name(), "axis": m.axis, "modulus_GPa": m.modulus.value * g, "stderr_GPa": m.modulus.stderr * g, "n": m.strain.len()})).collect::<Vec<_>>(),
        "convergence_grid": f.convergence.iter().map(|r| json!({"quantity": r.quantity, "order": r.order, "max_strain": r.max_strain, "n": r.n, "value_GPa": r.value * g, "stderr_GPa": r.stderr * g})).collect::<Vec<_>>(),
        "convergence": f.convergence_summary.iter().map(|c| json!({"quantity": c.quantity, "variation_rel": c.variation_rel, "converged": c.converged})).collect::<Vec<_>>(),
        "rms_meV": {"eos": f.eos_poly.rms / super::io::EV * 1e3},
        "poly_order": f.options.poly_order,
    }))
}

fn wachtman_json(w: &WachtmanFit) -> Value {
    let se = w.stderr();
    json!({
        "C0_GPa": w.c0 * 1e-9, "C0_se_GPa": se[0] * 1e-9,
        "B_GPa_per_K": w.b * 1e-9, "B_se_GPa_per_K": se[1] * 1e-9,
        "TM_K": w.tm, "TM_se_K": se[2], "TM_interval_K": [w.tm_interval.0, w.tm_interval.1],
        "TM_determined": w.tm_determined, "B_determined": w.b_determined,
        "rms_GPa": w.rms * 1e-9, "n": w.n, "T_range_K": [w.t_range.0, w.t_range.1],
        "residual_autocorrelation": w.residual_autocorrelation, "variance_inflation": w.variance_inflation,
    })
}

fn run_stage(p: &Params, paths: &Paths, t_target: f64, out: &Path, ctx: &RunContext<'_>) -> Result<()> {
    let g = 1e-9;
    let rows = read_constants(&paths.constants)?;
    let base_row = row(&rows, &p.base, &paths.constants)?.clone();
    let alloy_row = row(&rows, &p.alloy, &paths.constants)?.clone();
    let mut base = Zero { c: base_row.c, err: base_row.err, source: "constants table".into(), fit: None, table: base_row };
    let mut alloy = Zero { c: alloy_row.c, err: alloy_row.err, source: "constants table".into(), fit: None, table: alloy_row };
    // Energy–strain fits replace table rows.
    let opts = FitOptions { poly_order: p.poly_order, max_strain: p.max_strain, bulk: p.bulk, convergence: true };
    let mut energy_json = Vec::new();
    let pb = ctx.progress(p.energies.len() as u64 + 2, "fits");
    for (k, set) in p.energies.iter().enumerate() {
        let data = read_energies(&paths.energies[k])?;
        let f = fit_cubic_located(&data.points, &opts, Some(&data.origin))?;
        energy_json.push(energy_outputs(out, &set.material, &f)?);
        let z = if set.material == p.base { &mut base } else { &mut alloy };
        z.c = Cubic::new(f.c11.value, f.c12.value, f.c44.value)?;
        z.err = [f.c11.stderr, f.c12.stderr, f.c44.stderr];
        z.source = format!("energy–strain fit of {}", set.path);
        z.fit = Some(f);
        pb.inc(1);
    }
    // Wachtman fits of the base-metal series.
    let series = read_series(&paths.series)?;
    let mut fits: Vec<WachtmanFit> = Vec::new();
    for name in NAMES {
        let (_, v) = series.columns.iter().find(|(n, _)| n == name).ok_or_else(|| {
            Error::input(&series.file, None, Some(&format!("{name}_GPa")), format!("the series needs a `{name}_GPa` column"))
        })?;
        let w = fit_wachtman(&series.t_k, v).map_err(|e| Error::input(&series.file, series.lines.first().copied(), Some(&format!("{name}_GPa")), e.to_string()))?;
        fits.push(w);
    }
    pb.inc(1);
    // At temperature: base, and the alloy in both readings.
    let z = 1.959_963_984_540_054;
    let at = |t: f64, reading: Option<AlloyShift>| -> Result<AtT> {
        let mut c = [0.0; 3];
        let mut ci = [(0.0, 0.0); 3];
        let zb = [base.c.c11, base.c.c12, base.c.c44];
        let za = [alloy.c.c11, alloy.c.c12, alloy.c.c44];
        for k in 0..3 {
            let w = &fits[k];
            let (v, (lo, hi), extra) = match reading {
                None => (w.eval(t), w.ci(t), 0.0),
                Some(AlloyShift::Difference) => {
                    let d = za[k] - zb[k];
                    let (lo, hi) = w.ci(t);
                    (w.eval(t) + d, (lo + d, hi + d), (alloy.err[k].powi(2) + base.err[k].powi(2)).sqrt())
                }
                Some(AlloyShift::Replace) => {
                    let (lo, hi) = w.delta_ci(t);
                    (za[k] - w.softening(t), (za[k] + lo, za[k] + hi), alloy.err[k])
                }
            };
            let (hl, hh) = (v - lo, hi - v);
            let add = z * extra;
            c[k] = v;
            ci[k] = (v - (hl * hl + add * add).sqrt(), v + (hh * hh + add * add).sqrt());
        }
        Ok(AtT { c: Cubic::new(c[0], c[1], c[2])?, ci })
    };
    let base_t = at(t_target, None)?;
    let rep_t = at(t_target, Some(AlloyShift::Replace))?;
    let dif_t = at(t_target, Some(AlloyShift::Difference))?;
    let chosen = if p.alloy_shift == AlloyShift::Replace { rep_t } else { dif_t };
    let ext = fits.iter().map(|w| w.extrapolation(t_target)).max_by(|a, b| a.ratio.total_cmp(&b.ratio)).unwrap_or(fits[0].extrapolation(t_target));
    let at_json = |a: &AtT| -> Result<Value> {
        let mut d = derived_json(&a.c)?;
        let sig: [f64; 3] = [0, 1, 2].map(|k| (a.ci[k].1 - a.ci[k].0) / (2.0 * z));
        let obj = d.as_object_mut().expect("object");
        for (k, n) in NAMES.iter().enumerate() {
            obj.insert(format!("{n}_ci_GPa"), json!([a.ci[k].0 * g, a.ci[k].1 * g]));
        }
        for (name, f) in [
            ("voigt", (|c: &Cubic| c.voigt().0) as fn(&Cubic) -> f64),
            ("reuss", |c: &Cubic| c.reuss().0),
            ("hill", |c: &Cubic| c.hill().0),
        ] {
            obj.insert(format!("{name}_E_se_GPa"), json!(propagate(&a.c, sig, f) * g));
        }
        Ok(d)
    };
    // Curves for plots and tables.
    let nt = 101;
    let tg: Vec<f64> = (0..nt).map(|i| p.curve_T_max_K * i as f64 / (nt - 1) as f64).collect();
    let mut curves = Table::new().f64("T_K", tg.clone());
    for (k, n) in NAMES.iter().enumerate() {
        let w = &fits[k];
        curves = curves
            .f64(&format!("{n}_fit_GPa"), tg.iter().map(|&t| w.eval(t) * g).collect())
            .f64(&format!("{n}_lo_GPa"), tg.iter().map(|&t| w.ci(t).0 * g).collect())
            .f64(&format!("{n}_hi_GPa"), tg.iter().map(|&t| w.ci(t).1 * g).collect());
    }
    let mut e_cols: Vec<Vec<f64>> = vec![Vec::new(); 6];
    let mut alloy_curves: Vec<Vec<f64>> = vec![Vec::new(); 6];
    for &t in &tg {
        let a = at(t, Some(p.alloy_shift))?;
        let b = at(t, Some(if p.alloy_shift == AlloyShift::Replace { AlloyShift::Difference } else { AlloyShift::Replace }))?;
        for (k, v) in [a.c.voigt().0, a.c.reuss().0, a.c.hill().0, b.c.voigt().0, b.c.reuss().0, b.c.hill().0].iter().enumerate() {
            e_cols[k].push(v * g);
        }
        for (k, v) in [a.c.c11, a.c.c12, a.c.c44, b.c.c11, b.c.c12, b.c.c44].iter().enumerate() {
            alloy_curves[k].push(v * g);
        }
    }
    let other = if p.alloy_shift == AlloyShift::Replace { "difference" } else { "replace" };
    let me = p.alloy_shift.name();
    for (k, n) in NAMES.iter().enumerate() {
        curves = curves.f64(&format!("alloy_{n}_{me}_GPa"), alloy_curves[k].clone()).f64(&format!("alloy_{n}_{other}_GPa"), alloy_curves[k + 3].clone());
    }
    write_table(&out.join("c_of_T"), &curves)?;
    write_table(
        &out.join("polycrystal_E_of_T"),
        &Table::new()
            .f64("T_K", tg.clone())
            .f64(&format!("E_voigt_{me}_GPa"), e_cols[0].clone())
            .f64(&format!("E_reuss_{me}_GPa"), e_cols[1].clone())
            .f64(&format!("E_hill_{me}_GPa"), e_cols[2].clone())
            .f64(&format!("E_voigt_{other}_GPa"), e_cols[3].clone())
            .f64(&format!("E_reuss_{other}_GPa"), e_cols[4].clone())
            .f64(&format!("E_hill_{other}_GPa"), e_cols[5].clone()),
    )?;
    // Anisotropy and ⟨100⟩ Poisson ratio against T (Figure 37).
    {
        let ni: Vec<Cubic> = tg.iter().map(|&t| Cubic { c11: fits[0].eval(t), c12: fits[1].eval(t), c44: fits[2].eval(t) }).collect();
        let al: Vec<Cubic> = (0..tg.len()).map(|i| Cubic { c11: alloy_curves[0][i] * 1e9, c12: alloy_curves[1][i] * 1e9, c44: alloy_curves[2][i] * 1e9 }).collect();
        let al2: Vec<Cubic> = (0..tg.len()).map(|i| Cubic { c11: alloy_curves[3][i] * 1e9, c12: alloy_curves[4][i] * 1e9, c44: alloy_curves[5][i] * 1e9 }).collect();
        let z = |v: &[Cubic]| v.iter().map(|c| c.zener()).collect::<Vec<_>>();
        let nu = |v: &[Cubic]| v.iter().map(|c| c.poisson_100()).collect::<Vec<_>>();
        Plot::new("Zener anisotropy ratio 2C44/(C11 − C12) (Figure 37)", "T (K)", "A")
            .with(PSeries::line(&format!("{} (Wachtman fit)", p.base), tg.clone(), z(&ni)))
            .with(PSeries::line(&format!("{} ({me})", p.alloy), tg.clone(), z(&al)))
            .with(PSeries::thin(&format!("{} ({other})", p.alloy), tg.clone(), z(&al2)))
            .save(&out.join("zener_T"))?;
        Plot::new("⟨100⟩ Poisson ratio C12/(C11 + C12) (Figure 37)", "T (K)", "ν⟨100⟩")
            .with(PSeries::line(&format!("{} (Wachtman fit)", p.base), tg.clone(), nu(&ni)))
            .with(PSeries::line(&format!("{} ({me})", p.alloy), tg.clone(), nu(&al)))
            .with(PSeries::thin(&format!("{} ({other})", p.alloy), tg.clone(), nu(&al2)))
            .save(&out.join("poisson100_T"))?;
    }
    // Data, fit and residuals.
    let mut data = Table::new().f64("T_K", series.t_k.clone());
    for (k, n) in NAMES.iter().enumerate() {
        let v = &series.columns.iter().find(|(m, _)| m == n).expect("checked").1;
        data = data
            .f64(&format!("{n}_GPa"), v.iter().map(|x| x * g).collect())
            .f64(&format!("{n}_fit_GPa"), series.t_k.iter().map(|&t| fits[k].eval(t) * g).collect())
            .f64(&format!("{n}_residual_GPa"), fits[k].residuals.iter().map(|x| x * g).collect());
    }
    write_table(&out.join("wachtman_data"), &data)?;
    // Plots.
    for (k, n) in NAMES.iter().enumerate() {
        let w = &fits[k];
        let v = &series.columns.iter().find(|(m, _)| m == n).expect("checked").1;
        let mut pl = Plot::new(&format!("{n}(T): Wachtman fit (Eq. 20), 95 % band"), "T (K)", &format!("{n} (GPa)"))
            .with(PSeries::points(&format!("{} (data)", p.base), series.t_k.clone(), v.iter().map(|x| x * g).collect()))
            .with(PSeries::line(&format!("{} fit", p.base), tg.clone(), tg.iter().map(|&t| w.eval(t) * g).collect()))
            .with(PSeries::thin("95 % band", tg.clone(), tg.iter().map(|&t| w.ci(t).0 * g).collect()))
            .with(PSeries::thin("", tg.clone(), tg.iter().map(|&t| w.ci(t).1 * g).collect()))
            .with(PSeries::line(&format!("{} ({me})", p.alloy), tg.clone(), alloy_curves[k].clone()))
            .with(PSeries::thin(&format!("{} ({other})", p.alloy), tg.clone(), alloy_curves[k + 3].clone()));
        let cc = [chosen.c.c11, chosen.c.c12, chosen.c.c44][k] * g;
        pl = pl.with(PSeries::points(&format!("target {t_target:.0} K"), vec![t_target], vec![cc]));
        pl.save(&out.join(format!("wachtman_{n}")))?;
    }
    {
        let mut pl = Plot::new("Wachtman fit residuals", "T (K)", "data − fit (GPa)");
        for (k, n) in NAMES.iter().enumerate() {
            pl = pl.with(PSeries::points(n, series.t_k.clone(), fits[k].residuals.iter().map(|x| x * g).collect()));
        }
        pl.save(&out.join("wachtman_residuals"))?;
    }
    // Polycrystal reference.
    let pref = super::io::Csv::read(&paths.polyref)?;
    let (cs, cl, ce) = (
        pref.col("source").ok_or_else(|| Error::input(&paths.polyref, Some(pref.header_line), Some("source"), "missing column"))?,
        pref.col("label").ok_or_else(|| Error::input(&paths.polyref, Some(pref.header_line), Some("label"), "missing column"))?,
        pref.col("E_GPa").ok_or_else(|| Error::input(&paths.polyref, Some(pref.header_line), Some("E_GPa"), "missing column"))?,
    );
    let ct = pref.col("T_K");
    let mut refs = Vec::new();
    for r in 0..pref.rows.len() {
        let t = match ct {
            Some(c) => pref.num(r, c)?,
            None => t_target,
        };
        refs.push(json!({"source": pref.rows[r].1[cs], "label": pref.rows[r].1[cl], "T_K": t, "E_GPa": pref.num(r, ce)?}));
    }
    Plot::new(&format!("{}: polycrystal Young's modulus (Figure 38)", p.alloy), "T (K)", "E (GPa)")
        .with(PSeries::line(&format!("Voigt ({me})"), tg.clone(), e_cols[0].clone()))
        .with(PSeries::line(&format!("Hill ({me})"), tg.clone(), e_cols[2].clone()))
        .with(PSeries::line(&format!("Reuss ({me})"), tg.clone(), e_cols[1].clone()))
        .with(PSeries::thin(&format!("Hill ({other})"), tg.clone(), e_cols[5].clone()))
        .with(PSeries::points(
            "measured (seed Tables 2, 14)",
            refs.iter().map(|r| r["T_K"].as_f64().unwrap_or(t_target)).collect(),
            refs.iter().map(|r| r["E_GPa"].as_f64().unwrap_or(0.0)).collect(),
        ))
        .save(&out.join("polycrystal_E"))?;
    pb.inc(1);
    pb.finish_and_clear();
    let zero_json = |zz: &Zero| -> Result<Value> {
        let mut d = derived_json(&zz.c)?;
        let o = d.as_object_mut().expect("object");
        o.insert("source".into(), json!(zz.source));
        o.insert("stderr_GPa".into(), json!(zz.err.map(|e| e * g)));
        o.insert(
            "table".into(),
            json!({"C11_GPa": zz.table.c.c11 * g, "C12_GPa": zz.table.c.c12 * g, "C44_GPa": zz.table.c.c44 * g,
                   "B_GPa": zz.table.b_pa.map(|v| v * g), "Cprime_GPa": zz.table.cprime_pa.map(|v| v * g), "a_A": zz.table.a_m.map(|v| v * 1e10)}),
        );
        o.insert("fitted".into(), json!(zz.fit.is_some()));
        Ok(d)
    };
    let ci_arr = |a: &AtT, k: usize| json!([a.ci[k].0 * g, a.ci[k].1 * g]);
    let results = json!({
        "target": {
            "T_K": t_target, "material": p.alloy, "reading": me,
            "C11_GPa": chosen.c.c11 * g, "C12_GPa": chosen.c.c12 * g, "C44_GPa": chosen.c.c44 * g,
            "C11_ci_GPa": ci_arr(&chosen, 0), "C12_ci_GPa": ci_arr(&chosen, 1), "C44_ci_GPa": ci_arr(&chosen, 2),
            "ci_level": 0.95,
            "extrapolated": ext.outside, "extrapolation_beyond_K": ext.beyond_k, "extrapolation_ratio": ext.ratio, "far_extrapolation": ext.far,
            "TM_undetermined": NAMES.iter().zip(&fits).filter(|(_, w)| !w.tm_determined).map(|(n, _)| *n).collect::<Vec<_>>(),
            "E_hill_GPa": chosen.c.hill().0 * g, "G_hill_GPa": chosen.c.hill().1 * g, "nu_hill": chosen.c.hill().2,
        },
        "base": p.base, "alloy": p.alloy, "alloy_shift": me,
        "zero_K": { "base": zero_json(&base)?, "alloy": zero_json(&alloy)? },
        "energy_fits": energy_json,
        "wachtman": NAMES.iter().zip(&fits).map(|(n, w)| (n.to_string(), wachtman_json(w))).collect::<serde_json::Map<_, _>>(),
        "wachtman_source": paths.series.file_name().map(|s| s.to_string_lossy().into_owned()),
        "at_temperature": {
            "T_K": t_target,
            "base": at_json(&base_t)?,
            "alloy_replace": at_json(&rep_t)?,
            "alloy_difference": at_json(&dif_t)?,
        },
        "polycrystal_reference": refs,
    });
    write_json(&out.join("results.json"), &results)
}

/// Read a stage output's `results.json`.
pub fn read_results(out_dir: &Path) -> Result<Value> {
    read_json(&out_dir.join("results.json"))
}
