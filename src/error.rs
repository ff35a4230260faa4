//! The library's error type.
//!
//! Every error names *where* the trouble is: the file (scene, data file, VASP run,
//! LAMMPS log), the line or row when there is one, and the key or field. Numerical
//! trouble (singular fit, unstable time step, NaN) has its own variant so that it is
//! never confused with bad input.

use std::path::{Path, PathBuf};

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file is malformed: unknown key, wrong type, missing file, value out of range.
    #[error("{file}: key `{key}`: {msg}")]
    Scene { file: PathBuf, key: String, msg: String },

    /// An input data file is malformed. `line` is 1-based (physical line in the file),
    /// `field` names the column, key or record.
    #[error("{}", fmt_input(file, *line, field.as_deref(), msg))]
    Input { file: PathBuf, line: Option<usize>, field: Option<String>, msg: String },

    /// Numerical trouble detected in a computation (singular fit, non-finite value,
    /// unstable time step, non-positive-definite stiffness, ...).
    #[error("numerical problem in {context}: {msg}")]
    Numerical { context: String, msg: String },

    /// A caller passed an argument outside the domain of a function.
    #[error("invalid argument `{name}`: {msg}")]
    Invalid { name: String, msg: String },

    /// A file-system operation failed.
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, #[source] source: std::io::Error },

    /// An external tool (LAMMPS, PySCF, ...) is missing or failed.
    #[error("{tool}: {msg}")]
    External { tool: String, msg: String },

    /// A pipeline stage failed or could not be run.
    #[error("stage `{stage}`: {msg}")]
    Stage { stage: String, msg: String },
}

fn fmt_input(file: &Path, line: Option<usize>, field: Option<&str>, msg: &str) -> String {
    let mut s = file.display().to_string();
    if let Some(l) = line {
        s.push_str(&format!(", line {l}"));
    }
    if let Some(f) = field {
        s.push_str(&format!(", field `{f}`"));
    }
    s.push_str(": ");
    s.push_str(msg);
    s
}

impl Error {
    /// Scene error helper.
    pub fn scene(file: impl Into<PathBuf>, key: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Scene { file: file.into(), key: key.into(), msg: msg.into() }
    }
    /// Input-file error helper.
    pub fn input(
        file: impl Into<PathBuf>,
        line: Option<usize>,
        field: Option<&str>,
        msg: impl Into<String>,
    ) -> Self {
        Error::Input { file: file.into(), line, field: field.map(str::to_owned), msg: msg.into() }
    }
    /// Numerical-trouble helper.
    pub fn numerical(context: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Numerical { context: context.into(), msg: msg.into() }
    }
    /// Invalid-argument helper.
    pub fn invalid(name: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Invalid { name: name.into(), msg: msg.into() }
    }
    /// I/O error helper.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
    /// External-tool helper.
    pub fn external(tool: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::External { tool: tool.into(), msg: msg.into() }
    }
    /// Stage-failure helper.
    pub fn stage(stage: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Stage { stage: stage.into(), msg: msg.into() }
    }
}

/// Refuse a non-finite number, naming what it is.
pub fn ensure_finite(context: &str, what: &str, x: f64) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::numerical(context, format!("{what} is not finite ({x})")))
    }
}
