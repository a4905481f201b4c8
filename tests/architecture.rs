//! The layering of docs/architecture.md, checked against the code: every
//! library module is placed in a layer, imports only modules of its own
//! layer or below, and the imports form no cycle; the library never names
//! the binary's modules. Imports are read from the source: every
//! `crate::NAME` outside comments, in every file of the module.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Module name to layer number, from the doc's table.
fn layers() -> BTreeMap<String, u32> {
    let doc = std::fs::read_to_string(root().join("docs/architecture.md")).expect("docs/architecture.md");
    let mut out = BTreeMap::new();
    for line in doc.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let Some(layer) = cells.get(1).and_then(|c| c.parse::<u32>().ok()) else { continue };
        for module in cells[2].split(',') {
            let name = module.trim().trim_matches('`').to_string();
            assert!(out.insert(name.clone(), layer).is_none(), "{name} is placed twice in docs/architecture.md");
        }
    }
    assert!(out.len() > 10, "docs/architecture.md has no layer table");
    out
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).expect("readable folder") {
        let path = entry.expect("folder entry").path();
        if path.is_dir() {
            out.extend(rust_files(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out
}

/// The source without `//` comments (doc comments included: a doc link is
/// not an import).
fn code_of(text: &str) -> String {
    text.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

/// The library's modules (top-level names under src/) and the modules each
/// one names with `crate::`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let src = root().join("src");
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in rust_files(&src) {
        let rel = file.strip_prefix(&src).expect("under src");
        let first = rel.components().next().expect("a path").as_os_str().to_string_lossy().into_owned();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" || module == "cli" {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&file).expect("readable source"));
        let used = out.entry(module.clone()).or_default();
        for (i, _) in code.match_indices("crate::") {
            let name: String = code[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            if name != module {
                used.insert(name);
            }
        }
    }
    out
}

#[test]
fn every_module_is_placed_in_a_layer() {
    let layers = layers();
    let modules = imports();
    for m in modules.keys() {
        assert!(layers.contains_key(m), "src/{m} is in no layer of docs/architecture.md");
    }
    for m in layers.keys() {
        assert!(modules.contains_key(m), "docs/architecture.md places {m}, which is not a module of src/");
    }
}

#[test]
fn modules_import_only_their_layer_and_below() {
    let layers = layers();
    let mut wrong = Vec::new();
    for (m, used) in imports() {
        for u in used {
            match (layers.get(&m), layers.get(&u)) {
                (Some(a), Some(b)) if b <= a => {}
                (a, b) => wrong.push(format!("{m} (layer {a:?}) imports {u} (layer {b:?})")),
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the layering:\n{}", wrong.join("\n"));
}

#[test]
fn imports_form_no_cycle() {
    let graph = imports();
    // Depth-first search; a module met again on the current stack closes a cycle.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if done.contains(m) {
            return None;
        }
        if let Some(i) = stack.iter().position(|s| s == m) {
            let mut cycle = stack[i..].to_vec();
            cycle.push(m.to_string());
            return Some(cycle);
        }
        stack.push(m.to_string());
        for next in graph.get(m).into_iter().flatten() {
            if let Some(c) = visit(next, graph, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        if let Some(cycle) = visit(m, &graph, &mut Vec::new(), &mut done) {
            panic!("import cycle: {}", cycle.join(" -> "));
        }
    }
}

#[test]
fn the_library_never_names_the_binary() {
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).expect("src/lib.rs");
    assert!(!code_of(&lib).contains("mod cli"), "src/lib.rs must not declare the binary's cli module");
    for (m, used) in imports() {
        assert!(!used.contains("cli") && !used.contains("main"), "{m} names the binary");
    }
    // The binary reaches the library through its public API only.
    for file in rust_files(&root().join("src/cli")).into_iter().chain([root().join("src/main.rs")]) {
        let code = code_of(&std::fs::read_to_string(&file).expect("readable source"));
        for (i, _) in code.match_indices("crate::") {
            assert!(
                code[i..].starts_with("crate::cli"),
                "{}: the binary names a library path with crate::",
                file.display()
            );
        }
    }
}

/// The first path segments named after `prefix` in `code`: `prefix::a`
/// gives a, `prefix::{a::X, b}` gives a and b.
fn segments_after(code: &str, prefix: &str) -> Vec<String> {
    let ident = |s: &str| s.trim().chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect::<String>();
    let mut out = Vec::new();
    for (i, _) in code.match_indices(prefix) {
        let rest = &code[i + prefix.len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // The list's top-level entries, nested braces skipped.
            let (mut depth, mut start) = (0usize, 0usize);
            for (j, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        out.push(ident(&group[start..j]));
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(ident(&group[start..j]));
                        start = j + 1;
                    }
                    _ => {}
                }
            }
        } else {
            out.push(ident(rest));
        }
    }
    out
}

/// Within each module folder, the files' imports of their sibling files
/// (`super::sibling`, `crate::module::sibling`) form no cycle either.
#[test]
fn files_within_a_module_import_each_other_in_no_cycle() {
    let src = root().join("src");
    for entry in std::fs::read_dir(&src).expect("src/") {
        let dir = entry.expect("entry").path();
        if !dir.is_dir() {
            continue;
        }
        let module = dir.file_name().expect("a name").to_string_lossy().into_owned();
        let files: Vec<PathBuf> = rust_files(&dir)
            .into_iter()
            .filter(|f| f.parent() == Some(dir.as_path()) && !f.ends_with("mod.rs"))
            .collect();
        let stems: BTreeSet<String> =
            files.iter().map(|f| f.file_stem().expect("a stem").to_string_lossy().into_owned()).collect();
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for f in &files {
            let stem = f.file_stem().expect("a stem").to_string_lossy().into_owned();
            let code = code_of(&std::fs::read_to_string(f).expect("readable source"));
            let named = segments_after(&code, "super::")
                .into_iter()
                .chain(segments_after(&code, &format!("crate::{module}::")));
            let edges = graph.entry(stem.clone()).or_default();
            edges.extend(named.filter(|n| stems.contains(n) && *n != stem));
        }
        // Remove files with no remaining importers until none is left: what
        // stays holds a cycle.
        let mut left = graph.clone();
        loop {
            let leaf = left.iter().find(|(_, e)| e.iter().all(|n| !left.contains_key(n))).map(|(k, _)| k.clone());
            match leaf {
                Some(k) => {
                    left.remove(&k);
                }
                None => break,
            }
        }
        assert!(left.is_empty(), "src/{module}/: files import each other in a cycle among {:?}", left.keys());
    }
}

/// The check itself works: an import upward is caught.
#[test]
fn an_upward_import_would_be_caught() {
    let layers = layers();
    assert!(layers["integrator"] > layers["material"]);
    assert!(code_of("use crate::integrator; // crate::render").contains("crate::integrator"));
    assert!(!code_of("/// see [`crate::render`]").contains("crate::render"));
    assert_eq!(segments_after("use super::{gather::{A, B}, walk};", "super::"), ["gather", "walk"]);
}
