//! # matpipe
//!
//! From ab-initio and laboratory inputs to a calibrated, validated Discrete Element
//! Method model of a metal. The pipeline's stages (one module each):
//!
//! | module | stage |
//! |---|---|
//! | [`elastic`] | single-crystal C11, C12, C44 from DFT energy–strain data, Wachtman extrapolation to temperature, polycrystal averages, stability |
//! | [`micro`] | EBSD maps → grains, twins, statistics, Taylor factor, 3-D Laguerre polycrystal |
//! | [`tensile`] | stress–strain curves → E, proportional limit (R² procedure), CRSS, yield, UTS, hardening, serrations, creep |
//! | [`calibrate`] | targets → DEM parameters (cubic bond-stiffness model) |
//! | [`dem`] | the bonded-particle DEM engine and its tests |
//! | [`xcheck`] | LAMMPS EAM/MEAM and PySCF cross-checks |
//! | [`report`] | generated validation reports |
//!
//! [`pipeline`] is the engine that runs them; [`io`] and [`plot`] are shared output
//! helpers, [`names`] the one rule by which user-facing names are matched. Units are
//! SI inside the code; every input and output boundary states its
//! unit (column names such as `E_GPa`).

pub mod error;
pub mod io;
pub mod names;
pub mod pipeline;
pub mod plot;
pub mod report;

pub mod calibrate;
pub mod dem;
pub mod elastic;
pub mod micro;
pub mod tensile;
pub mod xcheck;

pub use error::{Error, Result};
