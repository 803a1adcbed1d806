//! Loading a study file, one step a file: the limits and the method ([`settings`]), the
//! vehicles ([`members`]), the variables ([`variables`], catalogue rows in [`catalogue`]), the
//! metric names and manoeuvres ([`metrics`]), and the objectives, constraints and responses
//! ([`goals`]). [`Study::from_text`](super::Study::from_text) calls them in order.
//!
//! Every step reports through the [`Ctx`] of the file, so each error names the study file,
//! the line where the offending key is written, and the key.

mod catalogue;
mod goals;
mod members;
mod metrics;
mod settings;
mod variables;

use std::path::{Path, PathBuf};

pub(super) use variables::Compiled;

use super::spec::{SpecError, StudyFile};

/// A `[[section]]` and its 0-based index, or `None` for a key at the top of the file.
pub(super) type Section<'s> = Option<(&'s str, usize)>;

/// The study file being loaded: its path and its text (without a byte-order mark), which the
/// errors of every step use to name the file and the line of a key.
#[derive(Debug, Clone, Copy)]
pub(super) struct Ctx<'a> {
    /// Where the file was read from.
    pub(super) path: &'a Path,
    /// The file's text, a leading byte-order mark dropped.
    pub(super) text: &'a str,
}

impl<'a> Ctx<'a> {
    /// The context of `text`, read from `path`; a leading byte-order mark is dropped.
    pub(super) fn new(path: &'a Path, text: &'a str) -> Self {
        Self {
            path,
            text: crate::error::without_bom(text),
        }
    }

    /// Parses the file as written, every default filled in by serde.
    ///
    /// # Errors
    /// [`SpecError::Syntax`] with the line of the first TOML or schema error.
    pub(super) fn parse(&self) -> Result<StudyFile, SpecError> {
        let text = self.text;
        toml::from_str(text).map_err(|e| SpecError::Syntax {
            path: self.path.to_path_buf(),
            line: e.span().map_or(0, |s| {
                text[..s.start.min(text.len())].matches('\n').count() + 1
            }),
            message: e.message().replace('\n', " ").trim().to_string(),
        })
    }

    /// The error of `key`, written inside `section`, shown as `label` with `message`.
    pub(super) fn key_err(
        &self,
        section: Section<'_>,
        key: &str,
        label: String,
        message: String,
    ) -> SpecError {
        SpecError::Key {
            path: self.path.to_path_buf(),
            line: line_of(self.text, section, key),
            key: label,
            message,
        }
    }

    /// The folder of the study file, against which its vehicle and catalogue files resolve.
    pub(super) fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}

/// Best-effort line of `key` inside the `nth` `[[array]]` table or `[table]` (1-based).
fn line_of(text: &str, section: Section<'_>, key: &str) -> usize {
    let lines: Vec<&str> = text.lines().collect();
    let mut start = 0;
    let mut end = lines.len();
    if let Some((name, nth)) = section {
        let header_aot = format!("[[{name}]]");
        let header_t = format!("[{name}]");
        let heads: Vec<usize> = lines
            .iter()
            .enumerate()
            .filter(|(_, l)| {
                let t = l.trim();
                t.starts_with(&header_aot) || t.starts_with(&header_t)
            })
            .map(|(i, _)| i)
            .collect();
        if let Some(&h) = heads.get(nth) {
            start = h;
            end = lines[h + 1..]
                .iter()
                .position(|l| l.trim_start().starts_with('['))
                .map_or(lines.len(), |p| h + 1 + p);
        }
    }
    let found = lines[start..end].iter().position(|l| {
        let t = l.trim_start();
        t.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
            || t.strip_prefix(&format!("\"{key}\""))
                .is_some_and(|r| r.trim_start().starts_with('='))
    });
    found.map_or(start + 1, |p| start + p + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_of_finds_keys_in_array_tables() {
        let t = "name = \"x\"\n[[variables]]\nkey = \"a\"\nlower = 1\n[[variables]]\nkey = \"b\"\nlower = 2\n";
        assert_eq!(line_of(t, None, "name"), 1);
        assert_eq!(line_of(t, Some(("variables", 1)), "lower"), 7);
        assert_eq!(line_of(t, Some(("variables", 0)), "key"), 3);
    }
}
