//! Space groups of the simulation cells (the `moyo` crate) and the number of
//! independent elastic constants they imply.
//!
//! The elastic tensor is invariant under the point group, and since it is centrosymmetric
//! only the Laue class matters: triclinic 21, monoclinic 13, orthorhombic 9,
//! tetragonal 4/m 7 and 4/mmm 6, trigonal −3 7 and −3m 6, hexagonal 5, cubic 3
//! (Nye, *Physical Properties of Crystals*, ch. VIII). An ideal FCC cell is Fm−3m
//! (No. 225, cubic: C11, C12, C44). The seed's strains lower it: the volume-conserving
//! tetragonal strain diag(ε, −ε, ε²/(1−ε²)) (Eq. 13) gives Fmmm (No. 69), the
//! orthorhombic strain with ε_xy = ε, ε_zz = ε²/(1+ε²) (Eq. 16) gives Immm (No. 71), a uniaxial strain
//! along x gives I4/mmm (No. 139). An SQS has no cubic symmetry in its decoration, so
//! one strain direction is not enough: the constants must be averaged over the three
//! ⟨100⟩ directions (seed section 2.2.3.1) — [`Symmetry::needs_100_average`].

use serde::Serialize;

use super::cells::Cell;
use crate::error::{Error, Result};

/// Default tolerance on positions, Å.
pub const SYMPREC_A: f64 = 1e-3;

/// What moyo found for a cell.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Symmetry {
    /// International space-group number (1–230).
    pub number: i32,
    /// Hermann–Mauguin symbol.
    pub symbol: String,
    /// Number of symmetry operations of the cell (including pure translations of a supercell).
    pub operations: usize,
    /// Crystal system / Laue class.
    pub laue: &'static str,
    /// Independent second-order elastic constants.
    pub n_elastic: usize,
}

impl Symmetry {
    /// Does fitting one strain direction suffice, or must results be averaged over the
    /// three ⟨100⟩ directions? True for everything below cubic.
    pub fn needs_100_average(&self) -> bool {
        self.n_elastic != 3
    }
}

/// Laue class and number of independent elastic constants of space group `n`.
pub fn laue_class(n: i32) -> Result<(&'static str, usize)> {
    Ok(match n {
        1..=2 => ("triclinic -1", 21),
        3..=15 => ("monoclinic 2/m", 13),
        16..=74 => ("orthorhombic mmm", 9),
        75..=88 => ("tetragonal 4/m", 7),
        89..=142 => ("tetragonal 4/mmm", 6),
        143..=148 => ("trigonal -3", 7),
        149..=167 => ("trigonal -3m", 6),
        168..=194 => ("hexagonal 6/mmm", 5),
        195..=230 => ("cubic m-3m", 3),
        _ => return Err(Error::invalid("space group", format!("{n}: expected 1–230"))),
    })
}

/// Space group of `cell` with tolerance `symprec` Å.
pub fn space_group(cell: &Cell, symprec: f64) -> Result<Symmetry> {
    let h = cell.h;
    // moyo wants row basis vectors.
    let rows = [
        [h[(0, 0)], h[(1, 0)], h[(2, 0)]],
        [h[(0, 1)], h[(1, 1)], h[(2, 1)]],
        [h[(0, 2)], h[(1, 2)], h[(2, 2)]],
    ];
    let lattice = moyo::base::Lattice::from_basis(rows);
    let pos: Vec<[f64; 3]> = cell.frac.iter().map(|f| [f.x, f.y, f.z]).collect();
    let positions: Vec<moyo::base::Position> = serde_json::from_value(serde_json::json!(pos))
        .map_err(|e| Error::invalid("cell", format!("positions for moyo: {e}")))?;
    let numbers: Vec<i32> = cell.species.iter().map(|e| e.z()).collect();
    let mc = moyo::base::Cell::new(lattice, positions, numbers);
    let ds = moyo::MoyoDataset::with_default(&mc, symprec)
        .map_err(|e| Error::numerical("symmetry search (moyo)", format!("{e:?}")))?;
    let (laue, n_elastic) = laue_class(ds.number)?;
    Ok(Symmetry { number: ds.number, symbol: ds.hm_symbol.clone(), operations: ds.operations.len(), laue, n_elastic })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn laue_classes_cover_all_groups() {
        for n in 1..=230 {
            assert!(laue_class(n).is_ok());
        }
        assert!(laue_class(0).is_err() && laue_class(231).is_err());
        assert_eq!(laue_class(225).unwrap().1, 3);
        assert_eq!(laue_class(139).unwrap().1, 6);
    }

    #[test]
    fn strained_fcc_falls_to_the_expected_subgroups() {
        let c = Cell::fcc(1, 3.52).unwrap();
        let e = 0.02;
        let cases = [
            (Matrix3::identity() * (1.0 + e), 225),
            (Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0 + e, 1.0 - e, 1.0 + e * e / (1.0 - e * e))), 69),
            (Matrix3::new(1.0, e, 0.0, e, 1.0, 0.0, 0.0, 0.0, 1.0 + e * e / (1.0 + e * e)), 71),
            (Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0 + e, 1.0, 1.0)), 139),
        ];
        for (f, want) in cases {
            let s = space_group(&c.deformed(&f), SYMPREC_A).unwrap();
            assert_eq!(s.number, want, "{f:?} gave {}", s.symbol);
        }
    }
}
