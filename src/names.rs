//! Names as users write them: the one rule by which every user-facing name is looked
//! up (potentials, presets, bond-stiffness families, units, modes, stage names, table
//! rows), on the command line and in scenes alike.
//!
//! A given name matches an accepted one
//!
//! 1. exactly, else
//! 2. ignoring surrounding blanks and case (compared in Unicode lowercase), when that
//!    leaves exactly one accepted name (`Ni99` → `ni99`, `mpa` → `MPa`, ` Table13 ` →
//!    `table13`).
//!
//! Two accepted names that differ only in case (say `mPa` and `MPa`) are never matched
//! loosely: a name equal to both apart from case is ambiguous, and the error names the
//! candidates. Every error lists what is accepted. Nothing else is guessed: no prefixes,
//! no edit distance, no dropped separators (`ni-99` is not `ni99`).

use std::fmt;

/// A name that matched no accepted name, or more than one apart from case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameError {
    /// What was being named (`potential`, `stress unit`, ...).
    pub what: String,
    /// The name as given.
    pub given: String,
    /// The accepted names, in their order.
    pub accepted: Vec<String>,
    /// The accepted names equal to the given one apart from case (two or more when
    /// ambiguous; empty when unknown).
    pub candidates: Vec<String>,
}

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = self.accepted.join(", ");
        if self.candidates.len() > 1 {
            write!(
                f,
                "{} `{}` is ambiguous: it matches {} apart from case; write it exactly as one of: {list}",
                self.what,
                self.given,
                self.candidates.iter().map(|c| format!("`{c}`")).collect::<Vec<_>>().join(" and ")
            )
        } else {
            write!(f, "unknown {} `{}`; expected one of: {list}", self.what, self.given)
        }
    }
}

impl std::error::Error for NameError {}

/// Index of `given` among `accepted` by the rule of the module docs; `what` names the
/// kind of name for the error.
pub fn position<S: AsRef<str>>(what: &str, given: &str, accepted: &[S]) -> Result<usize, NameError> {
    if let Some(i) = accepted.iter().position(|a| a.as_ref() == given) {
        return Ok(i);
    }
    let g = given.trim().to_lowercase();
    let loose: Vec<usize> = (0..accepted.len()).filter(|&i| accepted[i].as_ref().trim().to_lowercase() == g).collect();
    match loose.as_slice() {
        [i] => Ok(*i),
        _ => Err(NameError {
            what: what.to_owned(),
            given: given.to_owned(),
            accepted: accepted.iter().map(|a| a.as_ref().to_owned()).collect(),
            candidates: loose.iter().map(|&i| accepted[i].as_ref().to_owned()).collect(),
        }),
    }
}

/// The accepted name `given` stands for (see [`position`]).
pub fn resolve<'a>(what: &str, given: &str, accepted: &[&'a str]) -> Result<&'a str, NameError> {
    position(what, given, accepted).map(|i| accepted[i])
}

/// The value of `given` in a table of (name, value) pairs; several names may share a
/// value (aliases such as `h`, `hr`, `hour`).
pub fn pick<T: Clone>(what: &str, given: &str, table: &[(&str, T)]) -> Result<T, NameError> {
    let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
    position(what, given, &names).map(|i| table[i].1.clone())
}

/// The names of a (name, value) table, comma-separated, for messages.
pub fn listed<T>(table: &[(&str, T)]) -> String {
    table.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Deserialise a string through [`pick`]: the body of a `Deserialize` impl for an enum
/// whose scene spelling is a name (its `Serialize` writes the first name of its value).
pub fn deserialize<'de, D, T>(d: D, what: &str, table: &[(&str, T)]) -> Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Clone,
{
    let s = <String as serde::Deserialize>::deserialize(d)?;
    pick(what, &s, table).map_err(serde::de::Error::custom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_then_case_insensitive_when_unambiguous() {
        let acc = ["ni99", "ni_u3", "meam2nn"];
        assert_eq!(resolve("potential", "ni99", &acc).unwrap(), "ni99");
        assert_eq!(resolve("potential", "Ni99", &acc).unwrap(), "ni99");
        assert_eq!(resolve("potential", " NI_U3 ", &acc).unwrap(), "ni_u3");
        let e = resolve("potential", "ni-99", &acc).unwrap_err();
        assert!(e.candidates.is_empty());
        assert_eq!(e.to_string(), "unknown potential `ni-99`; expected one of: ni99, ni_u3, meam2nn");
    }

    #[test]
    fn names_equal_apart_from_case_are_only_matched_exactly() {
        let acc = ["mPa", "MPa", "Pa"];
        assert_eq!(resolve("unit", "mPa", &acc).unwrap(), "mPa");
        assert_eq!(resolve("unit", "MPa", &acc).unwrap(), "MPa");
        assert_eq!(resolve("unit", "pa", &acc).unwrap(), "Pa");
        let e = resolve("unit", "mpa", &acc).unwrap_err();
        assert_eq!(e.candidates, vec!["mPa", "MPa"]);
        let m = e.to_string();
        assert!(m.contains("ambiguous") && m.contains("`mPa` and `MPa`") && m.contains("mPa, MPa, Pa"), "{m}");
    }

    #[test]
    fn aliases_share_a_value() {
        let t = [("s", 1.0), ("min", 60.0), ("h", 3600.0), ("hour", 3600.0)];
        assert_eq!(pick("time unit", "Hour", &t).unwrap(), 3600.0);
        assert_eq!(pick("time unit", "MIN", &t).unwrap(), 60.0);
        assert!(pick("time unit", "day", &t).unwrap_err().to_string().ends_with("s, min, h, hour"));
    }
}
