//! The simulation: elements, bonds, optional contacts and walls, grips, stepping.
//!
//! **Time integration** — PFC's centred differences (leapfrog; equivalent to velocity
//! Verlet for positions), chosen because PFC's local damping is defined on it:
//!
//! ```text
//!     v(t+Δt/2) = v(t−Δt/2) + Δt·[F(t) + F_d(t)]/m,    x(t+Δt) = x(t) + Δt·v(t+Δt/2)
//!     ω(t+Δt/2) = ω(t−Δt/2) + Δt·[T(t) + T_d(t)]/I
//! ```
//!
//! with local non-viscous damping `F_d,a = −α·|F_a|·sign(v_a)` per component (α = 0.7
//! by default, PFC), optional viscous damping `−c·m·v`, no gravity unless asked.
//! Spheres have isotropic inertia, so the rotational equation has no gyroscopic term.
//!
//! **One step** = (1) every bond's force and moment in parallel ([`Bonds::compute`]),
//! then the other interaction lists: contacts, pair forces ([`PairForces`]) and
//! many-body terms ([`ManyBody`]), if any; (2) one parallel pass over elements that
//! gathers the loads of its bonds, contacts, pairs and many-body terms *in that fixed
//! order* (CSR incidences per list, sorted by interaction), adds wall forces and
//! damping, applies the grip constraints and integrates. Nothing is allocated in the
//! step (except when the topology changes), no atomics are used, and the result is
//! bitwise identical for any number of threads. [`Simulation::run_driven`] runs the
//! step in named phases with hooks for a [`Driver`] ([`super::hooks`]).
//!
//! **Stability** — the step is `safety·Δt_crit` ([`super::timestep`]) unless the user
//! asks for one; a requested step above `Δt_crit` is refused. Every
//! [`Simulation::CHECK_EVERY`] steps the state is checked: a non-finite value, or an
//! element moving more than half its radius in one step (runaway kinetic energy),
//! stops the run with a diagnostic.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use super::bonds::{Bonds, EndLoad};
use super::contacts::{Contacts, Wall};
use super::elements::Elements;
use super::hooks::{Driver, Every};
use super::loading::{spin_of, Grip, FIX_ROTATION, OWN_VELOCITY};
use super::manybody::ManyBody;
use super::pairs::PairForces;
use super::par;
use super::simd::{self, Level};
use super::timestep;
use crate::error::{Error, Result};

/// Integration and damping parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams {
    /// Local non-viscous damping coefficient α (PFC; 0.7 for quasi-static runs, 0 = none).
    pub local_damping: f64,
    /// Viscous damping rate c, 1/s (force −c·m·v, torque −c·I·ω; 0 = none).
    pub viscous_per_s: f64,
    /// Gravity, m/s² (zero by default).
    pub gravity: Vector3<f64>,
    /// Safety factor on the critical step for the automatic step.
    pub dt_safety: f64,
    /// Requested time step, s (`None`: automatic). Refused when above the critical step,
    /// unless `reduce_dt`.
    pub dt: Option<f64>,
    /// Reduce a requested step above the critical step to `dt_safety·Δt_crit` (with a
    /// warning) instead of refusing it.
    pub reduce_dt: bool,
    /// Steps between two compactions of dead bonds in [`Simulation::run_driven`]
    /// (0: never).
    pub compact_every: u64,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            local_damping: 0.7,
            viscous_per_s: 0.0,
            gravity: Vector3::zeros(),
            dt_safety: 0.8,
            dt: None,
            reduce_dt: false,
            compact_every: 100,
        }
    }
}

/// Element → interaction incidences (CSR): entry `code(k, end)` (contacts: `(k << 1) | end`;
/// bonds: the end-load record, see [`Bonds::end_code`]), `end` = 1 when the
/// element is the interaction's `j`.
#[derive(Debug, Clone, Default)]
pub(crate) struct Incidence {
    pub start: Vec<u32>,
    pub list: Vec<u32>,
    pub built_for: usize,
}

impl Incidence {
    /// Incidences coded `(k << 1) | end` (contacts).
    pub fn build(n: usize, i: &[u32], j: &[u32]) -> Self {
        Self::build_coded(n, i, j, |k, end| ((k as u32) << 1) | end as u32)
    }

    /// Incidences coded as the bonds' end-load records ([`Bonds::end_code`]).
    pub fn build_bonds(n: usize, i: &[u32], j: &[u32]) -> Self {
        Self::build_coded(n, i, j, Bonds::end_code)
    }

    /// Incidences of `n` elements to interactions `(i[k], j[k])`, each end coded by `code(k, end)`.
    fn build_coded(n: usize, i: &[u32], j: &[u32], code: impl Fn(usize, usize) -> u32) -> Self {
        let mut start = vec![0u32; n + 1];
        for k in 0..i.len() {
            start[i[k] as usize + 1] += 1;
            start[j[k] as usize + 1] += 1;
        }
        for e in 0..n {
            start[e + 1] += start[e];
        }
        let mut fill = start.clone();
        let mut list = vec![0u32; 2 * i.len()];
        for k in 0..i.len() {
            let a = i[k] as usize;
            list[fill[a] as usize] = code(k, 0);
            fill[a] += 1;
            let b = j[k] as usize;
            list[fill[b] as usize] = code(k, 1);
            fill[b] += 1;
        }
        Incidence { start, list, built_for: i.len() }
    }
}

/// A bonded-particle simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The elements.
    pub elements: Elements,
    /// The parallel bonds.
    pub bonds: Bonds,
    /// Element–element contacts (packing only; `None` = zero element stiffness).
    pub contacts: Option<Contacts>,
    /// Pair forces (a Verlet list and a pair law; `None` = none).
    pub pairs: Option<PairForces>,
    /// Many-body terms, gathered in this order.
    pub many_body: Vec<Box<dyn ManyBody>>,
    /// Planar walls.
    pub walls: Vec<Wall>,
    /// Integration parameters.
    pub params: SimParams,
    /// Velocity gradient `L` of the grip field `v = L·(x − centre)`, 1/s.
    pub velocity_gradient: Matrix3<f64>,
    /// Centre of the grip field, m.
    pub centre: Vector3<f64>,
    /// Volume of the assembly in the reference state, m³ (for the average stress).
    pub reference_volume: f64,
    grips: Vec<Grip>,
    grip_mask: Vec<u8>,
    grip_vel: Vec<Vector3<f64>>,
    grip_ref: Vec<(u32, Vector3<f64>)>,
    bond_inc: Incidence,
    contact_inc: Incidence,
    pair_inc: Incidence,
    mb_loads: Vec<[f64; 6]>,
    dt_stale: bool,
    in_step: bool,
    queued: Vec<(u32, u32, u16, super::topology::Rest)>,
    dt: f64,
    dt_crit: f64,
    time: f64,
    steps: u64,
    applied: Matrix3<f64>,
    inertial: Option<f64>,
    warned_inertial: bool,
}

impl Simulation {
    /// Steps between two health checks.
    pub const CHECK_EVERY: u64 = 50;

    /// Largest inertial number of a quasi-static deformation (seed §2.2.4.2); a run
    /// above it is warned about once per simulation.
    pub const QUASI_STATIC: f64 = 1e-3;

    /// A simulation of `elements` joined by `bonds`; the reference volume is that of the
    /// elements' bounding box until set.
    pub fn new(elements: Elements, bonds: Bonds, params: SimParams) -> Self {
        let (lo, hi) = elements.bounds();
        let vol = if elements.is_empty() { 0.0 } else { (hi - lo).product() };
        let n = elements.len();
        let mut s = Simulation {
            elements,
            bonds,
            contacts: None,
            pairs: None,
            many_body: vec![],
            walls: vec![],
            params,
            velocity_gradient: Matrix3::zeros(),
            centre: (lo + hi) * 0.5,
            reference_volume: vol,
            grips: vec![],
            grip_mask: vec![0; n],
            grip_vel: vec![],
            grip_ref: vec![],
            bond_inc: Incidence::default(),
            contact_inc: Incidence::default(),
            pair_inc: Incidence::default(),
            mb_loads: vec![],
            dt_stale: true,
            in_step: false,
            queued: vec![],
            dt: 0.0,
            dt_crit: f64::INFINITY,
            time: 0.0,
            steps: 0,
            applied: Matrix3::zeros(),
            inertial: None,
            warned_inertial: false,
        };
        s.bonds_changed();
        s
    }

    /// Call after editing the bond table by hand (adding or removing bonds outside
    /// [`Simulation::edit_topology`]): rebuilds the incidence and marks the time step
    /// for recomputation.
    pub fn bonds_changed(&mut self) {
        self.topology_changed();
    }

    /// Bond indices changed: rebuild the incidence, recompute the time step before the
    /// next step.
    pub(crate) fn topology_changed(&mut self) {
        self.bond_inc = Incidence::build_bonds(self.elements.len(), &self.bonds.i, &self.bonds.j);
        self.dt_stale = true;
    }

    /// Stiffness changed (a bond broke, re-formed or stiffened): recompute the time step
    /// before the next step of [`Simulation::run_driven`].
    pub fn stiffness_changed(&mut self) {
        self.dt_stale = true;
    }

    /// Whether a step is between its force phase and its element pass.
    pub(crate) fn in_step(&self) -> bool {
        self.in_step
    }

    /// Queue formations for the start of the next step.
    pub(crate) fn queue_forms(&mut self, f: &[(u32, u32, u16, super::topology::Rest)]) {
        self.queued.extend_from_slice(f);
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The time step in use (set by the last [`Simulation::run`] or [`Simulation::update_dt`]), s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The critical step estimate, s (∞ when nothing is connected).
    pub fn dt_critical(&self) -> f64 {
        self.dt_crit
    }

    /// ∫ sym(L) dt: the strain the grip field has applied so far.
    pub fn applied_strain(&self) -> Matrix3<f64> {
        self.applied
    }

    /// The grips in force.
    pub fn grips(&self) -> &[Grip] {
        &self.grips
    }

    /// Recompute the critical step and choose the step (refusing a requested step
    /// above the limit). Called by [`Simulation::run`].
    pub fn update_dt(&mut self) -> Result<f64> {
        self.refresh_pairs();
        let crit = timestep::critical_of(self);
        self.dt_crit = crit.map(|c| c.0).unwrap_or(f64::INFINITY);
        let dt = match self.params.dt {
            Some(req) => {
                if !(req > 0.0 && req.is_finite()) {
                    return Err(Error::invalid("dt", format!("time step must be positive and finite, got {req}")));
                }
                if req > self.dt_crit {
                    let (_, el) = crit.expect("finite limit");
                    let msg = format!(
                        "requested Δt = {req:.4e} s is above the critical step {:.4e} s (set by element {el}, \
                         R = {:.3e} m, m = {:.3e} kg); use Δt ≤ {:.4e} s or leave it automatic",
                        self.dt_crit,
                        self.elements.radius[el],
                        self.elements.mass[el],
                        self.params.dt_safety * self.dt_crit
                    );
                    if !self.params.reduce_dt {
                        return Err(Error::numerical("time step", msg));
                    }
                    let reduced = self.params.dt_safety * self.dt_crit;
                    tracing::warn!("{msg}: reduced to {reduced:.4e} s");
                    self.params.dt = Some(reduced);
                    reduced
                } else {
                    req
                }
            }
            None => {
                if !self.dt_crit.is_finite() {
                    return Err(Error::numerical("time step", "no stiffness acts on any element: give a time step"));
                }
                self.params.dt_safety * self.dt_crit
            }
        };
        self.dt = dt;
        self.dt_stale = false;
        Ok(dt)
    }

    /// Drive grips with the homogeneous velocity field `v = L·(x − centre)`. Replaces
    /// earlier grips; the grip elements' current positions become the reference of
    /// [`Simulation::grip_displacement_gradient`].
    pub fn set_loading(&mut self, l: Matrix3<f64>, centre: Vector3<f64>, grips: Vec<Grip>) -> Result<()> {
        if !l.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid("velocity gradient", "L must be finite"));
        }
        let n = self.elements.len();
        self.grip_mask = vec![0; n];
        self.grip_vel = vec![Vector3::zeros(); n];
        self.grip_ref.clear();
        for g in &grips {
            if let Some(v) = g.velocity {
                if !v.iter().all(|c| c.is_finite()) {
                    return Err(Error::invalid("grip velocity", "must be finite"));
                }
            }
            for &e in &g.elements {
                if e as usize >= n {
                    return Err(Error::invalid("grip", format!("element {e} does not exist ({n} elements)")));
                }
                self.grip_mask[e as usize] |= g.mask();
                if let Some(v) = g.velocity {
                    self.grip_vel[e as usize] = v;
                }
            }
        }
        for e in 0..n {
            if self.grip_mask[e] != 0 {
                self.grip_ref.push((e as u32, self.elements.x[e]));
            }
        }
        self.velocity_gradient = l;
        self.centre = centre;
        self.grips = grips;
        self.applied = Matrix3::zeros();
        Ok(())
    }

    /// Change the velocity gradient, keeping grips and reference (e.g. to unload).
    pub fn set_velocity_gradient(&mut self, l: Matrix3<f64>) {
        self.velocity_gradient = l;
    }

    /// Least-squares displacement gradient `H` of the grip elements since
    /// [`Simulation::set_loading`]: minimises `Σ |u − ū − H·(X − X̄)|²`.
    pub fn grip_displacement_gradient(&self) -> Matrix3<f64> {
        let pts: Vec<(Vector3<f64>, Vector3<f64>)> =
            self.grip_ref.iter().map(|&(e, x0)| (x0, self.elements.x[e as usize] - x0)).collect();
        displacement_gradient(&pts).unwrap_or_else(Matrix3::zeros)
    }

    /// Small strain `sym(H)` of the grips.
    pub fn grip_strain(&self) -> Matrix3<f64> {
        let h = self.grip_displacement_gradient();
        (h + h.transpose()) * 0.5
    }

    /// Current volume: the reference volume times det(1 + H) of the grips.
    pub fn volume(&self) -> f64 {
        let h = self.grip_displacement_gradient();
        self.reference_volume * (Matrix3::identity() + h).determinant()
    }

    /// Σ over bonds and contacts of −sym(F ⊗ d) (N·m), `d = xⱼ − xᵢ`, `F` the force on `j`.
    pub fn stress_moment(&self) -> Matrix3<f64> {
        let e = &self.elements;
        let b = &self.bonds;
        let part = |lo: usize, hi: usize, f: &dyn Fn(usize) -> (Vector3<f64>, usize, usize)| {
            let mut s = Matrix3::zeros();
            for k in lo..hi {
                let (fo, i, j) = f(k);
                let d = e.x[j] - e.x[i];
                s -= fo * d.transpose();
            }
            s
        };
        let chunked = |n: usize, f: &(dyn Fn(usize) -> (Vector3<f64>, usize, usize) + Sync)| -> Matrix3<f64> {
            let parts: Vec<Matrix3<f64>> = (0..par::chunks(n))
                .into_par_iter()
                .map(|c| part(c * par::CHUNK, ((c + 1) * par::CHUNK).min(n), f))
                .collect();
            parts.into_iter().fold(Matrix3::zeros(), |a, x| a + x)
        };
        let mut s = chunked(b.len(), &|k| (b.state.force(k), b.i[k] as usize, b.j[k] as usize));
        if let Some(c) = &self.contacts {
            s += chunked(c.len(), &|k| (c.force[k], c.i[k] as usize, c.j[k] as usize));
        }
        if let Some(p) = &self.pairs {
            s += chunked(p.len(), &|k| (p.force[k], p.i[k] as usize, p.j[k] as usize));
        }
        let mut s = (s + s.transpose()) * 0.5;
        for m in &self.many_body {
            s += m.stress_moment(&self.elements, &self.bonds);
        }
        s
    }

    /// The many-body terms that act as central forces along the bonds
    /// ([`ManyBody::bond_forces`]): each one's force on every bond's `j` end, N, indexed
    /// like the bonds.
    pub fn many_body_bond_forces(&self) -> Vec<&[Vector3<f64>]> {
        self.many_body.iter().filter_map(|m| m.bond_forces()).filter(|f| f.len() == self.bonds.len()).collect()
    }

    /// Love–Weber average stress of the whole assembly, Pa (tension positive):
    /// `σ = −(1/V)·Σ_c sym(F_c ⊗ d_c)` over bonds, contacts and pair forces, plus the
    /// many-body terms' own moments, `V` = [`Simulation::volume`].
    pub fn stress(&self) -> Matrix3<f64> {
        self.stress_moment() / self.volume()
    }

    /// Kinetic energy (of the stored half-step velocities), J.
    pub fn kinetic_energy(&self) -> f64 {
        self.elements.kinetic_energy()
    }

    /// Elastic energy in the bonds, J.
    pub fn bond_energy(&self) -> f64 {
        self.bonds.total_energy(&self.elements)
    }

    /// Potential energy of every interaction list: bonds, pair forces and many-body
    /// terms, J (contacts are frictional: their elastic part is not tracked).
    pub fn potential_energy(&self) -> f64 {
        let mut u = self.bond_energy();
        if let Some(p) = &self.pairs {
            u += p.energy(&self.elements);
        }
        for m in &self.many_body {
            u += m.energy(&self.elements, &self.bonds);
        }
        u
    }

    /// Inertial number `I = γ̇·d/√(P/ρ)` (seed §2.2.4.2) of the current loading: γ̇ the
    /// largest absolute principal rate of sym(L), d the mean diameter, P the magnitude of
    /// the mean stress (or of the stress norm when the mean stress vanishes), ρ the density
    /// with mass scaling. `None` without loading or stress.
    pub fn inertial_number(&self) -> Option<f64> {
        let l = self.velocity_gradient;
        let d = (l + l.transpose()) * 0.5;
        let rate = d.symmetric_eigenvalues().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let s = self.stress();
        let p = (s.trace() / 3.0).abs().max(s.norm() / 3f64.sqrt());
        let rho = self.elements.density * self.elements.mass_scale;
        if rate == 0.0 || p <= 0.0 || !p.is_finite() {
            return None;
        }
        Some(rate * 2.0 * self.elements.mean_radius() / (p / rho).sqrt())
    }

    /// Re-order elements along the Morton curve and bonds by `(i, j)` (memory locality).
    /// Grips follow; contacts are rebuilt at the next step. Do it before taking element
    /// indices elsewhere (e.g. measurement spheres).
    pub fn sort_morton(&mut self) {
        let cell = 2.0 * self.elements.mean_radius().max(f64::MIN_POSITIVE);
        let perm = super::neighbor::morton_order(&self.elements.x, cell);
        self.permute(&perm);
    }

    /// Apply a permutation of the elements (new k = old `perm[k]`).
    pub fn permute(&mut self, perm: &[u32]) {
        let mut inv = vec![0u32; perm.len()];
        for (k, &o) in perm.iter().enumerate() {
            inv[o as usize] = k as u32;
        }
        self.elements.permute(perm);
        self.bonds.renumber(perm);
        self.grip_mask = perm.iter().map(|&o| self.grip_mask[o as usize]).collect();
        if !self.grip_vel.is_empty() {
            self.grip_vel = perm.iter().map(|&o| self.grip_vel[o as usize]).collect();
        }
        for g in &mut self.grips {
            for e in &mut g.elements {
                *e = inv[*e as usize];
            }
            g.elements.sort_unstable();
        }
        for r in &mut self.grip_ref {
            r.0 = inv[r.0 as usize];
        }
        self.grip_ref.sort_by_key(|r| r.0);
        if let Some(c) = &mut self.contacts {
            c.invalidate();
        }
        if let Some(p) = &mut self.pairs {
            p.invalidate();
        }
        self.bonds_changed();
    }

    /// Advance `steps` steps (time step from [`Simulation::update_dt`]).
    pub fn run(&mut self, steps: u64) -> Result<()> {
        self.run_with(steps, 0, |_| Ok(()))
    }

    /// Advance `steps` steps, calling `every_fn(self)` after every `every` steps
    /// (0 = never), e.g. to integrate measurement-sphere strains or record a series.
    pub fn run_with(&mut self, steps: u64, every: u64, every_fn: impl FnMut(&Simulation) -> Result<()>) -> Result<()> {
        self.run_driven(steps, &mut Every { every, f: every_fn })
    }

    /// Advance `steps` steps in the phases of [`super::hooks`], calling `driver` at them.
    pub fn run_driven(&mut self, steps: u64, driver: &mut dyn Driver) -> Result<()> {
        self.update_dt()?;
        if self.bond_inc.built_for != self.bonds.len() || self.bond_inc.start.len() != self.elements.len() + 1 {
            self.bonds_changed();
        }
        let period = driver.period();
        for s in 1..=steps {
            // (1) queued formations, then the time step if stiffness or topology changed.
            self.apply_queued()?;
            if self.dt_stale {
                self.update_dt()?;
            }
            // (2) forces, (3) the driver's bond events.
            let dt = self.dt;
            self.forces(dt);
            self.in_step = true;
            let r = driver.after_forces(self);
            self.in_step = false;
            r?;
            // (4) the element pass.
            self.advance(dt);
            if self.steps % Self::CHECK_EVERY == 0 || s == steps {
                self.check_health()?;
            }
            // (5) between steps.
            if period > 0 && s % period == 0 {
                driver.periodic(self)?;
            }
            let ce = self.params.compact_every;
            if ce > 0 && self.steps % ce == 0 && self.bonds.dead() > 0 {
                self.compact_bonds();
            }
        }
        self.apply_queued()?;
        if steps > 0 && self.velocity_gradient != Matrix3::zeros() {
            self.inertial = self.inertial_number();
            if let Some(i) = self.inertial.filter(|&i| i > Self::QUASI_STATIC) {
                if !self.warned_inertial {
                    self.warned_inertial = true;
                    tracing::warn!(
                        "inertial number I = {i:.2e} is above {:.0e}: the deformation is not quasi-static (seed §2.2.4.2); \
                         load more slowly (more steps) or use less mass scaling",
                        Self::QUASI_STATIC
                    );
                }
            }
        }
        Ok(())
    }

    /// Form the bonds queued inside the last step.
    fn apply_queued(&mut self) -> Result<()> {
        if !self.queued.is_empty() {
            let q = std::mem::take(&mut self.queued);
            self.bonds.form(&self.elements, &q)?;
            self.topology_changed();
        }
        Ok(())
    }

    /// The inertial number at the end of the last [`Simulation::run`] with a
    /// deformation applied (`None` before any).
    pub fn last_inertial_number(&self) -> Option<f64> {
        self.inertial
    }

    /// One step with the time step in use: no hooks, no health check, no recomputation
    /// of the time step ([`Simulation::run_driven`] is the safe entry point).
    pub fn step(&mut self) {
        let dt = self.dt;
        self.forces(dt);
        self.advance(dt);
    }

    /// Phase (2) of a step: every interaction list's forces.
    fn forces(&mut self, dt: f64) {
        self.bonds.compute(&self.elements, dt);
        if let Some(c) = &mut self.contacts {
            if c.refresh(&self.elements) {
                self.contact_inc = Incidence::build(self.elements.len(), &c.i, &c.j);
            }
            c.compute(&self.elements, dt);
        }
        if self.refresh_pairs() {
            // Pairs came and went: their stiffness enters the next step's guard.
            self.dt_stale = true;
        }
        if let Some(p) = &mut self.pairs {
            p.compute(&self.elements);
        }
        if !self.many_body.is_empty() {
            self.mb_loads.clear();
            self.mb_loads.resize(self.elements.len(), [0.0; 6]);
            for m in &mut self.many_body {
                m.compute(&self.elements, &self.bonds, &mut self.mb_loads);
            }
        }
    }

    /// Rebuild the pair list and its incidence if the elements moved enough or the
    /// bonded pairs changed; `true` when rebuilt.
    fn refresh_pairs(&mut self) -> bool {
        match &mut self.pairs {
            Some(p) => {
                let rebuilt = p.refresh(&self.elements, &self.bonds);
                if rebuilt || self.pair_inc.built_for != p.len() || self.pair_inc.start.len() != self.elements.len() + 1 {
                    self.pair_inc = Incidence::build(self.elements.len(), &p.i, &p.j);
                }
                rebuilt
            }
            None => false,
        }
    }

    /// Phase (4): the element pass, then time and applied strain.
    fn advance(&mut self, dt: f64) {
        self.integrate(dt);
        self.time += dt;
        self.steps += 1;
        let l = self.velocity_gradient;
        self.applied += (l + l.transpose()) * (0.5 * dt);
    }

    fn integrate(&mut self, dt: f64) {
        let e = &mut self.elements;
        let (mut x, mut v, mut w) = (std::mem::take(&mut e.x), std::mem::take(&mut e.v), std::mem::take(&mut e.w));
        let cx = self.step_ctx(dt);
        par::for_chunks3(&mut x, &mut v, &mut w, |c, xs, vs, ws| element_chunk(&cx, c * par::CHUNK, xs, vs, ws));
        let e = &mut self.elements;
        (e.x, e.v, e.w) = (x, v, w);
    }

    /// What the element pass reads (all but the positions, velocities and spins it updates).
    fn step_ctx(&self, dt: f64) -> StepCtx<'_> {
        let p = self.params;
        let e = &self.elements;
        let (ci, cforce, ctq) = match &self.contacts {
            Some(c) => (Some(&self.contact_inc), &c.force[..], &c.torque[..]),
            None => (None, &[][..], &[][..]),
        };
        let (pi, pforce) = match &self.pairs {
            Some(p) => (Some(&self.pair_inc), &p.force[..]),
            None => (None, &[][..]),
        };
        let mb = if self.many_body.is_empty() { None } else { Some(&self.mb_loads[..]) };
        let l = self.velocity_gradient;
        StepCtx {
            radius: &e.radius,
            mass: &e.mass,
            inertia: &e.inertia,
            bi: &self.bond_inc,
            bends: self.bonds.end_loads(),
            ci,
            cforce,
            ctq,
            pi,
            pforce,
            mb,
            walls: &self.walls,
            mask: &self.grip_mask,
            gvel: &self.grip_vel,
            l,
            centre: self.centre,
            spin: spin_of(&l),
            alpha: p.local_damping,
            visc: p.viscous_per_s,
            g: p.gravity,
            dt,
        }
    }

    /// Check for non-finite values and runaway motion.
    pub fn check_health(&self) -> Result<()> {
        let e = &self.elements;
        let mut worst = (0.0f64, 0usize);
        for k in 0..e.len() {
            let (x, v, w) = (e.x[k], e.v[k], e.w[k]);
            if !(x.iter().chain(v.iter()).chain(w.iter()).all(|c| c.is_finite())) {
                return Err(Error::numerical(
                    "DEM run",
                    format!(
                        "element {k} (id {}) has a non-finite position or velocity at step {} (t = {:.4e} s, Δt = {:.3e} s, \
                         Δt_crit = {:.3e} s): the run diverged",
                        e.id[k], self.steps, self.time, self.dt, self.dt_crit
                    ),
                ));
            }
            let r = (v.norm() * self.dt / e.radius[k]).max(w.norm() * self.dt);
            if r > worst.0 {
                worst = (r, k);
            }
        }
        if worst.0 > 0.5 {
            let k = worst.1;
            return Err(Error::numerical(
                "DEM run",
                format!(
                    "runaway motion at step {}: element {k} (id {}) moves {:.2} radii (or rad) per step, kinetic energy \
                     {:.3e} J (Δt = {:.3e} s, Δt_crit = {:.3e} s): the run diverged",
                    self.steps,
                    e.id[k],
                    worst.0,
                    e.kinetic_energy(),
                    self.dt,
                    self.dt_crit
                ),
            ));
        }
        Ok(())
    }
}

/// Least-squares displacement (or velocity) gradient from `(X, u)` pairs:
/// `H = [Σ ũ X̃ᵀ]·[Σ X̃ X̃ᵀ]⁻¹` with centred `X̃, ũ`. `None` when the points do not span 3-D.
pub fn displacement_gradient(pts: &[(Vector3<f64>, Vector3<f64>)]) -> Option<Matrix3<f64>> {
    if pts.len() < 4 {
        return None;
    }
    let n = pts.len() as f64;
    let xm = pts.iter().fold(Vector3::zeros(), |a, p| a + p.0) / n;
    let um = pts.iter().fold(Vector3::zeros(), |a, p| a + p.1) / n;
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros();
    for (x, u) in pts {
        let xt = x - xm;
        b += (u - um) * xt.transpose();
        a += xt * xt.transpose();
    }
    let inv = a.try_inverse()?;
    let h = b * inv;
    h.iter().all(|v| v.is_finite()).then_some(h)
}

/// Sign of an interaction's force on its end 0 (`i`) and end 1 (`j`).
const SIGN: [f64; 2] = [-1.0, 1.0];

/// Everything the element pass reads.
struct StepCtx<'a> {
    radius: &'a [f64],
    mass: &'a [f64],
    inertia: &'a [f64],
    bi: &'a Incidence,
    bends: &'a [super::bonds::EndLoad],
    ci: Option<&'a Incidence>,
    cforce: &'a [Vector3<f64>],
    ctq: &'a [[Vector3<f64>; 2]],
    pi: Option<&'a Incidence>,
    pforce: &'a [Vector3<f64>],
    mb: Option<&'a [[f64; 6]]>,
    walls: &'a [Wall],
    mask: &'a [u8],
    gvel: &'a [Vector3<f64>],
    l: Matrix3<f64>,
    centre: Vector3<f64>,
    spin: Vector3<f64>,
    alpha: f64,
    visc: f64,
    g: Vector3<f64>,
    dt: f64,
}

/// The element pass over one chunk (gather, damping, constraints, integration); also
/// compiled for AVX2 and picked at run time (same results: no fused multiply-add).
fn element_chunk(cx: &StepCtx<'_>, off: usize, xs: &mut [Vector3<f64>], vs: &mut [Vector3<f64>], ws: &mut [Vector3<f64>]) {
    match simd::level() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the level is never above what the CPU supports (`simd::level`).
        Level::Avx2 => unsafe { element_chunk_avx2(cx, off, xs, vs, ws) },
        _ => element_chunk_generic::<false>(cx, off, xs, vs, ws),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn element_chunk_avx2(cx: &StepCtx<'_>, off: usize, xs: &mut [Vector3<f64>], vs: &mut [Vector3<f64>], ws: &mut [Vector3<f64>]) {
    element_chunk_generic::<true>(cx, off, xs, vs, ws)
}

/// The element pass over one chunk, one element after the other: (A) gather its force
/// and torque in a fixed order (bonds, contacts, pair forces, many-body terms, walls);
/// (B) local and viscous damping and the velocity update; (C) grip constraints and the
/// position update. (B) and (C) run in the same loop as (A), on the element's values
/// in registers (docs/performance.md, item (dd)).
/// `AVX`: the caller runs with AVX enabled (the records are then widened and summed
/// four and two lanes at a time, [`add_loads_avx`]; the same bits).
#[inline(always)]
fn element_chunk_generic<const AVX: bool>(cx: &StepCtx<'_>, off: usize, xs: &mut [Vector3<f64>], vs: &mut [Vector3<f64>], ws: &mut [Vector3<f64>]) {
    let StepCtx { radius, mass, inertia, bi, bends, ci, cforce, ctq, pi, pforce, mb, walls, mask, gvel, l, centre, spin, alpha, visc, g, dt } = *cx;
    let n = xs.len();
    let pf = simd::prefetch_records();
    for k in 0..n {
        let el = off + k;
        // (A) gather.
        let m = mass[el];
        let gm = g * m;
        // Force and torque as one row of six sums; each component's sum keeps its order.
        let mut s = [gm[0], gm[1], gm[2], 0.0, 0.0, 0.0];
        // Fixed-order sum over the element's bonds; the incidence code is the index
        // of the bond's load record for this end (`Bonds::end_code`, branch-free).
        let (q0, q1) = (bi.start[el] as usize, bi.start[el + 1] as usize);
        if pf {
            // The records PREFETCH incidences on (about eight elements) lie scattered
            // over the end-load array (their `j` ends; the `i` ends in sequence):
            // ask for their cache lines now, so that their loads find them in L1.
            let last = bi.list.len().saturating_sub(1);
            if AVX {
                // SAFETY: AVX is enabled (this instance's contract).
                unsafe {
                    s = add_loads_avx::<true>(s, &bi.list, q0, q1, bends);
                }
            } else {
                for q in q0..q1 {
                    prefetch(&bends[bi.list[(q + PREFETCH).min(last)] as usize]);
                    add_load(&mut s, &bends[bi.list[q] as usize]);
                }
            }
        } else if AVX {
            // SAFETY: as above.
            unsafe { s = add_loads_avx::<false>(s, &bi.list, q0, q1, bends) };
        } else {
            for &code in &bi.list[q0..q1] {
                add_load(&mut s, &bends[code as usize]);
            }
        }
        let mut f = Vector3::new(s[0], s[1], s[2]);
        let mut t = Vector3::new(s[3], s[4], s[5]);
        if let Some(ci) = ci {
            for &code in &ci.list[ci.start[el] as usize..ci.start[el + 1] as usize] {
                let b = (code >> 1) as usize;
                let end = (code & 1) as usize;
                f += cforce[b] * SIGN[end];
                t += ctq[b][end];
            }
        }
        if let Some(pi) = pi {
            for &code in &pi.list[pi.start[el] as usize..pi.start[el + 1] as usize] {
                f += pforce[(code >> 1) as usize] * SIGN[(code & 1) as usize];
            }
        }
        if let Some(mb) = mb {
            let q = &mb[el];
            f += Vector3::new(q[0], q[1], q[2]);
            t += Vector3::new(q[3], q[4], q[5]);
        }
        for w in walls {
            let ov = w.overlap(&xs[k], radius[el]);
            if ov > 0.0 {
                f += w.normal * (w.kn * ov);
            }
        }
        // (B) damping and the velocity update, axis by axis. Local damping
        // F_a −= α·|F_a|·sign(v_a) with sign(0) = 0 (no damping of a component at rest).
        let (dtm, dti) = (dt / m, dt / inertia[el]);
        let (mut v, mut om) = (vs[k], ws[k]);
        for a in 0..3 {
            let (mut fk, mut tk) = (f[a], t[a]);
            let (vk, wk) = (v[a], om[a]);
            if alpha > 0.0 {
                fk -= alpha * fk.abs() * sign(vk);
                tk -= alpha * tk.abs() * sign(wk);
            }
            if visc > 0.0 {
                fk -= vk * (visc * m);
                tk -= wk * (visc * inertia[el]);
            }
            v[a] = vk + fk * dtm;
            om[a] = wk + tk * dti;
        }
        // (C) grips and positions.
        let x = xs[k];
        let gm = mask[el];
        if gm != 0 {
            let (vp, sp) = if gm & OWN_VELOCITY != 0 { (gvel[el], Vector3::zeros()) } else { (l * (x - centre), spin) };
            for a in 0..3 {
                if gm & (1 << a) != 0 {
                    v[a] = vp[a];
                }
            }
            if gm & FIX_ROTATION != 0 {
                om = sp;
            }
        }
        xs[k] = x + v * dt;
        vs[k] = v;
        ws[k] = om;
    }
}

/// How many incidences ahead the element pass prefetches the end-load records (when
/// [`simd::prefetch_records`]): about eight elements (docs/performance.md, item (g′)).
const PREFETCH: usize = 64;

/// `s += r`, the record widened to double precision (exactly).
#[inline(always)]
fn add_load(s: &mut [f64; 6], r: &EndLoad) {
    for c in 0..6 {
        s[c] += r[c / 3][c % 3] as f64;
    }
}

/// `s` plus the records `bends[list[q]]`, `q0 ≤ q < q1`, in that order, widened and
/// added four and two lanes at a time (a 128-bit and a 64-bit load, two conversions,
/// two adds per record: the bits of [`add_load`]'s six scalar sums); with `PF`, each
/// prefetching the record [`PREFETCH`] incidences on.
///
/// # Safety
/// The CPU supports AVX and the caller runs with it enabled.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn add_loads_avx<const PF: bool>(s: [f64; 6], list: &[u32], q0: usize, q1: usize, bends: &[EndLoad]) -> [f64; 6] {
    use std::arch::x86_64::*;
    let mut a = _mm256_loadu_pd(s.as_ptr());
    let mut b = _mm_loadu_pd(s.as_ptr().add(4));
    let last = list.len().saturating_sub(1);
    assert!(q0 <= q1 && q1 <= list.len());
    for q in q0..q1 {
        if PF {
            // No bounds check: a prefetch reads nothing and cannot fault.
            let ahead = *list.get_unchecked((q + PREFETCH).min(last)) as usize;
            let r = bends.as_ptr().wrapping_add(ahead) as *const i8;
            _mm_prefetch::<_MM_HINT_T0>(r);
            _mm_prefetch::<_MM_HINT_T0>(r.wrapping_add(23));
        }
        // SAFETY: q < q1 ≤ list.len() (asserted above); the two loads read the
        // record's values 0–3 and 4–5, inside its 24 bytes (unaligned loads).
        let p = bends[*list.get_unchecked(q) as usize].as_ptr() as *const f32;
        a = _mm256_add_pd(a, _mm256_cvtps_pd(_mm_loadu_ps(p)));
        b = _mm_add_pd(b, _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(p.add(4) as *const __m128i))));
    }
    let mut out = [0.0; 6];
    _mm256_storeu_pd(out.as_mut_ptr(), a);
    _mm_storeu_pd(out.as_mut_ptr().add(4), b);
    out
}

/// The portable [`add_load`] loop where there is no AVX (never called there).
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
unsafe fn add_loads_avx<const PF: bool>(mut s: [f64; 6], list: &[u32], q0: usize, q1: usize, bends: &[EndLoad]) -> [f64; 6] {
    for &code in &list[q0..q1] {
        add_load(&mut s, &bends[code as usize]);
    }
    s
}

/// Bring the cache lines of the 24-byte record `r` (one or two) into L1 (a hint: no
/// effect on results).
#[inline(always)]
fn prefetch(r: &crate::dem::bonds::EndLoad) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = r as *const _ as *const i8;
        // SAFETY: prefetching has no side effect; both addresses lie in `r`.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(p);
            _mm_prefetch::<_MM_HINT_T0>(p.add(23));
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}

/// −1, 0 or +1 (branch-free; 0 for ±0 and NaN).
#[inline(always)]
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The element pass compiled for AVX2 and portably gives the same bits.
    #[test]
    fn element_pass_variants_agree_bitwise() {
        use rand::{Rng, SeedableRng};
        let (mut sim, _) = crate::dem::bench::lattice(3000, 9).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for k in 0..sim.elements.len() {
            sim.elements.v[k] = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            sim.elements.w[k] = Vector3::from_fn(|_, _| 10.0 * (rng.gen::<f64>() - 0.5));
            sim.elements.x[k] += Vector3::from_fn(|_, _| 1e-5 * (rng.gen::<f64>() - 0.5));
        }
        sim.params.viscous_per_s = 3.0;
        let dt = sim.update_dt().unwrap();
        sim.bonds.compute(&sim.elements, dt);
        assert!(sim.grip_mask.iter().any(|&m| m != 0), "the case has grips");
        let cx = sim.step_ctx(dt);
        let run = |variant: u8| {
            let (mut x, mut v, mut w) = (sim.elements.x.clone(), sim.elements.v.clone(), sim.elements.w.clone());
            let n = x.len();
            for off in (0..n).step_by(par::CHUNK) {
                let hi = (off + par::CHUNK).min(n);
                let (xs, vs, ws) = (&mut x[off..hi], &mut v[off..hi], &mut w[off..hi]);
                match variant {
                    0 => element_chunk_generic::<false>(&cx, off, xs, vs, ws),
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: called only when the CPU has the feature (checked below).
                    1 => unsafe { element_chunk_avx2(&cx, off, xs, vs, ws) },
                    _ => element_chunk(&cx, off, xs, vs, ws),
                }
            }
            (x, v, w)
        };
        let reference = run(0);
        assert!(reference.1 != sim.elements.v, "the pass changed the velocities");
        assert!(run(3) == reference, "dispatched variant differs from the portable one");
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                assert!(run(1) == reference, "AVX2 variant differs");
            }
        }
    }
}
