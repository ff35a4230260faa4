//! Output helpers shared by every stage: atomic writes, content hashes, tables
//! (CSV + Parquet through polars) and JSON; and the decoding of input files' text
//! ([`utf8_text`] for scenes, [`lossy_text`] for data files).
//!
//! Every write goes to a temporary file in the destination folder and is renamed into
//! place, so a reader never sees a half-written file and an interrupted write leaves
//! the previous version intact.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use polars::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};

/// Write `bytes` to `path` atomically (temp file in the same folder, fsync, rename).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    {
        let mut f = fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        f.write_all(bytes).map_err(|e| Error::io(&tmp, e))?;
        f.sync_all().map_err(|e| Error::io(&tmp, e))?;
    }
    fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Serialise `value` as pretty JSON and write it atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let s = serde_json::to_string_pretty(value)
        .map_err(|e| Error::invalid("json", format!("cannot serialise {}: {e}", path.display())))?;
    atomic_write(path, s.as_bytes())
}

/// Read and parse a JSON file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let b = fs::read(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_slice(&b).map_err(|e| Error::input(path, Some(e.line().max(1)), None, e.to_string()))
}

/// The UTF-8 byte-order mark some editors put at the start of a text file.
const BOM: &str = "\u{feff}";

/// The text of a file whose format is UTF-8 (a scene): a leading byte-order mark is
/// dropped; invalid UTF-8 is an error naming the line and the byte offset.
pub fn utf8_text<'a>(bytes: &'a [u8], path: &Path) -> Result<&'a str> {
    match std::str::from_utf8(bytes) {
        Ok(t) => Ok(t.strip_prefix(BOM).unwrap_or(t)),
        Err(e) => {
            let at = e.valid_up_to();
            let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
            Err(Error::input(path, Some(line), Some(&format!("byte {at}")), "not UTF-8 text (save the file as UTF-8)"))
        }
    }
}

/// The text of a data file read by a tolerant reader (lab CSVs, VASP output, LAMMPS
/// logs, EBSD headers): invalid UTF-8 becomes U+FFFD (it can only stand in names and
/// comments, which are shown, never parsed as numbers), a leading byte-order mark is
/// dropped.
pub fn lossy_text(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    match String::from_utf8_lossy(bytes) {
        std::borrow::Cow::Borrowed(t) => std::borrow::Cow::Borrowed(t.strip_prefix(BOM).unwrap_or(t)),
        std::borrow::Cow::Owned(t) => std::borrow::Cow::Owned(t.strip_prefix(BOM).map(str::to_owned).unwrap_or(t)),
    }
}

/// blake3 hash of a file's content, hex encoded.
pub fn hash_file(path: &Path) -> Result<String> {
    let mut h = blake3::Hasher::new();
    let mut f = fs::File::open(path).map_err(|e| Error::io(path, e))?;
    std::io::copy(&mut f, &mut h).map_err(|e| Error::io(path, e))?;
    Ok(h.finalize().to_hex().to_string())
}

/// blake3 hash of bytes, hex encoded.
pub fn hash_bytes(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// All regular files below `dir`, as paths relative to `dir`, sorted.
pub fn list_files(dir: &Path) -> Result<Vec<PathBuf>> {
    fn walk(base: &Path, dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        for entry in fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let p = entry.path();
            let ft = entry.file_type().map_err(|e| Error::io(&p, e))?;
            if ft.is_dir() {
                walk(base, &p, out)?;
            } else if ft.is_file() {
                out.push(p.strip_prefix(base).unwrap_or(&p).to_path_buf());
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    if dir.is_dir() {
        walk(dir, dir, &mut out)?;
    }
    out.sort();
    Ok(out)
}

/// A column of a [`Table`].
#[derive(Debug, Clone)]
pub enum Column {
    /// 64-bit floats (SI or the unit named in the column header).
    F64(Vec<f64>),
    /// Signed integers (counts, ids).
    I64(Vec<i64>),
    /// Text.
    Str(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }
}

/// A simple column-oriented table that stages build and [`write_table`] writes as
/// CSV and Parquet. Column names carry their units (`E_GPa`, `strain_rate_per_s`).
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// (name, values) in output order.
    pub columns: Vec<(String, Column)>,
}

impl Table {
    /// Empty table.
    pub fn new() -> Self {
        Self::default()
    }
    /// Add a float column.
    pub fn f64(mut self, name: &str, v: Vec<f64>) -> Self {
        self.columns.push((name.to_owned(), Column::F64(v)));
        self
    }
    /// Add an integer column.
    pub fn i64(mut self, name: &str, v: Vec<i64>) -> Self {
        self.columns.push((name.to_owned(), Column::I64(v)));
        self
    }
    /// Add a text column.
    pub fn str(mut self, name: &str, v: Vec<String>) -> Self {
        self.columns.push((name.to_owned(), Column::Str(v)));
        self
    }
    /// Number of rows (all columns must agree).
    pub fn rows(&self) -> Result<usize> {
        let n = self.columns.first().map(|c| c.1.len()).unwrap_or(0);
        for (name, c) in &self.columns {
            if c.len() != n {
                return Err(Error::invalid(
                    "table",
                    format!("column `{name}` has {} rows, expected {n}", c.len()),
                ));
            }
        }
        Ok(n)
    }
    fn to_polars(&self) -> Result<DataFrame> {
        self.rows()?;
        let cols: Vec<polars::prelude::Column> = self
            .columns
            .iter()
            .map(|(name, c)| {
                let s = match c {
                    Column::F64(v) => Series::new(name.as_str().into(), v.as_slice()),
                    Column::I64(v) => Series::new(name.as_str().into(), v.as_slice()),
                    Column::Str(v) => Series::new(name.as_str().into(), v.as_slice()),
                };
                s.into()
            })
            .collect();
        DataFrame::new(cols).map_err(|e| Error::invalid("table", e.to_string()))
    }
}

/// Write `table` as `<stem>.csv` and `<stem>.parquet`, atomically.
pub fn write_table(stem: &Path, table: &Table) -> Result<()> {
    let mut df = table.to_polars()?;
    let csv_path = stem.with_extension("csv");
    let mut buf = Vec::new();
    CsvWriter::new(&mut buf)
        .include_header(true)
        .finish(&mut df)
        .map_err(|e| Error::invalid("table", format!("{}: {e}", csv_path.display())))?;
    atomic_write(&csv_path, &buf)?;
    let pq_path = stem.with_extension("parquet");
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .finish(&mut df)
        .map_err(|e| Error::invalid("table", format!("{}: {e}", pq_path.display())))?;
    atomic_write(&pq_path, &buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_whole_file_and_leaves_no_temp() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        atomic_write(&p, b"first version").unwrap();
        atomic_write(&p, b"second").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second");
        assert_eq!(list_files(d.path()).unwrap(), vec![PathBuf::from("a.txt")]);
    }

    #[test]
    fn table_roundtrips_through_csv_and_parquet() {
        let d = tempfile::tempdir().unwrap();
        let t = Table::new()
            .f64("E_GPa", vec![1.5, 2.25])
            .i64("n", vec![3, 4])
            .str("name", vec!["a".into(), "b".into()]);
        write_table(&d.path().join("t"), &t).unwrap();
        let csv = fs::read_to_string(d.path().join("t.csv")).unwrap();
        assert_eq!(csv.lines().next().unwrap(), "E_GPa,n,name");
        assert!(csv.contains("2.25,4,b"));
        let f = fs::File::open(d.path().join("t.parquet")).unwrap();
        let df = ParquetReader::new(f).finish().unwrap();
        assert_eq!(df.height(), 2);
        let e = df.column("E_GPa").unwrap().f64().unwrap().get(1).unwrap();
        assert_eq!(e, 2.25);
    }

    #[test]
    fn table_with_ragged_columns_is_refused() {
        let t = Table::new().f64("a", vec![1.0]).f64("b", vec![1.0, 2.0]);
        assert!(t.rows().is_err());
    }
}
