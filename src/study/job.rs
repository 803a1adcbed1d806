//! What `robosalmon run` was given: a study, an identification, a calibration suite, a
//! comparison or a ranking of candidate tank tests, told apart by the file's `kind`.

use std::path::{Path, PathBuf};

use crate::error::LoadError;

/// The kinds of file `robosalmon run` takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// An optimisation or DOE study (`kind = "optimise"`, `"doe"`, or no `kind`).
    Study,
    /// A system identification from tank-test data (`kind = "identify"`).
    Identification,
    /// Several study files run one after the other (`kind = "suite"`).
    Suite,
    /// Vehicle files compared through the manoeuvres (`kind = "comparison"`).
    Comparison,
    /// Candidate tank tests ranked for a finished identification (`kind = "next_test"`).
    NextTest,
}

/// The `kind` values a file may give, with the job each names.
const KINDS: [(&str, JobKind); 7] = [
    ("optimise", JobKind::Study),
    ("optimize", JobKind::Study),
    ("doe", JobKind::Study),
    ("identify", JobKind::Identification),
    ("suite", JobKind::Suite),
    ("comparison", JobKind::Comparison),
    ("next_test", JobKind::NextTest),
];

/// A file given to `robosalmon run`, read once: its kind and its text.
#[derive(Debug, Clone)]
pub struct Job {
    /// What kind of file it is.
    pub kind: JobKind,
    /// The file's path as given.
    pub path: PathBuf,
    /// The file's content.
    pub text: String,
}

impl Job {
    /// Reads the file at `path` and tells its kind from its `kind` key. A file that does not
    /// parse as TOML, or has no text `kind`, is taken for a study, whose loader then says what
    /// is wrong with it.
    ///
    /// # Errors
    /// [`LoadError::Io`] when the file cannot be read; [`LoadError::Syntax`], one line naming
    /// the file and line, when its `kind` is none of the known ones.
    pub fn read(path: &Path) -> Result<Self, LoadError> {
        let text = crate::error::read_text(path)?;
        let kind = toml::from_str::<toml::Table>(&text)
            .ok()
            .and_then(|t| t.get("kind").and_then(|k| k.as_str().map(str::to_string)));
        let kind = match kind {
            None => JobKind::Study,
            Some(k) => match KINDS.iter().find(|(name, _)| *name == k) {
                Some(&(_, kind)) => kind,
                None => {
                    return Err(LoadError::Syntax {
                        path: path.to_path_buf(),
                        line: text
                            .lines()
                            .position(|l| l.trim_start().starts_with("kind"))
                            .map_or(0, |i| i + 1),
                        message: format!(
                            "`kind = \"{}\"`: unknown kind; expected one of {}",
                            crate::error::shown(&k),
                            KINDS
                                .iter()
                                .map(|(name, _)| format!("`{name}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
                }
            },
        };
        Ok(Self {
            kind,
            path: path.to_path_buf(),
            text,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kind_of(text: &str) -> Result<JobKind, String> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("job.toml");
        std::fs::write(&p, text).unwrap();
        Job::read(&p).map(|j| j.kind).map_err(|e| e.to_string())
    }

    #[test]
    fn kinds_are_told_apart_and_an_unknown_one_is_named() {
        assert_eq!(kind_of("name = \"x\"\n"), Ok(JobKind::Study));
        assert_eq!(kind_of("kind = \"doe\"\n"), Ok(JobKind::Study));
        assert_eq!(kind_of("kind = \"suite\"\n"), Ok(JobKind::Suite));
        assert_eq!(
            kind_of("kind = \"identify\"\n"),
            Ok(JobKind::Identification)
        );
        assert_eq!(kind_of("kind = \"comparison\"\n"), Ok(JobKind::Comparison));
        assert_eq!(kind_of("kind = \"next_test\"\n"), Ok(JobKind::NextTest));
        assert_eq!(kind_of("not toml ["), Ok(JobKind::Study));
        // The American spelling is read as well.
        assert_eq!(kind_of("kind = \"optimize\"\n"), Ok(JobKind::Study));
        let e = kind_of("name = \"x\"\nkind = \"optimsie\"\n").unwrap_err();
        assert!(e.contains(":2: `kind = \"optimsie\"`: unknown kind"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
