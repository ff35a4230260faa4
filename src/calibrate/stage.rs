//! The `calibrate` pipeline stage.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// `[calibrate]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {}

/// The `calibrate` stage.
pub struct CalibrateStage;

impl Stage for CalibrateStage {
    fn name(&self) -> &'static str {
        "calibrate"
    }
    fn summary(&self) -> &'static str {
        "calibrate (under construction)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("calibrate")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Err(Error::stage("calibrate", "not built yet"))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}
