//! Storage of the bonds' forces and moments, by component.
//!
//! The state of bond `b` is six numbers, the force `F` on `j` and the moment `M` on
//! `j` (the opposite act on `i`). They are stored in blocks of [`par::CHUNK`] bonds —
//! the work unit of the force kernel — each block holding six rows of `CHUNK` values,
//! `[Fx, Fy, Fz, Mx, My, Mz]`:
//!
//! ```text
//!     component k of bond b  at  (b / CHUNK)·6·CHUNK + k·CHUNK + b mod CHUNK.
//! ```
//!
//! The vectorised kernel reads and writes one component of a group of bonds with one
//! contiguous load or store, instead of transposing 48-byte records to components and
//! back (docs/performance.md). Entries past the last bond in the last block are
//! kept at zero.

use nalgebra::Vector3;

use super::bonds::BondState;
use super::par::CHUNK;

/// Values per block.
pub(crate) const BLOCK: usize = 6 * CHUNK;

/// Forces and moments of all bonds (N, N·m), by component in blocks of [`CHUNK`].
///
/// Equality compares every stored value; the padding is always zero, so two equal
/// sets of states compare equal.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BondStates {
    rows: Vec<f64>,
    n: usize,
}

#[inline(always)]
fn at(b: usize, k: usize) -> usize {
    (b / CHUNK) * BLOCK + k * CHUNK + b % CHUNK
}

impl BondStates {
    /// `n` bonds at rest (zero force and moment).
    pub fn zeros(n: usize) -> Self {
        BondStates { rows: vec![0.0; n.div_ceil(CHUNK) * BLOCK], n }
    }

    /// Number of bonds.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` when there is no bond.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The force and moment of bond `b`. Panics when `b` is out of range.
    pub fn get(&self, b: usize) -> BondState {
        assert!(b < self.n, "bond {b} of {}", self.n);
        let r = |k: usize| self.rows[at(b, k)];
        BondState { force: Vector3::new(r(0), r(1), r(2)), moment: Vector3::new(r(3), r(4), r(5)) }
    }

    /// `(|F|², |M|²)` of bond `b` (N², N²·m²). Panics when `b` is out of range.
    #[inline]
    pub fn norms2(&self, b: usize) -> (f64, f64) {
        assert!(b < self.n, "bond {b} of {}", self.n);
        let base = (b / CHUNK) * BLOCK + b % CHUNK;
        let r = &self.rows[base..];
        let q = |k: usize| r[k * CHUNK];
        (q(0) * q(0) + q(1) * q(1) + q(2) * q(2), q(3) * q(3) + q(4) * q(4) + q(5) * q(5))
    }

    /// The force on `j` of bond `b`, N. Panics when `b` is out of range.
    pub fn force(&self, b: usize) -> Vector3<f64> {
        assert!(b < self.n, "bond {b} of {}", self.n);
        Vector3::new(self.rows[at(b, 0)], self.rows[at(b, 1)], self.rows[at(b, 2)])
    }

    /// Set the force and moment of bond `b`. Panics when `b` is out of range.
    pub fn set(&mut self, b: usize, s: BondState) {
        assert!(b < self.n, "bond {b} of {}", self.n);
        for k in 0..3 {
            self.rows[at(b, k)] = s.force[k];
            self.rows[at(b, 3 + k)] = s.moment[k];
        }
    }

    /// Append a bond's state.
    pub fn push(&mut self, s: BondState) {
        let b = self.n;
        if b % CHUNK == 0 {
            self.rows.resize(self.rows.len() + BLOCK, 0.0);
        }
        self.n += 1;
        self.set(b, s);
    }

    /// Every bond's state, in bond order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = BondState> + '_ {
        (0..self.n).map(|b| self.get(b))
    }

    /// The states of the bonds `idx`, in that order.
    pub fn pick(&self, idx: &[usize]) -> Self {
        let mut s = BondStates::zeros(idx.len());
        for (k, &b) in idx.iter().enumerate() {
            s.set(k, self.get(b));
        }
        s
    }

    /// One `6·CHUNK` block per chunk of bonds (the kernel's view).
    /// All blocks, one after the other ([`BLOCK`] values per chunk of bonds).
    pub(crate) fn rows_mut(&mut self) -> &mut [f64] {
        &mut self.rows
    }
}

/// Bond `k`'s state in a block (kernel side).
#[inline(always)]
pub(crate) fn block_get(block: &[f64], k: usize) -> BondState {
    let r = |c: usize| block[c * CHUNK + k];
    BondState { force: Vector3::new(r(0), r(1), r(2)), moment: Vector3::new(r(3), r(4), r(5)) }
}

/// Set bond `k`'s state in a block (kernel side).
#[inline(always)]
pub(crate) fn block_set(block: &mut [f64], k: usize, s: &BondState) {
    for c in 0..3 {
        block[c * CHUNK + k] = s.force[c];
        block[(3 + c) * CHUNK + k] = s.moment[c];
    }
}

impl FromIterator<BondState> for BondStates {
    fn from_iter<T: IntoIterator<Item = BondState>>(it: T) -> Self {
        let mut s = BondStates::default();
        for b in it {
            s.push(b);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn components_land_in_their_rows_and_round_trip() {
        let n = 2 * CHUNK + 5;
        let st: BondStates = (0..n)
            .map(|b| {
                let x = b as f64;
                BondState { force: Vector3::new(x, x + 0.1, x + 0.2), moment: Vector3::new(-x, -x - 0.1, -x - 0.2) }
            })
            .collect();
        assert_eq!(st.len(), n);
        assert_eq!(st.rows.len(), 3 * BLOCK);
        let b = CHUNK + 7;
        assert_eq!(st.rows[BLOCK + 7], b as f64);
        assert_eq!(st.rows[BLOCK + 4 * CHUNK + 7], -(b as f64) - 0.1);
        let back: Vec<BondState> = st.iter().collect();
        assert_eq!(back[n - 1].force.z, (n - 1) as f64 + 0.2);
        // Padding past the last bond stays zero, so equal states compare equal.
        assert!(st.rows[2 * BLOCK + 5..2 * BLOCK + CHUNK].iter().all(|&v| v == 0.0));
        let picked = st.pick(&[n - 1, 0]);
        assert_eq!(picked.get(0), st.get(n - 1));
        assert_eq!(picked.get(1), st.get(0));
        assert_eq!(st.pick(&(0..n).collect::<Vec<_>>()), st);
    }
}
