//! The `xcheck` pipeline stage.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};
use crate::report::Block;

/// `[xcheck]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {}

/// The `xcheck` stage.
pub struct XcheckStage;

impl Stage for XcheckStage {
    fn name(&self) -> &'static str {
        "xcheck"
    }
    fn summary(&self) -> &'static str {
        "xcheck (under construction)"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: Params = scene.section("xcheck")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        Err(Error::stage("xcheck", "not built yet"))
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
}
