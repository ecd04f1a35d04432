//! Key paths (`link.thickness`, `channels[1].counts_per_rev`) and their positions in the file:
//! the parsed document with toml's spans, so that every error can say where its key is.

use std::fmt;
use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

/// A dotted key path into the robot file, e.g. `channels[1].counts_per_rev`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub(crate) Vec<Seg>);

impl KeyPath {
    /// The path of a top-level key.
    pub(crate) fn root(key: &str) -> Self {
        Self(vec![Seg::Key(key.to_string())])
    }

    /// This path followed by `key`.
    pub(crate) fn key(&self, key: &str) -> Self {
        let mut s = self.0.clone();
        s.push(Seg::Key(key.to_string()));
        Self(s)
    }

    /// This path followed by `[i]`.
    pub(crate) fn index(&self, i: usize) -> Self {
        let mut s = self.0.clone();
        s.push(Seg::Index(i));
        Self(s)
    }

    /// True for the empty path (the whole document).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Seg::Key(k) if i == 0 => f.write_str(k)?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(j) => write!(f, "[{j}]")?,
            }
        }
        Ok(())
    }
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    // A span may start inside a multi-byte character only if toml says so; step back to a
    // boundary rather than slice inside it.
    let mut o = offset;
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    let before = &text[..o];
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[start..].chars().count() + 1;
    (line, column)
}

/// The parsed document, kept for its spans.
pub(crate) struct Document<'i> {
    root: Spanned<DeTable<'i>>,
}

impl<'i> Document<'i> {
    /// Parses `text` (syntax only).
    pub(crate) fn parse(text: &'i str) -> Result<Self, toml::de::Error> {
        DeTable::parse(text).map(|root| Self { root })
    }

    /// What toml can make of a file with a syntax error (for the key path at the error).
    pub(crate) fn recover(text: &'i str) -> Self {
        Self {
            root: DeTable::parse_recoverable(text).0,
        }
    }

    /// The byte span of `path` in the file: the key of a table entry, the element of an array.
    /// A path that is not in the file (a missing key) gives the span of its deepest ancestor
    /// that is, and the whole file's start if none is.
    pub(crate) fn span_of(&self, path: &KeyPath) -> Range<usize> {
        let mut best = 0..0;
        let mut table: Option<&DeTable<'i>> = Some(self.root.get_ref());
        let mut value: Option<&Spanned<DeValue<'i>>> = None;
        for seg in &path.0 {
            match seg {
                Seg::Key(k) => {
                    let t = match (table, value) {
                        (Some(t), _) => t,
                        (None, Some(v)) => match v.get_ref() {
                            DeValue::Table(t) => t,
                            _ => return best,
                        },
                        (None, None) => return best,
                    };
                    let Some((key, v)) = t.iter().find(|(key, _)| key.get_ref() == k) else {
                        return best;
                    };
                    best = key.span();
                    table = None;
                    value = Some(v);
                }
                Seg::Index(i) => {
                    let Some(DeValue::Array(a)) = value.map(|v| v.get_ref()) else {
                        return best;
                    };
                    let Some(v) = a.get(*i) else {
                        return best;
                    };
                    best = v.span();
                    value = Some(v);
                }
            }
        }
        best
    }

    /// The top-level entry `key`: the span from its key to the end of its value, and its value
    /// when a string.
    pub(crate) fn top_entry(&self, key: &str) -> Option<(Range<usize>, Option<String>)> {
        let (k, v) = self
            .root
            .get_ref()
            .iter()
            .find(|(k, _)| k.get_ref() == key)?;
        let text = match v.get_ref() {
            DeValue::String(s) => Some(s.to_string()),
            _ => None,
        };
        Some((k.span().start..v.span().end, text))
    }

    /// The deepest key path whose key or value span contains byte `offset` (empty if none).
    pub(crate) fn path_at(&self, offset: usize) -> KeyPath {
        let mut path = KeyPath::default();
        walk_table(self.root.get_ref(), offset, &mut path);
        path
    }
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    span.start <= offset && offset < span.end.max(span.start + 1)
}

fn walk_table(t: &DeTable<'_>, offset: usize, path: &mut KeyPath) {
    for (k, v) in t.iter() {
        if contains(&k.span(), offset) {
            path.0.push(Seg::Key(k.get_ref().to_string()));
            return;
        }
        if contains(&v.span(), offset) || inside(v.get_ref(), offset) {
            path.0.push(Seg::Key(k.get_ref().to_string()));
            walk_value(v.get_ref(), offset, path);
            return;
        }
    }
}

/// True when a nested entry contains `offset` (a `[table]`'s own span may not cover its keys).
fn inside(v: &DeValue<'_>, offset: usize) -> bool {
    match v {
        DeValue::Table(t) => t.iter().any(|(k, v)| {
            contains(&k.span(), offset)
                || contains(&v.span(), offset)
                || inside(v.get_ref(), offset)
        }),
        DeValue::Array(a) => a
            .iter()
            .any(|e| contains(&e.span(), offset) || inside(e.get_ref(), offset)),
        _ => false,
    }
}

fn walk_value(v: &DeValue<'_>, offset: usize, path: &mut KeyPath) {
    match v {
        DeValue::Table(t) => walk_table(t, offset, path),
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                if contains(&e.span(), offset) || inside(e.get_ref(), offset) {
                    path.0.push(Seg::Index(i));
                    walk_value(e.get_ref(), offset, path);
                    return;
                }
            }
        }
        _ => {}
    }
}
