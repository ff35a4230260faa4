//! Plasticity and fracture of the bond network (seed §2.2.6.1, §2.2.7.1).
//!
//! A [`Plasticity`] driver inspects every live bond after the forces of each step
//! ([`super::hooks`], phase 3) and decides, in bond order:
//!
//! * **removal** — a bond whose gap `g = |xⱼ − xᵢ| − Rᵢ − Rⱼ` exceeds `g_max` (Eq. 8)
//!   is broken for good (its forces reset to zero, the bond excluded);
//! * **failure** — otherwise a bond fails when its stresses (Eq. 56–57)
//!   `σ̄ = F̄ₙ/A + |M̄_b|R̄/I` (tension positive) and `τ̄ = |F̄ₛ|/A + |M̄ₜ|R̄/J` reach its
//!   strengths `σ_c`, `τ_c` ([`super::laws::StrengthLaw`]; for the gap law
//!   `σ_c = βₙkₙg_max`, `τ_c = βₛkₛg_max`, Eq. 60–62; `τ_c` times the bond's
//!   hardening factor). The mode is the larger of `σ̄/σ_c` and `τ̄/τ_c`: tension or
//!   shear, counted separately.
//!
//! **Non-hardening plasticity** (`reform`): a failed bond re-forms at once at its
//! current length — it carries no force, or, for a shear failure with force
//! restoration (§2.2.7.1.3), the fraction `restore` of the normal force it carried
//! before (`ℓ₀ = ℓ − f·T/(kₙA)`) — as long as its gap stays below `g_max`; beyond it the
//! removal rule ends it. Without `reform` every failure is permanent (brittle bonded
//! rock, Figure 57). Every step with a failure triggers a **rescan** (`rescan`): every
//! pair of elements whose gap is at most `bond_gap` (Eq. 8) and that no live bond
//! joins gets a new stress-free bond (queued, formed at the start of the next step).
//! The rescan reads a Verlet list of the unbonded pairs within `bond_gap + skin`,
//! rebuilt when an element has moved half the skin, so a rescan costs one pass over
//! that list. The list holds element indices: the elements must not be re-ordered
//! (e.g. [`Simulation::sort_morton`]) while a driver is in use.
//!
//! **Hardening** of the shear strength at every re-formation of bond `A`
//! (applied in bond order, each factor multiplying the bond's `hardening`):
//!
//! * local — `τ_c ← (1 + C₂)·τ_c` for `A` (Eq. 69);
//! * nearest-neighbour — the same factor for `A` and every live bond sharing an
//!   element with it (§2.2.7.1.1);
//! * non-local — `A` by `(1 + C₂)`, every other live bond `j` by
//!   `1 + C₁·e^{−α|d_Aj|/ℓ}·C₂` (Eq. 70), `d_Aj` the distance between the two bonds'
//!   midpoints and `ℓ` a length scale (the seed's α = 2 hardens a whole specimen,
//!   α = 20 only the neighbourhood: with ℓ the specimen height, e^{−20·0.05} ≈ 0.37 two
//!   and a half diameters away in a 50-diameter specimen). Terms below 10⁻¹² are
//!   skipped.
//!
//! The decisions depend only on the simulation's state and are applied in bond order
//! on one thread, so a run gives the same bits for any number of threads.

use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::bonds::history;
use super::elements::Elements;
use super::hooks::Driver;
use super::neighbor::CellGrid;
use super::sim::Simulation;
use super::topology::{Rest, TopologyEdit};
use super::Bonds;
use crate::error::{Error, Result};

/// How a re-formed bond hardens its surroundings (seed Eq. 69–70, §2.2.7.1.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Hardening {
    /// No hardening.
    None,
    /// The re-formed bond only: τ_c ← (1 + C₂)·τ_c.
    Local { c2: f64 },
    /// The re-formed bond and every bond sharing an element with it.
    Neighbour { c2: f64 },
    /// Eq. 70 with distance scale `length` (m).
    NonLocal { c1: f64, c2: f64, alpha: f64, length: f64 },
}

impl Hardening {
    fn check(&self) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        let good = match *self {
            Hardening::None => true,
            Hardening::Local { c2 } | Hardening::Neighbour { c2 } => ok(c2),
            Hardening::NonLocal { c1, c2, alpha, length } => ok(c1) && ok(c2) && ok(alpha) && length.is_finite() && length > 0.0,
        };
        if good {
            Ok(())
        } else {
            Err(Error::invalid("hardening", format!("{self:?}: C₁, C₂, α must be ≥ 0 and finite, the length positive")))
        }
    }
}

/// Parameters of the plasticity driver (lengths in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlasticityParams {
    /// Gap beyond which a bond is removed for good, m (Eq. 8's g_max).
    pub g_max: f64,
    /// Gap within which a rescan bonds two elements, m (Eq. 8; the assembly's bonding gap).
    pub bond_gap: f64,
    /// Re-form failed bonds below `g_max` (non-hardening plasticity); `false`: brittle.
    pub reform: bool,
    /// Rescan for new bonds at every step with a failure.
    pub rescan: bool,
    /// Fraction of the normal force restored when a bond failed in shear re-forms (0–1).
    pub restore: f64,
    /// Hardening at each re-formation.
    pub hardening: Hardening,
}

impl PlasticityParams {
    /// Check ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.g_max.is_finite() && self.g_max > 0.0) {
            return Err(Error::invalid("plasticity g_max", format!("{} m: must be positive", self.g_max)));
        }
        if !(self.bond_gap.is_finite() && self.bond_gap >= 0.0 && self.bond_gap <= self.g_max) {
            return Err(Error::invalid(
                "plasticity bond_gap",
                format!("{} m: need 0 ≤ bond gap ≤ g_max = {} m (a new bond must not be removed at once)", self.bond_gap, self.g_max),
            ));
        }
        if !(self.restore.is_finite() && (0.0..=1.0).contains(&self.restore)) {
            return Err(Error::invalid("plasticity restore", format!("{}: the restored fraction must lie in [0, 1]", self.restore)));
        }
        self.hardening.check()
    }
}

/// Why a bond failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// σ̄ ≥ σ_c.
    Tension,
    /// τ̄ ≥ τ_c.
    Shear,
    /// Its gap exceeded g_max: removed for good.
    Gap,
}

/// One failing bond found by [`Plasticity::inspect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// Bond index.
    pub bond: u32,
    /// Mode.
    pub mode: Mode,
    /// Its normal force before failing, N (tension positive).
    pub normal_force: f64,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BreakCounts {
    /// Failures in tension.
    pub tension: u64,
    /// Failures in shear.
    pub shear: u64,
    /// Bonds removed for good (gap beyond g_max, or any failure without re-formation).
    pub removed: u64,
    /// Re-formations.
    pub reformed: u64,
    /// Bonds formed by rescans.
    pub formed: u64,
    /// Rescans.
    pub rescans: u64,
}

/// The unbonded pairs within `gap + skin` of each other: a Verlet list for rescans.
///
/// Built from a cell search, without the pairs a live bond joins; a pair bonded by a
/// rescan is marked, and a bond that leaves for good puts its pair back. Between two
/// builds every element moves less than half the skin, so no pair outside the list can
/// come within `gap`: a rescan is one pass over the (few) listed pairs.
#[derive(Debug, Clone, Default)]
struct Candidates {
    pairs: Vec<(u32, u32)>,
    bonded: Vec<bool>,
    x_ref: Vec<Vector3<f64>>,
}

impl Candidates {
    fn refresh(&mut self, e: &Elements, b: &Bonds, gap: f64, skin: f64) {
        let moved = self.x_ref.len() != e.len()
            || e.x.par_iter().zip(&self.x_ref).any(|(x, r)| (x - r).norm_squared() > 0.25 * skin * skin);
        if !moved {
            return;
        }
        let rmax = e.radius.iter().copied().fold(0.0, f64::max);
        let grid = CellGrid::build(&e.x, 2.0 * rmax + gap + skin);
        let mut p = grid.pairs_within_gap(&e.x, &e.radius, gap + skin);
        p.sort_unstable();
        b.drop_bonded(&mut p);
        self.bonded = vec![false; p.len()];
        self.pairs = p;
        self.x_ref = e.x.clone();
    }

    /// A pair whose bond left for good (it may come back within the gap).
    fn returned(&mut self, i: u32, j: u32) {
        if !self.x_ref.is_empty() {
            self.pairs.push((i, j));
            self.bonded.push(false);
        }
    }

    /// Listed pairs with gap ≤ `gap` that no live bond joins, sorted; marked as bonded.
    fn bondable(&mut self, e: &Elements, b: &Bonds, gap: f64) -> Vec<(u32, u32)> {
        let mut out = vec![];
        for (k, &(i, j)) in self.pairs.iter().enumerate() {
            if self.bonded[k] {
                continue;
            }
            let reach = e.radius[i as usize] + e.radius[j as usize] + gap;
            if (e.x[j as usize] - e.x[i as usize]).norm_squared() > reach * reach {
                continue;
            }
            self.bonded[k] = true;
            if b.live_bond(i, j).is_none() {
                out.push((i, j));
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The plasticity driver (module docs).
#[derive(Debug, Clone)]
pub struct Plasticity {
    /// Parameters.
    pub params: PlasticityParams,
    /// What happened so far.
    pub counts: BreakCounts,
    /// Verlet skin of the rescan list, m.
    pub skin: f64,
    cand: Candidates,
    /// Grains of a polycrystal: bonds formed by rescans get their grain pair's material
    /// ([`crate::dem::grains`]); `None`: material 0.
    grains: Option<crate::dem::grains::GrainMaterials>,
    /// Where bonds fail, by grain interior or boundary (with `grains`).
    pub sites: Option<BreakSites>,
}

/// Where the bonds of a polycrystal fail: counts of failures and removals for good, in
/// grain interiors (index 0) and on grain boundaries (1), by the height z of the bond's
/// midpoint in `bins` equal bins over [z_lo, z_hi] (m; outside: the end bins).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct BreakSites {
    pub z_lo: f64,
    pub z_hi: f64,
    pub failures: [Vec<u64>; 2],
    pub removals: [Vec<u64>; 2],
}

impl BreakSites {
    /// Empty counts over `bins` bins.
    pub fn new(z_lo: f64, z_hi: f64, bins: usize) -> Self {
        let b = bins.max(1);
        BreakSites { z_lo, z_hi, failures: [vec![0; b], vec![0; b]], removals: [vec![0; b], vec![0; b]] }
    }

    fn bin(&self, z: f64) -> usize {
        let n = self.failures[0].len();
        (((z - self.z_lo) / (self.z_hi - self.z_lo) * n as f64).floor().max(0.0) as usize).min(n - 1)
    }

    /// Totals (interior, boundary) of failures and of removals.
    pub fn totals(&self) -> ([u64; 2], [u64; 2]) {
        let s = |v: &[Vec<u64>; 2]| [v[0].iter().sum(), v[1].iter().sum()];
        (s(&self.failures), s(&self.removals))
    }
}

impl Plasticity {
    /// A driver with `params`; `skin` (m) is the rescan list's Verlet skin.
    pub fn new(params: PlasticityParams, skin: f64) -> Result<Self> {
        params.validate()?;
        if !(skin.is_finite() && skin > 0.0) {
            return Err(Error::invalid("plasticity skin", format!("{skin} m: must be positive")));
        }
        Ok(Plasticity { params, counts: BreakCounts::default(), skin, cand: Candidates::default(), grains: None, sites: None })
    }

    /// Form bonds with the materials of their grains (a polycrystal's bond table).
    /// Failures and removals are counted by site ([`BreakSites`], `bins` height bins
    /// over [z_lo, z_hi]).
    pub fn with_grains(mut self, grains: crate::dem::grains::GrainMaterials, z_lo: f64, z_hi: f64, bins: usize) -> Self {
        self.grains = Some(grains);
        self.sites = Some(BreakSites::new(z_lo, z_hi, bins));
        self
    }

    /// The live bonds that fail now, in bond order (parallel; no side effects).
    ///
    /// Most bonds are far from both rules, and two bounds that need no positions clear
    /// them: σ̄ and τ̄ are at most `|F|/A + |M|R̄/I`, so `2(|F|²/A² + |M|²R̄²/I²) <
    /// min(σ_c, τ_c)²` rules out a failure; and, the normal force being `kₙA(ℓ − ℓ₀)`
    /// (scalar law), `ℓ ≤ ℓ₀ + |F|/(kₙA)` bounds the gap. Only the others are evaluated
    /// exactly (Eq. 56–57 at the current positions). The bonds' forces must belong to the
    /// current positions: call it between the force phase and the element pass
    /// ([`Driver::after_forces`]), as the driver does.
    pub fn inspect(&self, sim: &Simulation) -> Vec<Failure> {
        let e = &sim.elements;
        let b = &sim.bonds;
        let g_max = self.params.g_max;
        let scalar = b.matrices.is_none();
        const CH: usize = 1024;
        let n = b.len();
        (0..n.div_ceil(CH))
            .into_par_iter()
            .flat_map_iter(|c| {
                let mut out = vec![];
                for kb in c * CH..(c * CH + CH).min(n) {
                    if !b.is_alive(kb) {
                        continue;
                    }
                    let (i, j) = (b.i[kb] as usize, b.j[kb] as usize);
                    let (sc, tc) = b.strengths(kb);
                    let lim = sc.min(tc);
                    let (f2, m2) = b.state.norms2(kb);
                    let r = b.radius[kb];
                    let (a, ii, _) = super::bonds::disc(r);
                    let stress_clear = 2.0 * (f2 / (a * a) + m2 * r * r / (ii * ii)) < lim * lim;
                    let rsum = e.radius[i] + e.radius[j];
                    let kna = b.kn[kb] * a;
                    let gap_clear = scalar && kna > 0.0 && b.len0[kb] + f2.sqrt() / kna - rsum <= g_max;
                    if stress_clear && gap_clear {
                        continue;
                    }
                    let st = b.stress_state(e, kb);
                    if st.len - rsum > g_max {
                        out.push(Failure { bond: kb as u32, mode: Mode::Gap, normal_force: st.normal_force });
                        continue;
                    }
                    let (s, t) = (st.sigma, st.tau);
                    if s >= sc || t >= tc {
                        let mode = if s / sc >= t / tc { Mode::Tension } else { Mode::Shear };
                        out.push(Failure { bond: kb as u32, mode, normal_force: st.normal_force });
                    }
                }
                out
            })
            .collect()
    }

    /// Apply `failures` (from [`Plasticity::inspect`]): breaks, re-formations,
    /// hardening and the rescan.
    pub fn apply(&mut self, sim: &mut Simulation, failures: &[Failure]) -> Result<()> {
        if failures.is_empty() {
            return Ok(());
        }
        let p = self.params;
        let mut edit = TopologyEdit::default();
        let mut reformed: Vec<u32> = vec![];
        for f in failures {
            edit.breaks.push(f.bond);
            let bk = f.bond as usize;
            if let (Some(g), Some(st)) = (&self.grains, &mut self.sites) {
                let (i, j) = (sim.bonds.i[bk] as usize, sim.bonds.j[bk] as usize);
                let class = (g.grain[i] != g.grain[j]) as usize;
                let z = 0.5 * (sim.elements.x[i].z + sim.elements.x[j].z);
                let k = st.bin(z);
                if f.mode != Mode::Gap {
                    st.failures[class][k] += 1;
                }
                if !(p.reform && f.mode != Mode::Gap) {
                    st.removals[class][k] += 1;
                }
            }
            match f.mode {
                Mode::Tension => {
                    self.counts.tension += 1;
                    sim.bonds.history[bk] |= history::TENSION;
                }
                Mode::Shear => {
                    self.counts.shear += 1;
                    sim.bonds.history[bk] |= history::SHEAR;
                }
                Mode::Gap => {}
            }
            if p.reform && f.mode != Mode::Gap {
                let rest = if f.mode == Mode::Shear && p.restore > 0.0 {
                    Rest::NormalForce(p.restore * f.normal_force)
                } else {
                    Rest::Current
                };
                edit.reforms.push((f.bond, rest));
                reformed.push(f.bond);
                sim.bonds.history[bk] |= history::REFORMED;
            } else {
                self.counts.removed += 1;
                sim.bonds.history[bk] |= history::REMOVED;
                self.cand.returned(sim.bonds.i[bk], sim.bonds.j[bk]);
            }
        }
        let c = sim.edit_topology(&edit)?;
        self.counts.reformed += c.reformed as u64;
        self.harden(sim, &reformed);
        if p.rescan {
            self.cand.refresh(&sim.elements, &sim.bonds, p.bond_gap, self.skin);
            let pairs = self.cand.bondable(&sim.elements, &sim.bonds, p.bond_gap);
            let mut forms: Vec<(u32, u32, u16, Rest)> = Vec::with_capacity(pairs.len());
            for (i, j) in pairs {
                let m = match &mut self.grains {
                    Some(g) => g.material(&mut sim.bonds, i, j)?,
                    None => 0,
                };
                forms.push((i, j, m, Rest::Current));
            }
            self.counts.rescans += 1;
            self.counts.formed += forms.len() as u64;
            if !forms.is_empty() {
                sim.edit_topology(&TopologyEdit { forms, ..TopologyEdit::default() })?;
            }
        }
        Ok(())
    }

    /// Hardening at the re-formations of `reformed` (bond order).
    fn harden(&self, sim: &mut Simulation, reformed: &[u32]) {
        let b = &mut sim.bonds;
        match self.params.hardening {
            Hardening::None => {}
            Hardening::Local { c2 } => {
                for &a in reformed {
                    b.hardening[a as usize] *= 1.0 + c2;
                }
            }
            Hardening::Neighbour { c2 } => {
                // Bonds sharing an element with a re-formed one; each hardens once per event.
                let n = sim.elements.len();
                let inc = element_bonds(n, b);
                for &a in reformed {
                    let a = a as usize;
                    let (ei, ej) = (b.i[a] as usize, b.j[a] as usize);
                    let mut set: Vec<u32> = inc.of(ei).iter().chain(inc.of(ej)).copied().collect();
                    set.sort_unstable();
                    set.dedup();
                    for k in set {
                        if b.is_alive(k as usize) {
                            b.hardening[k as usize] *= 1.0 + c2;
                        }
                    }
                }
            }
            Hardening::NonLocal { c1, c2, alpha, length } => {
                let e = &sim.elements;
                let mid: Vec<Vector3<f64>> = (0..b.len()).map(|k| (e.x[b.i[k] as usize] + e.x[b.j[k] as usize]) * 0.5).collect();
                let src: Vec<(usize, Vector3<f64>)> = reformed.iter().map(|&a| (a as usize, mid[a as usize])).collect();
                let alive: Vec<bool> = (0..b.len()).map(|k| b.is_alive(k)).collect();
                // Every bond multiplies its factors over the events in bond order.
                b.hardening.par_iter_mut().enumerate().with_min_len(2048).for_each(|(k, h)| {
                    if !alive[k] {
                        return;
                    }
                    for &(a, ma) in &src {
                        if a == k {
                            *h *= 1.0 + c2;
                        } else {
                            let w = c1 * (-alpha * (mid[k] - ma).norm() / length).exp() * c2;
                            if w > 1e-12 {
                                *h *= 1.0 + w;
                            }
                        }
                    }
                });
            }
        }
    }
}

impl Driver for Plasticity {
    fn after_forces(&mut self, sim: &mut Simulation) -> Result<()> {
        let f = self.inspect(sim);
        self.apply(sim, &f)
    }
}

/// Element → bond-index incidence (CSR).
struct ElementBonds {
    start: Vec<u32>,
    list: Vec<u32>,
}

impl ElementBonds {
    fn of(&self, e: usize) -> &[u32] {
        &self.list[self.start[e] as usize..self.start[e + 1] as usize]
    }
}

fn element_bonds(n: usize, b: &Bonds) -> ElementBonds {
    let mut start = vec![0u32; n + 1];
    for k in 0..b.len() {
        start[b.i[k] as usize + 1] += 1;
        start[b.j[k] as usize + 1] += 1;
    }
    for e in 0..n {
        start[e + 1] += start[e];
    }
    let mut fill = start.clone();
    let mut list = vec![0u32; start[n] as usize];
    for k in 0..b.len() {
        for e in [b.i[k] as usize, b.j[k] as usize] {
            list[fill[e] as usize] = k as u32;
            fill[e] += 1;
        }
    }
    ElementBonds { start, list }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::laws::{BondMaterial, StiffnessLaw, StrengthLaw};
    use crate::dem::{SimParams, Simulation};

    /// Two elements of radius R at distance 2R along x, one bond of the gap law.
    fn pair(beta_n: f64, beta_s: f64, g_max: f64) -> Simulation {
        let r = 1e-3;
        let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)], vec![r, r], 8000.0, 1.0);
        let m = BondMaterial {
            stiffness: StiffnessLaw::Isotropic { kn: 1e12, ks: 2e11 },
            strength: StrengthLaw::Gap { beta_n, beta_s, g_max },
            lambda: 1.0,
        };
        let b = Bonds::with_material(&e, &[(0, 1)], m).unwrap();
        Simulation::new(e, b, SimParams::default())
    }

    fn params(g_max: f64) -> PlasticityParams {
        PlasticityParams { g_max, bond_gap: 0.0, reform: true, rescan: false, restore: 0.0, hardening: Hardening::None }
    }

    /// A bond in pure tension fails at σ_c = βₙkₙg_max and in pure shear at
    /// τ_c = βₛkₛg_max, to 1e-9 relative (Eq. 60–62).
    #[test]
    fn eq62_strengths_exact() {
        let g = 1e-4;
        let (sc, tc) = (0.01 * 1e12 * g, 0.02 * 2e11 * g);
        let pl = Plasticity::new(params(g), 1e-4).unwrap();
        let a = std::f64::consts::PI * 1e-6;
        for (rel, fails) in [(1.0 - 1e-9, false), (1.0 + 1e-9, true)] {
            let mut s = pair(0.01, 0.02, g);
            // Force on j towards i: tension.
            s.bonds.state.set(0, crate::dem::BondState { force: Vector3::new(-sc * a * rel, 0.0, 0.0), moment: Vector3::zeros() });
            let f = pl.inspect(&s);
            assert_eq!(!f.is_empty(), fails, "tension at {rel}·σ_c");
            if fails {
                assert_eq!(f[0].mode, Mode::Tension);
                assert!((f[0].normal_force - sc * a * rel).abs() < 1e-9 * sc * a);
            }
            let mut s = pair(0.01, 0.02, g);
            s.bonds.state.set(0, crate::dem::BondState { force: Vector3::new(0.0, tc * a * rel, 0.0), moment: Vector3::zeros() });
            let f = pl.inspect(&s);
            assert_eq!(!f.is_empty(), fails, "shear at {rel}·τ_c");
            if fails {
                assert_eq!(f[0].mode, Mode::Shear);
            }
        }
    }

    /// Re-formation below g_max, removal beyond it; force restoration restores the
    /// stated fraction of the normal force.
    #[test]
    fn reform_below_gmax_only_and_restoration() {
        let g = 1e-4;
        let a = std::f64::consts::PI * 1e-6;
        for restore in [0.0, 0.1, 1.0] {
            let mut s = pair(10.0, 0.02, g);
            let tc = 0.02 * 2e11 * g;
            let t = 0.3 * tc * a; // tension below σ_c
            s.bonds.state.set(0, crate::dem::BondState { force: Vector3::new(-t, 1.5 * tc * a, 0.0), moment: Vector3::zeros() });
            let mut pl = Plasticity::new(PlasticityParams { restore, ..params(g) }, 1e-4).unwrap();
            let f = pl.inspect(&s);
            assert_eq!(f.len(), 1);
            assert_eq!(f[0].mode, Mode::Shear);
            pl.apply(&mut s, &f).unwrap();
            assert!(s.bonds.is_alive(0), "re-formed below g_max");
            assert_eq!(pl.counts.reformed, 1);
            let (fnn, fs, _, _) = s.bonds.components(&s.elements, 0);
            assert!((fnn - restore * t).abs() <= 1e-12 * t, "restored normal force {fnn} vs {}", restore * t);
            assert_eq!(fs.norm(), 0.0);
            assert_ne!(s.bonds.history[0] & history::REFORMED, 0);
        }
        // Beyond g_max: removed for good, whatever the stresses.
        let mut s = pair(10.0, 10.0, g);
        s.elements.x[1].x += 1.0001 * g;
        // The forces of the moved positions (the driver runs after the force phase).
        s.bonds.compute(&s.elements, 1e-9);
        let mut pl = Plasticity::new(params(g), 1e-4).unwrap();
        let f = pl.inspect(&s);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].mode, Mode::Gap);
        pl.apply(&mut s, &f).unwrap();
        assert!(!s.bonds.is_alive(0));
        assert_eq!((pl.counts.removed, pl.counts.reformed), (1, 0));
        // Just below g_max with no stress: nothing happens.
        let mut s = pair(10.0, 10.0, g);
        s.elements.x[1].x += 0.9999 * g;
        s.bonds.compute(&s.elements, 1e-9);
        assert!(pl.inspect(&s).is_empty());
    }

    /// Eq. 69–70 on a hand-built chain of bonds: the re-formed bond gains (1 + C₂), the
    /// others 1 + C₁e^{−αd/ℓ}C₂ with d their midpoint distance; nearest-neighbour
    /// hardening reaches exactly the bonds sharing an element.
    #[test]
    fn eq69_70_hardening_on_a_chain() {
        let r = 1e-3;
        let n = 5;
        let x: Vec<Vector3<f64>> = (0..n).map(|k| Vector3::new(2.0 * r * k as f64, 0.0, 0.0)).collect();
        let e = Elements::new(x, vec![r; n], 8000.0, 1.0);
        let m = BondMaterial {
            stiffness: StiffnessLaw::Isotropic { kn: 1e12, ks: 2e11 },
            strength: StrengthLaw::Gap { beta_n: 10.0, beta_s: 0.02, g_max: 1e-4 },
            lambda: 1.0,
        };
        let pairs: Vec<(u32, u32)> = (0..n as u32 - 1).map(|k| (k, k + 1)).collect();
        let b = Bonds::with_material(&e, &pairs, m).unwrap();
        let base = Simulation::new(e, b, SimParams::default());
        let tau0 = base.bonds.strengths(2).1;
        let fail = [Failure { bond: 2, mode: Mode::Shear, normal_force: 0.0 }];
        let (c1, c2, alpha, len) = (0.5, 0.2, 3.0, 10.0 * r);
        let mut s = base.clone();
        let mut pl = Plasticity::new(PlasticityParams { hardening: Hardening::NonLocal { c1, c2, alpha, length: len }, ..params(1e-4) }, 1e-4).unwrap();
        pl.apply(&mut s, &fail).unwrap();
        for k in 0..4 {
            let d = (k as f64 - 2.0).abs() * 2.0 * r;
            let want = if k == 2 { 1.0 + c2 } else { 1.0 + c1 * (-alpha * d / len).exp() * c2 };
            let got = s.bonds.strengths(k).1 / tau0;
            assert!((got - want).abs() < 1e-12, "bond {k}: {got} vs {want}");
        }
        let mut s = base.clone();
        let mut pl = Plasticity::new(PlasticityParams { hardening: Hardening::Neighbour { c2 }, ..params(1e-4) }, 1e-4).unwrap();
        pl.apply(&mut s, &fail).unwrap();
        let got: Vec<f64> = (0..4).map(|k| s.bonds.hardening[k]).collect();
        assert_eq!(got, vec![1.0, 1.0 + c2, 1.0 + c2, 1.0 + c2]);
        let mut s = base;
        let mut pl = Plasticity::new(PlasticityParams { hardening: Hardening::Local { c2 }, ..params(1e-4) }, 1e-4).unwrap();
        pl.apply(&mut s, &fail).unwrap();
        let got: Vec<f64> = (0..4).map(|k| s.bonds.hardening[k]).collect();
        assert_eq!(got, vec![1.0, 1.0, 1.0 + c2, 1.0]);
    }

    /// A rescan bonds a close unbonded pair and leaves bonded and distant pairs alone.
    #[test]
    fn rescan_forms_within_gap_only() {
        let r = 1e-3;
        let x = vec![
            Vector3::zeros(),
            Vector3::new(2.0 * r, 0.0, 0.0),
            Vector3::new(0.0, 2.0 * r + 0.5e-4, 0.0),
            Vector3::new(0.0, 0.0, 2.0 * r + 3e-4),
        ];
        let e = Elements::new(x, vec![r; 4], 8000.0, 1.0);
        let m = BondMaterial {
            stiffness: StiffnessLaw::Isotropic { kn: 1e12, ks: 2e11 },
            strength: StrengthLaw::Gap { beta_n: 0.01, beta_s: 10.0, g_max: 1e-3 },
            lambda: 1.0,
        };
        let b = Bonds::with_material(&e, &[(0, 1)], m).unwrap();
        let mut s = Simulation::new(e, b, SimParams::default());
        let a = std::f64::consts::PI * r * r;
        s.bonds.state.set(0, crate::dem::BondState { force: Vector3::new(-2.0 * 0.01 * 1e12 * 1e-3 * a, 0.0, 0.0), moment: Vector3::zeros() });
        let mut pl = Plasticity::new(PlasticityParams { bond_gap: 1e-4, rescan: true, ..params(1e-3) }, 1e-4).unwrap();
        let f = pl.inspect(&s);
        assert_eq!(f.len(), 1);
        pl.apply(&mut s, &f).unwrap();
        assert_eq!((pl.counts.tension, pl.counts.reformed, pl.counts.formed), (1, 1, 1));
        assert_eq!(s.bonds.len(), 2);
        assert!(s.bonds.live_bond(0, 2).is_some());
        assert!(s.bonds.live_bond(0, 3).is_none());
        assert_eq!(s.bonds.history[s.bonds.live_bond(0, 2).unwrap()], history::FORMED);
    }
}
