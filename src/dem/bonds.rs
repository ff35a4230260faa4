//! Parallel bonds (Potyondy & Cundall 2004; seed Eq. 7, Eq. 56–57).
//!
//! A bond joins elements `i` and `j` (stored with `i < j`) by a disc of radius
//! `R̄ = λ·min(Rᵢ, Rⱼ)` (λ = 1 by default) with
//!
//! ```text
//!     A = πR̄²,   I = πR̄⁴/4,   J = πR̄⁴/2.
//! ```
//!
//! It carries a force `F` (the force on `j` from `i`; `−F` acts on `i`) and a moment
//! `M` (on `j`; `−M` on `i`), updated each step from the relative motion at the contact
//! point `c = xᵢ + (Rᵢ + g/2)·n` (gap `g = |xⱼ − xᵢ| − Rᵢ − Rⱼ`, unit normal `n` from
//! `i` to `j`):
//!
//! ```text
//!     Fₙ = −kₙ·A·(ℓ − ℓ₀)·n                              (Eq. 7, normal; total form)
//!     ΔFₛ = −kₛ·A·Δuₛ                                    (Eq. 7, shear)
//!     ΔM = −kₛ·J·Δθₜ − kₙ·I·Δθ_b                         (P&C 2004 Eq. 9–10)
//! ```
//!
//! with `ℓ`, `ℓ₀` the current and initial centre distance, `Δu = (v_c,j − v_c,i)·Δt`
//! the relative displacement of the contact point (its shear part `Δuₛ`), and
//! `Δθ = (ωⱼ − ωᵢ)·Δt` split into twist (along `n`) and bending. For a constant kₙ the
//! normal force in total form equals the sum of PFC's increments `−kₙA·Δuₙ`, but it is
//! exact under rigid motion of any size and keeps tension and compression symmetric. kₙ, kₛ are stiffnesses per unit area (Pa/m). We follow Potyondy
//! & Cundall (2004): twisting is resisted by the *shear* stiffness (kₛJ) and bending by
//! the *normal* stiffness (kₙI), as for an elastic beam (G·J, E·I). The seed's Eq. 7
//! prints the two the other way round; its values are not used anywhere else.
//!
//! **Rotation with the bond.** Before the increments are added, `F`, `M` (and, for the
//! matrix law, the bond frame) are rotated with the bond by its incremental rotation
//! over the step: the turn of the branch vector `d = xⱼ − xᵢ`,
//! `(d_prev × d)/|d|² = Δt·(d × Δv)/|d|²`, plus the mean spin `½(ωᵢ + ωⱼ)·m·Δt` about
//! the mid-step axis `m = (d − Δv·Δt/2)/|d|` (the relative velocity of the contact
//! point uses the same mid-step arms, so a rigid rotation produces no increment up to
//! O(ω³Δt³)). It is applied in Cayley form, `x ← x + 2/(1+|t|²)·(t × x + t × (t × x))` with
//! `t = θ/2`, which is exactly orthogonal (no trigonometry, no square root): a
//! rigid-body rotation of any size leaves |F| and |M| unchanged, and as the normal
//! force is recomputed from the length and the shear part is projected on the current
//! tangent plane every step, the components in the bond frame do not drift.
//!
//! **Bond laws.** [`BondLaw::Scalar`] uses kₙ, kₛ per bond (the plain case: no extra
//! storage, no extra work). [`BondLaw::Matrix`] gives a bond a full 3×3 translational
//! stiffness `K` per unit area in a frame `(n, t₁, t₂)` that rotates with the bond:
//! `F_local = −A·K·u_local`, `u_local = (ℓ − ℓ₀, u₁, u₂)` with the shear displacement
//! `(u₁, u₂)` accumulated in the rotating frame; kₙ, kₛ then still set the twisting and
//! bending stiffnesses. The matrix data is a separate, optional array, so the scalar law pays
//! nothing for it.
//!
//! **Bond stresses** (Eq. 56–57): `σ̄ = |Fₙ|/A + |M_b|·R̄/I`, `τ̄ = |Fₛ|/A + |Mₜ|·R̄/J`.
//!
//! **Breakage and re-formation** (later issues) remove bonds with
//! [`Bonds::retain`] and add them with [`Bonds::push`]; the step loop never tests an
//! "is broken" flag.

use nalgebra::{Matrix3, Vector3};

use super::bond_state::{self, BondStates};
#[cfg(target_arch = "x86_64")]
use super::bonds_avx2;
#[cfg(target_arch = "x86_64")]
use super::bonds_avx512;
use super::elements::Elements;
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
    /// Normal stiffness per unit area kₙ, Pa/m.
    pub kn: Vec<f64>,
    /// Shear stiffness per unit area kₛ, Pa/m.
    pub ks: Vec<f64>,
    /// Force and moment of each bond ([`BondStates`]: stored by component).
    pub state: BondStates,
    /// Optional 3×3 law (present ⇔ [`Bonds::law`] is [`BondLaw::Matrix`]).
    pub matrices: Option<BondMatrices>,
    /// What each bond does to its ends, written by the force kernel (scratch):
    /// `[force, torque]`, per chunk of [`par::CHUNK`] bonds first on `i` for each of its
    /// bonds, then on `j`, so bond `b`'s end `e` is record `(b / C)·2C + e·C + b mod C`
    /// — the code the element → bond incidence stores ([`Bonds::end_code`]) — and the
    /// element pass reads one contiguous 24-byte record per incidence. A chunk's
    /// records are one piece, handed to its kernel task with the chunk's state block
    /// (no per-step list of slices). Two stride-6 streams rather than one
    /// stride-12 record per bond: the vectorised kernel stores stride 6 with contiguous
    /// vector stores after in-register shuffles, where stride 12 fell back to scatters.
    pub(crate) ends: Vec<EndLoad>,
}

/// Force and torque a bond applies to one of its ends (N, N·m), each component
/// rounded once to single precision (a relative error of at most 2⁻²⁴ on this
/// bond's load; the element pass sums an element's loads in double precision).
///
/// The load is a step's transient, not state: the bonds' forces and moments, the
/// positions, velocities and every sum stay in double precision, the rounding is the
/// same IEEE conversion in every kernel variant (so every variant and thread count
/// still gives the same bits), and the two ends' forces are exact negatives of each
/// other (Newton's third law holds to the bit). Half the bytes of double-precision
/// records, which the kernel writes and the element pass waits on: bench30k at one
/// thread 16 % faster (best of 9), at two the same at best and 12 % faster in the
/// median (AMD EPYC, Zen 3, a slow spell); the step's results moved by about 10⁻⁷
/// relative (ARCHITECTURE.md, item (ee)).
pub(crate) type EndLoad = [[f32; 3]; 2];

/// An end load from its force and torque in double precision (rounded to nearest).
#[inline(always)]
pub(crate) fn end_load(force: &Vector3<f64>, torque: &Vector3<f64>) -> EndLoad {
    [force.map(|a| a as f32).into(), torque.map(|a| a as f32).into()]
}

/// Geometry of a bond disc of radius `r`: (A, I, J).
#[inline(always)]
pub fn disc(r: f64) -> (f64, f64, f64) {
    let a = std::f64::consts::PI * r * r;
    let i = 0.25 * a * r * r;
    (a, i, 2.0 * i)
}

/// A unit vector perpendicular to `n` (deterministic).
pub fn perpendicular(n: &Vector3<f64>) -> Vector3<f64> {
    let a = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let t = a - n * n.dot(&a);
    t / t.norm()
}

impl Bonds {
    /// Number of bonds.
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

    /// Bonds between the given pairs of `elements`, stress-free, radius multiplier `lambda`,
    /// stiffness per unit area `kn`, `ks` (Pa/m). Pairs are stored with `i < j`, sorted.
    pub fn from_pairs(elements: &Elements, pairs: &[(u32, u32)], lambda: f64, kn: f64, ks: f64) -> Result<Self> {
        let mut p: Vec<(u32, u32)> = pairs.iter().map(|&(a, b)| if a < b { (a, b) } else { (b, a) }).collect();
        p.sort_unstable();
        p.dedup();
        let mut b = Bonds::default();
        for &(i, j) in &p {
            if i == j || j as usize >= elements.len() {
                return Err(Error::invalid("bond", format!("bond ({i}, {j}) does not join two elements of {}", elements.len())));
            }
            b.push(elements, i, j, lambda, kn, ks)?;
        }
        Ok(b)
    }

    /// Add a stress-free bond between `i` and `j`.
    pub fn push(&mut self, elements: &Elements, i: u32, j: u32, lambda: f64, kn: f64, ks: f64) -> Result<()> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        let d = elements.x[j as usize] - elements.x[i as usize];
        let len = d.norm();
        if !(len > 0.0) {
            return Err(Error::invalid("bond", format!("elements {i} and {j} are at the same place")));
        }
        let n0 = d / len;
        self.i.push(i);
        self.j.push(j);
        self.n0.push(n0);
        self.radius.push(lambda * elements.radius[i as usize].min(elements.radius[j as usize]));
        self.len0.push(len);
        self.kn.push(kn);
        self.ks.push(ks);
        self.state.push(BondState::default());
        if let Some(m) = &mut self.matrices {
            let k = Matrix3::from_diagonal(&Vector3::new(kn, ks, ks));
            m.k.push(k);
            m.frame.push(BondFrame { t1: perpendicular(&n0), us: [0.0; 2] });
        }
        Ok(())
    }

    /// Keep only the bonds for which `keep(b)` is true (bond breakage).
    pub fn retain(&mut self, keep: impl Fn(usize) -> bool) {
        let idx: Vec<usize> = (0..self.len()).filter(|&b| keep(b)).collect();
        self.retain_order(&idx);
    }

    /// Set every bond's kₙ, kₛ (Pa/m) from its initial direction: `f(n0) = (kn, ks)`.
    pub fn set_stiffness_with(&mut self, f: impl Fn(&Vector3<f64>) -> (f64, f64)) -> Result<()> {
        for b in 0..self.len() {
            let (kn, ks) = f(&self.n0[b]);
            if !(kn.is_finite() && ks.is_finite() && kn >= 0.0 && ks >= 0.0) {
                return Err(Error::invalid("bond stiffness", format!("bond {b}: kn = {kn}, ks = {ks} (need finite, ≥ 0)")));
            }
            self.kn[b] = kn;
            self.ks[b] = ks;
        }
        Ok(())
    }

    /// Switch to the 3×3 law and set each bond's stiffness matrix from its initial
    /// direction: `f(n0) = (K_global, twist_bend)` where `K_global` (Pa/m, symmetric
    /// positive semi-definite) is the translational stiffness per unit area in the
    /// global frame at the bond's initial orientation; it is stored in the bond frame
    /// `(n0, t₁, t₂)` and rotates with the bond from then on. `twist_bend = (kn, ks)`
    /// sets the moment stiffnesses (bending kₙI, twisting kₛJ).
    pub fn set_matrix_with(
        &mut self,
        f: impl Fn(&Vector3<f64>) -> (Matrix3<f64>, (f64, f64)),
    ) -> Result<()> {
        let mut m = BondMatrices { k: Vec::with_capacity(self.len()), frame: Vec::with_capacity(self.len()) };
        for b in 0..self.len() {
            let n = self.n0[b];
            let (kg, (kn, ks)) = f(&n);
            let sym = (kg - kg.transpose()).norm() <= 1e-9 * kg.norm();
            if !sym || !kg.iter().all(|v| v.is_finite()) {
                return Err(Error::invalid("bond stiffness matrix", format!("bond {b}: K must be finite and symmetric")));
            }
            let ev = kg.symmetric_eigenvalues();
            if ev.min() < -1e-12 * ev.max().abs() {
                return Err(Error::numerical(
                    "bond stiffness matrix",
                    format!("bond {b}: K is not positive semi-definite (eigenvalues {:?})", ev.as_slice()),
                ));
            }
            if !(kn.is_finite() && ks.is_finite() && kn >= 0.0 && ks >= 0.0) {
                return Err(Error::invalid("bond stiffness", format!("bond {b}: kn = {kn}, ks = {ks}")));
            }
            let t1 = perpendicular(&n);
            let t2 = n.cross(&t1);
            let q = Matrix3::from_columns(&[n, t1, t2]);
            m.k.push(q.transpose() * kg * q);
            // Carry the current shear state over into the frame (stress-free bonds: zero).
            let n_now = n;
            let f = self.state.get(b).force;
            let fs = f - n_now * n_now.dot(&f);
            let (a, _, _) = disc(self.radius[b]);
            let kl = m.k[b];
            let u = if fs.norm() > 0.0 && kl[(1, 1)] > 0.0 && kl[(2, 2)] > 0.0 {
                [-fs.dot(&t1) / (a * kl[(1, 1)]), -fs.dot(&t2) / (a * kl[(2, 2)])]
            } else {
                [0.0; 2]
            };
            m.frame.push(BondFrame { t1, us: u });
            self.kn[b] = kn;
            self.ks[b] = ks;
        }
        self.matrices = Some(m);
        Ok(())
    }

    /// Drop the 3×3 law (back to kₙ, kₛ).
    pub fn clear_matrices(&mut self) {
        self.matrices = None;
    }

    /// Coordination number 2·bonds/elements.
    pub fn coordination(&self, n_elements: usize) -> f64 {
        if n_elements == 0 {
            0.0
        } else {
            2.0 * self.len() as f64 / n_elements as f64
        }
    }

    /// Current unit normal of bond `b`, from `i` to `j`.
    pub fn normal(&self, e: &Elements, b: usize) -> Vector3<f64> {
        let d = e.x[self.j[b] as usize] - e.x[self.i[b] as usize];
        d / d.norm()
    }

    /// Normal force (signed, positive in tension), shear force vector, twisting moment
    /// (signed) and bending moment vector of bond `b`.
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

    /// Bond stresses (σ̄, τ̄) of bond `b`, Pa (Eq. 56–57).
    pub fn stresses(&self, e: &Elements, b: usize) -> (f64, f64) {
        let (fnn, fs, mt, mb) = self.components(e, b);
        let r = self.radius[b];
        let (a, i, j) = disc(r);
        (fnn.abs() / a + mb.norm() * r / i, fs.norm() / a + mt.abs() * r / j)
    }

    /// Elastic energy stored in bond `b`, J:
    /// `½kₙA(ℓ − ℓ₀)² + |Fₛ|²/(2kₛA) + Mₜ²/(2kₛJ) + |M_b|²/(2kₙI)` (scalar law) or
    /// `½A·u_localᵀK·u_local + …` (matrix law).
    pub fn energy(&self, e: &Elements, b: usize) -> f64 {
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
                // Swap ends: force and moment act on the other element now.
                self.i[b] = c;
                self.j[b] = a;
                self.n0[b] = -self.n0[b];
                let s = self.state.get(b);
                self.state.set(b, BondState { force: -s.force, moment: -s.moment });
                if let Some(m) = &mut self.matrices {
                    // Frame (n, t₁, t₂) → (−n, t₁, −t₂): coordinates change by
                    // S = diag(−1, 1, −1), K → S·K·S; u = x_j − x_i flips, so the shear
                    // displacement becomes (−u₁, u₂).
                    let s = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0));
                    m.k[b] = s * m.k[b] * s;
                    m.frame[b].us[0] = -m.frame[b].us[0];
                }
            } else {
                self.i[b] = a;
                self.j[b] = c;
            }
        }
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_by_key(|&b| (self.i[b], self.j[b]));
        self.retain_order(&order);
    }

    fn retain_order(&mut self, order: &[usize]) {
        fn pick<T: Clone>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().map(|&k| v[k].clone()).collect()
        }
        self.i = pick(&self.i, order);
        self.j = pick(&self.j, order);
        self.n0 = pick(&self.n0, order);
        self.radius = pick(&self.radius, order);
        self.len0 = pick(&self.len0, order);
        self.kn = pick(&self.kn, order);
        self.ks = pick(&self.ks, order);
        self.state = self.state.pick(order);
        if let Some(m) = &mut self.matrices {
            m.k = pick(&m.k, order);
            m.frame = pick(&m.frame, order);
        }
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
                    for k in 0..fr.len() {
                        let b = off + k;
                        let ctx = Pair { i: ii[b] as usize, j: jj[b] as usize };
                        let mut s = bond_state::block_get(st, k);
                        let [ti, tj] = kernel::<true>(e, ctx, rad[b], l0[b], kn[b], ks[b], dt, &mut s, Some((&mut fr[k], &kk[b])));
                        bond_state::block_set(st, k, &s);
                        oi[k] = end_load(&-s.force, &ti);
                        oj[k] = end_load(&s.force, &tj);
                    }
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

/// What a vector kernel reads for one chunk: the element arrays (flat: three values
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

/// Scalar-law kernel over one chunk, at the instruction-set level of [`simd::level`]:
/// the portable code (below), the same compiled for AVX2 + FMA, or the hand-written
/// AVX-512 kernel (`bonds_avx512`: window loads for the `i` ends, all in registers)
/// for the chunk's whole groups of eight bonds and the portable code for the rest.
/// Vector lanes do exactly the IEEE operations of the scalar code (fused multiply-adds
/// included, [`fma`]), so every variant gives bitwise the same result.
fn scalar_chunk(e: &Elements, c: &Cols<'_>, dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    match simd::level() {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the level is never above what the CPU supports (`simd::level`).
        Level::Avx512 => unsafe { scalar_chunk_avx512(e, c, dt, st, oi, oj) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above (AVX2 and FMA).
        Level::Avx2 => unsafe { scalar_chunk_avx2(e, c, dt, st, oi, oj) },
        _ => scalar_chunk_generic(e, c, dt, st, oi, oj),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn scalar_chunk_avx512(e: &Elements, c: &Cols<'_>, dt: f64, st: &mut [f64], oi: &mut [EndLoad], oj: &mut [EndLoad]) {
    // SAFETY: the CPU supports AVX-512F (this function's contract); the body has checked
    // the indices and the lengths `bonds_avx512::groups` needs.
    scalar_chunk_body(e, c, dt, st, oi, oj, |p, sf, ti, tj, h, dt| unsafe {
        bonds_avx512::groups(p, sf, ti, tj, h, dt)
    })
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
/// ([`geo_scalar`]) gathering the elements' data into a [`Geo`] and phase 2 updating
/// the bonds from it.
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
    assert!(
        oj.len() == n && n <= par::CHUNK && st.len() >= bond_state::BLOCK,
        "one state block and load record per bond end"
    );
    let (ci, cj) = (&c.i[..n], &c.j[..n]);
    // One vectorised pass over the indices (a `chain().all()` runs element by element).
    let top = ci.iter().zip(cj).fold(0u32, |m, (&a, &b)| m.max(a).max(b));
    assert!(
        n == 0 || (top as usize) < ne,
        "bond joins an element that does not exist"
    );
    let (x, v, w, r) = (flat(&e.x), flat(&e.v), flat(&e.w), &e.radius[..ne]);
    let (crb, cl0, ckn, cks) = (&c.rad[..n], &c.l0[..n], &c.kn[..n], &c.ks[..n]);
    let sf = &mut st[..bond_state::BLOCK];
    let (ti, tj) = (flat_ends(oi), flat_ends(oj));
    let h = 0.5 * dt;
    let inputs = KernelInputs {
        x,
        v,
        w,
        r,
        ci,
        cj,
        rad: crb,
        l0: cl0,
        kn: ckn,
        ks: cks,
    };
    let mut lo = fast(&inputs, sf, ti, tj, h, dt);
    assert!(lo <= n);
    let mut gb = Geo::new();
    while lo < n {
        let hi = (lo + KB).min(n);
        // SAFETY: every index is below the element count (checked above).
        unsafe { geo_scalar(x, v, w, r, &ci[lo..hi], &cj[lo..hi], 0, &mut gb) };
        phase2(&gb, lo, hi, crb, cl0, ckn, cks, sf, ti, tj, h, dt);
        lo = hi;
    }
}

/// Phase 2 of the kernel: bonds `lo..hi` of the chunk from their [`Geo`].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn phase2(
    gb: &Geo,
    lo: usize,
    hi: usize,
    crb: &[f64],
    cl0: &[f64],
    ckn: &[f64],
    cks: &[f64],
    sf: &mut [f64],
    ti: &mut [f32],
    tj: &mut [f32],
    h: f64,
    dt: f64,
) {
    const C: usize = par::CHUNK;
    assert!(
        hi - lo <= KB && hi <= crb.len() && hi <= cl0.len() && hi <= ckn.len() && hi <= cks.len()
    );
    assert!(sf.len() >= bond_state::BLOCK && ti.len() >= 6 * hi && tj.len() >= 6 * hi);
    for k in lo..hi {
        let q = k - lo;
        // SAFETY: q < KB; k < hi (checked above against every column); the state
        // block holds 6·CHUNK values and k < CHUNK.
        unsafe {
            let gq = |a: &[f64; KB]| *a.get_unchecked(q);
            let (dx, dy, dz) = (gq(&gb.d[0]), gq(&gb.d[1]), gq(&gb.d[2]));
            let (ux, uy, uz) = (gq(&gb.u[0]), gq(&gb.u[1]), gq(&gb.u[2]));
            let (pix, piy, piz) = (gq(&gb.wi[0]), gq(&gb.wi[1]), gq(&gb.wi[2]));
            let (pjx, pjy, pjz) = (gq(&gb.wj[0]), gq(&gb.wj[1]), gq(&gb.wj[2]));
            let (ri, rj) = (gq(&gb.ri), gq(&gb.rj));
            let s6 = 6 * k;
            // Component c of bond k at c·CHUNK + k (`bond_state`).
            let sv = |c: usize| *sf.get_unchecked(c * C + k);
            let (f0, m0) = ((sv(0), sv(1), sv(2)), (sv(3), sv(4), sv(5)));
            // The bond's rotation over the step, t = (h/ℓ²)·T with the mid-step branch
            // vector r = d − Δv·h: T = d × Δv + r·½(ω̄·r), and the Cayley factor
            // 2/(1 + |t|²) = 2ℓ⁴/P with P = ℓ⁴ + h²|T|². One division gives both 1/ℓ and
            // 1/P: q = 1/(ℓP), 1/ℓ = qP, 2/(1 + |t|²) = 2ℓ⁴·ℓq.
            let len2 = dot3((dx, dy, dz), (dx, dy, dz));
            let len = len2.sqrt();
            let (rx, ry, rz) = (fma(-ux, h, dx), fma(-uy, h, dy), fma(-uz, h, dz));
            let spin = 0.5 * dot3((pix + pjx, piy + pjy, piz + pjz), (rx, ry, rz));
            let (ex, ey, ez) = cross3((dx, dy, dz), (ux, uy, uz));
            let (tx, ty, tz) = (fma(rx, spin, ex), fma(ry, spin, ey), fma(rz, spin, ez));
            let l4 = len2 * len2;
            let p = fma(h * h, dot3((tx, ty, tz), (tx, ty, tz)), l4);
            let q = 1.0 / (len * p);
            let inv = q * p;
            let ht = h * (inv * inv);
            let (tx, ty, tz) = (tx * ht, ty * ht, tz * ht);
            let sc = (2.0 * l4) * (len * q);
            let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv);
            let (mx, my, mz) = (rx * inv, ry * inv, rz * inv);
            let (fx, fy, fz) = cayley3(f0, (tx, ty, tz), sc);
            let (qx, qy, qz) = cayley3(m0, (tx, ty, tz), sc);
            let gap = len - ri - rj;
            let ai = fma(0.5, gap, ri);
            let aj = fma(0.5, gap, rj);
            let (ax, ay, az) = (mx * ai, my * ai, mz * ai);
            let (bx, by, bz) = (mx * aj, my * aj, mz * aj);
            let (wbx, wby, wbz) = cross3((pjx, pjy, pjz), (bx, by, bz));
            let (wax, way, waz) = cross3((pix, piy, piz), (ax, ay, az));
            let dux = (ux - wbx - wax) * dt;
            let duy = (uy - wby - way) * dt;
            let duz = (uz - wbz - waz) * dt;
            let rb = *crb.get_unchecked(k);
            let area = std::f64::consts::PI * rb * rb;
            let ib = 0.25 * area * rb * rb;
            let jb = 2.0 * ib;
            let (kn, ks) = (*ckn.get_unchecked(k), *cks.get_unchecked(k));
            let dl = len - *cl0.get_unchecked(k);
            let dun = dot3((dux, duy, duz), (nx, ny, nz));
            let fnn = dot3((nx, ny, nz), (fx, fy, fz));
            let ksa = ks * area;
            let kna = kn * area * dl;
            // F − n(n·F) − (Δu − n(n·Δu))·kₛA − n·kₙA·Δℓ
            let fx = fma(-nx, kna, fma(-fma(-nx, dun, dux), ksa, fma(-nx, fnn, fx)));
            let fy = fma(-ny, kna, fma(-fma(-ny, dun, duy), ksa, fma(-ny, fnn, fy)));
            let fz = fma(-nz, kna, fma(-fma(-nz, dun, duz), ksa, fma(-nz, fnn, fz)));
            let (hx, hy, hz) = ((pjx - pix) * dt, (pjy - piy) * dt, (pjz - piz) * dt);
            let htn = dot3((hx, hy, hz), (nx, ny, nz));
            let ksj = ks * jb * htn;
            let kni = kn * ib;
            // M − n·kₛJ(n·Δθ) − (Δθ − n(n·Δθ))·kₙI
            let qx = qx - fma(nx, ksj, fma(-nx, htn, hx) * kni);
            let qy = qy - fma(ny, ksj, fma(-ny, htn, hy) * kni);
            let qz = qz - fma(nz, ksj, fma(-nz, htn, hz) * kni);
            *sf.get_unchecked_mut(k) = fx;
            *sf.get_unchecked_mut(C + k) = fy;
            *sf.get_unchecked_mut(2 * C + k) = fz;
            *sf.get_unchecked_mut(3 * C + k) = qx;
            *sf.get_unchecked_mut(4 * C + k) = qy;
            *sf.get_unchecked_mut(5 * C + k) = qz;
            let (cx, cy, cz) = cross3((nx, ny, nz), (fx, fy, fz));
            let li = [
                -fx,
                -fy,
                -fz,
                -fma(cx, ai, qx),
                -fma(cy, ai, qy),
                -fma(cz, ai, qz),
            ];
            let lj = [
                fx,
                fy,
                fz,
                fma(-cx, aj, qx),
                fma(-cy, aj, qy),
                fma(-cz, aj, qz),
            ];
            // The loads rounded to single precision (`EndLoad`).
            for o in 0..6 {
                *ti.get_unchecked_mut(s6 + o) = li[o] as f32;
                *tj.get_unchecked_mut(s6 + o) = lj[o] as f32;
            }
        }
    }
}

/// `a·b + c` with one rounding (IEEE fused multiply-add: the same bits in every
/// variant, in hardware where the CPU has it).
#[inline(always)]
fn fma(a: f64, b: f64, c: f64) -> f64 {
    a.mul_add(b, c)
}

/// `a·b` of component triples.
#[inline(always)]
fn dot3(a: (f64, f64, f64), b: (f64, f64, f64)) -> f64 {
    fma(a.0, b.0, fma(a.1, b.1, a.2 * b.2))
}

/// `a × b` of component triples.
#[inline(always)]
fn cross3(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    (fma(a.1, b.2, -(a.2 * b.1)), fma(a.2, b.0, -(a.0 * b.2)), fma(a.0, b.1, -(a.1 * b.0)))
}

/// [`cayley`] on component triples.
#[inline(always)]
fn cayley3(x: (f64, f64, f64), t: (f64, f64, f64), sc: f64) -> (f64, f64, f64) {
    let a = cross3(t, x);
    let b = cross3(t, a);
    (fma(a.0 + b.0, sc, x.0), fma(a.1 + b.1, sc, x.1), fma(a.2 + b.2, sc, x.2))
}

#[derive(Clone, Copy)]
struct Pair {
    i: usize,
    j: usize,
}

/// Rotate `x` by the Cayley rotation of vector `t` (`t = tan(θ/2)·axis`, `sc = 2/(1 + |t|²)`):
/// `x + sc·(t × x + t × (t × x))`, exactly orthogonal.
#[inline(always)]
pub(crate) fn cayley(x: Vector3<f64>, t: &Vector3<f64>, sc: f64) -> Vector3<f64> {
    let a = t.cross(&x);
    let b = t.cross(&a);
    x + (a + b) * sc
}

/// One bond: rotate the state with the bond, add the increments of Eq. 7, return the
/// torques on `i` and `j`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn kernel<const MAT: bool>(
    e: &Elements,
    p: Pair,
    rb: f64,
    len0: f64,
    kn: f64,
    ks: f64,
    dt: f64,
    s: &mut BondState,
    mat: Option<(&mut BondFrame, &Matrix3<f64>)>,
) -> [Vector3<f64>; 2] {
    let (xi, xj) = (e.x[p.i], e.x[p.j]);
    let (vi, vj) = (e.v[p.i], e.v[p.j]);
    let (wi, wj) = (e.w[p.i], e.w[p.j]);
    let (ri, rj) = (e.radius[p.i], e.radius[p.j]);
    let d = xj - xi;
    let len2 = d.norm_squared();
    let len = len2.sqrt();
    let inv = 1.0 / len;
    let n = d * inv;
    // Incremental rotation of the bond over the step, as a Cayley vector t ≈ θ/2:
    // the turn of the branch vector, x(t − Δt) = x(t) − v(t − Δt/2)·Δt so that
    // (d − Δv·Δt) × d = Δt·(d × Δv), plus the mean spin about the bond axis.
    // Both parts refer to the mid-step direction dm, so that their sum is the bond's
    // rotation vector to second order (ω·Δt exactly for a rigid rotation).
    let dv = vj - vi;
    let dm = (d - dv * (0.5 * dt)) * inv;
    let tv = (d.cross(&dv) * (inv * inv) + dm * (0.5 * (wi + wj).dot(&dm))) * (0.5 * dt);
    let t2 = tv.norm_squared();
    // 2/(1 + t²) = 2·(1 − t²) + O(t⁴): below rounding for the angles of a stable step.
    let sc = if t2 < 1e-8 { 2.0 - 2.0 * t2 } else { 2.0 / (1.0 + t2) };
    let mut f = cayley(s.force, &tv, sc);
    let mut m = cayley(s.moment, &tv, sc);
    let gap = len - ri - rj;
    let ai = ri + 0.5 * gap;
    let aj = rj + 0.5 * gap;
    // Contact-point velocities with the arms along the mid-step branch vector
    // d − Δv·Δt/2 (second-order accurate: a rigid rotation gives no shear increment
    // up to O(ω³Δt³)).
    let vci = vi + wi.cross(&(dm * ai));
    let vcj = vj - wj.cross(&(dm * aj));
    let du = (vcj - vci) * dt;
    let (a, ib, jb) = disc(rb);
    let dl = len - len0;
    if MAT {
        let (fr, k) = mat.expect("matrix law needs its data");
        let t = cayley(fr.t1, &tv, sc);
        // Re-orthonormalise against rounding.
        let t = t - n * n.dot(&t);
        let t = t / t.norm();
        let t2 = n.cross(&t);
        fr.t1 = t;
        fr.us[0] += du.dot(&t);
        fr.us[1] += du.dot(&t2);
        let fl = k * Vector3::new(dl, fr.us[0], fr.us[1]) * (-a);
        f = n * fl.x + t * fl.y + t2 * fl.z;
    } else {
        let dus = du - n * du.dot(&n);
        let fs = f - n * n.dot(&f) - dus * (ks * a);
        f = fs - n * (kn * a * dl);
    }
    let dth = (wj - wi) * dt;
    let dtn = dth.dot(&n);
    let dtb = dth - n * dtn;
    m -= n * (ks * jb * dtn) + dtb * (kn * ib);
    s.force = f;
    s.moment = m;
    let nf = n.cross(&f);
    [-m - nf * ai, m - nf * aj]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An end load's force and torque, widened to double precision (exactly).
    fn widen(r: &EndLoad) -> [Vector3<f64>; 2] {
        r.map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
    }

    #[test]
    fn cayley_rotation_keeps_length_and_turns_by_twice_atan() {
        let axis = Vector3::new(1.0, 0.2, -0.3).normalize();
        let x = Vector3::new(0.3, -2.0, 1.0);
        let t = axis * 0.2;
        let y = cayley(x, &t, 2.0 / (1.0 + t.norm_squared()));
        assert!((y.norm() - x.norm()).abs() < 1e-14);
        assert!((y.dot(&axis) - x.dot(&axis)).abs() < 1e-14);
        let (xp, yp) = (x - axis * x.dot(&axis), y - axis * y.dot(&axis));
        let ang = (xp.dot(&yp) / (xp.norm() * yp.norm())).acos();
        assert!((ang - 2.0 * 0.2f64.atan()).abs() < 1e-12);
    }

    /// The vectorised scalar-law kernel does the arithmetic of the reference kernel.
    #[test]
    fn vector_kernel_matches_the_reference_kernel() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 150;
        let x: Vec<Vector3<f64>> = (0..n).map(|k| Vector3::new(k as f64 * 1.9, rng.gen::<f64>() * 0.1, rng.gen::<f64>() * 0.1)).collect();
        let mut e = Elements::new(x, vec![1.0; n], 1.0, 1.0);
        for k in 0..n {
            e.v[k] = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            e.w[k] = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
        }
        let pairs: Vec<(u32, u32)> = (0..n as u32 - 1).map(|k| (k, k + 1)).collect();
        let mut b = Bonds::from_pairs(&e, &pairs, 1.0, 2.0, 0.7).unwrap();
        for k in 0..b.len() {
            let force = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            let moment = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            b.state.set(k, BondState { force, moment });
            b.len0[k] *= 1.0 + 0.01 * (rng.gen::<f64>() - 0.5);
        }
        for k in 0..n {
            e.x[k] += Vector3::from_fn(|_, _| 0.05 * (rng.gen::<f64>() - 0.5));
        }
        let dt = 0.01;
        let mut reference: Vec<BondState> = b.state.iter().collect();
        let mut torques = vec![];
        for k in 0..b.len() {
            let p = Pair { i: b.i[k] as usize, j: b.j[k] as usize };
            torques.push(kernel::<false>(&e, p, b.radius[k], b.len0[k], b.kn[k], b.ks[k], dt, &mut reference[k], None));
        }
        b.compute(&e, dt);
        let close = |a: &Vector3<f64>, c: &Vector3<f64>| (a - c).norm() <= 1e-12 * (1.0 + c.norm());
        for k in 0..b.len() {
            let s = b.state.get(k);
            assert!(close(&s.force, &reference[k].force), "force of bond {k}");
            assert!(close(&s.moment, &reference[k].moment), "moment of bond {k}");
            let l = b.end_loads();
            let (li, lj) = (&l[Bonds::end_code(k, 0) as usize], &l[Bonds::end_code(k, 1) as usize]);
            // The end loads are the double-precision loads rounded once to single
            // precision: each component within 2⁻²⁴ of its value (and exactly the
            // rounded force, with the two ends' forces exact negatives).
            let (wi, wj) = (widen(li), widen(lj));
            let rounded = |a: &Vector3<f64>, c: &Vector3<f64>| {
                (0..3).all(|m| (a[m] - c[m]).abs() <= 2f64.powi(-24) * c[m].abs() + 1e-12 * (1.0 + c.norm()))
            };
            assert!(rounded(&wi[1], &torques[k][0]) && rounded(&wj[1], &torques[k][1]), "torques of bond {k}");
            assert!(*li == end_load(&-s.force, &wi[1]) && *lj == end_load(&s.force, &wj[1]), "forces of bond {k}");
            assert!(wi[0] == -wj[0] && wj[0] != Vector3::zeros(), "Newton's third law for bond {k}");
        }
    }

    /// Every SIMD variant gives the bits of the portable code: for bonds sorted by `i`
    /// (the AVX-512 window loads), in random order (its gathers), for a chunk that
    /// ends inside a group of eight and for the last bonds of the element array
    /// (the window's masked loads at the end).
    #[test]
    fn simd_and_portable_kernels_agree_bitwise() {
        use rand::seq::SliceRandom;
        use rand::{Rng, SeedableRng};
        let (sim, _) = crate::dem::bench::lattice(3000, 5).unwrap();
        let mut e = sim.elements.clone();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for k in 0..e.len() {
            e.v[k] = Vector3::from_fn(|_, _| rng.gen::<f64>() - 0.5);
            e.w[k] = Vector3::from_fn(|_, _| 100.0 * (rng.gen::<f64>() - 0.5));
            e.x[k] += Vector3::from_fn(|_, _| 1e-5 * (rng.gen::<f64>() - 0.5));
        }
        let b = &sim.bonds;
        assert!(b.len() > 2 * par::CHUNK);
        let mut shuffled: Vec<usize> = (0..b.len()).collect();
        shuffled.shuffle(&mut rng);
        let cases: [(&str, Vec<usize>); 4] = [
            ("sorted", (0..par::CHUNK).collect()),
            ("random order", shuffled[..par::CHUNK].to_vec()),
            ("partial group", (0..1021).collect()),
            (
                "end of the element array",
                (b.len() - 1021..b.len()).collect(),
            ),
        ];
        let mut variants: Vec<(&str, Level)> = vec![("portable", Level::Portable)];
        if Level::detected() >= Level::Avx2 {
            variants.push(("AVX2", Level::Avx2));
        }
        if Level::detected() >= Level::Avx512 {
            variants.push(("AVX-512", Level::Avx512));
        }
        for (name, idx) in &cases {
            let col = |v: &[f64]| idx.iter().map(|&k| v[k]).collect::<Vec<f64>>();
            let (ci, cj): (Vec<u32>, Vec<u32>) = idx.iter().map(|&k| (b.i[k], b.j[k])).unzip();
            let (rad, l0, kn, ks) = (col(&b.radius), col(&b.len0), col(&b.kn), col(&b.ks));
            let cols = Cols {
                i: &ci,
                j: &cj,
                rad: &rad,
                l0: &l0,
                kn: &kn,
                ks: &ks,
            };
            let n = idx.len();
            let run = |level: Level| {
                let mut st = vec![0.0; bond_state::BLOCK];
                let mut oi = vec![[[0.0f32; 3]; 2]; n];
                let mut oj = oi.clone();
                for _ in 0..3 {
                    match level {
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: only levels the CPU has are listed (checked above).
                        Level::Avx512 => unsafe {
                            scalar_chunk_avx512(&e, &cols, 1e-6, &mut st, &mut oi, &mut oj)
                        },
                        #[cfg(target_arch = "x86_64")]
                        // SAFETY: as above.
                        Level::Avx2 => unsafe {
                            scalar_chunk_avx2(&e, &cols, 1e-6, &mut st, &mut oi, &mut oj)
                        },
                        _ => scalar_chunk_generic(&e, &cols, 1e-6, &mut st, &mut oi, &mut oj),
                    }
                }
                (st, (oi, oj))
            };
            let reference = run(Level::Portable);
            assert!(
                reference.0.iter().any(|&v| v != 0.0),
                "{name}: the case loads the bonds"
            );
            for &(vname, level) in &variants[1..] {
                assert!(
                    run(level) == reference,
                    "{name}: {vname} and portable kernels differ"
                );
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
}
