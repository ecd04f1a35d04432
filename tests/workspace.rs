//! Cross-crate regression tests live in this directory.
