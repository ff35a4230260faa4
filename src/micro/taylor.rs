//! The full-constraints Taylor factor of FCC crystals, {111}⟨110⟩ slip.
//!
//! Each grain takes the macroscopic plastic strain increment `D` (Taylor 1938). In the
//! crystal frame, with the 12 slip systems `s` (unit slip direction `b_s`, plane normal
//! `n_s`, Schmid tensor `P_s = ½(b_s n_sᵀ + n_s b_sᵀ)`) taken in both senses (24
//! non-negative shears `γ_k`), the shears minimise the internal work
//!
//! ```text
//! min Σ_k γ_k   subject to   Σ_k γ_k P_k = D,   γ_k ≥ 0,
//! ```
//!
//! five independent equations (D is traceless: components 11, 22, 12, 13, 23). For
//! uniaxial tension along the unit sample axis `a`, `D = ε(3/2 a aᵀ − ½ I)` (isochoric,
//! axisymmetric), and the Taylor factor is `M = Σγ/ε` (σ = M τ_c). The LP is solved
//! by a dense two-phase simplex with Bland's rule (no cycling on the highly degenerate
//! ⟨100⟩ and ⟨111⟩ cases). Known answers: ⟨100⟩ √6 = 2.449, ⟨110⟩ and ⟨111⟩
//! 3√6/2 = 3.674, random texture 3.06 (Bishop & Hill 1951; seed eq. 4 uses 3.06).

use std::sync::OnceLock;

use rayon::prelude::*;

use super::orientation::crystal_direction;
use super::quat::Quat;
use crate::error::{Error, Result};

/// The 24 signed Schmid tensors, as the 5 independent components (11, 22, 12, 13, 23).
fn schmid_columns() -> &'static [[f64; 5]; 24] {
    static S: OnceLock<[[f64; 5]; 24]> = OnceLock::new();
    S.get_or_init(|| {
        let normals = [[1.0, 1.0, 1.0], [-1.0, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, -1.0]];
        let dirs = [
            [0.0, 1.0, 1.0],
            [0.0, 1.0, -1.0],
            [1.0, 0.0, 1.0],
            [1.0, 0.0, -1.0],
            [1.0, 1.0, 0.0],
            [1.0, -1.0, 0.0],
        ];
        let mut out = [[0.0; 5]; 24];
        let mut k = 0;
        for n in &normals {
            for d in &dirs {
                let dot: f64 = (0..3).map(|i| n[i] * d[i]).sum();
                if dot.abs() > 1e-12 {
                    continue;
                }
                let nn = 3f64.sqrt();
                let dn = 2f64.sqrt();
                let p = |i: usize, j: usize| 0.5 * (d[i] * n[j] + n[i] * d[j]) / (nn * dn);
                let col = [p(0, 0), p(1, 1), p(0, 1), p(0, 2), p(1, 2)];
                out[k] = col;
                out[k + 1] = col.map(|v| -v);
                k += 2;
            }
        }
        debug_assert_eq!(k, 24);
        out
    })
}

/// Solve `min cᵀx, A x = b, x ≥ 0` by the two-phase simplex method (dense tableau,
/// Bland's rule). Returns `(x, cᵀx)`.
pub fn linprog_eq(c: &[f64], a: &[Vec<f64>], b: &[f64]) -> Result<(Vec<f64>, f64)> {
    let m = b.len();
    let n = c.len();
    if a.len() != m || a.iter().any(|r| r.len() != n) {
        return Err(Error::invalid("linprog", "constraint matrix does not match c and b"));
    }
    let w = n + m + 1;
    let mut t = vec![vec![0.0; w]; m];
    for i in 0..m {
        let s = if b[i] < 0.0 { -1.0 } else { 1.0 };
        for j in 0..n {
            t[i][j] = s * a[i][j];
        }
        t[i][n + i] = 1.0;
        t[i][w - 1] = s * b[i];
    }
    let mut basis: Vec<usize> = (n..n + m).collect();
    let mut cost = vec![0.0; n + m];
    for v in cost.iter_mut().skip(n) {
        *v = 1.0;
    }
    simplex(&mut t, &mut basis, &cost, n + m)?;
    let scale = b.iter().fold(1.0f64, |s, v| s.max(v.abs()));
    let infeas: f64 = (0..m).filter(|&i| basis[i] >= n).map(|i| t[i][w - 1]).sum();
    if infeas > 1e-9 * scale {
        return Err(Error::numerical("linprog", format!("infeasible (phase-1 residual {infeas:.3e})")));
    }
    for i in 0..m {
        if basis[i] >= n {
            if let Some(j) = (0..n).find(|&j| t[i][j].abs() > 1e-9 && !basis.contains(&j)) {
                pivot(&mut t, &mut basis, i, j);
            }
        }
    }
    let mut cost2 = vec![0.0; n + m];
    cost2[..n].copy_from_slice(c);
    simplex(&mut t, &mut basis, &cost2, n)?;
    let mut x = vec![0.0; n];
    for i in 0..m {
        if basis[i] < n {
            x[basis[i]] = t[i][w - 1];
        }
    }
    let obj = x.iter().zip(c).map(|(a, b)| a * b).sum();
    Ok((x, obj))
}

fn pivot(t: &mut [Vec<f64>], basis: &mut [usize], r: usize, col: usize) {
    let p = t[r][col];
    for v in t[r].iter_mut() {
        *v /= p;
    }
    let row = t[r].clone();
    for (i, ti) in t.iter_mut().enumerate() {
        if i != r {
            let f = ti[col];
            if f != 0.0 {
                for (v, rv) in ti.iter_mut().zip(&row) {
                    *v -= f * rv;
                }
            }
        }
    }
    basis[r] = col;
}

fn simplex(t: &mut [Vec<f64>], basis: &mut [usize], cost: &[f64], allowed: usize) -> Result<()> {
    let m = t.len();
    let w = t.first().map(|r| r.len()).unwrap_or(1);
    for _ in 0..5000 {
        let mut enter = None;
        for j in 0..allowed {
            if basis.contains(&j) {
                continue;
            }
            let r: f64 = cost[j] - (0..m).map(|i| cost[basis[i]] * t[i][j]).sum::<f64>();
            if r < -1e-10 {
                enter = Some(j);
                break;
            }
        }
        let Some(j) = enter else { return Ok(()) };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..m {
            if t[i][j] > 1e-10 {
                let ratio = t[i][w - 1] / t[i][j];
                leave = match leave {
                    None => Some((i, ratio)),
                    Some((li, lr)) => {
                        if ratio < lr - 1e-12 || ((ratio - lr).abs() <= 1e-12 && basis[i] < basis[li]) {
                            Some((i, ratio))
                        } else {
                            Some((li, lr))
                        }
                    }
                };
            }
        }
        let Some((i, _)) = leave else {
            return Err(Error::numerical("linprog", "unbounded objective"));
        };
        pivot(t, basis, i, j);
    }
    Err(Error::numerical("linprog", "simplex did not converge in 5000 pivots"))
}

/// Taylor factor of one crystal for uniaxial tension along the crystal direction `a_c`.
pub fn taylor_factor_crystal(a_c: [f64; 3]) -> Result<f64> {
    let n = (a_c[0] * a_c[0] + a_c[1] * a_c[1] + a_c[2] * a_c[2]).sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return Err(Error::invalid("axis", format!("tensile axis {a_c:?} has no direction")));
    }
    let a = a_c.map(|v| v / n);
    let d = |i: usize, j: usize| 1.5 * a[i] * a[j] - if i == j { 0.5 } else { 0.0 };
    let b = [d(0, 0), d(1, 1), d(0, 1), d(0, 2), d(1, 2)];
    let cols = schmid_columns();
    let amat: Vec<Vec<f64>> = (0..5).map(|r| cols.iter().map(|c| c[r]).collect()).collect();
    let (x, m) = linprog_eq(&[1.0; 24], &amat, &b)?;
    // the shears must reproduce the imposed strain
    for r in 0..5 {
        let res: f64 = (0..24).map(|k| cols[k][r] * x[k]).sum::<f64>() - b[r];
        if res.abs() > 1e-8 || x.iter().any(|v| *v < -1e-9) {
            return Err(Error::numerical("Taylor LP", format!("solution violates the strain constraints (residual {res:.2e}) for axis {a_c:?}")));
        }
    }
    Ok(m)
}

/// Taylor factor of an orientation for tension along the sample axis `axis_s`.
pub fn taylor_factor(q: &Quat, axis_s: [f64; 3]) -> Result<f64> {
    taylor_factor_crystal(crystal_direction(q, axis_s))
}

/// Weighted mean Taylor factor of a set of orientations (weights: areas or volumes;
/// `None` = equal). Parallel over orientations; the result does not depend on the
/// thread count (the sum is taken in order).
pub fn mean_taylor_factor(qs: &[Quat], weights: Option<&[f64]>, axis_s: [f64; 3]) -> Result<f64> {
    if qs.is_empty() {
        return Err(Error::invalid("orientations", "no orientations to average"));
    }
    let ms: Vec<f64> = qs.par_iter().map(|q| taylor_factor(q, axis_s)).collect::<Result<_>>()?;
    let (mut s, mut sw) = (0.0, 0.0);
    for (i, m) in ms.iter().enumerate() {
        let w = weights.map(|w| w[i]).unwrap_or(1.0);
        s += w * m;
        sw += w;
    }
    if sw <= 0.0 {
        return Err(Error::invalid("weights", "weights sum to zero"));
    }
    Ok(s / sw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_crystal_known_answers() {
        let m100 = taylor_factor_crystal([0.0, 0.0, 1.0]).unwrap();
        assert!((m100 - 6f64.sqrt()).abs() < 1e-9, "{m100}");
        let m111 = taylor_factor_crystal([1.0, 1.0, 1.0]).unwrap();
        assert!((m111 - 1.5 * 6f64.sqrt()).abs() < 1e-9, "{m111}");
        let m110 = taylor_factor_crystal([1.0, 1.0, 0.0]).unwrap();
        assert!((m110 - 1.5 * 6f64.sqrt()).abs() < 1e-9, "{m110}");
    }

    #[test]
    fn taylor_factor_range_over_the_standard_triangle() {
        // ⟨100⟩ is not the global minimum for axisymmetric tension: the minimum lies
        // inside the triangle near ⟨116⟩ (≈ 2.24–2.29, cf. Chin & Mammel 1967); the
        // maximum 3√6/2 is reached at ⟨111⟩ and ⟨110⟩.
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..=20 {
            for j in 0..=i {
                let m = taylor_factor_crystal([j as f64 / 20.0, i as f64 / 20.0, 1.0]).unwrap();
                lo = lo.min(m);
                hi = hi.max(m);
            }
        }
        assert!(lo > 2.2 && lo < 6f64.sqrt() - 0.1, "{lo}");
        assert!((hi - 1.5 * 6f64.sqrt()).abs() < 1e-9, "{hi}");
    }

    #[test]
    fn linprog_small_problem() {
        // min x + 2y, x + y = 1, x − y = 0 → x = y = 0.5, objective 1.5
        let (x, f) = linprog_eq(&[1.0, 2.0], &[vec![1.0, 1.0], vec![1.0, -1.0]], &[1.0, 0.0]).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-12 && (f - 1.5).abs() < 1e-12);
        assert!(linprog_eq(&[1.0], &[vec![1.0]], &[-1.0]).is_err());
    }
}
