//! Annotated values in vehicle and hull files: where a number comes from and, for an estimate,
//! the physical range it must stay in (docs/model.md §0).
//!
//! Any value of a vehicle or hull file may be written plainly or as an annotated inline table:
//!
//! ```toml
//! cross_flow_drag_coefficient = { value = 0.72, tag = "E", range = [0.5, 1.0], source = "…" }
//! ```
//!
//! * `tag`: `"S"` sourced (a datasheet, paper or reference code), `"D"` derived (worked out
//!   from sourced numbers), `"E"` estimate (an engineering judgement). An estimate must carry
//!   a `source` (its justification) and, when it is a number, a `range`.
//! * `range = [lo, hi]`: the physical range of the value. Loading checks every value against
//!   its range after the `--set` overrides: outside it is a warning, an error under
//!   `--strict`; studies and fits search only inside it.
//!
//! The loader strips the annotations to plain values before the parameter structs see them
//! ([`strip`]) and keeps them beside the model ([`Annotation`]), so the physics code never
//! sees a table, and writes them back into the resolved files it saves ([`annotate_text`]), so
//! an output file carries its ranges with it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// How a value came about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Tag {
    /// Taken from a named datasheet, paper or reference implementation.
    #[serde(rename = "S")]
    Sourced,
    /// Worked out from sourced numbers.
    #[serde(rename = "D")]
    Derived,
    /// An engineering estimate: a prior, with a range.
    #[serde(rename = "E")]
    Estimate,
}

impl Tag {
    /// The letter written in files and reports.
    #[must_use]
    pub fn letter(self) -> &'static str {
        match self {
            Tag::Sourced => "S",
            Tag::Derived => "D",
            Tag::Estimate => "E",
        }
    }
}

/// The provenance of one value of a vehicle (hull values are prefixed `hull.`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Annotation {
    /// Dotted key path in the resolved vehicle (`hull.cross_flow_drag_coefficient`).
    pub key: String,
    /// How the value came about.
    pub tag: Option<Tag>,
    /// Physical range `[lo, hi]`.
    pub range: Option<(f64, f64)>,
    /// Source or justification.
    pub source: String,
    /// The file that states it (the hull file for hull values).
    pub file: PathBuf,
    /// 1-based line in that file (0 when unknown).
    pub line: usize,
}

impl Annotation {
    /// Whether `x` lies in the stated range (true when there is none).
    #[must_use]
    pub fn admits(&self, x: f64) -> bool {
        self.range.is_none_or(|(lo, hi)| x >= lo && x <= hi)
    }
}

/// A problem with an annotation, naming the key path within its file.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnotationError {
    /// Key path within the file.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// 1-based line of each key path in a TOML text, by a line scan (`[table]` headers and
/// `key = …` lines; inline tables count as their key's line). Best effort: it serves error
/// messages and provenance, never the values themselves.
#[must_use]
pub fn key_lines(text: &str) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    let mut section = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_start_matches('\u{feff}').trim();
        if line.starts_with("[[") {
            continue;
        }
        if let Some(h) = line.strip_prefix('[') {
            if let Some(end) = h.find(']') {
                section = h[..end].trim().replace([' ', '"'], "");
                out.entry(section.clone()).or_insert(i + 1);
            }
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim().trim_matches('"');
        if k.is_empty() || k.starts_with('#') || k.contains(char::is_whitespace) {
            continue;
        }
        let path = if section.is_empty() {
            k.to_string()
        } else {
            format!("{section}.{k}")
        };
        out.entry(path).or_insert(i + 1);
    }
    out
}

/// The line of `key` (or of its nearest enclosing table) in `lines`, 0 when unknown.
#[must_use]
pub fn line_of_key(lines: &BTreeMap<String, usize>, key: &str) -> usize {
    let mut k = key;
    loop {
        if let Some(&l) = lines.get(k) {
            return l;
        }
        match k.rsplit_once('.') {
            Some((head, _)) => k = head,
            None => return 0,
        }
    }
}

const FIELDS: [&str; 4] = ["value", "tag", "range", "source"];

/// Whether `t` is an annotated value: a table with a `value` and only annotation keys.
fn is_annotation(t: &toml::Table) -> bool {
    t.contains_key("value") && t.keys().all(|k| FIELDS.contains(&k.as_str()))
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Replaces every annotated value in `table` by its plain value and returns the annotations,
/// with key paths prefixed by `prefix` (e.g. `"hull."`), `file` and the lines of `text`.
///
/// # Errors
/// A malformed annotation: an unknown tag, a range that is not two finite numbers in order,
/// a range on a non-numeric value, or an estimate without a range or a source.
pub fn strip(
    table: &mut toml::Table,
    prefix: &str,
    file: &Path,
    text: &str,
) -> Result<Vec<Annotation>, AnnotationError> {
    let lines = key_lines(text);
    let mut out = Vec::new();
    strip_into(table, prefix, "", file, &lines, &mut out)?;
    Ok(out)
}

fn strip_into(
    table: &mut toml::Table,
    prefix: &str,
    path: &str,
    file: &Path,
    lines: &BTreeMap<String, usize>,
    out: &mut Vec<Annotation>,
) -> Result<(), AnnotationError> {
    for (k, v) in table.iter_mut() {
        let local = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        let toml::Value::Table(t) = v else {
            continue;
        };
        if !is_annotation(t) {
            strip_into(t, prefix, &local, file, lines, out)?;
            continue;
        }
        let err = |message: String| AnnotationError {
            key: local.clone(),
            message,
        };
        let tag = match t.get("tag") {
            None => None,
            Some(toml::Value::String(s)) => Some(match s.as_str() {
                "S" => Tag::Sourced,
                "D" => Tag::Derived,
                "E" => Tag::Estimate,
                other => {
                    return Err(err(format!(
                    "tag `{other}`: expected \"S\" (sourced), \"D\" (derived) or \"E\" (estimate)"
                )))
                }
            }),
            Some(other) => return Err(err(format!("tag {other}: expected a string"))),
        };
        let source = match t.get("source") {
            None => String::new(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(other) => return Err(err(format!("source {other}: expected a string"))),
        };
        let value = t
            .get("value")
            .cloned()
            .unwrap_or(toml::Value::Boolean(false));
        let range = match t.get("range") {
            None => None,
            Some(toml::Value::Array(a)) => {
                let lo_hi: Vec<f64> = a.iter().filter_map(number).collect();
                if a.len() != 2 || lo_hi.len() != 2 || !lo_hi.iter().all(|x| x.is_finite()) {
                    return Err(err(format!(
                        "range {}: expected [lo, hi], two finite numbers",
                        toml::Value::Array(a.clone())
                    )));
                }
                if lo_hi[0] > lo_hi[1] {
                    return Err(err(format!(
                        "range [{}, {}]: the lower end exceeds the upper",
                        lo_hi[0], lo_hi[1]
                    )));
                }
                if number(&value).is_none() {
                    return Err(err(format!("value {value}: a range needs a number")));
                }
                Some((lo_hi[0], lo_hi[1]))
            }
            Some(other) => return Err(err(format!("range {other}: expected [lo, hi]"))),
        };
        let numeric = number(&value).is_some();
        if tag == Some(Tag::Estimate) && ((numeric && range.is_none()) || source.trim().is_empty())
        {
            return Err(err(
                "an estimate (tag \"E\") needs a range = [lo, hi] and a source".into(),
            ));
        }
        out.push(Annotation {
            key: format!("{prefix}{local}"),
            tag,
            range,
            source,
            file: file.to_path_buf(),
            line: line_of_key(lines, &local),
        });
        *v = value;
    }
    Ok(())
}

/// The value at a dotted key path.
#[must_use]
pub fn value_at<'t>(root: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let mut v = root.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

/// A value outside its stated range.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeViolation {
    /// The annotation whose `range` the value leaves, with its key, tag and source.
    pub annotation: Annotation,
    /// The value in the file, outside `annotation.range`.
    pub value: f64,
}

impl std::fmt::Display for RangeViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let a = &self.annotation;
        let (lo, hi) = a.range.unwrap_or((f64::NAN, f64::NAN));
        write!(
            f,
            "{}:{}: `{}` = {} lies outside its stated range [{lo}, {hi}]",
            a.file.display(),
            a.line,
            a.key,
            self.value
        )
    }
}

/// Every annotated value of `tree` that lies outside its range.
#[must_use]
pub fn violations(annotations: &[Annotation], tree: &toml::Table) -> Vec<RangeViolation> {
    annotations
        .iter()
        .filter_map(|a| {
            let x = value_at(tree, &a.key).and_then(number)?;
            (!a.admits(x)).then(|| RangeViolation {
                annotation: a.clone(),
                value: x,
            })
        })
        .collect()
}

/// The inline table `{ value = …, tag = …, range = […], source = … }` of an annotated value.
fn inline(value: &toml::Value, a: &Annotation) -> String {
    let mut s = format!("{{ value = {value}");
    if let Some(tag) = a.tag {
        s.push_str(&format!(", tag = \"{}\"", tag.letter()));
    }
    if let Some((lo, hi)) = a.range {
        let f = |x: f64| toml::Value::Float(x).to_string();
        s.push_str(&format!(", range = [{}, {}]", f(lo), f(hi)));
    }
    if !a.source.is_empty() {
        s.push_str(&format!(
            ", source = {}",
            toml::Value::String(a.source.clone())
        ));
    }
    s.push_str(" }");
    s
}

/// Writes the annotations back into plain TOML text as written by this program (`[table]`
/// headers and one `key = value` per line), each as an inline table on its key's line, so a
/// saved file keeps its order and layout and carries its provenance and ranges. Lines it does
/// not recognise are kept as they are.
#[must_use]
pub fn annotate_text(text: &str, annotations: &[Annotation]) -> String {
    let by_key: BTreeMap<&str, &Annotation> =
        annotations.iter().map(|a| (a.key.as_str(), a)).collect();
    let mut out = String::with_capacity(text.len() * 2);
    let mut section = String::new();
    for line in text.lines() {
        let t = line.trim();
        if t.starts_with('[') && !t.starts_with("[[") {
            section = t.trim_matches(['[', ']']).replace([' ', '"'], "");
        } else if let Some((k, v)) = t.split_once(" = ") {
            let key = if section.is_empty() {
                k.trim().to_string()
            } else {
                format!("{section}.{}", k.trim())
            };
            if let (Some(a), Ok(value)) = (by_key.get(key.as_str()), v.parse::<toml::Value>()) {
                out.push_str(&format!("{} = {}\n", k.trim(), inline(&value, a)));
                continue;
            }
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value_at_mut<'t>(root: &'t mut toml::Table, key: &str) -> Option<&'t mut toml::Value> {
        let mut parts = key.split('.');
        let mut v = root.get_mut(parts.next()?)?;
        for p in parts {
            v = v.as_table_mut()?.get_mut(p)?;
        }
        Some(v)
    }

    const TEXT: &str = "kind = \"tendon\"\n\
[hull]\n\
a_m = { value = 0.3, tag = \"E\", range = [0.25, 0.4], source = \"salmon size\" }\n\
b_m = 0.075\n\
[tail.fin]\n\
span_m = { value = 0.12, tag = \"S\", source = \"paper\" }\n";

    #[test]
    fn strip_replaces_annotations_by_values_and_annotate_restores_them() {
        let mut t: toml::Table = toml::from_str(TEXT).unwrap();
        let original = t.clone();
        let a = strip(&mut t, "", Path::new("v.toml"), TEXT).unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!(value_at(&t, "hull.a_m"), Some(&toml::Value::Float(0.3)));
        assert_eq!(a[0].key, "hull.a_m");
        assert_eq!(a[0].line, 3);
        assert_eq!(a[0].range, Some((0.25, 0.4)));
        assert_eq!(a[1].key, "tail.fin.span_m");
        assert_eq!(a[1].line, 6);
        assert_eq!(a[1].tag, Some(Tag::Sourced));
        // Written back as text, one inline table per annotated key, it reads back to the same
        // annotated tree: the inverse of `strip`.
        let text = annotate_text(&toml::to_string(&t).unwrap(), &a);
        assert!(
            text.contains(
                "a_m = { value = 0.3, tag = \"E\", range = [0.25, 0.4], source = \"salmon size\" }"
            ),
            "{text}"
        );
        assert_eq!(toml::from_str::<toml::Table>(&text).unwrap(), original);
    }

    #[test]
    fn values_outside_their_range_are_found_after_an_override() {
        let mut t: toml::Table = toml::from_str(TEXT).unwrap();
        let a = strip(&mut t, "", Path::new("v.toml"), TEXT).unwrap();
        assert!(violations(&a, &t).is_empty());
        *value_at_mut(&mut t, "hull.a_m").unwrap() = toml::Value::Float(0.5);
        let v = violations(&a, &t);
        assert_eq!(v.len(), 1);
        assert_eq!(
            v[0].to_string(),
            "v.toml:3: `hull.a_m` = 0.5 lies outside its stated range [0.25, 0.4]"
        );
    }

    #[test]
    fn malformed_annotations_are_refused_with_their_key() {
        for (text, key, needle) in [
            (
                "x = { value = 1.0, tag = \"E\", source = \"s\" }",
                "x",
                "needs a range",
            ),
            (
                "x = { value = 1.0, tag = \"E\", range = [0.0, 2.0] }",
                "x",
                "needs a range = [lo, hi] and a source",
            ),
            ("x = { value = 1.0, tag = \"Q\" }", "x", "tag `Q`"),
            (
                "[a]\nx = { value = 1.0, range = [2.0, 1.0] }",
                "a.x",
                "lower end exceeds",
            ),
            (
                "x = { value = 1.0, range = [0.0] }",
                "x",
                "two finite numbers",
            ),
            (
                "x = { value = \"full\", range = [0.0, 1.0] }",
                "x",
                "needs a number",
            ),
        ] {
            let mut t: toml::Table = toml::from_str(text).unwrap();
            let e = strip(&mut t, "", Path::new("v.toml"), text).unwrap_err();
            assert_eq!(e.key, key, "{text}");
            assert!(e.message.contains(needle), "{text}: {}", e.message);
        }
    }

    #[test]
    fn tables_with_other_keys_are_ordinary_tables() {
        let text = "[p]\nvalue = 1.0\nother = 2.0\n";
        let mut t: toml::Table = toml::from_str(text).unwrap();
        assert!(strip(&mut t, "", Path::new("v.toml"), text)
            .unwrap()
            .is_empty());
        assert_eq!(value_at(&t, "p.other"), Some(&toml::Value::Float(2.0)));
    }
}
