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
