//! EBSD map readers: EDAX/TSL `.ang`, Oxford `.ctf`, Oxford binary `.cpr` + `.crc`.
//!
//! Every reader returns an [`EbsdMap`] in one convention: Bunge Euler angles turned
//! into passive sample → crystal quaternions, expressed in the map's x–y frame (see
//! each reader for the frame correction it applies), phase 0 for unindexed points,
//! quality columns by name. Errors name the file, the line (text formats) or point
//! (binary) and the field.

pub mod ang;
pub mod cpr;
pub mod ctf;
pub mod map;

use std::path::Path;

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

/// Read a map, choosing the reader from the extension (`.ang`, `.ctf`, `.cpr`, `.crc`).
pub fn read(path: &Path) -> Result<EbsdMap> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let map = match ext.as_str() {
        "ang" => ang::read(path)?,
        "ctf" => ctf::read(path)?,
        "cpr" | "crc" => cpr::read(path)?,
        _ => {
            return Err(Error::input(path, None, None, "unknown EBSD format; expected a .ang, .ctf, .cpr or .crc file"))
        }
    };
    if map.is_empty() {
        return Err(Error::input(path, None, None, "the map has no points"));
    }
    Ok(map)
}
