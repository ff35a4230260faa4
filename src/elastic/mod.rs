//! Stage `elastic` (under construction).

mod stage;
pub use stage::ElasticStage;
