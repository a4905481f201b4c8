//! pbrt-v4's scene text into a flat list of directives: the tokenizer
//! (comments, quoted strings with escapes, brackets, bare words), each
//! directive's positional arguments and its typed parameter list, and
//! `Include` / `Import` read in place (a name relative to the top-level
//! file's folder, as pbrt resolves every name, or failing that to the
//! including file's; an `Import`'s graphics state kept to itself).
//! Every directive and parameter keeps the file, line and column it came
//! from, so the converter's errors can point at them.

use crate::error::{Error, Location, Result};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where something was written: a file and a place in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Loc {
    /// The file.
    pub file: Arc<PathBuf>,
    /// Line and column.
    pub at: Location,
}

impl Loc {
    /// An error here (on one line: control characters a quoted name
    /// may hold are written as escapes).
    #[must_use]
    pub fn err(&self, msg: impl Into<String>) -> Error {
        Error::Scene { file: self.file.to_path_buf(), at: Some(self.at), msg: one_line(&msg.into()) }
    }
}

/// `text` with its control characters written as escapes.
#[must_use]
pub fn one_line(text: &str) -> String {
    text.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

/// A parameter's values, as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Numbers (integers are numbers too; the type says which it must be).
    Numbers(Vec<f64>),
    /// Quoted strings.
    Strings(Vec<String>),
    /// `true` / `false`, bare or quoted.
    Bools(Vec<bool>),
}

/// One `"type name" value` pair of a directive's parameter list.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Its declared type ("float", "rgb", "point3", ...).
    pub ty: String,
    /// Its name.
    pub name: String,
    /// Its values.
    pub values: Values,
    /// Where its declaration is.
    pub loc: Loc,
}

/// A positional argument of a directive.
#[derive(Debug, Clone, PartialEq)]
pub enum Arg {
    /// A number.
    Number(f64),
    /// A quoted string.
    Str(String),
}

/// One directive: its name, positional arguments and parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct Directive {
    /// "Shape", "Translate", ...
    pub name: String,
    /// Positional arguments (a `Transform`'s 16 numbers, a `Shape`'s type).
    pub args: Vec<Arg>,
    /// The parameter list.
    pub params: Vec<Param>,
    /// Where the directive's name is.
    pub loc: Loc,
}

/// Deepest nesting of `Include`s (deeper is taken for a cycle).
const MAX_INCLUDE_DEPTH: usize = 32;

/// Read `path` (whose text is `text`) and every file it includes.
///
/// # Errors
/// A syntax error, an unknown directive, or an included file that cannot
/// be read: located.
pub fn parse_file(path: &Path, text: &str) -> Result<Vec<Directive>> {
    let mut out = Vec::new();
    let root = path.parent().unwrap_or(Path::new("."));
    parse_into(path, text, root, 0, &mut out)?;
    Ok(out)
}

/// Where a file named `rel` in a file of folder `here` is: in the
/// top-level file's folder `root` if it is there (pbrt's own rule for
/// every name), else beside the file that names it, else (missing) in
/// `root`.
#[must_use]
pub fn resolve(rel: &str, here: &Path, root: &Path) -> PathBuf {
    let far = root.join(rel);
    if far.exists() {
        return far;
    }
    let near = here.join(rel);
    if near.exists() { near } else { far }
}

fn parse_into(path: &Path, text: &str, root: &Path, depth: usize, out: &mut Vec<Directive>) -> Result<()> {
    let file = Arc::new(path.to_path_buf());
    let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
    let mut lex = Lexer { text, pos: 0, file: file.clone(), line_starts };
    while let Some(tok) = lex.next()? {
        let loc = lex.loc(tok.start);
        let Tok::Word(name) = tok.kind else {
            return Err(loc.err(format!("expected a directive, found {}", tok.kind.describe())));
        };
        let Some(shape) = directive_shape(name) else {
            return Err(loc.err(format!("unknown directive \"{name}\"")));
        };
        let mut d = Directive { name: name.to_string(), args: Vec::new(), params: Vec::new(), loc: loc.clone() };
        match shape {
            Shape::Bare => {}
            Shape::Numbers(n) => {
                for _ in 0..n {
                    d.args.push(Arg::Number(lex.number(name)?));
                }
            }
            Shape::Bracketed16 => {
                let open = lex.expect_next(name)?;
                let bracketed = matches!(open.kind, Tok::Open);
                if !bracketed {
                    lex.pos = open.start;
                }
                for _ in 0..16 {
                    d.args.push(Arg::Number(lex.number(name)?));
                }
                if bracketed {
                    let close = lex.expect_next(name)?;
                    if !matches!(close.kind, Tok::Close) {
                        return Err(lex.loc(close.start).err(format!("{name}: expected ']' after 16 numbers")));
                    }
                }
            }
            Shape::Strings(n) => {
                for _ in 0..n {
                    d.args.push(Arg::Str(lex.string(name)?));
                }
            }
            Shape::StringsThenParams(n) => {
                for _ in 0..n {
                    d.args.push(Arg::Str(lex.string(name)?));
                }
                d.params = lex.params()?;
            }
            Shape::OneOrTwoStrings => {
                d.args.push(Arg::Str(lex.string(name)?));
                let save = lex.pos;
                match lex.next()? {
                    Some(Token { kind: Tok::Str(s), .. }) => d.args.push(Arg::Str(s)),
                    _ => lex.pos = save,
                }
            }
            Shape::NameThenValue => {
                d.args.push(Arg::Str(lex.string(name)?));
                let t = lex.expect_next(name)?;
                match t.kind {
                    Tok::Str(s) => d.args.push(Arg::Str(s)),
                    Tok::Word(w) => d.args.push(Arg::Str(w.to_string())),
                    other => {
                        return Err(lex
                            .loc(t.start)
                            .err(format!("{name}: expected a value, found {}", other.describe())));
                    }
                }
            }
            Shape::Word => {
                let t = lex.expect_next(name)?;
                match t.kind {
                    Tok::Word(w) => d.args.push(Arg::Str(w.to_string())),
                    other => {
                        return Err(lex
                            .loc(t.start)
                            .err(format!("{name}: expected a word, found {}", other.describe())));
                    }
                }
            }
        }
        if name == "Include" || name == "Import" {
            let Some(Arg::Str(rel)) = d.args.first() else { unreachable!("Include has one string") };
            if depth >= MAX_INCLUDE_DEPTH {
                return Err(
                    loc.err(format!("{name} \"{rel}\": more than {MAX_INCLUDE_DEPTH} nested includes (a cycle?)"))
                );
            }
            let target = resolve(rel, path.parent().unwrap_or(Path::new(".")), root);
            let inner = std::fs::read_to_string(&target)
                .map_err(|e| loc.err(format!("{name} \"{rel}\": cannot read {} ({e})", target.display())))?;
            // An Import's graphics state stays inside it.
            let wrap =
                |name: &str| Directive { name: name.into(), args: Vec::new(), params: Vec::new(), loc: loc.clone() };
            if name == "Import" {
                out.push(wrap("AttributeBegin"));
            }
            parse_into(&target, &inner, root, depth + 1, out)?;
            if name == "Import" {
                out.push(wrap("AttributeEnd"));
            }
            continue;
        }
        out.push(d);
    }
    Ok(())
}

/// What follows a directive's name.
#[derive(Debug, Clone, Copy)]
enum Shape {
    /// Nothing.
    Bare,
    /// This many numbers.
    Numbers(usize),
    /// Sixteen numbers, in brackets.
    Bracketed16,
    /// This many quoted strings.
    Strings(usize),
    /// This many quoted strings, then a parameter list.
    StringsThenParams(usize),
    /// One quoted string, or two.
    OneOrTwoStrings,
    /// A quoted name, then its value as one token (`Option`).
    NameThenValue,
    /// One bare word (`ActiveTransform StartTime`).
    Word,
}

fn directive_shape(name: &str) -> Option<Shape> {
    Some(match name {
        "Identity" | "WorldBegin" | "WorldEnd" | "AttributeBegin" | "AttributeEnd" | "TransformBegin"
        | "TransformEnd" | "ReverseOrientation" | "ObjectEnd" => Shape::Bare,
        "Translate" | "Scale" => Shape::Numbers(3),
        "Rotate" => Shape::Numbers(4),
        "LookAt" => Shape::Numbers(9),
        "TransformTimes" => Shape::Numbers(2),
        "Transform" | "ConcatTransform" => Shape::Bracketed16,
        "CoordinateSystem" | "CoordSysTransform" | "NamedMaterial" | "ObjectBegin" | "ObjectInstance" | "Include"
        | "Import" | "ColorSpace" => Shape::Strings(1),
        "ActiveTransform" => Shape::Word,
        "Camera" | "Film" | "Sampler" | "Integrator" | "PixelFilter" | "Accelerator" | "Shape" | "Material"
        | "MakeNamedMaterial" | "LightSource" | "AreaLightSource" | "MakeNamedMedium" | "Attribute" => {
            Shape::StringsThenParams(1)
        }
        "Texture" => Shape::StringsThenParams(3),
        "MediumInterface" => Shape::OneOrTwoStrings,
        "Option" => Shape::NameThenValue,
        _ => return None,
    })
}

/// A token's kind.
#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    /// A bare word: a directive name, a number, `true` or `false`.
    Word(&'a str),
    /// A quoted string, escapes resolved.
    Str(String),
    /// `[`.
    Open,
    /// `]`.
    Close,
}

impl Tok<'_> {
    fn describe(&self) -> String {
        match self {
            Tok::Word(w) => format!("\"{w}\""),
            Tok::Str(s) => format!("the string \"{s}\""),
            Tok::Open => "'['".into(),
            Tok::Close => "']'".into(),
        }
    }
}

#[derive(Debug)]
struct Token<'a> {
    kind: Tok<'a>,
    start: usize,
}

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    file: Arc<PathBuf>,
    /// Byte offsets where lines start (a location is a binary search, so
    /// locating every directive and parameter of a large file stays cheap).
    line_starts: Vec<usize>,
}

impl<'a> Lexer<'a> {
    fn loc(&self, offset: usize) -> Loc {
        let offset = self.text.floor_char_boundary(offset.min(self.text.len()));
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        let col = self.text[start..offset].chars().count() + 1;
        Loc { file: self.file.clone(), at: Location { line, col } }
    }

    fn next(&mut self) -> Result<Option<Token<'a>>> {
        let bytes = self.text.as_bytes();
        loop {
            while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos < bytes.len() && bytes[self.pos] == b'#' {
                while self.pos < bytes.len() && bytes[self.pos] != b'\n' {
                    self.pos += 1;
                }
                continue;
            }
            break;
        }
        let start = self.pos;
        let Some(&c) = bytes.get(start) else { return Ok(None) };
        let kind = match c {
            b'[' => {
                self.pos += 1;
                Tok::Open
            }
            b']' => {
                self.pos += 1;
                Tok::Close
            }
            b'"' => {
                let mut s = String::new();
                let mut chars = self.text[start + 1..].char_indices();
                loop {
                    let Some((i, ch)) = chars.next() else {
                        return Err(self
                            .loc(start)
                            .err("unterminated string (no closing '\"' before the end of the file)"));
                    };
                    match ch {
                        '"' => {
                            self.pos = start + 1 + i + 1;
                            break;
                        }
                        '\n' => return Err(self.loc(start).err("unterminated string (a line ends inside it)")),
                        '\\' => {
                            let Some((_, e)) = chars.next() else {
                                return Err(self.loc(start).err("unterminated string (it ends in a '\\')"));
                            };
                            s.push(match e {
                                'n' => '\n',
                                't' => '\t',
                                'r' => '\r',
                                'b' => '\u{8}',
                                'f' => '\u{c}',
                                other => other,
                            });
                        }
                        other => s.push(other),
                    }
                }
                Tok::Str(s)
            }
            _ => {
                while self.pos < bytes.len()
                    && !bytes[self.pos].is_ascii_whitespace()
                    && !matches!(bytes[self.pos], b'"' | b'[' | b']' | b'#')
                {
                    self.pos += 1;
                }
                // Stop at a character boundary (a stray non-ASCII byte run).
                while !self.text.is_char_boundary(self.pos) {
                    self.pos += 1;
                }
                Tok::Word(&self.text[start..self.pos])
            }
        };
        Ok(Some(Token { kind, start }))
    }

    fn expect_next(&mut self, what: &str) -> Result<Token<'a>> {
        let end = self.text.len();
        self.next()?.ok_or_else(|| self.loc(end).err(format!("{what}: the file ends too soon")))
    }

    fn number(&mut self, what: &str) -> Result<f64> {
        let t = self.expect_next(what)?;
        match t.kind {
            Tok::Word(w) => {
                parse_number(w).ok_or_else(|| self.loc(t.start).err(format!("{what}: \"{w}\" is not a number")))
            }
            other => Err(self.loc(t.start).err(format!("{what}: expected a number, found {}", other.describe()))),
        }
    }

    fn string(&mut self, what: &str) -> Result<String> {
        let t = self.expect_next(what)?;
        match t.kind {
            Tok::Str(s) => Ok(s),
            other => {
                Err(self.loc(t.start).err(format!("{what}: expected a quoted string, found {}", other.describe())))
            }
        }
    }

    /// A parameter list: `"type name" value` pairs up to the next bare
    /// word (the next directive) or the end.
    fn params(&mut self) -> Result<Vec<Param>> {
        let mut params = Vec::new();
        loop {
            let save = self.pos;
            let Some(t) = self.next()? else { break };
            let Tok::Str(decl) = t.kind else {
                self.pos = save;
                break;
            };
            let loc = self.loc(t.start);
            let mut words = decl.split_whitespace();
            let (Some(ty), Some(name), None) = (words.next(), words.next(), words.next()) else {
                return Err(loc.err(format!("\"{decl}\": a parameter is declared as \"type name\"")));
            };
            let (ty, name) = (ty.to_string(), name.to_string());
            let first = self.expect_next(&format!("parameter \"{name}\""))?;
            let mut items = Vec::new();
            if matches!(first.kind, Tok::Open) {
                loop {
                    let t = self.expect_next(&format!("parameter \"{name}\""))?;
                    match t.kind {
                        Tok::Close => break,
                        Tok::Open => {
                            return Err(self.loc(t.start).err(format!("parameter \"{name}\": '[' inside '['")));
                        }
                        kind => items.push((kind, t.start)),
                    }
                }
            } else {
                items.push((first.kind, first.start));
            }
            let values = self.values(&name, items, &loc)?;
            params.push(Param { ty, name, values, loc });
        }
        Ok(params)
    }

    fn values(&self, name: &str, items: Vec<(Tok<'a>, usize)>, loc: &Loc) -> Result<Values> {
        let Some((first, _)) = items.first() else { return Ok(Values::Numbers(Vec::new())) };
        Ok(match first {
            Tok::Str(_) => {
                let mut all = Vec::new();
                for (t, at) in items {
                    match t {
                        Tok::Str(s) => all.push(s),
                        other => {
                            return Err(self.loc(at).err(format!(
                                "parameter \"{name}\": strings and {} mixed in one list",
                                other.describe()
                            )));
                        }
                    }
                }
                Values::Strings(all)
            }
            Tok::Word(w) if *w == "true" || *w == "false" => {
                let mut all = Vec::new();
                for (t, at) in items {
                    match t {
                        Tok::Word("true") => all.push(true),
                        Tok::Word("false") => all.push(false),
                        other => {
                            return Err(self.loc(at).err(format!(
                                "parameter \"{name}\": expected true or false, found {}",
                                other.describe()
                            )));
                        }
                    }
                }
                Values::Bools(all)
            }
            Tok::Word(_) => {
                let mut all = Vec::with_capacity(items.len());
                for (t, at) in items {
                    let n = match t {
                        Tok::Word(w) => parse_number(w),
                        _ => None,
                    };
                    all.push(n.ok_or_else(|| {
                        self.loc(at).err(format!("parameter \"{name}\": {} is not a number", t.describe()))
                    })?);
                }
                Values::Numbers(all)
            }
            _ => return Err(loc.err(format!("parameter \"{name}\": no value"))),
        })
    }
}

/// A number as pbrt writes them (finite; `inf`/`nan` are refused).
fn parse_number(w: &str) -> Option<f64> {
    let looks = w.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'));
    if !looks {
        return None;
    }
    w.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<Directive>> {
        parse_file(Path::new("t.pbrt"), text)
    }

    #[test]
    fn directives_arguments_and_every_parameter_type() {
        let d = parse(
            "# a comment\nLookAt 0 1 2  3 4 5  0 1 0\nTransform [1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1]\n\
             Shape \"sphere\" \"float radius\" 2.5 \"string name\" \"a \\\"b\\\"\"\n\
             Material \"diffuse\" \"rgb reflectance\" [0.1 0.2 0.3] \"bool flag\" true \"bool other\" \"false\"\n\
             \"spectrum eta\" \"glass-BK7\" \"blackbody I\" [6500] \"point3 P\" [0 0 0 1 1 1]\n\
             MediumInterface \"in\" \"out\"\nMediumInterface \"\"\nWorldBegin",
        )
        .unwrap();
        let names: Vec<&str> = d.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(
            names,
            ["LookAt", "Transform", "Shape", "Material", "MediumInterface", "MediumInterface", "WorldBegin"]
        );
        assert_eq!(d[0].args.len(), 9);
        assert_eq!(d[1].args.len(), 16);
        assert_eq!(d[2].args, [Arg::Str("sphere".into())]);
        assert_eq!(d[2].params[0].values, Values::Numbers(vec![2.5]));
        assert_eq!(d[2].params[1].values, Values::Strings(vec!["a \"b\"".into()]));
        let m = &d[3].params;
        assert_eq!((m[0].ty.as_str(), m[0].name.as_str()), ("rgb", "reflectance"));
        assert_eq!(m[1].values, Values::Bools(vec![true]));
        assert_eq!(m[2].values, Values::Strings(vec!["false".into()]));
        assert_eq!(m[3].values, Values::Strings(vec!["glass-BK7".into()]));
        assert_eq!(m[4].values, Values::Numbers(vec![6500.0]));
        assert_eq!(m[5].values, Values::Numbers(vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0]));
        assert_eq!(m[5].loc.at, Location { line: 6, col: 49 });
        assert_eq!(d[4].args.len(), 2);
        assert_eq!(d[5].args.len(), 1);
    }

    #[test]
    fn bad_input_is_located() {
        for (text, line, col, says) in [
            ("Shape \"sphere\" \"float radius\" [1\n", 2, 1, "ends too soon"),
            ("Shape \"sphere\" \"string name\" \"abc\n\"", 1, 30, "unterminated string"),
            ("Shape \"sphere\" \"string name\" \"abc", 1, 30, "unterminated string"),
            ("Translate 1 2\nWorldBegin", 2, 1, "not a number"),
            ("Frobnicate 1", 1, 1, "unknown directive \"Frobnicate\""),
            ("\n  Shape \"sphere\" \"radius\" 1", 2, 18, "declared as \"type name\""),
            ("Shape \"sphere\" \"float radius\" [1 \"a\"]", 1, 34, "is not a number"),
            ("Shape sphere", 1, 7, "expected a quoted string"),
            ("[ 1 ]", 1, 1, "expected a directive"),
            ("Include \"missing.pbrt\"", 1, 1, "cannot read"),
        ] {
            let e = parse(text).unwrap_err();
            let Error::Scene { at: Some(at), msg, .. } = &e else { panic!("{e}") };
            assert_eq!((at.line, at.col), (line, col), "{text:?}: {e}");
            assert!(msg.contains(says), "{text:?}: {e}");
        }
    }

    #[test]
    fn includes_nest_relative_to_the_including_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(dir.path().join("sub/a.pbrt"), "Include \"b.pbrt\"\nTranslate 1 2 3").unwrap();
        std::fs::write(dir.path().join("sub/b.pbrt"), "Scale 2 2 2\nRotate 1 2").unwrap();
        let main = dir.path().join("main.pbrt");
        let d = parse_file(&main, "Identity\nInclude \"sub/a.pbrt\"\n").unwrap_err();
        // b.pbrt's Rotate lacks two numbers: the error names b.pbrt.
        let Error::Scene { file, at: Some(at), .. } = &d else { panic!("{d}") };
        assert!(file.ends_with("sub/b.pbrt") && at.line == 2, "{d}");
        std::fs::write(dir.path().join("sub/b.pbrt"), "Scale 2 2 2").unwrap();
        let d = parse_file(&main, "Identity\nInclude \"sub/a.pbrt\"\n").unwrap();
        let names: Vec<&str> = d.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["Identity", "Scale", "Translate"]);
        assert!(d[1].loc.file.ends_with("sub/b.pbrt"));
        // A file that includes itself is stopped.
        std::fs::write(dir.path().join("loop.pbrt"), "Include \"loop.pbrt\"").unwrap();
        let e = parse_file(&dir.path().join("loop.pbrt"), "Include \"loop.pbrt\"").unwrap_err().to_string();
        assert!(e.contains("nested includes"), "{e}");
    }
}
