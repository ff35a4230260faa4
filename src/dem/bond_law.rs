//! The parallel-bond law (Potyondy & Cundall 2004; seed Eq. 7), written once.
//!
//! A bond joins elements `i` and `j` by a disc of radius `R̄` with
//! `A = πR̄²`, `I = πR̄⁴/4`, `J = πR̄⁴/2`. It carries a force `F` (on `j`; `−F` on `i`)
//! and a moment `M` (on `j`; `−M` on `i`), updated each step from the relative motion
//! at the contact point `c = xᵢ + (Rᵢ + g/2)·n` (gap `g = ℓ − Rᵢ − Rⱼ`, `n` the unit
//! normal from `i` to `j`, `ℓ` the centre distance):
//!
//! ```text
//!     Fₙ = −kₙ·A·(ℓ − ℓ₀)·n                              (normal; total form)
//!     ΔFₛ = −kₛ·A·Δuₛ                                    (shear, incremental)
//!     ΔM = −kₛ·J·Δθₜ − kₙ·I·Δθ_b                         (P&C 2004 Eq. 9–10)
//! ```
//!
//! with `Δu = (v_c,j − v_c,i)·Δt` the relative displacement of the contact point (its
//! shear part `Δuₛ`) and `Δθ = (ωⱼ − ωᵢ)·Δt` split into twist (along `n`) and bending.
//! Twisting is resisted by the shear stiffness (kₛJ) and bending by the normal one
//! (kₙI), as for an elastic beam; the seed's Eq. 7 prints them the other way round.
//!
//! **Rotation with the bond.** Before the increments are added, `F` and `M` are turned
//! with the bond by its rotation over the step: the turn of the branch vector
//! `d = xⱼ − xᵢ`, `Δt·(d × Δv)/|d|²`, plus the mean spin `½(ωᵢ + ωⱼ)·m·Δt` about the
//! mid-step axis `m = (d − Δv·Δt/2)/|d|`. It is applied in Cayley form,
//! `x ← x + 2/(1+|t|²)·(t × x + t × (t × x))`, `t ≈ θ/2`, exactly orthogonal: a rigid
//! rotation of any size leaves |F| and |M| unchanged. With `h = Δt/2`,
//! `r = d − Δv·h` and `T = d × Δv + r·½(ω̄·r)`, `t = (h/ℓ²)·T` and the Cayley factor is
//! `2ℓ⁴/P`, `P = ℓ⁴ + h²|T|²`; one division `q = 1/(ℓP)` gives both `1/ℓ = qP` and
//! `2/(1 + |t|²) = 2ℓ⁴·ℓq`. The contact-point velocities use the same mid-step arms,
//! so a rigid rotation produces no increment up to O(ω³Δt³).
//!
//! **End loads.** `i` receives `(−F, −M − (n × F)·aᵢ)` and `j` receives
//! `(F, M − (n × F)·aⱼ)`, with the arms `aᵢ = Rᵢ + g/2`, `aⱼ = Rⱼ + g/2`.
//!
//! **One source.** [`kinematics`], [`rotate`], [`moment`] and [`end_loads`] are generic
//! over [`Lane`] and [`parallel_bond`] composes them: its `f64` instance is the per-bond
//! reference ([`single`]); the portable chunk kernel runs the same instance, and the
//! AVX2 kernel the [`super::lane::F64x4`] instance, four bonds at a time. The 3×3 law
//! ([`matrix_bond`]) shares the kinematics, the rotation, the moment and the end loads
//! and replaces only the translational force. All arithmetic is IEEE with explicit
//! fused multiply-adds, so every instance gives the same bits.

use nalgebra::{Matrix3, Vector3};

use super::bonds::{BondFrame, BondState};
use super::elements::Elements;
use super::lane::Lane;

/// What the law reads of the two elements, by component: `d = xⱼ − xᵢ`, `Δv = vⱼ − vᵢ`,
/// `ωᵢ`, `ωⱼ` (m, m/s, rad/s), `Rᵢ`, `Rⱼ` (m).
#[derive(Clone, Copy)]
pub struct Geometry<V> {
    pub d: [V; 3],
    pub u: [V; 3],
    pub wi: [V; 3],
    pub wj: [V; 3],
    pub ri: V,
    pub rj: V,
}

/// A bond's parameters: radius R̄ (m), rest length ℓ₀ (m), kₙ, kₛ per unit area (Pa/m).
#[derive(Clone, Copy)]
pub struct Params<V> {
    pub radius: V,
    pub len0: V,
    pub kn: V,
    pub ks: V,
}

/// The bond's motion over one step.
#[derive(Clone, Copy)]
pub struct Kinematics<V> {
    /// Current centre distance ℓ, m.
    pub len: V,
    /// Unit normal from `i` to `j`.
    pub n: [V; 3],
    /// Cayley vector of the bond's rotation over the step.
    pub t: [V; 3],
    /// Cayley factor 2/(1 + |t|²).
    pub sc: V,
    /// Arms from the centres to the contact point, m.
    pub ai: V,
    pub aj: V,
    /// Relative displacement of the contact point over the step, m.
    pub du: [V; 3],
    /// Relative rotation over the step `(ωⱼ − ωᵢ)·Δt`, rad.
    pub dth: [V; 3],
}

/// New force and moment of a bond and its two end loads `[F; T]` (N, N·m).
#[derive(Clone, Copy)]
pub struct Update<V> {
    pub force: [V; 3],
    pub moment: [V; 3],
    pub li: [V; 6],
    pub lj: [V; 6],
}

#[inline(always)]
pub fn dot3<V: Lane>(a: [V; 3], b: [V; 3]) -> V {
    V::fma(a[0], b[0], V::fma(a[1], b[1], a[2].mul(b[2])))
}

#[inline(always)]
pub fn cross3<V: Lane>(a: [V; 3], b: [V; 3]) -> [V; 3] {
    [V::fms(a[1], b[2], a[2].mul(b[1])), V::fms(a[2], b[0], a[0].mul(b[2])), V::fms(a[0], b[1], a[1].mul(b[0]))]
}

/// The bond's rotation, contact arms and relative motion over a step of `dt` (`h = dt/2`).
#[inline(always)]
pub fn kinematics<V: Lane>(g: &Geometry<V>, h: f64, dt: f64) -> Kinematics<V> {
    let s = V::splat;
    let (d, u, pi, pj) = (g.d, g.u, g.wi, g.wj);
    let hv = s(h);
    let len2 = dot3(d, d);
    let len = len2.sqrt();
    let r: [V; 3] = std::array::from_fn(|c| V::fnma(u[c], hv, d[c]));
    let spin = s(0.5).mul(dot3(std::array::from_fn(|c| pi[c].add(pj[c])), r));
    let e = cross3(d, u);
    let t: [V; 3] = std::array::from_fn(|c| V::fma(r[c], spin, e[c]));
    let l4 = len2.mul(len2);
    let pp = V::fma(s(h * h), dot3(t, t), l4);
    let q = s(1.0).div(len.mul(pp));
    let inv = q.mul(pp);
    let ht = hv.mul(inv.mul(inv));
    let t: [V; 3] = std::array::from_fn(|c| t[c].mul(ht));
    let sc = s(2.0).mul(l4).mul(len.mul(q));
    let n: [V; 3] = std::array::from_fn(|c| d[c].mul(inv));
    let m: [V; 3] = std::array::from_fn(|c| r[c].mul(inv));
    let gap = len.sub(g.ri).sub(g.rj);
    let ai = V::fma(s(0.5), gap, g.ri);
    let aj = V::fma(s(0.5), gap, g.rj);
    let a: [V; 3] = std::array::from_fn(|c| m[c].mul(ai));
    let b: [V; 3] = std::array::from_fn(|c| m[c].mul(aj));
    let wb = cross3(pj, b);
    let wa = cross3(pi, a);
    let dtv = s(dt);
    let du: [V; 3] = std::array::from_fn(|c| u[c].sub(wb[c]).sub(wa[c]).mul(dtv));
    let dth: [V; 3] = std::array::from_fn(|c| pj[c].sub(pi[c]).mul(dtv));
    Kinematics { len, n, t, sc, ai, aj, du, dth }
}

/// `x` turned with the bond (Cayley rotation `x + sc·(t × x + t × (t × x))`).
#[inline(always)]
pub fn rotate<V: Lane>(x: [V; 3], k: &Kinematics<V>) -> [V; 3] {
    let a = cross3(k.t, x);
    let b = cross3(k.t, a);
    std::array::from_fn(|c| V::fma(a[c].add(b[c]), k.sc, x[c]))
}

/// Disc geometry (A, I, J) of radius `rb`.
#[inline(always)]
pub fn disc<V: Lane>(rb: V) -> (V, V, V) {
    let area = V::splat(std::f64::consts::PI).mul(rb).mul(rb);
    let ib = V::splat(0.25).mul(area).mul(rb).mul(rb);
    (area, ib, V::splat(2.0).mul(ib))
}

/// The rotated moment `m` plus the increments `−n·kₛJ(n·Δθ) − (Δθ − n(n·Δθ))·kₙI`.
#[inline(always)]
pub fn moment<V: Lane>(m: [V; 3], k: &Kinematics<V>, kn: V, ks: V, ib: V, jb: V) -> [V; 3] {
    let (n, hh) = (k.n, k.dth);
    let htn = dot3(hh, n);
    let ksj = ks.mul(jb).mul(htn);
    let kni = kn.mul(ib);
    std::array::from_fn(|c| m[c].sub(V::fma(n[c], ksj, V::fnma(n[c], htn, hh[c]).mul(kni))))
}

/// The loads on `i` and `j` of a bond with force `f` and moment `m`.
#[inline(always)]
pub fn end_loads<V: Lane>(f: [V; 3], m: [V; 3], k: &Kinematics<V>) -> ([V; 6], [V; 6]) {
    let cc = cross3(k.n, f);
    let li = [
        f[0].neg(),
        f[1].neg(),
        f[2].neg(),
        V::fma(cc[0], k.ai, m[0]).neg(),
        V::fma(cc[1], k.ai, m[1]).neg(),
        V::fma(cc[2], k.ai, m[2]).neg(),
    ];
    let lj = [f[0], f[1], f[2], V::fnma(cc[0], k.aj, m[0]), V::fnma(cc[1], k.aj, m[1]), V::fnma(cc[2], k.aj, m[2])];
    (li, lj)
}

/// The scalar (kₙ, kₛ) parallel bond over one step. `params` and `state` (force,
/// moment) are read where the law first needs them, so that a vector instance keeps
/// fewer values live.
#[inline(always)]
pub fn parallel_bond<V: Lane>(
    g: &Geometry<V>,
    params: impl FnOnce() -> Params<V>,
    state: impl FnOnce() -> ([V; 3], [V; 3]),
    h: f64,
    dt: f64,
) -> Update<V> {
    let k = kinematics(g, h, dt);
    let (f0, m0) = state();
    let f = rotate(f0, &k);
    let qv = rotate(m0, &k);
    let p = params();
    let (area, ib, jb) = disc(p.radius);
    let n = k.n;
    let dl = k.len.sub(p.len0);
    let dun = dot3(k.du, n);
    let fnn = dot3(n, f);
    let ksa = p.ks.mul(area);
    let kna = p.kn.mul(area).mul(dl);
    // F − n(n·F) − (Δu − n(n·Δu))·kₛA − n·kₙA·Δℓ
    let f: [V; 3] = std::array::from_fn(|c| {
        let inner = V::fnma(V::fnma(n[c], dun, k.du[c]), ksa, V::fnma(n[c], fnn, f[c]));
        V::fnma(n[c], kna, inner)
    });
    let qv = moment(qv, &k, p.kn, p.ks, ib, jb);
    let (li, lj) = end_loads(f, qv, &k);
    Update { force: f, moment: qv, li, lj }
}

/// The geometry of bond `(i, j)` read from the elements (one lane).
#[inline(always)]
pub fn geometry(e: &Elements, i: usize, j: usize) -> Geometry<f64> {
    let d = e.x[j] - e.x[i];
    let u = e.v[j] - e.v[i];
    Geometry { d: d.into(), u: u.into(), wi: e.w[i].into(), wj: e.w[j].into(), ri: e.radius[i], rj: e.radius[j] }
}

/// One scalar-law bond, the reference of every fast path: updates `s` for the motion of
/// the last step of `dt` and returns the loads `[F, T]` on `i` and on `j` in double
/// precision.
pub fn single(e: &Elements, i: usize, j: usize, p: Params<f64>, dt: f64, s: &mut BondState) -> [[Vector3<f64>; 2]; 2] {
    let g = geometry(e, i, j);
    let (f0, m0) = (s.force.into(), s.moment.into());
    let u = parallel_bond(&g, || p, || (f0, m0), 0.5 * dt, dt);
    s.force = u.force.into();
    s.moment = u.moment.into();
    [split(&u.li), split(&u.lj)]
}

/// `[F; T]` of a load row.
fn split(l: &[f64; 6]) -> [Vector3<f64>; 2] {
    [Vector3::new(l[0], l[1], l[2]), Vector3::new(l[3], l[4], l[5])]
}

/// One bond under the 3×3 law: the translational force is `F_local = −A·K·u_local` in
/// the frame `(n, t₁, t₂)` that turns with the bond, `u_local = (ℓ − ℓ₀, u₁, u₂)` with
/// the shear displacement accumulated in that frame; the moments, the rotation and the
/// end loads are those of the scalar law ([`parallel_bond`]), kₙ, kₛ setting bending and
/// twisting. Returns the loads `[F, T]` on `i` and `j`. (Inlined, so that the AVX2 + FMA
/// instance of the matrix chunk ([`super::bonds`]) computes its fused multiply-adds in
/// hardware: the same correctly rounded results as the portable instance's `mul_add`.)
#[inline(always)]
pub fn matrix_bond(
    e: &Elements,
    i: usize,
    j: usize,
    p: Params<f64>,
    k_local: &Matrix3<f64>,
    frame: &mut BondFrame,
    dt: f64,
    s: &mut BondState,
) -> [[Vector3<f64>; 2]; 2] {
    let g = geometry(e, i, j);
    let k = kinematics(&g, 0.5 * dt, dt);
    let m = rotate(s.moment.into(), &k);
    let n = Vector3::from(k.n);
    let t = Vector3::from(rotate(frame.t1.into(), &k));
    // Re-orthonormalise against rounding.
    let t = t - n * n.dot(&t);
    let t = t / t.norm();
    let t2 = n.cross(&t);
    let du = Vector3::from(k.du);
    frame.t1 = t;
    frame.us[0] += du.dot(&t);
    frame.us[1] += du.dot(&t2);
    let (area, ib, jb) = disc(p.radius);
    let fl = k_local * Vector3::new(k.len - p.len0, frame.us[0], frame.us[1]) * (-area);
    let f = n * fl.x + t * fl.y + t2 * fl.z;
    let m = moment(m, &k, p.kn, p.ks, ib, jb);
    let (li, lj) = end_loads(f.into(), m, &k);
    s.force = f;
    s.moment = m.into();
    [split(&li), split(&lj)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two(d: Vector3<f64>) -> Elements {
        Elements::new(vec![Vector3::zeros(), d], vec![1.0, 1.0], 1000.0, 1.0)
    }

    /// A bond stretched by δ along its axis: Fₙ = kₙAδ pulling the ends together, no
    /// shear, no moment, loads equal and opposite.
    #[test]
    fn stretched_bond_pulls_its_ends_together_with_kn_a_delta() {
        let e = two(Vector3::new(2.01, 0.0, 0.0));
        let p = Params { radius: 0.5, len0: 2.0, kn: 3e9, ks: 1e9 };
        let mut s = BondState::default();
        let [li, lj] = single(&e, 0, 1, p, 1e-6, &mut s);
        let a = std::f64::consts::PI * 0.25;
        let want = 3e9 * a * 0.01;
        assert!((lj[0].x + want).abs() <= 1e-9 * want, "force on j {:?} vs −{want}", lj[0]);
        assert!(lj[0].y == 0.0 && lj[0].z == 0.0 && li[0] == -lj[0]);
        assert!(li[1].norm() == 0.0 && lj[1].norm() == 0.0);
    }

    /// A rigid rotation of the pair by a large angle in one step leaves |F| and |M|
    /// unchanged (the Cayley rotation is orthogonal) and adds no shear or moment.
    #[test]
    fn rigid_spin_keeps_the_state_length() {
        let mut e = two(Vector3::new(2.0, 0.0, 0.0));
        let w = Vector3::new(0.0, 0.0, 0.3);
        let c = Vector3::new(1.0, 0.0, 0.0);
        for k in 0..2 {
            e.w[k] = w;
            e.v[k] = w.cross(&(e.x[k] - c));
        }
        let p = Params { radius: 0.5, len0: 2.0, kn: 3e9, ks: 1e9 };
        let f = Vector3::new(0.0, 5.0, 1.0);
        let m = Vector3::new(0.2, 0.1, 0.7);
        let mut s = BondState { force: f, moment: m };
        single(&e, 0, 1, p, 0.1, &mut s);
        // The normal force is recomputed from ℓ (ℓ₀ = ℓ: zero); the shear part keeps its
        // magnitude up to the second-order error of the arms.
        assert!((s.moment.norm() - m.norm()).abs() < 1e-3 * m.norm(), "|M| {} vs {}", s.moment.norm(), m.norm());
        assert!((s.force.norm() - f.norm()).abs() < 1e-2 * f.norm(), "|F| {} vs {}", s.force.norm(), f.norm());
    }

    /// The 3×3 law with K = diag(kₙ, kₛ, kₛ) is the scalar law over a step from rest
    /// (same kinematics, same moments; forces to rounding). Over many steps the two
    /// differ at second order in the rotation (shear accumulated in a turning frame
    /// against a turned shear force).
    #[test]
    fn diagonal_matrix_law_is_the_scalar_law() {
        let mut e = two(Vector3::new(2.0, 0.1, -0.05));
        e.v[1] = Vector3::new(0.3, -0.2, 0.1);
        e.w[0] = Vector3::new(1.0, 2.0, -1.0);
        e.w[1] = Vector3::new(-0.5, 0.2, 0.4);
        let d0 = e.x[1] - e.x[0];
        let p = Params { radius: 0.5, len0: d0.norm(), kn: 3e9, ks: 1e9 };
        let n0 = d0 / d0.norm();
        let mut fr = BondFrame { t1: super::super::bonds::perpendicular(&n0), us: [0.0; 2] };
        let k = Matrix3::from_diagonal(&Vector3::new(3e9, 1e9, 1e9));
        let (mut s1, mut s2) = (BondState::default(), BondState::default());
        for _ in 0..1 {
            let a = single(&e, 0, 1, p, 1e-3, &mut s1);
            let b = matrix_bond(&e, 0, 1, p, &k, &mut fr, 1e-3, &mut s2);
            for end in 0..2 {
                for q in 0..2 {
                    assert!((a[end][q] - b[end][q]).norm() <= 1e-9 * (1.0 + a[end][q].norm()));
                }
            }
            for m in 0..2 {
                e.x[m] += e.v[m] * 1e-3;
            }
        }
        assert!(s1.force.norm() > 0.0);
    }
}
