//! Validation reports: every result beside its reference, with its error and its cost.
//!
//! Stages contribute a section through [`crate::pipeline::Stage::report`], as a list of
//! [`Block`]s built from their outputs on disk. The report stage renders all sections
//! of the stages that have outputs into `index.html` (self-contained: PNGs embedded as
//! data URIs) and `report.md` (PNGs copied into `img/`), plus a table of wall time per
//! stage. A stage that is not in the scene has no section.

mod render;
mod stage;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use render::render;
pub use stage::ReportStage;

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
}

impl Comparison {
    /// New comparison.
    pub fn new(quantity: &str, unit: &str, value: f64, reference: Option<f64>, source: &str) -> Self {
        Self { quantity: quantity.into(), unit: unit.into(), value, uncertainty: None, reference, source: source.into() }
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
}
