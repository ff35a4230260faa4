//! The micro stage's polycrystal in the DEM: grains mapped onto the elements, the
//! calibrated crystal in every grain, the polycrystal's stiffness measured and set
//! beside the Voigt and Reuss bounds of the DEM's own single crystal.
//!
//! # Grains onto elements
//!
//! The micro stage's 3-D Laguerre polycrystal ([`Polycrystal`], µm) holds G grains in
//! its box. To put N ≤ G grains into an assembly of volume V (m³), a sub-box of the
//! tessellation of volume N·V_box/G is scaled onto the assembly's box by one factor s
//! (µm per m; the grain shapes are kept): element e at x lies in grain
//! `grain_at(o + s·(x − lo))`, o a seeded corner of the sub-box. The elements thus
//! sample the tessellation at about (elements/N) points per grain; a grain's element
//! volume fraction matches its tessellation volume fraction in the sub-box within that
//! sampling error (tested). The grains that hold elements are numbered 0..G′.
//!
//! **Orientation.** *Textured*: each grain's orientation from the micro stage
//! (sampled from the measured map and swapped to match its misorientation
//! distribution). *Untextured*: a uniformly random rotation per grain (seeded). The
//! quaternion q maps sample to crystal (`crystal = R(q)·sample`), so the crystal axes
//! in the assembly frame are the columns of R(q)ᵀ; the assembly's x is the map's x
//! (the micro stage's loading axis).
//!
//! # Bounds of the DEM crystal
//!
//! With C the DEM's own single-crystal tensor (measured on the same assembly with the
//! same six paths, symmetrised cubic), R_g the grains' axes and f_g their volume
//! fractions, the aggregate's Voigt and Reuss tensors are
//!
//! ```text
//! C_V = Σ f_g R_g(C),      S_R = Σ f_g R_g(C)⁻¹,      C_H = ½ (C_V + S_R⁻¹),
//! ```
//!
//! and the loading-axis (x) Young's modulus and Poisson's ratio of any of them are
//! E = 1/S_xx, ν = −(S_yx + S_zx)/(2 S_xx). For these grains E_R ≤ E ≤ E_V holds for
//! any compatible continuum (Hill 1952); the DEM network is checked against it. For an
//! infinite untextured aggregate the bounds are the isotropic Voigt/Reuss/Hill moduli
//! (K = (C11 + 2C12)/3, G_V = (C11 − C12 + 3C44)/5, G_R = 5(C11 − C12)C44/(4C44 + 3(C11 − C12))).
//!
//! # Grain-boundary strength
//!
//! [`BoundaryStrength`]: a boundary bond's strengths are the interior's times a factor
//! of the disorientation θ: 1 inside a grain and on a coherent Σ3 twin boundary (Brandon
//! criterion), `high_angle` on a random high-angle boundary (θ ≥ θ_l, default 15°), and
//! in between the Read–Shockley shape 1 − (1 − high_angle)·(θ/θ_l)(1 − ln(θ/θ_l)).

use std::time::Instant;

use nalgebra::{Matrix3, Matrix6, Vector3};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::dem_run::{measure, six_paths, BondModel, DemResult, GrainModel, RunConfig};
use super::voigt::{rotate, to_nested};
use crate::dem::anisotropy::Cubic;
use crate::dem::assembly::Assembly;
use crate::dem::grains::GrainField;
use crate::dem::laws::{BoundaryRule, StrengthLaw};
use crate::dem::tensile::specimen::Specimen;
use crate::dem::tensile::{TensileParams, TensileRun};
use crate::error::{Error, Result};
use crate::micro::csl::{classify, Csl};
use crate::micro::orientation::disorientation_angle;
use crate::micro::quat::Quat;
use crate::micro::tessellation::{Laguerre, Polycrystal};

/// A calibrated crystal: imposed constants C* (Pa) and the volumetric term (a, b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crystal {
    /// C* of the imposed bonds, Pa (per unit bond area and length: Pa/m).
    pub cstar: Cubic,
    /// Deviatoric a and volumetric b of the term (zeros: none).
    pub term: [f64; 2],
}

impl Crystal {
    /// The crystal of the calibrate stage's `results.json` → `volumetric`.
    pub fn from_calibrate(path: &std::path::Path) -> Result<Crystal> {
        let v: serde_json::Value = crate::io::read_json(path)?;
        let vj = v.get("volumetric").filter(|x| !x.is_null()).ok_or_else(|| {
            Error::input(path, None, Some("volumetric"), "no volumetric calibration (set calibrate.volumetric = true and rerun the calibrate stage)")
        })?;
        let num = |k: &str| -> Result<f64> {
            vj.get(k).and_then(|x| x.as_f64()).filter(|x| x.is_finite()).ok_or_else(|| Error::input(path, None, Some(&format!("volumetric.{k}")), "expected a number"))
        };
        let r = vj.get("cstar_ratios").and_then(|x| x.as_array()).filter(|a| a.len() == 2);
        let r: Vec<f64> = r
            .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
            .filter(|a: &Vec<f64>| a.len() == 2)
            .ok_or_else(|| Error::input(path, None, Some("volumetric.cstar_ratios"), "expected [C12*/C11*, C44*/C11*]"))?;
        let c11 = num("C11_star_GPa")? * 1e9;
        let c = Crystal { cstar: Cubic { c11, c12: r[0] * c11, c44: r[1] * c11 }, term: [num("deviatoric")?, num("volumetric")?] };
        crate::dem::anisotropy::imposed::k_local_shape(0.3, 0.2, &c.cstar).map_err(|e| Error::input(path, None, Some("volumetric.cstar_ratios"), e.to_string()))?;
        Ok(c)
    }
}

/// A uniform random orientation for each of `n` grains.
pub fn random_orientations(n: usize, seed: u64) -> Vec<Quat> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    (0..n).map(|_| Quat::random(&mut rng)).collect()
}

/// Crystal axes (columns, sample frame) of orientation `q` (sample → crystal).
pub fn axes_of(q: &Quat) -> Matrix3<f64> {
    let m = q.matrix();
    Matrix3::new(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]).transpose()
}

/// A Poisson–Voronoi polycrystal of `grains` grains in a periodic box of 10⁶ µm³ with
/// edges in the proportions `aspect` and uniformly random orientations (when no
/// measured polycrystal is given; give it the assembly's proportions so that a sub-box
/// of all the grains is the whole box).
pub fn voronoi(grains: usize, aspect: [f64; 3], seed: u64) -> Result<Polycrystal> {
    use rand::Rng;
    if grains == 0 {
        return Err(Error::invalid("grains", "need at least one grain"));
    }
    if !aspect.iter().all(|a| a.is_finite() && *a > 0.0) {
        return Err(Error::invalid("aspect", format!("{aspect:?}: need positive proportions")));
    }
    let f = (1e6 / aspect.iter().product::<f64>()).cbrt();
    let l = aspect.map(|a| a * f);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x5eed_9a17);
    let seeds: Vec<[f64; 3]> = (0..grains).map(|_| [rng.gen::<f64>() * l[0], rng.gen::<f64>() * l[1], rng.gen::<f64>() * l[2]]).collect();
    let tess = Laguerre::new(l, true, seeds, vec![0.0; grains])?;
    let v = 1e6 / grains as f64;
    Polycrystal::new(tess, random_orientations(grains, seed ^ 0x0e1e), vec![v; grains], vec![vec![]; grains])
}

/// The polycrystal's grains on an assembly.
#[derive(Debug, Clone)]
pub struct GrainMap {
    /// Grain of every element, axes of every grain (grains holding elements only).
    pub field: GrainField,
    /// Orientation of each grain of `field`.
    pub orientations: Vec<Quat>,
    /// Tessellation grain id of each grain of `field`.
    pub tess_ids: Vec<usize>,
    /// Element volume fraction of each grain of `field`.
    pub element_fraction: Vec<f64>,
    /// Tessellation volume fraction of each grain of `field` in the mapped sub-box
    /// (estimated on a grid of `FRACTION_GRID`³ points).
    pub tess_fraction: Vec<f64>,
    /// Tessellation volume fraction of the sub-box in grains that hold no element.
    pub tess_fraction_unsampled: f64,
    /// The sub-box's corner in the tessellation, µm, and the scale, µm per m.
    pub origin_um: [f64; 3],
    pub um_per_m: f64,
    /// Face-sharing neighbour pairs (g < h, `field` numbering) from the tessellation.
    pub neighbours: Vec<(u32, u32)>,
}

/// Grid points per edge of the tessellation fractions.
pub const FRACTION_GRID: usize = 48;

/// Map `grains` grains of `pc` onto the elements at `x` (radii `radius`) of the box
/// `lo`..`hi` (m); orientations from `pc` (`textured`) or uniformly random.
pub fn map_grains(x: &[Vector3<f64>], radius: &[f64], lo: &Vector3<f64>, hi: &Vector3<f64>, pc: &Polycrystal, grains: usize, textured: bool, seed: u64) -> Result<GrainMap> {
    use rand::Rng;
    let t = &pc.tess;
    let gt = t.len();
    if grains == 0 || grains > gt {
        return Err(Error::invalid("grains", format!("{grains}: the polycrystal holds {gt} grains (ask for 1 to {gt})")));
    }
    let side = hi - lo;
    let vbox: f64 = t.box_um.iter().product();
    let s = (grains as f64 * vbox / gt as f64 / (side.x * side.y * side.z)).cbrt();
    let sub = [side.x * s, side.y * s, side.z * s];
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed ^ 0x0a11_9e0c);
    let mut origin = [0.0; 3];
    for k in 0..3 {
        let room = t.box_um[k] - sub[k];
        if room < -1e-9 * t.box_um[k] && !t.periodic {
            return Err(Error::invalid(
                "grains",
                format!("{grains} grains: the sub-box ({:.1} × {:.1} × {:.1} µm) does not fit the closed tessellation box {:?} µm", sub[0], sub[1], sub[2], t.box_um),
            ));
        }
        origin[k] = if room > 0.0 { rng.gen::<f64>() * room } else { 0.0 };
    }
    let at = |p: &Vector3<f64>| [origin[0] + s * (p.x - lo.x), origin[1] + s * (p.y - lo.y), origin[2] + s * (p.z - lo.z)];
    let tess_of: Vec<usize> = x.iter().map(|p| t.grain_at(at(p))).collect();
    let mut ids: Vec<usize> = tess_of.clone();
    ids.sort_unstable();
    ids.dedup();
    let mut compact = vec![u32::MAX; gt];
    for (k, &g) in ids.iter().enumerate() {
        compact[g] = k as u32;
    }
    let grain: Vec<u32> = tess_of.iter().map(|&g| compact[g]).collect();
    let orientations: Vec<Quat> = if textured {
        ids.iter().map(|&g| pc.orientations[g]).collect()
    } else {
        let all = random_orientations(gt, seed ^ 0x7e87);
        ids.iter().map(|&g| all[g]).collect()
    };
    let field = GrainField { grain, axes: orientations.iter().map(axes_of).collect() };
    field.validate(x.len())?;
    let element_fraction = field.volume_fractions(radius);
    // tessellation fractions on a grid over the sub-box (cell centres)
    let n = FRACTION_GRID;
    let mut count = vec![0usize; gt];
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let f = |a: usize| (a as f64 + 0.5) / n as f64;
                let p = [origin[0] + sub[0] * f(i), origin[1] + sub[1] * f(j), origin[2] + sub[2] * f(k)];
                count[t.grain_at(p)] += 1;
            }
        }
    }
    let total = (n * n * n) as f64;
    let tess_fraction: Vec<f64> = ids.iter().map(|&g| count[g] as f64 / total).collect();
    let tess_fraction_unsampled = 1.0 - tess_fraction.iter().sum::<f64>();
    let mut neighbours = Vec::new();
    for &g in &ids {
        for &h in &pc.neighbours[g] {
            let (a, b) = (compact[g], compact.get(h as usize).copied().unwrap_or(u32::MAX));
            if b != u32::MAX && a < b {
                neighbours.push((a, b));
            }
        }
    }
    Ok(GrainMap { field, orientations, tess_ids: ids, element_fraction, tess_fraction, tess_fraction_unsampled, origin_um: origin, um_per_m: s, neighbours })
}

/// Young's modulus and Poisson's ratio along one axis, Pa.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axial {
    pub e_pa: f64,
    pub nu: f64,
}

/// E = 1/S_aa and ν = −(S_ba + S_ca)/(2 S_aa) of stiffness `c` along axis `a`.
pub fn axial(c: &Matrix6<f64>, a: usize) -> Result<Axial> {
    let s = c.try_inverse().ok_or_else(|| Error::numerical("polycrystal stiffness", "the tensor is singular"))?;
    let (b, cc) = ((a + 1) % 3, (a + 2) % 3);
    let e = 1.0 / s[(a, a)];
    if !(e.is_finite() && e > 0.0) {
        return Err(Error::numerical("polycrystal stiffness", format!("axial compliance S_{a}{a} = {:e} gives no positive modulus", s[(a, a)])));
    }
    Ok(Axial { e_pa: e, nu: -(s[(b, a)] + s[(cc, a)]) / (2.0 * s[(a, a)]) })
}

/// Voigt, Reuss and Hill values along one axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    pub voigt: Axial,
    pub reuss: Axial,
    pub hill: Axial,
}

/// The aggregate bounds (module documentation) of crystal `c` (Pa) in grains with
/// axes `axes` and volume fractions `f`, along axis `a`.
pub fn aggregate_bounds(c: &Matrix6<f64>, axes: &[Matrix3<f64>], f: &[f64], a: usize) -> Result<Bounds> {
    let mut cv = Matrix6::zeros();
    let mut sr = Matrix6::zeros();
    for (q, &w) in axes.iter().zip(f) {
        let cg = rotate(c, q);
        cv += cg * w;
        sr += cg.try_inverse().ok_or_else(|| Error::numerical("crystal stiffness", "the crystal tensor is singular"))? * w;
    }
    let cr = sr.try_inverse().ok_or_else(|| Error::numerical("Reuss average", "the averaged compliance is singular"))?;
    Ok(Bounds { voigt: axial(&cv, a)?, reuss: axial(&cr, a)?, hill: axial(&((cv + cr) * 0.5), a)? })
}

/// The isotropic bounds of an infinite untextured aggregate of cubic crystal `c` (Pa).
pub fn isotropic_bounds(c: &Cubic) -> Bounds {
    let k = (c.c11 + 2.0 * c.c12) / 3.0;
    let d = c.c11 - c.c12;
    let gv = (d + 3.0 * c.c44) / 5.0;
    let gr = 5.0 * d * c.c44 / (4.0 * c.c44 + 3.0 * d);
    let ax = |g: f64| Axial { e_pa: 9.0 * k * g / (3.0 * k + g), nu: (3.0 * k - 2.0 * g) / (2.0 * (3.0 * k + g)) };
    Bounds { voigt: ax(gv), reuss: ax(gr), hill: ax(0.5 * (gv + gr)) }
}

/// Grain-boundary strength by disorientation (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundaryStrength {
    /// Strength factor of a random high-angle boundary (0, 1].
    pub high_angle: f64,
    /// Disorientation from which a boundary is high-angle, degrees.
    pub low_angle_deg: f64,
    /// Strength factor of a coherent Σ3 twin boundary (the interior's: 1).
    pub twin: f64,
}

impl Default for BoundaryStrength {
    fn default() -> Self {
        BoundaryStrength { high_angle: 0.7, low_angle_deg: 15.0, twin: 1.0 }
    }
}

/// What kind of boundary a grain pair forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundaryKind {
    Interior,
    LowAngle,
    Twin,
    HighAngle,
}

impl BoundaryStrength {
    /// Check the factors.
    pub fn validate(&self) -> Result<()> {
        let f = |v: f64| v.is_finite() && v > 0.0 && v <= 10.0;
        if !(f(self.high_angle) && f(self.twin) && self.low_angle_deg > 0.0 && self.low_angle_deg <= 62.8) {
            return Err(Error::invalid("grain-boundary strength", format!("{self:?}: factors in (0, 10], low_angle_deg in (0, 62.8]")));
        }
        Ok(())
    }

    /// The strength factor and kind of the boundary between orientations `a`, `b`.
    pub fn factor(&self, a: &Quat, b: &Quat) -> (f64, BoundaryKind) {
        let th = disorientation_angle(a, b).to_degrees();
        if th < 1e-6 {
            return (1.0, BoundaryKind::Interior);
        }
        if classify(a, b) == Some(Csl::Sigma3) {
            return (self.twin, BoundaryKind::Twin);
        }
        if th >= self.low_angle_deg {
            return (self.high_angle, BoundaryKind::HighAngle);
        }
        let r = th / self.low_angle_deg;
        (1.0 - (1.0 - self.high_angle) * r * (1.0 - r.ln()), BoundaryKind::LowAngle)
    }
}

/// One polycrystal measurement (SI; `E`s along the loading axis x).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct PolyResult {
    /// Grains asked for and grains holding elements.
    pub grains_requested: usize,
    pub grains: usize,
    pub elements: usize,
    pub textured: bool,
    pub rule: BoundaryRule,
    /// Loading-axis E (Pa) and ν, with block standard errors.
    pub e_pa: f64,
    pub e_se_pa: f64,
    pub nu: f64,
    pub nu_se: f64,
    /// E along x, y, z, Pa (the mean has less grain-sampling scatter when untextured).
    pub e_axes_pa: [f64; 3],
    /// The bounds of these grains along x (DEM crystal).
    pub bounds: Bounds,
    /// The mean of E along x, y, z and of the Hill values along them, Pa: less
    /// grain-sampling scatter than one axis for an untextured aggregate.
    pub e_mean_pa: f64,
    pub hill_mean_pa: f64,
    /// Fraction of the live bonds that join two grains.
    pub gb_bond_fraction: f64,
    /// The fitted tensor, GPa.
    pub C_GPa: Vec<Vec<f64>>,
    /// Wall time of the six paths, s.
    pub wall_s: f64,
}

/// Measure the DEM single crystal (axes = assembly axes) on `asm`: the tensor the
/// polycrystal's bounds are built from.
pub fn measure_crystal(asm: &mut Assembly, crystal: &Crystal, cfg: &RunConfig) -> Result<DemResult> {
    let c = RunConfig { volumetric: crystal.term, ..cfg.clone() };
    measure(asm, &BondModel::Imposed(crystal.cstar, Matrix3::identity()), &six_paths(), &c)
}

/// Measure the polycrystal `map` of `crystal` on `asm` with boundary rule `rule`; the
/// bounds from `crystal_c` (the DEM crystal's tensor, Pa).
pub fn measure_polycrystal(asm: &mut Assembly, crystal: &Crystal, map: &GrainMap, rule: BoundaryRule, textured: bool, grains_requested: usize, cfg: &RunConfig, crystal_c: &Matrix6<f64>) -> Result<(PolyResult, DemResult)> {
    let t0 = Instant::now();
    let c = RunConfig { volumetric: crystal.term, ..cfg.clone() };
    let gm = GrainModel { cstar: crystal.cstar, field: map.field.clone(), rule };
    let r = measure(asm, &BondModel::Grains(Box::new(gm)), &six_paths(), &c)?;
    let gb = map.field.boundary_fraction(&asm.sim.bonds);
    let ax = axial(&r.c, 0)?;
    let blocks: Vec<Axial> = r.block_c.iter().map(|b| axial(b, 0)).collect::<Result<_>>()?;
    let se = |v: &dyn Fn(&Axial) -> f64| {
        let n = blocks.len() as f64;
        let m = blocks.iter().map(v).sum::<f64>() / n;
        (blocks.iter().map(|b| (v(b) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
    };
    let cub = Cubic::symmetrise(crystal_c).matrix();
    let bounds = aggregate_bounds(&cub, &map.field.axes, &map.element_fraction, 0)?;
    let e_axes = [axial(&r.c, 0)?.e_pa, axial(&r.c, 1)?.e_pa, axial(&r.c, 2)?.e_pa];
    let mut hill_mean = 0.0;
    for a in 0..3 {
        hill_mean += aggregate_bounds(&cub, &map.field.axes, &map.element_fraction, a)?.hill.e_pa / 3.0;
    }
    let out = PolyResult {
        grains_requested,
        grains: map.field.len(),
        elements: asm.sim.elements.len(),
        textured,
        rule,
        e_pa: ax.e_pa,
        e_se_pa: se(&|a| a.e_pa),
        nu: ax.nu,
        nu_se: se(&|a| a.nu),
        e_axes_pa: e_axes,
        bounds,
        e_mean_pa: e_axes.iter().sum::<f64>() / 3.0,
        hill_mean_pa: hill_mean,
        gb_bond_fraction: gb,
        C_GPa: to_nested(&r.c, 1e-9),
        wall_s: t0.elapsed().as_secs_f64(),
    };
    Ok((out, r))
}

/// The DEM single crystal of a polycrystal study.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct CrystalRun {
    /// Cubic constants (symmetrised), GPa, with block standard errors.
    pub C_GPa: [f64; 3],
    pub se_GPa: [f64; 3],
    /// E along ⟨100⟩ and ⟨111⟩, GPa.
    pub E100_GPa: f64,
    pub E111_GPa: f64,
    /// Isotropic Voigt, Reuss, Hill bounds of an infinite untextured aggregate.
    pub isotropic: Bounds,
    /// The full tensor (Pa; not serialised).
    #[serde(skip)]
    pub c: Matrix6<f64>,
    /// Wall time of the six paths, s.
    pub wall_s: f64,
}

impl CrystalRun {
    /// From a six-path measurement.
    pub fn of(r: &DemResult) -> CrystalRun {
        let k = r.cubic;
        let s11 = (k.c11 + k.c12) / ((k.c11 - k.c12) * (k.c11 + 2.0 * k.c12));
        let s12 = -k.c12 / ((k.c11 - k.c12) * (k.c11 + 2.0 * k.c12));
        let s44 = 1.0 / k.c44;
        let e111 = 1.0 / (s11 - 2.0 * (s11 - s12 - 0.5 * s44) / 3.0);
        CrystalRun {
            C_GPa: [k.c11 * 1e-9, k.c12 * 1e-9, k.c44 * 1e-9],
            se_GPa: [r.standard_error.c11 * 1e-9, r.standard_error.c12 * 1e-9, r.standard_error.c44 * 1e-9],
            E100_GPa: 1e-9 / s11,
            E111_GPa: e111 * 1e-9,
            isotropic: isotropic_bounds(&k),
            c: r.c,
            wall_s: r.wall_s,
        }
    }
}

/// Map `grains` grains of `pc` onto `asm` and measure them with `rule`.
#[allow(clippy::too_many_arguments)]
pub fn run_one(asm: &mut Assembly, crystal: &Crystal, crystal_c: &Matrix6<f64>, pc: &Polycrystal, grains: usize, textured: bool, rule: BoundaryRule, seed: u64, cfg: &RunConfig) -> Result<(PolyResult, GrainMap)> {
    let map = map_grains(&asm.sim.elements.x, &asm.sim.elements.radius, &asm.lo, &asm.hi, pc, grains, textured, seed)?;
    let (r, _) = measure_polycrystal(asm, crystal, &map, rule, textured, grains, cfg, crystal_c)?;
    Ok((r, map))
}

/// Per-element fields of a mapped polycrystal for ParaView: `grain_id` and the Bunge
/// angles (degrees) of the element's grain; per bond: `grain_boundary` (0/1).
pub fn vtu_fields(map: &GrainMap, bonds: &crate::dem::Bonds) -> (Vec<(String, usize, Vec<f64>)>, Vec<(String, Vec<f64>)>) {
    let e = map.field.grain.len();
    let gid: Vec<f64> = map.field.grain.iter().map(|&g| map.tess_ids[g as usize] as f64).collect();
    let mut ang = Vec::with_capacity(3 * e);
    for &g in &map.field.grain {
        ang.extend(crate::micro::orientation::to_bunge(&map.orientations[g as usize]).map(f64::to_degrees));
    }
    let gb: Vec<f64> = (0..bonds.len()).map(|b| map.field.is_boundary(bonds, b) as u8 as f64).collect();
    (vec![("grain_id".into(), 1, gid), ("bunge_deg".into(), 3, ang)], vec![("grain_boundary".into(), gb)])
}

/// The dimensionless factor the imposed law's moduli carry on a bond list:
/// Π = (1/V)·Σ_b A_b ℓ0_b² / R_c, with R_c the mean bond radius. The law's stiffness is
/// k = C*/(2R_c)·K̂ (Eq. 23), so a mean-field modulus is C*·Π times a function of the
/// directions alone: the element size cancels, the packing (coordination, bond radii
/// and lengths) does not. A crystal calibrated on one packing keeps its moduli on
/// another when C* is scaled by Π_calibration/Π_other.
pub fn bond_prefactor(bonds: &crate::dem::Bonds, volume: f64) -> f64 {
    let (mut s, mut rc, mut n) = (0.0, 0.0, 0usize);
    for b in 0..bonds.len() {
        if bonds.kn[b] == 0.0 && bonds.ks[b] == 0.0 {
            continue;
        }
        s += std::f64::consts::PI * bonds.radius[b] * bonds.radius[b] * bonds.len0[b] * bonds.len0[b];
        rc += bonds.radius[b];
        n += 1;
    }
    s / volume / (rc / n.max(1) as f64)
}

/// What [`tensile`] runs: the dog-bone with the crystal's bonds.
#[derive(Debug, Clone)]
pub struct TensileGrains<'a> {
    /// The crystal (C* on the calibration packing, `calibration_prefactor` its
    /// [`bond_prefactor`] Π).
    pub crystal: Crystal,
    pub calibration_prefactor: f64,
    /// The polycrystal and the grains wanted; `None`: one crystal with its ⟨100⟩ axes
    /// along the specimen's axes (the tensile axis z).
    pub grains: Option<(&'a Polycrystal, usize)>,
    pub textured: bool,
    pub rule: BoundaryRule,
    pub strength: BoundaryStrength,
    pub seed: u64,
}

/// The dog-bone tensile test of `tp` with the crystal's imposed bonds and term, in one
/// crystal or in grains. Bond strengths: the preset's strength law — for the seed's gap
/// rule (Eq. 60–62) σ_c = βₙ·kₙ·g_max, τ_c = βₛ·kₛ·g_max with each bond's own kₙ, kₛ,
/// so a bond fails at the same gap as in the isotropic model; boundary bonds ×
/// [`BoundaryStrength::factor`]. C* is scaled by the ratio of the
/// calibration packing's [`bond_prefactor`] Π to the specimen's (the specimen's denser
/// bonding after the preprocessing is not in it: Π is taken from the specimen as carved).
pub fn tensile(tp: &TensileParams, g: &TensileGrains, out: Option<&std::path::Path>, mut progress: impl FnMut(f64, &str)) -> Result<(TensileRun, Option<GrainMap>)> {
    tp.validate()?;
    g.strength.validate()?;
    let t0 = Instant::now();
    progress(0.0, "generating the specimen");
    let mut spec = Specimen::generate(&tp.specimen(), tp.seed, |f| progress(0.2 * f, "generating the specimen"))?;
    let generation_s = t0.elapsed().as_secs_f64();
    let iso = tp.material().strength;
    let scale = g.calibration_prefactor / bond_prefactor(&spec.sim.bonds, spec.sim.reference_volume);
    let cstar = g.crystal.cstar.scaled(scale);
    let (lo, hi) = spec.sim.elements.bounds();
    let map = match g.grains {
        Some((pc, n)) => Some(map_grains(&spec.sim.elements.x, &spec.sim.elements.radius, &lo, &hi, pc, n, g.textured, g.seed)?),
        None => None,
    };
    let field = match &map {
        Some(m) => m.field.clone(),
        None => GrainField { grain: vec![0; spec.sim.elements.len()], axes: vec![Matrix3::identity()] },
    };
    let qs: Vec<Quat> = map.as_ref().map(|m| m.orientations.clone()).unwrap_or_else(|| vec![Quat::new(1.0, 0.0, 0.0, 0.0)]);
    let bs = g.strength;
    let strength = move |a: u32, b: u32| -> StrengthLaw {
        let f = if a == b { 1.0 } else { bs.factor(&qs[a as usize], &qs[b as usize]).0 };
        match iso {
            StrengthLaw::Gap { beta_n, beta_s, g_max } => StrengthLaw::Gap { beta_n: beta_n * f, beta_s: beta_s * f, g_max },
            StrengthLaw::Stress { sigma_c, tau_c } => StrengthLaw::Stress { sigma_c: sigma_c * f, tau_c: tau_c * f },
            StrengthLaw::Unbreakable => StrengthLaw::Unbreakable,
        }
    };
    let gm = GrainModel { cstar, field, rule: g.rule };
    let neighbours = map.as_ref().map(|m| m.neighbours.clone()).unwrap_or_default();
    let mats = super::dem_run::assign_grains(&mut spec.sim, &gm, &strength, &neighbours)?;
    spec.grains = Some(mats);
    let p = TensileParams { volumetric: g.crystal.term, ..tp.clone() };
    let run = crate::dem::tensile::run_on(spec, &p, out, generation_s, t0, progress)?;
    Ok((run, map))
}

/// Count of the boundary kinds among grain pairs that meet in `map` ([`BoundaryStrength::factor`]).
pub fn boundary_kinds(map: &GrainMap, bonds: &crate::dem::Bonds, s: &BoundaryStrength) -> [usize; 4] {
    let mut n = [0usize; 4];
    for b in 0..bonds.len() {
        let (g, h) = (map.field.grain[bonds.i[b] as usize], map.field.grain[bonds.j[b] as usize]);
        let k = if g == h { BoundaryKind::Interior } else { s.factor(&map.orientations[g as usize], &map.orientations[h as usize]).1 };
        n[k as usize] += 1;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The aggregate bounds of random grains approach the isotropic ones, and order.
    #[test]
    fn aggregate_bounds_order_and_approach_the_isotropic_bounds() {
        let c = Cubic { c11: 225.2e9, c12: 146.7e9, c44: 104.0e9 };
        let qs = random_orientations(4000, 3);
        let axes: Vec<Matrix3<f64>> = qs.iter().map(axes_of).collect();
        let f = vec![1.0 / 4000.0; 4000];
        let b = aggregate_bounds(&c.matrix(), &axes, &f, 0).unwrap();
        let iso = isotropic_bounds(&c);
        assert!(b.reuss.e_pa < b.hill.e_pa && b.hill.e_pa < b.voigt.e_pa);
        for (x, y) in [(b.voigt.e_pa, iso.voigt.e_pa), (b.reuss.e_pa, iso.reuss.e_pa), (b.hill.e_pa, iso.hill.e_pa)] {
            assert!((x / y - 1.0).abs() < 0.01, "{x:e} vs {y:e}");
        }
        // the elastic stage's Hill estimate for these constants (Nimonic 75, 873 K)
        assert!((iso.hill.e_pa * 1e-9 - 185.9).abs() < 1.0, "{}", iso.hill.e_pa * 1e-9);
        // one grain: all three are the crystal's directional modulus, E⟨100⟩ = 1/S11
        let one = aggregate_bounds(&c.matrix(), &[Matrix3::identity()], &[1.0], 0).unwrap();
        let s11 = (c.c11 + c.c12) / ((c.c11 - c.c12) * (c.c11 + 2.0 * c.c12));
        for e in [one.voigt.e_pa, one.reuss.e_pa, one.hill.e_pa] {
            assert!((e * s11 - 1.0).abs() < 1e-9);
        }
    }

    /// Axes follow the quaternion's passive convention: the crystal direction of x.
    #[test]
    fn axes_map_sample_to_crystal_directions() {
        let q = Quat::from_axis_angle([1.0, 2.0, 0.5], 0.9);
        let a = axes_of(&q);
        let d = q.rotate([1.0, 0.0, 0.0]);
        let n = a.transpose() * Vector3::x();
        assert!((n - Vector3::new(d[0], d[1], d[2])).norm() < 1e-12);
        assert!((a.determinant() - 1.0).abs() < 1e-12);
    }

    /// Interior, twin, low- and high-angle boundaries get their factors.
    #[test]
    fn boundary_strength_by_disorientation() {
        let s = BoundaryStrength::default();
        let g = crate::micro::orientation::from_bunge(0.3, 0.8, 1.1);
        assert_eq!(s.factor(&g, &g), (1.0, BoundaryKind::Interior));
        let twin = Csl::Sigma3.rotation().mul(&g);
        assert_eq!(s.factor(&g, &twin), (1.0, BoundaryKind::Twin));
        let hi = Quat::from_axis_angle([1.0, 0.3, 0.1], 35f64.to_radians()).mul(&g);
        assert_eq!(s.factor(&g, &hi), (0.7, BoundaryKind::HighAngle));
        let lo = Quat::from_axis_angle([1.0, 0.3, 0.1], 5f64.to_radians()).mul(&g);
        let (f, k) = s.factor(&g, &lo);
        assert_eq!(k, BoundaryKind::LowAngle);
        let r: f64 = 5.0 / 15.0;
        assert!((f - (1.0 - 0.3 * r * (1.0 - r.ln()))).abs() < 1e-6 && f > 0.7 && f < 1.0, "{f}");
    }
}
