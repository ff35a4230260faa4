//! Critical time step of the centred-difference scheme (PFC style).
//!
//! For each element, the translational and rotational stiffness of everything acting
//! on it is summed,
//!
//! ```text
//!     kₜ = Σ_bonds A·max(kₙ, kₛ)   (3×3 law: A·‖K‖∞, the row-sum norm bounding its eigenvalues)
//!        + Σ_contacts max(kₙᶜ, kₛᶜ) + Σ_pairs |df/dr| + Σ_walls kₙʷ + many-body terms
//!     k_r = Σ_bonds [max(kₙI, kₛJ) + A·kₛ·a²] + Σ_contacts kₛᶜ·a²     (a: arm to the contact point)
//! ```
//!
//! (pair stiffness as [`super::pairs::PairLaw::stiffness`]; many-body terms report
//! their own, [`super::manybody::ManyBody::stiffness`]); dead bonds have zero stiffness.
//!
//! and the critical step is `Δt_crit = minₑ min(√(m/kₜ), √(I/k_r))`. For a chain of
//! equal masses the exact limit is `√(2m/kₜ)`, so the estimate already has a margin of
//! √2; the automatic step is `safety·Δt_crit` (safety 0.8 by default). A requested
//! step above `Δt_crit` is refused.

use super::bonds::{disc, Bonds};
use super::contacts::{Contacts, Wall};
use super::elements::Elements;
use super::sim::Simulation;

/// Per-element stiffness sums (kₜ, k_r).
pub fn element_stiffness(e: &Elements, bonds: &Bonds, contacts: Option<&Contacts>, walls: &[Wall]) -> Vec<(f64, f64)> {
    let mut k = vec![(0.0, 0.0); e.len()];
    for b in 0..bonds.len() {
        let (i, j) = (bonds.i[b] as usize, bonds.j[b] as usize);
        let (a, ib, jb) = disc(bonds.radius[b]);
        let (kn, ks) = (bonds.kn[b], bonds.ks[b]);
        let kt = match &bonds.matrices {
            None => kn.max(ks),
            Some(m) => {
                let kk = &m.k[b];
                (0..3).map(|r| (0..3).map(|c| kk[(r, c)].abs()).sum::<f64>()).fold(0.0, f64::max)
            }
        } * a;
        let d = (e.x[j] - e.x[i]).norm();
        let gap = d - e.radius[i] - e.radius[j];
        let ksh = match &bonds.matrices {
            None => ks,
            Some(m) => m.k[b][(1, 1)].max(m.k[b][(2, 2)]).max(ks),
        };
        for (el, r) in [(i, e.radius[i]), (j, e.radius[j])] {
            let arm = r + 0.5 * gap;
            k[el].0 += kt;
            k[el].1 += (kn * ib).max(ks * jb) + a * ksh * arm * arm;
        }
    }
    if let Some(c) = contacts {
        let kc = c.model.kn.max(c.model.ks);
        for p in 0..c.len() {
            for el in [c.i[p] as usize, c.j[p] as usize] {
                let r = e.radius[el];
                k[el].0 += kc;
                k[el].1 += c.model.ks * r * r;
            }
        }
    }
    for w in walls {
        for el in 0..e.len() {
            if w.overlap(&e.x[el], e.radius[el]) > -0.05 * e.radius[el] {
                k[el].0 += w.kn;
            }
        }
    }
    k
}

/// Per-element stiffness sums (kₜ, k_r) of every interaction list of `sim`.
pub fn simulation_stiffness(sim: &Simulation) -> Vec<(f64, f64)> {
    let e = &sim.elements;
    let mut k = element_stiffness(e, &sim.bonds, sim.contacts.as_ref(), &sim.walls);
    if let Some(p) = &sim.pairs {
        for q in 0..p.len() {
            let (i, j) = (p.i[q] as usize, p.j[q] as usize);
            let kp = p.law.stiffness((e.x[j] - e.x[i]).norm());
            k[i].0 += kp;
            k[j].0 += kp;
        }
    }
    for m in &sim.many_body {
        m.stiffness(e, &sim.bonds, &mut k);
    }
    k
}

/// Critical time step of everything acting in `sim` (bonds, contacts, pair forces,
/// many-body terms, walls) and the element that sets it.
pub fn critical_of(sim: &Simulation) -> Option<(f64, usize)> {
    from_stiffness(&sim.elements, &simulation_stiffness(sim))
}

/// Critical time step `Δt_crit` (s) and the element that sets it; `None` when nothing
/// is connected (no stiffness: any step is stable).
pub fn critical(e: &Elements, bonds: &Bonds, contacts: Option<&Contacts>, walls: &[Wall]) -> Option<(f64, usize)> {
    from_stiffness(e, &element_stiffness(e, bonds, contacts, walls))
}

/// `minₑ min(√(m/kₜ), √(I/k_r))` and its element.
fn from_stiffness(e: &Elements, k: &[(f64, f64)]) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for (el, &(kt, kr)) in k.iter().enumerate() {
        let mut t = f64::INFINITY;
        if kt > 0.0 {
            t = t.min((e.mass[el] / kt).sqrt());
        }
        if kr > 0.0 {
            t = t.min((e.inertia[el] / kr).sqrt());
        }
        if t.is_finite() && best.is_none_or(|b| t < b.0) {
            best = Some((t, el));
        }
    }
    best
}
