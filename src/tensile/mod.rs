//! Stage `tensile` (under construction).

mod stage;
pub use stage::TensileStage;
