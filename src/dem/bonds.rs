//! The bond table: per-bond columns and the force kernel over all bonds.
//!
//! A bond joins elements `i < j` by a disc of radius `R̄ = λ·min(Rᵢ, Rⱼ)`; the law it
//! follows over a step — rotation of its force and moment with the bond, the normal
//! force in total form, incremental shear, twist and bending, the loads on its ends —
//! is [`super::bond_law`], written once; this file stores the bonds and runs that law
//! over all of them. The table is a structure of arrays (`i`, `j`, `n0`, `radius`,
//! `len0`, `kn`, `ks`, the state F and M by component in [`BondStates`], an optional
//! 3×3 law), kept sorted by `(i, j)`.
//!
//! **Stored laws.** Every bond refers to a [`BondMaterial`] of [`Bonds::materials`]
//! (stiffness and strength as data, [`super::laws`]); `kn`, `ks` (and the 3×3 `K`) are
//! the material's stiffness evaluated at the bond's direction when it was made, so a
//! bond formed or re-formed mid-run gets the stiffness of its orientation.
//!
//! **Laws in the kernel.** Without a 3×3 material the kernel runs the scalar law in
//! fixed chunks of [`par::CHUNK`] bonds (rayon): the AVX2 instance of the law four
//! bonds at a time where the CPU has AVX2 + FMA ([`super::bonds_avx2`]), the `f64`
//! instance for the rest and on other CPUs; both give the bits of
//! [`super::bond_law::single`]. With a 3×3 material every bond takes
//! [`super::bond_law::matrix_bond`] (scalar bonds with K = diag(kₙ, kₛ, kₛ)).
//!
//! **Bond stresses** (seed Eq. 56–57, tension positive, Potyondy & Cundall 2004):
//!
//! ```text
//!     σ̄ = −F̄ₙ/A + |M̄_b|·R̄/I,     τ̄ = |F̄ₛ|/A + |M̄ₜ|·R̄/J
//! ```
//!
//! with `F̄ₙ = F·n` the normal component of the force on `j` (negative in tension: the
//! bond pulls `j` back towards `i`), so a stretched bond has σ̄ > 0 and a compressed
//! one σ̄ < 0 up to the bending term.
//!
//! **Changing topology** ([`super::topology`]): a broken bond stays in the table,
//! dead (its stiffness and state zero, so its loads are exact zeros), until the next
//! compaction; bonds formed mid-run are merged in `(i, j)` order. Every change of the
//! bond indices bumps [`Bonds::generation`].

use nalgebra::{Matrix3, Vector3};

use super::bond_law::{self, Params};
use super::bond_state::{self, BondStates};
#[cfg(target_arch = "x86_64")]
use super::bonds_avx2;
use super::elements::Elements;
use super::laws::{BondMaterial, Stiffness, StiffnessLaw};
use super::par;
use super::simd::{self, Level};
use crate::error::{Error, Result};


/// Force and moment carried by a bond (on element `j`; the opposite acts on `i`), N and N·m.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondState {
    /// Force on `j` from `i`, N.
    pub force: Vector3<f64>,
    /// Moment on `j` from `i`, N·m.
    pub moment: Vector3<f64>,
}

/// Which translational law the bonds of a simulation follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BondLaw {
    /// kₙ, kₛ per bond.
    Scalar,
    /// Full 3×3 per-bond stiffness in the rotating bond frame ([`BondMatrices`]).
    Matrix,
}

/// Optional per-bond 3×3 stiffness (per unit area, Pa/m) in the bond frame `(n, t₁, t₂)`.
#[derive(Debug, Clone, Default)]
pub struct BondMatrices {
    /// `K` in the bond frame: rows/columns 0 = normal, 1 = t₁, 2 = t₂.
    pub k: Vec<Matrix3<f64>>,
    /// Each bond's rotating frame and shear displacement (state).
    pub frame: Vec<BondFrame>,
}

/// Rotating frame and accumulated shear displacement of a matrix-law bond.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BondFrame {
    /// First tangent `t₁` (unit, ⟂ n; rotated with the bond). `t₂ = n × t₁`.
    pub t1: Vector3<f64>,
    /// Shear displacement `(u₁, u₂)` along `(t₁, t₂)`, m.
    pub us: [f64; 2],
}

/// The parallel bonds of an assembly.
#[derive(Debug, Clone, Default)]
pub struct Bonds {
    /// First element (the smaller index).
    pub i: Vec<u32>,
    /// Second element.
    pub j: Vec<u32>,
    /// Unit direction from `i` to `j` when the bond was made.
    pub n0: Vec<Vector3<f64>>,
    /// Bond radius R̄, m.
    pub radius: Vec<f64>,
    /// Rest length ℓ₀ (centre distance when the bond was made), m.
    pub len0: Vec<f64>,
    /// Normal stiffness per unit area kₙ, Pa/m (zero for a dead bond).
    pub kn: Vec<f64>,
    /// Shear stiffness per unit area kₛ, Pa/m (zero for a dead bond).
    pub ks: Vec<f64>,
    /// Force and moment of each bond ([`BondStates`]: stored by component).
    pub state: BondStates,
    /// Optional 3×3 law (present ⇔ [`Bonds::law`] is [`BondLaw::Matrix`]).
    pub matrices: Option<BondMatrices>,
    /// Material of each bond: an index into [`Bonds::materials`].
    pub material: Vec<u16>,
    /// The bond materials (stiffness and strength laws).
    pub materials: Vec<BondMaterial>,
    /// Hardening factor of each bond's shear strength (1 for a virgin bond; seed
    /// Eq. 69–70 multiply it at every hardening event, [`super::plasticity`]).
    pub hardening: Vec<f64>,
    /// What happened to each bond in the run, a bit set of [`history`] flags.
    pub history: Vec<u8>,
    /// `false` for a broken bond not yet compacted away.
    pub(crate) alive: Vec<bool>,
    /// Number of dead bonds.
    pub(crate) dead: usize,
    /// Bumped at every change of the bond indices (compaction, formation, re-ordering).
    pub(crate) generation: u64,
    /// Bumped at every change of which pairs are bonded (breaks and re-formations too).
    pub(crate) epoch: u64,
    /// What each bond does to its ends, written by the force kernel (scratch):
    /// `[force, torque]`, per chunk of [`par::CHUNK`] bonds first on `i` for each of its
    /// bonds, then on `j`, so bond `b`'s end `e` is record `(b / C)·2C + e·C + b mod C`
    /// — the code the element → bond incidence stores ([`Bonds::end_code`]) — and the
    /// element pass reads one contiguous 24-byte record per incidence. Two stride-6
    /// streams rather than one stride-12 record per bond: the vectorised kernel stores
    /// stride 6 with contiguous vector stores after in-register shuffles.
    pub(crate) ends: Vec<EndLoad>,
}

/// Force and torque a bond applies to one of its ends (N, N·m), each component
/// rounded once to single precision (a relative error of at most 2⁻²⁴ on this
/// bond's load; the element pass sums an element's loads in double precision).
///
/// The load is a step's transient, not state: the bonds' forces and moments, the
/// positions, velocities and every sum stay in double precision, the rounding is the
/// same IEEE conversion in every kernel variant (so every variant and thread count
/// gives the same bits), and the two ends' forces are exact negatives of each other
/// (Newton's third law holds to the bit). It halves the bytes the kernel writes and
/// the element pass waits on (docs/performance.md, item (ee)).
pub(crate) type EndLoad = [[f32; 3]; 2];

/// An end load from its force and torque in double precision (rounded to nearest).
#[inline(always)]
pub(crate) fn end_load(force: &Vector3<f64>, torque: &Vector3<f64>) -> EndLoad {
    [force.map(|a| a as f32).into(), torque.map(|a| a as f32).into()]
}

/// The stresses of one bond (Eq. 56–57) and what a failure rule needs beside them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressState {
    /// σ̄, Pa (tension positive).
    pub sigma: f64,
    /// τ̄, Pa.
    pub tau: f64,
    /// Normal force −F̄ₙ, N (tension positive).
    pub normal_force: f64,
    /// Current centre distance, m.
    pub len: f64,
}

/// Flags of [`Bonds::history`]: what happened to a bond in a run.
pub mod history {
    /// Broken in tension (σ̄ ≥ σ_c) at least once.
    pub const TENSION: u8 = 1;
    /// Broken in shear (τ̄ ≥ τ_c) at least once.
    pub const SHEAR: u8 = 2;
    /// Re-formed after a break at least once.
    pub const REFORMED: u8 = 4;
    /// Formed during the run (by a rescan), not at generation.
    pub const FORMED: u8 = 8;
    /// Removed for good: its gap exceeded g_max (the bond is dead).
    pub const REMOVED: u8 = 16;
}

/// Geometry of a bond disc of radius `r`: (A, I, J).
#[inline(always)]
pub fn disc(r: f64) -> (f64, f64, f64) {
    bond_law::disc(r)
}

/// A unit vector perpendicular to `n` (deterministic).
pub fn perpendicular(n: &Vector3<f64>) -> Vector3<f64> {
    let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t = a - n * n.dot(&a);
    t / t.norm()
}

impl Bonds {
    /// Number of bonds (dead ones included until compacted).
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// `true` when there is no bond.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// The law in force.
    pub fn law(&self) -> BondLaw {
        if self.matrices.is_some() {
            BondLaw::Matrix
        } else {
            BondLaw::Scalar
        }
    }

    /// Bonds between the given pairs of `elements`, stress-free, of one unbreakable
    /// isotropic material: radius multiplier `lambda`, stiffness per unit area `kn`,
    /// `ks` (Pa/m). Pairs are stored with `i < j`, sorted.
    pub fn from_pairs(elements: &Elements, pairs: &[(u32, u32)], lambda: f64, kn: f64, ks: f64) -> Result<Self> {
        Self::with_material(elements, pairs, BondMaterial::isotropic(kn, ks, lambda))
    }

    /// Bonds between the given pairs of `elements`, stress-free, all of `material`
    /// (its stiffness law evaluated at each bond's direction).
    pub fn with_material(elements: &Elements, pairs: &[(u32, u32)], material: BondMaterial) -> Result<Self> {
        material.validate()?;
        let mut p: Vec<(u32, u32)> = pairs.iter().map(|&(a, b)| if a < b { (a, b) } else { (b, a) }).collect();
        p.sort_unstable();
        p.dedup();
        let mut b = Bonds { materials: vec![material], ..Bonds::default() };
        if b.materials[0].stiffness.is_matrix() {
            b.matrices = Some(BondMatrices::default());
        }
        for &(i, j) in &p {
            if i == j || j as usize >= elements.len() {
                return Err(Error::invalid("bond", format!("bond ({i}, {j}) does not join two elements of {}", elements.len())));
            }
            b.push(elements, i, j, 0)?;
        }
        Ok(b)
    }

    /// Append a stress-free bond of material `m` between `i` and `j` at their current
    /// distance (its stiffness from the material's law at the current direction). The
    /// table is then no longer sorted: [`super::topology`] merges new bonds in order.
    pub(crate) fn push(&mut self, elements: &Elements, i: u32, j: u32, m: u16) -> Result<()> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        let mat = self.materials.get(m as usize).ok_or_else(|| {
            Error::invalid("bond material", format!("material {m} does not exist ({} materials)", self.materials.len()))
        })?;
        let d = elements.x[j as usize] - elements.x[i as usize];
        let len = d.norm();
        if !(len > 0.0) {
            return Err(Error::invalid("bond", format!("elements {i} and {j} are at the same place")));
        }
        let n0 = d / len;
        let st = mat.stiffness.evaluate(&n0).map_err(|e| Error::invalid("bond", format!("bond ({i}, {j}): {e}")))?;
        let radius = mat.lambda * elements.radius[i as usize].min(elements.radius[j as usize]);
        if st.is_matrix_law() && self.matrices.is_none() {
            self.use_matrices();
        }
        self.i.push(i);
        self.j.push(j);
        self.n0.push(n0);
        self.radius.push(radius);
        self.len0.push(len);
        self.material.push(m);
        self.alive.push(true);
        self.hardening.push(1.0);
        self.history.push(0);
        self.state.push(BondState::default());
        let (kn, ks) = st.moment_stiffness();
        self.kn.push(kn);
        self.ks.push(ks);
        if let Some(mm) = &mut self.matrices {
            let t1 = perpendicular(&n0);
            mm.k.push(st.local_matrix(&n0, &t1));
            mm.frame.push(BondFrame { t1, us: [0.0; 2] });
        }
        self.epoch += 1;
        Ok(())
    }

    /// Switch to the 3×3 representation: every bond so far gets K = diag(kₙ, kₛ, kₛ) in
    /// its frame (the same force law), its shear state carried over.
    fn use_matrices(&mut self) {
        let mut m = BondMatrices { k: Vec::with_capacity(self.len()), frame: Vec::with_capacity(self.len()) };
        for b in 0..self.len() {
            let n = self.n0[b];
            let t1 = perpendicular(&n);
            m.k.push(Matrix3::from_diagonal(&Vector3::new(self.kn[b], self.ks[b], self.ks[b])));
            m.frame.push(BondFrame { t1, us: [0.0; 2] });
        }
        self.matrices = Some(m);
    }

    /// Add a material; returns its index.
    pub fn add_material(&mut self, m: BondMaterial) -> Result<u16> {
        m.validate()?;
        if self.materials.len() >= u16::MAX as usize {
            return Err(Error::invalid("bond material", "too many materials"));
        }
        self.materials.push(m);
        Ok((self.materials.len() - 1) as u16)
    }

    /// Give every bond `material` (replacing the table's materials by this one): its
    /// stiffness law evaluated at each bond's initial direction `n0`. A 3×3 law switches
    /// the table to the matrix representation, a scalar law back to kₙ, kₛ. A live
    /// bond keeps its force and moment (a shear force is carried into a new 3×3 frame).
    pub fn set_material(&mut self, material: BondMaterial) -> Result<()> {
        let n = self.len();
        self.set_materials(vec![material], vec![0; n])
    }

    /// Replace the table's materials by `materials` and give bond `b` material
    /// `index[b]`, each bond's stiffness its material's law at its initial direction
    /// `n0` (as [`Bonds::set_material`]; with one 3×3 law among them the whole table
    /// uses the matrix representation, a scalar law entering as diag(kₙ, kₛ, kₛ)).
    pub fn set_materials(&mut self, materials: Vec<BondMaterial>, index: Vec<u16>) -> Result<()> {
        if index.len() != self.len() {
            return Err(Error::invalid("bond materials", format!("{} material indices for {} bonds", index.len(), self.len())));
        }
        if materials.is_empty() || materials.len() > u16::MAX as usize {
            return Err(Error::invalid("bond materials", format!("{} materials (need 1 to {})", materials.len(), u16::MAX)));
        }
        for (k, m) in materials.iter().enumerate() {
            m.validate().map_err(|e| Error::invalid("bond material", format!("material {k}: {e}")))?;
        }
        if let Some(b) = index.iter().position(|&m| m as usize >= materials.len()) {
            return Err(Error::invalid("bond materials", format!("bond {b}: material {} of {}", index[b], materials.len())));
        }
        let values: Vec<Stiffness> = (0..self.len())
            .map(|b| {
                materials[index[b] as usize].stiffness.evaluate(&self.n0[b]).map_err(|e| Error::invalid("bond stiffness", format!("bond {b}: {e}")))
            })
            .collect::<Result<_>>()?;
        let matrix = materials.iter().any(|m| m.stiffness.is_matrix());
        self.materials = materials;
        self.material = index;
        if matrix {
            self.assign_matrices(&values);
        } else {
            self.matrices = None;
            for (b, v) in values.iter().enumerate() {
                if self.alive[b] {
                    (self.kn[b], self.ks[b]) = v.moment_stiffness();
                }
            }
        }
        Ok(())
    }

    /// Set every bond's kₙ, kₛ (Pa/m) from its initial direction, `f(n0) = (kn, ks)`,
    /// as values of the bond (material law [`StiffnessLaw::PerBond`]: no bond can be
    /// formed under it; use [`Bonds::set_material`] for a stored law).
    pub fn set_stiffness_with(&mut self, f: impl Fn(&Vector3<f64>) -> (f64, f64)) -> Result<()> {
        let n0 = self.n0.clone();
        self.set_stiffness_per_bond(|b| f(&n0[b]))
    }

    /// Set bond `b`'s kₙ, kₛ (Pa/m) to `f(b)` for every bond, as values of the bond
    /// (as [`Bonds::set_stiffness_with`]).
    pub fn set_stiffness_per_bond(&mut self, f: impl Fn(usize) -> (f64, f64)) -> Result<()> {
        let mut v = Vec::with_capacity(self.len());
        for b in 0..self.len() {
            let (kn, ks) = f(b);
            let s = Stiffness::Scalar { kn, ks };
            s.check().map_err(|e| Error::invalid("bond stiffness", format!("bond {b}: {e}")))?;
            v.push((kn, ks));
        }
        for (b, (kn, ks)) in v.into_iter().enumerate() {
            if self.alive[b] {
                self.kn[b] = kn;
                self.ks[b] = ks;
            }
        }
        self.per_bond_material(false);
        Ok(())
    }

    /// Switch to the 3×3 law and set each bond's stiffness matrix from its initial
    /// direction: `f(n0) = (K_global, (kn, ks))` where `K_global` (Pa/m, symmetric
    /// positive semi-definite) is the translational stiffness per unit area in the
    /// global frame at the bond's initial orientation; it is stored in the bond frame
    /// `(n0, t₁, t₂)` and rotates with the bond from then on; `(kn, ks)` set the moment
    /// stiffnesses (bending kₙI, twisting kₛJ). Values of the bond, as
    /// [`Bonds::set_stiffness_with`].
    pub fn set_matrix_with(&mut self, f: impl Fn(&Vector3<f64>) -> (Matrix3<f64>, (f64, f64))) -> Result<()> {
        let mut values = Vec::with_capacity(self.len());
        for b in 0..self.len() {
            let (k, (kn, ks)) = f(&self.n0[b]);
            let s = Stiffness::Matrix { k, kn, ks };
            s.check().map_err(|e| match e {
                Error::Numerical { .. } => Error::numerical("bond stiffness matrix", format!("bond {b}: {e}")),
                _ => Error::invalid("bond stiffness matrix", format!("bond {b}: {e}")),
            })?;
            values.push(s);
        }
        self.assign_matrices(&values);
        self.per_bond_material(true);
        Ok(())
    }

    /// The materials become one [`StiffnessLaw::PerBond`] material (the strength and λ
    /// of the first material kept).
    fn per_bond_material(&mut self, _matrix: bool) {
        let first = self.materials.first().cloned().unwrap_or_else(|| BondMaterial::isotropic(0.0, 0.0, 1.0));
        self.materials = vec![BondMaterial { stiffness: StiffnessLaw::PerBond, ..first }];
        self.material = vec![0; self.len()];
    }

    /// Store each bond's 3×3 stiffness (global frame at `n0`) in its bond frame.
    fn assign_matrices(&mut self, values: &[Stiffness]) {
        let mut m = BondMatrices { k: Vec::with_capacity(self.len()), frame: Vec::with_capacity(self.len()) };
        for (b, v) in values.iter().enumerate() {
            let n = self.n0[b];
            let t1 = perpendicular(&n);
            let t2 = n.cross(&t1);
            let kl = if self.alive[b] { v.local_matrix(&n, &t1) } else { Matrix3::zeros() };
            // Carry the current shear state over into the frame (stress-free bonds: zero).
            let f = self.state.get(b).force;
            let fs = f - n * n.dot(&f);
            let (a, _, _) = disc(self.radius[b]);
            let u = if fs.norm() > 0.0 && kl[(1, 1)] > 0.0 && kl[(2, 2)] > 0.0 {
                [-fs.dot(&t1) / (a * kl[(1, 1)]), -fs.dot(&t2) / (a * kl[(2, 2)])]
            } else {
                [0.0; 2]
            };
            m.k.push(kl);
            m.frame.push(BondFrame { t1, us: u });
            if self.alive[b] {
                (self.kn[b], self.ks[b]) = v.moment_stiffness();
            }
        }
        self.matrices = Some(m);
    }

    /// Drop the 3×3 law (back to kₙ, kₛ).
    pub fn clear_matrices(&mut self) {
        self.matrices = None;
    }

    /// Coordination number 2·(live bonds)/elements.
    pub fn coordination(&self, n_elements: usize) -> f64 {
        if n_elements == 0 {
            0.0
        } else {
            2.0 * self.live() as f64 / n_elements as f64
        }
    }

    /// Current unit normal of bond `b`, from `i` to `j`.
    pub fn normal(&self, e: &Elements, b: usize) -> Vector3<f64> {
        let d = e.x[self.j[b] as usize] - e.x[self.i[b] as usize];
        d / d.norm()
    }

    /// Normal force (signed, positive in tension: `−F̄ₙ` with `F̄ₙ = F·n` of the force on
    /// `j`), shear force vector, twisting moment (signed) and bending moment vector of
    /// bond `b`.
    pub fn components(&self, e: &Elements, b: usize) -> (f64, Vector3<f64>, f64, Vector3<f64>) {
        let n = self.normal(e, b);
        let s = self.state.get(b);
        // Force on j points towards i in tension.
        let fnn = -s.force.dot(&n);
        let fs = s.force + n * fnn;
        let mt = s.moment.dot(&n);
        let mb = s.moment - n * mt;
        (fnn, fs, mt, mb)
    }

    /// Bond stresses (σ̄, τ̄) of bond `b`, Pa (Eq. 56–57, tension positive):
    /// `σ̄ = −F̄ₙ/A + |M̄_b|R̄/I`, `τ̄ = |F̄ₛ|/A + |M̄ₜ|R̄/J` ([`Bonds::components`]).
    pub fn stresses(&self, e: &Elements, b: usize) -> (f64, f64) {
        let s = self.stress_state(e, b);
        (s.sigma, s.tau)
    }

    /// Eq. 56–57 of bond `b` with what they are made of, from one pass over its state:
    /// `F̄ₙ = −F·n` (tension positive), `|F̄ₛ|² = |F|² − F̄ₙ²`, `M̄ₜ = M·n`,
    /// `|M̄_b|² = |M|² − M̄ₜ²`, n the current direction.
    #[inline]
    pub fn stress_state(&self, e: &Elements, b: usize) -> StressState {
        let d = e.x[self.j[b] as usize] - e.x[self.i[b] as usize];
        let len = d.norm();
        let n = d / len;
        let st = self.state.get(b);
        let fnn = -st.force.dot(&n);
        let fs = (st.force.norm_squared() - fnn * fnn).max(0.0).sqrt();
        let mt = st.moment.dot(&n);
        let mb = (st.moment.norm_squared() - mt * mt).max(0.0).sqrt();
        let r = self.radius[b];
        let (a, i, j) = disc(r);
        StressState { sigma: fnn / a + mb * r / i, tau: fs / a + mt.abs() * r / j, normal_force: fnn, len }
    }

    /// Strengths (σ_c, τ_c) of bond `b`, Pa, from its material's strength law, the
    /// shear strength times the bond's [`hardening`](Bonds::hardening) factor.
    pub fn strengths(&self, b: usize) -> (f64, f64) {
        let (s, t) = self.materials[self.material[b] as usize].strength.strengths(self.kn[b], self.ks[b]);
        (s, t * self.hardening[b])
    }

    /// Elastic energy stored in bond `b`, J:
    /// `½kₙA(ℓ − ℓ₀)² + |Fₛ|²/(2kₛA) + Mₜ²/(2kₛJ) + |M_b|²/(2kₙI)` (scalar law) or
    /// `½A·u_localᵀK·u_local + …` (matrix law); zero for a dead bond.
    pub fn energy(&self, e: &Elements, b: usize) -> f64 {
        if !self.alive[b] {
            return 0.0;
        }
        let (_, fs, mt, mb) = self.components(e, b);
        let (a, i, j) = disc(self.radius[b]);
        let (kn, ks) = (self.kn[b], self.ks[b]);
        let q = |f2: f64, k: f64| if k > 0.0 { f2 / (2.0 * k) } else { 0.0 };
        let rot = q(mt * mt, ks * j) + q(mb.norm_squared(), kn * i);
        let dl = (e.x[self.j[b] as usize] - e.x[self.i[b] as usize]).norm() - self.len0[b];
        match &self.matrices {
            None => 0.5 * kn * a * dl * dl + q(fs.norm_squared(), ks * a) + rot,
            Some(m) => {
                let u = Vector3::new(dl, m.frame[b].us[0], m.frame[b].us[1]);
                0.5 * a * u.dot(&(m.k[b] * u)) + rot
            }
        }
    }

    /// Total elastic energy of all bonds, J.
    pub fn total_energy(&self, e: &Elements) -> f64 {
        (0..self.len()).map(|b| self.energy(e, b)).sum()
    }

    /// Reorder bonds by `(i, j)` after the elements were permuted with `perm`
    /// (new index k holds old element `perm[k]`).
    pub fn renumber(&mut self, perm: &[u32]) {
        let mut inv = vec![0u32; perm.len()];
        for (k, &o) in perm.iter().enumerate() {
            inv[o as usize] = k as u32;
        }
        for b in 0..self.len() {
            let (a, c) = (inv[self.i[b] as usize], inv[self.j[b] as usize]);
            if a > c {
                self.swap_ends(b);
                self.i[b] = c;
                self.j[b] = a;
            } else {
                self.i[b] = a;
                self.j[b] = c;
            }
        }
        self.sort();
    }

    /// Swap the ends of bond `b` (its force and moment act on the other element now).
    pub(crate) fn swap_ends(&mut self, b: usize) {
        self.n0[b] = -self.n0[b];
        let s = self.state.get(b);
        self.state.set(b, BondState { force: -s.force, moment: -s.moment });
        if let Some(m) = &mut self.matrices {
            // Frame (n, t₁, t₂) → (−n, t₁, −t₂): coordinates change by S = diag(−1, 1, −1),
            // K → S·K·S; u = x_j − x_i flips, so the shear displacement becomes (−u₁, u₂).
            let s = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0));
            m.k[b] = s * m.k[b] * s;
            m.frame[b].us[0] = -m.frame[b].us[0];
        }
    }

    /// Sort the bonds by `(i, j)` (a stable sort: equal pairs keep their order). Bumps
    /// the generation when the order changed.
    pub(crate) fn sort(&mut self) {
        let sorted = (1..self.len()).all(|b| (self.i[b - 1], self.j[b - 1]) <= (self.i[b], self.j[b]));
        if !sorted {
            let mut order: Vec<usize> = (0..self.len()).collect();
            order.sort_by_key(|&b| (self.i[b], self.j[b]));
            self.retain_order(&order);
        }
    }

    /// Keep the bonds `order` (indices into the table), in that order; bumps the
    /// generation.
    pub(crate) fn retain_order(&mut self, order: &[usize]) {
        fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().map(|&k| v[k]).collect()
        }
        self.i = pick(&self.i, order);
        self.j = pick(&self.j, order);
        self.n0 = pick(&self.n0, order);
        self.radius = pick(&self.radius, order);
        self.len0 = pick(&self.len0, order);
        self.kn = pick(&self.kn, order);
        self.ks = pick(&self.ks, order);
        self.material = pick(&self.material, order);
        self.alive = pick(&self.alive, order);
        self.hardening = pick(&self.hardening, order);
        self.history = pick(&self.history, order);
        self.dead = self.alive.iter().filter(|&&a| !a).count();
        self.state = self.state.pick(order);
        if let Some(m) = &mut self.matrices {
            m.k = pick(&m.k, order);
            m.frame = pick(&m.frame, order);
        }
        self.generation += 1;
        self.epoch += 1;
    }

    /// Update every bond's force and moment for the motion of the last step and write
    /// the loads on its two ends (the force kernel of a step; parallel, deterministic).
    pub fn compute(&mut self, e: &Elements, dt: f64) {
        let n = self.len();
        const C: usize = par::CHUNK;
        let nrec = 2 * C * par::chunks(n);
        if self.ends.len() != nrec {
            self.ends.resize(nrec, [[0.0; 3]; 2]);
        }
        assert_eq!(self.state.len(), n, "one force and moment per bond");
        let (ii, jj, rad, kn, ks, l0) = (&self.i, &self.j, &self.radius, &self.kn, &self.ks, &self.len0);
        let rows = self.state.rows_mut();
        // Chunk c's records: its bonds' `i` ends, then (from C on) their `j` ends.
        fn ends_of(n: usize, c: usize, piece: &mut [EndLoad]) -> (&mut [EndLoad], &mut [EndLoad]) {
            let m = C.min(n - c * C);
            let (oi, oj) = piece.split_at_mut(C);
            (&mut oi[..m], &mut oj[..m])
        }
        match &mut self.matrices {
            None => par::for_pieces2(&mut self.ends, 2 * C, rows, bond_state::BLOCK, |c, piece, st| {
                let off = c * C;
                let cols = Cols { i: &ii[off..], j: &jj[off..], rad: &rad[off..], l0: &l0[off..], kn: &kn[off..], ks: &ks[off..] };
                let (oi, oj) = ends_of(n, c, piece);
                scalar_chunk(e, &cols, dt, st, oi, oj);
            }),
            Some(m) => {
                let kk = &m.k;
                par::for_pieces3(&mut m.frame, C, rows, bond_state::BLOCK, &mut self.ends, 2 * C, |c, fr, st, piece| {
                    let off = c * C;
                    let (oi, oj) = ends_of(n, c, piece);
                    let cols = Cols { i: &ii[off..], j: &jj[off..], rad: &rad[off..], l0: &l0[off..], kn: &kn[off..], ks: &ks[off..] };
                    matrix_chunk(e, &cols, &kk[off..], fr, dt, st, oi, oj);
                });
            }
        }
    }

    /// The end loads of the last [`Bonds::compute`], bond `b`'s end `e` at
    /// [`Bonds::end_code`]`(b, e)`.
    pub(crate) fn end_loads(&self) -> &[EndLoad] {
        &self.ends
    }

    /// Index of bond `b`'s end `e` (0 = `i`, 1 = `j`) in [`Bonds::end_loads`]:
    /// `(b / C)·2C + e·C + b mod C` with `C` = [`par::CHUNK`] (each chunk's `i` ends,
    /// then its `j` ends).
    #[inline(always)]
    pub(crate) fn end_code(b: usize, e: usize) -> u32 {
        const C: usize = par::CHUNK;
        ((b / C) * 2 * C + e * C + b % C) as u32
    }
}

impl Stiffness {
    /// The moment stiffnesses (kₙ for bending, kₛ for twisting), Pa/m.
    pub(crate) fn moment_stiffness(&self) -> (f64, f64) {
        match *self {
            Stiffness::Scalar { kn, ks } | Stiffness::Matrix { kn, ks, .. } => (kn, ks),
        }
    }

    /// Whether the value needs the 3×3 representation.
    pub(crate) fn is_matrix_law(&self) -> bool {
        matches!(self, Stiffness::Matrix { .. })
    }

    /// The translational stiffness in the bond frame `(n, t₁, n × t₁)`.
    pub(crate) fn local_matrix(&self, n: &Vector3<f64>, t1: &Vector3<f64>) -> Matrix3<f64> {
        match *self {
            Stiffness::Scalar { kn, ks } => Matrix3::from_diagonal(&Vector3::new(kn, ks, ks)),
            Stiffness::Matrix { k, .. } => {
                let q = Matrix3::from_columns(&[*n, *t1, n.cross(t1)]);
                q.transpose() * k * q
            }
        }
    }
}

/// What the AVX2 kernel reads for one chunk: the element arrays (flat: three values
/// per element for x, v, ω; one radius) and the chunk's bond columns.
pub(crate) struct KernelInputs<'a> {
    pub x: &'a [f64],
    pub v: &'a [f64],
    pub w: &'a [f64],
    pub r: &'a [f64],
    pub ci: &'a [u32],
    pub cj: &'a [u32],
    pub rad: &'a [f64],
    pub l0: &'a [f64],
    pub kn: &'a [f64],
    pub ks: &'a [f64],
}

/// Per-bond parameter columns of one chunk.
struct Cols<'a> {
    i: &'a [u32],
    j: &'a [u32],
    rad: &'a [f64],
    l0: &'a [f64],
    kn: &'a [f64],
    ks: &'a [f64],
}

/// Scalar-law kernel over one chunk, at the level of [`simd::level`]: the AVX2
/// instance of the law for the chunk's whole groups of four bonds and the `f64`
/// instance for the rest, or the `f64` instance alone.
fn scalar_chunk(e: &Elements, c: &Cols<'_>, dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    match simd::level() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the level is never above what the CPU supports (`simd::level`).
        Level::Avx2 => unsafe { scalar_chunk_avx2(e, c, dt, st, oi, oj) },
        _ => scalar_chunk_generic(e, c, dt, st, oi, oj),
    }
}

/// One chunk of 3×3-law bonds ([`bond_law::matrix_bond`] per bond): compiled with FMA
/// where the CPU has it (the law's `mul_add`s in hardware, not in software), the same bits.
#[allow(clippy::too_many_arguments)]
fn matrix_chunk(e: &Elements, c: &Cols<'_>, kk: &[Matrix3<f64>], fr: &mut [BondFrame], dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    match simd::level() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the level is never above what the CPU supports (`simd::level`).
        Level::Avx2 => unsafe { matrix_chunk_fma(e, c, kk, fr, dt, st, oi, oj) },
        _ => matrix_chunk_body(e, c, kk, fr, dt, st, oi, oj),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn matrix_chunk_fma(e: &Elements, c: &Cols<'_>, kk: &[Matrix3<f64>], fr: &mut [BondFrame], dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    matrix_chunk_body(e, c, kk, fr, dt, st, oi, oj)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn matrix_chunk_body(e: &Elements, c: &Cols<'_>, kk: &[Matrix3<f64>], fr: &mut [BondFrame], dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    for k in 0..fr.len() {
        let p = Params { radius: c.rad[k], len0: c.l0[k], kn: c.kn[k], ks: c.ks[k] };
        let mut s = bond_state::block_get(st, k);
        let [li, lj] = bond_law::matrix_bond(e, c.i[k] as usize, c.j[k] as usize, p, &kk[k], &mut fr[k], dt, &mut s);
        bond_state::block_set(st, k, &s);
        oi[k] = end_load(&li[0], &li[1]);
        oj[k] = end_load(&lj[0], &lj[1]);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn scalar_chunk_avx2(e: &Elements, c: &Cols<'_>, dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    // SAFETY: the CPU supports AVX2 and FMA (this function's contract); the body has
    // checked the indices and the lengths `bonds_avx2::groups` needs.
    scalar_chunk_body(e, c, dt, st, oi, oj, |p, sf, ti, tj, h, dt| unsafe { bonds_avx2::groups(p, sf, ti, tj, h, dt) })
}

/// Flat view of a slice of vectors (nalgebra's `Vector3<f64>` is `repr(C)` `[f64; 3]`).
#[inline(always)]
fn flat(v: &[Vector3<f64>]) -> &[f64] {
    const _: () = assert!(std::mem::size_of::<Vector3<f64>>() == 24);
    // SAFETY: Vector3<f64> is three contiguous f64 with the alignment of f64.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f64, 3 * v.len()) }
}

#[inline(always)]
fn flat_ends(v: &mut [EndLoad]) -> &mut [f32] {
    const _: () = assert!(std::mem::size_of::<EndLoad>() == 24);
    // SAFETY: [[f32; 3]; 2] is six contiguous f32.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut f32, 6 * v.len()) }
}

/// Bonds per block of the kernel's two phases.
pub(crate) const KB: usize = 64;

/// What phase 1 of the kernel gathers for a block of [`KB`] bonds, by component:
/// `d = xⱼ − xᵢ`, `Δv = vⱼ − vᵢ`, `ωᵢ`, `ωⱼ`, `Rᵢ`, `Rⱼ`. Phase 2 reads it back from L1
/// with contiguous loads, so that its long arithmetic chain does not wait on gathers.
#[repr(C, align(64))]
pub(crate) struct Geo {
    pub d: [[f64; KB]; 3],
    pub u: [[f64; KB]; 3],
    pub wi: [[f64; KB]; 3],
    pub wj: [[f64; KB]; 3],
    pub ri: [f64; KB],
    pub rj: [f64; KB],
}

impl Geo {
    fn new() -> Self {
        Geo {
            d: [[0.0; KB]; 3],
            u: [[0.0; KB]; 3],
            wi: [[0.0; KB]; 3],
            wj: [[0.0; KB]; 3],
            ri: [0.0; KB],
            rj: [0.0; KB],
        }
    }
}

/// Phase 1, portable: bonds `k0..ci.len()` of the block (`ci.len() ≤ KB`).
///
/// # Safety
/// Every index in `ci`, `cj` is below the element count; `x`, `v`, `w` hold three and
/// `r` one value per element.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
unsafe fn geo_scalar(
    x: &[f64],
    v: &[f64],
    w: &[f64],
    r: &[f64],
    ci: &[u32],
    cj: &[u32],
    k0: usize,
    out: &mut Geo,
) {
    for k in k0..ci.len() {
        let ie = *ci.get_unchecked(k) as usize;
        let je = *cj.get_unchecked(k) as usize;
        let (i, j) = (3 * ie, 3 * je);
        let g = |a: &[f64], o: usize| *a.get_unchecked(o);
        for c in 0..3 {
            out.d[c][k] = g(x, j + c) - g(x, i + c);
            out.u[c][k] = g(v, j + c) - g(v, i + c);
            out.wi[c][k] = g(w, i + c);
            out.wj[c][k] = g(w, j + c);
        }
        out.ri[k] = g(r, ie);
        out.rj[k] = g(r, je);
    }
}

#[inline(always)]
fn scalar_chunk_generic(e: &Elements, c: &Cols<'_>, dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    scalar_chunk_body(e, c, dt, st, oi, oj, |_, _, _, _, _, _| 0)
}

/// The kernel over one chunk: first `fast` (a vector kernel that does the chunk's
/// leading bonds and says how many), then the rest in blocks of [`KB`] bonds, phase 1
/// ([`geo_scalar`]) gathering the elements' data into a [`Geo`] and phase 2 running the
/// `f64` instance of the law on it.
#[inline(always)]
fn scalar_chunk_body(
    e: &Elements,
    c: &Cols<'_>,
    dt: f64,
    st: &mut [f64],
    oi: &mut [EndLoad],
    oj: &mut [EndLoad],
    fast: impl FnOnce(&KernelInputs<'_>, &mut [f64], &mut [f32], &mut [f32], f64, f64) -> usize,
) {
    let n = oi.len();
    let ne = e.len();
    assert!(oj.len() == n && n <= par::CHUNK && st.len() >= bond_state::BLOCK, "one state block and load record per bond end");
    let (ci, cj) = (&c.i[..n], &c.j[..n]);
    // One vectorised pass over the indices (a `chain().all()` runs element by element).
    let top = ci.iter().zip(cj).fold(0u32, |m, (&a, &b)| m.max(a).max(b));
    assert!(n == 0 || (top as usize) < ne, "bond joins an element that does not exist");
    let (x, v, w, r) = (flat(&e.x), flat(&e.v), flat(&e.w), &e.radius[..ne]);
    let (crb, cl0, ckn, cks) = (&c.rad[..n], &c.l0[..n], &c.kn[..n], &c.ks[..n]);
    let sf = &mut st[..bond_state::BLOCK];
    let (ti, tj) = (flat_ends(oi), flat_ends(oj));
    let h = 0.5 * dt;
    let inputs = KernelInputs { x, v, w, r, ci, cj, rad: crb, l0: cl0, kn: ckn, ks: cks };
    let mut lo = fast(&inputs, sf, ti, tj, h, dt);
    assert!(lo <= n);
    let mut gb = Geo::new();
    while lo < n {
        let hi = (lo + KB).min(n);
        // SAFETY: every index is below the element count (checked above).
        unsafe { geo_scalar(x, v, w, r, &ci[lo..hi], &cj[lo..hi], 0, &mut gb) };
        phase2(&gb, lo, hi, &inputs, sf, ti, tj, h, dt);
        lo = hi;
    }
}

/// Phase 2 of the kernel: the `f64` instance of [`bond_law::parallel_bond`] for bonds
/// `lo..hi` of the chunk from their [`Geo`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn phase2(gb: &Geo, lo: usize, hi: usize, p: &KernelInputs<'_>, sf: &mut [f64], ti: &mut [f32], tj: &mut [f32], h: f64, dt: f64) {
    const C: usize = par::CHUNK;
    assert!(hi - lo <= KB && hi <= p.rad.len() && hi <= p.l0.len() && hi <= p.kn.len() && hi <= p.ks.len());
    assert!(sf.len() >= bond_state::BLOCK && ti.len() >= 6 * hi && tj.len() >= 6 * hi);
    for k in lo..hi {
        let q = k - lo;
        // SAFETY: q < KB; k < hi (checked above against every column); the state
        // block holds 6·CHUNK values and k < CHUNK.
        unsafe {
            let gq = |a: &[f64; KB]| *a.get_unchecked(q);
            let g3 = |a: &[[f64; KB]; 3]| [gq(&a[0]), gq(&a[1]), gq(&a[2])];
            let g = bond_law::Geometry { d: g3(&gb.d), u: g3(&gb.u), wi: g3(&gb.wi), wj: g3(&gb.wj), ri: gq(&gb.ri), rj: gq(&gb.rj) };
            // Component c of bond k at c·CHUNK + k (`bond_state`).
            let sv = |c: usize| *sf.get_unchecked(c * C + k);
            let state = || ([sv(0), sv(1), sv(2)], [sv(3), sv(4), sv(5)]);
            let col = |a: &[f64]| *a.get_unchecked(k);
            let params = || Params { radius: col(p.rad), len0: col(p.l0), kn: col(p.kn), ks: col(p.ks) };
            let u = bond_law::parallel_bond(&g, params, state, h, dt);
            for c in 0..3 {
                *sf.get_unchecked_mut(c * C + k) = u.force[c];
                *sf.get_unchecked_mut((3 + c) * C + k) = u.moment[c];
            }
            // The loads rounded to single precision (`EndLoad`).
            let s6 = 6 * k;
            for o in 0..6 {
                *ti.get_unchecked_mut(s6 + o) = u.li[o] as f32;
                *tj.get_unchecked_mut(s6 + o) = u.lj[o] as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An end load's force and torque, widened to double precision (exactly).
    fn widen(r: &EndLoad) -> [Vector3<f64>; 2] {
        r.map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
    }

    /// A lattice with random motion, forces and rest lengths (every term of the law
    /// active).
    fn stirred(seed: u64) -> (Elements, Bonds) {
        use rand::{Rng, SeedableRng};
        let (sim, _) = crate::dem::bench::lattice(3000, 5).unwrap();
        let mut e = sim.elements.clone();
        let mut b = sim.bonds.clone();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for k in 0..e.len() {
            e.v[k] = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            e.w[k] = Vector3::from_fn(|_, _| 100.0 * (rng.gen::<f64>() - 0.5));
            e.x[k] += Vector3::from_fn(|_, _| 1e-5 * (rng.gen::<f64>() - 0.5));
        }
        for k in 0..b.len() {
            let force = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            let moment = Vector3::from_fn(|_, _| 1e-4 * (rng.gen::<f64>() - 0.5));
            b.state.set(k, BondState { force, moment });
            b.len0[k] *= 1.0 + 1e-3 * (rng.gen::<f64>() - 0.5);
        }
        (e, b)
    }

    /// The whole-table kernel (whatever level this CPU runs) gives, bond by bond, the
    /// bits of the per-bond reference `bond_law::single`, and end loads that are that
    /// reference rounded once to single precision, over several chunks and a last
    /// chunk that ends inside a group.
    #[test]
    fn kernel_matches_the_per_bond_reference_bitwise() {
        let (e, mut b) = stirred(7);
        assert!(b.len() > 2 * par::CHUNK && b.len() % 4 != 0, "several chunks and a partial group ({} bonds)", b.len());
        let dt = 1e-6;
        let mut reference = vec![];
        for k in 0..b.len() {
            let mut s = b.state.get(k);
            let p = Params { radius: b.radius[k], len0: b.len0[k], kn: b.kn[k], ks: b.ks[k] };
            let loads = bond_law::single(&e, b.i[k] as usize, b.j[k] as usize, p, dt, &mut s);
            reference.push((s, loads));
        }
        b.compute(&e, dt);
        for (k, (s, [li, lj])) in reference.iter().enumerate() {
            assert!(b.state.get(k) == *s, "state of bond {k}");
            let l = b.end_loads();
            let (ri, rj) = (&l[Bonds::end_code(k, 0) as usize], &l[Bonds::end_code(k, 1) as usize]);
            assert!(*ri == end_load(&li[0], &li[1]) && *rj == end_load(&lj[0], &lj[1]), "end loads of bond {k}");
            let (wi, wj) = (widen(ri), widen(rj));
            assert!(wi[0] == -wj[0] && wj[0] != Vector3::zeros(), "Newton's third law for bond {k}");
        }
    }

    /// Every kernel variant this CPU has gives the bits of the portable `f64` instance:
    /// for bonds sorted by `i`, in random order, for a chunk that ends inside a group of
    /// four and for the last bonds of the element array (value-by-value loads).
    #[test]
    fn simd_and_portable_kernels_agree_bitwise() {
        use rand::seq::SliceRandom;
        use rand::SeedableRng;
        let (e, b) = stirred(3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut shuffled: Vec<usize> = (0..b.len()).collect();
        shuffled.shuffle(&mut rng);
        let cases: [(&str, Vec<usize>); 4] = [
            ("sorted", (0..par::CHUNK).collect()),
            ("random order", shuffled[..par::CHUNK].to_vec()),
            ("partial group", (0..1021).collect()),
            ("end of the element array", (b.len() - 1021..b.len()).collect()),
        ];
        let mut variants: Vec<(&str, Level)> = vec![("portable", Level::Portable)];
        if Level::detected() >= Level::Avx2 {
            variants.push(("AVX2", Level::Avx2));
        }
        for (name, idx) in &cases {
            let col = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
            let (ci, cj): (Vec<u32>, Vec<u32>) = idx.iter().map(|&k| (b.i[k], b.j[k])).unzip();
            let (rad, l0, kn, ks) = (col(&b.radius), col(&b.len0), col(&b.kn), col(&b.ks));
            let cols = Cols { i: &ci, j: &cj, rad: &rad, l0: &l0, kn: &kn, ks: &ks };
            let n = idx.len();
            let run = |level: Level| {
                let mut st = vec![0.0; bond_state::BLOCK];
                for (k, &bk) in idx.iter().enumerate() {
                    let s = b.state.get(bk);
                    bond_state::block_set(&mut st, k, &s);
                }
                let mut oi = vec![[[0.0f32; 3]; 2]; n];
                let mut oj = oi.clone();
                for _ in 0..3 {
                    match level {
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: only levels the CPU has are listed (checked above).
                        Level::Avx2 => unsafe { scalar_chunk_avx2(&e, &cols, 1e-6, &mut st, &mut oi, &mut oj) },
                        _ => scalar_chunk_generic(&e, &cols, 1e-6, &mut st, &mut oi, &mut oj),
                    }
                }
                (st, (oi, oj))
            };
            let reference = run(Level::Portable);
            assert!(reference.0.iter().any(|&v| v != 0.0), "{name}: the case loads the bonds");
            for &(vname, level) in &variants[1..] {
                assert!(run(level) == reference, "{name}: {vname} and portable kernels differ");
            }
        }
    }

    #[test]
    fn indefinite_matrix_is_refused() {
        let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)], vec![1.0, 1.0], 1.0, 1.0);
        let mut b = Bonds::from_pairs(&e, &[(0, 1)], 1.0, 1.0, 1.0).unwrap();
        let r = b.set_matrix_with(|_| (Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)), (1.0, 1.0)));
        assert!(r.is_err());
    }

    /// Eq. 56–57 with tension positive: a two-element bond stretched by δ has
    /// σ̄ = kₙδ (the beam value F/A), compressed by δ σ̄ = −kₙδ; a shear displacement
    /// gives τ̄ = kₛ·u, a twist θ gives τ̄ = kₛ·J·θ·R̄/J = kₛθR̄, a bend gives σ̄ = kₙθR̄.
    #[test]
    fn bond_stresses_follow_eq_56_57_with_tension_positive() {
        let (kn, ks, r) = (4e12, 1e12, 1e-3);
        let make = |d: f64| {
            let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0 * r, 0.0, 0.0)], vec![r, r], 8000.0, 1.0);
            let b = Bonds::from_pairs(&e, &[(0, 1)], 1.0, kn, ks).unwrap();
            let mut e2 = e.clone();
            e2.x[1].x += d;
            (e2, b)
        };
        for (delta, sign) in [(1e-7, 1.0), (-1e-7, -1.0)] {
            let (e, mut b) = make(delta);
            b.compute(&e, 1e-9);
            let (s, t) = b.stresses(&e, 0);
            assert!((s - sign * kn * delta.abs()).abs() <= 1e-9 * kn * delta.abs(), "σ̄ = {s} for δ = {delta}");
            assert!(t.abs() <= 1e-9 * kn * delta.abs(), "no shear stress in pure stretch: {t}");
        }
        // Shear: element 1 moved by u along y over one step.
        let (mut e, mut b) = make(0.0);
        let u = 1e-8;
        let dt = 1e-6;
        e.v[1] = Vector3::new(0.0, u / dt, 0.0);
        b.compute(&e, dt);
        let (_, t) = b.stresses(&e, 0);
        assert!((t - ks * u).abs() <= 1e-6 * ks * u, "τ̄ = {t} vs kₛu = {}", ks * u);
        // Twist θ about the bond axis, and bending θ about z.
        for (axis, twist) in [(Vector3::x(), true), (Vector3::z(), false)] {
            let (mut e, mut b) = make(0.0);
            let th = 1e-6;
            e.w[1] = axis * (th / dt);
            b.compute(&e, dt);
            let (s, t) = b.stresses(&e, 0);
            if twist {
                assert!((t - ks * th * r).abs() <= 1e-6 * ks * th * r, "twist τ̄ = {t}");
            } else {
                // Bending plus the small shear force from the spin of the contact point.
                assert!((s - kn * th * r).abs() <= 1e-6 * kn * th * r, "bending σ̄ = {s}");
            }
        }
    }
}
