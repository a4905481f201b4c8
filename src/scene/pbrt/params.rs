//! A directive's parameter list, read by type: each getter checks the
//! declared type (a "float" where an "rgb" belongs is refused, located
//! at the parameter) and marks the parameter used, so that what a
//! directive did not read can be reported rather than silently dropped.

use super::parser::{Loc, Param, Values};
use super::spectrum::Spectrum;
use crate::error::Result;
use glam::DVec3;
use std::cell::Cell;

/// The parameters of one directive (and the defaults an `Attribute`
/// directive set for its kind), as the converter reads them.
#[derive(Debug)]
pub struct Params<'a> {
    /// "Shape \"sphere\"", for messages.
    pub what: String,
    /// Where the directive is.
    pub loc: Loc,
    list: Vec<&'a Param>,
    used: Vec<Cell<bool>>,
    /// How many of `list` are the directive's own (the rest are
    /// `Attribute` defaults, which pbrt does not require to be read).
    own: usize,
}

impl<'a> Params<'a> {
    /// The parameters `own` of a directive described as `what` at `loc`,
    /// after `defaults` (which they override).
    #[must_use]
    pub fn new(what: String, loc: Loc, own: &'a [Param], defaults: &'a [Param]) -> Self {
        let mut list: Vec<&Param> = own.iter().collect();
        for d in defaults {
            if !own.iter().any(|p| p.name == d.name) {
                list.push(d);
            }
        }
        let used = list.iter().map(|_| Cell::new(false)).collect();
        Params { what, loc, list, used, own: own.len() }
    }

    /// The parameter `name`, marked read: its last occurrence among the
    /// directive's own (pbrt's rule), else its default; every occurrence
    /// counts as read.
    fn find(&self, name: &str) -> Option<&'a Param> {
        let mut found = None;
        for (i, p) in self.list.iter().enumerate() {
            if p.name == name {
                self.used[i].set(true);
                if found.is_none() || i < self.own {
                    found = Some(*p);
                }
            }
        }
        found
    }

    fn wrong(&self, p: &Param, expected: &str) -> crate::error::Error {
        p.loc.err(format!("{}: parameter \"{}\" must be {expected}, not \"{} {}\"", self.what, p.name, p.ty, p.name))
    }

    fn numbers(&self, p: &'a Param, expected: &str) -> Result<&'a [f64]> {
        match &p.values {
            Values::Numbers(v) => Ok(v),
            _ => Err(p.loc.err(format!("{}: parameter \"{}\" needs {expected} values", self.what, p.name))),
        }
    }

    /// Whether a parameter of this name is given.
    #[must_use]
    pub fn has(&self, name: &str) -> bool {
        self.list.iter().any(|p| p.name == name)
    }

    /// A "float", or `default`.
    ///
    /// # Errors
    /// Another type, or not one number.
    pub fn float(&self, name: &str, default: f64) -> Result<f64> {
        match self.floats(name)? {
            None => Ok(default),
            Some([x]) => Ok(*x),
            Some(v) => {
                Err(self.loc.err(format!("{}: parameter \"{name}\" needs one value, not {}", self.what, v.len())))
            }
        }
    }

    /// A "float" list (at least one).
    ///
    /// # Errors
    /// Another type, or no number.
    pub fn floats(&self, name: &str) -> Result<Option<&'a [f64]>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        if p.ty != "float" {
            return Err(self.wrong(p, "a float"));
        }
        let v = self.numbers(p, "number")?;
        if v.is_empty() {
            return Err(p.loc.err(format!("{}: parameter \"{name}\" has no value", self.what)));
        }
        Ok(Some(v))
    }

    /// An "integer", or `default`.
    ///
    /// # Errors
    /// Another type, or not a whole number.
    pub fn int(&self, name: &str, default: i64) -> Result<i64> {
        match self.ints(name)?.as_deref() {
            None => Ok(default),
            Some([x]) => Ok(*x),
            Some(v) => {
                Err(self.loc.err(format!("{}: parameter \"{name}\" needs one value, not {}", self.what, v.len())))
            }
        }
    }

    /// An "integer" list.
    ///
    /// # Errors
    /// Another type, or a number that is not whole.
    pub fn ints(&self, name: &str) -> Result<Option<Vec<i64>>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        if p.ty != "integer" {
            return Err(self.wrong(p, "an integer"));
        }
        let v = self.numbers(p, "integer")?;
        if v.is_empty() {
            return Err(p.loc.err(format!("{}: parameter \"{name}\" has no value", self.what)));
        }
        v.iter()
            .map(|&x| {
                if x.fract() == 0.0 && x.abs() < 9e15 {
                    Ok(x as i64)
                } else {
                    Err(p.loc.err(format!("{}: parameter \"{name}\": {x} is not an integer", self.what)))
                }
            })
            .collect::<Result<Vec<_>>>()
            .map(Some)
    }

    /// A "string", or `default`.
    ///
    /// # Errors
    /// Another type.
    pub fn string(&self, name: &str, default: &str) -> Result<String> {
        let Some(p) = self.find(name) else { return Ok(default.to_string()) };
        if p.ty != "string" {
            return Err(self.wrong(p, "a string"));
        }
        match &p.values {
            Values::Strings(v) if v.len() == 1 => Ok(v[0].clone()),
            _ => Err(p.loc.err(format!("{}: parameter \"{name}\" needs one quoted string", self.what))),
        }
    }

    /// A "string" list, if present.
    ///
    /// # Errors
    /// Another type.
    pub fn strings(&self, name: &str) -> Result<Option<Vec<String>>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        if p.ty != "string" {
            return Err(self.wrong(p, "strings"));
        }
        match &p.values {
            Values::Strings(v) => Ok(Some(v.clone())),
            _ => Err(p.loc.err(format!("{}: parameter \"{name}\" needs quoted strings", self.what))),
        }
    }

    /// A "bool" (`true`, `false`, bare or quoted), or `default`.
    ///
    /// # Errors
    /// Another type or value.
    pub fn bool(&self, name: &str, default: bool) -> Result<bool> {
        let Some(p) = self.find(name) else { return Ok(default) };
        if p.ty != "bool" {
            return Err(self.wrong(p, "a bool"));
        }
        match &p.values {
            Values::Bools(v) if v.len() == 1 => Ok(v[0]),
            Values::Strings(v) if v.len() == 1 && (v[0] == "true" || v[0] == "false") => Ok(v[0] == "true"),
            _ => Err(p.loc.err(format!("{}: parameter \"{name}\" must be true or false", self.what))),
        }
    }

    /// A list of 3-vectors: "point3" ("point"), "vector3" ("vector") or
    /// "normal3" ("normal"), as `kinds` allows.
    ///
    /// # Errors
    /// Another type, or a count that is not a multiple of 3.
    pub fn triples(&self, name: &str, kinds: &[&str]) -> Result<Option<Vec<DVec3>>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        let ty = match p.ty.as_str() {
            "point" => "point3",
            "vector" => "vector3",
            "normal" => "normal3",
            t => t,
        };
        if !kinds.contains(&ty) {
            return Err(self.wrong(p, &format!("a {}", kinds.join(" or "))));
        }
        let v = self.numbers(p, "number")?;
        if v.is_empty() || !v.len().is_multiple_of(3) {
            return Err(p.loc.err(format!(
                "{}: parameter \"{name}\" has {} numbers, not a multiple of 3",
                self.what,
                v.len()
            )));
        }
        Ok(Some(v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect()))
    }

    /// A list of 2-vectors ("point2", "vector2", or the old "float"
    /// pairs texture coordinates were written as).
    ///
    /// # Errors
    /// Another type, or an odd count.
    pub fn pairs(&self, name: &str) -> Result<Option<Vec<[f64; 2]>>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        if !matches!(p.ty.as_str(), "point2" | "vector2" | "float") {
            return Err(self.wrong(p, "a point2"));
        }
        let v = self.numbers(p, "number")?;
        if v.is_empty() || !v.len().is_multiple_of(2) {
            return Err(p.loc.err(format!("{}: parameter \"{name}\" has {} numbers, not pairs", self.what, v.len())));
        }
        Ok(Some(v.chunks_exact(2).map(|c| [c[0], c[1]]).collect()))
    }

    /// One 3-vector (a point's "from", say), or `default`.
    ///
    /// # Errors
    /// As [`Self::triples`], or more than one.
    pub fn triple(&self, name: &str, kinds: &[&str], default: DVec3) -> Result<DVec3> {
        match self.triples(name, kinds)? {
            None => Ok(default),
            Some(v) if v.len() == 1 => Ok(v[0]),
            Some(_) => Err(self.loc.err(format!("{}: parameter \"{name}\" needs one 3-vector", self.what))),
        }
    }

    /// A spectrum: "rgb" ("color"), "blackbody", "spectrum" (a named one,
    /// or wavelength-value pairs), or a plain "float" (constant).
    ///
    /// # Errors
    /// Another type or a malformed value.
    pub fn spectrum(&self, name: &str) -> Result<Option<(Spectrum, &'a Loc)>> {
        let Some(p) = self.find(name) else { return Ok(None) };
        let s = match p.ty.as_str() {
            "rgb" | "color" => {
                let v = self.numbers(p, "number")?;
                let [r, g, b] = v[..] else {
                    return Err(p.loc.err(format!("{}: parameter \"{name}\" needs 3 numbers (r g b)", self.what)));
                };
                if r < 0.0 || g < 0.0 || b < 0.0 {
                    return Err(p.loc.err(format!("{}: parameter \"{name}\": an rgb value below 0", self.what)));
                }
                Spectrum::Rgb(DVec3::new(r, g, b))
            }
            "blackbody" => {
                let v = self.numbers(p, "number")?;
                let [t] = v[..] else {
                    return Err(p.loc.err(format!("{}: parameter \"{name}\" needs one temperature", self.what)));
                };
                if t.is_nan() || t <= 0.0 {
                    return Err(p.loc.err(format!("{}: parameter \"{name}\": temperature {t} K", self.what)));
                }
                Spectrum::Blackbody(t)
            }
            "float" => {
                let v = self.numbers(p, "number")?;
                let [x] = v[..] else {
                    return Err(p.loc.err(format!("{}: parameter \"{name}\" needs one number", self.what)));
                };
                Spectrum::Constant(x)
            }
            "spectrum" => match &p.values {
                Values::Strings(v) if v.len() == 1 => Spectrum::Named(v[0].clone()),
                Values::Numbers(v) if v.len() == 1 => Spectrum::Constant(v[0]),
                Values::Numbers(v) if v.len() >= 2 && v.len() % 2 == 0 => {
                    Spectrum::Samples(v.chunks_exact(2).map(|c| (c[0], c[1])).collect())
                }
                _ => {
                    return Err(p.loc.err(format!(
                        "{}: parameter \"{name}\" needs a spectrum's name or wavelength-value pairs",
                        self.what
                    )));
                }
            },
            "texture" => match &p.values {
                Values::Strings(v) if v.len() == 1 => Spectrum::Texture(v[0].clone()),
                _ => return Err(p.loc.err(format!("{}: parameter \"{name}\" needs a texture's name", self.what))),
            },
            _ => return Err(self.wrong(p, "rgb, blackbody, spectrum, float or texture")),
        };
        Ok(Some((s, &p.loc)))
    }

    /// Take `name` as read without reading it (what does not matter to
    /// this renderer: texture coordinates where there are no textures).
    pub fn ignore(&self, name: &str) {
        self.find(name);
    }

    /// Take every parameter as read (a directive skipped whole, already
    /// reported).
    pub fn ignore_all(&self) {
        for u in &self.used {
            u.set(true);
        }
    }

    /// The directive's own parameters that nothing read.
    #[must_use]
    pub fn unused(&self) -> Vec<&'a Param> {
        self.list.iter().zip(&self.used).take(self.own).filter(|(_, u)| !u.get()).map(|(p, _)| *p).collect()
    }
}
