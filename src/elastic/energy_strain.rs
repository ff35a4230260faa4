//! Cubic elastic constants from energy–strain data at 0 K (seed Eq. 9–18).
//!
//! Three deformation modes of the cell (volume V, energy E):
//!
//! * **Volume** (hydrostatic, Eq. 11): B = V₀ d²E/dV²|_{V₀} (Eq. 12), see [`super::eos`];
//!   a third-order Birch–Murnaghan fit is reported beside it.
//! * **Tetragonal**, volume conserving (Eq. 13): ε = diag(δ, −δ, δ²/(1−δ²)), for which
//!   ΔE = 2 V C′ δ² + O(δ³) (Eq. 14), so C′ = (1/2V) d(ΔE)/d(δ²) (Eq. 15).
//! * **Orthorhombic**, volume conserving (Eq. 16): ε₁₂ = ε₂₁ = δ, ε₃₃ = δ²/(1+δ²), for which
//!   ΔE = 2 V C₄₄ δ² + O(δ³) (Eq. 17), so C₄₄ = (1/2V) d(ΔE)/d(δ²) (Eq. 18).
//!
//! Each strain mode is fitted by a polynomial E(δ) = Σₖ aₖ δᵏ of order p (odd terms
//! included, so third-order elasticity and a slightly off-equilibrium reference do not
//! bias the quadratic term); the modulus is a₂/(2V) with V the mean cell volume of
//! the mode, and its standard error follows from the covariance of a₂. Then
//!
//! ```text
//!   C₁₁ = B + 4C′/3,   C₁₂ = B − 2C′/3    (inverting Eq. 9 and 10)
//! ```
//!
//! with errors added in quadrature (the three fits are independent).
//!
//! **Supercells with broken cubic symmetry** (the seed's SQS): points carry the ⟨100⟩
//! axis (0, 1, 2) the strain was applied along; each axis is fitted on its own and
//! the moduli are averaged over the axes present. The spread between axes is
//! reported separately from the fit error.
//!
//! **Convergence** (as ElaStic and thermo_pw do): every modulus is refitted over a
//! grid of polynomial orders and maximum strains; the table shows how far the
//! result moves, so a user sees whether the fit is converged.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::eos::{fit_eos, EosFit, EosKind};
use super::lsq::polyfit;
use crate::error::{Error, Result};

/// Deformation mode of an energy–strain point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum StrainMode {
    /// Hydrostatic strain (Eq. 11): volume varies.
    Volume,
    /// Volume-conserving tetragonal strain (Eq. 13): gives C′.
    Tetragonal,
    /// Volume-conserving orthorhombic (shear) strain (Eq. 16): gives C₄₄.
    Orthorhombic,
}

impl StrainMode {
    /// Lower-case name as used in CSV files.
    pub fn name(self) -> &'static str {
        match self {
            StrainMode::Volume => "volume",
            StrainMode::Tetragonal => "tetragonal",
            StrainMode::Orthorhombic => "orthorhombic",
        }
    }
    /// The CSV names of the modes, with their aliases.
    pub const NAMES: &'static [(&'static str, StrainMode)] = &[
        ("volume", StrainMode::Volume),
        ("hydrostatic", StrainMode::Volume),
        ("v", StrainMode::Volume),
        ("tetragonal", StrainMode::Tetragonal),
        ("tet", StrainMode::Tetragonal),
        ("cprime", StrainMode::Tetragonal),
        ("orthorhombic", StrainMode::Orthorhombic),
        ("ortho", StrainMode::Orthorhombic),
        ("shear", StrainMode::Orthorhombic),
        ("c44", StrainMode::Orthorhombic),
    ];
    /// Parse a CSV name (`volume`/`hydrostatic`, `tetragonal`, `orthorhombic`/`shear`;
    /// as users write it, see [`crate::names`]).
    pub fn parse(s: &str) -> Option<StrainMode> {
        crate::names::pick("strain mode", s, Self::NAMES).ok()
    }
}

/// One DFT (or other) total-energy result for a strained cell. SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EnergyPoint {
    /// Deformation mode.
    pub mode: StrainMode,
    /// ⟨100⟩ direction the strain was applied along (0, 1, 2), for SQS averaging.
    pub axis: usize,
    /// Strain parameter δ (dimensionless); for `Volume` it may be 0 while the volume varies.
    pub strain: f64,
    /// Cell volume, m³.
    pub volume_m3: f64,
    /// Cell energy, J.
    pub energy_j: f64,
}

/// How the bulk modulus entering C₁₁ and C₁₂ is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BulkModel {
    /// The seed's V₀·d²E/dV² of a polynomial fit (Eq. 12).
    #[default]
    Polynomial,
    /// Third-order Birch–Murnaghan B₀.
    BirchMurnaghan,
}

impl BulkModel {
    /// The scene's names (matched by [`crate::names`]).
    pub const NAMES: &'static [(&'static str, BulkModel)] =
        &[("polynomial", BulkModel::Polynomial), ("birch_murnaghan", BulkModel::BirchMurnaghan)];
}

impl<'de> Deserialize<'de> for BulkModel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        crate::names::deserialize(d, "bulk model", Self::NAMES)
    }
}

/// Fit options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Polynomial order of E(δ) and of the E(V) polynomial (≥ 2).
    pub poly_order: usize,
    /// Only points with |δ| ≤ max_strain (for `Volume`: |(V/V_ref)^{1/3} − 1|) are used.
    pub max_strain: Option<f64>,
    /// Which bulk modulus enters C₁₁ and C₁₂.
    pub bulk: BulkModel,
    /// Compute the order/strain-range convergence table.
    pub convergence: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self { poly_order: 4, max_strain: None, bulk: BulkModel::Polynomial, convergence: true }
    }
}

/// A value with its standard error, SI (Pa for moduli).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Value.
    pub value: f64,
    /// Standard error (1σ) from the fit.
    pub stderr: f64,
}

/// Fit of one strain mode along one axis.
#[derive(Debug, Clone, Serialize)]
pub struct ModeFit {
    /// Mode.
    pub mode: StrainMode,
    /// Axis (0..3).
    pub axis: usize,
    /// Modulus a₂/(2V), Pa (C′ or C₄₄).
    pub modulus: Estimate,
    /// Polynomial coefficients a₀..a_p of E(δ), J.
    pub coef: Vec<f64>,
    /// Mean cell volume, m³.
    pub volume_m3: f64,
    /// Strains used.
    pub strain: Vec<f64>,
    /// Energies used, J.
    pub energy_j: Vec<f64>,
    /// Residuals, J.
    pub residuals: Vec<f64>,
    /// Indices of the points used (into the input slice).
    pub index: Vec<usize>,
}

/// One row of the convergence table.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    /// Which modulus: "B", "Cprime", "C44".
    pub quantity: String,
    /// Polynomial order.
    pub order: usize,
    /// Maximum |strain| used.
    pub max_strain: f64,
    /// Points used.
    pub n: usize,
    /// Value, Pa (averaged over axes).
    pub value: f64,
    /// Standard error, Pa.
    pub stderr: f64,
}

/// Convergence summary of one modulus.
#[derive(Debug, Clone, Serialize)]
pub struct Convergence {
    /// "B", "Cprime", "C44".
    pub quantity: String,
    /// Largest |value − chosen|/chosen over rows of order ≥ the chosen order.
    pub variation_rel: f64,
    /// `variation_rel` below 1 % (or within 2 standard errors).
    pub converged: bool,
}

/// The cubic constants from energy–strain data.
#[derive(Debug, Clone, Serialize)]
pub struct CubicFit {
    /// Bulk modulus from the seed's polynomial curvature (Eq. 12), Pa.
    pub b: Estimate,
    /// Bulk modulus from the third-order Birch–Murnaghan fit, Pa.
    pub b_bm3: Estimate,
    /// Tetragonal shear modulus C′ (Eq. 15), Pa, averaged over axes.
    pub cprime: Estimate,
    /// C₄₄ (Eq. 18), Pa, averaged over axes.
    pub c44: Estimate,
    /// C₁₁ = B + 4C′/3, Pa.
    pub c11: Estimate,
    /// C₁₂ = B − 2C′/3, Pa.
    pub c12: Estimate,
    /// The E(V) polynomial fit.
    pub eos_poly: EosFit,
    /// The Birch–Murnaghan fit.
    pub eos_bm3: EosFit,
    /// Volumes of the E(V) points, m³.
    pub eos_volume_m3: Vec<f64>,
    /// Energies of the E(V) points, J.
    pub eos_energy_j: Vec<f64>,
    /// Per-axis fits of the strain modes.
    pub modes: Vec<ModeFit>,
    /// Spread (max − min) of C′ over axes, Pa (0 for one axis).
    pub cprime_axis_spread: f64,
    /// Spread of C₄₄ over axes, Pa.
    pub c44_axis_spread: f64,
    /// Order / strain-range table.
    pub convergence: Vec<ConvergenceRow>,
    /// Convergence summaries.
    pub convergence_summary: Vec<Convergence>,
    /// The options used.
    pub options: FitOptions,
}

/// Where the points came from, for error messages: file and 1-based line per point.
#[derive(Debug, Clone)]
pub struct Origin {
    /// Data file (or folder of runs).
    pub file: PathBuf,
    /// Line (or row) of each point, same order as the points.
    pub lines: Vec<usize>,
}

fn locate(err: Error, origin: Option<&Origin>, idx: &[usize], field: &str) -> Error {
    let Some(o) = origin else {
        return match err {
            Error::Numerical { context, msg } if !idx.is_empty() => Error::Numerical {
                context,
                msg: format!("{msg} (points {}–{})", idx[0], idx[idx.len() - 1]),
            },
            e => e,
        };
    };
    let msg = match err {
        Error::Numerical { context, msg } => format!("{context}: {msg}"),
        e => e.to_string(),
    };
    let lines: Vec<usize> = idx.iter().filter_map(|&i| o.lines.get(i).copied()).collect();
    let extra = if lines.len() > 1 {
        format!(" (rows on lines {})", lines.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(", "))
    } else {
        String::new()
    };
    Error::input(&o.file, lines.first().copied(), Some(field), format!("{msg}{extra}"))
}

fn volume_strain(v: f64, vref: f64) -> f64 {
    (v / vref).cbrt() - 1.0
}

fn mode_fit(
    points: &[EnergyPoint],
    idx: &[usize],
    order: usize,
    origin: Option<&Origin>,
) -> Result<ModeFit> {
    let mode = points[idx[0]].mode;
    let axis = points[idx[0]].axis;
    let ctx = format!("{} fit (axis {axis})", mode.name());
    let x: Vec<f64> = idx.iter().map(|&i| points[i].strain).collect();
    let e: Vec<f64> = idx.iter().map(|&i| points[i].energy_j).collect();
    let vol = idx.iter().map(|&i| points[i].volume_m3).sum::<f64>() / idx.len() as f64;
    let distinct = {
        let mut s: Vec<f64> = x.clone();
        s.sort_by(f64::total_cmp);
        s.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-12));
        s.len()
    };
    if distinct < 2 {
        return Err(locate(Error::numerical(&ctx, "all strains are equal: the curvature is not determined"), origin, idx, "strain"));
    }
    if idx.len() < order + 2 {
        return Err(locate(
            Error::numerical(
                &ctx,
                format!("{} points for a polynomial of order {order} ({} parameters): need at least {}", idx.len(), order + 1, order + 2),
            ),
            origin,
            idx,
            "strain",
        ));
    }
    if distinct < order + 1 {
        return Err(locate(
            Error::numerical(&ctx, format!("{distinct} distinct strains cannot determine a polynomial of order {order}")),
            origin,
            idx,
            "strain",
        ));
    }
    let e_ref = e.iter().copied().fold(f64::INFINITY, f64::min);
    let y: Vec<f64> = e.iter().map(|v| v - e_ref).collect();
    let f = polyfit(&x, &y, order, &ctx).map_err(|er| locate(er, origin, idx, "energy"))?;
    let a2 = f.coef[2];
    let m = a2 / (2.0 * vol);
    if !(m > 0.0) {
        let name = if mode == StrainMode::Tetragonal { "C′" } else { "C44" };
        return Err(locate(
            Error::numerical(
                &ctx,
                format!("negative curvature: {name} = {:.2} GPa ≤ 0, the lattice is unstable under this strain", m / 1e9),
            ),
            origin,
            idx,
            "energy",
        ));
    }
    let mut coef = f.coef.clone();
    coef[0] += e_ref;
    Ok(ModeFit {
        mode,
        axis,
        modulus: Estimate { value: m, stderr: f.se(2) / (2.0 * vol) },
        coef,
        volume_m3: vol,
        strain: x,
        energy_j: e,
        residuals: f.residuals,
        index: idx.to_vec(),
    })
}

fn average(fits: &[&ModeFit]) -> (Estimate, f64) {
    let n = fits.len() as f64;
    let v = fits.iter().map(|f| f.modulus.value).sum::<f64>() / n;
    let se = fits.iter().map(|f| f.modulus.stderr.powi(2)).sum::<f64>().sqrt() / n;
    let (lo, hi) = fits
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), f| (a.min(f.modulus.value), b.max(f.modulus.value)));
    (Estimate { value: v, stderr: se }, hi - lo)
}

struct Core {
    eos_poly: EosFit,
    eos_bm3: EosFit,
    vol_idx: Vec<usize>,
    modes: Vec<ModeFit>,
    cprime: (Estimate, f64),
    c44: (Estimate, f64),
}

fn core(points: &[EnergyPoint], order: usize, max_strain: Option<f64>, origin: Option<&Origin>, need_bm3: bool) -> Result<Core> {
    // Volume points.
    let vol_all: Vec<usize> = (0..points.len()).filter(|&i| points[i].mode == StrainMode::Volume).collect();
    if vol_all.is_empty() {
        return Err(locate(Error::numerical("energy–strain fit", "no `volume` points: the bulk modulus needs an E(V) series"), origin, &[], "mode"));
    }
    let vmin_i = *vol_all.iter().min_by(|&&a, &&b| points[a].energy_j.total_cmp(&points[b].energy_j)).unwrap_or(&vol_all[0]);
    let vref = points[vmin_i].volume_m3;
    let vol_idx: Vec<usize> = vol_all
        .iter()
        .copied()
        .filter(|&i| {
            let s = if points[i].strain != 0.0 { points[i].strain } else { volume_strain(points[i].volume_m3, vref) };
            max_strain.is_none_or(|m| s.abs() <= m * (1.0 + 1e-9))
        })
        .collect();
    let vv: Vec<f64> = vol_idx.iter().map(|&i| points[i].volume_m3).collect();
    let ve: Vec<f64> = vol_idx.iter().map(|&i| points[i].energy_j).collect();
    {
        let mut s = vv.clone();
        s.sort_by(f64::total_cmp);
        s.dedup();
        if s.len() < 2 {
            return Err(locate(Error::numerical("E(V) fit", "all volumes are equal: B is not determined"), origin, &vol_idx, "volume"));
        }
    }
    let eos_poly = fit_eos(&vv, &ve, EosKind::Polynomial, order).map_err(|e| locate(e, origin, &vol_idx, "energy"))?;
    let eos_bm3 = if need_bm3 {
        fit_eos(&vv, &ve, EosKind::BirchMurnaghan3, 3).map_err(|e| locate(e, origin, &vol_idx, "energy"))?
    } else {
        eos_poly.clone()
    };
    // Strain modes, grouped by (mode, axis).
    let mut groups: BTreeMap<(StrainMode, usize), Vec<usize>> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        if p.mode != StrainMode::Volume && max_strain.is_none_or(|m| p.strain.abs() <= m * (1.0 + 1e-9)) {
            groups.entry((p.mode, p.axis)).or_default().push(i);
        }
    }
    let mut modes = Vec::new();
    for idx in groups.values() {
        modes.push(mode_fit(points, idx, order, origin)?);
    }
    let pick = |m: StrainMode| modes.iter().filter(|f| f.mode == m).collect::<Vec<_>>();
    let tet = pick(StrainMode::Tetragonal);
    let ort = pick(StrainMode::Orthorhombic);
    if tet.is_empty() {
        return Err(locate(Error::numerical("energy–strain fit", "no `tetragonal` points: C′ needs the tetragonal series (Eq. 13)"), origin, &[], "mode"));
    }
    if ort.is_empty() {
        return Err(locate(Error::numerical("energy–strain fit", "no `orthorhombic` points: C44 needs the orthorhombic series (Eq. 16)"), origin, &[], "mode"));
    }
    let cprime = average(&tet);
    let c44 = average(&ort);
    Ok(Core { eos_poly, eos_bm3, vol_idx, modes, cprime, c44 })
}

fn check_points(points: &[EnergyPoint], origin: Option<&Origin>) -> Result<()> {
    for (i, p) in points.iter().enumerate() {
        let bad = if !p.strain.is_finite() {
            Some(("strain", p.strain))
        } else if !p.volume_m3.is_finite() || p.volume_m3 <= 0.0 {
            Some(("volume", p.volume_m3))
        } else if !p.energy_j.is_finite() {
            Some(("energy", p.energy_j))
        } else {
            None
        };
        if let Some((field, v)) = bad {
            let e = Error::numerical("energy–strain data", format!("{field} of point {i} is {v}: expected a finite (positive for volume) number"));
            return Err(locate(e, origin, &[i], field));
        }
        if p.axis > 2 {
            return Err(locate(Error::numerical("energy–strain data", format!("axis {} of point {i}: expected 0, 1 or 2", p.axis)), origin, &[i], "axis"));
        }
    }
    Ok(())
}

/// Fit B, C′, C₄₄ and derive C₁₁, C₁₂ (module docs). Errors name the point indices.
pub fn fit_cubic(points: &[EnergyPoint], opts: &FitOptions) -> Result<CubicFit> {
    fit_cubic_located(points, opts, None)
}

/// As [`fit_cubic`], with errors naming the data file and line of the offending rows.
pub fn fit_cubic_located(points: &[EnergyPoint], opts: &FitOptions, origin: Option<&Origin>) -> Result<CubicFit> {
    if opts.poly_order < 2 || opts.poly_order > 8 {
        return Err(Error::invalid("poly_order", format!("{}: expected 2 ≤ order ≤ 8", opts.poly_order)));
    }
    if let Some(m) = opts.max_strain {
        if !(m > 0.0 && m < 0.5) {
            return Err(Error::invalid("max_strain", format!("{m}: expected 0 < max_strain < 0.5")));
        }
    }
    check_points(points, origin)?;
    let c = core(points, opts.poly_order, opts.max_strain, origin, true)?;
    let b_sel = match opts.bulk {
        BulkModel::Polynomial => c.eos_poly.b,
        BulkModel::BirchMurnaghan => c.eos_bm3.b,
    };
    let (cp, _) = c.cprime;
    let c11 = Estimate {
        value: b_sel.value + 4.0 * cp.value / 3.0,
        stderr: (b_sel.stderr.powi(2) + (4.0 / 3.0 * cp.stderr).powi(2)).sqrt(),
    };
    let c12 = Estimate {
        value: b_sel.value - 2.0 * cp.value / 3.0,
        stderr: (b_sel.stderr.powi(2) + (2.0 / 3.0 * cp.stderr).powi(2)).sqrt(),
    };
    let (convergence, convergence_summary) = if opts.convergence {
        convergence_table(points, opts, &c)
    } else {
        (vec![], vec![])
    };
    let vol_idx = c.vol_idx.clone();
    Ok(CubicFit {
        b: c.eos_poly.b,
        b_bm3: c.eos_bm3.b,
        cprime: cp,
        c44: c.c44.0,
        c11,
        c12,
        eos_volume_m3: vol_idx.iter().map(|&i| points[i].volume_m3).collect(),
        eos_energy_j: vol_idx.iter().map(|&i| points[i].energy_j).collect(),
        eos_poly: c.eos_poly,
        eos_bm3: c.eos_bm3,
        modes: c.modes,
        cprime_axis_spread: c.cprime.1,
        c44_axis_spread: c.c44.1,
        convergence,
        convergence_summary,
        options: opts.clone(),
    })
}

/// Refit over polynomial orders 2..=6 and the distinct strain ranges of the data.
fn convergence_table(points: &[EnergyPoint], opts: &FitOptions, chosen: &Core) -> (Vec<ConvergenceRow>, Vec<Convergence>) {
    // Strain ranges: distinct |δ| of the strain modes, the largest five.
    let mut ranges: Vec<f64> = points
        .iter()
        .filter(|p| p.mode != StrainMode::Volume && p.strain != 0.0)
        .map(|p| p.strain.abs())
        .filter(|s| opts.max_strain.is_none_or(|m| *s <= m * (1.0 + 1e-9)))
        .collect();
    ranges.sort_by(f64::total_cmp);
    ranges.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
    let ranges: Vec<f64> = ranges.iter().rev().take(5).rev().copied().collect();
    let mut rows = Vec::new();
    for order in 2..=6usize {
        for &r in &ranges {
            // Volume points: same relative range in linear strain; keep all when fewer.
            if let Ok(c) = core(points, order, Some(r), None, false) {
                let n_tet: usize = c.modes.iter().filter(|m| m.mode == StrainMode::Tetragonal).map(|m| m.index.len()).sum();
                let n_ort: usize = c.modes.iter().filter(|m| m.mode == StrainMode::Orthorhombic).map(|m| m.index.len()).sum();
                rows.push(ConvergenceRow { quantity: "B".into(), order, max_strain: r, n: c.vol_idx.len(), value: c.eos_poly.b.value, stderr: c.eos_poly.b.stderr });
                rows.push(ConvergenceRow { quantity: "Cprime".into(), order, max_strain: r, n: n_tet, value: c.cprime.0.value, stderr: c.cprime.0.stderr });
                rows.push(ConvergenceRow { quantity: "C44".into(), order, max_strain: r, n: n_ort, value: c.c44.0.value, stderr: c.c44.0.stderr });
            }
        }
    }
    let summary = [("B", chosen.eos_poly.b), ("Cprime", chosen.cprime.0), ("C44", chosen.c44.0)]
        .iter()
        .map(|(q, est)| {
            let mut var: f64 = 0.0;
            let mut within = true;
            for r in rows.iter().filter(|r| r.quantity == *q && r.order >= opts.poly_order && r.n >= r.order + 3) {
                let d = (r.value - est.value).abs();
                var = var.max(d / est.value.abs());
                if d > 2.0 * (r.stderr.powi(2) + est.stderr.powi(2)).sqrt() {
                    within = false;
                }
            }
            Convergence { quantity: q.to_string(), variation_rel: var, converged: var < 0.01 || within }
        })
        .collect();
    (rows, summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact quadratic energies of a cubic crystal (no higher-order terms).
    fn harmonic(c11: f64, c12: f64, c44: f64) -> Vec<EnergyPoint> {
        let v0 = 45e-30;
        let b = (c11 + 2.0 * c12) / 3.0;
        let cp = (c11 - c12) / 2.0;
        let mut pts = Vec::new();
        for i in -4..=4 {
            let d = 0.005 * i as f64;
            let v = v0 * (1.0 + d).powi(3);
            // E = V0 * B/2 * (ΔV/V0)² is V0 E'' = B at V0.
            pts.push(EnergyPoint { mode: StrainMode::Volume, axis: 0, strain: 0.0, volume_m3: v, energy_j: 0.5 * b / v0 * (v - v0).powi(2) });
            pts.push(EnergyPoint { mode: StrainMode::Tetragonal, axis: 0, strain: d, volume_m3: v0, energy_j: 2.0 * v0 * cp * d * d });
            pts.push(EnergyPoint { mode: StrainMode::Orthorhombic, axis: 0, strain: d, volume_m3: v0, energy_j: 2.0 * v0 * c44 * d * d });
        }
        pts
    }

    #[test]
    fn harmonic_energies_give_exact_constants() {
        let pts = harmonic(250e9, 150e9, 120e9);
        let f = fit_cubic(&pts, &FitOptions::default()).unwrap();
        assert!((f.c11.value / 250e9 - 1.0).abs() < 1e-6, "{:?}", f.c11);
        assert!((f.c12.value / 150e9 - 1.0).abs() < 1e-6, "{:?}", f.c12);
        assert!((f.c44.value / 120e9 - 1.0).abs() < 1e-9);
        assert!((f.cprime.value / 50e9 - 1.0).abs() < 1e-9);
        assert!(!f.convergence.is_empty());
    }

    #[test]
    fn negative_curvature_is_refused_as_unstable() {
        let pts = harmonic(150e9, 250e9, 120e9); // C11 < C12: C' < 0
        let e = fit_cubic(&pts, &FitOptions::default()).unwrap_err().to_string();
        assert!(e.contains("unstable") && e.contains("C′"), "{e}");
    }

    #[test]
    fn all_equal_strains_and_too_few_points_are_refused() {
        let mut pts = harmonic(250e9, 150e9, 120e9);
        for p in pts.iter_mut().filter(|p| p.mode == StrainMode::Orthorhombic) {
            p.strain = 0.01;
        }
        let e = fit_cubic(&pts, &FitOptions::default()).unwrap_err().to_string();
        assert!(e.contains("all strains are equal"), "{e}");
        let pts: Vec<EnergyPoint> = harmonic(250e9, 150e9, 120e9).into_iter().filter(|p| p.strain.abs() < 0.006).collect();
        let e = fit_cubic(&pts, &FitOptions::default()).unwrap_err().to_string();
        assert!(e.contains("need at least"), "{e}");
    }

    #[test]
    fn non_finite_energy_is_refused_with_file_and_line() {
        let mut pts = harmonic(250e9, 150e9, 120e9);
        pts[4].energy_j = f64::NAN;
        let o = Origin { file: "e.csv".into(), lines: (0..pts.len()).map(|i| i + 2).collect() };
        let e = fit_cubic_located(&pts, &FitOptions::default(), Some(&o)).unwrap_err().to_string();
        assert!(e.contains("e.csv") && e.contains("line 6") && e.contains("energy"), "{e}");
    }
}
