//! VASP results: final energy and cell volume from `vasprun.xml` or `OUTCAR`, and a
//! folder of strained runs read as energy–strain data.
//!
//! * `vasprun.xml`: the energy is `<i name="e_fr_energy">` of the last `<energy>` block
//!   of the last `<calculation>` (the free energy TOTEN of the final ionic step), the
//!   volume `<i name="volume">` of `<structure name="finalpos">` (else of the last
//!   structure), the atom count `<atoms>` of `<atominfo>`. Values in eV and Å³.
//! * `OUTCAR`: the last `free  energy   TOTEN  =` line and the last `volume of cell :`
//!   line; the atom count from `NIONS =`.
//!
//! **A folder of runs** has an index file `runs.csv` and one sub-folder per run:
//!
//! ```text
//! # runs.csv: one line per VASP run in this folder
//! run,mode,axis,strain
//! v-0.02,volume,0,-0.02
//! tet+0.01,tetragonal,0,0.01
//! ort+0.02,orthorhombic,1,0.02
//! ```
//!
//! `run` names the sub-folder, which holds `vasprun.xml` (preferred) or `OUTCAR`;
//! `mode`, `axis`, `strain` are as in the energy–strain CSV ([`super::io`]).

use std::path::{Path, PathBuf};

use super::energy_strain::{EnergyPoint, Origin, StrainMode};
use super::io::{Csv, EnergyData, A3, EV};
use crate::error::{Error, Result};

/// Final energy and volume of one VASP run, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct VaspResult {
    /// Free energy TOTEN of the final ionic step, J.
    pub energy_j: f64,
    /// Final cell volume, m³.
    pub volume_m3: f64,
    /// Number of atoms, when the file gives it.
    pub atoms: Option<usize>,
    /// The file read.
    pub file: PathBuf,
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte.min(text.len())].matches('\n').count() + 1
}

fn number_after(text: &str, file: &Path, at: usize, what: &str) -> Result<f64> {
    let tok = text[at..].split_whitespace().next().unwrap_or("");
    let tok = tok.trim_end_matches("</i>");
    let v: f64 = tok
        .parse()
        .map_err(|_| Error::input(file, Some(line_of(text, at)), Some(what), format!("`{tok}` is not a number")))?;
    if !v.is_finite() {
        return Err(Error::input(file, Some(line_of(text, at)), Some(what), format!("`{tok}` is not finite")));
    }
    Ok(v)
}

/// Parse `vasprun.xml` text.
pub fn parse_vasprun(text: &str, file: &Path) -> Result<VaspResult> {
    let calc = text
        .rfind("<calculation>")
        .ok_or_else(|| Error::input(file, None, Some("calculation"), "no <calculation> block: not a finished vasprun.xml"))?;
    let calc_end = text[calc..].find("</calculation>").map(|k| calc + k).ok_or_else(|| {
        Error::input(file, Some(line_of(text, calc)), Some("calculation"), "the last <calculation> is not closed (run did not finish?)")
    })?;
    let block = &text[calc..calc_end];
    let key = "<i name=\"e_fr_energy\">";
    let ke = block
        .rfind(key)
        .ok_or_else(|| Error::input(file, Some(line_of(text, calc)), Some("e_fr_energy"), "no e_fr_energy in the last <calculation>"))?;
    let e_ev = number_after(text, file, calc + ke + key.len(), "e_fr_energy")?;
    // Volume: finalpos, else last structure.
    let vkey = "<i name=\"volume\">";
    let vol_at = match text.find("<structure name=\"finalpos\"") {
        Some(s) => text[s..].find(vkey).map(|k| s + k),
        None => text[..calc_end].rfind(vkey),
    }
    .ok_or_else(|| Error::input(file, None, Some("volume"), "no <i name=\"volume\"> in the final structure"))?;
    let v_a3 = number_after(text, file, vol_at + vkey.len(), "volume")?;
    let atoms = text.find("<atoms>").and_then(|k| text[k + 7..].split_whitespace().next()?.trim_end_matches("</atoms>").parse().ok());
    if !(v_a3 > 0.0) {
        return Err(Error::input(file, Some(line_of(text, vol_at)), Some("volume"), format!("{v_a3}: not a positive volume")));
    }
    Ok(VaspResult { energy_j: e_ev * EV, volume_m3: v_a3 * A3, atoms, file: file.to_path_buf() })
}

/// Parse `OUTCAR` text.
pub fn parse_outcar(text: &str, file: &Path) -> Result<VaspResult> {
    let ek = "free  energy   TOTEN  =";
    let e_at = text
        .rfind(ek)
        .ok_or_else(|| Error::input(file, None, Some("TOTEN"), "no `free  energy   TOTEN  =` line: run unfinished or not an OUTCAR"))?;
    let e_ev = number_after(text, file, e_at + ek.len(), "TOTEN")?;
    let vk = "volume of cell :";
    let v_at = text.rfind(vk).ok_or_else(|| Error::input(file, None, Some("volume of cell"), "no `volume of cell :` line"))?;
    let v_a3 = number_after(text, file, v_at + vk.len(), "volume of cell")?;
    if !(v_a3 > 0.0) {
        return Err(Error::input(file, Some(line_of(text, v_at)), Some("volume of cell"), format!("{v_a3}: not a positive volume")));
    }
    let atoms = text.find("NIONS =").and_then(|k| text[k + 7..].split_whitespace().next()?.parse().ok());
    Ok(VaspResult { energy_j: e_ev * EV, volume_m3: v_a3 * A3, atoms, file: file.to_path_buf() })
}

/// Read one run folder (`vasprun.xml` preferred, else `OUTCAR`), or a file directly.
pub fn read_run(path: &Path) -> Result<VaspResult> {
    let file = if path.is_dir() {
        let x = path.join("vasprun.xml");
        let o = path.join("OUTCAR");
        if x.is_file() {
            x
        } else if o.is_file() {
            o
        } else {
            return Err(Error::input(path, None, None, "neither vasprun.xml nor OUTCAR in this run folder"));
        }
    } else {
        path.to_path_buf()
    };
    // vasprun.xml declares ISO-8859-1: bytes outside UTF-8 can only stand in names.
    let bytes = std::fs::read(&file).map_err(|e| Error::io(&file, e))?;
    let text = crate::io::lossy_text(&bytes);
    let is_xml = file.extension().is_some_and(|e| e == "xml") || text.trim_start().starts_with("<?xml");
    if is_xml {
        parse_vasprun(&text, &file)
    } else {
        parse_outcar(&text, &file)
    }
}

/// Read a folder of runs with its `runs.csv` index (module docs).
pub fn read_runs(dir: &Path) -> Result<EnergyData> {
    let index = dir.join("runs.csv");
    if !index.is_file() {
        return Err(Error::input(dir, None, Some("runs.csv"), "a folder of VASP runs needs an index file runs.csv (run,mode,axis,strain)"));
    }
    let csv = Csv::read(&index)?;
    let col = |n: &str| csv.col(n).ok_or_else(|| Error::input(&index, Some(csv.header_line), Some(n), format!("missing column `{n}`")));
    let (cr, cm) = (col("run")?, col("mode")?);
    let ca = csv.col("axis");
    let cs = csv.col("strain");
    let mut points = Vec::new();
    let mut lines = Vec::new();
    let mut atoms: Option<(usize, PathBuf)> = None;
    for r in 0..csv.rows.len() {
        let (line, f) = &csv.rows[r];
        let mode = StrainMode::parse(&f[cm])
            .ok_or_else(|| Error::input(&index, Some(*line), Some("mode"), format!("`{}`: expected volume, tetragonal or orthorhombic", f[cm])))?;
        let axis = match ca {
            Some(c) => {
                let a = csv.num(r, c)?;
                if !(a == 0.0 || a == 1.0 || a == 2.0) {
                    return Err(Error::input(&index, Some(*line), Some("axis"), format!("{a}: expected 0, 1 or 2")));
                }
                a as usize
            }
            None => 0,
        };
        let strain = match cs {
            Some(c) => csv.num(r, c)?,
            None => 0.0,
        };
        let run = dir.join(&f[cr]);
        if !run.exists() {
            return Err(Error::input(&index, Some(*line), Some("run"), format!("run folder `{}` not found", run.display())));
        }
        let res = read_run(&run)?;
        if let (Some(n), Some((n0, f0))) = (res.atoms, &atoms) {
            if n != *n0 {
                return Err(Error::input(
                    &res.file,
                    None,
                    Some("atoms"),
                    format!("{n} atoms, but {} has {n0}: all runs must use the same cell", f0.display()),
                ));
            }
        }
        if atoms.is_none() {
            atoms = res.atoms.map(|n| (n, res.file.clone()));
        }
        points.push(EnergyPoint { mode, axis, strain, volume_m3: res.volume_m3, energy_j: res.energy_j });
        lines.push(*line);
    }
    if points.is_empty() {
        return Err(Error::input(&index, None, None, "no runs listed"));
    }
    Ok(EnergyData { points, origin: Origin { file: index, lines } })
}
