//! The volumetric many-body term: a deviatoric and a volumetric stiffness of each
//! element's bond star, derived from one energy.
//!
//! A network of two-body bonds obeys Cauchy-type limits (an isotropic assembly's
//! Poisson's ratio stays at or below 1/4, a cubic one has C12 ≤ C44). This term
//! lifts them. Each element `i` gets a volume proxy from its live bonds (the
//! definition of LAMMPS `bpm/spring` with `volume/factor`, Clemmer et al., Soft
//! Matter 20 (2024) 1702):
//!
//! ```text
//! V_i = Σ_{b∋i} ℓ_b³,   V0_i = Σ_{b∋i} ℓ0_b³,   e_i = (V_i/V0_i)^{1/3} − 1
//! ```
//!
//! (e_i is the element's mean stretch), and with the bond strain s_b = ℓ_b/ℓ0_b − 1 of
//! bond b = (i, j) and its residual from the mean of its two ends,
//! r_b = s_b − ½(e_i + e_j), the energy is
//!
//! ```text
//! U = Σ_b ½·a·k_b·ℓ0_b²·r_b²  +  Σ_i ½·K_i·e_i²,     k_b = k̄·A_b,   K_i = ½·b·Σ_{c∋i} k_c·ℓ0_c²
//! ```
//!
//! with k̄ a reference normal stiffness per unit area (Pa/m), A_b the bond's disc area,
//! and two dimensionless constants: `a` (deviatoric, [`VolumetricParams::deviatoric`])
//! and `b` (volumetric, [`VolumetricParams::volumetric`]). U depends on the bond
//! lengths only, so it is invariant under rigid motion and every force is central:
//! bond c = (i, j) carries the tension
//!
//! ```text
//! f_c = ∂U/∂ℓ_c = a·k_c·ℓ0_c·r_c + (H_i + H_j)·ℓ_c²,
//! H_m = [K_m·e_m − ½·Σ_{b∋m} a·k_b·ℓ0_b²·r_b] / (V0_m·(1 + e_m)²)
//! ```
//!
//! (∂e_m/∂ℓ_c = ℓ_c²/(V0_m(1+e_m)²)). Under a uniform dilation every s_b equals every
//! e_m, so r_b = 0, and only the volumetric part acts; a = b = 0 is no term at all.
//!
//! # The affine limit
//!
//! Under a homogeneous strain ε with isotropic bond stars, s_b = n·ε·n and
//! e_i = tr ε/3, so r_b = n·ε′·n (ε′ the deviator) and, per unit volume with the
//! bond density ρ and ⟨A ℓ0²⟩ over the bonds,
//!
//! ```text
//! C′_ijkl = k̄·ρ⟨Aℓ0²⟩ · [ a·⟨(n_i n_j − δ_ij/3)(n_k n_l − δ_kl/3)⟩ + (b/9)·δ_ij δ_kl ]
//!   μ′ = a·P/15,   λ′ = (b/9 − 2a/45)·P,   K′ = λ′ + 2μ′/3 = b·P/9,   P = k̄·ρ⟨Aℓ0²⟩
//! ```
//!
//! The deviatoric part changes both cubic shear moduli (C′ = (C11 − C12)/2 and C44)
//! by the same μ′ and leaves the bulk modulus; the volumetric part changes the bulk
//! modulus only. Relative to a bond's own normal spring (μ = λ = kₙρ⟨Aℓ0²⟩/15 for
//! isotropic stars), a = −1 removes the normal springs' whole shear response (ν → ½
//! without shear springs). `calibrate::cubic::analytic` carries this model.
//!
//! # Stability
//!
//! At the reference state the term's Hessian in the bond strains is
//! a·Σ k_b ℓ0² ∇r_b∇r_bᵀ + Σ K_i ∇e_i∇e_iᵀ: negative semidefinite for a, b ≤ 0 (it can
//! only lower the network's frequencies, so the time-step guard takes only the positive
//! parts, [`Volumetric::stiffness`]), and it can make the whole stiffness indefinite.
//! [`Volumetric::check`] refuses a term that makes any element's own 3×3 stiffness
//! block (bonds and term, for a displacement of that element alone) indefinite: a
//! necessary condition of the assembly's stability. The mean-field Born criteria and
//! the measured tensor's own check are the callers'.
//!
//! # Evaluation
//!
//! Six passes in fixed chunks ([`super::par`]): bonds (ℓ, n and a packed record of
//! ℓ³, ℓ0³, k_bℓ0², s), elements (e, V0, K), bonds (k_bℓ0²r_b), elements (H), bonds
//! (f), elements (gather). Each element pass reads one record per incidence.
//! Every element sum runs over its own incidence list in a fixed order, so the result
//! is the same for any number of threads. Dead bonds take no part: breaking or
//! re-forming a bond changes the stars' volumes and reference volumes at the next step.

use nalgebra::{Matrix3, Vector3};

use super::bonds::{disc, Bonds};
use super::elements::Elements;
use super::manybody::ManyBody;
use super::par;
use super::sim::Incidence;
use crate::error::{Error, Result};

/// The two constants of the term and its stiffness scale.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VolumetricParams {
    /// Reference normal stiffness per unit area k̄, Pa/m (k_b = k̄·A_b).
    pub k_ref_pa_per_m: f64,
    /// Deviatoric constant `a` (dimensionless; a < 0 softens shear, raises ν).
    pub deviatoric: f64,
    /// Volumetric constant `b` (dimensionless; changes the bulk modulus only).
    pub volumetric: f64,
}

impl VolumetricParams {
    /// `true` when the term does nothing.
    pub fn is_zero(&self) -> bool {
        self.deviatoric == 0.0 && self.volumetric == 0.0
    }

    /// Largest |a| or |b| accepted.
    pub const MAX_ABS: f64 = 50.0;

    /// Refuse non-finite or out-of-range constants.
    pub fn validate(&self) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v.abs() <= Self::MAX_ABS;
        if !(self.k_ref_pa_per_m.is_finite() && self.k_ref_pa_per_m > 0.0) {
            return Err(Error::invalid("volumetric term", format!("k_ref = {} Pa/m must be positive and finite", self.k_ref_pa_per_m)));
        }
        if !ok(self.deviatoric) || !ok(self.volumetric) {
            return Err(Error::invalid(
                "volumetric term",
                format!(
                    "deviatoric a = {}, volumetric b = {}: each must be finite and within ±{}",
                    self.deviatoric,
                    self.volumetric,
                    Self::MAX_ABS
                ),
            ));
        }
        Ok(())
    }
}

/// Per-bond record of one evaluation, gathered by the element passes (zeros for a
/// dead bond).
#[derive(Debug, Clone, Copy, Default)]
struct BondRec {
    /// ℓ³, m³.
    l3: f64,
    /// ℓ0³, m³.
    l03: f64,
    /// k_b ℓ0², J.
    w2: f64,
    /// Strain ℓ/ℓ0 − 1.
    s: f64,
    /// 1/ℓ0, 1/m.
    il0: f64,
}

/// Per-element quantities of one evaluation.
#[derive(Debug, Clone, Copy, Default)]
struct Star {
    /// Mean stretch e.
    e: f64,
    /// 1/(V0 (1+e)²), 1/m³ (zero without live bonds).
    d: f64,
    /// K = ½·b·Σ k ℓ0², J.
    k: f64,
}

/// The volumetric term (a [`ManyBody`]).
#[derive(Debug, Clone)]
pub struct Volumetric {
    /// Its constants.
    pub params: VolumetricParams,
    inc: Incidence,
    key: (u64, usize, usize),
    /// Current length of each bond (m) and unit direction i → j.
    len: Vec<f64>,
    dir: Vec<Vector3<f64>>,
    rec: Vec<BondRec>,
    /// k_b ℓ0² r_b of each bond, J.
    q: Vec<f64>,
    stars: Vec<Star>,
    /// H of each element, N/m² (the coefficient of ℓ² in its bonds' tensions).
    h: Vec<f64>,
    /// Tension of each bond (N, positive pulls the ends together) of the last evaluation.
    tension: Vec<f64>,
    /// Force on each bond's `j` end, N, of the last evaluation.
    force: Vec<Vector3<f64>>,
}

impl Volumetric {
    /// The term with `params` (validated).
    pub fn new(params: VolumetricParams) -> Result<Self> {
        params.validate()?;
        Ok(Volumetric { params, inc: Incidence::default(), key: (u64::MAX, 0, 0), len: vec![], dir: vec![], rec: vec![], q: vec![], stars: vec![], h: vec![], tension: vec![], force: vec![] })
    }

    /// The term with k̄ the mean normal stiffness per unit area of the live bonds.
    pub fn for_bonds(bonds: &Bonds, deviatoric: f64, volumetric: f64) -> Result<Self> {
        let (mut s, mut n) = (0.0, 0usize);
        for b in 0..bonds.len() {
            if bonds.alive[b] {
                s += bonds.kn[b];
                n += 1;
            }
        }
        if n == 0 {
            return Err(Error::invalid("volumetric term", "no live bond to take the reference stiffness from"));
        }
        Self::new(VolumetricParams { k_ref_pa_per_m: s / n as f64, deviatoric, volumetric })
    }

    /// Local stability of every element: the 3×3 diagonal block of the whole
    /// stiffness (bonds and term) for a displacement of that element alone, its
    /// neighbours held, must be positive definite. The bonds give
    /// Σ_b A_b[kₙ n nᵀ + kₛ(I − n nᵀ)] (matrix law: kₙ = K₀₀, kₛ the smaller shear
    /// diagonal); the term's block is exact at the reference state,
    /// a·Σ k_b ℓ0_b² g_b g_bᵀ + Σ_m K_m ∇e_m ∇e_mᵀ over the bonds and stars the
    /// element's displacement reaches (r_b = g_b·u, e_m = ∇e_m·u, linearised).
    /// Returns the smallest ratio λ_min(bonds + term)/λ_min(bonds) and its element;
    /// refused when any block is not positive definite.
    pub fn check(&self, e: &Elements, bonds: &Bonds) -> Result<(f64, usize)> {
        let (a, bv) = (self.params.deviatoric, self.params.volumetric);
        let (mut worst, mut at) = (f64::INFINITY, 0usize);
        let mut bad = 0usize;
        for (el, (kb_block, d)) in self.element_blocks(e, bonds).into_iter().enumerate() {
            let lb = kb_block.symmetric_eigenvalues().min();
            if lb == 0.0 && d == Matrix3::zeros() {
                continue;
            }
            let lt = (kb_block + d).symmetric_eigenvalues().min();
            let ratio = if lb > 0.0 { lt / lb } else { f64::INFINITY };
            if lt <= 0.0 {
                bad += 1;
            }
            if ratio < worst {
                (worst, at) = (ratio, el);
            }
        }
        if bad > 0 {
            return Err(Error::numerical(
                "volumetric term",
                format!(
                    "deviatoric a = {a}, volumetric b = {bv} make the stiffness of {bad} element(s) for their own \
                     displacement non-positive-definite (the worst, element {at}, keeps {:.3} of its bonds' stiffness): \
                     the network would be locally unstable; reduce |a| or raise the shear stiffness",
                    worst
                ),
            ));
        }
        Ok((worst, at))
    }

    /// Per element, the bonds' and the term's 3×3 blocks of [`Volumetric::check`].
    pub fn element_blocks(&self, e: &Elements, bonds: &Bonds) -> Vec<(Matrix3<f64>, Matrix3<f64>)> {
        let n = e.len();
        let inc = Incidence::build(n, &bonds.i, &bonds.j);
        let (a, bv, kref) = (self.params.deviatoric, self.params.volumetric, self.params.k_ref_pa_per_m);
        let live = |k: usize| bonds.alive[k];
        let kb = |k: usize| kref * disc(bonds.radius[k]).0;
        let of = |el: usize| inc.list[inc.start[el] as usize..inc.start[el + 1] as usize].iter().map(|c| ((c >> 1) as usize, c & 1 == 1));
        let v0: Vec<f64> = (0..n).map(|el| of(el).filter(|&(k, _)| live(k)).map(|(k, _)| bonds.len0[k].powi(3)).sum()).collect();
        let wk: Vec<f64> = (0..n).map(|el| 0.5 * bv * of(el).filter(|&(k, _)| live(k)).map(|(k, _)| kb(k) * bonds.len0[k].powi(2)).sum::<f64>()).collect();
        let mut out = vec![(Matrix3::zeros(), Matrix3::zeros()); n];
        for el in 0..n {
            if v0[el] == 0.0 {
                continue;
            }
            // ∂s_c/∂u for the element's bonds (σ n/ℓ0: +n when el is the j end)
            let mut own: Vec<(usize, usize, Vector3<f64>)> = vec![];
            let mut kb_block = Matrix3::zeros();
            for (k, is_j) in of(el) {
                if !live(k) {
                    continue;
                }
                let n0 = (e.x[bonds.j[k] as usize] - e.x[bonds.i[k] as usize]).normalize();
                let (kn, ks) = match &bonds.matrices {
                    None => (bonds.kn[k], bonds.ks[k]),
                    Some(m) => (m.k[k][(0, 0)], m.k[k][(1, 1)].min(m.k[k][(2, 2)])),
                };
                let area = disc(bonds.radius[k]).0;
                let nn = n0 * n0.transpose();
                kb_block += (nn * kn + (Matrix3::identity() - nn) * ks) * area;
                let other = if is_j { bonds.i[k] as usize } else { bonds.j[k] as usize };
                let ds = n0 * (if is_j { 1.0 } else { -1.0 } / bonds.len0[k]);
                own.push((k, other, ds));
            }
            let grad_e_self: Vector3<f64> = own.iter().map(|&(k, _, ds)| ds * (bonds.len0[k].powi(3) / v0[el])).sum();
            // ∇e_m of each neighbour m (through its bond with el)
            let grad_e_of = |m: usize| -> Vector3<f64> {
                own.iter().filter(|&&(_, o, _)| o == m).map(|&(k, _, ds)| ds * (bonds.len0[k].powi(3) / v0[m].max(f64::MIN_POSITIVE))).sum()
            };
            let mut d = Matrix3::zeros();
            // the volumetric part: the element's own star and its neighbours'
            d += grad_e_self * grad_e_self.transpose() * wk[el];
            let mut seen: Vec<usize> = own.iter().map(|o| o.1).collect();
            seen.sort_unstable();
            seen.dedup();
            for &m in &seen {
                let g = grad_e_of(m);
                d += g * g.transpose() * wk[m];
            }
            // the deviatoric part: every bond of el and of its neighbours
            let mut bonds_reached: Vec<usize> = own.iter().map(|o| o.0).collect();
            for &m in &seen {
                bonds_reached.extend(of(m).filter(|&(k, _)| live(k)).map(|(k, _)| k));
            }
            bonds_reached.sort_unstable();
            bonds_reached.dedup();
            for &k in &bonds_reached {
                let (i, j) = (bonds.i[k] as usize, bonds.j[k] as usize);
                let mut g = Vector3::zeros();
                if let Some(&(_, _, ds)) = own.iter().find(|o| o.0 == k) {
                    g += ds;
                }
                for m in [i, j] {
                    g -= 0.5 * if m == el { grad_e_self } else { grad_e_of(m) };
                }
                d += g * g.transpose() * (a * kb(k) * bonds.len0[k].powi(2));
            }
            out[el] = (kb_block, d);
        }
        out
    }

    /// Tension of each bond of the last evaluation (N; zero for dead bonds).
    pub fn tensions(&self) -> &[f64] {
        &self.tension
    }

    fn refresh(&mut self, n: usize, bonds: &Bonds) {
        let key = (bonds.generation(), bonds.len(), n);
        if key != self.key {
            self.inc = Incidence::build(n, &bonds.i, &bonds.j);
            self.key = key;
        }
        self.len.resize(bonds.len(), 0.0);
        self.dir.resize(bonds.len(), Vector3::zeros());
        self.rec.resize(bonds.len(), BondRec::default());
        self.q.resize(bonds.len(), 0.0);
        self.tension.resize(bonds.len(), 0.0);
        self.force.resize(bonds.len(), Vector3::zeros());
        self.stars.resize(n, Star::default());
        self.h.resize(n, 0.0);
    }

    /// Evaluate the tensions and end forces of every bond for the current positions.
    fn evaluate(&mut self, e: &Elements, bonds: &Bonds) {
        self.refresh(e.len(), bonds);
        let (a, bv, kref) = (self.params.deviatoric, self.params.volumetric, self.params.k_ref_pa_per_m);
        let x = &e.x;
        // 1. bonds: length, direction and the packed record the element passes gather
        par::for_chunks3(&mut self.len, &mut self.dir, &mut self.rec, |c, ls, ds, rs| {
            for (o, ((l, d), r)) in ls.iter_mut().zip(ds.iter_mut()).zip(rs.iter_mut()).enumerate() {
                let k = c * par::CHUNK + o;
                let v = x[bonds.j[k] as usize] - x[bonds.i[k] as usize];
                *l = v.norm();
                *d = v * (1.0 / *l);
                let l0 = bonds.len0[k];
                *r = if bonds.alive[k] {
                    let il0 = 1.0 / l0;
                    BondRec { l3: *l * *l * *l, l03: l0 * l0 * l0, w2: kref * disc(bonds.radius[k]).0 * l0 * l0, s: *l * il0 - 1.0, il0 }
                } else {
                    BondRec::default()
                };
            }
        });
        let inc = &self.inc;
        let rec = &self.rec;
        // 2. elements: mean stretch, reference volume, volumetric stiffness
        par::for_chunks(&mut self.stars, |c, ss| {
            for (o, st) in ss.iter_mut().enumerate() {
                let el = c * par::CHUNK + o;
                let (mut v, mut v0, mut w) = (0.0, 0.0, 0.0);
                for &code in &inc.list[inc.start[el] as usize..inc.start[el + 1] as usize] {
                    let r = &rec[(code >> 1) as usize];
                    v += r.l3;
                    v0 += r.l03;
                    w += r.w2;
                }
                *st = if v0 > 0.0 {
                    let j = cbrt_near_one(v / v0);
                    Star { e: j - 1.0, d: 1.0 / (v0 * j * j), k: 0.5 * bv * w }
                } else {
                    Star::default()
                };
            }
        });
        // 3. bonds: residual from the stars' mean, weighted (k_b ℓ0² r_b)
        let stars = &self.stars;
        par::for_chunks(&mut self.q, |c, qs| {
            for (o, q) in qs.iter_mut().enumerate() {
                let k = c * par::CHUNK + o;
                let r = &rec[k];
                *q = r.w2 * (r.s - 0.5 * (stars[bonds.i[k] as usize].e + stars[bonds.j[k] as usize].e));
            }
        });
        // 4. elements: H
        let q = &self.q;
        par::for_chunks(&mut self.h, |c, hs| {
            for (o, h) in hs.iter_mut().enumerate() {
                let el = c * par::CHUNK + o;
                let mut sum = 0.0;
                for &code in &inc.list[inc.start[el] as usize..inc.start[el + 1] as usize] {
                    sum += q[(code >> 1) as usize];
                }
                let s = &stars[el];
                *h = (s.k * s.e - 0.5 * a * sum) * s.d;
            }
        });
        // 5. bonds: tension and the force on j (dead bonds: w2 = 0 gives q = 0, but
        // the ℓ² term must not act either)
        let (h, dir, len) = (&self.h, &self.dir, &self.len);
        par::for_chunks2(&mut self.tension, &mut self.force, |c, ts, fs| {
            for (o, (t, f)) in ts.iter_mut().zip(fs.iter_mut()).enumerate() {
                let k = c * par::CHUNK + o;
                let r = &rec[k];
                if r.l03 == 0.0 {
                    (*t, *f) = (0.0, Vector3::zeros());
                    continue;
                }
                let l = len[k];
                *t = a * q[k] * r.il0 + (h[bonds.i[k] as usize] + h[bonds.j[k] as usize]) * l * l;
                *f = dir[k] * (-*t);
            }
        });
    }
}

/// x^{1/3} for the element volume ratios (near one): Newton from a second-order
/// guess, to the last bits within ±20 % of one; libm's `cbrt` beyond.
#[inline]
fn cbrt_near_one(x: f64) -> f64 {
    let u = x - 1.0;
    if u.abs() > 0.2 {
        return x.cbrt();
    }
    let mut y = 1.0 + u * (1.0 / 3.0) - u * u * (1.0 / 9.0);
    for _ in 0..3 {
        y -= (y * y * y - x) / (3.0 * y * y);
    }
    y
}

/// The term's energy for the current positions (J), evaluated directly from its
/// definition (the reference the forces are tested against).
pub fn energy(p: &VolumetricParams, e: &Elements, bonds: &Bonds) -> f64 {
    let n = e.len();
    let (mut v, mut v0, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let kb = |k: usize| p.k_ref_pa_per_m * disc(bonds.radius[k]).0;
    for k in 0..bonds.len() {
        if !bonds.alive[k] {
            continue;
        }
        let l = (e.x[bonds.j[k] as usize] - e.x[bonds.i[k] as usize]).norm();
        let l0 = bonds.len0[k];
        for m in [bonds.i[k] as usize, bonds.j[k] as usize] {
            v[m] += l * l * l;
            v0[m] += l0 * l0 * l0;
            w[m] += kb(k) * l0 * l0;
        }
    }
    let st: Vec<f64> = (0..n).map(|m| if v0[m] > 0.0 { (v[m] / v0[m]).cbrt() - 1.0 } else { 0.0 }).collect();
    let mut u = 0.0;
    for m in 0..n {
        u += 0.5 * (0.5 * p.volumetric * w[m]) * st[m] * st[m];
    }
    for k in 0..bonds.len() {
        if !bonds.alive[k] {
            continue;
        }
        let l = (e.x[bonds.j[k] as usize] - e.x[bonds.i[k] as usize]).norm();
        let l0 = bonds.len0[k];
        let r = l / l0 - 1.0 - 0.5 * (st[bonds.i[k] as usize] + st[bonds.j[k] as usize]);
        u += 0.5 * p.deviatoric * kb(k) * l0 * l0 * r * r;
    }
    u
}

impl ManyBody for Volumetric {
    fn name(&self) -> &str {
        "volumetric"
    }

    fn compute(&mut self, e: &Elements, bonds: &Bonds, loads: &mut [[f64; 6]]) {
        self.evaluate(e, bonds);
        let inc = &self.inc;
        let force = &self.force;
        par::for_chunks(loads, |c, ls| {
            for (o, l) in ls.iter_mut().enumerate() {
                let el = c * par::CHUNK + o;
                let mut f = Vector3::zeros();
                for &code in &inc.list[inc.start[el] as usize..inc.start[el + 1] as usize] {
                    let k = (code >> 1) as usize;
                    if code & 1 == 1 {
                        f += force[k];
                    } else {
                        f -= force[k];
                    }
                }
                l[0] += f.x;
                l[1] += f.y;
                l[2] += f.z;
            }
        });
    }

    fn stress_moment(&self, e: &Elements, bonds: &Bonds) -> Matrix3<f64> {
        let mut s = Matrix3::zeros();
        for k in 0..self.force.len().min(bonds.len()) {
            let d = e.x[bonds.j[k] as usize] - e.x[bonds.i[k] as usize];
            s -= self.force[k] * d.transpose();
        }
        (s + s.transpose()) * 0.5
    }

    fn bond_forces(&self) -> Option<&[Vector3<f64>]> {
        Some(&self.force)
    }

    fn energy(&self, e: &Elements, bonds: &Bonds) -> f64 {
        energy(&self.params, e, bonds)
    }

    /// Per bond k_b·(2·max(a, 0) + max(b, 0)) on both ends: the deviatoric part with a
    /// factor 2 for the coupling through the stars' means; non-positive parts are
    /// negative semidefinite at the reference state and lower no frequency.
    fn stiffness(&self, _e: &Elements, bonds: &Bonds, k: &mut [(f64, f64)]) {
        let f = 2.0 * self.params.deviatoric.max(0.0) + self.params.volumetric.max(0.0);
        if f == 0.0 {
            return;
        }
        for b in 0..bonds.len() {
            if bonds.alive[b] {
                let kt = f * self.params.k_ref_pa_per_m * disc(bonds.radius[b]).0;
                k[bonds.i[b] as usize].0 += kt;
                k[bonds.j[b] as usize].0 += kt;
            }
        }
    }

    fn clone_box(&self) -> Box<dyn ManyBody> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::sim::Simulation;

    fn small(seed: u64) -> Simulation {
        crate::dem::bench::lattice(300, seed).unwrap().0
    }

    fn term(sim: &Simulation, a: f64, b: f64) -> Volumetric {
        Volumetric::for_bonds(&sim.bonds, a, b).unwrap()
    }

    fn jitter(sim: &mut Simulation, amp: f64, seed: u64) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let r = sim.elements.mean_radius();
        for x in &mut sim.elements.x {
            *x += Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)) * (amp * r);
        }
    }

    fn loads(t: &mut Volumetric, sim: &Simulation) -> Vec<[f64; 6]> {
        let mut l = vec![[0.0; 6]; sim.elements.len()];
        t.compute(&sim.elements, &sim.bonds, &mut l);
        l
    }

    /// Forces are the negative gradient of the energy (central differences).
    #[test]
    fn forces_are_the_negative_energy_gradient() {
        let mut sim = small(3);
        jitter(&mut sim, 0.01, 5);
        let mut t = term(&sim, -0.6, 0.8);
        let l = loads(&mut t, &sim);
        let h = 1e-7 * sim.elements.mean_radius();
        let mut worst: f64 = 0.0;
        let fmax = l.iter().map(|f| Vector3::new(f[0], f[1], f[2]).norm()).fold(0.0, f64::max);
        assert!(fmax > 0.0);
        for el in (0..sim.elements.len()).step_by(17) {
            for c in 0..3 {
                let mut s = sim.clone();
                s.elements.x[el][c] += h;
                let up = energy(&t.params, &s.elements, &s.bonds);
                s.elements.x[el][c] -= 2.0 * h;
                let dn = energy(&t.params, &s.elements, &s.bonds);
                let fd = -(up - dn) / (2.0 * h);
                worst = worst.max((fd - l[el][c]).abs() / fmax);
            }
        }
        assert!(worst < 1e-5, "worst |F − (−∇U)|/F_max = {worst:.2e}");
    }

    /// A uniform dilation leaves only the volumetric part; with b = 0 no force at all,
    /// and a rigid rotation and translation give no force for any a, b.
    #[test]
    fn dilation_and_rigid_motion() {
        let base = small(4);
        let c = base.elements.x.iter().sum::<Vector3<f64>>() / base.elements.len() as f64;
        let mut dil = base.clone();
        for x in &mut dil.elements.x {
            *x = c + (*x - c) * 1.002;
        }
        let mut t = term(&base, -0.7, 0.0);
        let k_scale = t.params.k_ref_pa_per_m * disc(base.bonds.radius[0]).0 * base.bonds.len0[0];
        for f in loads(&mut t, &dil) {
            assert!(Vector3::new(f[0], f[1], f[2]).norm() <= 1e-9 * k_scale * 0.002, "{f:?}");
        }
        assert!(energy(&t.params, &dil.elements, &dil.bonds).abs() <= 1e-18 * k_scale * base.bonds.len0[0]);
        // with b ≠ 0 a dilation loads the elements and stores ½K e²
        let mut tb = term(&base, -0.7, 1.0);
        let fb = loads(&mut tb, &dil);
        assert!(fb.iter().any(|f| f[0].abs() > 1e-3 * k_scale * 0.002));
        // rigid motion of a strained state: same energy, same (rotated) tensions
        let mut strained = base.clone();
        jitter(&mut strained, 0.01, 9);
        let q = nalgebra::Rotation3::from_euler_angles(0.3, -0.5, 1.1);
        let mut moved = strained.clone();
        for x in &mut moved.elements.x {
            *x = q * (*x - c) + c + Vector3::new(0.01, -0.02, 0.03);
        }
        let mut t1 = term(&base, 0.9, -0.4);
        let u1 = energy(&t1.params, &strained.elements, &strained.bonds);
        let u2 = energy(&t1.params, &moved.elements, &moved.bonds);
        assert!((u1 - u2).abs() <= 1e-9 * u1.abs(), "{u1} vs {u2}");
        let l1 = loads(&mut t1, &strained);
        let l2 = loads(&mut t1, &moved);
        let (mut sum, mut fmax) = (Vector3::zeros(), 0.0f64);
        for (a, b) in l1.iter().zip(&l2) {
            let fa = q * Vector3::new(a[0], a[1], a[2]);
            let fb = Vector3::new(b[0], b[1], b[2]);
            fmax = fmax.max(fa.norm());
            assert!((fa - fb).norm() <= 1e-7 * fmax.max(fb.norm()) + 1e-30, "{fa} vs {fb}");
            sum += fb;
        }
        assert!(sum.norm() <= 1e-9 * fmax, "net force {sum}");
    }

    /// A bond removed from the network leaves the term: its tension is zero and the
    /// stars' reference volumes follow the live bonds.
    #[test]
    fn dead_bonds_take_no_part() {
        let mut sim = small(6);
        jitter(&mut sim, 0.01, 2);
        sim.edit_topology(&crate::dem::TopologyEdit { breaks: vec![0, 5, 9], ..Default::default() }).unwrap();
        let mut t = term(&sim, -0.5, 0.3);
        loads(&mut t, &sim);
        for k in [0, 5, 9] {
            assert_eq!(t.tensions()[k], 0.0);
        }
        // the energy equals that of the network without those bonds
        let mut cut = sim.clone();
        cut.compact_bonds();
        let u_dead = energy(&t.params, &sim.elements, &sim.bonds);
        let u_cut = energy(&t.params, &cut.elements, &cut.bonds);
        assert!((u_dead - u_cut).abs() <= 1e-12 * u_dead.abs(), "{u_dead} vs {u_cut}");
    }

    /// The element check: its 3×3 block equals the finite-difference Hessian of the
    /// whole energy for one element's displacement, and a term that makes it
    /// indefinite is refused.
    #[test]
    fn element_stability_check() {
        let mut sim = small(7);
        sim.bonds.set_stiffness_with(|_| (1e14, 2e13)).unwrap();
        let (ok, _) = term(&sim, -0.9, 0.2).check(&sim.elements, &sim.bonds).unwrap();
        assert!(ok > 0.0 && ok < 1.0, "softened but stable: {ok}");
        let err = term(&sim, -1.6, 0.0).check(&sim.elements, &sim.bonds).unwrap_err().to_string();
        // the term's block against the finite-difference Hessian of its energy
        let t = term(&sim, -0.7, 0.6);
        let blocks = t.element_blocks(&sim.elements, &sim.bonds);
        let h = 1e-5 * sim.elements.mean_radius();
        for el in [3usize, 40, 111] {
            let d = blocks[el].1;
            let u = |s: &Simulation| energy(&t.params, &s.elements, &s.bonds);
            for p in 0..3 {
                for q in 0..3 {
                    let mut x = sim.clone();
                    let f = |x: &mut Simulation, dp: f64, dq: f64| {
                        let mut y = x.clone();
                        y.elements.x[el][p] += dp;
                        y.elements.x[el][q] += dq;
                        u(&y)
                    };
                    let fd = (f(&mut x, h, h) - f(&mut x, h, -h) - f(&mut x, -h, h) + f(&mut x, -h, -h)) / (4.0 * h * h);
                    let scale = d.norm();
                    assert!((fd - d[(p, q)]).abs() <= 1e-4 * scale, "element {el} ({p},{q}): fd {fd:.6e} vs {:.6e}", d[(p, q)]);
                }
            }
        }
        assert!(err.contains("non-positive-definite") && err.contains("element"), "{err}");
        assert!(Volumetric::new(VolumetricParams { k_ref_pa_per_m: 1e12, deviatoric: f64::NAN, volumetric: 0.0 }).is_err());
    }
}
