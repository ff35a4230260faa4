//! Validation reports: every result beside its reference, with its error and its cost.
//!
//! Stages contribute a section through [`crate::pipeline::Stage::report`], as a list of
//! [`Block`]s built from their outputs on disk. The report stage renders all sections
//! of the stages that have outputs into `index.html` and `report.md`, both linking the
//! figures copied into `img/<stage>/` (the SVG where the stage wrote one smaller than
//! its PNG, else the full-resolution PNG). A stage that is not in the scene has no
//! section; each section names its upstream stages and whether this scene supplies them.
//!
//! At the top: the summary, every [`Comparison`] given a tolerance with
//! [`Comparison::within`] and its [`Verdict`] (|rel. error| ≤ tolerance: matches; else
//! differs; no reference value: no reference), then the wall time per stage.

mod render;
mod stage;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use render::{render, summary_rows, SummaryRow};
pub use stage::ReportStage;

/// The first words of the line under each stage heading that names its upstream stages.
pub const UPSTREAM_PREFIX: &str = "Upstream: ";

/// The line under a stage's heading: each of its [`crate::pipeline::Dep`]s, required or
/// optional, and whether this scene supplies it ("used") or not ("not in this scene":
/// an optional upstream the stage went without). Derived from `deps()` and the scene's
/// stage list, so it follows the stages' declarations.
pub fn upstream_line(deps: &[crate::pipeline::Dep], scene: &crate::pipeline::Scene) -> String {
    if deps.is_empty() {
        return format!("{UPSTREAM_PREFIX}none (a source stage: it reads only its own inputs).");
    }
    let items: Vec<String> = deps
        .iter()
        .map(|d| {
            let kind = if d.required { "required" } else { "optional" };
            let state = if scene.has_stage(d.stage) { "used" } else { "not in this scene" };
            format!("{} ({kind}, {state})", d.stage)
        })
        .collect();
    format!("{UPSTREAM_PREFIX}{}.", items.join(", "))
}

/// A result beside its reference value.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Comparison {
    /// What is compared, e.g. "C11 (873 K)".
    pub quantity: String,
    /// Unit of `value` and `reference`, e.g. "GPa".
    pub unit: String,
    /// Our value.
    pub value: f64,
    /// Its standard uncertainty, if known.
    pub uncertainty: Option<f64>,
    /// The reference value, if there is one.
    pub reference: Option<f64>,
    /// Where the reference comes from ("seed Table 7", "Alers 1960").
    pub source: String,
    /// Relative tolerance on |value − reference|/|reference| (0.05 = 5 %): a row with one
    /// goes into the report's summary with a [`Verdict`]. `None`: shown in its section only.
    #[serde(default)]
    pub tolerance: Option<f64>,
}

/// A summary row's verdict (see [`Comparison::verdict`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    /// |rel. error| ≤ tolerance.
    Matches,
    /// |rel. error| > tolerance, or the value is not a finite number.
    Differs,
    /// A tolerance but no reference value to hold the value against.
    NoReference,
}

impl Verdict {
    /// The word shown in the summary.
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Matches => "matches",
            Verdict::Differs => "differs",
            Verdict::NoReference => "no reference",
        }
    }
}

impl Comparison {
    /// New comparison.
    pub fn new(quantity: &str, unit: &str, value: f64, reference: Option<f64>, source: &str) -> Self {
        Self { quantity: quantity.into(), unit: unit.into(), value, uncertainty: None, reference, source: source.into(), tolerance: None }
    }
    /// With a relative tolerance (0.05 = 5 %): the row goes into the report's summary,
    /// matching when |value − reference| ≤ rel_tol·|reference|.
    pub fn within(mut self, rel_tol: f64) -> Self {
        self.tolerance = Some(rel_tol);
        self
    }
    /// The verdict of a row with a tolerance (`None` without one). A zero reference has
    /// no relative error; it is then held to |value| ≤ rel_tol as an absolute bound.
    pub fn verdict(&self) -> Option<Verdict> {
        let tol = self.tolerance?;
        let Some(r) = self.reference.filter(|r| r.is_finite()) else { return Some(Verdict::NoReference) };
        let err = if r == 0.0 { self.value.abs() } else { ((self.value - r) / r).abs() };
        Some(if err.is_finite() && err <= tol { Verdict::Matches } else { Verdict::Differs })
    }
    /// With an uncertainty.
    pub fn pm(mut self, u: f64) -> Self {
        self.uncertainty = Some(u);
        self
    }
    /// Relative error (value − reference)/reference.
    pub fn rel_err(&self) -> Option<f64> {
        self.reference.filter(|r| *r != 0.0).map(|r| (self.value - r) / r)
    }
}

/// One piece of a report section.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub enum Block {
    /// A sub-heading.
    Heading(String),
    /// A paragraph (plain text).
    Text(String),
    /// A warning shown prominently (extrapolation, unreachable target, ...).
    Warning(String),
    /// A table of strings.
    Table { caption: String, header: Vec<String>, rows: Vec<Vec<String>> },
    /// Results beside references with relative errors.
    Comparisons { caption: String, rows: Vec<Comparison> },
    /// A PNG inside the stage's output folder.
    Image { path: PathBuf, caption: String },
}

/// A stage's section.
#[derive(Debug, Clone)]
pub struct Section {
    /// Stage name.
    pub stage: String,
    /// Section title.
    pub title: String,
    /// Content.
    pub blocks: Vec<Block>,
    /// The stage's output folder.
    pub dir: PathBuf,
}

/// Wall time of one stage (from its manifest).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StageTiming {
    /// Stage name.
    pub stage: String,
    /// Wall time, s.
    pub wall_s: f64,
    /// Threads used.
    pub threads: usize,
}

/// Format a number with `sig` significant digits (no exponent for ordinary sizes).
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..=6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{:.*}", decimals, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_error_and_formatting() {
        let c = Comparison::new("E", "GPa", 210.0, Some(200.0), "ref");
        assert!((c.rel_err().unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(Comparison::new("E", "GPa", 1.0, None, "").rel_err(), None);
        assert_eq!(fmt_sig(123.456, 4), "123.5");
        assert_eq!(fmt_sig(0.0012345, 3), "0.00123");
        assert_eq!(fmt_sig(1.5e-9, 2), "1.5e-9");
    }

    #[test]
    fn verdict_follows_the_tolerance() {
        let c = Comparison::new("E", "GPa", 210.0, Some(200.0), "ref");
        assert_eq!(c.verdict(), None);
        assert_eq!(c.clone().within(0.05).verdict(), Some(Verdict::Matches));
        assert_eq!(c.clone().within(0.049).verdict(), Some(Verdict::Differs));
        assert_eq!(Comparison::new("E", "GPa", 210.0, None, "").within(0.05).verdict(), Some(Verdict::NoReference));
        assert_eq!(Comparison::new("E", "GPa", f64::NAN, Some(200.0), "").within(0.05).verdict(), Some(Verdict::Differs));
        assert_eq!(Comparison::new("dev", "", 0.01, Some(0.0), "").within(0.02).verdict(), Some(Verdict::Matches));
        assert_eq!(Comparison::new("dev", "", -0.03, Some(0.0), "").within(0.02).verdict(), Some(Verdict::Differs));
    }
}
