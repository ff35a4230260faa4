//! Stage `calibrate`: the elastic stage's target cubic constants → parameters of the
//! DEM's cubic bond-stiffness model (the model itself lives in
//! [`crate::dem::anisotropy`]).

mod stage;
pub use stage::{read_target, CalibrateStage, Params};
