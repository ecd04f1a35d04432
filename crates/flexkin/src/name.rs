//! Names of enum variants a user types as text (`FromStr`/`Display` of the crate's enums).
//!
//! Matching is the same everywhere: ASCII case is ignored and `_` or a space counts as `-`, so
//! `"Root_Tangent"` names `"root-tangent"`. Each enum's `Display` writes its canonical name.

use core::fmt;

/// A text that names no variant of the enum it was parsed as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was being named, e.g. `"reference line"`.
    pub what: &'static str,
    /// The canonical names accepted.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown {}; expected ", self.what)?;
        for (i, n) in self.expected.iter().enumerate() {
            let sep = match i {
                0 => "",
                i if i + 1 == self.expected.len() => " or ",
                _ => ", ",
            };
            write!(f, "{sep}'{n}'")?;
        }
        Ok(())
    }
}

impl core::error::Error for UnknownName {}

/// Whether `text` names `canonical` (case-insensitive, `_` and ` ` as `-`).
pub(crate) fn matches(text: &str, canonical: &str) -> bool {
    let norm = |c: u8| match c {
        b'_' | b' ' => b'-',
        c => c.to_ascii_lowercase(),
    };
    text.len() == canonical.len()
        && text
            .bytes()
            .zip(canonical.bytes())
            .all(|(a, b)| norm(a) == norm(b))
}
