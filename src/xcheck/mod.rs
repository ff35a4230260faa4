//! Stage `xcheck` (under construction).

mod stage;
pub use stage::XcheckStage;
