//! Pair forces between elements on top of the bonds: a Verlet list with skin and a
//! central pair law (seed Eq. 71–74).
//!
//! The pair law of the seed (§2.2.7.2.1) is Lennard-Jones-like:
//!
//! ```text
//!     F_ij = f_ij·n,    f_ij = 24ε·(2σ¹²/r¹³ − σ⁶/r⁷)  for r < R_c,  0 beyond   (Eq. 71–73)
//! ```
//!
//! with `r = |xⱼ − xᵢ|` the centre distance and `n` the unit vector from `i` to `j`;
//! `f > 0` pushes the two apart (the force on `j` is `f·n`, on `i` `−f·n`). It is the
//! force of the potential `U(r) = 4ε[(σ/r)¹² − (σ/r)⁶]`, truncated at `R_c`; the
//! energy reported is `U(r) − U(R_c)`, the work the truncated force does. Its
//! stiffness `|df/dr| = 24ε|26σ¹²/r¹⁴ − 7σ⁶/r⁸|` enters the critical time step,
//! evaluated at `min(r, 2^{1/6}σ)` so that a pair never counts as softer than at the
//! potential's minimum.
//!
//! **The list.** Pairs with `r < R_c + skin` are listed (cell lists), sorted by
//! `(i, j)`; the list is rebuilt when an element has moved more than half the skin
//! since the last build, or, when bonded pairs are excluded (`include_bonded = false`,
//! the seed's Eq. 74 adds them: `F_c = F_b + F_ij`), when the set of bonded pairs
//! changed. The forces are computed in fixed chunks and gathered by the element pass
//! in list order, so results are the same for any number of threads.

use nalgebra::Vector3;

use super::bonds::Bonds;
use super::elements::Elements;
use super::neighbor::CellGrid;
use super::par;
use crate::error::{Error, Result};

/// A central pair law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PairLaw {
    /// The Lennard-Jones-like force of Eq. 72: ε (J), σ (m), cut-off R_c (m).
    LennardJones { epsilon: f64, sigma: f64, r_cut: f64 },
}

impl PairLaw {
    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        let PairLaw::LennardJones { epsilon, sigma, r_cut } = *self;
        if !(epsilon.is_finite() && epsilon >= 0.0 && sigma.is_finite() && sigma > 0.0 && r_cut.is_finite() && r_cut > 0.0) {
            return Err(Error::invalid("pair law", format!("ε = {epsilon} J, σ = {sigma} m, R_c = {r_cut} m: need ε ≥ 0, σ > 0, R_c > 0")));
        }
        Ok(())
    }

    /// Cut-off distance, m.
    pub fn cutoff(&self) -> f64 {
        let PairLaw::LennardJones { r_cut, .. } = *self;
        r_cut
    }

    /// `f(r)/r` from `r²` (1/m·N): the law itself, `24ε(2σ¹²/r¹⁴ − σ⁶/r⁸)` for
    /// `r < R_c`, 0 beyond — one division, no square root; the force vector on `j` is
    /// `(xⱼ − xᵢ)·f(r)/r`.
    #[inline(always)]
    pub fn force_over_r(&self, r2: f64) -> f64 {
        let PairLaw::LennardJones { epsilon, sigma, r_cut } = *self;
        if r2 >= r_cut * r_cut {
            return 0.0;
        }
        let inv2 = 1.0 / r2;
        let s2 = sigma * sigma * inv2;
        let s6 = s2 * s2 * s2;
        24.0 * epsilon * inv2 * (2.0 * s6 * s6 - s6)
    }

    /// Force magnitude `f(r)` (N, positive = repulsive): `r·`[`PairLaw::force_over_r`].
    #[inline(always)]
    pub fn force(&self, r: f64) -> f64 {
        r * self.force_over_r(r * r)
    }

    /// Energy `U(r) − U(R_c)`, J.
    pub fn energy(&self, r: f64) -> f64 {
        let PairLaw::LennardJones { epsilon, sigma, r_cut } = *self;
        if r >= r_cut {
            return 0.0;
        }
        let u = |r: f64| {
            let s6 = (sigma / r).powi(6);
            4.0 * epsilon * (s6 * s6 - s6)
        };
        u(r) - u(r_cut)
    }

    /// Stiffness `|df/dr|` at `min(r, 2^{1/6}σ)`, N/m (for the time step).
    pub fn stiffness(&self, r: f64) -> f64 {
        let PairLaw::LennardJones { epsilon, sigma, r_cut } = *self;
        if r >= r_cut {
            return 0.0;
        }
        let r = r.min(2f64.powf(1.0 / 6.0) * sigma);
        let s6 = (sigma / r).powi(6);
        24.0 * epsilon * (26.0 * s6 * s6 - 7.0 * s6).abs() / (r * r)
    }
}

/// The pair-force list.
#[derive(Debug, Clone)]
pub struct PairForces {
    /// The law.
    pub law: PairLaw,
    /// Verlet skin, m.
    pub skin: f64,
    /// Whether bonded pairs also feel the pair force (the seed's Eq. 74: yes).
    pub include_bonded: bool,
    /// Listed pairs, `i < j`, sorted.
    pub i: Vec<u32>,
    /// Second element of each pair.
    pub j: Vec<u32>,
    /// Force on `j` from `i`, N (of the last [`PairForces::compute`]).
    pub force: Vec<Vector3<f64>>,
    x_ref: Vec<Vector3<f64>>,
    bonds_epoch: u64,
}

impl PairForces {
    /// An empty list for `law` with Verlet skin `skin` (m).
    pub fn new(law: PairLaw, skin: f64, include_bonded: bool) -> Result<Self> {
        law.validate()?;
        if !(skin.is_finite() && skin > 0.0) {
            return Err(Error::invalid("pair skin", format!("{skin} m: must be positive")));
        }
        Ok(PairForces { law, skin, include_bonded, i: vec![], j: vec![], force: vec![], x_ref: vec![], bonds_epoch: u64::MAX })
    }

    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// `true` when no pair is listed.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Force the next [`PairForces::refresh`] to rebuild.
    pub fn invalidate(&mut self) {
        self.x_ref.clear();
    }

    /// Rebuild the list when an element moved more than half the skin since the last
    /// build, or (bonded pairs excluded) the bonded pairs changed. Returns `true` when
    /// rebuilt.
    pub fn refresh(&mut self, e: &Elements, bonds: &Bonds) -> bool {
        let bonds_same = self.include_bonded || self.bonds_epoch == bonds.epoch;
        if self.x_ref.len() == e.len() && bonds_same {
            let dmax = (0..e.len()).map(|k| (e.x[k] - self.x_ref[k]).norm_squared()).fold(0.0, f64::max);
            if dmax.sqrt() < 0.5 * self.skin {
                return false;
            }
        }
        let reach = self.law.cutoff() + self.skin;
        let mut pairs: Vec<(u32, u32)> = if e.is_empty() {
            vec![]
        } else {
            // Pairs within a centre distance `reach`: the gap rule with zero radii.
            let zero = vec![0.0; e.len()];
            CellGrid::build(&e.x, reach).pairs_within_gap(&e.x, &zero, reach)
        };
        if !self.include_bonded {
            pairs.retain(|&(a, b)| bonds.live_bond(a, b).is_none());
        }
        self.i = pairs.iter().map(|p| p.0).collect();
        self.j = pairs.iter().map(|p| p.1).collect();
        self.force = vec![Vector3::zeros(); pairs.len()];
        self.x_ref = e.x.clone();
        self.bonds_epoch = bonds.epoch;
        true
    }

    /// The pair forces for the current positions (after [`PairForces::refresh`]).
    pub fn compute(&mut self, e: &Elements) {
        let law = self.law;
        let (ii, jj) = (&self.i, &self.j);
        par::for_chunks(&mut self.force, |c, fo| {
            let off = c * par::CHUNK;
            for (k, f) in fo.iter_mut().enumerate() {
                let d = e.x[jj[off + k] as usize] - e.x[ii[off + k] as usize];
                *f = d * law.force_over_r(d.norm_squared());
            }
        });
    }

    /// Energy of the listed pairs at the current positions, J.
    pub fn energy(&self, e: &Elements) -> f64 {
        (0..self.len()).map(|k| self.law.energy((e.x[self.j[k] as usize] - e.x[self.i[k] as usize]).norm())).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f = −dU/dr (central differences), zero at 2^{1/6}σ, repulsive inside,
    /// attractive outside, zero beyond R_c; the stiffness at the minimum is U'' = 57.15 ε/σ².
    #[test]
    fn lennard_jones_force_is_minus_the_energy_slope() {
        let law = PairLaw::LennardJones { epsilon: 9.3176e4, sigma: 1e-3, r_cut: 1.48e-3 };
        for r in [0.95e-3, 1.05e-3, 1.2e-3, 1.4e-3] {
            let h = 1e-9;
            let slope = (law.energy(r + h) - law.energy(r - h)) / (2.0 * h);
            assert!((law.force(r) + slope).abs() <= 1e-5 * law.force(r).abs().max(1e-3), "r = {r}");
        }
        let rmin = 2f64.powf(1.0 / 6.0) * 1e-3;
        assert!(law.force(rmin).abs() < 1e-6 * law.force(0.95e-3));
        assert!(law.force(0.99 * rmin) > 0.0 && law.force(1.01 * rmin) < 0.0);
        assert_eq!(law.force(1.5e-3), 0.0);
        assert_eq!(law.energy(1.48e-3), 0.0);
        // U'' at the minimum = 36·2^{2/3}·ε/σ² (= 57.15 ε/σ²).
        let want = 36.0 * 2f64.powf(2.0 / 3.0) * 9.3176e4 / 1e-6;
        assert!((law.stiffness(rmin) - want).abs() <= 1e-9 * want);
        // Beyond the minimum a pair counts as stiff as at the minimum; closer, stiffer.
        assert_eq!(law.stiffness(1.3e-3), law.stiffness(rmin));
        assert!(law.stiffness(0.9e-3) > law.stiffness(rmin));
    }
}
