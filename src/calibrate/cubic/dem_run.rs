//! DEM runs of the cubic model: assign stiffnesses, drive the strain paths, measure
//! (seed sections 2.2.5.3.2–2.2.5.3.5).
//!
//! Each path drives *all* face elements (the seed's grip elements, bonded to the box
//! walls) with v = γ̇ L̂ (x − x_c) (Eq. 37–42, 48), with local damping 0.7 and the
//! engine's automatic safe time step. The rate is chosen so that the path reaches
//! `max_strain` (10⁻³) in `steps` steps, `steps` scaled by √(k_max/k_mean) so that a
//! wide stiffness contrast (needle-like distributions, section 2.2.5.3.14) gets the
//! longer relaxation its smaller time step demands; past `max_steps` the run is
//! refused with the reason. Stress and strain are the averages over measurement
//! spheres (Love–Weber stress, integrated least-squares velocity gradient; section
//! 2.2.5.3.3), sampled along the path and fitted linearly in time (Eq. 43–44).
//!
//! # Statistical error
//!
//! The uncertainty metrics of section 2.2.5.3.9 measure how far a tensor is from
//! cubic; they are not a standard error. For that the assembly is cut into
//! B = 8 octant blocks about its centre and every bond is given to the block holding
//! the midpoint of its two element centres. The Love–Weber stress of block b,
//! σ_b = −(B/V) Σ_{c∈b} sym(F_c ⊗ d_c), is recorded with the global stress, and the
//! same fit (Eq. 46–48) with the common strain slopes gives block constants C_b. As
//! the stress and the fit are linear, the mean of the C_b is the whole-assembly C
//! exactly, and the packing's assembly-to-assembly scatter shows as block-to-block
//! scatter: the standard error of a constant X is
//!
//! ```text
//! se(X) = sd_b(X_b) / √B,
//! ```
//!
//! and likewise for C12/C11, C44/C11 and Z from the block ratios. With B = 8 the
//! estimate has 7 degrees of freedom (its own relative error is about 27 %).

use std::time::Instant;

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::analytic::affine_tensor;
use super::calibration::{Measurement, Oracle};
use super::tensor::{solve21, solve_combined, Path, Record, TensorFit};
use super::voigt::{stress_to_voigt, strain_to_voigt, Uncertainty};
use crate::dem::anisotropy::imposed;
use crate::dem::anisotropy::stiffness::StiffnessModel;
use crate::dem::anisotropy::Cubic;
use crate::dem::assembly::{Assembly, AssemblyParams};
use crate::dem::measure::{tensor_stats, MeasurementSpheres};
use crate::dem::grains::{self, GrainField, GrainLaws, GrainMaterials};
use crate::dem::laws::{BoundaryRule, StiffnessLaw, StrengthLaw};
use crate::dem::volumetric::{Volumetric, VolumetricParams};
use crate::error::{Error, Result};

/// How a DEM stiffness measurement is run.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Strain reached at the end of each path.
    pub max_strain: f64,
    /// Steps per path for a uniform stiffness (scaled by √(k_max/k_mean)).
    pub steps: u64,
    /// Refuse runs that would need more steps than this per path.
    pub max_steps: u64,
    /// Samples recorded per path.
    pub samples: usize,
    /// Fraction of the samples skipped at the start of a path (start-up transient).
    pub skip: f64,
    /// Number of measurement spheres.
    pub spheres: usize,
    /// Measurement-sphere radius in mean element radii (seed: 6).
    pub sphere_radius_rel: f64,
    /// Seed for sphere placement.
    pub seed: u64,
    /// Stress and strain from the measurement spheres (seed §2.2.5.3.3) or, when
    /// `false`, from the whole assembly (Love–Weber over every bond, strain of the
    /// prescribed grips): less noisy on small assemblies.
    pub use_spheres: bool,
    /// Constants (a, b) of the volumetric term ([`crate::dem::volumetric`]; zeros: no
    /// term), with k̄ the model's k0 (spheroid) or the bonds' mean kₙ (imposed).
    pub volumetric: [f64; 2],
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            max_strain: 1e-3,
            steps: 1500,
            max_steps: 40_000,
            samples: 16,
            skip: 0.3,
            spheres: 200,
            sphere_radius_rel: 6.0,
            seed: 1,
            use_spheres: true,
            volumetric: [0.0; 2],
        }
    }
}

/// Put the volumetric term of `cfg` on `asm` (or remove any): k̄ = k0 for the spheroid
/// model, the bonds' mean kₙ otherwise; refused when it makes an element locally
/// unstable ([`Volumetric::check`]).
pub fn attach_volumetric(asm: &mut Assembly, bm: &BondModel, ab: [f64; 2]) -> Result<Option<VolumetricParams>> {
    asm.sim.many_body.retain(|m| m.name() != "volumetric");
    if ab == [0.0; 2] {
        return Ok(None);
    }
    let t = match bm {
        BondModel::Spheroid(m) => Volumetric::new(VolumetricParams { k_ref_pa_per_m: m.k0_pa_per_m, deviatoric: ab[0], volumetric: ab[1] })?,
        BondModel::Imposed(..) | BondModel::Grains(..) => Volumetric::for_bonds(&asm.sim.bonds, ab[0], ab[1])?,
    };
    t.check(&asm.sim.elements, &asm.sim.bonds)?;
    let p = t.params;
    asm.sim.many_body.push(Box::new(t));
    asm.sim.stiffness_changed();
    Ok(Some(p))
}

/// Affine tensor of the volumetric term on a bond list (isotropic stars), Pa:
/// (1/V) Σ_b k̄ A_b ℓ0_b² [a (nn − δ/3)⊗(nn − δ/3) + (b/9) δ⊗δ].
pub fn volumetric_affine(bonds: &crate::dem::Bonds, p: &VolumetricParams, volume: f64) -> Matrix6<f64> {
    use super::voigt::PAIRS;
    let mut c = Matrix6::zeros();
    for k in 0..bonds.len() {
        if bonds.kn[k] == 0.0 && bonds.ks[k] == 0.0 {
            continue;
        }
        let n = bonds.n0[k];
        let w = p.k_ref_pa_per_m * std::f64::consts::PI * bonds.radius[k] * bonds.radius[k] * bonds.len0[k] * bonds.len0[k];
        let dev = |i: usize, j: usize| n[i] * n[j] - if i == j { 1.0 / 3.0 } else { 0.0 };
        for (al, &(i, j)) in PAIRS.iter().enumerate() {
            for (be, &(kk, l)) in PAIRS.iter().enumerate() {
                let d = if i == j && kk == l { 1.0 / 9.0 } else { 0.0 };
                c[(al, be)] += w * (p.deviatoric * dev(i, j) * dev(kk, l) + p.volumetric * d);
            }
        }
    }
    c / volume
}

/// Bond stiffness assignment.
#[derive(Debug, Clone)]
pub enum BondModel {
    /// The spheroid model (normal/shear stiffness per bond).
    Spheroid(StiffnessModel),
    /// The imposed approach: full 3×3 K of Eq. 23–25 from fitted C* (Pa), crystal axes
    /// as columns of the matrix.
    Imposed(Cubic, Matrix3<f64>),
    /// A polycrystal of the imposed approach: each grain the constants C* in its own
    /// crystal axes, boundary bonds by the rule ([`crate::dem::grains`]).
    Grains(Box<GrainModel>),
}

/// The imposed crystal in the grains of a polycrystal.
#[derive(Debug, Clone)]
pub struct GrainModel {
    /// Fitted constants C*, Pa (Eq. 23–25).
    pub cstar: Cubic,
    /// Grain of every element and the axes of every grain.
    pub field: GrainField,
    /// Grain-boundary bonds.
    pub rule: BoundaryRule,
}

/// Mean bond radius (the imposed approach's contact radius R_c), m.
fn mean_radius(b: &crate::dem::Bonds) -> f64 {
    b.radius.iter().sum::<f64>() / b.len().max(1) as f64
}

/// Give the bonds of `sim` the polycrystal `gm` (unbreakable bonds): the grains'
/// interiors and boundaries as stored laws ([`crate::dem::grains::assign`]).
pub fn assign_grains(sim: &mut crate::dem::Simulation, gm: &GrainModel, strength: &dyn Fn(u32, u32) -> StrengthLaw, neighbours: &[(u32, u32)]) -> Result<GrainMaterials> {
    imposed::k_local_shape(0.3, 0.2, &gm.cstar)?;
    gm.field.validate(sim.elements.len())?;
    let rc = mean_radius(&sim.bonds);
    let lambda = sim.bonds.materials.first().map(|m| m.lambda).unwrap_or(1.0);
    let stiffness = |g: usize| StiffnessLaw::Imposed { constants: gm.cstar, axes: gm.field.axes[g], rc };
    let laws = GrainLaws { stiffness: &stiffness, strength, lambda, rule: gm.rule, neighbours };
    let m = grains::assign(&mut sim.bonds, &gm.field, &laws)?;
    sim.stiffness_changed();
    Ok(m)
}

/// Assign the bond stiffnesses of `asm`. Returns (k_max/k_mean of the normal stiffness,
/// flags).
pub fn assign(asm: &mut Assembly, bm: &BondModel) -> Result<(f64, Vec<String>)> {
    let mut flags = Vec::new();
    match bm {
        BondModel::Spheroid(m) => {
            asm.sim.bonds.clear_matrices();
            asm.sim.bonds.set_stiffness_with(|n0| m.kn_ks(n0))?;
            // needle-like distributions: how many bonds sit near the stiff directions?
            let kn = &asm.sim.bonds.kn;
            let kmax = kn.iter().copied().fold(0.0, f64::max);
            let mean = kn.iter().sum::<f64>() / kn.len().max(1) as f64;
            let peak = m.k0_pa_per_m * {
                let (na, _) = m.family.axes();
                let ax = na.axes()[0];
                m.shape_crystal(&Vector3::new(ax[0], ax[1], ax[2])).0
            };
            let stiff = kn.iter().filter(|&&k| k >= 0.5 * peak).count();
            if stiff < 100 && peak > 2.0 * mean {
                flags.push(format!(
                    "only {stiff} of {} bonds carry more than half the peak normal stiffness (k_peak/k_mean = {:.1}): \
                     the distribution is too needle-like for this assembly size (seed §2.2.5.3.14); use more elements",
                    kn.len(),
                    peak / mean
                ));
            }
            Ok((kmax / mean.max(f64::MIN_POSITIVE), flags))
        }
        BondModel::Imposed(c, q) => {
            // validate the constants once (the closure below cannot fail)
            imposed::k_local_shape(0.3, 0.2, c)?;
            let rc_mean = asm.sim.bonds.radius.iter().sum::<f64>() / asm.sim.bonds.len().max(1) as f64;
            asm.sim.bonds.set_matrix_with(|n0| {
                let kg = imposed_k(n0, c, q, rc_mean).unwrap_or_else(|_| Matrix3::zeros());
                let kn = (n0.transpose() * kg * n0)[(0, 0)];
                (kg, (kn, kn * c.c44 / c.c11))
            })?;
            Ok((matrix_contrast(&asm.sim.bonds), flags))
        }
        BondModel::Grains(gm) => {
            assign_grains(&mut asm.sim, gm, &|_, _| StrengthLaw::Unbreakable, &[])?;
            Ok((matrix_contrast(&asm.sim.bonds), flags))
        }
    }
}

/// k_max/k_mean of the bond matrices' largest eigenvalues.
fn matrix_contrast(b: &crate::dem::Bonds) -> f64 {
    let m = b.matrices.as_ref().map(|m| m.k.iter().map(|k| k.symmetric_eigenvalues().max()).collect::<Vec<_>>()).unwrap_or_default();
    let kmax = m.iter().copied().fold(0.0, f64::max);
    let mean = m.iter().sum::<f64>() / m.len().max(1) as f64;
    kmax / mean.max(f64::MIN_POSITIVE)
}

/// One DEM stiffness measurement.
#[derive(Debug, Clone)]
pub struct DemResult {
    /// Fitted tensor (six paths) or the cubic matrix (combined path), Pa.
    pub c: Matrix6<f64>,
    /// Cubic constants, Pa.
    pub cubic: Cubic,
    /// Uncertainty metrics, Pa (six paths; zero terms undefined for the combined path).
    pub uncertainty: Uncertainty,
    /// Relative residual of the fit.
    pub residual_rel: f64,
    /// The 21-constant fit (six paths only).
    pub fit: Option<TensorFit>,
    /// Affine (mean-field) tensor of the actual bond list, Pa.
    pub affine: Matrix6<f64>,
    /// Normalised measurement-sphere strain noise (normal, shear): sd/|mean| (Table 10).
    pub strain_noise: [f64; 2],
    /// Steps per path.
    pub steps_per_path: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Warnings.
    pub flags: Vec<String>,
    /// Wall time of the loading (not the generation), s.
    pub wall_s: f64,
    /// Standard errors of the constants from the block scatter (see the module
    /// documentation), Pa.
    pub standard_error: Cubic,
    /// Standard errors of C12/C11, C44/C11 and the Zener ratio.
    pub ratio_se: [f64; 3],
    /// The octant blocks' fitted tensors, Pa (six paths; empty for the combined path).
    pub block_c: Vec<Matrix6<f64>>,
}

/// Number of blocks of the standard-error estimate (octants).
pub const BLOCKS: usize = 8;

/// The octant block of every bond, for the bond indices of one topology generation.
struct BondBlocks {
    block: Vec<u8>,
    generation: u64,
}

/// Octant block of every bond: the octant about `centre` that holds the midpoint of
/// its two element centres.
fn bond_blocks(sim: &crate::dem::sim::Simulation, centre: &Vector3<f64>) -> BondBlocks {
    let e = &sim.elements;
    let b = &sim.bonds;
    let block = (0..b.len())
        .map(|k| {
            let m = (e.x[b.i[k] as usize] + e.x[b.j[k] as usize]) * 0.5 - centre;
            (m.x > 0.0) as u8 + 2 * (m.y > 0.0) as u8 + 4 * (m.z > 0.0) as u8
        })
        .collect();
    BondBlocks { block, generation: b.generation() }
}

/// Love–Weber stress of each block, Pa, with the block volume V/B; refused when the
/// bond indices changed since the blocks were assigned.
fn block_stress(sim: &crate::dem::sim::Simulation, blocks: &BondBlocks) -> Result<[Matrix3<f64>; BLOCKS]> {
    let e = &sim.elements;
    let b = &sim.bonds;
    if b.generation() != blocks.generation {
        return Err(Error::invalid(
            "octant blocks of the standard errors",
            format!(
                "the blocks hold the bond indices of topology generation {}, the bonds are at generation {} \
                 (bonds were compacted, formed or re-ordered since): assign the blocks again",
                blocks.generation,
                b.generation()
            ),
        ));
    }
    let mut s = [Matrix3::zeros(); BLOCKS];
    let central = sim.many_body_bond_forces();
    for k in 0..b.len() {
        let d = e.x[b.j[k] as usize] - e.x[b.i[k] as usize];
        let mut f = b.state.force(k);
        for m in &central {
            f += m[k];
        }
        s[blocks.block[k] as usize] -= f * d.transpose();
    }
    let f = 0.5 * BLOCKS as f64 / sim.volume();
    Ok(s.map(|m| (m + m.transpose()) * f))
}

fn block_se(blocks: &[Cubic]) -> (Cubic, [f64; 3]) {
    let n = blocks.len() as f64;
    let se = |v: &dyn Fn(&Cubic) -> f64| {
        let m = blocks.iter().map(v).sum::<f64>() / n;
        (blocks.iter().map(|c| (v(c) - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
    };
    (
        Cubic { c11: se(&|c| c.c11), c12: se(&|c| c.c12), c44: se(&|c| c.c44) },
        [se(&|c| c.c12 / c.c11), se(&|c| c.c44 / c.c11), se(&|c| c.zener())],
    )
}

/// Global bond stiffness per unit area (Pa/m) of the imposed approach for a bond
/// along `n0` (assembly frame), crystal axes `q`, contact radius `rc`.
fn imposed_k(n0: &Vector3<f64>, c: &Cubic, q: &Matrix3<f64>, rc: f64) -> Result<Matrix3<f64>> {
    let nc = q.transpose() * n0;
    Ok(q * imposed::k_global_per_area(&nc, rc, c)? * q.transpose())
}

/// Run `paths` on `asm` with bond model `bm` and return the stiffness.
pub fn measure(asm: &mut Assembly, bm: &BondModel, paths: &[Path], cfg: &RunConfig) -> Result<DemResult> {
    let t0 = Instant::now();
    let (contrast, flags) = assign(asm, bm)?;
    let term = attach_volumetric(asm, bm, cfg.volumetric)?;
    let steps = ((cfg.steps as f64) * contrast.sqrt().max(1.0)).ceil() as u64;
    if steps > cfg.max_steps {
        return Err(Error::numerical(
            "DEM stiffness run",
            format!(
                "bond stiffness contrast k_max/k_mean = {contrast:.1} needs {steps} steps per path for a quasi-static \
                 response (limit {}): the parameters are too extreme for this assembly",
                cfg.max_steps
            ),
        ));
    }
    let sim0 = asm.sim.clone();
    let rbar = asm.sim.elements.mean_radius();
    let mut spheres0 = MeasurementSpheres::random(&asm.sim, cfg.spheres, cfg.sphere_radius_rel * rbar, asm.lo, asm.hi, cfg.seed)
        .or_else(|_| {
            let side = (asm.hi - asm.lo).min();
            MeasurementSpheres::random(&asm.sim, cfg.spheres, 0.35 * side, asm.lo, asm.hi, cfg.seed)
        })?;
    spheres0.strain.iter_mut().for_each(|s| *s = Matrix3::zeros());
    let grips = asm.all_face_grips();
    let centre = asm.centre();
    // integrate sphere strains every `ie` steps; sample every `every` steps (a multiple of `ie`)
    let raw = (steps / cfg.samples.max(2) as u64).max(1);
    let integrate_every = raw.min(10);
    let every = (raw / integrate_every).max(1) * integrate_every;
    let use_spheres = cfg.use_spheres;
    let blocks = bond_blocks(&asm.sim, &centre);
    let mut block_records: Vec<[Record; BLOCKS]> = Vec::new();
    let mut records = Vec::new();
    let mut noise = [0.0; 2];
    let mut dt = 0.0;
    for &path in paths {
        asm.sim = sim0.clone();
        asm.sim.set_loading(Matrix3::zeros(), centre, grips.clone())?;
        dt = asm.sim.update_dt()?;
        let rate = cfg.max_strain / (steps as f64 * dt);
        asm.sim.set_loading(path.gradient() * rate, centre, grips.clone())?;
        let mut sp = spheres0.clone();
        let mut rec = Record::default();
        let mut brec: [Record; BLOCKS] = Default::default();
        let mut k = 0u64;
        let mut err: Option<Error> = None;
        let t_start = asm.sim.time();
        asm.sim.run_with(steps, integrate_every, |sim| {
            k += integrate_every;
            sp.integrate(sim, integrate_every as f64 * sim.dt());
            if k % every == 0 {
                let (s, e) = if use_spheres {
                    (tensor_stats(&sp.stress(sim)?).0, tensor_stats(&sp.strain).0)
                } else {
                    (sim.stress(), sim.grip_strain())
                };
                if !s.iter().chain(e.iter()).all(|v| v.is_finite()) {
                    err = Some(Error::numerical("DEM stiffness run", "non-finite stress or strain"));
                }
                let t = sim.time() - t_start;
                let ev = strain_to_voigt(&e);
                for (r, sb) in brec.iter_mut().zip(block_stress(sim, &blocks)?) {
                    r.t.push(t);
                    r.stress.push(stress_to_voigt(&sb));
                    r.strain.push(ev);
                }
                rec.t.push(t);
                rec.stress.push(stress_to_voigt(&s));
                rec.strain.push(ev);
            }
            Ok(())
        })?;
        if let Some(e) = err {
            return Err(e);
        }
        // Table 10 noise: the driven normal and shear components
        let (m, sd) = tensor_stats(&sp.strain);
        let comp = |i: usize, j: usize| if m[(i, j)].abs() > 0.0 { sd[(i, j)] / m[(i, j)].abs() } else { 0.0 };
        match path {
            Path::Six(0) => noise[0] = comp(0, 0),
            Path::Six(3) => noise[1] = comp(1, 2),
            Path::Combined => noise = [comp(1, 1), comp(0, 2)],
            _ => {}
        }
        records.push(rec);
        block_records.push(brec);
    }
    // affine tensor of the bond list
    let b = &asm.sim.bonds;
    let affine = match bm {
        BondModel::Spheroid(_) => affine_tensor(
            (0..b.len()).map(|k| {
                let n = b.n0[k];
                let a = std::f64::consts::PI * b.radius[k] * b.radius[k];
                (n, a, b.len0[k], super::analytic::kn_ks_matrix(&n, b.kn[k], b.ks[k]))
            }),
            asm.sim.reference_volume,
        ),
        BondModel::Grains(_) => affine_tensor(
            (0..b.len()).map(|k| {
                let n = b.n0[k];
                let a = std::f64::consts::PI * b.radius[k] * b.radius[k];
                let law = &b.materials[b.material[k] as usize].stiffness;
                (n, a, b.len0[k], law.evaluate(&n).map(|s| s.translational(&n)).unwrap_or_else(|_| Matrix3::zeros()))
            }),
            asm.sim.reference_volume,
        ),
        BondModel::Imposed(c, q) => {
            let rc_mean = b.radius.iter().sum::<f64>() / b.len().max(1) as f64;
            affine_tensor(
                (0..b.len()).map(|k| {
                    let n = b.n0[k];
                    let a = std::f64::consts::PI * b.radius[k] * b.radius[k];
                    (n, a, b.len0[k], imposed_k(&n, c, q, rc_mean).unwrap_or_else(|_| Matrix3::zeros()))
                }),
                asm.sim.reference_volume,
            )
        }
    };
    let affine = match &term {
        Some(p) => affine + volumetric_affine(&asm.sim.bonds, p, asm.sim.reference_volume),
        None => affine,
    };
    asm.sim = sim0;
    asm.sim.many_body.retain(|m| m.name() != "volumetric");
    let wall_s = t0.elapsed().as_secs_f64();
    if paths.len() == 6 {
        let mut a = [nalgebra::Vector6::zeros(); 6];
        let mut bb = [nalgebra::Vector6::zeros(); 6];
        for k in 0..6 {
            (a[k], bb[k]) = records[k].slopes(cfg.skip)?;
        }
        let fit = solve21(&a, &bb)?;
        fit.cubic.check_stable("DEM stiffness tensor")?;
        let mut bc = Vec::with_capacity(BLOCKS);
        let mut block_c = Vec::with_capacity(BLOCKS);
        for blk in 0..BLOCKS {
            let mut ab = [nalgebra::Vector6::zeros(); 6];
            for k in 0..6 {
                ab[k] = block_records[k][blk].slopes(cfg.skip)?.0;
            }
            let f = solve21(&ab, &bb)?;
            bc.push(f.cubic);
            block_c.push(f.c);
        }
        let (standard_error, ratio_se) = block_se(&bc);
        Ok(DemResult {
            c: fit.c,
            cubic: fit.cubic,
            uncertainty: fit.uncertainty,
            residual_rel: fit.residual_rel,
            fit: Some(fit),
            affine,
            strain_noise: noise,
            steps_per_path: steps,
            dt_s: dt,
            flags,
            wall_s,
            standard_error,
            ratio_se,
            block_c,
        })
    } else if paths == [Path::Combined] {
        let (a, bb) = records[0].slopes(cfg.skip)?;
        let (cub, res) = solve_combined(&a, &bb)?;
        let mut bc = Vec::with_capacity(BLOCKS);
        for r in &block_records[0] {
            bc.push(solve_combined(&r.slopes(cfg.skip)?.0, &bb)?.0);
        }
        let (standard_error, ratio_se) = block_se(&bc);
        cub.check_stable("DEM cubic constants (combined path)")?;
        // uncertainty of the combined path: the residual scaled to C11
        let u = res * cub.c11;
        Ok(DemResult {
            c: cub.matrix(),
            cubic: cub,
            uncertainty: Uncertainty { c11: u, c12: u, c44: u, zero_terms: f64::NAN, zero_terms_max: f64::NAN },
            residual_rel: res,
            fit: None,
            affine,
            strain_noise: noise,
            steps_per_path: steps,
            dt_s: dt,
            flags,
            wall_s,
            standard_error,
            ratio_se,
            block_c: Vec::new(),
        })
    } else {
        Err(Error::invalid("paths", "give the six paths or the combined path"))
    }
}

/// The six paths of Eq. 37–42.
pub fn six_paths() -> Vec<Path> {
    (0..6).map(Path::Six).collect()
}

/// A DEM oracle for calibration: one assembly, the combined path per evaluation.
pub struct DemOracle {
    /// The assembly (generated once).
    pub asm: Assembly,
    /// Run settings.
    pub cfg: RunConfig,
    /// Use the six paths instead of the combined one.
    pub six: bool,
    /// Results of every evaluation with their wall time.
    pub log: Vec<(StiffnessModel, DemResult)>,
}

impl Oracle for DemOracle {
    fn measure(&mut self, m: &StiffnessModel) -> Result<Measurement> {
        let paths = if self.six { six_paths() } else { vec![Path::Combined] };
        let r = measure(&mut self.asm, &BondModel::Spheroid(m.clone()), &paths, &self.cfg)?;
        let c11 = r.cubic.c11;
        let sd = (r.uncertainty.c12.max(r.uncertainty.c44)) / c11;
        let out = Measurement {
            ratios: [r.cubic.c12 / c11, r.cubic.c44 / c11],
            c11_pa: c11,
            ratio_sd: if sd.is_finite() { sd } else { 2e-3 },
            strain_noise: Some(r.strain_noise),
            flags: r.flags.clone(),
        };
        self.log.push((m.clone(), r));
        Ok(out)
    }
}

/// Generate an assembly for stiffness runs (the engine's generation with the seed's
/// gap 0.17 R̄ by default).
pub fn generate(elements: usize, seed: u64) -> Result<Assembly> {
    let p = AssemblyParams { elements, ..AssemblyParams::default() };
    Assembly::generate(&p, seed, |_| {})
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block errors refuse bond indices of another topology generation.
    #[test]
    fn stale_octant_blocks_are_refused() {
        let (mut sim, _) = crate::dem::bench::lattice(500, 2).unwrap();
        let (lo, hi) = sim.elements.bounds();
        let blocks = bond_blocks(&sim, &((lo + hi) * 0.5));
        assert!(block_stress(&sim, &blocks).is_ok());
        sim.edit_topology(&crate::dem::TopologyEdit { breaks: vec![0], ..Default::default() }).unwrap();
        assert!(block_stress(&sim, &blocks).is_ok(), "a break keeps the indices");
        sim.compact_bonds();
        let err = block_stress(&sim, &blocks).unwrap_err().to_string();
        assert!(err.contains("octant blocks") && err.contains("generation"), "{err}");
    }
}
