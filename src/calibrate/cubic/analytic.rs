//! The analytic mean-field model (seed Appendix A, Eq. A.1–A.9; Appendix D kernels).
//!
//! Under a homogeneous strain ε every bond of direction **n** and length l is
//! displaced affinely, **u** = l ε·**n** (A.1). Its energy is ½ **u**ᵀK(**n**)**u**
//! with K = k_s I + (k_n − k_s) **n n**ᵀ for a normal/shear bond (A.4), or any
//! symmetric 3×3 K for the imposed approach. Averaging over orientations (A.5) and
//! differentiating twice (A.6–A.9):
//!
//! ```text
//! C_ijkl = ρ_b ⟨A l²⟩ · (1/4π) ∮ sym_{ij},{kl} [ K_ik(n) n_j n_l ] dΩ
//!        = ρ_b ⟨A l²⟩ · (1/4π) ∮ [ (k_n−k_s) n_i n_j n_k n_l
//!                                  + k_s (δ_ik n_j n_l + δ_il n_j n_k + δ_jk n_i n_l + δ_jl n_i n_k)/4 ] dΩ
//! ```
//!
//! with ρ_b the bond number density and k per unit area. Ratios such as C12/C11 do
//! not depend on the prefactor. The discrete form of the same average over an actual
//! bond list ([`affine_tensor`]) is the exact affine (Voigt-bound) stiffness of an
//! assembly.
//!
//! # Quadrature
//!
//! The spheroid envelopes have kinks (where two spheroids cross), so spectral
//! accuracy is lost. We use a product rule: Gauss–Legendre in z = cos θ (`n` nodes)
//! times the midpoint rule in φ (`2n` nodes). For a piecewise-smooth integrand the
//! error falls roughly as n⁻² (measured against n = 768 at the corners of the seed's
//! box, worst case a_n = 0.022: 4·10⁻³ at n = 32, 4·10⁻⁴ at n = 64, 1.7·10⁻⁴ at
//! n = 128, 2·10⁻⁵ at n = 192, 6·10⁻⁶ at n = 384). [`ACCURATE_N`] = 192 gives ratios
//! C_ij/C11 converged to better than 10⁻⁴ (test
//! `quadrature_converges_to_1e_4_despite_kinks`); [`FAST_N`] = 64 (≲ 5·10⁻⁴) is used for
//! dense sampling of the domain).
//!
//! # Appendix D kernels
//!
//! Z = ∮(χ_n k_n + χ_s k_s) / ∮(γ_n k_n + γ_s k_s) (D.27–D.28) and
//! C12 − C44 ∝ ∮(ζ_n k_n + ζ_s k_s) (D.29–D.30), with ζ_s ≤ 0 everywhere and ζ_n
//! integrating to zero against any cubic function: the mean-field model can never
//! give C12 > C44.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::voigt::PAIRS;
use crate::dem::anisotropy::stiffness::StiffnessModel;
use crate::dem::anisotropy::Cubic;
use crate::error::{Error, Result};

/// Quadrature order giving ratios converged to ~2·10⁻⁵ over the seed's box.
pub const ACCURATE_N: usize = 192;
/// Quadrature order for dense sampling (≲ 5·10⁻⁴).
pub const FAST_N: usize = 64;
/// Octant quadrature order of the fast path used in calibration and sampling
/// (≈ the full-sphere accuracy of `2·OCTANT_N`).
pub const OCTANT_N: usize = 64;

/// Seed Table 10: (a_n, a_s, a_k, Δ12, Δ44) of the eight Z<1 sets i–viii.
pub const TABLE10: [(f64, f64, f64, f64, f64); 8] = [
    (1.30, 0.03, 0.33, -0.028, 0.017),
    (1.82, 0.12, 0.22, -0.013, 0.003),
    (2.83, 0.88, 0.24, -0.008, -0.015),
    (1.78, 3.61, 0.22, -0.014, 0.006),
    (0.50, 0.03, 0.34, -0.025, 0.014),
    (0.34, 0.12, 0.23, -0.012, 0.006),
    (0.21, 0.88, 0.27, -0.007, -0.002),
    (0.38, 3.61, 0.22, -0.005, 0.009),
];

/// Product quadrature on the unit sphere: nodes and weights (Σ w = 1, i.e. the
/// orientation average).
#[derive(Debug, Clone)]
pub struct SphereQuadrature {
    /// Unit directions.
    pub nodes: Vec<Vector3<f64>>,
    /// Weights summing to one.
    pub weights: Vec<f64>,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton iteration on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else if n == 1 { z } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pn1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

impl SphereQuadrature {
    /// `n` Gauss–Legendre nodes in cos θ × `2n` midpoint nodes in φ.
    pub fn new(n: usize) -> Self {
        let n = n.max(2);
        let (z, wz) = gauss_legendre(n);
        let nphi = 2 * n;
        let mut nodes = Vec::with_capacity(n * nphi);
        let mut weights = Vec::with_capacity(n * nphi);
        for (zi, wi) in z.iter().zip(&wz) {
            let s = (1.0 - zi * zi).max(0.0).sqrt();
            for j in 0..nphi {
                // irrational offset keeps nodes off the symmetry planes (and kinks)
                let p = (j as f64 + 0.5) * std::f64::consts::TAU / nphi as f64 + 0.123;
                nodes.push(Vector3::new(s * p.cos(), s * p.sin(), *zi));
                weights.push(wi / (2.0 * nphi as f64));
            }
        }
        Self { nodes, weights }
    }
}

/// Accumulate sym[K_ik n_j n_l] into the Voigt matrix with weight `w`.
#[inline]
fn accumulate(c: &mut Matrix6<f64>, k: &Matrix3<f64>, n: &Vector3<f64>, w: f64) {
    for (al, &(i, j)) in PAIRS.iter().enumerate() {
        for (be, &(kk, l)) in PAIRS.iter().enumerate().skip(al) {
            let v = k[(i, kk)] * n[j] * n[l] + k[(i, l)] * n[j] * n[kk] + k[(j, kk)] * n[i] * n[l] + k[(j, l)] * n[i] * n[kk];
            c[(al, be)] += 0.25 * w * v;
        }
    }
}

fn symmetrise_upper(c: &mut Matrix6<f64>) {
    for i in 0..6 {
        for j in 0..i {
            c[(i, j)] = c[(j, i)];
        }
    }
}

/// Bond stiffness matrix K = k_s I + (k_n − k_s) n nᵀ.
#[inline]
pub fn kn_ks_matrix(n: &Vector3<f64>, kn: f64, ks: f64) -> Matrix3<f64> {
    Matrix3::identity() * ks + n * n.transpose() * (kn - ks)
}

/// Mean-field tensor (1/4π)∮ sym[K_ik n_j n_l] dΩ for any bond stiffness matrix
/// function `kfun(n)` (n in the assembly frame). Multiply by ρ_b⟨A l²⟩ for Pa.
pub fn mean_field<F: Fn(&Vector3<f64>) -> Matrix3<f64>>(kfun: F, q: &SphereQuadrature) -> Matrix6<f64> {
    let mut c = Matrix6::zeros();
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        accumulate(&mut c, &kfun(n), n, *w);
    }
    symmetrise_upper(&mut c);
    c
}

/// Mean-field tensor of a spheroid model (in units of k0 · ρ_b⟨A l²⟩).
pub fn model_tensor(m: &StiffnessModel, q: &SphereQuadrature) -> Matrix6<f64> {
    let mut c = Matrix6::zeros();
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let (kn, ks) = m.shape_crystal(&m.to_crystal(n));
        // fast path of accumulate for K = ks I + (kn − ks) n nᵀ
        let d = kn - ks;
        for (al, &(i, j)) in PAIRS.iter().enumerate() {
            for (be, &(kk, l)) in PAIRS.iter().enumerate().skip(al) {
                let mut v = d * n[i] * n[j] * n[kk] * n[l];
                let mut s = 0.0;
                if i == kk {
                    s += n[j] * n[l];
                }
                if i == l {
                    s += n[j] * n[kk];
                }
                if j == kk {
                    s += n[i] * n[l];
                }
                if j == l {
                    s += n[i] * n[kk];
                }
                v += 0.25 * ks * s;
                c[(al, be)] += w * v;
            }
        }
    }
    symmetrise_upper(&mut c);
    c
}

/// Octant quadrature for cubic-symmetric integrands (crystal axes): Gauss–Legendre in
/// z ∈ [0, 1] times the midpoint rule in φ ∈ [0, π/2], `n` × `n` nodes, weights summing
/// to one. By the cubic symmetry of k_n and k_s (Appendix B) the orientation averages
/// of the fully symmetrised kernels over the octant equal those over the sphere.
#[derive(Debug, Clone)]
pub struct OctantQuadrature {
    /// Unit directions in the first octant.
    pub nodes: Vec<Vector3<f64>>,
    /// Weights summing to one.
    pub weights: Vec<f64>,
}

impl OctantQuadrature {
    /// `n` × `n` nodes.
    pub fn new(n: usize) -> Self {
        let n = n.max(2);
        let (z, wz) = gauss_legendre(n);
        let mut nodes = Vec::with_capacity(n * n);
        let mut weights = Vec::with_capacity(n * n);
        for (zi, wi) in z.iter().zip(&wz) {
            let zz = 0.5 * (zi + 1.0);
            let s = (1.0 - zz * zz).max(0.0).sqrt();
            for j in 0..n {
                let p = (j as f64 + 0.5) * std::f64::consts::FRAC_PI_2 / n as f64;
                nodes.push(Vector3::new(s * p.cos(), s * p.sin(), zz));
                weights.push(0.5 * wi / n as f64);
            }
        }
        Self { nodes, weights }
    }
}

/// Fast mean-field C11, C12, C44 (units of k0·ρ_b⟨A l²⟩) of a model in its crystal
/// axes, from the cubic-averaged kernels
/// C11 = ⟨(k_n−k_s)(n_x⁴+n_y⁴+n_z⁴)/3 + k_s/3⟩, C12 = ⟨(k_n−k_s) S/3⟩,
/// C44 = ⟨(k_n−k_s) S/3 + k_s/6⟩ with S = n_x²n_y² + n_y²n_z² + n_z²n_x²,
/// integrated over one octant. The orientation of `m` is ignored (crystal frame).
pub fn cubic_fast(m: &StiffnessModel, q: &OctantQuadrature) -> Cubic {
    let (mut c11, mut c12, mut c44) = (0.0, 0.0, 0.0);
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let (kn, ks) = m.shape_crystal(n);
        let (x2, y2, z2) = (n.x * n.x, n.y * n.y, n.z * n.z);
        let q4 = x2 * x2 + y2 * y2 + z2 * z2;
        let s = x2 * y2 + y2 * z2 + z2 * x2;
        let d = kn - ks;
        c11 += w * (d * q4 + ks) / 3.0;
        c12 += w * d * s / 3.0;
        c44 += w * (d * s / 3.0 + ks / 6.0);
    }
    Cubic { c11, c12, c44 }
}

/// Ratios (C12/C11, C44/C11) of [`cubic_fast`].
pub fn ratios_fast(m: &StiffnessModel, q: &OctantQuadrature) -> [f64; 2] {
    let c = cubic_fast(m, q);
    [c.c12 / c.c11, c.c44 / c.c11]
}

/// Mean-field constants of the volumetric term ([`crate::dem::volumetric`]) in units of
/// k̄·ρ_b⟨A l²⟩ (for the spheroid model k̄ = k0, the units of [`cubic_fast`]): an
/// isotropic tensor with μ′ = a/15 and λ′ = b/9 − 2a/45, so
///
/// ```text
/// C11′ = b/9 + 4a/45,   C12′ = b/9 − 2a/45,   C44′ = a/15,
/// C12′ − C44′ = b/9 − a/9,   (C11′ − C12′)/2 = C44′ = a/15,   K′ = b/9
/// ```
///
/// The deviatoric constant moves both shear moduli by the same amount and the
/// volumetric one the bulk modulus alone; C12 − C44 of the sum is the bond model's
/// (never positive, Appendix D) plus (b − a)/9.
pub fn volumetric_cubic(a: f64, b: f64) -> Cubic {
    Cubic { c11: b / 9.0 + 4.0 * a / 45.0, c12: b / 9.0 - 2.0 * a / 45.0, c44: a / 15.0 }
}

/// Mean-field constants of the term per unit a and per unit b when each bond's term
/// stiffness is its own normal stiffness (weighting [`crate::dem::volumetric::Weighting::Bond`]):
/// T_d = ⟨kₙ(n)(nn − δ/3)⊗(nn − δ/3)⟩, T_v = ⟨kₙ⟩δ⊗δ/9, cubic-averaged over the octant
/// (T11 = ⟨kₙ(q₄/3 − 1/9)⟩, T12 = ⟨kₙ(S/3 − 1/9)⟩, T44 = ⟨kₙS/3⟩ with
/// q₄ = Σnᵢ⁴, S = Σ_{i<j}nᵢ²nⱼ²; a uniform kₙ = 1 gives [`volumetric_cubic`]).
pub fn volumetric_unit_weighted(m: &StiffnessModel, q: &OctantQuadrature) -> (Cubic, Cubic) {
    let (mut t11, mut t12, mut t44, mut kmean) = (0.0, 0.0, 0.0, 0.0);
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let kn = m.shape_crystal(n).0;
        let (x2, y2, z2) = (n.x * n.x, n.y * n.y, n.z * n.z);
        let q4 = x2 * x2 + y2 * y2 + z2 * z2;
        let s = x2 * y2 + y2 * z2 + z2 * x2;
        t11 += w * kn * (q4 / 3.0 - 1.0 / 9.0);
        t12 += w * kn * (s / 3.0 - 1.0 / 9.0);
        t44 += w * kn * s / 3.0;
        kmean += w * kn;
    }
    (Cubic { c11: t11, c12: t12, c44: t44 }, Cubic { c11: kmean / 9.0, c12: kmean / 9.0, c44: 0.0 })
}

/// The inverse map: the constants (a, b) of the volumetric term that move the bond
/// model's constants `bond` to the ratios `target` = (C12/C11, C44/C11), the term's
/// constants per unit a and per unit b being `td` and `tv` (same units; uniform
/// weighting: [`volumetric_cubic`]`(1, 0)` and `(0, 1)`). The two conditions
/// C12 + a·td12 + b·tv12 = r₁(C11 + a·td11 + b·tv11) and
/// C44 + a·td44 + b·tv44 = r₂(C11 + a·td11 + b·tv11) are linear in (a, b). Refused
/// when singular or when the sum is not positive definite (Born criteria).
pub fn volumetric_for_ratios_with(bond: &Cubic, td: &Cubic, tv: &Cubic, target: [f64; 2]) -> Result<[f64; 2]> {
    let [r1, r2] = target;
    let (m11, m12) = (td.c12 - r1 * td.c11, tv.c12 - r1 * tv.c11);
    let (m21, m22) = (td.c44 - r2 * td.c11, tv.c44 - r2 * tv.c11);
    let (y1, y2) = (r1 * bond.c11 - bond.c12, r2 * bond.c11 - bond.c44);
    let det = m11 * m22 - m12 * m21;
    let scale = (m11.abs() + m12.abs()) * (m21.abs() + m22.abs());
    if !(det.abs() > 1e-9 * scale) || !det.is_finite() {
        return Err(Error::numerical(
            "volumetric term: inverse map",
            format!("the target (C12/C11, C44/C11) = ({r1:.4}, {r2:.4}) makes the map singular (determinant {det:.2e})"),
        ));
    }
    let a = (y1 * m22 - m12 * y2) / det;
    let b = (m11 * y2 - m21 * y1) / det;
    let sum = bond.add(&td.scaled(a)).add(&tv.scaled(b));
    sum.check_stable("bond model with the volumetric term").map_err(|e| {
        Error::numerical("volumetric term: inverse map", format!("a = {a:.4}, b = {b:.4} reach the ratios but {e}"))
    })?;
    Ok([a, b])
}

/// [`volumetric_for_ratios_with`] for the uniform weighting: with λ′, μ′ the term's
/// Lamé constants, a = 15μ′ and b = 9λ′ + 6μ′.
pub fn volumetric_for_ratios(bond: &Cubic, target: [f64; 2]) -> Result<[f64; 2]> {
    volumetric_for_ratios_with(bond, &volumetric_cubic(1.0, 0.0), &volumetric_cubic(0.0, 1.0), target)
}

/// Isotropic (λ, μ) of a normal/shear bond network with isotropic stars, units of
/// ρ_b⟨A l²⟩: λ = (kₙ − kₛ)/15, μ = (kₙ − kₛ)/15 + kₛ/6 (kₙ, kₛ per unit area; the
/// Cauchy relation λ = μ holds at kₛ = 0).
pub fn isotropic_lame(kn: f64, ks: f64) -> (f64, f64) {
    ((kn - ks) / 15.0, (kn - ks) / 15.0 + ks / 6.0)
}

/// Young's modulus and Poisson's ratio of Lamé constants (λ, μ).
pub fn young_poisson(lam: f64, mu: f64) -> (f64, f64) {
    (mu * (3.0 * lam + 2.0 * mu) / (lam + mu), lam / (2.0 * (lam + mu)))
}

/// Mean-field E (units of ρ_b⟨A l²⟩) and ν of an isotropic kₙ/kₛ network with the
/// volumetric term (k̄ = kₙ).
pub fn isotropic_with_term(kn: f64, ks: f64, a: f64, b: f64) -> (f64, f64) {
    let (l, m) = isotropic_lame(kn, ks);
    young_poisson(l + kn * (b / 9.0 - 2.0 * a / 45.0), m + kn * a / 15.0)
}

/// The deviatoric constant `a` (with b = 0, k̄ = kₙ) that gives an isotropic kₙ/kₛ
/// network Poisson's ratio `nu` in the mean field:
/// a = 45[λ(1 − 2ν) − 2νμ] / (2kₙ(1 + ν)) with (λ, μ) of [`isotropic_lame`].
pub fn deviatoric_for_poisson(kn: f64, ks: f64, nu: f64) -> Result<f64> {
    if !(nu > -1.0 && nu < 0.5) {
        return Err(Error::invalid("Poisson's ratio", format!("ν = {nu} must lie in (−1, 0.5)")));
    }
    let (l, m) = isotropic_lame(kn, ks);
    Ok(45.0 * (l * (1.0 - 2.0 * nu) - 2.0 * nu * m) / (2.0 * kn * (1.0 + nu)))
}

/// Mean-field cubic constants normalised by C11, with the full normalised tensor.
#[derive(Debug, Clone)]
pub struct AnalyticResult {
    /// C / C11.
    pub c_norm: Matrix6<f64>,
    /// Cubic symmetrisation (normalised: c11 = 1).
    pub cubic: Cubic,
    /// C12/C11.
    pub c12_c11: f64,
    /// C44/C11.
    pub c44_c11: f64,
    /// Zener ratio.
    pub zener: f64,
}

/// The analytic model's normalised constants for a spheroid model.
pub fn analytic(m: &StiffnessModel, q: &SphereQuadrature) -> Result<AnalyticResult> {
    let c = model_tensor(m, q);
    let cub = Cubic::symmetrise(&c);
    if !(cub.c11 > 0.0) || c.iter().any(|x| !x.is_finite()) {
        return Err(Error::numerical("analytic model", "non-positive or non-finite C11"));
    }
    let c_norm = c / cub.c11;
    let n = cub.scaled(1.0 / cub.c11);
    Ok(AnalyticResult { c_norm, cubic: n, c12_c11: n.c12, c44_c11: n.c44, zener: n.zener() })
}

/// [`analytic`] with the volumetric term's constants `ab` = (a, b) added (k̄ = k0).
pub fn analytic_with_term(m: &StiffnessModel, q: &SphereQuadrature, ab: [f64; 2]) -> Result<AnalyticResult> {
    let c = model_tensor(m, q) + volumetric_cubic(ab[0], ab[1]).matrix();
    let cub = Cubic::symmetrise(&c);
    if !(cub.c11 > 0.0) || c.iter().any(|x| !x.is_finite()) {
        return Err(Error::numerical("analytic model", "non-positive or non-finite C11"));
    }
    cub.check_stable("mean-field model with the volumetric term")?;
    let c_norm = c / cub.c11;
    let n = cub.scaled(1.0 / cub.c11);
    Ok(AnalyticResult { c_norm, cubic: n, c12_c11: n.c12, c44_c11: n.c44, zener: n.zener() })
}

/// Exact affine stiffness of a bond list: C = (1/V) Σ_b A_b L_b² sym[K_b,ik n_j n_l],
/// each bond given as (unit direction, area m², length m, K per unit area Pa/m).
pub fn affine_tensor(bonds: impl Iterator<Item = (Vector3<f64>, f64, f64, Matrix3<f64>)>, volume: f64) -> Matrix6<f64> {
    let mut c = Matrix6::zeros();
    for (n, a, l, k) in bonds {
        accumulate(&mut c, &k, &n, a * l * l);
    }
    symmetrise_upper(&mut c);
    c / volume
}

/// Appendix D kernels at direction (θ, φ): (χ_n, χ_s, γ_n, γ_s, ζ_n, ζ_s) (Eq. D.28, D.30).
pub fn kernels(theta: f64, phi: f64) -> [f64; 6] {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let c2t = (2.0 * theta).cos();
    let s2t = (2.0 * theta).sin();
    let c2p = (2.0 * phi).cos();
    let s2p = (2.0 * phi).sin();
    let chi_n = s2t * s2t * sp * sp;
    let chi_s = ct * ct - st * st * (2.0 * c2t + 1.0) * sp * sp;
    let gam_n = 2.0 * st.powi(4) * cp * cp * c2p;
    let gam_s = -2.0 * st * st * cp * cp * (st * st * c2p - 1.0);
    let zeta_n = 2.0 * st * st * sp * sp * (st * st * cp * cp - ct * ct);
    let zeta_s = 0.5 * (st.powi(4) * (-s2p * s2p) + st * st * (2.0 * c2t + 1.0) * sp * sp - ct * ct);
    [chi_n, chi_s, gam_n, gam_s, zeta_n, zeta_s]
}

/// Z and (C12 − C44)/C11 from the Appendix D kernel integrals (crystal frame).
pub fn appendix_d(m: &StiffnessModel, q: &SphereQuadrature) -> (f64, f64) {
    let (mut num, mut den, mut zeta, mut c11) = (0.0, 0.0, 0.0, 0.0);
    for (n, w) in q.nodes.iter().zip(&q.weights) {
        let (kn, ks) = m.shape_crystal(n);
        let theta = n.z.clamp(-1.0, 1.0).acos();
        let phi = n.y.atan2(n.x);
        let k = kernels(theta, phi);
        num += w * (k[0] * kn + k[1] * ks);
        den += w * (k[2] * kn + k[3] * ks);
        zeta += w * (k[4] * kn + k[5] * ks);
        // 2·C11 integrand in the same normalisation (B.11 ×2)
        c11 += w * 2.0 * ((kn - ks) * n.x.powi(4) + ks * n.x * n.x);
    }
    (num / den, zeta / c11)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::cubic::voigt::{rotate, vanishing_terms};
    use crate::dem::anisotropy::stiffness::{rotation_xyz, AlphaBox, Family};

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(7);
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(12)).sum();
        assert!((s - 2.0 / 13.0).abs() < 1e-14);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    }


    #[test]
    fn isotropic_bonds_give_isotropy_and_the_known_closed_form() {
        // k_n = 1, k_s = a_k: C11 = 1/5 + 2a_k/15·... exact orientation averages:
        // ⟨n_x⁴⟩ = 1/5, ⟨n_x² n_y²⟩ = 1/15, ⟨n_x²⟩ = 1/3.
        let q = SphereQuadrature::new(16);
        for ak in [1e-4, 0.2, 1.0] {
            let m = StiffnessModel::new(Family::ZGt1, 1.0, 1.0, ak, 1.0).unwrap();
            let c = model_tensor(&m, &q);
            let c11 = (1.0 - ak) / 5.0 + ak / 3.0;
            let c12 = (1.0 - ak) / 15.0;
            let c44 = (1.0 - ak) / 15.0 + ak / 6.0;
            assert!((c[(0, 0)] - c11).abs() < 1e-12 && (c[(0, 1)] - c12).abs() < 1e-12 && (c[(3, 3)] - c44).abs() < 1e-12);
            let r = analytic(&m, &q).unwrap();
            assert!((r.zener - 1.0).abs() < 1e-10, "a_k={ak}: Z={}", r.zener);
        }
    }

    #[test]
    fn zero_shear_stiffness_gives_the_cauchy_relation() {
        let q = SphereQuadrature::new(96);
        for fam in [Family::ZGt1, Family::ZLt1] {
            let m = StiffnessModel::new(fam, 3.0, 0.2, 1e-4, 1.0).unwrap();
            let r = analytic(&m, &q).unwrap();
            assert!((r.c12_c11 - r.c44_c11).abs() < 2e-4, "{fam:?}: {} vs {}", r.c12_c11, r.c44_c11);
        }
    }

    #[test]
    fn appendix_b_zero_terms_and_cubic_equalities() {
        let q = SphereQuadrature::new(128);
        let m = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, 1.0).unwrap();
        let r = analytic(&m, &q).unwrap();
        let c = r.c_norm;
        for z in vanishing_terms(&c) {
            assert!(z.abs() < 1e-4, "{z}");
        }
        assert!((c[(0, 0)] - c[(1, 1)]).abs() < 1e-4 && (c[(1, 1)] - c[(2, 2)]).abs() < 1e-4);
        assert!((c[(0, 1)] - c[(1, 2)]).abs() < 1e-4 && (c[(3, 3)] - c[(5, 5)]).abs() < 1e-4);
        assert!(r.zener > 1.0, "Z>1 family gives Z={}", r.zener);
        let m = StiffnessModel::new(Family::ZLt1, 4.31, 10.0, 0.355, 1.0).unwrap();
        assert!(analytic(&m, &q).unwrap().zener < 1.0);
    }

    #[test]
    fn quadrature_converges_to_1e_4_despite_kinks() {
        // Ratios at n = 192 against n = 576 over corners of the seed's box.
        let b = AlphaBox::seed();
        let q128 = SphereQuadrature::new(ACCURATE_N);
        let q512 = SphereQuadrature::new(3 * ACCURATE_N);
        let mut worst: f64 = 0.0;
        for fam in [Family::ZGt1, Family::ZLt1] {
            for al in [[0.0, 1.0, 0.5], [1.0, 0.0, 0.2], [0.5, 0.5, 1.0], [1.0, 1.0, 0.0]] {
                let a = b.from_alpha(al);
                let m = StiffnessModel::new(fam, a[0], a[1], a[2], 1.0).unwrap();
                let r1 = analytic(&m, &q128).unwrap();
                let r2 = analytic(&m, &q512).unwrap();
                worst = worst.max((r1.c12_c11 - r2.c12_c11).abs()).max((r1.c44_c11 - r2.c44_c11).abs());
            }
        }
        assert!(worst < 1e-4, "worst difference {worst:.2e}");
    }

    #[test]
    fn octant_fast_path_agrees_with_the_full_sphere() {
        let q = SphereQuadrature::new(ACCURATE_N);
        let o = OctantQuadrature::new(OCTANT_N);
        for (fam, an, as_, ak) in [(Family::ZGt1, 4.31, 10.0, 0.355), (Family::ZLt1, 0.022, 5.0, 0.1), (Family::ZLt1, 1.3, 0.03, 0.33)] {
            let m = StiffnessModel::new(fam, an, as_, ak, 1.0).unwrap();
            let r = analytic(&m, &q).unwrap();
            let f = ratios_fast(&m, &o);
            assert!((f[0] - r.c12_c11).abs() < 1e-4 && (f[1] - r.c44_c11).abs() < 1e-4, "{f:?} vs {} {}", r.c12_c11, r.c44_c11);
            let c = cubic_fast(&m, &o);
            let full = model_tensor(&m, &q)[(0, 0)];
            assert!((c.c11 - full).abs() < 5e-4 * c.c11, "{} vs {full}", c.c11);
        }
    }

    #[test]
    fn mean_field_is_rotation_covariant() {
        let q = SphereQuadrature::new(128);
        let m0 = StiffnessModel::new(Family::ZGt1, 2.0, 0.3, 0.3, 1.0).unwrap();
        let qr = rotation_xyz(1.1, 0.45, 0.8);
        let m = m0.clone().with_orientation(qr).unwrap();
        let c0 = model_tensor(&m0, &q);
        let c = model_tensor(&m, &q);
        let pred = rotate(&c0, &qr);
        assert!((c - pred).abs().max() < 1e-4 * c0[(0, 0)], "{}", (c - pred).abs().max());
    }

    #[test]
    fn appendix_d_kernels_agree_with_the_tensor_and_bound_c12_minus_c44() {
        let q = SphereQuadrature::new(128);
        for fam in [Family::ZGt1, Family::ZLt1] {
            let m = StiffnessModel::new(fam, 3.0, 0.4, 0.3, 1.0).unwrap();
            let r = analytic(&m, &q).unwrap();
            let (z, d) = appendix_d(&m, &q);
            assert!((z - r.zener).abs() < 1e-4, "{z} vs {}", r.zener);
            assert!((d - (r.c12_c11 - r.c44_c11)).abs() < 1e-4, "{d} vs {}", r.c12_c11 - r.c44_c11);
            assert!(d < 0.0);
        }
        // ζ_s ≤ 0 in every direction
        for i in 0..50 {
            for j in 0..100 {
                let k = kernels(i as f64 * 0.0641, j as f64 * 0.0633);
                assert!(k[5] <= 1e-15);
            }
        }
    }

    #[test]
    fn table10_analytic_columns_reproduced() {
        use super::TABLE10;
        // Seed Table 10: eight Z<1 sets on the DEM contour C12/C11 = 0.20,
        // C44/C11 = 0.35, with the analytic model's deviation Δ12, Δ44 in the last two
        // columns. Our mean-field model reproduces 0.20 + Δ12 and 0.35 + Δ44 to a few
        // 10⁻³ (the table's deviations are thus model − DEM, despite the header).
        let q = SphereQuadrature::new(ACCURATE_N);
        let mut worst: f64 = 0.0;
        for (an, as_, ak, d12, d44) in TABLE10 {
            let m = StiffnessModel::new(Family::ZLt1, an, as_, ak, 1.0).unwrap();
            let r = analytic(&m, &q).unwrap();
            let e12 = (r.c12_c11 - (0.20 + d12)).abs();
            let e44 = (r.c44_c11 - (0.35 + d44)).abs();
            worst = worst.max(e12).max(e44);
            assert!(e12 < 0.005 && e44 < 0.005, "set ({an},{as_},{ak}): {:.4} {:.4}", r.c12_c11, r.c44_c11);
        }
        assert!(worst > 0.0);
    }
}
