//! A vehicle parsed once, and designs applied to it without text.
//!
//! [`VehicleSpec`] is a vehicle file with the hull file it includes, parsed, annotated and
//! validated once: every default filled in, the propeller table loaded once and shared. A
//! [`KeyPath`] is a dotted key that the spec was checked to hold as a value (not a table),
//! together with the kind of value it holds; an [`Assignment`] pairs one with a value of that
//! kind. A design is a list of assignments, and [`VehicleSpec::build`] turns spec + design
//! into the runtime vehicle by setting typed values in the spec's resolved tree and
//! deserialising it: no value is formatted as text and parsed again.
//!
//! The only text a design ever comes from is a `--set key=value` of the command line, parsed
//! once by [`VehicleSpec::parse_set`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{LoadError, ParamError};
use crate::model::propeller::PropellerTable;
use crate::provenance::{self, Annotation};

use super::sources::{check_finite, include_hull, non_finite, syntax, Source, Sources};
use super::{
    resolve_vehicle, AuvFile, PropellerFile, TendonFile, VehicleConfig, VehicleFile, VehicleKind,
};

/// The kind of value a key holds in a vehicle file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ValueKind {
    /// A real number (an integer written for it is taken as that real).
    Float,
    /// A whole number.
    Integer,
    /// Text (a name, a file).
    Text,
    /// `true` or `false`.
    Bool,
    /// A TOML array (a list of values).
    Array,
}

impl ValueKind {
    fn of(v: &toml::Value) -> Option<Self> {
        Some(match v {
            toml::Value::Float(_) => Self::Float,
            toml::Value::Integer(_) => Self::Integer,
            toml::Value::String(_) => Self::Text,
            toml::Value::Boolean(_) => Self::Bool,
            toml::Value::Array(_) => Self::Array,
            toml::Value::Datetime(_) | toml::Value::Table(_) => return None,
        })
    }

    /// The kind in words ("a number", "text", …).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Float => "a number",
            Self::Integer => "a whole number",
            Self::Text => "text",
            Self::Bool => "true or false",
            Self::Array => "a list",
        }
    }
}

/// A dotted key path (`tendon.arm_radius_m`, `hull.cross_flow_drag_coefficient`) that a
/// vehicle spec holds as a value, and the kind of that value. Made only by
/// [`VehicleSpec::key_path`], so an unknown key fails where it is written, not when a design
/// is built.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KeyPath {
    path: String,
    kind: ValueKind,
}

impl KeyPath {
    /// The dotted path.
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.path
    }

    /// The kind of value the key holds.
    #[must_use]
    pub fn kind(&self) -> ValueKind {
        self.kind
    }

    fn new(path: &str, kind: ValueKind) -> Self {
        Self {
            path: path.to_string(),
            kind,
        }
    }
}

impl std::fmt::Display for KeyPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.path)
    }
}

/// One value of a design: a checked key and a value of the kind it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// The checked key path the value is assigned to.
    pub key: KeyPath,
    /// Its value, of the key's kind.
    pub value: toml::Value,
}

impl Assignment {
    /// Pairs `key` with `value`, converting a whole number given for a real key, and refusing
    /// a value of another kind or a non-finite number.
    ///
    /// # Errors
    /// A one-line reason naming the key and what it expects.
    pub fn new(key: &KeyPath, value: toml::Value) -> Result<Self, String> {
        if let Some(bad) = non_finite(&value) {
            return Err(format!("{bad} is not a finite number"));
        }
        let value = match (key.kind(), value) {
            (ValueKind::Float, toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (kind, v) if ValueKind::of(&v) == Some(kind) => v,
            (kind, v) => {
                return Err(format!(
                    "`{key}` holds {}, not `{}`",
                    kind.name(),
                    crate::error::shown(&v.to_string())
                ))
            }
        };
        Ok(Self {
            key: key.clone(),
            value,
        })
    }

    /// A real number for `key` (a whole number for an integer key).
    ///
    /// # Errors
    /// As [`Assignment::new`].
    pub fn number(key: &KeyPath, x: f64) -> Result<Self, String> {
        let value = if key.kind() == ValueKind::Integer && x.fract() == 0.0 && x.abs() < 9e15 {
            toml::Value::Integer(x as i64)
        } else {
            toml::Value::Float(x)
        };
        Self::new(key, value)
    }
}

impl std::fmt::Display for Assignment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.value {
            toml::Value::Float(x) => write!(f, "{}={}", self.key, super::format_f64(*x)),
            v => write!(f, "{}={v}", self.key),
        }
    }
}

/// What every design of one vehicle file shares: where it came from, its provenance, the
/// lines of its keys and its propeller table.
#[derive(Debug, PartialEq)]
struct Shared {
    path: PathBuf,
    kind: VehicleKind,
    annotations: Vec<Annotation>,
    sources: Sources,
    /// The propeller table named by the file (propeller vehicles), loaded once.
    table: Option<Arc<PropellerTable>>,
}

/// A vehicle file with its included hull, parsed and validated once (see the module doc).
/// Cloning is cheap: the parsed parts are shared.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSpec {
    shared: Arc<Shared>,
    /// The resolved values: defaults filled in, the hull inline, annotations stripped.
    tree: Arc<toml::Table>,
}

impl VehicleSpec {
    /// Reads a vehicle file (or `tendon` / `propeller`, the shipped defaults).
    ///
    /// # Errors
    /// One-line [`LoadError`]s naming the file, line or key, and value.
    pub fn load(name_or_path: &str) -> Result<Self, LoadError> {
        let path = resolve_vehicle(name_or_path);
        if crate::defaults::embedded(&path).is_none() && path.symlink_metadata().is_err() {
            return Err(LoadError::Io {
                path,
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "no such file; a vehicle is `tendon`, `propeller`, `remus100_fossen`, `remus100_prestero` or a vehicle file",
                ),
            });
        }
        let text = crate::error::read_text(&path)?;
        Self::from_text(&path, &text)
    }

    /// As [`VehicleSpec::load`], from text already read (`path` names it and anchors the
    /// relative paths of the hull file and the propeller table).
    ///
    /// # Errors
    /// As [`VehicleSpec::load`]; also when the file as written does not make a valid vehicle.
    pub fn from_text(path: &Path, text: &str) -> Result<Self, LoadError> {
        let text = crate::error::without_bom(text);
        let mut table: toml::Table = toml::from_str(text).map_err(|e| syntax(path, text, &e))?;
        let kind_text = table
            .get("kind")
            .and_then(toml::Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| LoadError::Syntax {
                path: path.to_path_buf(),
                line: 1,
                message: "missing `kind = \"tendon\"`, `kind = \"propeller\"` or `kind = \"auv\"`"
                    .into(),
            })?;
        let vehicle = Source::new(path, text);
        let mut annotations =
            provenance::strip(&mut table, "", path, text).map_err(|e| LoadError::Syntax {
                path: path.to_path_buf(),
                line: vehicle.line(&e.key),
                message: format!("`{}`: {}", e.key, e.message),
            })?;
        let hull = include_hull(&mut table, path, &mut annotations)?;
        let sources = Sources { vehicle, hull };
        check_finite(&table).map_err(|e| sources.invalid(&[], e))?;
        let kind = match kind_text.as_str() {
            "tendon" => VehicleKind::Tendon,
            "propeller" => VehicleKind::Propeller,
            "auv" => VehicleKind::Auv,
            other => {
                return Err(LoadError::Syntax {
                    path: path.to_path_buf(),
                    line: sources.vehicle.line("kind").max(1),
                    message: format!(
                        "unknown kind `{other}`: expected \"tendon\", \"propeller\" or \"auv\""
                    ),
                })
            }
        };
        refuse_derived(&table, kind, &sources)?;
        let reserialise = |tree: Result<toml::Table, toml::ser::Error>| {
            tree.map_err(|e| LoadError::Syntax {
                path: path.to_path_buf(),
                line: 0,
                message: e.to_string(),
            })
        };
        let mut tree = match kind {
            VehicleKind::Tendon => {
                let f: TendonFile = table.try_into().map_err(|e| sources.serde_error(&e))?;
                reserialise(toml::Table::try_from(&f))?
            }
            VehicleKind::Propeller => {
                let f: PropellerFile = table.try_into().map_err(|e| sources.serde_error(&e))?;
                reserialise(toml::Table::try_from(&f))?
            }
            VehicleKind::Auv => {
                let f: AuvFile = table.try_into().map_err(|e| sources.serde_error(&e))?;
                reserialise(toml::Table::try_from(&f))?
            }
        };
        let table = match kind {
            VehicleKind::Tendon | VehicleKind::Auv => None,
            VehicleKind::Propeller => Some(load_table(path, &mut tree)?),
        };
        let spec = Self {
            shared: Arc::new(Shared {
                path: path.to_path_buf(),
                kind,
                annotations,
                sources,
                table,
            }),
            tree: Arc::new(tree),
        };
        // The file as written must make a valid vehicle: its errors belong to the file.
        spec.build(&[])?;
        Ok(spec)
    }

    /// Where the vehicle file is.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.shared.path
    }

    /// Which vehicle the file describes.
    #[must_use]
    pub fn kind(&self) -> VehicleKind {
        self.shared.kind
    }

    /// The hull file the vehicle file includes (`None`: an inline `[hull]` table).
    #[must_use]
    pub fn hull_file(&self) -> Option<&Path> {
        self.shared.sources.hull.as_ref().map(|h| h.path.as_path())
    }

    /// The vehicle file and the hull file it includes, with the line of each key.
    pub(super) fn sources(&self) -> &Sources {
        &self.shared.sources
    }

    /// Provenance and ranges of the file's values (hull values prefixed `hull.`).
    #[must_use]
    pub fn annotations(&self) -> &[Annotation] {
        &self.shared.annotations
    }

    /// The resolved values (every default filled in, the hull inline, plain values).
    #[must_use]
    pub fn tree(&self) -> &toml::Table {
        &self.tree
    }

    /// The value at a key path, if the spec holds one there.
    #[must_use]
    pub fn value(&self, key: &str) -> Option<&toml::Value> {
        provenance::value_at(&self.tree, key)
    }

    /// Checks that `key` names a value of this vehicle (not a table, not `kind`).
    ///
    /// # Errors
    /// A one-line reason.
    pub fn key_path(&self, key: &str) -> Result<KeyPath, String> {
        let key = key.trim();
        if key == "kind" {
            return Err("`kind` cannot be changed (the file's tables are those of one kind): use a vehicle file of the other kind".into());
        }
        let shown = crate::error::shown;
        let mut table: &toml::Table = &self.tree;
        let parts: Vec<&str> = key.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let here = parts[..=i].join(".");
            let Some(v) = table.get(*part) else {
                if let Some(d) = super::keys::derived(key, self.kind()) {
                    return Err(super::keys::derived_refusal(d));
                }
                let leaves = super::leaves(&self.tree);
                let near = crate::names::closest(key, leaves.iter().map(|(k, _)| k.as_str()));
                let path = self.path();
                let named = crate::defaults::shipped_name(path)
                    .map_or_else(|| path.display().to_string(), str::to_string);
                return Err(format!(
                    "no key `{}` in the vehicle file {}{} (`robosalmon keys {named}` lists them)",
                    shown(&here),
                    path.display(),
                    crate::names::did_you_mean(&near),
                ));
            };
            if i + 1 == parts.len() {
                return ValueKind::of(v)
                    .map(|kind| KeyPath::new(key, kind))
                    .ok_or_else(|| format!("`{}` is a table, not a value", shown(key)));
            }
            table = v
                .as_table()
                .ok_or_else(|| format!("`{}` is not a table", shown(&here)))?;
        }
        Err("empty key".into())
    }

    /// Parses one `--set key.path=value` (exactly one TOML value; bare text is a string).
    ///
    /// # Errors
    /// [`LoadError::Override`] naming the vehicle file, the assignment and the reason.
    pub fn parse_set(&self, assignment: &str) -> Result<Assignment, LoadError> {
        let err = |message: String| LoadError::Override {
            path: self.path().to_path_buf(),
            assignment: assignment.to_string(),
            message,
        };
        let (key, raw) = assignment
            .split_once('=')
            .ok_or_else(|| err("expected key.path=value".into()))?;
        let raw = raw.trim();
        if raw.chars().any(char::is_control) {
            return Err(err(
                "the value holds a line break or control character: give exactly one TOML value"
                    .into(),
            ));
        }
        let value = match raw.parse::<toml::Value>() {
            Ok(v) => v,
            Err(_) if !raw.starts_with(['"', '\'', '[', '{']) => {
                toml::Value::String(raw.to_string())
            }
            Err(e) => {
                return Err(err(format!(
                    "`{}` is not one TOML value: {}",
                    crate::error::shown(raw),
                    e.message().replace('\n', " ").trim()
                )))
            }
        };
        if let Some(bad) = non_finite(&value) {
            return Err(err(format!("{bad} is not a finite number")));
        }
        let key = self.key_path(key).map_err(&err)?;
        Assignment::new(&key, value).map_err(err)
    }

    /// Parses several `--set` assignments, in order.
    ///
    /// # Errors
    /// As [`VehicleSpec::parse_set`].
    pub fn parse_sets(&self, sets: &[String]) -> Result<Vec<Assignment>, LoadError> {
        sets.iter().map(|s| self.parse_set(s)).collect()
    }

    /// The spec with `design` applied: what further designs start from (a study's `set`).
    ///
    /// # Errors
    /// As [`VehicleSpec::build`].
    pub fn with(&self, design: &[Assignment]) -> Result<Self, LoadError> {
        Ok(self.build(design)?.spec)
    }

    /// Builds the runtime vehicle of `design` (later assignments win): typed values set in the
    /// resolved tree, deserialised, validated and built. The propeller table is the one loaded
    /// with the spec unless the design names another.
    ///
    /// # Errors
    /// [`LoadError::Invalid`] for a value the model refuses (located in the file that states
    /// it, or the design that set it), [`LoadError::Override`] for a design that does not fit
    /// the file.
    pub fn build(&self, design: &[Assignment]) -> Result<VehicleConfig, LoadError> {
        let sh = &self.shared;
        let mut tree = (*self.tree).clone();
        for a in design {
            set(&mut tree, a).map_err(|message| LoadError::Override {
                path: sh.path.clone(),
                assignment: a.to_string(),
                message,
            })?;
        }
        let designed: Vec<&str> = design.iter().map(|a| a.key.as_str()).collect();
        let invalid = |e: ParamError| sh.sources.invalid(&designed, e);
        let retabled = designed.contains(&"propulsion.table");
        let table = match (&sh.table, retabled) {
            (Some(t), false) => Some(Arc::clone(t)),
            (Some(_), true) => Some(load_table(&sh.path, &mut tree)?),
            (None, _) => None,
        };
        let tree_error = |e: toml::de::Error| {
            if design.is_empty() {
                sh.sources.serde_error(&e)
            } else {
                LoadError::Override {
                    path: sh.path.clone(),
                    assignment: design
                        .iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join(" "),
                    message: e.message().replace('\n', " ").trim().to_string(),
                }
            }
        };
        let stem = sh.path.file_stem().map_or_else(
            || "vehicle".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let named = |name: &str| {
            if name.is_empty() {
                stem.clone()
            } else {
                name.to_string()
            }
        };
        let (model, file, name, sim, maneuvers) = match sh.kind {
            VehicleKind::Tendon => {
                let f: TendonFile = tree.clone().try_into().map_err(tree_error)?;
                let model = f.params().build().map_err(invalid)?;
                let (name, sim, maneuvers) = (named(&f.name), f.sim, f.maneuvers);
                (
                    super::Model::Tendon(Box::new(model)),
                    VehicleFile::Tendon(Box::new(f)),
                    name,
                    sim,
                    maneuvers,
                )
            }
            VehicleKind::Propeller => {
                let f: PropellerFile = tree.clone().try_into().map_err(tree_error)?;
                let table = table.ok_or_else(|| LoadError::Syntax {
                    path: sh.path.clone(),
                    line: 0,
                    message: "no propeller table".into(),
                })?;
                let model = f.params().build(table).map_err(invalid)?;
                let (name, sim, maneuvers) = (named(&f.name), f.sim, f.maneuvers);
                (
                    super::Model::Propeller(Box::new(model)),
                    VehicleFile::Propeller(Box::new(f)),
                    name,
                    sim,
                    maneuvers,
                )
            }
            VehicleKind::Auv => {
                let f: AuvFile = tree.clone().try_into().map_err(tree_error)?;
                let model = f.params().build().map_err(invalid)?;
                let (name, sim, maneuvers) = (named(&f.name), f.sim, f.maneuvers);
                (
                    super::Model::Auv(Box::new(model)),
                    VehicleFile::Auv(Box::new(f)),
                    name,
                    sim,
                    maneuvers,
                )
            }
        };
        sim.substeps().map_err(invalid)?;
        maneuvers.check_work(&sim).map_err(invalid)?;
        let mut warnings: Vec<String> = provenance::violations(&sh.annotations, &tree)
            .iter()
            .map(ToString::to_string)
            .collect();
        warnings.extend(model.hull().weighed_mass_warning());
        Ok(VehicleConfig {
            path: sh.path.clone(),
            name,
            model,
            sim,
            maneuvers,
            warnings,
            file,
            spec: Self {
                shared: Arc::clone(&self.shared),
                tree: Arc::new(tree),
            },
        })
    }
}

/// A value the model derives, written in the file where no measurement may replace it: a
/// one-line error at its line naming what it is derived from.
fn refuse_derived(
    table: &toml::Table,
    kind: VehicleKind,
    sources: &Sources,
) -> Result<(), LoadError> {
    match super::keys::DERIVED.iter().find(|d| {
        !d.measured && d.kinds.contains(&kind) && provenance::value_at(table, d.key).is_some()
    }) {
        Some(d) => Err(sources.error(
            d.key,
            format!(
                "{}; it cannot be written in the file",
                super::keys::derived_refusal(d)
            ),
        )),
        None => Ok(()),
    }
}

/// Sets one assignment in a resolved tree; the key must hold a value there.
fn set(tree: &mut toml::Table, a: &Assignment) -> Result<(), String> {
    let mut parts = a.key.as_str().split('.').peekable();
    let mut table = tree;
    while let Some(part) = parts.next() {
        let slot = table
            .get_mut(part)
            .ok_or_else(|| format!("no key `{}` in this vehicle file", a.key))?;
        if parts.peek().is_none() {
            if slot.is_table() {
                return Err(format!("`{}` is a table, not a value", a.key));
            }
            *slot = a.value.clone();
            return Ok(());
        }
        table = slot
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is not a table", a.key))?;
    }
    Err("empty key".into())
}

/// Loads the propeller table a resolved tree names (relative to the vehicle file) and
/// replaces its path by the canonical one, so the resolved file works from anywhere.
fn load_table(vehicle: &Path, tree: &mut toml::Table) -> Result<Arc<PropellerTable>, LoadError> {
    let named = provenance::value_at(tree, "propulsion.table")
        .and_then(toml::Value::as_str)
        .unwrap_or_default();
    let path = crate::defaults::locate(vehicle.parent(), named);
    // A table that cannot be read is named with the key that names it (the path alone does not
    // say which key of which file asked for it).
    let table = PropellerTable::load(&path).map_err(|e| match e {
        LoadError::Io { path, source } => LoadError::Data {
            path,
            message: format!("cannot read the file `propulsion.table` names: {source}"),
        },
        e => e,
    })?;
    let canonical = std::fs::canonicalize(&path).unwrap_or(path);
    if let Some(slot) = tree
        .get_mut("propulsion")
        .and_then(toml::Value::as_table_mut)
    {
        slot.insert(
            "table".into(),
            toml::Value::String(canonical.to_string_lossy().into_owned()),
        );
    }
    Ok(Arc::new(table))
}
