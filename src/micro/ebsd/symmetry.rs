//! Crystal-symmetry codes of the EBSD formats → Laue class.
//!
//! Kikuchi patterns fix an orientation only up to the crystal's Laue class (its point
//! group with the inversion added), so every phase is reduced to one of the 11 Laue
//! classes. The codes each format writes:
//!
//! | Laue class | system | TSL `.ang` `Symmetry` | Hermann–Mauguin point groups (also accepted in `.ang`) | Oxford Laue group (`.ctf`, `.cpr`) | space groups |
//! |---|---|---|---|---|---|
//! | -1 | triclinic | 1 | 1, -1 | 1 | 1–2 |
//! | 2/m | monoclinic | 2, 20, 21 | 2, m, 2/m | 2 | 3–15 |
//! | mmm | orthorhombic | 22 | 222, mm2, mmm | 3 | 16–74 |
//! | 4/m | tetragonal | 4 | 4, -4, 4/m | 4 | 75–88 |
//! | 4/mmm | tetragonal | 42 | 422, 4mm, -42m, -4m2, 4/mmm | 5 | 89–142 |
//! | -3 | trigonal | 3 | 3, -3 | 6 | 143–148 |
//! | -3m | trigonal | 32 | 32, 3m, -3m (321, 312, 3m1, 31m, -3m1, -31m) | 7 | 149–167 |
//! | 6/m | hexagonal | 6 | 6, -6, 6/m | 8 | 168–176 |
//! | 6/mmm | hexagonal | 62 | 622, 6mm, -6m2, -62m, 6/mmm | 9 | 177–194 |
//! | m-3 | cubic | 23 | 23, m-3 (m3) | 10 | 195–206 |
//! | m-3m | cubic | 43 | 432, -43m, m-3m (m3m) | 11 | 207–230 |
//!
//! TSL's codes (OIM: 43 cubic high, 23 cubic low, 62/6 hexagonal high/low, 42/4
//! tetragonal, 32/3 trigonal, 22 orthorhombic, 2/20/21 monoclinic with c, b or a
//! unique, 1 triclinic) and the Hermann–Mauguin symbols never collide: where a TSL code
//! is also a point-group symbol (1, 2, 3, 4, 6, 23, 32) both name the same Laue class.
//! Full symbols (`4/m-32/m`, `6/m2/m2/m`, ...) are accepted; spaces are ignored and a
//! Unicode minus (−) or an overbar (3̄) is read as `-`.
//!
//! m-3m is [`Symmetry::Cubic`]; every other class is kept as [`Symmetry::Other`] with
//! its Laue symbol. The grain, misorientation, twin and Taylor analysis uses the 24
//! rotations of 432 and refuses the other classes, m-3 included: m-3 is cubic, but its
//! 12 proper rotations (23) do not identify orientations 90° apart about ⟨100⟩, which
//! the m-3m analysis would merge.

use super::map::Symmetry;

/// A Laue class: its symbol and crystal system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LaueClass {
    /// Hermann–Mauguin symbol of the Laue class (`m-3m`, `6/mmm`, ...).
    pub symbol: &'static str,
    /// Crystal system.
    pub system: &'static str,
}

/// The 11 Laue classes in the order of the Oxford Laue-group numbers 1–11.
pub const LAUE_CLASSES: [LaueClass; 11] = [
    LaueClass { symbol: "-1", system: "triclinic" },
    LaueClass { symbol: "2/m", system: "monoclinic" },
    LaueClass { symbol: "mmm", system: "orthorhombic" },
    LaueClass { symbol: "4/m", system: "tetragonal" },
    LaueClass { symbol: "4/mmm", system: "tetragonal" },
    LaueClass { symbol: "-3", system: "trigonal" },
    LaueClass { symbol: "-3m", system: "trigonal" },
    LaueClass { symbol: "6/m", system: "hexagonal" },
    LaueClass { symbol: "6/mmm", system: "hexagonal" },
    LaueClass { symbol: "m-3", system: "cubic" },
    LaueClass { symbol: "m-3m", system: "cubic" },
];

/// Codes (TSL numbers, point groups, full symbols) of each Laue class, in the order of
/// [`LAUE_CLASSES`]; all in the normal form of [`normalise`].
const CODES: [&[&str]; 11] = [
    &["1", "-1"],
    &["2", "20", "21", "m", "2/m", "112", "121", "211", "11m", "1m1", "m11", "112/m", "12/m1", "2/m11"],
    &["22", "222", "mm2", "m2m", "2mm", "mmm", "2/m2/m2/m"],
    &["4", "-4", "4/m"],
    &["42", "422", "4mm", "-42m", "-4m2", "4/mmm", "4/m2/m2/m"],
    &["3", "-3"],
    &["32", "321", "312", "3m", "3m1", "31m", "-3m", "-3m1", "-31m", "-32/m", "-32/m1", "-312/m"],
    &["6", "-6", "6/m"],
    &["62", "622", "6mm", "-6m2", "-62m", "6/mmm", "6/m2/m2/m"],
    &["23", "m-3", "m3", "2/m-3"],
    &["43", "432", "-43m", "m-3m", "m3m", "4/m-32/m"],
];

/// The accepted codes, for messages.
pub const ACCEPTED: &str = "TSL codes 1, 2, 20, 21, 22, 3, 32, 4, 42, 6, 62, 23, 43, or a Hermann–Mauguin point group or \
     Laue class (-1, 2/m, mmm, 4/m, 4/mmm, -3, -3m, 6/m, 6/mmm, m-3, m-3m, 432, m3m, 622, ...)";

/// Normal form of a symmetry code: no whitespace, lower case, a Unicode minus or an
/// overbar (combining U+0305 / U+0304 after the digit) turned into a leading `-`.
pub fn normalise(code: &str) -> String {
    let mut out: Vec<char> = Vec::with_capacity(code.len());
    for c in code.chars() {
        match c {
            '\u{0305}' | '\u{0304}' => {
                if let Some(d) = out.pop() {
                    out.push('-');
                    out.push(d);
                }
            }
            '\u{2212}' | '\u{2013}' => out.push('-'),
            c if c.is_whitespace() => {}
            c => out.push(c.to_ascii_lowercase()),
        }
    }
    out.into_iter().collect()
}

/// The Laue class of a TSL symmetry code or a Hermann–Mauguin symbol.
pub fn laue_of_code(code: &str) -> Option<LaueClass> {
    let n = normalise(code);
    CODES.iter().position(|c| c.contains(&n.as_str())).map(|i| LAUE_CLASSES[i])
}

/// The Laue class of an Oxford Laue-group number (1–11).
pub fn laue_of_oxford(number: &str) -> Option<LaueClass> {
    let k: usize = number.trim().parse().ok()?;
    (1..=11).contains(&k).then(|| LAUE_CLASSES[k - 1])
}

/// The Laue class of a space-group number (1–230).
pub fn laue_of_space_group(number: u32) -> Option<LaueClass> {
    let i = match number {
        1..=2 => 0,
        3..=15 => 1,
        16..=74 => 2,
        75..=88 => 3,
        89..=142 => 4,
        143..=148 => 5,
        149..=167 => 6,
        168..=176 => 7,
        177..=194 => 8,
        195..=206 => 9,
        207..=230 => 10,
        _ => return None,
    };
    Some(LAUE_CLASSES[i])
}

/// The Laue class named by its symbol (as stored in [`Symmetry::Other`]).
pub fn laue_by_symbol(symbol: &str) -> Option<LaueClass> {
    LAUE_CLASSES.iter().copied().find(|l| l.symbol == symbol)
}

/// The [`Symmetry`] of a Laue class: m-3m is cubic, the rest are kept by symbol.
pub fn symmetry_of(l: LaueClass) -> Symmetry {
    if l.symbol == "m-3m" {
        Symmetry::Cubic
    } else {
        Symmetry::Other(l.symbol.to_owned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_codes_of_every_spelling_are_m3m() {
        for c in ["43", "m-3m", "m3m", "432", "-43m", "M-3M", "m −3 m", "m3\u{0305}m", "4/m -3 2/m"] {
            assert_eq!(laue_of_code(c).map(|l| l.symbol), Some("m-3m"), "{c}");
        }
        for c in ["23", "m-3", "m3", "2/m-3"] {
            assert_eq!(laue_of_code(c).map(|l| l.symbol), Some("m-3"), "{c}");
        }
    }

    #[test]
    fn tsl_codes_and_point_groups_name_the_same_laue_class() {
        let pairs = [("62", "6/mmm"), ("622", "6/mmm"), ("6", "6/m"), ("32", "-3m"), ("3", "-3"), ("42", "4/mmm"),
            ("4", "4/m"), ("22", "mmm"), ("2", "2/m"), ("20", "2/m"), ("1", "-1"), ("-6m2", "6/mmm"), ("mm2", "mmm")];
        for (code, laue) in pairs {
            assert_eq!(laue_of_code(code).map(|l| l.symbol), Some(laue), "{code}");
        }
        assert_eq!(laue_of_code("5"), None);
        assert_eq!(laue_of_code("m-4"), None);
        assert_eq!(laue_of_code(""), None);
    }

    #[test]
    fn oxford_laue_numbers_and_space_groups_agree() {
        assert_eq!(laue_of_oxford("11").unwrap().symbol, "m-3m");
        assert_eq!(laue_of_oxford("9").unwrap().symbol, "6/mmm");
        assert_eq!(laue_of_oxford("0"), None);
        assert_eq!(laue_of_oxford("12"), None);
        // Fm-3m (225, Ni), Im-3m (229, Fe-α), P6₃/mmc (194, Ti-α), Pa-3 (205, FeS₂)
        assert_eq!(laue_of_space_group(225).unwrap().symbol, "m-3m");
        assert_eq!(laue_of_space_group(229).unwrap().symbol, "m-3m");
        assert_eq!(laue_of_space_group(194).unwrap().symbol, "6/mmm");
        assert_eq!(laue_of_space_group(205).unwrap().symbol, "m-3");
        assert_eq!(laue_of_space_group(231), None);
        assert_eq!(symmetry_of(laue_of_oxford("11").unwrap()), Symmetry::Cubic);
        assert_eq!(symmetry_of(laue_of_oxford("10").unwrap()), Symmetry::Other("m-3".into()));
    }
}
