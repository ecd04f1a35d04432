//! The house's layering rules, read from the sources: no module of any crate imports a module
//! that imports it back (directly or through others), and no file of the core holds more than
//! 800 lines outside its unit tests. A module's references to its own descendants (the `mod` and
//! `pub use` lines of a `mod.rs`) are structure, not imports; nor are the links of doc comments.
//!
//! Every `crate::…`, `super::…` and `self::…` path outside comments and unit tests is resolved to
//! the module that defines what it names: a path through a folder's `mod.rs` to an item that
//! `mod.rs` re-exports (`pub use sensor::LoopSensor;`) is an import of the file it comes from
//! (`sensor.rs`), not of the folder. A glob import (`use super::*;`) outside unit tests is refused:
//! it hides which files a file depends on.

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

/// The source without its unit tests: everything from a `#[cfg(test)]` inline module on (they
/// sit at the end of a file). A `#[cfg(test)] mod tests;` declaration is kept (its file is a
/// module of its own, which nothing imports).
fn without_unit_tests(text: &str) -> &str {
    let mut from = 0;
    while let Some(i) = text[from..].find("#[cfg(test)]") {
        let at = from + i;
        let next = text[at + 12..].trim_start();
        let line = next.lines().next().unwrap_or("");
        if line.contains("mod ") && line.trim_end().ends_with('{') {
            return &text[..at];
        }
        from = at + 12;
    }
    text
}

/// `text` without its comments (`//` to the end of a line): a doc link is not an import.
fn code_only(text: &str) -> String {
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Where a path starts: at the crate root, or `up` levels above the file's module (`self::` is
/// 0, `super::` 1, `super::super::` 2).
#[derive(Clone, Debug, PartialEq)]
enum Anchor {
    Crate,
    Up(usize),
}

/// Every `crate::…`, `self::…` and `super::…` path in `text`, as its anchor and segments (braces
/// expanded one level; a glob ends in `*`).
fn paths(text: &str) -> Vec<(Anchor, Vec<String>)> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        let starts_word = i == 0
            || !(bytes[i - 1].is_ascii_alphanumeric()
                || bytes[i - 1] == b'_'
                || bytes[i - 1] == b':');
        let (anchor, skip) = if !starts_word {
            (None, rest.chars().next().map_or(1, char::len_utf8))
        } else if rest.starts_with("crate::") {
            (Some(Anchor::Crate), 7)
        } else if rest.starts_with("self::") {
            (Some(Anchor::Up(0)), 6)
        } else if rest.starts_with("super::") {
            let mut up = 0;
            let mut k = 0;
            while rest[k..].starts_with("super::") {
                up += 1;
                k += 7;
            }
            (Some(Anchor::Up(up)), k)
        } else {
            (None, rest.chars().next().map_or(1, char::len_utf8))
        };
        i += skip;
        let Some(anchor) = anchor else { continue };
        let rest = &text[i..];
        let end = rest
            .find(|c: char| {
                !(c.is_alphanumeric()
                    || matches!(c, '_' | ':' | '{' | '}' | ',' | ' ' | '\n' | '*'))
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
            out.push((anchor, base));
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
                out.push((anchor.clone(), p));
            }
        }
    }
    out
}

/// The absolute module path of `p` written in module `m` (a `mod.rs` is its folder's module:
/// there `self` is the folder and `super` the folder's parent).
fn absolute(m: &Module, anchor: &Anchor, p: &[String]) -> Vec<String> {
    let mut abs: Vec<String> = match anchor {
        Anchor::Crate => Vec::new(),
        Anchor::Up(up) => m[..m.len().saturating_sub(*up)].to_vec(),
    };
    abs.extend(p.iter().cloned());
    abs
}

/// Each module's re-exports: item name → the module path it is re-exported from (`pub use a::B`).
fn reexports(m: &Module, text: &str) -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    for stmt in text.split(';') {
        let s = stmt.trim();
        let Some(body) = s.strip_prefix("pub use ") else {
            continue;
        };
        let (anchor, body) = if let Some(b) = body.strip_prefix("crate::") {
            (Anchor::Crate, b)
        } else if let Some(b) = body.strip_prefix("self::") {
            (Anchor::Up(0), b)
        } else if let Some(b) = body.strip_prefix("super::") {
            (Anchor::Up(1), b)
        } else {
            (Anchor::Up(0), body)
        };
        let (head, items): (&str, Vec<&str>) = match body.find('{') {
            Some(b) => (
                body[..b].trim_end_matches("::"),
                body[b + 1..].trim_end_matches('}').split(',').collect(),
            ),
            None => match body.rfind("::") {
                Some(k) => (&body[..k], vec![&body[k + 2..]]),
                None => continue,
            },
        };
        let from: Vec<String> = head.split("::").map(|x| x.trim().to_string()).collect();
        for item in items {
            let name = item.split(" as ").last().unwrap_or("").trim();
            if !name.is_empty() {
                out.insert(name.to_string(), absolute(m, &anchor, &from));
            }
        }
    }
    out
}

/// The module a path names: its longest prefix that is a module, followed through re-exports
/// to the module the named item comes from.
fn resolve(
    mut path: Vec<String>,
    modules: &BTreeSet<Module>,
    exports: &BTreeMap<Module, BTreeMap<String, Vec<String>>>,
) -> Option<Module> {
    for _ in 0..8 {
        let t = (0..=path.len())
            .rev()
            .map(|k| path[..k].to_vec())
            .find(|t| modules.contains(t))?;
        let Some(item) = path.get(t.len()) else {
            return Some(t);
        };
        match exports.get(&t).and_then(|e| e.get(item)) {
            Some(from) => {
                let mut next = from.clone();
                next.extend(path[t.len()..].iter().cloned());
                if next == path {
                    return Some(t);
                }
                path = next;
            }
            None => return Some(t),
        }
    }
    None
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cycles = Vec::new();
    let mut globs = Vec::new();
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
        let texts: Vec<(Module, String)> = files
            .iter()
            // A `tests.rs` is a unit-test module (`#[cfg(test)] mod tests;`): nothing imports it.
            .filter(|f| f.file_stem().is_some_and(|s| s != "tests"))
            .map(|f| {
                let text = std::fs::read_to_string(f).unwrap();
                (module_of(&src, f), code_only(without_unit_tests(&text)))
            })
            .collect();
        let exports: BTreeMap<Module, _> = texts
            .iter()
            .map(|(m, text)| (m.clone(), reexports(m, text)))
            .collect();
        let mut edges: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
        for (m, text) in &texts {
            let targets = edges.entry(m.clone()).or_default();
            for (anchor, p) in paths(text) {
                if p.last().is_some_and(|s| s == "*") {
                    globs.push(format!("{}: {}", krate.display(), m.join("::")));
                    continue;
                }
                let Some(t) = resolve(absolute(m, &anchor, &p), &modules, &exports) else {
                    continue;
                };
                if !t.starts_with(m) {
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
        cycles.is_empty() && globs.is_empty(),
        "modules on an import circle: {cycles:#?}\nglob imports outside unit tests: {globs:#?}"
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

/// The path reader expands grouped imports, sees paths used inline and every anchor, and follows a
/// folder's re-exports to the defining file (what the circle check relies on; that it fails on a
/// real circle was checked on the simulator's former config ↔ geometry pair and on the core's
/// former `closed_loop` closure ↔ reference ↔ sensor files).
#[test]
fn the_path_reader_sees_every_anchor_and_follows_reexports() {
    let p = paths(
        "use crate::a::{b, c::D};\nlet x = crate::e::f(1);\nuse super::super::g::H;\nuse self::i;\npub(super) fn j() {}",
    );
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(
        p,
        vec![
            (Anchor::Crate, s(&["a", "b"])),
            (Anchor::Crate, s(&["a", "c"])),
            (Anchor::Crate, s(&["e", "f"])),
            (Anchor::Up(2), s(&["g", "H"])),
            (Anchor::Up(0), s(&["i"])),
        ]
    );
    let m = s(&["x", "y"]);
    assert_eq!(absolute(&m, &Anchor::Up(1), &s(&["z"])), s(&["x", "z"]));
    let modules: BTreeSet<Module> = [s(&[]), s(&["x"]), s(&["x", "y"]), s(&["x", "z"])].into();
    let exports: BTreeMap<Module, _> = [(
        s(&["x"]),
        reexports(
            &s(&["x"]),
            "mod y;\npub use z::{Z, W as V};\npub use self::y::Y;",
        ),
    )]
    .into();
    assert_eq!(
        resolve(s(&["x", "Z"]), &modules, &exports),
        Some(s(&["x", "z"]))
    );
    assert_eq!(
        resolve(s(&["x", "V"]), &modules, &exports),
        Some(s(&["x", "z"]))
    );
    assert_eq!(
        resolve(s(&["x", "Y", "new"]), &modules, &exports),
        Some(s(&["x", "y"]))
    );
    assert_eq!(resolve(s(&["x", "Q"]), &modules, &exports), Some(s(&["x"])));
    assert_eq!(
        without_unit_tests(
            "a\n#[cfg(test)]\nmod tests;\nb\n#[cfg(test)]\npub(super) mod tests {\nc"
        ),
        "a\n#[cfg(test)]\nmod tests;\nb\n"
    );
}

/// The crate layers of docs/architecture.md: each crate's `[dependencies]` on other `flexkin-*`
/// crates stay within the layers above it; adapters (CLI, Python, C) never build on each other,
/// so what one computes the others can only get from the core, the reference, the robot file or
/// the evaluation layer. A crate this table does not know fails the test until it is placed.
#[test]
fn crates_depend_only_on_the_layers_above_them() {
    let allowed: BTreeMap<&str, &[&str]> = BTreeMap::from([
        ("flexkin", &[][..]),
        ("flexkin-sim", &[][..]),
        ("flexkin-nostd-check", &["flexkin"][..]),
        ("flexkin-robot", &["flexkin", "flexkin-sim"][..]),
        ("flexkin-eval", &["flexkin", "flexkin-sim"][..]),
        (
            "flexkin-cli",
            &["flexkin", "flexkin-sim", "flexkin-robot", "flexkin-eval"][..],
        ),
        (
            "flexkin-py",
            &["flexkin", "flexkin-sim", "flexkin-robot", "flexkin-eval"][..],
        ),
        ("flexkin-ffi", &["flexkin", "flexkin-robot"][..]),
    ]);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut wrong = Vec::new();
    let mut seen = 0;
    for entry in std::fs::read_dir(&root).unwrap() {
        let dir = entry.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if !manifest.is_file() {
            continue;
        }
        seen += 1;
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let Some(ok) = allowed.get(name.as_str()) else {
            wrong.push(format!("{name}: not in the layer table"));
            continue;
        };
        let mut section = String::new();
        for line in std::fs::read_to_string(&manifest).unwrap().lines() {
            let line = line.trim();
            if line.starts_with('[') {
                section = line.to_string();
            } else if section == "[dependencies]" && line.starts_with("flexkin") {
                let dep = line.split(['=', ' ', '.']).next().unwrap();
                if !ok.contains(&dep) {
                    wrong.push(format!("{name} depends on {dep}"));
                }
            }
        }
    }
    assert!(
        seen >= 8,
        "read only {seen} crates under {}",
        root.display()
    );
    assert!(
        wrong.is_empty(),
        "dependencies against the layers: {wrong:#?}"
    );
}
