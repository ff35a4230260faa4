//! The `micro` pipeline stage.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// `[micro]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {}

/// The `micro` stage.
pub struct MicroStage;

impl Stage for MicroStage {
    fn name(&self) -> &'static str {
        "micro"
    }
    fn summary(&self) -> &'static str {
        "micro (under construction)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("micro")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Err(Error::stage("micro", "not built yet"))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}
