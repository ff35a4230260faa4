//! Build identifier: what code produced a stage's outputs.
//!
//! `MATPIPE_CODE_ID` is blake3 over every file that can change a result: all of `src/`,
//! `Cargo.toml`, `Cargo.lock`, this script, and every file outside `src/` that a source
//! pulls in with `include_str!`, `include_bytes!` or `include!` (a string-literal path,
//! resolved against the including file's folder, as rustc does: the DEM validation
//! table, the plot font). Each file enters as its root-relative path (`/`-separated),
//! a NUL, its length (u64 little-endian) and its bytes, in sorted path order, so the id
//! does not depend on the checkout's location, timestamps or the walk order.
//!
//! Stage manifests are keyed on this id: an edit to any of these files stales every
//! stage, a commit or a fresh clone of unchanged sources stales nothing. The git
//! revision (`MATPIPE_GIT_REV`, `-dirty` when a hashed file differs from the commit;
//! `unknown` without git or `.git`; overridable by the environment variable of that
//! name for builds from an archive) is recorded beside it for information only.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn rel_key(root: &Path, p: &Path) -> String {
    p.strip_prefix(root).unwrap_or(p).to_string_lossy().replace('\\', "/")
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = fs::read_dir(dir) else { return };
    for e in rd.flatten() {
        let p = e.path();
        match e.file_type() {
            Ok(t) if t.is_dir() => walk(&p, out),
            Ok(t) if t.is_file() => out.push(p),
            _ => {}
        }
    }
}

/// String-literal paths of `include_str!`, `include_bytes!` and `include!` in `text`.
fn included_paths(text: &str) -> Vec<String> {
    let mut v = Vec::new();
    for mac in ["include_str!", "include_bytes!", "include!"] {
        let mut rest = text;
        while let Some(i) = rest.find(mac) {
            rest = &rest[i + mac.len()..];
            let t = rest.trim_start();
            let Some(t) = t.strip_prefix('(') else { continue };
            let t = t.trim_start();
            let Some(t) = t.strip_prefix('"') else { continue };
            if let Some(end) = t.find('"') {
                v.push(t[..end].to_string());
            }
        }
    }
    v
}

fn git(root: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git").arg("-C").arg(root).args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR"));
    let src = root.join("src");
    let mut files: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut walked = Vec::new();
    walk(&src, &mut walked);
    for p in &walked {
        files.insert(rel_key(&root, p), p.clone());
    }
    for name in ["Cargo.toml", "Cargo.lock", "build.rs"] {
        let p = root.join(name);
        if p.is_file() {
            files.insert(name.to_string(), p);
        }
    }
    // Files pulled in by the sources from outside src/.
    let mut extra = Vec::new();
    for p in walked.iter().filter(|p| p.extension().is_some_and(|e| e == "rs")) {
        let Ok(text) = fs::read_to_string(p) else { continue };
        for inc in included_paths(&text) {
            let full = p.parent().unwrap_or(&root).join(&inc);
            let Ok(full) = full.canonicalize() else { continue };
            if full.is_file() && !full.starts_with(src.canonicalize().unwrap_or_else(|_| src.clone())) {
                extra.push(full);
            }
        }
    }
    let canon_root = root.canonicalize().unwrap_or_else(|_| root.clone());
    for full in extra {
        files.insert(rel_key(&canon_root, &full), full);
    }

    let mut h = blake3::Hasher::new();
    for (key, p) in &files {
        let bytes = fs::read(p).unwrap_or_else(|e| panic!("build id: cannot read {}: {e}", p.display()));
        h.update(key.as_bytes());
        h.update(&[0]);
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    let code_id = h.finalize().to_hex().to_string();

    println!("cargo:rerun-if-changed=src");
    for (key, p) in &files {
        if !key.starts_with("src/") {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
    println!("cargo:rerun-if-env-changed=MATPIPE_GIT_REV");

    let git_rev = match std::env::var("MATPIPE_GIT_REV") {
        Ok(v) if !v.trim().is_empty() => v.trim().to_string(),
        // Only this package's own repository: a checkout without `.git` inside some other
        // repository (vendored, unpacked into a project) has no revision of its own.
        _ => match git(&root, &["rev-parse", "--show-toplevel"])
            .filter(|top| Path::new(top).canonicalize().ok() == root.canonicalize().ok())
            .and_then(|_| git(&root, &["rev-parse", "--short=12", "HEAD"]))
        {
            Some(rev) if !rev.is_empty() => {
                // Watch HEAD and the branch it names (loose or packed) so a commit updates the revision.
                let mut watch = vec!["HEAD".to_string(), "packed-refs".to_string()];
                if let Some(r) = git(&root, &["symbolic-ref", "-q", "HEAD"]) {
                    watch.push(r);
                }
                for w in watch {
                    if let Some(p) = git(&root, &["rev-parse", "--path-format=absolute", "--git-path", &w]) {
                        if Path::new(&p).is_file() {
                            println!("cargo:rerun-if-changed={p}");
                        }
                    }
                }
                let mut args: Vec<&str> = vec!["status", "--porcelain", "--", "src"];
                args.extend(files.keys().map(|k| k.as_str()).filter(|k| !k.starts_with("src/")));
                let dirty = git(&root, &args).is_some_and(|s| !s.is_empty());
                if dirty {
                    format!("{rev}-dirty")
                } else {
                    rev
                }
            }
            _ => "unknown".to_string(),
        },
    };
    println!("cargo:rustc-env=MATPIPE_CODE_ID={code_id}");
    println!("cargo:rustc-env=MATPIPE_CODE_ID_SHORT={}", &code_id[..12]);
    println!("cargo:rustc-env=MATPIPE_GIT_REV={git_rev}");
}
