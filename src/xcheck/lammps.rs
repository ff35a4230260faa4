//! Finding and running LAMMPS, and reading its logs.
//!
//! LAMMPS is looked for in `<root>/.venv/bin/lmp` (the PyPI wheel installed by
//! `scripts/setup.sh`) first, then as `lmp`, `lmp_serial` or `lmp_mpi` on `PATH`
//! (Debian's `lammps` package). Every run writes its input deck and log into a
//! folder the caller names, so inputs, logs and parsed results stay together.
//!
//! Log format (LAMMPS `thermo` output): a header line starting with `Step` names the
//! columns, numeric rows follow, and the block ends at `Loop time of ...`. Lines the
//! decks print with the marker `MATPIPE` carry `key=value` pairs of results. Any line
//! starting with `ERROR` makes the run fail with that line and the lines before it.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// The line prefix decks use for machine-readable results (`print "MATPIPE k=v ..."`).
pub const MARKER: &str = "MATPIPE";

/// A LAMMPS executable that was found and runs.
#[derive(Debug, Clone)]
pub struct Lammps {
    /// The executable.
    pub exe: PathBuf,
    /// Folder of the potential files that ship with this LAMMPS (wheel or Debian).
    pub potentials_dir: Option<PathBuf>,
}

/// The one line shown when LAMMPS is missing.
pub const MISSING: &str = "LAMMPS not found (looked in .venv/bin/lmp and for lmp, lmp_serial, lmp_mpi on PATH); run scripts/setup.sh to enable";

impl Lammps {
    /// Find LAMMPS for project `root`: `.venv/bin/lmp`, then `PATH`. `None` when absent
    /// or when the executable does not start (e.g. the wheel without its MPI runtime).
    pub fn find(root: &Path) -> Option<Lammps> {
        let mut cands = vec![root.join(".venv/bin/lmp")];
        if let Some(path) = std::env::var_os("PATH") {
            for dir in std::env::split_paths(&path) {
                for n in ["lmp", "lmp_serial", "lmp_mpi"] {
                    cands.push(dir.join(n));
                }
            }
        }
        for exe in cands {
            if !exe.is_file() {
                continue;
            }
            if !starts(&exe) {
                continue;
            }
            let potentials_dir = potentials_dir_for(&exe, root);
            return Some(Lammps { exe, potentials_dir });
        }
        None
    }

    /// Run deck `deck` (text) as `<dir>/in.<name>`, log to `<dir>/log.<name>`, with a
    /// wall-clock `timeout`. Returns the parsed log. A LAMMPS `ERROR`, a non-zero exit
    /// or the timeout is an [`Error::External`] quoting the relevant log lines.
    pub fn run(&self, dir: &Path, name: &str, deck: &str, timeout: Duration) -> Result<Log> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let input = dir.join(format!("in.{name}"));
        let log = dir.join(format!("log.{name}"));
        crate::io::atomic_write(&input, deck.as_bytes())?;
        let mut child = Command::new(&self.exe)
            .arg("-in")
            .arg(&input)
            .arg("-log")
            .arg(&log)
            .arg("-screen")
            .arg("none")
            .arg("-nocite")
            .current_dir(dir)
            .env("OMP_NUM_THREADS", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| Error::external("lammps", format!("{}: cannot start: {e}", self.exe.display())))?;
        let t0 = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break s,
                Ok(None) => {
                    if t0.elapsed() > timeout {
                        let _ = child.kill();
                        let _ = child.wait();
                        let text = std::fs::read_to_string(&log).unwrap_or_default();
                        return Err(Error::external(
                            "lammps",
                            format!(
                                "{}: no result after {:.0} s (timeout); last log lines:\n{}",
                                input.display(),
                                timeout.as_secs_f64(),
                                tail(&text, 8)
                            ),
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(e) => return Err(Error::external("lammps", format!("waiting for {}: {e}", self.exe.display()))),
            }
        };
        let mut stderr = String::new();
        if let Some(mut s) = child.stderr.take() {
            let _ = s.read_to_string(&mut stderr);
        }
        let bytes = std::fs::read(&log).map_err(|e| {
            Error::external("lammps", format!("{}: no log written ({e}); stderr: {}", log.display(), stderr.trim()))
        })?;
        let text = crate::io::lossy_text(&bytes);
        let parsed = Log::parse(&text, &log)?;
        if !status.success() {
            return Err(Error::external(
                "lammps",
                format!("{} exited with {status}; last log lines:\n{}\nstderr: {}", input.display(), tail(&text, 8), stderr.trim()),
            ));
        }
        let mut parsed = parsed;
        parsed.wall_s = t0.elapsed().as_secs_f64();
        Ok(parsed)
    }
}

fn starts(exe: &Path) -> bool {
    let mut child = match Command::new(exe)
        .args(["-log", "none", "-screen", "none"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(_) => return false,
    };
    if let Some(mut stdin) = child.stdin.take() {
        use std::io::Write;
        let _ = stdin.write_all(b"info\n");
    }
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(s)) => return s.success(),
            Ok(None) if t0.elapsed() < Duration::from_secs(30) => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return false;
            }
        }
    }
}

fn potentials_dir_for(exe: &Path, root: &Path) -> Option<PathBuf> {
    let mut cands = vec![];
    // The PyPI wheel: <venv>/lib/pythonX.Y/site-packages/lammps/share/lammps/potentials.
    if exe.starts_with(root.join(".venv")) {
        if let Ok(rd) = std::fs::read_dir(root.join(".venv/lib")) {
            for e in rd.flatten() {
                cands.push(e.path().join("site-packages/lammps/share/lammps/potentials"));
            }
        }
    }
    if let Ok(p) = std::env::var("LAMMPS_POTENTIALS") {
        cands.push(PathBuf::from(p));
    }
    cands.push(PathBuf::from("/usr/share/lammps/potentials"));
    cands.sort();
    cands.into_iter().find(|p| p.is_dir())
}

fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// One `thermo` block: column names and rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThermoBlock {
    /// Column names from the `Step ...` header.
    pub columns: Vec<String>,
    /// Numeric rows.
    pub rows: Vec<Vec<f64>>,
}

impl ThermoBlock {
    /// Values of column `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
    /// Last value of column `name`.
    pub fn last(&self, name: &str) -> Option<f64> {
        let i = self.columns.iter().position(|c| c == name)?;
        self.rows.last().map(|r| r[i])
    }
}

/// A parsed LAMMPS log.
#[derive(Debug, Clone, Default)]
pub struct Log {
    /// The thermo blocks, one per `run`/`minimize`.
    pub thermo: Vec<ThermoBlock>,
    /// The `MATPIPE k=v ...` records, in order.
    pub records: Vec<BTreeMap<String, String>>,
    /// LAMMPS version line, if present.
    pub version: Option<String>,
    /// `Loop time of X` seconds summed over the runs.
    pub loop_time_s: f64,
    /// Wall time of the whole run measured by the caller, s (0 when parsed from text).
    pub wall_s: f64,
}

impl Log {
    /// Read and parse the log file `path` (text other than UTF-8 is replaced, see
    /// [`crate::io::lossy_text`]).
    pub fn read(path: &Path) -> Result<Log> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&crate::io::lossy_text(&bytes), path)
    }

    /// Parse log `text` (`file` names it in errors). A line starting with `ERROR` is
    /// returned as an error together with the three lines before it.
    pub fn parse(text: &str, file: &Path) -> Result<Log> {
        let lines: Vec<&str> = text.lines().collect();
        let mut log = Log::default();
        let mut cur: Option<ThermoBlock> = None;
        for (i, raw) in lines.iter().enumerate() {
            let line = raw.trim();
            if line.starts_with("ERROR") {
                let from = i.saturating_sub(3);
                return Err(Error::external(
                    "lammps",
                    format!("{}, line {}: {}\ncontext:\n{}", file.display(), i + 1, line, lines[from..=i].join("\n")),
                ));
            }
            if log.version.is_none() && line.starts_with("LAMMPS (") {
                log.version = Some(line.to_owned());
            }
            if let Some(rest) = line.strip_prefix(MARKER) {
                // `print` echoes the command first in the log: skip lines still holding `$(`/`${`.
                if rest.contains("$(") || rest.contains("${") || !rest.starts_with(' ') {
                    continue;
                }
                let mut rec = BTreeMap::new();
                for tok in rest.split_whitespace() {
                    let (k, v) = tok.split_once('=').ok_or_else(|| {
                        Error::input(file, Some(i + 1), Some(MARKER), format!("expected key=value, found `{tok}`"))
                    })?;
                    rec.insert(k.to_owned(), v.to_owned());
                }
                log.records.push(rec);
                continue;
            }
            if let Some(b) = cur.as_mut() {
                if line.starts_with("Loop time of") {
                    if let Some(t) = line.split_whitespace().nth(3).and_then(|s| s.parse::<f64>().ok()) {
                        log.loop_time_s += t;
                    }
                    log.thermo.push(cur.take().unwrap_or_default());
                    continue;
                }
                let toks: Vec<&str> = line.split_whitespace().collect();
                if toks.len() == b.columns.len() {
                    let vals: std::result::Result<Vec<f64>, _> = toks.iter().map(|t| t.parse::<f64>()).collect();
                    match vals {
                        Ok(v) => {
                            for (j, x) in v.iter().enumerate() {
                                if !x.is_finite() {
                                    return Err(Error::input(
                                        file,
                                        Some(i + 1),
                                        Some(&b.columns[j]),
                                        format!("non-finite thermo value `{}`", toks[j]),
                                    ));
                                }
                            }
                            b.rows.push(v);
                        }
                        Err(_) => {} // warnings interleaved with thermo output
                    }
                }
                continue;
            }
            if line.starts_with("Step ") || line == "Step" {
                cur = Some(ThermoBlock {
                    columns: line.split_whitespace().map(str::to_owned).collect(),
                    rows: vec![],
                });
            }
        }
        if let Some(b) = cur.take() {
            // Log ended inside a run (killed): keep what is there.
            log.thermo.push(b);
        }
        Ok(log)
    }

    /// The records whose `kind` is `kind`.
    pub fn records_of<'a>(&'a self, kind: &'a str) -> impl Iterator<Item = &'a BTreeMap<String, String>> + 'a {
        self.records.iter().filter(move |r| r.get("kind").map(|k| k == kind).unwrap_or(false))
    }
}

/// Read a numeric field of a record, naming it on failure.
pub fn field(rec: &BTreeMap<String, String>, key: &str, file: &Path) -> Result<f64> {
    let s = rec
        .get(key)
        .ok_or_else(|| Error::input(file, None, Some(key), format!("record lacks `{key}`: {rec:?}")))?;
    let x: f64 = s
        .parse()
        .map_err(|_| Error::input(file, None, Some(key), format!("`{s}` is not a number")))?;
    crate::error::ensure_finite("LAMMPS log", key, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_line_is_reported_with_context() {
        let t = "LAMMPS (2 Aug 2023)\npair_style eam/alloy\npair_coeff * * missing.eam.alloy Ni\nERROR: Cannot open EAM potential file missing.eam.alloy (src/potential_file_reader.cpp:59)\nLast command: pair_coeff\n";
        let e = Log::parse(t, Path::new("log.x")).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("Cannot open EAM") && e.contains("pair_coeff * *"), "{e}");
    }

    #[test]
    fn records_skip_the_echoed_command() {
        let t = "print \"MATPIPE kind=e pe=$(pe)\"\nMATPIPE kind=e pe=-1.5 vol=10\n";
        let l = Log::parse(t, Path::new("log.x")).unwrap();
        assert_eq!(l.records.len(), 1);
        assert_eq!(field(&l.records[0], "pe", Path::new("x")).unwrap(), -1.5);
        assert!(field(&l.records[0], "pxx", Path::new("x")).is_err());
    }

    #[test]
    fn truncated_run_keeps_its_rows_and_nan_is_refused() {
        let t = "Step PotEng\n0 -1.0\n10 -1.1\n";
        let l = Log::parse(t, Path::new("log.x")).unwrap();
        assert_eq!(l.thermo[0].column("PotEng").unwrap(), vec![-1.0, -1.1]);
        let t = "Step PotEng\n0 -1.0\n10 nan\nLoop time of 0.1 on 1 procs\n";
        let e = Log::parse(t, Path::new("log.x")).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("PotEng"), "{e}");
    }
}
