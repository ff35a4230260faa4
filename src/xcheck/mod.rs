//! Stage `xcheck`: LAMMPS EAM/MEAM and PySCF DFT cross-checks of the elastic constants.
//!
//! Cross-checks only: the main pipeline never depends on them. When LAMMPS or PySCF
//! is missing the stage says so in one line ("run scripts/setup.sh to enable") and
//! skips that part.
//!
//! - [`lammps`]: finding and running LAMMPS, decks, log parsing;
//! - [`potentials`]: the EAM/MEAM potentials and their sources;
//! - [`cells`]: FCC cells, random Ni–Cr alloys, SQS by reverse Monte Carlo;
//! - [`symmetry`]: space groups (moyo) and the number of independent constants;
//! - [`elastic_md`]: 0 K energy and stress routes, finite-temperature MD;
//! - [`fits`]: line fits and the bridge to the elastic stage's fitters;
//! - [`pyscf`]: the periodic DFT energy–strain check;
//! - [`stage`]: the pipeline stage (parameters, `run` as its steps, the MD series, the
//!   PySCF plan and runs, plots, report).

pub mod cells;
pub mod elastic_md;
pub mod fits;
pub mod lammps;
pub mod potentials;
pub mod pyscf;
pub mod symmetry;
pub mod stage;
pub use stage::XcheckStage;
