//! Orientation-dependent bond stiffness functions with cubic symmetry (seed section
//! 2.2.5.3.1, Eq. 26–36, and Appendix D's ⟨110⟩ extension).
//!
//! # Spheroid envelopes
//!
//! A spheroid of aspect ratio `a` (major to minor axis) and *constant volume* about a
//! unit axis **e** has the radius, in direction **n** with cos ψ = **n**·**e**,
//!
//! ```text
//! r(n; e, a) = a^{2/3} / sqrt(cos²ψ + a² sin²ψ)                         (Eq. 29–35)
//! ```
//!
//! (a > 1: prolate along **e**; a < 1: oblate; a = 1: the unit sphere). The envelope
//! of a set of spheroids is `r_m(n, a) = max_i r(n; e_i, a)` (Eq. 28). Three sets:
//! ⟨100⟩ (3 axes, Eq. 29–31), ⟨111⟩ (4 axes, Eq. 32–35), ⟨110⟩ (6 axes, Appendix D).
//!
//! # The two model families
//!
//! With `k0` the stiffness magnitude (per unit bond area, Pa/m, Eq. 27) and
//! `a_k = k_s/k_n` the ratio of shear to normal stiffness magnitudes:
//!
//! | family | k_n(n) | k_s(n) |
//! |---|---|---|
//! | Z > 1 | k0 · r⟨111⟩(n, a_n) | a_k k0 · r⟨100⟩(n, a_s) |
//! | Z < 1 | k0 · r⟨100⟩(n, a_n) | a_k k0 · r⟨111⟩(n, a_s) |
//!
//! and with the ⟨110⟩ extension of weight w (Appendix D: w = 0.5)
//! k_n = k0 (r_N(n, a_n) + w r⟨110⟩(n, a_n)), k_s = a_k k0 (r_S(n, a_s) − w r⟨110⟩(n, a_s)).
//!
//! (The seed writes a_k = k_n/k_s in the text but tabulates values below one for
//! a_k in Table 10 and k_n/k_s from 1 to 5000 in Table 8; we use a_k = k_s/k_n ≤ 1.)
//!
//! The functions are evaluated in *crystal axes*: a bond direction **n** in the
//! assembly frame becomes **n_c** = Rᵀ**n** where the columns of `R` are the crystal
//! axes expressed in the assembly frame ([`StiffnessModel::orientation`]).
//!
//! # Log-normalised parameters (Eq. 36)
//!
//! α = (log a − log a_min)/(log a_max − log a_min), with the seed's ranges a_n, a_s ∈
//! [0.022, 5] and a_k ∈ [0.005, 1] ([`AlphaBox::seed`]).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A family of spheroid axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axes {
    /// Three ⟨100⟩ axes.
    A100,
    /// Four ⟨111⟩ axes.
    A111,
    /// Six ⟨110⟩ axes.
    A110,
}

const S3: f64 = 0.577_350_269_189_625_8; // 1/√3
const S2: f64 = std::f64::consts::FRAC_1_SQRT_2;

impl Axes {
    /// The unit axes (one of each ± pair).
    pub fn axes(self) -> &'static [[f64; 3]] {
        const A100: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        const A111: [[f64; 3]; 4] = [[S3, -S3, S3], [S3, S3, -S3], [-S3, S3, S3], [S3, S3, S3]];
        const A110: [[f64; 3]; 6] = [
            [S2, S2, 0.0],
            [S2, -S2, 0.0],
            [S2, 0.0, S2],
            [S2, 0.0, -S2],
            [0.0, S2, S2],
            [0.0, S2, -S2],
        ];
        match self {
            Axes::A100 => &A100,
            Axes::A111 => &A111,
            Axes::A110 => &A110,
        }
    }
}

/// Radius of the constant-volume spheroid of aspect `a` about unit axis `e` in unit
/// direction `n` (Eq. 29–35).
#[inline]
pub fn spheroid_radius(n: &Vector3<f64>, e: &[f64; 3], a: f64) -> f64 {
    let c = n.x * e[0] + n.y * e[1] + n.z * e[2];
    let c2 = (c * c).min(1.0);
    let s2 = 1.0 - c2;
    a.powf(2.0 / 3.0) / (c2 + a * a * s2).sqrt()
}

/// Envelope r_m(n, a) = max over the spheroids of `axes` (Eq. 28).
#[inline]
pub fn envelope(n: &Vector3<f64>, axes: Axes, a: f64) -> f64 {
    let a23 = a.powf(2.0 / 3.0);
    let a2 = a * a;
    let mut best_den = f64::INFINITY;
    for e in axes.axes() {
        let c = n.x * e[0] + n.y * e[1] + n.z * e[2];
        let c2 = (c * c).min(1.0);
        let den = c2 + a2 * (1.0 - c2);
        if den < best_den {
            best_den = den;
        }
    }
    a23 / best_den.sqrt()
}

/// Which spheroid systems carry normal and shear stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Family {
    /// Z > 1: normal stiffness from ⟨111⟩ spheroids, shear from ⟨100⟩.
    #[serde(rename = "z-gt-1")]
    ZGt1,
    /// Z < 1: normal stiffness from ⟨100⟩ spheroids, shear from ⟨111⟩.
    #[serde(rename = "z-lt-1")]
    ZLt1,
}

impl Family {
    /// Parse `z-gt-1` / `z-lt-1`.
    pub fn parse(s: &str) -> Result<Family> {
        match crate::names::resolve("family", s, &["z-gt-1", "zgt1", "Z>1", "z-lt-1", "zlt1", "Z<1"]).unwrap_or(s) {
            "z-gt-1" | "zgt1" | "Z>1" => Ok(Family::ZGt1),
            "z-lt-1" | "zlt1" | "Z<1" => Ok(Family::ZLt1),
            _ => Err(Error::invalid("family", format!("`{s}`: expected `z-gt-1` or `z-lt-1`"))),
        }
    }
    /// Canonical name.
    pub fn name(self) -> &'static str {
        match self {
            Family::ZGt1 => "z-gt-1",
            Family::ZLt1 => "z-lt-1",
        }
    }
    /// (normal axes, shear axes).
    pub fn axes(self) -> (Axes, Axes) {
        match self {
            Family::ZGt1 => (Axes::A111, Axes::A100),
            Family::ZLt1 => (Axes::A100, Axes::A111),
        }
    }
}

/// A complete cubic bond-stiffness model: family, shape parameters, magnitude and
/// crystal orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessModel {
    /// Spheroid family.
    pub family: Family,
    /// Aspect ratio of the normal-stiffness spheroids.
    pub a_n: f64,
    /// Aspect ratio of the shear-stiffness spheroids.
    pub a_s: f64,
    /// Ratio of shear to normal stiffness magnitude k_s/k_n.
    pub a_k: f64,
    /// Normal stiffness magnitude k0 per unit bond area, Pa/m.
    pub k0_pa_per_m: f64,
    /// Weight w of the ⟨110⟩ extension (0: the seed's basic model; Appendix D: 0.5).
    pub w110: f64,
    /// Crystal axes as columns in the assembly frame (identity: crystal = assembly).
    pub orientation: Matrix3<f64>,
}

impl StiffnessModel {
    /// The basic (no ⟨110⟩ term) model with the crystal aligned to the assembly.
    pub fn new(family: Family, a_n: f64, a_s: f64, a_k: f64, k0_pa_per_m: f64) -> Result<Self> {
        let m = Self { family, a_n, a_s, a_k, k0_pa_per_m, w110: 0.0, orientation: Matrix3::identity() };
        m.validate()?;
        Ok(m)
    }

    /// With the ⟨110⟩ extension of weight `w`.
    pub fn with_110(mut self, w: f64) -> Result<Self> {
        self.w110 = w;
        self.validate()?;
        Ok(self)
    }

    /// With the ⟨110⟩ extension of weight `w`, *without* the positivity check of the
    /// shear stiffness: only for mean-field exploration of the seed's Appendix C
    /// domain (a DEM with negative bond stiffness is unstable).
    pub fn with_110_unchecked(mut self, w: f64) -> Self {
        self.w110 = w;
        self
    }

    /// With crystal axes `r` (columns, in the assembly frame; must be a rotation).
    pub fn with_orientation(mut self, r: Matrix3<f64>) -> Result<Self> {
        check_rotation(&r)?;
        self.orientation = r;
        Ok(self)
    }

    /// Check the parameters: a ∈ [0.01, 100], a_k ∈ [1e-4, 1], k0 > 0, w ∈ [0, 1),
    /// and shear stiffness positive in every direction.
    pub fn validate(&self) -> Result<()> {
        for (name, a) in [("a_n", self.a_n), ("a_s", self.a_s)] {
            if !(a.is_finite() && (0.01..=100.0).contains(&a)) {
                return Err(Error::invalid(name, format!("{a}: expected 0.01 ≤ a ≤ 100")));
            }
        }
        if !(self.a_k.is_finite() && (1e-4..=1.0).contains(&self.a_k)) {
            return Err(Error::invalid("a_k", format!("{}: expected 1e-4 ≤ k_s/k_n ≤ 1", self.a_k)));
        }
        if !(self.k0_pa_per_m.is_finite() && self.k0_pa_per_m > 0.0) {
            return Err(Error::invalid("k0", format!("{}: expected a positive stiffness in Pa/m", self.k0_pa_per_m)));
        }
        if !(self.w110.is_finite() && (0.0..1.0).contains(&self.w110)) {
            return Err(Error::invalid("w110", format!("{}: expected 0 ≤ w < 1", self.w110)));
        }
        if self.w110 > 0.0 {
            // k_s = r_S − w r⟨110⟩ must stay positive: check its minimum on a fine grid
            // of the fundamental triangle (enough: both envelopes are smooth between kinks).
            let (_, sa) = self.family.axes();
            let mut min_ks = f64::INFINITY;
            let m = 60;
            for i in 0..=m {
                for j in 0..=i {
                    // directions in the fundamental triangle [001]–[101]–[111]
                    let t = i as f64 / m as f64; // 0 → [001], 1 → edge [101]–[111]
                    let u = if i == 0 { 0.0 } else { j as f64 / i as f64 };
                    let n = Vector3::new(t, t * u, 1.0).normalize();
                    let ks = envelope(&n, sa, self.a_s) - self.w110 * envelope(&n, Axes::A110, self.a_s);
                    min_ks = min_ks.min(ks);
                }
            }
            if min_ks <= 0.0 {
                return Err(Error::invalid(
                    "w110",
                    format!("with a_s = {} and w = {} the shear stiffness becomes non-positive (min {min_ks:.3e}·k_s)", self.a_s, self.w110),
                ));
            }
        }
        Ok(())
    }

    /// Direction `n` (unit, assembly frame) expressed in crystal axes.
    #[inline]
    pub fn to_crystal(&self, n: &Vector3<f64>) -> Vector3<f64> {
        self.orientation.transpose() * n
    }

    /// Dimensionless (k_n/k0, k_s/k0) for a unit direction given in crystal axes.
    #[inline]
    pub fn shape_crystal(&self, nc: &Vector3<f64>) -> (f64, f64) {
        let (na, sa) = self.family.axes();
        let mut kn = envelope(nc, na, self.a_n);
        let mut ks = envelope(nc, sa, self.a_s);
        if self.w110 > 0.0 {
            kn += self.w110 * envelope(nc, Axes::A110, self.a_n);
            ks -= self.w110 * envelope(nc, Axes::A110, self.a_s);
        }
        (kn, self.a_k * ks)
    }

    /// (k_n, k_s) per unit area (Pa/m) for a bond with initial unit direction `n0`
    /// in the assembly frame (Eq. 26–28).
    #[inline]
    pub fn kn_ks(&self, n0: &Vector3<f64>) -> (f64, f64) {
        let (kn, ks) = self.shape_crystal(&self.to_crystal(n0));
        (self.k0_pa_per_m * kn, self.k0_pa_per_m * ks)
    }

    /// Log-normalised parameters (Eq. 36) in the box `b`.
    pub fn alpha(&self, b: &AlphaBox) -> [f64; 3] {
        b.to_alpha([self.a_n, self.a_s, self.a_k])
    }
}

/// Ranges of (a_n, a_s, a_k) that define the log-normalised α (Eq. 36).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AlphaBox {
    /// (min, max) of a_n.
    pub a_n: (f64, f64),
    /// (min, max) of a_s.
    pub a_s: (f64, f64),
    /// (min, max) of a_k.
    pub a_k: (f64, f64),
}

impl AlphaBox {
    /// The seed's ranges (section 2.2.5.3.1): a_n, a_s ∈ [0.022, 5], a_k ∈ [0.005, 1].
    pub fn seed() -> Self {
        Self { a_n: (0.022, 5.0), a_s: (0.022, 5.0), a_k: (0.005, 1.0) }
    }
    fn norm(x: f64, (lo, hi): (f64, f64)) -> f64 {
        (x.ln() - lo.ln()) / (hi.ln() - lo.ln())
    }
    fn denorm(al: f64, (lo, hi): (f64, f64)) -> f64 {
        (lo.ln() + al * (hi.ln() - lo.ln())).exp()
    }
    /// α of Eq. 36 for (a_n, a_s, a_k).
    pub fn to_alpha(&self, a: [f64; 3]) -> [f64; 3] {
        [Self::norm(a[0], self.a_n), Self::norm(a[1], self.a_s), Self::norm(a[2], self.a_k)]
    }
    /// (a_n, a_s, a_k) for α.
    pub fn from_alpha(&self, al: [f64; 3]) -> [f64; 3] {
        [Self::denorm(al[0], self.a_n), Self::denorm(al[1], self.a_s), Self::denorm(al[2], self.a_k)]
    }
}

/// Refuse a matrix that is not a proper rotation (RᵀR = I, det R = 1, to 1e-6).
pub fn check_rotation(r: &Matrix3<f64>) -> Result<()> {
    let e = (r.transpose() * r - Matrix3::identity()).abs().max();
    let d = r.determinant();
    if !(e < 1e-6 && (d - 1.0).abs() < 1e-6) {
        return Err(Error::invalid("orientation", format!("not a rotation: |RᵀR − I| = {e:.2e}, det = {d:.6}")));
    }
    Ok(())
}

/// Rotation from angles (rad) about x, then y, then z: R = R_z(γ) R_y(β) R_x(α).
pub fn rotation_xyz(ax: f64, ay: f64, az: f64) -> Matrix3<f64> {
    let (sx, cx) = ax.sin_cos();
    let (sy, cy) = ay.sin_cos();
    let (sz, cz) = az.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cx, -sx, 0.0, sx, cx);
    let ry = Matrix3::new(cy, 0.0, sy, 0.0, 1.0, 0.0, -sy, 0.0, cy);
    let rz = Matrix3::new(cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// The seed's rotation matrix of Eq. 51 (rows as printed, 4 decimals), re-orthonormalised.
pub fn seed_rotation_eq51() -> Matrix3<f64> {
    let m = Matrix3::new(-0.3062, -0.9186, 0.2500, 0.8839, -0.1768, 0.4330, -0.3536, 0.3536, 0.8660);
    // nearest rotation by polar decomposition (SVD)
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u.unwrap_or_else(Matrix3::identity), svd.v_t.unwrap_or_else(Matrix3::identity));
    u * vt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rand_dirs(n: usize) -> Vec<Vector3<f64>> {
        use rand::{Rng, SeedableRng};
        let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        (0..n)
            .map(|_| {
                let z: f64 = r.gen_range(-1.0..1.0);
                let p: f64 = r.gen_range(0.0..std::f64::consts::TAU);
                let s = (1.0 - z * z).sqrt();
                Vector3::new(s * p.cos(), s * p.sin(), z)
            })
            .collect()
    }

    #[test]
    fn eq32_matches_the_general_spheroid_formula() {
        // Eq. 32 written out, against r(n; e, a) with e = [1,-1,1]/√3.
        for n in rand_dirs(50) {
            let a: f64 = 2.7;
            let (x, y, z) = (n.x, n.y, n.z);
            let eq32 = a.powf(2.0 / 3.0)
                / ((1.0 / 3.0) * ((x - y + z).powi(2) + 2.0 * (x * x + x * y + y * y - x * z + y * z + z * z) * a * a)).sqrt();
            let r = spheroid_radius(&n, &Axes::A111.axes()[0], a);
            assert!((eq32 - r).abs() < 1e-12 * r, "{eq32} vs {r}");
        }
    }

    #[test]
    fn spheroid_has_constant_volume() {
        // Volume of r(ψ): (2π/3)∫ r³ sin ψ dψ = 4π/3 for any a.
        for a in [0.05f64, 0.3, 1.0, 4.0, 30.0] {
            let m = 400_000;
            let mut v = 0.0;
            for i in 0..m {
                let c = -1.0 + (i as f64 + 0.5) * 2.0 / m as f64;
                let r: f64 = a.powf(2.0 / 3.0) / (c * c + a * a * (1.0 - c * c)).sqrt();
                v += r.powi(3) * 2.0 / m as f64;
            }
            v *= 2.0 * std::f64::consts::PI / 3.0;
            assert!((v - 4.0 * std::f64::consts::PI / 3.0).abs() < 1e-4, "a={a}: V={v}");
        }
    }

    #[test]
    fn envelopes_have_cubic_symmetry() {
        // Invariant under the 3-fold [111] rotation (Eq. B.21) and the mirror x → −x.
        let l = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        for n in rand_dirs(200) {
            for ax in [Axes::A100, Axes::A111, Axes::A110] {
                let r0 = envelope(&n, ax, 3.3);
                let r1 = envelope(&(l * n), ax, 3.3);
                let r2 = envelope(&Vector3::new(-n.x, n.y, n.z), ax, 3.3);
                let r3 = envelope(&Vector3::new(n.y, n.x, n.z), ax, 3.3);
                assert!((r0 - r1).abs() < 1e-12 && (r0 - r2).abs() < 1e-12 && (r0 - r3).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn maxima_along_the_spheroid_axes() {
        let m = StiffnessModel::new(Family::ZGt1, 4.31, 10.0, 0.355, 1e13).unwrap();
        let (kn111, _) = m.shape_crystal(&Vector3::new(1.0, 1.0, 1.0).normalize());
        let (kn100, ks100) = m.shape_crystal(&Vector3::x());
        let (_, ks111) = m.shape_crystal(&Vector3::new(1.0, 1.0, 1.0).normalize());
        assert!((kn111 - 4.31f64.powf(2.0 / 3.0)).abs() < 1e-12);
        assert!(kn111 > kn100 && ks100 > ks111);
        assert!((ks100 - 0.355 * 10f64.powf(2.0 / 3.0)).abs() < 1e-12);
    }

    #[test]
    fn rotated_model_evaluates_in_crystal_axes() {
        let r = rotation_xyz(0.3, -0.7, 1.1);
        let m0 = StiffnessModel::new(Family::ZLt1, 0.3, 2.0, 0.2, 1.0).unwrap();
        let m = m0.clone().with_orientation(r).unwrap();
        for n in rand_dirs(20) {
            // a bond along R·n in the assembly is along n in the crystal
            let (a, b) = m.kn_ks(&(r * n));
            let (c, d) = m0.kn_ks(&n);
            assert!((a - c).abs() < 1e-12 && (b - d).abs() < 1e-12);
        }
        assert!(StiffnessModel::new(Family::ZLt1, 1.0, 1.0, 0.5, 1.0)
            .unwrap()
            .with_orientation(Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0))
            .is_err());
    }

    #[test]
    fn alpha_roundtrip_and_isotropy_point() {
        let b = AlphaBox::seed();
        let al = b.to_alpha([1.0, 1.0, 0.3]);
        // the seed quotes α ≈ 0.703 for a = 1
        assert!((al[0] - 0.7026).abs() < 1e-3, "{al:?}");
        let a = b.from_alpha(al);
        assert!((a[2] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn extreme_parameters_are_refused_with_a_reason() {
        assert!(StiffnessModel::new(Family::ZGt1, 0.001, 1.0, 0.3, 1.0).unwrap_err().to_string().contains("a_n"));
        assert!(StiffnessModel::new(Family::ZGt1, 1.0, 1.0, 2.0, 1.0).unwrap_err().to_string().contains("a_k"));
        assert!(StiffnessModel::new(Family::ZGt1, 1.0, 1.0, 0.5, f64::NAN).is_err());
        // ⟨110⟩ subtraction that makes the shear stiffness negative is refused
        let m = StiffnessModel::new(Family::ZGt1, 1.0, 0.02, 0.5, 1.0).unwrap();
        assert!(m.clone().with_110(0.5).is_err() || m.with_110(0.99).is_err());
        assert!(StiffnessModel::new(Family::ZGt1, 1.0, 1.0, 0.5, 1.0).unwrap().with_110(0.5).is_ok());
    }

    #[test]
    fn seed_rotation_is_60_30_45() {
        let r = seed_rotation_eq51();
        check_rotation(&r).unwrap();
        let m = Matrix3::new(-0.3062, -0.9186, 0.2500, 0.8839, -0.1768, 0.4330, -0.3536, 0.3536, 0.8660);
        assert!((r - m).abs().max() < 2e-4);
    }
}
