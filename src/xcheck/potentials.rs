//! Interatomic potentials for the LAMMPS cross-checks, each with its published source.
//!
//! | name | style | elements | source |
//! |---|---|---|---|
//! | `ni99` | eam/alloy | Ni | Mishin, Farkas, Mehl, Papaconstantopoulos, Phys. Rev. B 59, 3393 (1999); file `Ni99.eam.alloy` (NIST IPR, converted by C. A. Becker), shipped in `data/xcheck/potentials/` |
//! | `ni_u3` | eam | Ni | Foiles, Baskes, Daw, Phys. Rev. B 33, 7983 (1986), "universal 3"; `Ni_u3.eam` from the LAMMPS distribution |
//! | `ni_smf7` | eam | Ni | Foiles, Phys. Rev. B 32, 7685 (1985); `Ni_smf7.eam` from the LAMMPS distribution |
//! | `meam2nn` | meam | Ni, Cr | 2NN-MEAM library of Wang, Kwon, Kim et al., npj Comput. Mater. 9, 60 (2023); `library_2nn.meam` + `MoCoNiVFeAlCr_2nn.meam` from the LAMMPS distribution |
//!
//! Files are looked up in `data/xcheck/potentials/` first, then in the potentials
//! folder of the LAMMPS that was found (the wheel's `share/lammps/potentials`, or
//! `/usr/share/lammps/potentials` for Debian).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Chemical elements used in the cross-checks (LAMMPS atom types in this order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Element {
    /// Nickel.
    Ni,
    /// Chromium.
    Cr,
}

impl Element {
    /// Symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Element::Ni => "Ni",
            Element::Cr => "Cr",
        }
    }
    /// Atomic number.
    pub fn z(self) -> i32 {
        match self {
            Element::Ni => 28,
            Element::Cr => 24,
        }
    }
    /// Atomic mass, g/mol.
    pub fn mass(self) -> f64 {
        match self {
            Element::Ni => 58.6934,
            Element::Cr => 51.9961,
        }
    }
}

/// One potential.
#[derive(Debug, Clone)]
pub struct Potential {
    /// Short name used in scenes and on the command line.
    pub name: &'static str,
    /// LAMMPS `pair_style`.
    pub style: &'static str,
    /// Elements it covers.
    pub elements: &'static [Element],
    /// The files it needs.
    pub files: &'static [&'static str],
    /// Citation.
    pub source: &'static str,
    /// Equilibrium FCC Ni lattice parameter of this potential, Å (starting guess; the
    /// 0 K runs relax it).
    pub a0_ni: f64,
}

/// Every potential the stage knows.
pub const ALL: &[Potential] = &[
    Potential {
        name: "ni99",
        style: "eam/alloy",
        elements: &[Element::Ni],
        files: &["Ni99.eam.alloy"],
        source: "Mishin et al., Phys. Rev. B 59, 3393 (1999) (Ni99.eam.alloy)",
        a0_ni: 3.52,
    },
    Potential {
        name: "ni_u3",
        style: "eam",
        elements: &[Element::Ni],
        files: &["Ni_u3.eam"],
        source: "Foiles, Baskes, Daw, Phys. Rev. B 33, 7983 (1986) (Ni_u3.eam)",
        a0_ni: 3.52,
    },
    Potential {
        name: "ni_smf7",
        style: "eam",
        elements: &[Element::Ni],
        files: &["Ni_smf7.eam"],
        source: "Foiles, Phys. Rev. B 32, 7685 (1985) (Ni_smf7.eam)",
        a0_ni: 3.52,
    },
    Potential {
        name: "meam2nn",
        style: "meam",
        elements: &[Element::Ni, Element::Cr],
        files: &["library_2nn.meam", "MoCoNiVFeAlCr_2nn.meam"],
        source: "2NN-MEAM, Wang, Kwon, Kim et al., npj Comput. Mater. 9, 60 (2023) (MoCoNiVFeAlCr_2nn.meam)",
        a0_ni: 3.52,
    },
];

/// The potential called `name` (as users write it: `Ni99` is `ni99`, see
/// [`crate::names`]); an unknown name's error lists the potentials.
pub fn by_name(name: &str) -> Result<&'static Potential> {
    let names: Vec<&str> = ALL.iter().map(|p| p.name).collect();
    crate::names::position("potential", name, &names).map(|i| &ALL[i]).map_err(|e| Error::invalid("potential", e.to_string()))
}

impl Potential {
    /// Does it cover every element of `els`?
    pub fn covers(&self, els: &[Element]) -> bool {
        els.iter().all(|e| self.elements.contains(e))
    }

    /// Resolve its files: `data/xcheck/potentials/` under `root`, then `lammps_dir`.
    pub fn resolve(&self, root: &Path, lammps_dir: Option<&Path>) -> Result<Vec<PathBuf>> {
        self.files
            .iter()
            .map(|f| {
                let local = root.join("data/xcheck/potentials").join(f);
                if local.is_file() {
                    return Ok(local);
                }
                if let Some(d) = lammps_dir {
                    let p = d.join(f);
                    if p.is_file() {
                        return Ok(p);
                    }
                }
                Err(Error::external(
                    "lammps",
                    format!(
                        "potential `{}` needs `{f}`, found neither in data/xcheck/potentials nor in {}",
                        self.name,
                        lammps_dir.map(|d| d.display().to_string()).unwrap_or_else(|| "(no LAMMPS potentials folder)".into())
                    ),
                ))
            })
            .collect()
    }

    /// The `pair_style`/`pair_coeff` lines for atom types `types` (in LAMMPS type order).
    pub fn pair_lines(&self, files: &[PathBuf], types: &[Element]) -> Result<String> {
        if !self.covers(types) {
            return Err(Error::invalid(
                "potential",
                format!("`{}` covers {:?}, not {:?}", self.name, self.elements, types),
            ));
        }
        let syms: Vec<&str> = types.iter().map(|e| e.symbol()).collect();
        let q = |p: &PathBuf| p.display().to_string();
        Ok(match self.style {
            "eam/alloy" => format!("pair_style eam/alloy\npair_coeff * * {} {}\n", q(&files[0]), syms.join(" ")),
            "eam" => {
                // Funcfl files: one per type, single-element only.
                format!("pair_style eam\npair_coeff * * {}\n", q(&files[0]))
            }
            "meam" => format!(
                "pair_style meam\npair_coeff * * {} Mo Co Ni V Fe Al Cr {} {}\n",
                q(&files[0]),
                q(&files[1]),
                syms.join(" ")
            ),
            s => return Err(Error::invalid("potential", format!("unsupported style {s}"))),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_unknown_is_refused() {
        for (i, a) in ALL.iter().enumerate() {
            for b in &ALL[i + 1..] {
                assert_ne!(a.name, b.name);
            }
        }
        let e = by_name("ni00").unwrap_err().to_string();
        assert!(e.contains("ni99") && e.contains("meam2nn"), "{e}");
    }

    #[test]
    fn eam_refuses_an_alloy_it_does_not_cover() {
        let p = by_name("ni99").unwrap();
        assert!(p.pair_lines(&[PathBuf::from("x")], &[Element::Ni, Element::Cr]).is_err());
        let m = by_name("meam2nn").unwrap();
        let s = m.pair_lines(&[PathBuf::from("lib"), PathBuf::from("par")], &[Element::Ni, Element::Cr]).unwrap();
        assert!(s.contains("lib Mo Co Ni V Fe Al Cr par Ni Cr"), "{s}");
    }
}
