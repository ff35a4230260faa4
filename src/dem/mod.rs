//! Stage `dem` and the bonded-particle DEM engine (under construction).

pub mod anisotropy;
mod stage;
pub use stage::DemStage;
