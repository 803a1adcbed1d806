//! The calibration suite (`kind = "suite"`): several study files run one after the other,
//! each into `<out>/<its file stem>/`. This module holds its file format and how each member
//! ended ([`MemberStatus`]); running it is the binary's job (`robosalmon run`), and the index
//! of its parts (`index.md`, `index.html`, `index.json`) is written by `report::suite`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::LoadError;

/// A suite file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuiteFile {
    /// The suite's name: the default output folder is `reports/<name>`.
    pub name: String,
    /// Always `suite`.
    pub kind: String,
    /// One sentence on its purpose (not used when running).
    #[serde(default)]
    pub description: String,
    /// The member study files, relative to the suite file, in the order they run.
    pub studies: Vec<PathBuf>,
    /// The output folder (default `reports/<name>`).
    #[serde(default)]
    pub out: Option<PathBuf>,
}

/// A suite resolved from its file: the members' paths and where their outputs go.
#[derive(Debug, Clone)]
pub struct Suite {
    /// The suite's name.
    pub name: String,
    /// One sentence on its purpose (may be empty).
    pub description: String,
    /// The member study files, resolved against the suite file's folder, in order.
    pub studies: Vec<PathBuf>,
    /// The folder holding one sub-folder per member (`<out>/<member's file stem>/`).
    pub out: PathBuf,
}

impl Suite {
    /// Reads a suite from `text`, the content of the file at `path`; `out` (the command
    /// line's `--out`) takes the place of the file's own output folder.
    ///
    /// # Errors
    /// [`LoadError::Syntax`] naming the file and line of a syntax error or unknown key.
    pub fn parse(path: &Path, text: &str, out: Option<PathBuf>) -> Result<Self, LoadError> {
        let text = crate::error::without_bom(text);
        let f: SuiteFile = toml::from_str(text).map_err(|e| LoadError::Syntax {
            path: path.to_path_buf(),
            line: e
                .span()
                .map_or(0, |s| text[..s.start].matches('\n').count() + 1),
            message: e.message().trim().to_string(),
        })?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(Self {
            name: f.name.clone(),
            description: f.description.clone(),
            studies: f.studies.iter().map(|s| dir.join(s)).collect(),
            out: out
                .or(f.out)
                .unwrap_or_else(|| PathBuf::from(format!("reports/{}", f.name))),
        })
    }

    /// The output folder of member `study` (one of [`Suite::studies`]).
    #[must_use]
    pub fn member_out(&self, study: &Path) -> PathBuf {
        let stem = study
            .file_stem()
            .map_or_else(|| "study".into(), |x| x.to_string_lossy().into_owned());
        self.out.join(stem)
    }
}

/// How one member of a suite ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MemberStatus {
    /// It ran to the end and found what it looked for.
    Finished,
    /// It ran to the end without a usable result (no feasible design, every evaluation
    /// failed): the one-line verdict.
    Verdict(String),
    /// It stopped with an error (the error, one line); the suite stopped with it.
    Failed(String),
    /// It did not run: an earlier member stopped the suite.
    NotRun,
}

impl MemberStatus {
    /// The status as a word: `finished`, `no result`, `failed` or `not run`.
    #[must_use]
    pub fn word(&self) -> &'static str {
        match self {
            Self::Finished => "finished",
            Self::Verdict(_) => "no result",
            Self::Failed(_) => "failed",
            Self::NotRun => "not run",
        }
    }

    /// The verdict or error, if any.
    #[must_use]
    pub fn message(&self) -> Option<&str> {
        match self {
            Self::Verdict(m) | Self::Failed(m) => Some(m),
            Self::Finished | Self::NotRun => None,
        }
    }
}
