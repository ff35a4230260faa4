//! Measurement spheres (seed §2.2.5.3.3): local stress, strain rate and strain.
//!
//! Each sphere (centre `c`, radius `r`, fully inside the assembly) holds the bonds
//! whose contact point lies inside it and the elements whose centres lie inside it
//! (membership fixed when the spheres are placed; the engine is used at small
//! strains); the contacts and pair forces, whose lists change as the elements move,
//! are found inside it anew at each evaluation. In each sphere:
//!
//! * **stress** — Love–Weber average over its bonds, contacts and pair forces,
//!   `σ = −(1/V_s)·Σ_c sym(F_c ⊗ d_c)`, `V_s = (4/3)πr³` (tension positive);
//! * **strain rate** — the least-squares velocity gradient of its elements,
//!   `L = [Σ ṽ X̃ᵀ]·[Σ X̃ X̃ᵀ]⁻¹` (centred positions X̃ and velocities ṽ), and `sym(L)`;
//! * **strain** — `ε = ∫ sym(L) dt`, integrated by [`MeasurementSpheres::integrate`].
//!
//! Averages and standard deviations over all spheres are given by [`tensor_stats`].
//!
//! The spheres hold bond indices: they record the bonds' topology generation
//! ([`super::Bonds::generation`]) and refuse, with an error, to measure a simulation
//! whose bond indices have changed since (compaction, formation, re-ordering).

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::neighbor::CellGrid;
use super::sim::{displacement_gradient, Simulation};
use crate::error::{Error, Result};

/// A set of measurement spheres.
#[derive(Debug, Clone)]
pub struct MeasurementSpheres {
    /// Centres, m.
    pub centre: Vec<Vector3<f64>>,
    /// Common radius, m.
    pub radius: f64,
    /// Element indices inside each sphere.
    pub elements: Vec<Vec<u32>>,
    /// Bond indices whose contact point lies inside each sphere.
    pub bonds: Vec<Vec<u32>>,
    /// Integrated strain of each sphere.
    pub strain: Vec<Matrix3<f64>>,
    /// Topology generation of the bonds when the spheres were placed.
    pub generation: u64,
}

impl MeasurementSpheres {
    /// `count` spheres of radius `radius` (m) with centres drawn uniformly so that each
    /// sphere lies fully inside the box `[lo, hi]` (m), from `seed`.
    pub fn random(sim: &Simulation, count: usize, radius: f64, lo: Vector3<f64>, hi: Vector3<f64>, seed: u64) -> Result<Self> {
        if !(radius > 0.0) {
            return Err(Error::invalid("measurement sphere radius", format!("must be positive, got {radius}")));
        }
        for a in 0..3 {
            if hi[a] - lo[a] <= 2.0 * radius {
                return Err(Error::invalid(
                    "measurement sphere radius",
                    format!("{radius:.3e} m: a sphere does not fit in the assembly (side {:.3e} m along axis {a})", hi[a] - lo[a]),
                ));
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let centre: Vec<Vector3<f64>> = (0..count)
            .map(|_| Vector3::from_fn(|a, _| rng.gen_range(lo[a] + radius..hi[a] - radius)))
            .collect();
        Ok(Self::at(sim, centre, radius))
    }

    /// Spheres at given centres.
    pub fn at(sim: &Simulation, centre: Vec<Vector3<f64>>, radius: f64) -> Self {
        let e = &sim.elements;
        let b = &sim.bonds;
        let grid = CellGrid::build(&e.x, radius.max(2.0 * e.mean_radius()));
        let cps: Vec<Vector3<f64>> = (0..b.len()).map(|k| contact_point(e, b.i[k] as usize, b.j[k] as usize)).collect();
        let cgrid = CellGrid::build(&cps, radius.max(2.0 * e.mean_radius()));
        let elements: Vec<Vec<u32>> = centre.par_iter().map(|c| grid.within(&e.x, c, radius)).collect();
        let bonds: Vec<Vec<u32>> = centre.par_iter().map(|c| cgrid.within(&cps, c, radius)).collect();
        let n = centre.len();
        MeasurementSpheres { centre, radius, elements, bonds, strain: vec![Matrix3::zeros(); n], generation: b.generation() }
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.centre.len()
    }

    /// `true` when there is no sphere.
    pub fn is_empty(&self) -> bool {
        self.centre.is_empty()
    }

    /// Refuse a simulation whose bond indices changed since the spheres were placed.
    pub fn check_generation(&self, sim: &Simulation) -> Result<()> {
        let g = sim.bonds.generation();
        if g != self.generation {
            return Err(Error::invalid(
                "measurement spheres",
                format!(
                    "the spheres hold the bond indices of topology generation {}, the bonds are at generation {g} \
                     (bonds were compacted, formed or re-ordered since): place the spheres again",
                    self.generation
                ),
            ));
        }
        Ok(())
    }

    /// Love–Weber stress in each sphere, Pa: its bonds, and the contacts and pair
    /// forces whose contact point lies inside it now.
    pub fn stress(&self, sim: &Simulation) -> Result<Vec<Matrix3<f64>>> {
        self.check_generation(sim)?;
        let e = &sim.elements;
        let b = &sim.bonds;
        let vol = 4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3);
        // The other lists' forces (force on j, i, j) with their contact points.
        let mut others: Vec<(Vector3<f64>, usize, usize)> = vec![];
        if let Some(c) = &sim.contacts {
            others.extend((0..c.len()).map(|k| (c.force[k], c.i[k] as usize, c.j[k] as usize)));
        }
        if let Some(p) = &sim.pairs {
            others.extend((0..p.len()).map(|k| (p.force[k], p.i[k] as usize, p.j[k] as usize)));
        }
        others.retain(|o| o.0 != Vector3::zeros());
        let cps: Vec<Vector3<f64>> = others.iter().map(|&(_, i, j)| contact_point(e, i, j)).collect();
        let cgrid = (!cps.is_empty()).then(|| CellGrid::build(&cps, self.radius.max(2.0 * e.mean_radius())));
        let central = sim.many_body_bond_forces();
        Ok(self
            .bonds
            .par_iter()
            .zip(&self.centre)
            .map(|(list, c)| {
                let mut s = Matrix3::zeros();
                for &k in list {
                    let k = k as usize;
                    let d = e.x[b.j[k] as usize] - e.x[b.i[k] as usize];
                    let mut f = b.state.force(k);
                    for m in &central {
                        f += m[k];
                    }
                    s -= f * d.transpose();
                }
                if let Some(g) = &cgrid {
                    for q in g.within(&cps, c, self.radius) {
                        let (f, i, j) = others[q as usize];
                        s -= f * (e.x[j] - e.x[i]).transpose();
                    }
                }
                (s + s.transpose()) * (0.5 / vol)
            })
            .collect())
    }

    /// Least-squares velocity gradient `L` in each sphere, 1/s (zero when a sphere has
    /// fewer than four elements or they do not span 3-D).
    pub fn velocity_gradient(&self, sim: &Simulation) -> Vec<Matrix3<f64>> {
        let e = &sim.elements;
        self.elements
            .par_iter()
            .map(|list| {
                let pts: Vec<(Vector3<f64>, Vector3<f64>)> =
                    list.iter().map(|&k| (e.x[k as usize], e.v[k as usize])).collect();
                displacement_gradient(&pts).unwrap_or_else(Matrix3::zeros)
            })
            .collect()
    }

    /// Add `sym(L)·dt` of the current velocities to each sphere's strain (call every
    /// `n` steps with `dt = n·Δt`).
    pub fn integrate(&mut self, sim: &Simulation, dt: f64) {
        let l = self.velocity_gradient(sim);
        for (s, l) in self.strain.iter_mut().zip(l) {
            *s += (l + l.transpose()) * (0.5 * dt);
        }
    }

    /// Elements per sphere.
    pub fn counts(&self) -> Vec<usize> {
        self.elements.iter().map(|l| l.len()).collect()
    }
}

/// The contact point of elements `i` and `j`: `xᵢ + (Rᵢ + g/2)·n`.
fn contact_point(e: &super::elements::Elements, i: usize, j: usize) -> Vector3<f64> {
    let d = e.x[j] - e.x[i];
    let len = d.norm();
    let gap = len - e.radius[i] - e.radius[j];
    e.x[i] + d * ((e.radius[i] + 0.5 * gap) / len)
}

/// Mean and standard deviation (component-wise) of a set of tensors.
pub fn tensor_stats(t: &[Matrix3<f64>]) -> (Matrix3<f64>, Matrix3<f64>) {
    if t.is_empty() {
        return (Matrix3::zeros(), Matrix3::zeros());
    }
    let n = t.len() as f64;
    let mean = t.iter().fold(Matrix3::zeros(), |a, x| a + x) / n;
    let var = t.iter().fold(Matrix3::zeros(), |a, x| a + (x - mean).component_mul(&(x - mean)))
        / (n - 1.0).max(1.0);
    (mean, var.map(f64::sqrt))
}
