//! The imposed approach (seed section 2.2.5.2, Eq. 22–25): every bond carries a full
//! 3×3 translational stiffness in its own frame so that a single bond already
//! responds like the cubic crystal under plane strain.
//!
//! For a bond of initial direction (θ, φ) in crystal axes the frame is (Eq. 22)
//!
//! ```text
//! v_n = (sin θ cos φ, sin θ sin φ, cos θ)
//! v_p = (−cos θ cos φ, −cos θ sin φ, sin θ)
//! v_e = (sin φ, −cos φ, 0)
//! ```
//!
//! and the stiffness in that frame is K = ½ π R_c C11* [[A, F, E], [F, B, D], [E, D, C]]
//! (Eq. 23) with A…F of Eq. 24, α = 2C44*/(C11* − C12*), β = C44*/C11* (Eq. 25); for
//! α = 1 it reduces to ½πR_c·diag(C11*, C44*, C44*). Per unit bond area (A = πR_c²)
//! the matrix is K/A = C11*/(2R_c)·[…] in Pa/m.
//!
//! **What the matrix is, and a correction to Eq. 24.** [[A, F, E], [F, B, D], [E, D, C]]
//! is the Christoffel (acoustic) tensor Γ_ik = C*_ijkl n_j n_l / C11* of the cubic C* in
//! the bond frame, so K(S·m) = S·K(m)·Sᵀ for every symmetry operation S of the cube
//! (tested). B…F as printed in the seed are Γ's components; A as printed lacks the term
//! −7(α − 1)β·cos 4θ in its bracket: the normal component of Γ is
//! 1 + 4β(α − 1)/α·(n₁²n₂² + n₂²n₃² + n₃²n₁²), and that cubic invariant written in θ, φ
//! needs cos 4θ.
//! Without it, A is invariant only under the rotations about the polar axis (a bond
//! along ⟨111⟩ would not be as stiff as one along the equivalent [11̄1] seen from another
//! axis), and a crystal rotated by a cubic symmetry operation would respond differently.
//! The term is restored here.
//!
//! **How it enters the bond law.** The bond stores K_loc (per unit area) in the
//! frame (v_n, v_p, v_e) attached to the bond, which rotates with the bond exactly as
//! the shear force does. The incremental translational force is
//! ΔF = A · Q K_loc Qᵀ Δu, with Q = [v_n v_p v_e] the current bond frame in the
//! assembly and Δu the relative displacement increment of the contact point; the
//! normal/shear split of the ordinary parallel bond is the special case
//! K_loc = diag(k_n, k_s, k_s). Moments keep the parallel-bond law. Because K_loc
//! couples shear in v_p and v_e differently (and the normal to shear through F, E),
//! the bond resists shear differently in its two shear directions, which PFC's
//! parallel bond cannot express.

use nalgebra::{Matrix3, Vector3};

use super::cubic::Cubic;
use crate::error::{Error, Result};

/// The bond frame (v_n, v_p, v_e) of Eq. 22 as the columns of a matrix.
pub fn frame(theta: f64, phi: f64) -> Matrix3<f64> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    let vn = Vector3::new(st * cp, st * sp, ct);
    let vp = Vector3::new(-ct * cp, -ct * sp, st);
    let ve = Vector3::new(sp, -cp, 0.0);
    Matrix3::from_columns(&[vn, vp, ve])
}

/// Dimensionless matrix [[A, F, E], [F, B, D], [E, D, C]] of Eq. 24 for fitted
/// constants `c` (only the ratios α, β of Eq. 25 enter).
pub fn k_local_shape(theta: f64, phi: f64, c: &Cubic) -> Result<Matrix3<f64>> {
    if !(c.c11 > 0.0 && c.c44 > 0.0 && c.c11 > c.c12) {
        return Err(Error::invalid("imposed C*", format!("need C11* > C12*, C11* > 0, C44* > 0 (got {c:?})")));
    }
    let al = 2.0 * c.c44 / (c.c11 - c.c12);
    let be = c.c44 / c.c11;
    let (st, ct) = theta.sin_cos();
    let c4p = (4.0 * phi).cos();
    let s4p = (4.0 * phi).sin();
    let am1 = al - 1.0;
    let a = (-am1 * be * (8.0 * st.powi(4) * c4p + 4.0 * (2.0 * theta).cos() + 7.0 * (4.0 * theta).cos()) + 11.0 * am1 * be + 16.0 * al) / (16.0 * al);
    let b = be * (-8.0 * am1 * st * st * ct * ct * c4p + 7.0 * am1 * (4.0 * theta).cos() + 9.0 * al + 7.0) / (16.0 * al);
    let cc = be * (2.0 * am1 * st * st * c4p + am1 * (2.0 * theta).cos() + 3.0 * al + 1.0) / (4.0 * al);
    let d = am1 * be * st * st * ct * s4p / (2.0 * al);
    let e = -am1 * be * st.powi(3) * s4p / (2.0 * al);
    let f = am1 * be * (8.0 * st.powi(3) * ct * c4p - 2.0 * (2.0 * theta).sin() - 7.0 * (4.0 * theta).sin()) / (16.0 * al);
    Ok(Matrix3::new(a, f, e, f, b, d, e, d, cc))
}

/// Bond stiffness per unit area (Pa/m) in the *assembly/crystal* frame for a bond
/// along unit `n` (crystal axes) with contact radius `rc` (m): Q·(C11*/(2 r_c))·K̂·Qᵀ.
pub fn k_global_per_area(n: &Vector3<f64>, rc: f64, c: &Cubic) -> Result<Matrix3<f64>> {
    let theta = n.z.clamp(-1.0, 1.0).acos();
    let phi = n.y.atan2(n.x);
    let q = frame(theta, phi);
    let k = k_local_shape(theta, phi, c)? * (c.c11 / (2.0 * rc));
    Ok(q * k * q.transpose())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_and_right_handed_up_to_sign() {
        let q = frame(0.7, 2.1);
        assert!((q.transpose() * q - Matrix3::identity()).abs().max() < 1e-12);
        assert!((q.determinant().abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn isotropic_constants_give_normal_c11_and_shear_c44() {
        let c = Cubic { c11: 3.0, c12: 1.0, c44: 1.0 }; // α = 1
        for (t, p) in [(0.3, 0.2), (1.2, 2.5), (2.8, -1.0)] {
            let k = k_local_shape(t, p, &c).unwrap();
            let want = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0 / 3.0, 1.0 / 3.0));
            assert!((k - want).abs().max() < 1e-12, "{k}");
        }
    }

    /// K̂ is the Christoffel tensor of C* in the bond frame (Eq. 24 with A corrected), and
    /// so covariant under the cube's symmetry operations.
    #[test]
    fn k_is_the_christoffel_tensor_and_cubic() {
        let c = Cubic { c11: 1.0, c12: 0.6, c44: 0.5 };
        let cv = c.matrix();
        let vi = |i: usize, j: usize| if i == j { i } else { 6 - i - j };
        for k in 0..60 {
            let (th, ph) = (0.05 + k as f64 * 0.051, k as f64 * 0.37);
            let q = frame(th, ph);
            let n = q.column(0).into_owned();
            let mut g = Matrix3::zeros();
            for i in 0..3 {
                for kk in 0..3 {
                    g[(i, kk)] = (0..3).flat_map(|j| (0..3).map(move |l| (j, l))).map(|(j, l)| cv[(vi(i, j), vi(kk, l))] * n[j] * n[l]).sum();
                }
            }
            let kl = k_local_shape(th, ph, &c).unwrap();
            assert!((q.transpose() * g * q - kl).abs().max() < 1e-14, "θ = {th}, φ = {ph}");
        }
        let s = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0); // 120° about [111]
        for k in 0..30 {
            let n = Vector3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), 0.3 + (k as f64 * 0.4).sin()).normalize();
            let a = k_global_per_area(&(s * n), 1.0, &c).unwrap();
            let b = s * k_global_per_area(&n, 1.0, &c).unwrap() * s.transpose();
            assert!((a - b).abs().max() < 1e-13, "{a} vs {b}");
        }
    }

    #[test]
    fn k_is_symmetric_positive_definite_for_nickel_like_constants() {
        let c = Cubic { c11: 246.5, c12: 147.3, c44: 124.7 };
        for i in 0..20 {
            for j in 0..20 {
                let k = k_global_per_area(
                    &Vector3::new((i as f64 * 0.3).sin() * (j as f64 * 0.3).cos(), (i as f64 * 0.3).sin() * (j as f64 * 0.3).sin(), (i as f64 * 0.3).cos()).normalize(),
                    1.0,
                    &c,
                )
                .unwrap();
                assert!((k - k.transpose()).abs().max() < 1e-9);
                assert!(k.symmetric_eigenvalues().min() > 0.0);
            }
        }
        assert!(k_local_shape(0.1, 0.1, &Cubic { c11: 1.0, c12: 2.0, c44: 1.0 }).is_err());
    }
}
