//! Simulation cells: FCC supercells, random Ni–Cr solid solutions and special
//! quasi-random structures (SQS) by reverse Monte Carlo (seed section 2.2.3.1), and
//! their LAMMPS data files under a homogeneous deformation.
//!
//! **Pair correlations.** With spins σ = +1 (Ni) and −1 (Cr), the correlation of the
//! s-th neighbour shell is Π_s = ⟨σ_i σ_j⟩ over the pairs (i, j) of that shell. In a
//! random solid solution with Cr fraction c, Π_s = (1 − 2c)², independent of s. An SQS
//! is an arrangement whose Π_s over the first shells are as close as possible to that:
//! the reverse Monte Carlo swaps a random Ni–Cr pair and keeps the swap when
//! Q = Σ_s (Π_s − (1 − 2c)²)² does not grow, or with Metropolis probability
//! exp(−ΔQ/τ) at a falling "temperature" τ.

use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::potentials::Element;
use crate::error::{Error, Result};

/// A periodic cell: lattice (columns a, b, c, Å), fractional positions, species.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Lattice vectors as columns, Å.
    pub h: Matrix3<f64>,
    /// Fractional positions.
    pub frac: Vec<Vector3<f64>>,
    /// Species.
    pub species: Vec<Element>,
    /// Integer positions in units of a/2 (FCC sites), for neighbour shells.
    pub(crate) half: Vec<[i64; 3]>,
    /// Supercell size n (n×n×n conventional cells).
    pub n: usize,
}

/// Cr atomic fraction of a Ni–Cr alloy with Cr mass fraction `w`.
///
/// x = (w/M_Cr) / (w/M_Cr + (1−w)/M_Ni); 20 wt% gives 22.0 at%.
pub fn atomic_fraction_cr(w: f64) -> f64 {
    let a = w / Element::Cr.mass();
    let b = (1.0 - w) / Element::Ni.mass();
    a / (a + b)
}

impl Cell {
    /// n×n×n conventional FCC cells of lattice parameter `a` Å, all `Ni` (4n³ atoms).
    pub fn fcc(n: usize, a: f64) -> Result<Cell> {
        if n == 0 || n > 40 {
            return Err(Error::invalid("n", format!("{n}: expected 1 ≤ n ≤ 40 conventional cells per edge")));
        }
        if !(a > 0.0 && a.is_finite()) {
            return Err(Error::invalid("a", format!("{a}: expected a positive lattice parameter in Å")));
        }
        let basis = [[0, 0, 0], [1, 1, 0], [1, 0, 1], [0, 1, 1]];
        let mut half = Vec::with_capacity(4 * n * n * n);
        for i in 0..n as i64 {
            for j in 0..n as i64 {
                for k in 0..n as i64 {
                    for b in &basis {
                        half.push([2 * i + b[0], 2 * j + b[1], 2 * k + b[2]]);
                    }
                }
            }
        }
        let l = 2.0 * n as f64;
        let frac = half.iter().map(|p| Vector3::new(p[0] as f64 / l, p[1] as f64 / l, p[2] as f64 / l)).collect();
        let species = vec![Element::Ni; half.len()];
        Ok(Cell { h: Matrix3::identity() * (a * n as f64), frac, species, half, n })
    }

    /// Number of atoms.
    pub fn len(&self) -> usize {
        self.frac.len()
    }
    /// No atoms?
    pub fn is_empty(&self) -> bool {
        self.frac.is_empty()
    }
    /// Volume, Å³.
    pub fn volume(&self) -> f64 {
        self.h.determinant().abs()
    }
    /// Number of atoms of `e`.
    pub fn count(&self, e: Element) -> usize {
        self.species.iter().filter(|s| **s == e).count()
    }
    /// Atom types present, in [`Element`] order.
    pub fn types(&self) -> Vec<Element> {
        let mut t: Vec<Element> = self.species.clone();
        t.sort();
        t.dedup();
        t
    }

    /// Put `n_cr = round(x·N)` Cr atoms on random sites.
    pub fn randomise(&mut self, x_cr: f64, rng: &mut ChaCha8Rng) -> Result<()> {
        if !(0.0..=1.0).contains(&x_cr) {
            return Err(Error::invalid("x_cr", format!("{x_cr}: expected an atomic fraction 0 ≤ x ≤ 1")));
        }
        let n = self.len();
        let n_cr = (x_cr * n as f64).round() as usize;
        let mut idx: Vec<usize> = (0..n).collect();
        // Partial Fisher–Yates: the first n_cr entries are a uniform random subset.
        for i in 0..n_cr {
            let j = rng.gen_range(i..n);
            idx.swap(i, j);
        }
        self.species = vec![Element::Ni; n];
        for &i in &idx[..n_cr] {
            self.species[i] = Element::Cr;
        }
        Ok(())
    }

    /// The homogeneously deformed cell h' = F·h (fractional positions unchanged).
    pub fn deformed(&self, f: &Matrix3<f64>) -> Cell {
        let mut c = self.clone();
        c.h = f * self.h;
        c
    }

    /// LAMMPS data file (atom_style atomic) of this cell, with the box rotated into
    /// LAMMPS's restricted triclinic form. Returns the text and the rotation R
    /// (h_lammps = R·h), so that a stress σ_L from LAMMPS is σ = Rᵀ σ_L R in this
    /// cell's frame.
    pub fn lammps_data(&self, types: &[Element]) -> Result<(String, Matrix3<f64>)> {
        let a = self.h.column(0).into_owned();
        let b = self.h.column(1).into_owned();
        let c = self.h.column(2).into_owned();
        let ax = a.norm();
        let ahat = a / ax;
        let bx = b.dot(&ahat);
        let by = ahat.cross(&b).norm();
        let cx = c.dot(&ahat);
        let cy = (b.dot(&c) - bx * cx) / by;
        let cz2 = c.norm_squared() - cx * cx - cy * cy;
        if !(ax > 0.0 && by > 0.0 && cz2 > 0.0) || self.h.determinant() <= 0.0 {
            return Err(Error::numerical("LAMMPS data file", "degenerate or left-handed cell"));
        }
        let cz = cz2.sqrt();
        let hl = Matrix3::new(ax, bx, cx, 0.0, by, cy, 0.0, 0.0, cz);
        let r = hl * self.h.try_inverse().ok_or_else(|| Error::numerical("LAMMPS data file", "singular cell"))?;
        let mut s = String::new();
        s.push_str("matpipe cell (atom_style atomic; units metal: Å)\n\n");
        s.push_str(&format!("{} atoms\n{} atom types\n\n", self.len(), types.len()));
        s.push_str(&format!("0 {ax:.12} xlo xhi\n0 {by:.12} ylo yhi\n0 {cz:.12} zlo zhi\n{bx:.12} {cx:.12} {cy:.12} xy xz yz\n\n"));
        s.push_str("Masses\n\n");
        for (i, t) in types.iter().enumerate() {
            s.push_str(&format!("{} {}\n", i + 1, t.mass()));
        }
        s.push_str("\nAtoms # atomic\n\n");
        for (i, (f, e)) in self.frac.iter().zip(&self.species).enumerate() {
            let t = types.iter().position(|x| x == e).ok_or_else(|| {
                Error::invalid("types", format!("species {e:?} of atom {} has no LAMMPS type", i + 1))
            })?;
            let p = hl * f;
            s.push_str(&format!("{} {} {:.12} {:.12} {:.12}\n", i + 1, t + 1, p.x, p.y, p.z));
        }
        Ok((s, r))
    }

    /// Neighbour shells of the FCC sites: `shells[s][i]` lists the neighbours of atom i
    /// in shell s+1 (|r|² = 2(s+1)·(a/2)²), for the shells whose vectors are shorter
    /// than half the box (no minimum-image ambiguity).
    pub fn shells(&self, nshell: usize) -> Result<Vec<Vec<Vec<usize>>>> {
        let l = 2 * self.n as i64;
        // Largest usable shell: every vector of r² = 2s has components ≤ floor(sqrt(2s)) < l/2.
        let max_ok = (1..=nshell).take_while(|s| ((2 * s) as f64).sqrt().floor() < (l as f64) / 2.0).count();
        if max_ok < nshell {
            return Err(Error::invalid(
                "shells",
                format!("{nshell} shells do not fit a {0}×{0}×{0} cell without image ambiguity (at most {max_ok})", self.n),
            ));
        }
        let n = self.len();
        let mut out = vec![vec![Vec::new(); n]; nshell];
        let mi = |d: i64| {
            let mut d = d.rem_euclid(l);
            if d > l / 2 {
                d -= l;
            }
            d
        };
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let d: Vec<i64> = (0..3).map(|k| mi(self.half[j][k] - self.half[i][k])).collect();
                let r2 = d.iter().map(|x| x * x).sum::<i64>();
                if r2 % 2 == 0 {
                    let s = (r2 / 2) as usize;
                    if (1..=nshell).contains(&s) {
                        out[s - 1][i].push(j);
                    }
                }
            }
        }
        Ok(out)
    }
}

/// Pair correlations Π_s of `species` on `shells` (σ = +1 Ni, −1 Cr).
pub fn pair_correlations(species: &[Element], shells: &[Vec<Vec<usize>>]) -> Vec<f64> {
    let sig: Vec<f64> = species.iter().map(|e| if *e == Element::Ni { 1.0 } else { -1.0 }).collect();
    shells
        .iter()
        .map(|sh| {
            let (mut sum, mut cnt) = (0.0, 0usize);
            for (i, nb) in sh.iter().enumerate() {
                for &j in nb {
                    sum += sig[i] * sig[j];
                    cnt += 1;
                }
            }
            if cnt == 0 {
                0.0
            } else {
                sum / cnt as f64
            }
        })
        .collect()
}

/// Q = Σ_s (Π_s − (1−2c)²)²: distance of the pair correlations from the random alloy's.
pub fn sqs_objective(pi: &[f64], c: f64) -> f64 {
    let t = (1.0 - 2.0 * c).powi(2);
    pi.iter().map(|p| (p - t).powi(2)).sum()
}

/// Result of [`sqs`].
#[derive(Debug, Clone)]
pub struct Sqs {
    /// The SQS cell.
    pub cell: Cell,
    /// Its pair correlations, shells 1..
    pub pi: Vec<f64>,
    /// Objective Q of the start (random) and the end.
    pub q_start: f64,
    /// Objective at the end.
    pub q_end: f64,
    /// Accepted swaps.
    pub accepted: usize,
}

/// SQS by reverse Monte Carlo on the first `nshell` pair correlations, starting from a
/// random arrangement with Cr fraction `x_cr`, `sweeps` trial swaps per atom.
pub fn sqs(n: usize, a: f64, x_cr: f64, nshell: usize, sweeps: usize, rng: &mut ChaCha8Rng) -> Result<Sqs> {
    let mut cell = Cell::fcc(n, a)?;
    cell.randomise(x_cr, rng)?;
    let shells = cell.shells(nshell)?;
    let natoms = cell.len();
    let c = cell.count(Element::Cr) as f64 / natoms as f64;
    let target = (1.0 - 2.0 * c).powi(2);
    let mut sig: Vec<f64> = cell.species.iter().map(|e| if *e == Element::Ni { 1.0 } else { -1.0 }).collect();
    // Running sums S_s = Σ_i Σ_{j∈N_s(i)} σ_i σ_j (each pair twice) and pair counts.
    let counts: Vec<f64> = shells.iter().map(|sh| sh.iter().map(|v| v.len()).sum::<usize>() as f64).collect();
    let mut sums: Vec<f64> = shells
        .iter()
        .map(|sh| sh.iter().enumerate().map(|(i, nb)| nb.iter().map(|&j| sig[i] * sig[j]).sum::<f64>()).sum())
        .collect();
    let q_of = |sums: &[f64]| -> f64 { sums.iter().zip(&counts).map(|(s, n)| (s / n - target).powi(2)).sum() };
    let q_start = q_of(&sums);
    let mut q = q_start;
    let ni_sites: Vec<usize> = (0..natoms).filter(|&i| sig[i] > 0.0).collect();
    let cr_sites: Vec<usize> = (0..natoms).filter(|&i| sig[i] < 0.0).collect();
    if ni_sites.is_empty() || cr_sites.is_empty() {
        return Ok(Sqs { pi: pair_correlations(&cell.species, &shells), cell, q_start, q_end: q_start, accepted: 0 });
    }
    let (mut ni_sites, mut cr_sites) = (ni_sites, cr_sites);
    let flip = |sig: &mut [f64], sums: &mut [f64], i: usize| {
        for (s, sh) in shells.iter().enumerate() {
            let local: f64 = sh[i].iter().map(|&j| sig[j]).sum();
            // Pair (i,j) appears twice in S_s.
            sums[s] -= 4.0 * sig[i] * local;
        }
        sig[i] = -sig[i];
    };
    let trials = sweeps * natoms;
    let tau0 = 1e-4;
    let mut accepted = 0;
    for t in 0..trials {
        let tau = tau0 * (1.0 - t as f64 / trials as f64) + 1e-12;
        let a_ = rng.gen_range(0..ni_sites.len());
        let b_ = rng.gen_range(0..cr_sites.len());
        let (i, j) = (ni_sites[a_], cr_sites[b_]);
        let old = sums.clone();
        flip(&mut sig, &mut sums, i);
        flip(&mut sig, &mut sums, j);
        let qn = q_of(&sums);
        let dq = qn - q;
        if dq <= 0.0 || rng.gen::<f64>() < (-dq / tau).exp() {
            q = qn;
            ni_sites[a_] = j;
            cr_sites[b_] = i;
            accepted += 1;
        } else {
            sig[i] = -sig[i];
            sig[j] = -sig[j];
            sums = old;
        }
    }
    cell.species = sig.iter().map(|s| if *s > 0.0 { Element::Ni } else { Element::Cr }).collect();
    let pi = pair_correlations(&cell.species, &shells);
    let q_end = sqs_objective(&pi, c);
    Ok(Sqs { cell, pi, q_start, q_end, accepted })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fcc_shell_counts_are_12_6_24_12() {
        let c = Cell::fcc(3, 3.52).unwrap();
        assert_eq!(c.len(), 108);
        let sh = c.shells(4).unwrap();
        for (s, want) in [12, 6, 24, 12].iter().enumerate() {
            assert!(sh[s].iter().all(|v| v.len() == *want), "shell {}", s + 1);
        }
        assert!(c.shells(5).is_err());
    }

    #[test]
    fn twenty_weight_percent_cr_is_22_atomic_percent() {
        let x = atomic_fraction_cr(0.20);
        assert!((x - 0.2201).abs() < 5e-4, "{x}");
    }

    #[test]
    fn sqs_beats_random_draws_and_keeps_composition() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let x = atomic_fraction_cr(0.2);
        let s = sqs(3, 3.52, x, 4, 50, &mut rng).unwrap();
        assert_eq!(s.cell.count(Element::Cr), 24);
        let shells = s.cell.shells(4).unwrap();
        let c = 24.0 / 108.0;
        // Running sums agree with a fresh count.
        assert!((sqs_objective(&pair_correlations(&s.cell.species, &shells), c) - s.q_end).abs() < 1e-12);
        let mut worse = 0;
        for k in 0..20 {
            let mut cell = Cell::fcc(3, 3.52).unwrap();
            cell.randomise(x, &mut ChaCha8Rng::seed_from_u64(100 + k)).unwrap();
            let q = sqs_objective(&pair_correlations(&cell.species, &shells), c);
            if q > s.q_end {
                worse += 1;
            }
        }
        assert_eq!(worse, 20, "SQS Q = {} should beat every random draw", s.q_end);
    }

    #[test]
    fn lammps_box_is_a_rotation_of_the_cell() {
        let c = Cell::fcc(1, 3.52).unwrap();
        let e = 0.01;
        let f = Matrix3::new(1.0, e, 0.0, e, 1.0, 0.0, 0.0, 0.0, 1.0 + e * e / (1.0 - e * e));
        let d = c.deformed(&f);
        let (_, r) = d.lammps_data(&[Element::Ni]).unwrap();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }
}
