//! EBSD map readers: EDAX/TSL `.ang`, Oxford `.ctf`, Oxford binary `.cpr` + `.crc`, and
//! column text with declared or headed columns.
//!
//! Every reader returns an [`EbsdMap`] in one convention: Bunge Euler angles turned
//! into passive sample → crystal quaternions, expressed in the map's x–y frame (see
//! each reader for the frame correction it applies), phase 0 for unindexed points,
//! quality columns by name, each phase's Laue class ([`symmetry`]). Errors name the
//! file, the line (text formats) or point (binary) and the field. The text readers
//! accept a UTF-8 BOM and LF, CRLF or CR line ends, and refuse binary data
//! ([`text`]).
//!
//! HDF5 maps (`.h5ebsd`, `.h5oina`) are not read: convert them to `.ang`/`.ctf` (or
//! column text) with the acquisition software, MTEX, orix or kikuchipy.

pub mod ang;
pub mod columns;
pub mod cpr;
pub mod ctf;
pub mod map;
pub mod symmetry;
pub mod text;

use std::path::Path;

pub use columns::{AngleUnit, Column, EulerFrame, TextOptions};
pub use map::{EbsdMap, Grid, Phase, Symmetry};

use crate::error::{Error, Result};

/// Most points a map's header may declare: 10⁸, a 10 000 × 10 000 map (the largest maps
/// in use are about 10⁷ points). A header is not trusted with memory: every reader
/// refuses a map declaring more, and allocates for no more points than its file holds.
pub const MAX_POINTS: usize = 100_000_000;

/// The declared point count `declared` (`None`: it overflows) checked against
/// [`MAX_POINTS`]; the error names `path` and the header `field`.
fn check_declared(path: &Path, field: &str, declared: Option<usize>) -> Result<usize> {
    declared.filter(|&n| n <= MAX_POINTS).ok_or_else(|| {
        let d = declared.map_or("more than 2⁶⁴".to_owned(), |n| n.to_string());
        Error::input(path, None, Some(field), format!("the header declares {d} points; the limit is {MAX_POINTS} (ebsd::MAX_POINTS)"))
    })
}

/// Extensions read as column text when no columns are declared.
pub const TEXT_EXTENSIONS: [&str; 4] = ["txt", "csv", "tsv", "dat"];

/// `"; the limit is … points"` when `declared` is beyond [`MAX_POINTS`] (a refusal for a
/// count the file cannot hold says both), else `""`.
fn beyond_limit(declared: Option<usize>) -> String {
    if declared.map_or(true, |n| n > MAX_POINTS) {
        format!("; the limit is {MAX_POINTS} points (ebsd::MAX_POINTS)")
    } else {
        String::new()
    }
}

/// Read a map, choosing the reader from the extension (`.ang`, `.ctf`, `.cpr`, `.crc`;
/// `.txt`, `.csv`, `.tsv`, `.dat` as column text with a header line).
pub fn read(path: &Path) -> Result<EbsdMap> {
    read_with(path, &TextOptions::default())
}

/// Read a map with column-text options: declared columns make any file column text
/// (a `.ang`'s `#` lines are then comments); the other options need a column text
/// file and are refused for the formats that carry their own units and frames.
pub fn read_with(path: &Path, opt: &TextOptions) -> Result<EbsdMap> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let map = if opt.columns.is_some() || TEXT_EXTENSIONS.contains(&ext.as_str()) {
        columns::read(path, opt)?
    } else {
        if opt.declares_text_options() {
            return Err(Error::input(
                path,
                None,
                None,
                "angle unit, decimal mark and Euler frame are column-text options (with declared columns or a .txt/.csv/.tsv/.dat file); this format carries its own",
            ));
        }
        match ext.as_str() {
            "ang" => ang::read(path)?,
            "ctf" => ctf::read(path)?,
            "cpr" | "crc" => cpr::read(path)?,
            "h5" | "hdf5" | "h5ebsd" | "h5oina" | "oh5" | "edaxh5" => {
                return Err(Error::input(
                    path,
                    None,
                    None,
                    "HDF5 EBSD maps are not read; export the map as .ang, .ctf or column text (.txt/.csv with --columns) and give that",
                ))
            }
            _ => {
                return Err(Error::input(
                    path,
                    None,
                    None,
                    "unknown EBSD format; expected a .ang, .ctf, .cpr or .crc file, or column text (.txt, .csv, .tsv, .dat, or any file with declared columns)",
                ))
            }
        }
    };
    if map.is_empty() {
        return Err(Error::input(path, None, None, "the map has no points"));
    }
    Ok(map)
}
