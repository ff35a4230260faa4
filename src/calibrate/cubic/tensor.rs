//! The full stiffness tensor from six strain paths (seed section 2.2.5.3.5, Eq. 37–50).
//!
//! # Strain paths
//!
//! Grip elements move with v = γ̇ L̂·(x − x_c). The six paths (Eq. 37–42) are three
//! uniaxial compressions, L̂ = −e_k e_kᵀ (k = x, y, z), and three pure shears,
//! L̂ = e_j e_kᵀ + e_k e_jᵀ for (j,k) = (y,z), (x,z), (x,y). The quick combined path
//! (Eq. 48) is v = γ̇ (z_c, y_c/2, x_c): compression-free stretching along y at rate
//! γ̇/2 with simultaneous shear in xz.
//!
//! # Slopes and the 21-constant system
//!
//! For each path k the measured stresses and strains are fitted linearly in time,
//! σ_i^(k) = a_i^(k) t, ε_j^(k) = b_j^(k) t (Eq. 43–44; we fit an intercept as well
//! and discard an initial transient, so that the start-up of the quasi-static
//! response does not bias the slope). Then a_i^(k) = C_ij b_j^(k) (Eq. 46, 36
//! equations). Adding conjugate equations, a_i^(k) + a_k^(i) = C_ij b_j^(k) + C_kj b_j^(i)
//! for i ≤ k (Eq. 47), gives 21 equations in the 21 independent C_ij (C symmetric),
//! solved by least squares (faer, column-pivoted QR; the seed used GMRES). The
//! residual of all 36 equations of Eq. 46 is reported relative to |a|.
//!
//! # Combined deformation (Eq. 48)
//!
//! Once cubic symmetry is established, one path suffices: with the cubic form of
//! Eq. 21, σ = C(C11, C12, C44) γ is linear in the three constants, six equations in
//! three unknowns solved by least squares from the slopes of one run.

use faer::prelude::*;
use faer::Mat;
use nalgebra::{Matrix3, Matrix6, Vector6};
use serde::{Deserialize, Serialize};

use super::voigt::{Uncertainty, PAIRS};
use crate::dem::anisotropy::Cubic;
use crate::error::{Error, Result};

/// A deformation path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Path {
    /// One of the six paths of Eq. 37–42 (0..6: εxx, εyy, εzz compressions, yz, xz, xy shears).
    Six(usize),
    /// The combined path of Eq. 48.
    Combined,
}

impl Path {
    /// Velocity gradient per unit rate γ̇ (v = γ̇ L̂ x).
    pub fn gradient(self) -> Matrix3<f64> {
        let mut l = Matrix3::zeros();
        match self {
            Path::Six(k) if k < 3 => l[(k, k)] = -1.0,
            Path::Six(k) => {
                let (i, j) = PAIRS[k.min(5)];
                l[(i, j)] = 1.0;
                l[(j, i)] = 1.0;
            }
            Path::Combined => {
                l[(0, 2)] = 1.0;
                l[(1, 1)] = 0.5;
                l[(2, 0)] = 1.0;
            }
        }
        l
    }
    /// Name for tables.
    pub fn name(self) -> String {
        match self {
            Path::Six(k) => format!("eps{}", k + 1),
            Path::Combined => "combined".into(),
        }
    }
}

/// Time series of one deformation: times (s), Voigt stresses (Pa) and Voigt strains.
#[derive(Debug, Clone, Default)]
pub struct Record {
    /// Times, s.
    pub t: Vec<f64>,
    /// Stresses (Voigt), Pa.
    pub stress: Vec<Vector6<f64>>,
    /// Strains (Voigt, engineering shears).
    pub strain: Vec<Vector6<f64>>,
}

/// Slope (and intercept) of y against t by least squares.
pub fn slope(t: &[f64], y: &[f64]) -> Result<(f64, f64)> {
    let n = t.len();
    if n < 2 || y.len() != n {
        return Err(Error::numerical("slope fit", format!("need ≥ 2 matching samples, have {n} and {}", y.len())));
    }
    let tm = t.iter().sum::<f64>() / n as f64;
    let ym = y.iter().sum::<f64>() / n as f64;
    let (mut stt, mut sty) = (0.0, 0.0);
    for (a, b) in t.iter().zip(y) {
        stt += (a - tm) * (a - tm);
        sty += (a - tm) * (b - ym);
    }
    if !(stt > 0.0) {
        return Err(Error::numerical("slope fit", "all samples at the same time"));
    }
    let s = sty / stt;
    let r = (s, ym - s * tm);
    if !(r.0.is_finite() && r.1.is_finite()) {
        return Err(Error::numerical("slope fit", "non-finite slope"));
    }
    Ok(r)
}

impl Record {
    /// Slopes (a, b) of stress and strain against time (Eq. 43–44) over the samples
    /// after the first `skip` fraction of the run.
    pub fn slopes(&self, skip: f64) -> Result<(Vector6<f64>, Vector6<f64>)> {
        let n = self.t.len();
        let i0 = ((n as f64) * skip.clamp(0.0, 0.9)) as usize;
        let t = &self.t[i0..];
        let mut a = Vector6::zeros();
        let mut b = Vector6::zeros();
        for c in 0..6 {
            let ys: Vec<f64> = self.stress[i0..].iter().map(|v| v[c]).collect();
            let ye: Vec<f64> = self.strain[i0..].iter().map(|v| v[c]).collect();
            a[c] = slope(t, &ys)?.0;
            b[c] = slope(t, &ye)?.0;
        }
        Ok((a, b))
    }
}

/// Index of the upper-triangle unknown C_ij (i ≤ j) among the 21:
/// Σ_{r<i} (6 − r) + (j − i).
fn unknown(i: usize, j: usize) -> usize {
    let (i, j) = (i.min(j), i.max(j));
    (0..i).map(|r| 6 - r).sum::<usize>() + (j - i)
}

/// Result of the 21-constant fit.
#[derive(Debug, Clone)]
pub struct TensorFit {
    /// The symmetric stiffness tensor, Pa.
    pub c: Matrix6<f64>,
    /// |a − C b| / |a| over the 36 equations of Eq. 46.
    pub residual_rel: f64,
    /// Ratio of largest to smallest singular value of the 21×21 system.
    pub condition: f64,
    /// Uncertainty metrics (Pa).
    pub uncertainty: Uncertainty,
    /// Cubic symmetrisation (Eq. 50), Pa.
    pub cubic: Cubic,
}

/// Solve Eq. 47 for the 21 C_ij from the slopes: `a[k]`, `b[k]` are the stress and
/// strain slopes of path k.
pub fn solve21(a: &[Vector6<f64>; 6], b: &[Vector6<f64>; 6]) -> Result<TensorFit> {
    let mut m = Mat::<f64>::zeros(21, 21);
    let mut rhs = Mat::<f64>::zeros(21, 1);
    let mut row = 0;
    for i in 0..6 {
        for k in i..6 {
            rhs.write(row, 0, a[k][i] + a[i][k]);
            for j in 0..6 {
                let u1 = unknown(i, j);
                m.write(row, u1, m.read(row, u1) + b[k][j]);
                let u2 = unknown(k, j);
                m.write(row, u2, m.read(row, u2) + b[i][j]);
            }
            row += 1;
        }
    }
    if a.iter().chain(b.iter()).any(|v| v.iter().any(|x| !x.is_finite())) {
        return Err(Error::numerical("stiffness tensor", "non-finite stress or strain slope"));
    }
    let sv = m.singular_values();
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let smin = sv.iter().copied().fold(f64::INFINITY, f64::min);
    let condition = if smin > 0.0 { smax / smin } else { f64::INFINITY };
    if !(condition < 1e10) {
        return Err(Error::numerical(
            "stiffness tensor (Eq. 47)",
            format!("strain slopes give a singular system (condition {condition:.2e}): are the six paths independent?"),
        ));
    }
    let x = m.col_piv_qr().solve_lstsq(&rhs);
    let mut c = Matrix6::zeros();
    for i in 0..6 {
        for j in i..6 {
            let v = x.read(unknown(i, j), 0);
            c[(i, j)] = v;
            c[(j, i)] = v;
        }
    }
    if c.iter().any(|v| !v.is_finite()) {
        return Err(Error::numerical("stiffness tensor (Eq. 47)", "non-finite solution"));
    }
    let (mut rr, mut aa) = (0.0, 0.0);
    for k in 0..6 {
        let r = a[k] - c * b[k];
        rr += r.norm_squared();
        aa += a[k].norm_squared();
    }
    let residual_rel = if aa > 0.0 { (rr / aa).sqrt() } else { f64::INFINITY };
    Ok(TensorFit { c, residual_rel, condition, uncertainty: Uncertainty::of(&c), cubic: Cubic::symmetrise(&c) })
}

/// Cubic constants from one combined run's slopes (Eq. 48), by least squares on the
/// six equations σ_α = C_αβ(C11, C12, C44) γ_β. Returns the constants and the
/// relative residual.
pub fn solve_combined(a: &Vector6<f64>, b: &Vector6<f64>) -> Result<(Cubic, f64)> {
    // σ1 = C11 b1 + C12 (b2 + b3), σ2 = C11 b2 + C12 (b1 + b3), σ3 = ..., σ4 = C44 b4, ...
    let mut m = Mat::<f64>::zeros(6, 3);
    let mut rhs = Mat::<f64>::zeros(6, 1);
    for i in 0..3 {
        m.write(i, 0, b[i]);
        m.write(i, 1, (0..3).filter(|&j| j != i).map(|j| b[j]).sum());
        m.write(i + 3, 2, b[i + 3]);
    }
    for i in 0..6 {
        rhs.write(i, 0, a[i]);
    }
    let sv = m.singular_values();
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let smin = sv.iter().copied().fold(f64::INFINITY, f64::min);
    if !(smin > 1e-8 * smax) {
        return Err(Error::numerical(
            "combined deformation (Eq. 48)",
            "strain slopes do not determine C11, C12 and C44 (need a normal strain and a shear strain)",
        ));
    }
    let x = m.col_piv_qr().solve_lstsq(&rhs);
    let cub = Cubic { c11: x.read(0, 0), c12: x.read(1, 0), c44: x.read(2, 0) };
    let pred = cub.matrix() * b;
    let res = (a - pred).norm() / a.norm().max(f64::MIN_POSITIVE);
    if ![cub.c11, cub.c12, cub.c44].iter().all(|v| v.is_finite()) {
        return Err(Error::numerical("combined deformation (Eq. 48)", "non-finite constants"));
    }
    Ok((cub, res))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn unknown_indices_cover_the_upper_triangle() {
        let mut seen = vec![false; 21];
        for i in 0..6 {
            for j in i..6 {
                let u = unknown(i, j);
                assert!(u < 21 && !seen[u], "({i},{j}) → {u}");
                seen[u] = true;
                assert_eq!(unknown(j, i), u);
            }
        }
        assert!(seen.iter().all(|&s| s));
    }

    /// Synthetic runs: strain follows the path's gradient plus small lateral
    /// strains (as grips fixed only on the boundary give), stress = C·strain + noise.
    fn synthetic(c: &Matrix6<f64>, noise: f64, seed: u64) -> [Record; 6] {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        std::array::from_fn(|k| {
            let l = Path::Six(k).gradient();
            let e = 0.5 * (l + l.transpose());
            let mut g = super::super::voigt::strain_to_voigt(&e);
            for x in g.iter_mut() {
                *x += rng.gen_range(-0.02..0.02);
            }
            let mut r = Record::default();
            let rate = 0.2;
            for s in 0..50 {
                let t = s as f64 * 1e-4;
                let strain = g * rate * t;
                let mut stress = c * strain;
                for x in stress.iter_mut() {
                    *x += noise * rng.gen_range(-1.0..1.0);
                }
                r.t.push(t);
                r.stress.push(stress);
                r.strain.push(strain);
            }
            r
        })
    }

    #[test]
    fn known_tensor_recovered_from_six_synthetic_paths() {
        let mut c = Cubic { c11: 76.0e9, c12: 30.6e9, c44: 28.6e9 }.matrix();
        c[(0, 4)] = 0.3e9;
        c[(4, 0)] = 0.3e9;
        let recs = synthetic(&c, 0.0, 1);
        let mut a = [Vector6::zeros(); 6];
        let mut b = [Vector6::zeros(); 6];
        for k in 0..6 {
            (a[k], b[k]) = recs[k].slopes(0.1).unwrap();
        }
        let fit = solve21(&a, &b).unwrap();
        assert!((fit.c - c).abs().max() < 1e-3 * 76e9 * 1e-6, "{}", fit.c / 1e9);
        assert!(fit.residual_rel < 1e-10);
        assert!((fit.uncertainty.zero_terms_max - 0.3e9).abs() < 1e3);
    }

    #[test]
    fn noisy_paths_give_residual_and_uncertainty_of_the_noise_size() {
        let c = Cubic { c11: 76.0e9, c12: 30.6e9, c44: 28.6e9 }.matrix();
        let recs = synthetic(&c, 2e4, 3); // stress noise ±20 kPa at stresses of ~1.5 MPa
        let mut a = [Vector6::zeros(); 6];
        let mut b = [Vector6::zeros(); 6];
        for k in 0..6 {
            (a[k], b[k]) = recs[k].slopes(0.0).unwrap();
        }
        let fit = solve21(&a, &b).unwrap();
        let u = fit.uncertainty;
        assert!(u.max() > 0.0 && u.max() < 2e9, "{u:?}");
        assert!(fit.residual_rel > 0.0 && fit.residual_rel < 0.05);
        assert!((fit.cubic.c11 - 76e9).abs() < 2e9);
    }

    #[test]
    fn identical_paths_are_a_singular_system() {
        let a = [Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0); 6];
        let b = [Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0); 6];
        assert!(solve21(&a, &b).unwrap_err().to_string().contains("singular"));
    }

    #[test]
    fn combined_path_recovers_cubic_constants() {
        let cub = Cubic { c11: 246.5e9, c12: 147.3e9, c44: 124.7e9 };
        let l = Path::Combined.gradient();
        let g = super::super::voigt::strain_to_voigt(&(0.5 * (l + l.transpose())));
        // the grips give ε_yy = γ̇/2 and γ_xz = 2γ̇; lateral normal strains free (small)
        let b = g + Vector6::new(-0.1, 0.0, -0.12, 0.0, 0.0, 0.0);
        let a = cub.matrix() * b;
        let (c, res) = solve_combined(&a, &b).unwrap();
        assert!((c.c11 - cub.c11).abs() < 1e-3 && (c.c12 - cub.c12).abs() < 1e-3 && (c.c44 - cub.c44).abs() < 1e-3);
        assert!(res < 1e-12);
        // without a shear component C44 is undetermined
        let b2 = Vector6::new(0.0, 0.5, 0.0, 0.0, 0.0, 0.0);
        assert!(solve_combined(&(cub.matrix() * b2), &b2).is_err());
    }

    #[test]
    fn path_gradients_match_eq37_to_eq48() {
        let g = Path::Six(0).gradient();
        assert_eq!(g[(0, 0)], -1.0);
        let g = Path::Six(3).gradient(); // u = γ̇ [0, z, y]
        assert_eq!((g[(1, 2)], g[(2, 1)], g[(0, 0)]), (1.0, 1.0, 0.0));
        let g = Path::Combined.gradient(); // u = γ̇ [z, y/2, x]
        assert_eq!((g[(0, 2)], g[(1, 1)], g[(2, 0)]), (1.0, 0.5, 1.0));
    }
}
