//! The surrogate-corrected secant iteration of the plastic calibration.
//!
//! Unknowns x ∈ ℝⁿ (log-coordinates of the knobs) and responses y ∈ ℝⁿ (logs of the
//! measured properties) are related by an expensive map y = f(x) — a DEM run. The
//! surrogate is the affine model
//!
//! ```text
//! y ≈ y_k + J_k (x − x_k)
//! ```
//!
//! with J₀ the prior Jacobian of the scaling laws ([`super::model::prior_jacobian`]).
//! Each run corrects it by Broyden's rank-one update, which makes the model reproduce
//! the last secant exactly:
//!
//! ```text
//! J_{k+1} = J_k + (Δy − J_k Δx) Δxᵀ / (Δxᵀ Δx),
//! ```
//!
//! restricted to the columns that moved (a column whose knob did not change keeps its
//! prior). The next point solves J_k Δx = y* − y_k from the best run so far, each
//! component limited to `max_step` (a trust region in log space: a factor e^max_step
//! per run). The iteration stops when every response is within its tolerance of the
//! target or the run budget is spent; the best run (smallest largest relative error)
//! is the result.
//!
//! [`Secant::aim`] then carries the calibration to another specimen: given the log
//! offset δ = y_big − y_small measured at the best point on both, the small-specimen
//! model is solved for y* − δ (no further small runs).

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};

/// One evaluated point.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Log-knobs.
    pub x: DVector<f64>,
    /// Log-responses.
    pub y: DVector<f64>,
}

/// The secant iteration's state.
#[derive(Debug, Clone)]
pub struct Secant {
    /// Targets y* (logs).
    pub target: DVector<f64>,
    /// Relative tolerance of each response (on the response itself, not its log).
    pub tol: DVector<f64>,
    /// The current Jacobian estimate.
    pub jacobian: DMatrix<f64>,
    /// Largest change of one log-knob per step.
    pub max_step: f64,
    /// Runs so far.
    pub steps: Vec<Step>,
}

impl Secant {
    /// A new iteration with the prior Jacobian `j0`.
    pub fn new(target: DVector<f64>, tol: DVector<f64>, j0: DMatrix<f64>, max_step: f64) -> Result<Self> {
        let n = target.len();
        if j0.nrows() != n || j0.ncols() != n || tol.len() != n {
            return Err(Error::invalid("plastic calibration", format!("{n} targets need an {n}×{n} Jacobian and {n} tolerances")));
        }
        if !target.iter().chain(tol.iter()).chain(j0.iter()).all(|v| v.is_finite()) {
            return Err(Error::numerical("plastic calibration", "non-finite target, tolerance or prior Jacobian"));
        }
        if j0.clone().lu().determinant().abs() < 1e-12 {
            return Err(Error::numerical("plastic calibration", "the prior Jacobian is singular (a target no knob moves)"));
        }
        Ok(Secant { target, tol, jacobian: j0, max_step, steps: vec![] })
    }

    /// Relative errors (value/target − 1) of a response vector.
    pub fn rel_errors(&self, y: &DVector<f64>) -> DVector<f64> {
        (y - &self.target).map(|d| d.exp() - 1.0)
    }

    /// The largest |relative error| divided by its tolerance (≤ 1: converged).
    pub fn merit(&self, y: &DVector<f64>) -> f64 {
        self.rel_errors(y).iter().zip(self.tol.iter()).map(|(e, t)| e.abs() / t).fold(0.0, f64::max)
    }

    /// Index of the best run so far.
    pub fn best(&self) -> Option<usize> {
        (0..self.steps.len()).min_by(|&a, &b| self.merit(&self.steps[a].y).total_cmp(&self.merit(&self.steps[b].y)))
    }

    /// Whether the best run meets every tolerance.
    pub fn converged(&self) -> bool {
        self.best().is_some_and(|b| self.merit(&self.steps[b].y) <= 1.0)
    }

    /// Record a run; update the Jacobian from the secant to the previous run.
    pub fn record(&mut self, x: DVector<f64>, y: DVector<f64>) -> Result<()> {
        if !y.iter().all(|v| v.is_finite()) {
            return Err(Error::numerical("plastic calibration", format!("a DEM run gave a non-finite response {y:?}")));
        }
        if let Some(prev) = self.steps.last() {
            let dx = &x - &prev.x;
            let dy = &y - &prev.y;
            let moved: Vec<usize> = (0..dx.len()).filter(|&i| dx[i].abs() > 1e-9).collect();
            if !moved.is_empty() {
                // Broyden on the moved columns only.
                let dxm = DVector::from_iterator(moved.len(), moved.iter().map(|&i| dx[i]));
                let r = &dy - &self.jacobian * &dx;
                let denom = dxm.norm_squared();
                for (k, &i) in moved.iter().enumerate() {
                    for row in 0..self.jacobian.nrows() {
                        self.jacobian[(row, i)] += r[row] * dxm[k] / denom;
                    }
                }
            }
        }
        self.steps.push(Step { x, y });
        Ok(())
    }

    /// The next point: from the best run, the surrogate's solution for the target,
    /// within the trust region. `None` before the first run.
    pub fn next(&self) -> Result<Option<DVector<f64>>> {
        let Some(b) = self.best() else { return Ok(None) };
        let s = &self.steps[b];
        self.solve_from(&s.x, &s.y, &self.target).map(Some)
    }

    /// The point whose surrogate response is `aim`, from (x, y), within the trust region.
    pub fn solve_from(&self, x: &DVector<f64>, y: &DVector<f64>, aim: &DVector<f64>) -> Result<DVector<f64>> {
        let rhs = aim - y;
        let lu = self.jacobian.clone().lu();
        if lu.determinant().abs() < 1e-12 {
            return Err(Error::numerical("plastic calibration", format!("the secant Jacobian became singular:\n{}", self.jacobian)));
        }
        let dx = lu.solve(&rhs).ok_or_else(|| Error::numerical("plastic calibration", "singular secant system"))?;
        // a box: each knob clipped on its own, so that a large step of one does not
        // stall the others
        Ok(x + dx.map(|v| v.clamp(-self.max_step, self.max_step)))
    }

    /// Carry the calibration to another specimen: the knobs whose small-specimen
    /// response is y* − δ, δ = `offset` (log big − log small at the best point).
    pub fn aim(&self, offset: &DVector<f64>) -> Result<DVector<f64>> {
        let b = self.best().ok_or_else(|| Error::invalid("plastic calibration", "no run to carry over"))?;
        let s = &self.steps[b];
        let aim = &self.target - offset;
        self.solve_from(&s.x, &s.y, &aim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth nonlinear map with a known root: the iteration reaches it from a
    /// deliberately rough prior within a handful of evaluations.
    #[test]
    fn secant_reaches_a_known_root_of_a_nonlinear_map() {
        // y = A x + 0.15 sin(x) with A triangular-ish (the scaling-law structure).
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.05, 1.0, 1.0, 0.0, 1.0, 0.4, 0.6]);
        let f = |x: &DVector<f64>| &a * x + x.map(|v| 0.15 * v.sin());
        let x_star = DVector::from_vec(vec![0.3, -0.7, 1.1]);
        let y_star = f(&x_star);
        let prior = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.5, 0.5]);
        let mut s = Secant::new(y_star.clone(), DVector::from_element(3, 1e-3), prior, 0.7).unwrap();
        let mut x = DVector::zeros(3);
        for _ in 0..12 {
            s.record(x.clone(), f(&x)).unwrap();
            if s.converged() {
                break;
            }
            x = s.next().unwrap().unwrap();
        }
        assert!(s.converged(), "not converged in {} runs: merit {}", s.steps.len(), s.merit(&s.steps[s.best().unwrap()].y));
        assert!(s.steps.len() <= 10, "{} runs", s.steps.len());
        let b = &s.steps[s.best().unwrap()].x;
        assert!((b - &x_star).norm() < 5e-3, "{b} vs {x_star}");
    }

    /// After one secant, the model reproduces it exactly (the Broyden condition).
    #[test]
    fn broyden_update_reproduces_the_last_secant() {
        let mut s = Secant::new(DVector::zeros(2), DVector::from_element(2, 0.01), DMatrix::identity(2, 2), 1.0).unwrap();
        s.record(DVector::from_vec(vec![0.0, 0.0]), DVector::from_vec(vec![0.0, 0.0])).unwrap();
        let dx = DVector::from_vec(vec![0.2, -0.1]);
        let dy = DVector::from_vec(vec![0.5, 0.3]);
        s.record(dx.clone(), dy.clone()).unwrap();
        assert!((&s.jacobian * &dx - &dy).norm() < 1e-14);
    }

    /// A knob that did not move keeps its prior column.
    #[test]
    fn unmoved_knob_keeps_its_prior_column() {
        let j0 = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.2, 1.0]);
        let mut s = Secant::new(DVector::zeros(2), DVector::from_element(2, 0.01), j0.clone(), 1.0).unwrap();
        s.record(DVector::zeros(2), DVector::zeros(2)).unwrap();
        s.record(DVector::from_vec(vec![0.5, 0.0]), DVector::from_vec(vec![0.9, 0.1])).unwrap();
        assert_eq!(s.jacobian.column(1), j0.column(1));
        assert!((s.jacobian[(0, 0)] - 1.8).abs() < 1e-12 && (s.jacobian[(1, 0)] - 0.2).abs() < 1e-12);
    }

    /// The trust region clips every component on its own; a singular prior and
    /// non-finite runs are errors.
    #[test]
    fn trust_region_and_bad_input() {
        let mut s = Secant::new(DVector::from_vec(vec![5.0, 0.2]), DVector::from_element(2, 0.01), DMatrix::identity(2, 2), 0.5).unwrap();
        s.record(DVector::zeros(2), DVector::zeros(2)).unwrap();
        let x = s.next().unwrap().unwrap();
        assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.2).abs() < 1e-12, "{x}");
        assert!(Secant::new(DVector::zeros(2), DVector::from_element(2, 0.01), DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 4.0]), 1.0).is_err());
        assert!(s.record(DVector::zeros(2), DVector::from_vec(vec![f64::NAN, 0.0])).is_err());
    }
}
