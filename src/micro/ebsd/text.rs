//! Loading the text EBSD formats: what every text reader does before parsing.
//!
//! * A UTF-8 byte-order mark at the start is dropped.
//! * Line ends may be LF, CRLF or CR alone (a file with no LF is split at CR); a
//!   trailing DOS end-of-file byte (0x1A) is dropped.
//! * A file holding control bytes other than tab, LF, CR and form feed (a NUL above
//!   all) is binary, not text: refused naming the line and byte offset where the first
//!   one sits, so that a `.crc`, an HDF5 file or a picture given under a text extension
//!   is not parsed as numbers.
//! * Bytes that are not valid UTF-8 (Latin-1 operator names in old headers) are kept
//!   as U+FFFD; the number fields are ASCII anyway.

use std::path::Path;

use crate::error::{Error, Result};

/// Read `path` as text (`what` names the expected format in messages, e.g. `.ang`).
pub fn load(path: &Path, what: &str) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(&bytes, path, what)
}

/// Decode file bytes as text; see the module docs.
pub fn decode(bytes: &[u8], path: &Path, what: &str) -> Result<String> {
    let mut b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    while let Some(rest) = b.strip_suffix(b"\x1a") {
        b = rest;
    }
    if let Some(off) = b.iter().position(|&c| c < 0x20 && !matches!(c, b'\t' | b'\n' | b'\r' | 0x0c)) {
        let line = 1 + b[..off].iter().filter(|&&c| c == b'\n').count();
        return Err(Error::input(
            path,
            Some(line),
            None,
            format!(
                "byte {off} is binary data (0x{:02x}): this is not a {what} text file (a binary file under a text extension?)",
                b[off]
            ),
        ));
    }
    Ok(String::from_utf8_lossy(b).into_owned())
}

/// The lines of `text` with their 0-based index, line ends (LF, CRLF or CR) removed.
pub fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let sep = if text.contains('\n') { '\n' } else { '\r' };
    text.split(sep).map(|l| l.strip_suffix('\r').unwrap_or(l)).enumerate()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bom_crlf_and_cr_line_ends_are_read() {
        let p = Path::new("t.txt");
        let t = decode(b"\xEF\xBB\xBFa 1\r\nb 2\r\n", p, "test").unwrap();
        assert_eq!(lines(&t).map(|l| l.1).collect::<Vec<_>>(), ["a 1", "b 2", ""]);
        let t = decode(b"a 1\rb 2\r\x1a", p, "test").unwrap();
        assert_eq!(lines(&t).map(|l| l.1).collect::<Vec<_>>(), ["a 1", "b 2", ""]);
    }

    #[test]
    fn binary_bytes_are_refused_with_their_line() {
        let e = decode(b"# header\nline two\n1 2 \x00\x07 3\n", Path::new("x.ang"), ".ang").unwrap_err().to_string();
        assert!(e.contains("x.ang") && e.contains("line 3") && e.contains("byte 22") && e.contains("not a .ang text file"), "{e}");
    }
}
