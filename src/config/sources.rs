//! Where each value of a vehicle came from: the vehicle file, the hull file it includes, or a
//! design applied on top of them, with the line of every key, so that an error names the file
//! and line a user has to edit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{LoadError, ParamError};
use crate::provenance::{self, Annotation};

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// A TOML syntax error of `path`, at the line of its span.
pub(crate) fn syntax(path: &Path, text: &str, e: &toml::de::Error) -> LoadError {
    LoadError::Syntax {
        path: path.to_path_buf(),
        line: e.span().map_or(0, |s| line_of(text, s.start)),
        message: e.message().replace('\n', " ").trim().to_string(),
    }
}

/// The first NaN or infinity in a TOML value, as written.
pub(crate) fn non_finite(v: &toml::Value) -> Option<String> {
    match v {
        toml::Value::Float(x) if !x.is_finite() => Some(format!("{x}")),
        toml::Value::Array(a) => a.iter().find_map(non_finite),
        toml::Value::Table(t) => t.values().find_map(non_finite),
        _ => None,
    }
}

/// Every value of a TOML table that is not itself a table, with its dotted key path, in
/// file order.
#[must_use]
pub fn leaves(table: &toml::Table) -> Vec<(String, &toml::Value)> {
    fn walk<'t>(prefix: &str, t: &'t toml::Table, out: &mut Vec<(String, &'t toml::Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                v => out.push((key, v)),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// Refuses NaN and infinities anywhere in a vehicle file, naming the key.
pub(crate) fn check_finite(table: &toml::Table) -> Result<(), ParamError> {
    for (key, v) in leaves(table) {
        if let Some(bad) = non_finite(v) {
            return Err(ParamError {
                key,
                value: bad,
                reason: "must be a finite number".into(),
            });
        }
    }
    Ok(())
}

/// A parsed source file: its path and the line of each key path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Source {
    pub(crate) path: PathBuf,
    lines: BTreeMap<String, usize>,
}

impl Source {
    pub(crate) fn new(path: &Path, text: &str) -> Self {
        Self {
            path: path.to_path_buf(),
            lines: provenance::key_lines(text),
        }
    }

    pub(crate) fn line(&self, key: &str) -> usize {
        provenance::line_of_key(&self.lines, key)
    }

    /// The line that writes `key` itself (not its table), if the file writes it.
    fn writes(&self, key: &str) -> Option<usize> {
        self.lines.get(key).copied()
    }
}

/// The vehicle file and the hull file it includes: which one states a key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sources {
    pub(crate) vehicle: Source,
    pub(crate) hull: Option<Source>,
}

impl Sources {
    /// The file and line of a key path of the merged vehicle: `hull.*` in the hull file, the
    /// rest in the vehicle file; a key the design in `designed` gives belongs to that design,
    /// reported on the vehicle file without a line.
    pub(crate) fn locate(&self, designed: &[&str], key: &str) -> (&Path, usize) {
        if designed.contains(&key) {
            return (&self.vehicle.path, 0);
        }
        match (&self.hull, key.strip_prefix("hull.")) {
            (Some(h), Some(rest)) => (&h.path, h.line(rest)),
            (Some(h), None) if key == "hull" => (&h.path, 1),
            _ => (&self.vehicle.path, self.vehicle.line(key)),
        }
    }

    /// The file and line that write the value of `key` (`None`: the file leaves it to its
    /// default).
    pub(crate) fn stated(&self, key: &str) -> Option<(&Path, usize)> {
        match (&self.hull, key.strip_prefix("hull.")) {
            (Some(h), Some(rest)) => h.writes(rest).map(|l| (h.path.as_path(), l)),
            _ => self
                .vehicle
                .writes(key)
                .map(|l| (self.vehicle.path.as_path(), l)),
        }
    }

    pub(crate) fn error(&self, key: &str, message: String) -> LoadError {
        let (path, line) = self.locate(&[], key);
        LoadError::Syntax {
            path: path.to_path_buf(),
            line,
            message,
        }
    }

    /// A serde error from a tree: its message, located by the key path it names (toml's
    /// "… in `hull.mass_kg`").
    pub(crate) fn serde_error(&self, e: &toml::de::Error) -> LoadError {
        let text = e.to_string();
        let key = text
            .rsplit_once("in `")
            .and_then(|(_, k)| k.split('`').next())
            .unwrap_or("")
            .to_string();
        let message = e.message().replace('\n', " ").trim().to_string();
        // An unknown field is located at its own line, not its table's.
        let at = match message
            .strip_prefix("unknown field `")
            .and_then(|r| r.split('`').next())
        {
            Some(field) if key.is_empty() => field.to_string(),
            Some(field) => format!("{key}.{field}"),
            None => key.clone(),
        };
        let message = if key.is_empty() {
            message
        } else {
            format!("`{key}`: {message}")
        };
        self.error(&at, message)
    }

    /// A validation error, in the file that states the key (or the design that set it).
    pub(crate) fn invalid(&self, designed: &[&str], source: ParamError) -> LoadError {
        let (path, _) = self.locate(designed, &source.key);
        LoadError::Invalid {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Replaces `hull = "file.toml"` by the hull file's table (its annotations prefixed `hull.`).
pub(crate) fn include_hull(
    tree: &mut toml::Table,
    vehicle: &Path,
    annotations: &mut Vec<Annotation>,
) -> Result<Option<Source>, LoadError> {
    let Some(toml::Value::String(rel)) = tree.get("hull").cloned() else {
        return Ok(None);
    };
    let path = crate::defaults::locate(vehicle.parent(), &rel);
    let text = crate::error::read_text(&path)?;
    let text = text.as_str();
    let mut table: toml::Table = toml::from_str(text).map_err(|e| syntax(&path, text, &e))?;
    // A hull file may name and describe itself; the rest are hull parameters.
    table.remove("name");
    table.remove("description");
    let src = Source::new(&path, text);
    annotations.extend(
        provenance::strip(&mut table, "hull.", &path, text).map_err(|e| LoadError::Syntax {
            path: path.clone(),
            line: src.line(&e.key),
            message: format!("`{}`: {}", e.key, e.message),
        })?,
    );
    tree.insert("hull".into(), toml::Value::Table(table));
    Ok(Some(src))
}
