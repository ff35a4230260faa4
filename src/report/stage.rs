//! The `report` stage: renders every other stage's section (see [`super::render`]).

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::pipeline::{normalise, Configured, Dep, ReportContext, RunContext, Scene, Stage};

use super::Block;

/// `[report]` parameters.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportParams {}

/// The report stage. It depends on every other stage of the scene (the engine wires
/// that), gathers their sections and writes `index.html` and `report.md`; the engine
/// then publishes them to `reports/<scene>/`.
pub struct ReportStage;

impl Stage for ReportStage {
    fn name(&self) -> &'static str {
        "report"
    }
    fn summary(&self) -> &'static str {
        "validation report: every result beside its reference, error and run time"
    }
    fn deps(&self) -> &'static [Dep] {
        &[]
    }
    fn configure(&self, scene: &Scene) -> Result<Configured> {
        let p: ReportParams = scene.section("report")?;
        Ok(Configured { params: normalise(&p), inputs: vec![] })
    }
    fn run(&self, _cfg: &Configured, _ctx: &mut RunContext<'_>) -> Result<()> {
        // The engine renders the report itself (it alone sees every section).
        Ok(())
    }
    fn report(&self, _ctx: &ReportContext<'_>) -> Result<Vec<Block>> {
        Ok(vec![])
    }
    fn is_report(&self) -> bool {
        true
    }
}
