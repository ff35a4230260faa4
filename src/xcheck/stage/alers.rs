//! The experimental Ni series of Alers et al. (1960): the shipped CSV and the copy the
//! report interpolates.

use std::path::Path;

use crate::error::{Error, Result};

/// Alers et al. (1960) Ni: (T_K, C11, C12, C44) in Pa.
pub fn read_alers(path: &Path) -> Result<Vec<(f64, [f64; 3])>> {
    let t = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut out = vec![];
    let mut header = false;
    for (i, l) in t.lines().enumerate() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        if !header {
            if l != "T_K,C11_GPa,C12_GPa,C44_GPa" {
                return Err(Error::input(path, Some(i + 1), None, "expected header T_K,C11_GPa,C12_GPa,C44_GPa"));
            }
            header = true;
            continue;
        }
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != 4 {
            return Err(Error::input(path, Some(i + 1), None, format!("expected 4 fields, found {}", f.len())));
        }
        let mut v = [0.0; 4];
        for (k, s) in f.iter().enumerate() {
            v[k] = s.trim().parse().map_err(|_| Error::input(path, Some(i + 1), Some(["T_K", "C11_GPa", "C12_GPa", "C44_GPa"][k]), format!("`{s}` is not a number")))?;
        }
        out.push((v[0], [v[1] * 1e9, v[2] * 1e9, v[3] * 1e9]));
    }
    Ok(out)
}

pub(super) fn alers_at(a: &[(f64, [f64; 3])], t: f64) -> Option<[f64; 3]> {
    let w = a.windows(2).find(|w| w[0].0 <= t && t <= w[1].0)?;
    let s = (t - w[0].0) / (w[1].0 - w[0].0);
    Some([0, 1, 2].map(|k| w[0].1[k] + s * (w[1].1[k] - w[0].1[k])))
}

/// Alers 1960 data embedded for the report (same numbers as data/elastic/ni_alers1960.csv,
/// read at run time for the plots): linear interpolation, GPa; `None` outside 0–760 K.
pub(super) fn alers_interp(t: f64) -> Option<[f64; 3]> {
    const A: &[(f64, [f64; 3])] = &[
        (0.0, [261.2, 150.8, 131.7]),
        (100.0, [259.5, 150.7, 130.4]),
        (200.0, [255.3, 150.1, 127.0]),
        (300.0, [250.8, 150.0, 123.5]),
        (400.0, [245.4, 149.6, 119.8]),
        (500.0, [239.6, 149.0, 115.9]),
        (600.0, [232.2, 147.8, 111.8]),
        (700.0, [226.1, 147.3, 107.9]),
        (760.0, [223.2, 146.4, 105.8]),
    ];
    alers_at(A, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::xcheck::stage::ALERS_CSV;

    #[test]
    fn alers_table_matches_the_shipped_csv() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let a = read_alers(&root.join(ALERS_CSV)).unwrap();
        for t in [0.0, 300.0, 500.0, 760.0] {
            let x = alers_at(&a, t).unwrap();
            let y = alers_interp(t).unwrap();
            for k in 0..3 {
                assert!((x[k] / 1e9 - y[k]).abs() < 1e-9, "{t} {k}");
            }
        }
        assert!(alers_interp(900.0).is_none());
    }
}
