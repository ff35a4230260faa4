//! Stage `calibrate` (under construction).

mod stage;
pub use stage::CalibrateStage;
