//! The house's layering rules, read from the sources: no module of any crate imports a module
//! that imports it back (directly or through others), and no file of the core holds more than
//! 800 lines outside its unit tests. A module's references to its own descendants (the `mod` and
//! `pub use` lines of a `mod.rs`) are structure, not imports; nor are the links of doc comments.
//!
//! Limit: only `crate::…` paths are read. `super::…` imports are not yet resolved, and there the
//! core still has circles (`closed_loop`: `closure` ↔ `reference` ↔ `sensor`, whose files each
//! add `impl LoopSensor` blocks; `modal`: `dense` ↔ `lanczos`); resolving `super::` here is the
//! next step, after those are untangled.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file relative to its crate's `src/`.
fn module_of(src: &Path, file: &Path) -> Module {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut m: Module = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    if matches!(m.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        m.pop();
    }
    m
}

/// The source without its `#[cfg(test)] mod tests { … }` tail.
fn without_unit_tests(text: &str) -> &str {
    text.find("#[cfg(test)]\nmod tests")
        .map_or(text, |i| &text[..i])
}

/// `text` without its comments (`//` to the end of a line): a doc link is not an import.
fn code_only(text: &str) -> String {
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every `crate::a::b…` path in `text`, as its segments (braces expanded one level).
fn crate_paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + 7..];
        let end = rest
            .find(|c: char| {
                !(c.is_alphanumeric()
                    || c == '_'
                    || c == ':'
                    || c == '{'
                    || c == '}'
                    || c == ','
                    || c == ' '
                    || c == '\n')
            })
            .unwrap_or(rest.len());
        let seg = &rest[..end];
        let (head, group) = match seg.find('{') {
            Some(b) => (&seg[..b], seg[b + 1..].split('}').next().unwrap_or("")),
            None => (seg.split([' ', '\n', ',', '}']).next().unwrap_or(""), ""),
        };
        let base: Vec<String> = head
            .split("::")
            .filter(|s| !s.trim().is_empty())
            .map(|s| s.trim().to_string())
            .collect();
        if group.is_empty() {
            out.push(base);
        } else {
            for item in group.split(',') {
                let mut p = base.clone();
                p.extend(
                    item.trim()
                        .split("::")
                        .take(1)
                        .filter(|s| !s.is_empty())
                        .map(str::to_string),
                );
                out.push(p);
            }
        }
    }
    out
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cycles = Vec::new();
    let mut crates: Vec<_> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    crates.sort();
    for krate in crates {
        let src = krate.join("src");
        if !src.is_dir() {
            continue;
        }
        let mut files = Vec::new();
        rust_files(&src, &mut files);
        let modules: BTreeSet<Module> = files.iter().map(|f| module_of(&src, f)).collect();
        let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
        for f in &files {
            let m = module_of(&src, f);
            let text = std::fs::read_to_string(f).unwrap();
            let targets = edges.entry(m.clone()).or_default();
            for p in crate_paths(&code_only(without_unit_tests(&text))) {
                let Some(t) = (1..=p.len())
                    .rev()
                    .map(|k| p[..k].to_vec())
                    .find(|t| modules.contains(t))
                else {
                    continue;
                };
                if !t.starts_with(&m) {
                    targets.insert(t);
                }
            }
        }
        // A cycle: some module reaches itself.
        for start in edges.keys() {
            let mut seen = BTreeSet::new();
            let mut stack: Vec<&Module> = edges[start].iter().collect();
            while let Some(n) = stack.pop() {
                if n == start {
                    cycles.push(format!("{}: {}", krate.display(), start.join("::")));
                    break;
                }
                if seen.insert(n.clone()) {
                    stack.extend(edges.get(n).into_iter().flatten());
                }
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "modules on an import circle: {cycles:#?}"
    );
}

#[test]
fn no_core_file_holds_more_than_800_lines_outside_its_tests() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/flexkin/src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let long: Vec<_> = files
        .iter()
        .filter_map(|f| {
            let n = without_unit_tests(&std::fs::read_to_string(f).unwrap())
                .lines()
                .count();
            (n > 800).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "split by concept: {long:#?}");
}

/// The path reader expands grouped imports and sees paths used inline (what the circle check
/// relies on; that it fails on a real circle was checked on the simulator's former
/// config ↔ geometry pair).
#[test]
fn the_path_reader_sees_grouped_and_plain_imports() {
    let p = crate_paths("use crate::a::{b, c::D};\nlet x = crate::e::f(1);");
    assert_eq!(p, vec![vec!["a", "b"], vec!["a", "c"], vec!["e", "f"]]);
}
