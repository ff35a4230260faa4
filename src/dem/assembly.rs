//! Assembly generation (seed §2.2.4.2).
//!
//! 1. **Placement.** `N` radii uniform over `[R̄ − ΔR/2, R̄ + ΔR/2]` (ΔR = R̄/6 by
//!    default); the box side follows from the target void fraction φ (0.40):
//!    `L³·(1 − φ) = Σ (4/3)πRᵢ³`. Centres are drawn uniformly in the box; radii start
//!    at a fraction of their final size.
//! 2. **Relaxation by radius expansion.** With linear frictional contacts, six planar
//!    walls and local damping, the radii grow linearly to their final values and the
//!    assembly is then relaxed until its kinetic energy is a small fraction of the
//!    elastic contact energy (damped dynamics, no gravity).
//! 3. **Bonding.** Every pair with gap `|xⱼ − xᵢ| − Rᵢ − Rⱼ ≤ g_max` (Eq. 8; default
//!    g_max = 0.17·R̄, the seed's MRV value) gets a stress-free parallel bond. Elements
//!    left without any bond ("floaters") are removed.
//! 4. **Walls removed, contacts off** (zero element stiffness, §2.2.4.1). The elements
//!    within `g_max` of each wall become that face's grip set.
//!
//! Reported: elements, bonds, mean coordination 2·bonds/elements, the coordination
//! against g_max (Figure 48b), the nominal void fraction `1 − ΣVᵢ/V_box`, and the
//! generation wall time. Everything follows from the seed; any thread count gives the
//! same assembly.

use std::time::Instant;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::bonds::Bonds;
use super::contacts::{ContactModel, Contacts, Wall};
use super::elements::Elements;
use super::loading::Grip;
use super::neighbor::CellGrid;
use super::sim::{SimParams, Simulation};
use crate::error::{Error, Result};

/// Parameters of an assembly.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct AssemblyParams {
    /// Number of elements placed.
    pub elements: usize,
    /// Mean element radius R̄, m.
    pub mean_radius_m: f64,
    /// Width of the radius distribution ΔR / R̄ (seed: 1/6).
    pub radius_width_rel: f64,
    /// Target void fraction φ (seed: 0.40).
    pub void_fraction: f64,
    /// Box proportions (x, y, z); the volume follows from φ.
    pub aspect: [f64; 3],
    /// Element density, kg/m³.
    pub density_kg_m3: f64,
    /// Mass-scaling factor.
    pub mass_scale: f64,
    /// Bonding gap cutoff g_max / R̄ (Eq. 8; seed MRV: 0.17).
    pub gap_max_rel: f64,
    /// Bond radius multiplier λ.
    pub bond_radius_factor: f64,
    /// Bond modulus E_b, Pa: kₙ = E_b/(Rᵢ + Rⱼ) (PFC convention), Pa/m.
    pub bond_modulus_Pa: f64,
    /// kₛ / kₙ of the bonds (0.2 puts the assembly's Poisson ratio in the seed's
    /// 0.18–0.25 band, §2.2.4.4; 0.3 gives ≈ 0.17).
    pub ks_over_kn: f64,
    /// Friction coefficient of the packing contacts.
    pub packing_friction: f64,
    /// Steps of radius growth.
    pub growth_steps: u64,
    /// Largest number of relaxation steps after growth.
    pub max_relax_steps: u64,
}

impl Default for AssemblyParams {
    fn default() -> Self {
        AssemblyParams {
            elements: 2000,
            mean_radius_m: 1e-3,
            radius_width_rel: 1.0 / 6.0,
            void_fraction: 0.40,
            aspect: [1.0, 1.0, 1.0],
            density_kg_m3: 8370.0,
            mass_scale: 1.0,
            gap_max_rel: 0.17,
            bond_radius_factor: 1.0,
            bond_modulus_Pa: 1e9,
            ks_over_kn: 0.2,
            packing_friction: 0.3,
            growth_steps: 3000,
            max_relax_steps: 4000,
        }
    }
}

impl AssemblyParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        let bad = |k: &str, m: String| Err(Error::invalid(k, m));
        if self.elements < 10 {
            return bad("elements", format!("need at least 10 elements, got {}", self.elements));
        }
        if !(self.mean_radius_m > 0.0 && self.mean_radius_m.is_finite()) {
            return bad("mean_radius_m", format!("must be positive, got {}", self.mean_radius_m));
        }
        if !(0.0..1.0).contains(&self.radius_width_rel) {
            return bad("radius_width_rel", format!("must be in [0, 1), got {}", self.radius_width_rel));
        }
        if !(0.26..0.9).contains(&self.void_fraction) {
            return bad("void_fraction", format!("must be in [0.26, 0.9), got {}", self.void_fraction));
        }
        if self.aspect.iter().any(|a| !(*a > 0.0 && a.is_finite())) {
            return bad("aspect", format!("box proportions must be positive, got {:?}", self.aspect));
        }
        if !(self.density_kg_m3 > 0.0 && self.mass_scale > 0.0) {
            return bad("density_kg_m3", "density and mass scaling must be positive".into());
        }
        if !(0.0..=2.0).contains(&self.gap_max_rel) {
            return bad("gap_max_rel", format!("must be in [0, 2], got {}", self.gap_max_rel));
        }
        if !(self.bond_radius_factor > 0.0 && self.bond_modulus_Pa > 0.0 && self.ks_over_kn >= 0.0) {
            return bad("bond_modulus_Pa", "bond radius factor, modulus must be positive and ks/kn ≥ 0".into());
        }
        Ok(())
    }
}

/// What generation reports.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct GenerationReport {
    /// Elements kept.
    pub elements: usize,
    /// Bonds made.
    pub bonds: usize,
    /// Mean coordination 2·bonds/elements.
    pub coordination: f64,
    /// Nominal void fraction 1 − ΣVᵢ/V_box.
    pub void_fraction: f64,
    /// Unbonded elements removed.
    pub floaters_removed: usize,
    /// Packing steps (growth + relaxation).
    pub packing_steps: u64,
    /// Kinetic / contact elastic energy at the end of relaxation.
    pub final_energy_ratio: f64,
    /// Coordination against g_max/R̄ (Figure 48b).
    pub coordination_curve: Vec<(f64, f64)>,
    /// Generation wall time, s.
    pub wall_s: f64,
}

/// A bonded assembly ready to load.
#[derive(Debug, Clone)]
pub struct Assembly {
    /// The simulation (bonds made, walls removed, contacts off).
    pub sim: Simulation,
    /// Box corner (min), m.
    pub lo: Vector3<f64>,
    /// Box corner (max), m.
    pub hi: Vector3<f64>,
    /// Elements next to each face (−x, +x, −y, +y, −z, +z).
    pub faces: [Vec<u32>; 6],
    /// Generation report.
    pub report: GenerationReport,
}

/// g_max/R̄ values of the coordination curve.
pub const GAP_CURVE: [f64; 12] = [1.7e-4, 0.005, 0.01, 0.02, 0.05, 0.1, 0.17, 0.2, 0.3, 0.4, 0.6, 0.8];

/// Coordination 2·pairs/N of the pairs with gap ≤ g·R̄ for each g of `gaps`.
pub fn coordination_curve(e: &Elements, gaps: &[f64]) -> Vec<(f64, f64)> {
    let rbar = e.mean_radius();
    let gmax = gaps.iter().cloned().fold(0.0, f64::max) * rbar;
    let rmax = e.radius.iter().cloned().fold(0.0, f64::max);
    let grid = CellGrid::build(&e.x, 2.0 * rmax + gmax);
    let pairs = grid.pairs_within_gap(&e.x, &e.radius, gmax);
    let g: Vec<f64> = pairs
        .iter()
        .map(|&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            (e.x[j] - e.x[i]).norm() - e.radius[i] - e.radius[j]
        })
        .collect();
    gaps.iter()
        .map(|&gr| (gr, 2.0 * g.iter().filter(|&&x| x <= gr * rbar).count() as f64 / e.len() as f64))
        .collect()
}

impl Assembly {
    /// Generate an assembly from `p` and `seed`; `progress(fraction)` is called now and then.
    ///
    /// Random placement can leave deep overlaps whose release moves an element by a
    /// large fraction of its radius in one step, which the runaway guard stops. When
    /// that happens the packing is redone from the same placement with a gentle start
    /// (the first 200 steps at a tenth of the usual time step), so every seed gives an
    /// assembly and a given seed always gives the same one.
    pub fn generate(p: &AssemblyParams, seed: u64, mut progress: impl FnMut(f64)) -> Result<Assembly> {
        match Self::generate_with(p, seed, false, &mut progress) {
            Err(Error::Numerical { msg, .. }) if msg.contains("runaway") => {
                tracing::info!("packing diverged ({msg}); repacking with a gentle start");
                Self::generate_with(p, seed, true, &mut progress)
            }
            r => r,
        }
    }

    fn generate_with(p: &AssemblyParams, seed: u64, gentle: bool, progress: &mut impl FnMut(f64)) -> Result<Assembly> {
        p.validate()?;
        let t0 = Instant::now();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let rbar = p.mean_radius_m;
        let w = p.radius_width_rel * rbar;
        let radius: Vec<f64> = (0..p.elements).map(|_| rbar - 0.5 * w + w * rng.gen::<f64>()).collect();
        let vs: f64 = radius.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum();
        let vbox = vs / (1.0 - p.void_fraction);
        let prod: f64 = p.aspect.iter().product();
        let s = (vbox / prod).cbrt();
        let side = Vector3::new(p.aspect[0] * s, p.aspect[1] * s, p.aspect[2] * s);
        let lo = Vector3::zeros();
        let hi = side;
        let s0 = 0.55;
        let x: Vec<Vector3<f64>> = radius
            .iter()
            .map(|r| Vector3::from_fn(|a, _| lo[a] + s0 * r + (side[a] - 2.0 * s0 * r) * rng.gen::<f64>()))
            .collect();
        let mut e = Elements::new(x, radius.clone(), p.density_kg_m3, p.mass_scale);
        for k in 0..e.len() {
            e.radius[k] = s0 * radius[k];
        }
        // Packing contacts: stiffness of a bond-like disc of the mean radius; the result
        // (geometry) does not depend on it.
        let kc = p.bond_modulus_Pa * std::f64::consts::PI * rbar / 2.0;
        let model = ContactModel { kn: kc, ks: 0.5 * kc, friction: 0.0 };
        let mut sim = Simulation::new(e, Bonds::default(), SimParams { local_damping: 0.7, ..SimParams::default() });
        sim.contacts = Some(Contacts::new(model, 0.3 * rbar));
        sim.walls = Wall::box_walls(&lo, &hi, kc);
        sim.sort_morton();
        let final_r: Vec<f64> = {
            // Radii in the current (sorted) order.
            let mut r = vec![0.0; sim.elements.len()];
            for k in 0..r.len() {
                r[k] = radius[sim.elements.id[k] as usize];
            }
            r
        };
        let block = 50u64;
        let mut steps = 0u64;
        // Gentle start (see `generate`): relax deep initial overlaps first at a tenth of
        // the usual step, heavily damped.
        if gentle {
            let safety = sim.params.dt_safety;
            sim.params.dt_safety = 0.1 * safety;
            for _ in 0..4 {
                sim.run(block)?;
                steps += block;
            }
            sim.params.dt_safety = safety;
        }
        let nblocks = p.growth_steps.div_ceil(block).max(1);
        for bk in 0..nblocks {
            let f = s0 + (1.0 - s0) * ((bk + 1) as f64 / nblocks as f64);
            for k in 0..final_r.len() {
                sim.elements.radius[k] = f * final_r[k];
            }
            if bk == nblocks / 2 {
                // Friction on for the second half: a stable, random packing.
                if let Some(c) = &mut sim.contacts {
                    c.model.friction = p.packing_friction;
                }
            }
            if bk % 20 == 19 {
                sim.sort_morton();
            }
            sim.run(block)?;
            steps += block;
            progress(0.8 * (bk + 1) as f64 / nblocks as f64);
        }
        // Relaxation.
        let mut ratio = f64::INFINITY;
        let mut relaxed = 0u64;
        while relaxed < p.max_relax_steps {
            sim.run(block)?;
            relaxed += block;
            steps += block;
            let ke = sim.kinetic_energy();
            let pe = contact_energy(&sim);
            ratio = if pe > 0.0 { ke / pe } else { 0.0 };
            progress(0.8 + 0.15 * relaxed as f64 / p.max_relax_steps as f64);
            if ratio < 1e-6 {
                break;
            }
        }
        sim.sort_morton();
        let curve = coordination_curve(&sim.elements, &GAP_CURVE);
        // Bonding (Eq. 8).
        let gmax = p.gap_max_rel * rbar;
        let rmax = sim.elements.radius.iter().cloned().fold(0.0, f64::max);
        let grid = CellGrid::build(&sim.elements.x, 2.0 * rmax + gmax);
        let pairs = grid.pairs_within_gap(&sim.elements.x, &sim.elements.radius, gmax);
        // Floaters: no partner within g_max.
        let mut deg = vec![0u32; sim.elements.len()];
        for &(i, j) in &pairs {
            deg[i as usize] += 1;
            deg[j as usize] += 1;
        }
        let keep: Vec<u32> = (0..sim.elements.len() as u32).filter(|&k| deg[k as usize] > 0).collect();
        let floaters = sim.elements.len() - keep.len();
        let mut el = sim.elements.clone();
        el.permute(&keep);
        el.v = vec![Vector3::zeros(); el.len()];
        el.w = vec![Vector3::zeros(); el.len()];
        let mut newidx = vec![u32::MAX; deg.len()];
        for (k, &o) in keep.iter().enumerate() {
            newidx[o as usize] = k as u32;
        }
        let pairs: Vec<(u32, u32)> = pairs.iter().map(|&(i, j)| (newidx[i as usize], newidx[j as usize])).collect();
        let mut bonds = Bonds::from_pairs(&el, &pairs, p.bond_radius_factor, 1.0, 1.0)?;
        for b in 0..bonds.len() {
            let (i, j) = (bonds.i[b] as usize, bonds.j[b] as usize);
            let kn = p.bond_modulus_Pa / (el.radius[i] + el.radius[j]);
            bonds.kn[b] = kn;
            bonds.ks[b] = kn * p.ks_over_kn;
        }
        let mut faces: [Vec<u32>; 6] = Default::default();
        let walls = Wall::box_walls(&lo, &hi, 1.0);
        for (f, wall) in walls.iter().enumerate() {
            faces[f] = (0..el.len() as u32).filter(|&k| wall.overlap(&el.x[k as usize], el.radius[k as usize]) >= -gmax).collect();
        }
        let nb = bonds.len();
        let ne = el.len();
        let vs_kept = el.solid_volume();
        let mut out = Simulation::new(el, bonds, SimParams::default());
        out.reference_volume = (hi - lo).product();
        out.centre = (lo + hi) * 0.5;
        progress(1.0);
        let report = GenerationReport {
            elements: ne,
            bonds: nb,
            coordination: 2.0 * nb as f64 / ne as f64,
            void_fraction: 1.0 - vs_kept / (hi - lo).product(),
            floaters_removed: floaters,
            packing_steps: steps,
            final_energy_ratio: ratio,
            coordination_curve: curve,
            wall_s: t0.elapsed().as_secs_f64(),
        };
        Ok(Assembly { sim: out, lo, hi, faces, report })
    }

    /// Grips for straining along `axis`: the two faces normal to it, that axis
    /// prescribed, the other two free (`lateral_free`) or prescribed too.
    pub fn axial_grips(&self, axis: usize, lateral_free: bool) -> Vec<Grip> {
        [2 * axis, 2 * axis + 1]
            .iter()
            .map(|&f| {
                if lateral_free {
                    Grip::axial(self.faces[f].clone(), axis)
                } else {
                    Grip::fixed(self.faces[f].clone())
                }
            })
            .collect()
    }

    /// All six faces as fully prescribed grips (homogeneous boundary, any L).
    pub fn all_face_grips(&self) -> Vec<Grip> {
        let mut all: Vec<u32> = self.faces.iter().flatten().cloned().collect();
        all.sort_unstable();
        all.dedup();
        vec![Grip::fixed(all)]
    }

    /// Box centre, m.
    pub fn centre(&self) -> Vector3<f64> {
        (self.lo + self.hi) * 0.5
    }
}

/// Elastic energy in the contacts Σ ½kₙδ², J.
fn contact_energy(sim: &Simulation) -> f64 {
    let Some(c) = &sim.contacts else { return 0.0 };
    let e = &sim.elements;
    let mut s = 0.0;
    for k in 0..c.len() {
        let (i, j) = (c.i[k] as usize, c.j[k] as usize);
        let ov = e.radius[i] + e.radius[j] - (e.x[j] - e.x[i]).norm();
        if ov > 0.0 {
            s += 0.5 * c.model.kn * ov * ov;
        }
    }
    for w in &sim.walls {
        for k in 0..e.len() {
            let ov = w.overlap(&e.x[k], e.radius[k]);
            if ov > 0.0 {
                s += 0.5 * w.kn * ov * ov;
            }
        }
    }
    s
}
