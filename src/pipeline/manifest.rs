//! `manifest.json`: what a stage's outputs were computed from.
//!
//! A stage's outputs in `runs/<scene>/<stage>/` are *fresh* when the manifest beside
//! them records the same matpipe version, the same code (the build's source hash,
//! [`super::engine::CODE_ID`]), the same normalised parameters, the same input-file
//! hashes, the same upstream output digests and output files that still hash as
//! recorded. Anything else is a [`Reason`] to rerun. A manifest written before code ids
//! were recorded has none and is stale ("code changed").

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::io;

/// The manifest file name inside a stage's output folder.
pub const MANIFEST: &str = "manifest.json";

/// The record of one successful stage run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    /// Stage name.
    pub stage: String,
    /// matpipe version that produced the outputs.
    pub matpipe_version: String,
    /// Source hash of the build that produced the outputs ([`super::engine::CODE_ID`],
    /// blake3 over `src/`, `Cargo.toml`, `Cargo.lock` and the included data files);
    /// freshness is keyed on it. `None` in manifests older than the field.
    #[serde(default)]
    pub code_id: Option<String>,
    /// Git revision of that build (`unknown` without git; `-dirty` with uncommitted
    /// changes to the hashed files). Informational: freshness ignores it.
    #[serde(default)]
    pub git_rev: Option<String>,
    /// Normalised parameters.
    pub params: serde_json::Value,
    /// blake3 of the canonical parameter JSON.
    pub params_hash: String,
    /// Input files (root-relative where possible) → blake3.
    pub inputs: BTreeMap<String, String>,
    /// Upstream stage → its outputs digest when this stage ran.
    pub upstream: BTreeMap<String, String>,
    /// Output files (relative to the stage folder) → blake3.
    pub outputs: BTreeMap<String, String>,
    /// blake3 over the sorted (path, hash) list of outputs.
    pub outputs_digest: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Worker threads used.
    pub threads: usize,
    /// Completion time, seconds since the Unix epoch.
    pub finished_unix_s: u64,
}

impl Manifest {
    /// Read `dir/manifest.json` if present and parseable.
    pub fn read(dir: &Path) -> Option<Manifest> {
        io::read_json(&dir.join(MANIFEST)).ok()
    }
}

/// Digest of an outputs map.
pub fn outputs_digest(outputs: &BTreeMap<String, String>) -> String {
    let mut h = blake3::Hasher::new();
    for (k, v) in outputs {
        h.update(k.as_bytes());
        h.update(b"\0");
        h.update(v.as_bytes());
        h.update(b"\n");
    }
    h.finalize().to_hex().to_string()
}

/// Hash every file of `dir` (except the manifest).
pub fn hash_outputs(dir: &Path) -> Result<BTreeMap<String, String>> {
    let mut out = BTreeMap::new();
    for rel in io::list_files(dir)? {
        let key = rel.to_string_lossy().replace('\\', "/");
        if key == MANIFEST {
            continue;
        }
        out.insert(key, io::hash_file(&dir.join(&rel))?);
    }
    Ok(out)
}

/// Hash of canonical parameter JSON.
pub fn params_hash(params: &serde_json::Value) -> String {
    io::hash_bytes(serde_json::to_string(params).unwrap_or_default().as_bytes())
}

/// Why a stage runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// `--force`.
    Forced,
    /// No previous outputs (or an unreadable manifest).
    NoPreviousRun,
    /// A different matpipe version made the outputs.
    VersionChanged { from: String, to: String },
    /// A build of other sources made the outputs (`from`: its code id and git revision,
    /// `None` when the manifest predates code ids); `to`: this build's code id.
    CodeChanged { from: Option<(String, String)>, to: String },
    /// These parameter keys changed (dotted paths).
    ParamChanged(Vec<String>),
    /// An input file's content changed.
    InputChanged(String),
    /// An input file was added to the stage's inputs.
    InputAdded(String),
    /// An input file is no longer used.
    InputRemoved(String),
    /// An upstream stage's outputs changed.
    UpstreamChanged(String),
    /// An upstream stage will rerun (dry run: outputs may change).
    UpstreamWillRun(String),
    /// An upstream stage was added to or removed from the scene.
    UpstreamSetChanged,
    /// An output file is missing.
    OutputMissing(String),
    /// An output file was modified after the run.
    OutputModified(String),
}

impl fmt::Display for Reason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Reason::Forced => write!(f, "forced"),
            Reason::NoPreviousRun => write!(f, "no previous outputs"),
            Reason::VersionChanged { from, to } => write!(f, "matpipe version changed ({from} → {to})"),
            Reason::CodeChanged { from: Some((id, rev)), to } => {
                write!(f, "code changed (build {} of git {rev} → {})", short(id), short(to))
            }
            Reason::CodeChanged { from: None, to } => {
                write!(f, "code changed (outputs from a build that recorded no code id → {})", short(to))
            }
            Reason::ParamChanged(k) => write!(f, "changed parameter {}", k.join(", ")),
            Reason::InputChanged(p) => write!(f, "changed input {p}"),
            Reason::InputAdded(p) => write!(f, "new input {p}"),
            Reason::InputRemoved(p) => write!(f, "input no longer used {p}"),
            Reason::UpstreamChanged(s) => write!(f, "upstream `{s}` changed"),
            Reason::UpstreamWillRun(s) => write!(f, "upstream `{s}` will run"),
            Reason::UpstreamSetChanged => write!(f, "set of upstream stages changed"),
            Reason::OutputMissing(p) => write!(f, "missing output {p}"),
            Reason::OutputModified(p) => write!(f, "output modified {p}"),
        }
    }
}

/// The first 12 hex digits of a code id (as `matpipe --version` shows it).
pub fn short(id: &str) -> &str {
    id.get(..12).unwrap_or(id)
}

/// Dotted paths of the leaves that differ between two JSON values.
pub fn diff_keys(old: &serde_json::Value, new: &serde_json::Value) -> Vec<String> {
    fn go(prefix: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        use serde_json::Value::Object;
        match (a, b) {
            (Object(x), Object(y)) => {
                let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
                for k in keys {
                    let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    match (x.get(k), y.get(k)) {
                        (Some(u), Some(v)) => go(&p, u, v, out),
                        _ => out.push(p),
                    }
                }
            }
            _ if a != b => out.push(if prefix.is_empty() { "(all)".into() } else { prefix.to_owned() }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    go("", old, new, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn diff_keys_reports_nested_leaf_paths() {
        let a = json!({"a": 1, "b": {"c": 2, "d": [1, 2]}});
        let b = json!({"a": 1, "b": {"c": 3, "d": [1, 2]}, "e": true});
        assert_eq!(diff_keys(&a, &b), vec!["b.c".to_string(), "e".to_string()]);
        assert!(diff_keys(&a, &a).is_empty());
    }

    #[test]
    fn outputs_digest_depends_on_names_and_hashes() {
        let mut m = BTreeMap::new();
        m.insert("a".to_string(), "1".to_string());
        let d1 = outputs_digest(&m);
        m.insert("a".to_string(), "2".to_string());
        assert_ne!(d1, outputs_digest(&m));
    }
}
