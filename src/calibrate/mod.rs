//! Stage `calibrate`: the elastic stage's target cubic constants → parameters of the
//! DEM's cubic bond-stiffness model (the stiffness functions live with the engine in
//! [`crate::dem::anisotropy`]; the machinery that measures and inverts them is
//! [`cubic`]).

pub mod cubic;
pub mod plastic;
mod stage;
pub use stage::{read_target, CalibrateStage, Params};
