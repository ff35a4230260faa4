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
//! 2a. **Floater removal** (optional, §2.2.4.3 step 1, after Potyondy & Cundall 2004):
//!    elements touching fewer than `floater_min_contacts` neighbours grow by 1 % per
//!    round (then 50 relaxation steps), as long as their mean contact force stays below
//!    `(1 + floater_force_band)·F̄` (F̄ the assembly's mean contact force), until none is
//!    left or `floater_rounds` rounds have passed.
//! 2b. **Locked-in force reduction** (optional, §2.2.4.3 step 2): every element whose
//!    mean contact force exceeds `locked_in_force_rel·F̄₀` (F̄₀ measured before the
//!    reduction) shrinks by 0.5 % per round (then 50 relaxation steps), until all are
//!    below the threshold or `locked_in_rounds` rounds have passed. Figure 42.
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
    /// Friction coefficient of the packing contacts, switched on halfway through the
    /// radius growth. 0 (default) packs densest: at g_max = 0.17 R̄ it gives the seed's
    /// coordination (7.63 for 8,000 elements against 7.7, Fig. 48b), where μ = 0.3 gives
    /// 7.22.
    pub packing_friction: f64,
    /// Steps of radius growth.
    pub growth_steps: u64,
    /// Largest number of relaxation steps after growth.
    pub max_relax_steps: u64,
    /// Floater removal (§2.2.4.3): least number of touching neighbours (0 = off;
    /// Potyondy & Cundall use 3).
    pub floater_min_contacts: u32,
    /// Floater growth stops for an element whose mean contact force would exceed
    /// `(1 + band)·F̄`.
    pub floater_force_band: f64,
    /// Largest number of floater-growth rounds.
    pub floater_rounds: u32,
    /// Locked-in force reduction (§2.2.4.3): threshold on an element's mean contact
    /// force relative to the assembly mean before the reduction (0 = off).
    pub locked_in_force_rel: f64,
    /// Largest number of locked-in reduction rounds.
    pub locked_in_rounds: u32,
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
            packing_friction: 0.0,
            growth_steps: 3000,
            max_relax_steps: 4000,
            floater_min_contacts: 0,
            floater_force_band: 0.5,
            floater_rounds: 40,
            locked_in_force_rel: 0.0,
            locked_in_rounds: 60,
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
        if !(self.packing_friction >= 0.0 && self.packing_friction.is_finite()) {
            return bad("packing_friction", format!("must be finite and ≥ 0, got {}", self.packing_friction));
        }
        if !(self.floater_force_band >= 0.0 && self.floater_force_band.is_finite()) {
            return bad("floater_force_band", format!("must be ≥ 0, got {}", self.floater_force_band));
        }
        if !(self.locked_in_force_rel >= 0.0 && self.locked_in_force_rel.is_finite()) {
            return bad("locked_in_force_rel", format!("must be ≥ 0 (0 = off), got {}", self.locked_in_force_rel));
        }
        Ok(())
    }
}

/// Contact-force statistics of a packing (before bonding), N.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct ContactForceStats {
    /// Mean over elements of each element's mean contact-force magnitude (elements
    /// without contacts count as zero), N.
    pub mean_n: f64,
    /// Largest element mean contact force, N.
    pub max_n: f64,
    /// Coefficient of variation of the element mean contact forces.
    pub cv: f64,
    /// Elements touching fewer than three neighbours.
    pub below_three_contacts: usize,
}

/// What the optional pre-processing of §2.2.4.3 did.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Preprocessing {
    /// Forces after packing.
    pub packed: ContactForceStats,
    /// Elements grown by floater removal.
    pub floaters_grown: usize,
    /// Elements still below `floater_min_contacts` at the end.
    pub floaters_left: usize,
    /// Forces after floater removal (equal to `packed` when off).
    pub after_floaters: ContactForceStats,
    /// Elements shrunk by locked-in force reduction.
    pub shrunk: usize,
    /// Elements still above the locked-in threshold at the end.
    pub above_threshold_left: usize,
    /// Forces after locked-in reduction (equal to `after_floaters` when off).
    pub after_locked_in: ContactForceStats,
}

/// Per element: number of touching neighbours and mean contact-force magnitude (N).
fn contact_loads(sim: &Simulation) -> (Vec<u32>, Vec<f64>) {
    let e = &sim.elements;
    let mut cnt = vec![0u32; e.len()];
    let mut sum = vec![0.0; e.len()];
    if let Some(c) = &sim.contacts {
        for k in 0..c.len() {
            let (i, j) = (c.i[k] as usize, c.j[k] as usize);
            if (e.x[j] - e.x[i]).norm() < e.radius[i] + e.radius[j] {
                let f = c.force[k].norm();
                cnt[i] += 1;
                cnt[j] += 1;
                sum[i] += f;
                sum[j] += f;
            }
        }
    }
    let mean = cnt.iter().zip(&sum).map(|(&n, &s)| if n > 0 { s / n as f64 } else { 0.0 }).collect();
    (cnt, mean)
}

fn force_stats(cnt: &[u32], mean: &[f64]) -> ContactForceStats {
    let n = mean.len().max(1) as f64;
    let m = mean.iter().sum::<f64>() / n;
    let var = mean.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n;
    ContactForceStats {
        mean_n: m,
        max_n: mean.iter().cloned().fold(0.0, f64::max),
        cv: if m > 0.0 { var.sqrt() / m } else { 0.0 },
        below_three_contacts: cnt.iter().filter(|&&c| c < 3).count(),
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
    /// Floater removal and locked-in force reduction (§2.2.4.3).
    pub preprocessing: Preprocessing,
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
        let pre = preprocess(&mut sim, p, &mut steps)?;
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
            preprocessing: pre,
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
/// The optional steps of §2.2.4.3 on a relaxed packing (radii change in place).
fn preprocess(sim: &mut Simulation, p: &AssemblyParams, steps: &mut u64) -> Result<Preprocessing> {
    const RELAX: u64 = 50;
    let (cnt, mean) = contact_loads(sim);
    let packed = force_stats(&cnt, &mean);
    let mut out = Preprocessing { packed, after_floaters: packed, after_locked_in: packed, ..Preprocessing::default() };
    if p.floater_min_contacts > 0 {
        let fbar = packed.mean_n;
        let limit = (1.0 + p.floater_force_band) * fbar;
        let mut grown = vec![false; sim.elements.len()];
        for _ in 0..p.floater_rounds {
            let (cnt, mean) = contact_loads(sim);
            let mut any = false;
            for k in 0..cnt.len() {
                if cnt[k] < p.floater_min_contacts {
                    if mean[k] <= limit {
                        sim.elements.radius[k] *= 1.01;
                        grown[k] = true;
                        any = true;
                    }
                }
            }
            if !any {
                break;
            }
            sim.elements.update_masses();
            sim.run(RELAX)?;
            *steps += RELAX;
        }
        let (cnt, mean) = contact_loads(sim);
        out.floaters_grown = grown.iter().filter(|&&g| g).count();
        out.floaters_left = cnt.iter().filter(|&&c| c < p.floater_min_contacts).count();
        out.after_floaters = force_stats(&cnt, &mean);
        out.after_locked_in = out.after_floaters;
    }
    if p.locked_in_force_rel > 0.0 {
        let threshold = p.locked_in_force_rel * out.after_floaters.mean_n;
        let mut shrunk = vec![false; sim.elements.len()];
        for _ in 0..p.locked_in_rounds {
            let (_, mean) = contact_loads(sim);
            let mut above = 0;
            for k in 0..mean.len() {
                if mean[k] > threshold {
                    above += 1;
                    sim.elements.radius[k] *= 0.995;
                    shrunk[k] = true;
                }
            }
            if above == 0 {
                break;
            }
            sim.elements.update_masses();
            sim.run(RELAX)?;
            *steps += RELAX;
        }
        let (cnt, mean) = contact_loads(sim);
        out.shrunk = shrunk.iter().filter(|&&g| g).count();
        out.above_threshold_left = mean.iter().filter(|&&f| f > threshold).count();
        out.after_locked_in = force_stats(&cnt, &mean);
    }
    Ok(out)
}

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
