//! The stages matpipe ships, in their canonical order.

use super::stage::Stage;

/// Every stage, in canonical order (ties in the dependency order follow this list).
pub fn registry() -> Vec<Box<dyn Stage>> {
    vec![
        Box::new(crate::elastic::ElasticStage),
        Box::new(crate::micro::MicroStage),
        Box::new(crate::tensile::TensileStage),
        Box::new(crate::calibrate::CalibrateStage),
        Box::new(crate::dem::DemStage),
        Box::new(crate::xcheck::XcheckStage),
        Box::new(crate::report::ReportStage),
    ]
}

/// Names of the registered stages.
pub fn stage_names() -> Vec<&'static str> {
    registry().iter().map(|s| s.name()).collect()
}
