//! Stage `elastic`: single-crystal elastic constants of a cubic metal.
//!
//! * [`energy_strain`]: C₁₁, C₁₂, C₄₄ at 0 K from DFT energy–strain data (seed Eq. 9–18),
//!   with [`eos`] for the bulk modulus (polynomial curvature and Birch–Murnaghan).
//! * [`wachtman`]: temperature dependence C(T) = C⁰ − B·T·exp(−T_M/T) (seed Eq. 20).
//! * [`cubic`]: derived moduli, Voigt/Reuss/Hill averages, directional Young's
//!   modulus, Born stability and the Mandel-notation stiffness.
//! * [`io`] and [`vasp`]: input files (energy–strain CSV, direct constants,
//!   temperature series, VASP `vasprun.xml`/`OUTCAR` and folders of runs).
//! * [`stage`]: the pipeline stage and its report.

pub mod cubic;
pub mod energy_strain;
pub mod eos;
pub mod lsq;
pub mod wachtman;

mod stage;
pub use stage::ElasticStage;
