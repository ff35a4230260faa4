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
//! `(d_prev × d)/|d|² = Δt·(d × Δv)/|d|²`, plus the mean spin `½(ωᵢ + ωⱼ)·n·Δt` about
//! `n`. It is applied in Cayley form, `x ← x + 2/(1+|t|²)·(t × x + t × (t × x))` with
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

use super::elements::Elements;
use super::par;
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
    /// Force and moment of each bond.
    pub state: Vec<BondState>,
    /// Optional 3×3 law (present ⇔ [`Bonds::law`] is [`BondLaw::Matrix`]).
    pub matrices: Option<BondMatrices>,
    /// Torques on `i` and on `j` from each bond, written by the force kernel (scratch).
    pub(crate) torque: Vec<[Vector3<f64>; 2]>,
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
        self.torque.push([Vector3::zeros(); 2]);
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
        fn pick<T: Clone>(v: &[T], idx: &[usize]) -> Vec<T> {
            idx.iter().map(|&k| v[k].clone()).collect()
        }
        self.i = pick(&self.i, &idx);
        self.j = pick(&self.j, &idx);
        self.n0 = pick(&self.n0, &idx);
        self.radius = pick(&self.radius, &idx);
        self.len0 = pick(&self.len0, &idx);
        self.kn = pick(&self.kn, &idx);
        self.ks = pick(&self.ks, &idx);
        self.state = pick(&self.state, &idx);
        self.torque = pick(&self.torque, &idx);
        if let Some(m) = &mut self.matrices {
            m.k = pick(&m.k, &idx);
            m.frame = pick(&m.frame, &idx);
        }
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
            let fs = self.state[b].force - n_now * n_now.dot(&self.state[b].force);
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
        let s = &self.state[b];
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
                self.state[b].force = -self.state[b].force;
                self.state[b].moment = -self.state[b].moment;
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
        self.state = pick(&self.state, order);
        self.torque = pick(&self.torque, order);
        if let Some(m) = &mut self.matrices {
            m.k = pick(&m.k, order);
            m.frame = pick(&m.frame, order);
        }
    }

    /// Update every bond's force and moment for the motion of the last step and write
    /// the torques on its two elements (the force kernel of a step; parallel, deterministic).
    pub fn compute(&mut self, e: &Elements, dt: f64) {
        let (ii, jj, rad, kn, ks, l0) = (&self.i, &self.j, &self.radius, &self.kn, &self.ks, &self.len0);
        match &mut self.matrices {
            None => par::for_chunks2(&mut self.state, &mut self.torque, |c, st, tq| {
                let off = c * par::CHUNK;
                for k in 0..st.len() {
                    let b = off + k;
                    let ctx = Pair { i: ii[b] as usize, j: jj[b] as usize };
                    tq[k] = kernel::<false>(e, ctx, rad[b], l0[b], kn[b], ks[b], dt, &mut st[k], None);
                }
            }),
            Some(m) => {
                let kk = &m.k;
                par::for_chunks3(&mut self.state, &mut self.torque, &mut m.frame, |c, st, tq, fr| {
                    let off = c * par::CHUNK;
                    for k in 0..st.len() {
                        let b = off + k;
                        let ctx = Pair { i: ii[b] as usize, j: jj[b] as usize };
                        tq[k] = kernel::<true>(e, ctx, rad[b], l0[b], kn[b], ks[b], dt, &mut st[k], Some((&mut fr[k], &kk[b])));
                    }
                });
            }
        }
    }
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
    // Incremental rotation of the bond over the step, as a Cayley vector t = tan(θ/2)·axis:
    // the turn of the branch vector, x(t − Δt) = x(t) − v(t − Δt/2)·Δt so that
    // (d − Δv·Δt) × d = Δt·(d × Δv), plus the mean spin about n.
    let dv = vj - vi;
    let tv = (d.cross(&dv) * (inv * inv) + n * (0.5 * (wi + wj).dot(&n))) * (0.5 * dt);
    let sc = 2.0 / (1.0 + tv.norm_squared());
    let mut f = cayley(s.force, &tv, sc);
    let mut m = cayley(s.moment, &tv, sc);
    let gap = len - ri - rj;
    let ai = ri + 0.5 * gap;
    let aj = rj + 0.5 * gap;
    let vci = vi + wi.cross(&(n * ai));
    let vcj = vj - wj.cross(&(n * aj));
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

    #[test]
    fn indefinite_matrix_is_refused() {
        let e = Elements::new(vec![Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)], vec![1.0, 1.0], 1.0, 1.0);
        let mut b = Bonds::from_pairs(&e, &[(0, 1)], 1.0, 1.0, 1.0).unwrap();
        let r = b.set_matrix_with(|_| (Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)), (1.0, 1.0)));
        assert!(r.is_err());
    }
}
