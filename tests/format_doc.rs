//! docs/scene-format.md is kept in step with the parser: every key of the
//! file format's serde types (src/scene/desc.rs) has a row in its tables,
//! every type tag and every keyword the loader accepts (src/scene/build.rs)
//! is named in it, and its complete example parses.

mod common;
use photon_render::scene::{self, Overrides};

fn doc() -> String {
    std::fs::read_to_string(common::root().join("docs/scene-format.md")).unwrap()
}

fn source(rel: &str) -> String {
    std::fs::read_to_string(common::root().join(rel)).unwrap()
}

/// Field names declared in desc.rs (`name: Type,` lines, `pub` or not).
fn desc_fields() -> Vec<String> {
    let mut out = Vec::new();
    for line in source("src/scene/desc.rs").lines() {
        let t = line.trim_start().trim_start_matches("pub ");
        if line.starts_with("    ")
            && !line.trim_start().starts_with("//")
            && let Some((name, rest)) = t.split_once(':')
            && !name.is_empty()
            && name.chars().all(|c| c.is_ascii_lowercase() || c == '_')
            && !rest.starts_with(':')
            && rest.trim_end().ends_with(',')
        {
            out.push(name.to_string());
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Variant names of desc.rs's tagged enums, as the file spells them (kebab-case).
fn type_tags() -> Vec<String> {
    let src = source("src/scene/desc.rs");
    let mut out = Vec::new();
    let mut in_tagged = false;
    for line in src.lines() {
        if line.contains("#[serde(tag = \"type\"") {
            in_tagged = true;
        } else if line.starts_with('}') {
            in_tagged = false;
        } else if in_tagged && line.starts_with("    ") && !line.starts_with("     ") {
            let name = line.trim().trim_end_matches(" {").trim_end_matches(',');
            if name.chars().next().is_some_and(|c| c.is_ascii_uppercase()) && name.chars().all(char::is_alphanumeric) {
                let mut kebab = String::new();
                for (i, c) in name.chars().enumerate() {
                    if c.is_ascii_uppercase() && i > 0 {
                        kebab.push('-');
                    }
                    kebab.push(c.to_ascii_lowercase());
                }
                out.push(kebab);
            }
        }
    }
    out
}

/// The keywords of the loader's option lists: the `("word", value)`
/// tuples of every `&[("...` list in build.rs and settings.rs.
fn keywords() -> Vec<String> {
    let src = source("src/scene/build.rs") + &source("src/scene/settings.rs");
    let mut out = Vec::new();
    for (i, _) in src.match_indices("&[(\"") {
        let list = &src[i + 2..];
        let list = &list[..list.find(']').unwrap_or(list.len())];
        for (j, _) in list.match_indices("(\"") {
            let rest = &list[j + 2..];
            if let Some(end) = rest.find("\", ") {
                out.push(rest[..end].to_string());
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

#[test]
fn every_key_of_the_parser_has_a_row() {
    let doc = doc();
    let fields = desc_fields();
    assert!(fields.len() > 40, "found only {} keys in desc.rs: {fields:?}", fields.len());
    // A key has a table row, or is a table ([name], [[name]], [name.NAME])
    // or an inline table's key (name = ...).
    let named =
        |f: &str| ["| {} |", "[{}]", "[[{}]]", "[{}.", "{} = "].iter().any(|p| doc.contains(&p.replace("{}", f)));
    let missing: Vec<&String> = fields.iter().filter(|f| !named(f)).collect();
    assert!(missing.is_empty(), "keys with no row in docs/scene-format.md: {missing:?}");
}

#[test]
fn every_type_tag_and_keyword_is_named() {
    let doc = doc();
    let words: Vec<String> = type_tags().into_iter().chain(keywords()).collect();
    assert!(words.len() > 20, "found only {words:?}");
    let missing: Vec<&String> = words.iter().filter(|w| !doc.contains(&format!("\"{w}\""))).collect();
    assert!(missing.is_empty(), "not named in docs/scene-format.md: {missing:?}");
}

#[test]
fn the_complete_example_parses() {
    let doc = doc();
    let example = doc.split("## A complete example").nth(1).expect("the example section");
    let block = example.split("```toml\n").nth(1).and_then(|b| b.split("```").next()).expect("a toml block");
    // Placed in scenes/, so that its mesh file resolves to scenes/bunny.obj.
    let path = common::root().join("scenes/example.toml");
    let scene = scene::parse(&path, block, &Overrides::default()).unwrap_or_else(|e| panic!("{e}")).scene;
    assert_eq!(scene.materials.len(), 6);
    assert_eq!(scene.shapes.len(), 5);
}
