//! The validation context of scene loading: the file, its text and its
//! spanned TOML tree, so that an error about any key (`shapes[3].radius`)
//! names the file, line and column; and the checks that read a value
//! (finite, positive, a colour, a count in range, one of a set of names)
//! and fail with such an error.

use super::desc::V3;
use crate::color::Rgb;
use crate::error::{Error, Location, Result};
use crate::math::{DVec3, Vec3};
use std::collections::BTreeSet;
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// One step of a key path into the scene document.
#[derive(Debug, Clone, Copy)]
pub(super) enum Key<'a> {
    Name(&'a str),
    Index(usize),
}

/// Validation context: the file, its text and spanned tree, for locating errors.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
    pub(super) text: &'a str,
    pub(super) doc: Option<toml::Spanned<DeTable<'a>>>,
    /// Keys of `[render]` / `[photons]` that came from the command line.
    pub(super) overridden: BTreeSet<&'static str>,
}

impl Ctx<'_> {
    /// An error at the key `path`, located as precisely as the document allows.
    pub(super) fn err(&self, path: &[Key], msg: impl Into<String>) -> Error {
        let msg = msg.into();
        if let [Key::Name(table), Key::Name(key)] = path
            && (*table == "render" || *table == "photons")
            && self.overridden.contains(key)
        {
            let flag = match *key {
                "global" => "global-photons".to_string(),
                "caustic" => "caustic-photons".to_string(),
                k => k.replace('_', "-"),
            };
            return Error::Usage(format!("--{flag}: {msg}"));
        }
        let at = self.doc.as_ref().and_then(|doc| locate(doc, path)).map(|o| Location::from_offset(self.text, o));
        let key = path_string(path);
        let msg = if key.is_empty() { msg } else { format!("{key}: {msg}") };
        Error::Scene { file: self.file.to_path_buf(), at, msg }
    }

    pub(super) fn finite(&self, path: &[Key], v: f32) -> Result<f32> {
        if v.is_finite() { Ok(v) } else { Err(self.err(path, format!("must be a finite number, not {v}"))) }
    }

    pub(super) fn positive(&self, path: &[Key], v: f32) -> Result<f32> {
        if self.finite(path, v)? > 0.0 { Ok(v) } else { Err(self.err(path, format!("must be positive, not {v}"))) }
    }

    /// A microfacet roughness: positive and at most 1 (rougher lobes leave
    /// the models' range of validity; 1e-3 keeps them off a delta).
    pub(super) fn roughness(&self, path: &[Key], v: f32) -> Result<f32> {
        let v = self.finite(path, v)?;
        if (1e-3..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(path, format!("a roughness must lie in [0.001, 1], not {v}")))
        }
    }

    /// A number the renderer keeps in f64: finite, and within f32's range
    /// (everything but the intersection test works in f32).
    pub(super) fn finite64(&self, path: &[Key], v: f64) -> Result<f64> {
        if v.is_finite() && (v as f32).is_finite() {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be a finite number of at most {:e} in size, not {v}", f32::MAX)))
        }
    }

    pub(super) fn positive64(&self, path: &[Key], v: f64) -> Result<f64> {
        if self.finite64(path, v)? > 0.0 && (v as f32) > 0.0 {
            Ok(v)
        } else {
            Err(self.err(path, format!("must be positive, not {v}")))
        }
    }

    pub(super) fn dvec3(&self, path: &[Key], v: [f64; 3]) -> Result<DVec3> {
        for c in v {
            self.finite64(path, c)?;
        }
        Ok(DVec3::from(v))
    }

    pub(super) fn vec3(&self, path: &[Key], v: V3) -> Result<Vec3> {
        for c in v {
            self.finite(path, c)?;
        }
        Ok(Vec3::from(v))
    }

    pub(super) fn direction(&self, path: &[Key], v: V3) -> Result<Vec3> {
        self.vec3(path, v)?.try_normalize().ok_or_else(|| self.err(path, "must be a non-zero vector"))
    }

    pub(super) fn color(&self, path: &[Key], v: V3) -> Result<Rgb> {
        let c = self.vec3(path, v)?;
        if c.min_element() < 0.0 {
            return Err(self.err(path, format!("colour components must be >= 0, not {v:?}")));
        }
        Ok(c)
    }

    pub(super) fn reflectance(&self, path: &[Key], v: V3) -> Result<Rgb> {
        let c = self.color(path, v)?;
        if c.max_element() > 1.0 {
            return Err(
                self.err(path, format!("a reflectance must be <= 1 per channel (energy conservation), not {v:?}"))
            );
        }
        Ok(c)
    }

    /// An integer in `lo..=hi`, as the type the renderer keeps it in.
    pub(super) fn count<T: TryFrom<i64> + Copy>(&self, path: &[Key], v: impl Into<i64>, lo: u32, hi: u32) -> Result<T> {
        let v = v.into();
        if v < i64::from(lo) || v > i64::from(hi) {
            return Err(self.err(path, format!("must lie in {lo}..={hi}, not {v}")));
        }
        T::try_from(v).map_err(|_| self.err(path, format!("must lie in {lo}..={hi}, not {v}")))
    }

    pub(super) fn one_of<T: Copy>(
        &self,
        path: &[Key],
        value: &str,
        options: &[(&str, T)],
        later: &[&str],
    ) -> Result<T> {
        if let Some((_, t)) = options.iter().find(|(name, _)| *name == value) {
            return Ok(*t);
        }
        if later.contains(&value) {
            return Err(self.err(path, format!("\"{value}\" is not supported yet")));
        }
        let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
        Err(self.err(path, format!("unknown value \"{value}\" (expected {})", names.join(", "))))
    }
}

fn path_string(path: &[Key]) -> String {
    let mut s = String::new();
    for k in path {
        match k {
            Key::Name(n) if s.is_empty() => s.push_str(n),
            Key::Name(n) => {
                s.push('.');
                s.push_str(n);
            }
            Key::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Byte offset of the deepest part of `path` present in the document.
pub(super) fn locate(doc: &toml::Spanned<DeTable>, path: &[Key]) -> Option<usize> {
    let mut best = None;
    let mut table: Option<&DeTable> = Some(doc.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue>]> = None;
    for k in path {
        let value = match (k, table, array) {
            (Key::Name(n), Some(t), _) => {
                let Some((_key, value)) = t.get_key_value(*n) else {
                    return best;
                };
                value
            }
            (Key::Index(i), _, Some(a)) => match a.get(*i) {
                Some(v) => v,
                None => return best,
            },
            _ => return best,
        };
        best = Some(value.span().start);
        match value.get_ref() {
            DeValue::Table(t) => (table, array) = (Some(t), None),
            DeValue::Array(a) => (table, array) = (None, Some(a.as_ref())),
            _ => (table, array) = (None, None),
        }
    }
    best
}

/// serde reports an unknown key inside a tagged table (a shape, a material)
/// at the table; point at the key itself instead.
pub(super) fn refine_unknown_key(text: &str, table_offset: usize, msg: &str) -> Option<usize> {
    let name = msg.strip_prefix("unknown field `")?.split('`').next()?;
    let doc = DeTable::parse(text).ok()?;
    find_key_in_table_at(doc.get_ref(), table_offset, name)
}

fn find_key_in_table_at(table: &DeTable, offset: usize, name: &str) -> Option<usize> {
    table.values().find_map(|value| find_key_in_value_at(value, offset, name))
}

fn find_key_in_value_at(value: &toml::Spanned<DeValue>, offset: usize, name: &str) -> Option<usize> {
    match value.get_ref() {
        DeValue::Table(t) => {
            if (value.span().contains(&offset) || value.span().start == offset)
                && let Some((k, _)) = t.get_key_value(name)
            {
                return Some(k.span().start);
            }
            find_key_in_table_at(t, offset, name)
        }
        DeValue::Array(a) => a.iter().find_map(|v| find_key_in_value_at(v, offset, name)),
        _ => None,
    }
}
