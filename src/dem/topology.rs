//! Changing bond networks: breaking, re-forming and forming bonds in a run.
//!
//! One batched edit ([`TopologyEdit`]) carries every change of a phase, applied in a
//! fixed order — breaks, then re-formations, then new bonds, each sorted — so that
//! the result does not depend on the order a driver found them in (or on threads):
//!
//! * **break** — the bond is marked dead: its stiffness and its force and moment are
//!   set to zero, so every later evaluation of the law gives exact zeros, and its end
//!   records of the current step are zeroed (a break after the force phase already
//!   removes its load from this step's integration). It stays in the table until the
//!   next compaction, so its index stays valid and it can be re-formed.
//! * **re-form** — a dead bond comes back with the stiffness its material's law gives
//!   for its *current* direction, the radius R̄ = λ·min(Rᵢ, Rⱼ), and either a rest
//!   length equal to the current length (stress-free) or one that restores a given
//!   normal force T (tension positive: ℓ₀ = ℓ − T/(kₙA), seed §2.2.7.1.3).
//! * **form** — a new bond between two elements (found by [`Simulation::bond_candidates`],
//!   the gap rule of Eq. 8), stress-free or with a restored normal force, merged into
//!   the table in `(i, j)` order.
//!
//! **Compaction** removes dead bonds (order kept). A compaction or a formation changes
//! bond indices: the element → bond incidence is rebuilt and the topology
//! [`generation`](Simulation::topology_generation) bumped, and anything that holds bond
//! indices (measurement spheres, block errors, outputs) compares its generation and
//! refuses stale use. Any edit marks the critical time step for recomputation before
//! the next step.
//!
//! **Inside a step** (the `after_forces` phase of [`super::hooks::Driver`]) breaks and
//! re-formations take effect at once, while formations and compaction — which move
//! bond indices and the load records the element pass is about to read — are queued
//! and applied at the start of the next step.

use nalgebra::Vector3;

use super::bonds::{disc, BondFrame, BondState, Bonds};
use super::elements::Elements;
use super::neighbor::CellGrid;
use super::sim::Simulation;
use crate::error::{Error, Result};

/// The rest state of a re-formed or new bond.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rest {
    /// Stress-free at the current length.
    Current,
    /// Carrying normal force `T` (N, tension positive) at the current length.
    NormalForce(f64),
}

/// One batch of topology changes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TopologyEdit {
    /// Bonds to break (indices into the table).
    pub breaks: Vec<u32>,
    /// Dead bonds to re-form.
    pub reforms: Vec<(u32, Rest)>,
    /// New bonds `(i, j, material, rest)`.
    pub forms: Vec<(u32, u32, u16, Rest)>,
}

impl TopologyEdit {
    /// `true` when the edit changes nothing.
    pub fn is_empty(&self) -> bool {
        self.breaks.is_empty() && self.reforms.is_empty() && self.forms.is_empty()
    }
}

/// What an edit did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EditCounts {
    pub broken: usize,
    pub reformed: usize,
    pub formed: usize,
}

impl Bonds {
    /// Whether bond `b` is alive (not broken).
    pub fn is_alive(&self, b: usize) -> bool {
        self.alive[b]
    }

    /// Number of live bonds.
    pub fn live(&self) -> usize {
        self.len() - self.dead
    }

    /// Number of dead bonds not yet compacted away.
    pub fn dead(&self) -> usize {
        self.dead
    }

    /// The topology generation: bumped whenever bond indices change.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Mark bond `b` dead (its loads become exact zeros, this step's records
    /// included). Returns `false` when it was dead already.
    pub fn break_bond(&mut self, b: usize) -> bool {
        if !self.alive[b] {
            return false;
        }
        self.alive[b] = false;
        self.dead += 1;
        self.epoch += 1;
        self.kn[b] = 0.0;
        self.ks[b] = 0.0;
        self.state.set(b, BondState::default());
        if let Some(m) = &mut self.matrices {
            m.k[b] = nalgebra::Matrix3::zeros();
            m.frame[b].us = [0.0; 2];
        }
        for end in 0..2 {
            if let Some(r) = self.ends.get_mut(Bonds::end_code(b, end) as usize) {
                *r = [[0.0; 3]; 2];
            }
        }
        true
    }

    /// Re-form dead bond `b` at the elements' current positions: direction, radius and
    /// stiffness (its material's law at the current direction) anew, rest state `rest`.
    pub fn reform(&mut self, e: &Elements, b: usize, rest: Rest) -> Result<()> {
        if self.alive[b] {
            return Err(Error::invalid("bond re-formation", format!("bond {b} ({}, {}) is not broken", self.i[b], self.j[b])));
        }
        let (i, j) = (self.i[b] as usize, self.j[b] as usize);
        let d = e.x[j] - e.x[i];
        let len = d.norm();
        if !(len > 0.0) {
            return Err(Error::invalid("bond re-formation", format!("elements {i} and {j} are at the same place")));
        }
        let n = d / len;
        let mat = &self.materials[self.material[b] as usize];
        let st = mat.stiffness.evaluate(&n).map_err(|er| Error::invalid("bond re-formation", format!("bond {b}: {er}")))?;
        let radius = mat.lambda * e.radius[i].min(e.radius[j]);
        let (kn, ks) = st.moment_stiffness();
        let t1 = super::bonds::perpendicular(&n);
        let k_local = st.local_matrix(&n, &t1);
        let (len0, force) = rest_state(rest, len, &n, k_local[(0, 0)], radius)?;
        if st.is_matrix_law() && self.matrices.is_none() {
            return Err(Error::invalid("bond re-formation", "a 3×3 law needs the table's matrix representation"));
        }
        self.n0[b] = n;
        self.radius[b] = radius;
        self.len0[b] = len0;
        self.kn[b] = kn;
        self.ks[b] = ks;
        self.state.set(b, BondState { force, moment: Vector3::zeros() });
        if let Some(m) = &mut self.matrices {
            m.k[b] = k_local;
            m.frame[b] = BondFrame { t1, us: [0.0; 2] };
        }
        self.alive[b] = true;
        self.dead -= 1;
        self.epoch += 1;
        Ok(())
    }

    /// Remove the dead bonds (the order of the others kept); returns how many.
    pub fn compact(&mut self) -> usize {
        let n = self.dead;
        if n > 0 {
            let keep: Vec<usize> = (0..self.len()).filter(|&b| self.alive[b]).collect();
            self.retain_order(&keep);
        }
        n
    }

    /// Form new bonds `(i, j, material, rest)` at the current positions and merge them
    /// into the table in `(i, j)` order. A pair that already has a live bond is refused.
    pub fn form(&mut self, e: &Elements, forms: &[(u32, u32, u16, Rest)]) -> Result<usize> {
        if forms.is_empty() {
            return Ok(0);
        }
        let mut f: Vec<(u32, u32, u16, Rest)> =
            forms.iter().map(|&(a, b, m, r)| if a < b { (a, b, m, r) } else { (b, a, m, r) }).collect();
        f.sort_by_key(|x| (x.0, x.1));
        for w in f.windows(2) {
            if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
                return Err(Error::invalid("bond formation", format!("pair ({}, {}) listed twice", w[0].0, w[0].1)));
            }
        }
        let n = e.len() as u32;
        for &(i, j, _, _) in &f {
            if i == j || j >= n {
                return Err(Error::invalid("bond formation", format!("({i}, {j}) does not join two elements of {n}")));
            }
            if self.live_bond(i, j).is_some() {
                return Err(Error::invalid("bond formation", format!("elements {i} and {j} are bonded already")));
            }
        }
        let before = self.len();
        for &(i, j, m, rest) in &f {
            self.push(e, i, j, m)?;
            let b = self.len() - 1;
            self.history[b] = super::bonds::history::FORMED;
            if let Rest::NormalForce(_) = rest {
                let d = e.x[j as usize] - e.x[i as usize];
                let len = d.norm();
                let kl = self.matrices.as_ref().map(|m| m.k[b][(0, 0)]).unwrap_or(self.kn[b]);
                let (len0, force) = rest_state(rest, len, &(d / len), kl, self.radius[b])?;
                self.len0[b] = len0;
                self.state.set(b, BondState { force, moment: Vector3::zeros() });
            }
        }
        self.sort();
        Ok(self.len() - before)
    }

    /// What bounds a scalar-law bond's contribution to the critical time step: kₙ, kₛ
    /// and its radius (a 3×3 law counts as stiffer at every re-formation).
    pub(crate) fn stiffness_key(&self, b: usize) -> [f64; 3] {
        [self.kn[b], self.ks[b], self.radius[b]]
    }

    /// Remove from `pairs` (sorted by `(i, j)`, `i < j`) those a live bond joins: one
    /// merge of the two sorted lists.
    pub fn drop_bonded(&self, pairs: &mut Vec<(u32, u32)>) {
        let mut k = 0usize;
        pairs.retain(|&(i, j)| {
            while k < self.len() && (self.i[k], self.j[k]) < (i, j) {
                k += 1;
            }
            let mut q = k;
            while q < self.len() && (self.i[q], self.j[q]) == (i, j) {
                if self.alive[q] {
                    return false;
                }
                q += 1;
            }
            true
        });
    }

    /// The live bond joining `i` and `j`, if any (bonds are sorted by `(i, j)`).
    pub fn live_bond(&self, i: u32, j: u32) -> Option<usize> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        let lo = self.i.partition_point(|&a| a < i);
        let hi = lo + self.i[lo..].partition_point(|&a| a == i);
        (lo..hi).find(|&b| self.j[b] == j && self.alive[b])
    }
}

/// Rest length and force on `j` for a bond of current length `len` along `n`, normal
/// stiffness `kn` per unit area and radius `radius`, in rest state `rest`.
fn rest_state(rest: Rest, len: f64, n: &Vector3<f64>, kn: f64, radius: f64) -> Result<(f64, Vector3<f64>)> {
    match rest {
        Rest::Current => Ok((len, Vector3::zeros())),
        Rest::NormalForce(t) => {
            let (a, _, _) = disc(radius);
            if !(t.is_finite() && kn > 0.0) {
                return Err(Error::invalid("bond rest state", format!("normal force {t} N with kₙ = {kn} Pa/m")));
            }
            // F on j = −kₙA(ℓ − ℓ₀)·n = −T·n.
            Ok((len - t / (kn * a), -n * t))
        }
    }
}

impl Simulation {
    /// Apply a batch of topology changes (breaks, then re-formations, then formations,
    /// each in sorted order). Inside a step's `after_forces` phase formations are
    /// queued for the start of the next step ([`super::topology`]).
    pub fn edit_topology(&mut self, edit: &TopologyEdit) -> Result<EditCounts> {
        let nb = self.bonds.len();
        let mut breaks = edit.breaks.clone();
        breaks.sort_unstable();
        breaks.dedup();
        let mut reforms = edit.reforms.clone();
        reforms.sort_by_key(|r| r.0);
        for &b in breaks.iter().chain(reforms.iter().map(|r| &r.0)) {
            if b as usize >= nb {
                return Err(Error::invalid("topology edit", format!("bond {b} does not exist ({nb} bonds)")));
            }
        }
        let mut c = EditCounts::default();
        // A break only softens (the time step in use stays safe); a re-formation can
        // stiffen, unless the bond comes back, in this same edit, with no more than the
        // stiffness it had before its break (the common slip event of a scalar law).
        let before: Vec<(u32, [f64; 3])> = breaks.iter().filter(|&&b| self.bonds.is_alive(b as usize)).map(|&b| (b, self.bonds.stiffness_key(b as usize))).collect();
        for &b in &breaks {
            c.broken += self.bonds.break_bond(b as usize) as usize;
        }
        let mut stiffer = false;
        for &(b, rest) in &reforms {
            self.bonds.reform(&self.elements, b as usize, rest)?;
            c.reformed += 1;
            let now = self.bonds.stiffness_key(b as usize);
            stiffer |= self.bonds.matrices.is_some() || match before.binary_search_by_key(&b, |x| x.0) {
                Ok(k) => (0..3).any(|q| now[q] > before[k].1[q]),
                Err(_) => true,
            };
        }
        if !edit.forms.is_empty() {
            if self.in_step() {
                self.queue_forms(&edit.forms);
            } else {
                c.formed = self.bonds.form(&self.elements, &edit.forms)?;
                self.topology_changed();
            }
        }
        if stiffer {
            self.stiffness_changed();
        }
        Ok(c)
    }

    /// Remove dead bonds now (not inside a step); returns how many.
    pub fn compact_bonds(&mut self) -> usize {
        let n = self.bonds.compact();
        if n > 0 {
            self.topology_changed();
        }
        n
    }

    /// Pairs of elements whose surfaces are closer than `gap` (m; Eq. 8: the gap rule of
    /// bonding) and that are not joined by a live bond, sorted.
    pub fn bond_candidates(&self, gap: f64) -> Vec<(u32, u32)> {
        let e = &self.elements;
        if e.is_empty() {
            return vec![];
        }
        let rmax = e.radius.iter().copied().fold(0.0, f64::max);
        let grid = CellGrid::build(&e.x, 2.0 * rmax + gap.max(0.0));
        let mut p = grid.pairs_within_gap(&e.x, &e.radius, gap);
        p.sort_unstable();
        self.bonds.drop_bonded(&mut p);
        p
    }

    /// Give every bond `material` ([`Bonds::set_material`]); the time step is
    /// recomputed before the next step.
    pub fn set_bond_material(&mut self, material: super::laws::BondMaterial) -> Result<()> {
        self.bonds.set_material(material)?;
        self.stiffness_changed();
        Ok(())
    }

    /// Install (or remove) the pair-force list; the time step is recomputed before the
    /// next step.
    pub fn set_pairs(&mut self, pairs: Option<super::pairs::PairForces>) {
        self.pairs = pairs;
        self.stiffness_changed();
    }

    /// The topology generation of the bonds ([`Bonds::generation`]).
    pub fn topology_generation(&self) -> u64 {
        self.bonds.generation()
    }
}
