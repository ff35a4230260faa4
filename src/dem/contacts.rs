//! Linear element–element contacts and planar walls (used while packing; the seed
//! switches element stiffness off once the bonds are made, §2.2.4.1).
//!
//! Contact law, for an overlap δ = Rᵢ + Rⱼ − |xⱼ − xᵢ| > 0:
//!
//! ```text
//!     Fₙ = kₙ·δ                                  (repulsive, along n)
//!     Fₛ ← R·Fₛ − kₛ·Δuₛ,   |Fₛ| ≤ μ·Fₙ           (incremental, Coulomb friction)
//! ```
//!
//! `R` turns the old shear force into the current tangent plane keeping its length.
//! kₙ, kₛ are contact stiffnesses in N/m. Candidate pairs (gap below a skin distance)
//! are kept in a Verlet list rebuilt when elements have moved or grown by half the skin;
//! the shear force of a pair that stays in the list is carried over.

use nalgebra::Vector3;

use super::elements::Elements;
use super::neighbor::CellGrid;
use super::par;

/// Linear contact law parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Shear stiffness, N/m.
    pub ks: f64,
    /// Friction coefficient μ.
    pub friction: f64,
}

/// Contact pairs and their state.
#[derive(Debug, Clone)]
pub struct Contacts {
    /// The law.
    pub model: ContactModel,
    /// Candidate pairs, `i < j`, sorted.
    pub i: Vec<u32>,
    /// Second element of each pair.
    pub j: Vec<u32>,
    /// Force on `j` from `i` (normal + shear), N.
    pub force: Vec<Vector3<f64>>,
    /// Shear part of the force (state), N.
    pub shear: Vec<Vector3<f64>>,
    pub(crate) torque: Vec<[Vector3<f64>; 2]>,
    skin: f64,
    x_ref: Vec<Vector3<f64>>,
    r_ref: Vec<f64>,
}

impl Contacts {
    /// Empty contact set with Verlet skin `skin` (m).
    pub fn new(model: ContactModel, skin: f64) -> Self {
        Contacts {
            model,
            i: vec![],
            j: vec![],
            force: vec![],
            shear: vec![],
            torque: vec![],
            skin,
            x_ref: vec![],
            r_ref: vec![],
        }
    }

    /// Number of candidate pairs.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// `true` when there is no candidate pair.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Forget the pair list (after elements were re-ordered or removed).
    pub fn invalidate(&mut self) {
        self.i.clear();
        self.j.clear();
        self.force.clear();
        self.shear.clear();
        self.torque.clear();
        self.x_ref.clear();
        self.r_ref.clear();
    }

    /// Rebuild the pair list if elements moved or grew by more than half the skin.
    /// Returns `true` when it was rebuilt.
    pub fn refresh(&mut self, e: &Elements) -> bool {
        if self.x_ref.len() == e.len() {
            let mut dmax: f64 = 0.0;
            let mut gmax: f64 = 0.0;
            for k in 0..e.len() {
                dmax = dmax.max((e.x[k] - self.x_ref[k]).norm_squared());
                gmax = gmax.max(e.radius[k] - self.r_ref[k]);
            }
            if 2.0 * (dmax.sqrt() + gmax) < 0.5 * self.skin {
                return false;
            }
        }
        let rmax = e.radius.iter().cloned().fold(0.0, f64::max);
        let grid = CellGrid::build(&e.x, 2.0 * rmax + self.skin);
        let pairs = grid.pairs_within_gap(&e.x, &e.radius, self.skin);
        // Carry the shear state over (both lists sorted).
        let mut shear = Vec::with_capacity(pairs.len());
        let mut o = 0usize;
        for &(a, b) in &pairs {
            while o < self.i.len() && (self.i[o], self.j[o]) < (a, b) {
                o += 1;
            }
            if o < self.i.len() && (self.i[o], self.j[o]) == (a, b) {
                shear.push(self.shear[o]);
            } else {
                shear.push(Vector3::zeros());
            }
        }
        self.i = pairs.iter().map(|p| p.0).collect();
        self.j = pairs.iter().map(|p| p.1).collect();
        self.shear = shear;
        self.force = vec![Vector3::zeros(); pairs.len()];
        self.torque = vec![[Vector3::zeros(); 2]; pairs.len()];
        self.x_ref = e.x.clone();
        self.r_ref = e.radius.clone();
        true
    }

    /// Contact forces for the current positions (after [`Contacts::refresh`]).
    pub fn compute(&mut self, e: &Elements, dt: f64) {
        let m = self.model;
        let (ii, jj) = (&self.i, &self.j);
        par::for_chunks3(&mut self.shear, &mut self.torque, &mut self.force, |c, sh, tq, fo| {
            let off = c * par::CHUNK;
            for k in 0..sh.len() {
                let b = off + k;
                let (i, j) = (ii[b] as usize, jj[b] as usize);
                let d = e.x[j] - e.x[i];
                let len = d.norm();
                let ov = e.radius[i] + e.radius[j] - len;
                if ov <= 0.0 || len <= 0.0 {
                    sh[k] = Vector3::zeros();
                    tq[k] = [Vector3::zeros(); 2];
                    fo[k] = Vector3::zeros();
                    continue;
                }
                let n = d / len;
                let s0 = sh[k];
                let mut s = s0 - n * n.dot(&s0);
                let ns = s.norm();
                if ns > 0.0 {
                    s *= s0.norm() / ns;
                }
                let ai = e.radius[i] - 0.5 * ov;
                let aj = e.radius[j] - 0.5 * ov;
                let vci = e.v[i] + e.w[i].cross(&(n * ai));
                let vcj = e.v[j] - e.w[j].cross(&(n * aj));
                let du = (vcj - vci) * dt;
                let dus = du - n * du.dot(&n);
                s -= dus * m.ks;
                let fnn = m.kn * ov;
                let lim = m.friction * fnn;
                let sn = s.norm();
                if sn > lim && sn > 0.0 {
                    s *= lim / sn;
                }
                sh[k] = s;
                let f = n * fnn + s;
                fo[k] = f;
                let nf = n.cross(&f);
                tq[k] = [-nf * ai, -nf * aj];
            }
        });
    }

    /// Number of touching pairs of each element.
    pub fn touching_counts(&self, e: &Elements) -> Vec<u32> {
        let mut c = vec![0u32; e.len()];
        for b in 0..self.i.len() {
            let (i, j) = (self.i[b] as usize, self.j[b] as usize);
            if (e.x[j] - e.x[i]).norm() < e.radius[i] + e.radius[j] {
                c[i] += 1;
                c[j] += 1;
            }
        }
        c
    }
}

/// A planar, frictionless, linear wall: elements with `(x − p)·n < R` are pushed along `n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// A point of the plane, m.
    pub point: Vector3<f64>,
    /// Unit normal pointing into the domain.
    pub normal: Vector3<f64>,
    /// Normal stiffness, N/m.
    pub kn: f64,
}

impl Wall {
    /// Overlap of a sphere with the wall (positive when touching), m.
    #[inline]
    pub fn overlap(&self, x: &Vector3<f64>, r: f64) -> f64 {
        r - (x - self.point).dot(&self.normal)
    }

    /// The six walls of the box `[lo, hi]`, stiffness `kn` (N/m); order −x, +x, −y, +y, −z, +z.
    pub fn box_walls(lo: &Vector3<f64>, hi: &Vector3<f64>, kn: f64) -> Vec<Wall> {
        let mut w = vec![];
        for a in 0..3 {
            let mut n = Vector3::zeros();
            n[a] = 1.0;
            w.push(Wall { point: *lo, normal: n, kn });
            w.push(Wall { point: *hi, normal: -n, kn });
        }
        w
    }
}
