//! Scene files: which stages run, on which inputs, with which parameters.
//!
//! A scene is a TOML file (see `pipeline/nimonic75.toml`):
//!
//! ```toml
//! [scene]
//! name = "nimonic75"            # output folders runs/<name>/ and reports/<name>/
//! description = "..."
//! stages = ["elastic", "tensile", "report"]
//! seed = 1                      # master seed for every random choice
//! threads = 0                   # 0 = all cores
//! material = "Nimonic 75 (Ni-20Cr)"
//! temperature_K = 873.15        # target temperature, K
//!
//! [elastic]                     # one table per stage, keys defined by the stage
//! constants = "data/elastic/table7_dft.csv"
//! ```
//!
//! Paths inside a scene are relative to the project root (the folder holding
//! `pipeline/` and `data/`). Every key is checked: unknown keys, wrong types, missing
//! files and out-of-range values are errors naming the scene file, the key (with its
//! full dotted path) and the expected form.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The `[scene]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SceneMeta {
    /// Scene name; output folders are `runs/<name>/` and `reports/<name>/`.
    /// Defaults to the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text shown in the report.
    #[serde(default)]
    pub description: String,
    /// The stages this scene runs. Stages not listed are not computed, loaded or reported.
    pub stages: Vec<String>,
    /// Master random seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Worker threads (0 = all available cores).
    #[serde(default)]
    pub threads: usize,
    /// Material name shown in reports.
    #[serde(default)]
    pub material: String,
    /// Target temperature (K) for temperature-dependent properties.
    #[serde(default = "default_temperature")]
    pub temperature_K: f64,
}

fn default_seed() -> u64 {
    1
}
fn default_temperature() -> f64 {
    873.15
}

/// A parsed scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scene file as given.
    pub file: PathBuf,
    /// Project root: relative paths in the scene resolve against it.
    pub root: PathBuf,
    /// The `[scene]` table.
    pub meta: SceneMeta,
    /// The name used for output folders.
    pub name: String,
    /// Stage tables by stage name (absent when the scene gives none).
    pub sections: BTreeMap<String, toml::Table>,
}

impl Scene {
    /// Read and check a scene file. `known_stages` are the stage names the registry
    /// offers; `root` is the project root.
    pub fn load(file: &Path, root: &Path, known_stages: &[&str]) -> Result<Scene> {
        let bytes = std::fs::read(file).map_err(|e| Error::io(file, e))?;
        Self::parse(crate::io::utf8_text(&bytes, file)?, file, root, known_stages)
    }

    /// Parse scene text (`file` is used in messages).
    pub fn parse(text: &str, file: &Path, root: &Path, known_stages: &[&str]) -> Result<Scene> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            Error::input(file, line, None, format!("not valid TOML: {}", e.message()))
        })?;
        let mut meta_tbl = None;
        let mut sections = BTreeMap::new();
        for (k, v) in table {
            if k == "scene" {
                meta_tbl = Some(v);
            } else if known_stages.contains(&k.as_str()) {
                match v {
                    toml::Value::Table(t) => {
                        sections.insert(k, t);
                    }
                    other => {
                        return Err(Error::scene(
                            file,
                            &k,
                            format!("expected a table `[{k}]`, found {}", other.type_str()),
                        ))
                    }
                }
            } else {
                return Err(Error::scene(
                    file,
                    &k,
                    format!(
                        "unknown top-level key; expected `scene` or a stage table, one of: {}",
                        known_stages.join(", ")
                    ),
                ));
            }
        }
        let meta_val = meta_tbl.ok_or_else(|| {
            Error::scene(file, "scene", "missing `[scene]` table (with at least `stages = [...]`)")
        })?;
        let mut meta: SceneMeta = deserialize_value(meta_val, file, "scene")?;
        if meta.stages.is_empty() {
            return Err(Error::scene(file, "scene.stages", "empty; expected a list of stage names"));
        }
        for s in meta.stages.iter_mut() {
            // As users write them (`Tensile` is `tensile`); the stage tables stay exact keys.
            *s = crate::names::resolve("stage", s, known_stages)
                .map_err(|e| Error::scene(file, "scene.stages", e.to_string()))?
                .to_owned();
        }
        let mut seen = std::collections::BTreeSet::new();
        for s in &meta.stages {
            if !seen.insert(s) {
                return Err(Error::scene(file, "scene.stages", format!("stage `{s}` listed twice")));
            }
        }
        for k in sections.keys() {
            if !meta.stages.contains(k) {
                return Err(Error::scene(
                    file,
                    k,
                    format!("table `[{k}]` given but `{k}` is not in scene.stages; add it there or remove the table"),
                ));
            }
        }
        if !(meta.temperature_K > 0.0 && meta.temperature_K < 5000.0) {
            return Err(Error::scene(
                file,
                "scene.temperature_K",
                format!("{} is out of range; expected a temperature in K, 0 < T < 5000", meta.temperature_K),
            ));
        }
        let name = match &meta.name {
            Some(n) => {
                if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
                    return Err(Error::scene(
                        file,
                        "scene.name",
                        format!("`{n}`: expected letters, digits, '-', '_' or '.' only"),
                    ));
                }
                n.clone()
            }
            None => file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into()),
        };
        Ok(Scene { file: file.to_path_buf(), root: root.to_path_buf(), meta, name, sections })
    }

    /// Is `stage` part of this scene?
    pub fn has_stage(&self, stage: &str) -> bool {
        self.meta.stages.iter().any(|s| s == stage)
    }

    /// Deserialize the table of `stage` into its parameter type `T` (missing table =
    /// empty table, so `T`'s defaults apply). Errors name the key's full path.
    pub fn section<T: DeserializeOwned>(&self, stage: &str) -> Result<T> {
        let v = toml::Value::Table(self.sections.get(stage).cloned().unwrap_or_default());
        deserialize_value(v, &self.file, stage)
    }

    /// Resolve a root-relative input path given at `key`; error if it does not exist.
    pub fn input_path(&self, key: &str, rel: &str) -> Result<PathBuf> {
        let p = Path::new(rel);
        let full = if p.is_absolute() { p.to_path_buf() } else { self.root.join(p) };
        if !full.exists() {
            return Err(Error::scene(
                &self.file,
                key,
                format!("file not found: `{rel}` (looked at {}); expected a path relative to the project root", full.display()),
            ));
        }
        Ok(full)
    }

    /// Check `lo <= value <= hi`, naming the key.
    pub fn check_range(&self, key: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(Error::scene(
                &self.file,
                key,
                format!("{value} is out of range; expected {lo} ≤ value ≤ {hi} {unit}"),
            ))
        }
    }

    /// [`Scene::check_range`] for every entry of a list, each named `key[i]`.
    pub fn check_each(&self, key: &str, values: impl IntoIterator<Item = f64>, lo: f64, hi: f64, unit: &str) -> Result<()> {
        values.into_iter().enumerate().try_for_each(|(i, v)| self.check_range(&format!("{key}[{i}]"), v, lo, hi, unit))
    }

    /// Scene-error helper for stages.
    pub fn error(&self, key: &str, msg: impl Into<String>) -> Error {
        Error::scene(&self.file, key, msg)
    }
}

/// Deserialize a TOML value, turning serde's message into a scene error naming the
/// dotted key path under `prefix`.
pub fn deserialize_value<T: DeserializeOwned>(v: toml::Value, file: &Path, prefix: &str) -> Result<T> {
    serde_path_to_error::deserialize(v).map_err(|e| {
        let path = e.path().to_string();
        let key = if path == "." || path.is_empty() { prefix.to_owned() } else { format!("{prefix}.{path}") };
        Error::scene(file, key, e.into_inner().to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const KNOWN: &[&str] = &["elastic", "tensile", "report"];

    fn parse(s: &str) -> Result<Scene> {
        Scene::parse(s, Path::new("pipeline/t.toml"), Path::new("."), KNOWN)
    }

    #[test]
    fn minimal_scene_gets_defaults() {
        let s = parse("[scene]\nstages = [\"elastic\"]\n").unwrap();
        assert_eq!(s.name, "t");
        assert_eq!(s.meta.seed, 1);
        assert_eq!(s.meta.temperature_K, 873.15);
    }

    #[test]
    fn unknown_stage_and_unknown_key_are_named() {
        let e = parse("[scene]\nstages = [\"elastc\"]\n").unwrap_err().to_string();
        assert!(e.contains("scene.stages") && e.contains("elastc"), "{e}");
        let e = parse("[scene]\nstages = [\"elastic\"]\ncolour = 1\n").unwrap_err().to_string();
        assert!(e.contains("scene.colour") && e.contains("unknown field"), "{e}");
        let e = parse("[scene]\nstages = [\"elastic\"]\n[tensile]\n").unwrap_err().to_string();
        assert!(e.contains("`tensile`") && e.contains("not in scene.stages"), "{e}");
    }

    #[test]
    fn wrong_type_names_key_and_expected_form() {
        let e = parse("[scene]\nstages = [\"elastic\"]\nseed = \"x\"\n").unwrap_err().to_string();
        assert!(e.contains("pipeline/t.toml") && e.contains("scene.seed") && e.contains("expected u64"), "{e}");
    }

    #[test]
    fn toml_syntax_error_names_line() {
        let e = parse("[scene]\nstages = [\"elastic\"\n").unwrap_err().to_string();
        assert!(e.contains("line"), "{e}");
    }

    #[test]
    fn out_of_range_temperature_is_refused() {
        let e = parse("[scene]\nstages = [\"elastic\"]\ntemperature_K = -3\n").unwrap_err().to_string();
        assert!(e.contains("scene.temperature_K") && e.contains("out of range"), "{e}");
    }

    #[test]
    fn section_errors_carry_the_full_key_path() {
        #[derive(Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct P {
            #[allow(dead_code)]
            curves: Vec<C>,
        }
        #[derive(Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct C {
            #[allow(dead_code)]
            rate: f64,
        }
        let s = parse("[scene]\nstages = [\"tensile\"]\n[tensile]\ncurves = [{rate = 1.0}, {rate = \"fast\"}]\n").unwrap();
        let e = s.section::<P>("tensile").unwrap_err().to_string();
        assert!(e.contains("tensile.curves[1].rate"), "{e}");
    }
}
