//! The pipeline engine: scenes, stages, the dependency graph and the content-hash cache.
//!
//! - [`scene`]: scene files (which stages, inputs, parameters) and their checking;
//! - [`stage`]: the [`Stage`] trait every stage implements;
//! - [`manifest`]: `manifest.json`, freshness and the reasons to rerun;
//! - [`engine`]: ordering, running, atomic commits, failure isolation, status and DAG;
//! - [`registry`]: the stages matpipe ships.

pub mod engine;
pub mod manifest;
pub mod registry;
pub mod scene;
pub mod stage;

pub use engine::{build_id, Engine, Outcome, RunOptions, Summary, CODE_ID, GIT_REV, VERSION};
pub use manifest::{Manifest, Reason};
pub use registry::registry;
pub use scene::Scene;
pub use stage::{normalise, Configured, Dep, ReportContext, RunContext, Stage};
