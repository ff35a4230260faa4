//! Stage `micro` (under construction).

mod stage;
pub use stage::MicroStage;
