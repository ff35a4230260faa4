//! The `dem` pipeline stage.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// `[dem]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {}

/// The `dem` stage.
pub struct DemStage;

impl Stage for DemStage {
    fn name(&self) -> &'static str {
        "dem"
    }
    fn summary(&self) -> &'static str {
        "dem (under construction)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("dem")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Err(Error::stage("dem", "not built yet"))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}
