//! The `elastic` pipeline stage.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// `[elastic]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {}

/// The `elastic` stage.
pub struct ElasticStage;

impl Stage for ElasticStage {
    fn name(&self) -> &'static str {
        "elastic"
    }
    fn summary(&self) -> &'static str {
        "elastic (under construction)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("elastic")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Err(Error::stage("elastic", "not built yet"))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}
