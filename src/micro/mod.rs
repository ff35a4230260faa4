//! Stage `micro`: EBSD maps → grains, twins and statistics; the Taylor factor; a 3-D
//! Laguerre polycrystal that reproduces the measured microstructure (seed §2.1.5,
//! §2.1.10, §2.2.2; Figures 5–8, 25–28, 31).
//!
//! | module | concept |
//! |---|---|
//! | [`quat`] | unit quaternions |
//! | [`orientation`] | Bunge Euler angles, cubic symmetry, disorientation, mean orientation, IPF |
//! | [`csl`] | Σ3 / Σ9 boundaries, Brandon criterion |
//! | [`ebsd`] | `.ang`, `.ctf`, `.cpr/.crc` and column text readers (docs/ebsd.md) |
//! | [`grains`] | segmentation, twin merging |
//! | [`stats`] | size/shape distributions, log-normal fit, ellipse fit, KS and L2 distances |
//! | [`texture`] | pole figures, inverse pole figures, fibre strength |
//! | [`mackenzie`] | the random-texture disorientation distribution |
//! | [`taylor`] | full-constraints Taylor factor (LP) |
//! | [`analysis`] | a map's complete statistics (what `matpipe micro ebsd` prints) |
//! | [`tessellation`] | the fitted 3-D Laguerre polycrystal and its point → grain lookup |

pub mod analysis;
pub mod csl;
pub mod ebsd;
pub mod grains;
pub mod inputs;
pub mod mackenzie;
pub mod orientation;
pub mod quat;
pub mod stats;
pub mod taylor;
pub mod tessellation;
pub mod texture;

mod plots;
mod stage;
pub use stage::{phase_id, MicroStage};
