//! Error types, one per layer (house style R11).
//!
//! Policy: anything that depends on user data or on the physics (a bad parameter, a
//! diverging simulation) is an `Err`; a panic is a programmer error.

use std::path::PathBuf;

/// A parameter that fails validation: the key path, its value and the rule it breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("key `{}` = {}: {reason}", shown(key), shown(value))]
pub struct ParamError {
    /// Dotted key path in the vehicle file, e.g. `hull.mass_kg`.
    pub key: String,
    /// The offending value, as written.
    pub value: String,
    /// What the value must satisfy.
    pub reason: String,
}

impl ParamError {
    /// Builds a validation error for `key` with a numeric `value`.
    #[must_use]
    pub fn new(key: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        // Very large and very small values in exponent form (`1e30`, not thirty-one digits).
        let a = value.abs();
        let value = if a != 0.0 && a.is_finite() && !(1e-6..1e15).contains(&a) {
            format!("{value:e}")
        } else {
            format!("{value}")
        };
        Self {
            key: key.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// Errors raised while running a simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The integrated state stopped being finite (a diverging step or a non-physical design).
    #[error("simulation state became non-finite at t = {t_s:.4} s (state `{channel}` = {value})")]
    NonFinite {
        /// Simulation time of the first non-finite value (s).
        t_s: f64,
        /// Name of the state channel.
        channel: &'static str,
        /// The non-finite value itself (NaN or ±∞).
        value: f64,
    },
    /// The run passed the wall-clock deadline of its settings ([`crate::sim::Deadline`]).
    #[error("simulation passed its wall-clock limit of {limit_s} s at t = {t_s:.2} s")]
    TimeLimit {
        /// Simulation time reached (s).
        t_s: f64,
        /// The limit (s).
        limit_s: f64,
    },
    /// A manoeuvre or solver setting that cannot be run.
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// Resource limits, checked before any work starts (docs/guide.md, "Guarantees").
pub mod limits {
    /// Stored trajectory rows per simulated run.
    pub const MAX_ROWS: f64 = 1e7;
    /// Fast sub-steps per simulated run (≈ 5 minutes of computing at 280 ns each).
    pub const MAX_FAST_STEPS: f64 = 1e9;
    /// Smallest step (s).
    pub const MIN_STEP_S: f64 = 1e-6;
    /// Longest simulated run (s): one day.
    pub const MAX_DURATION_S: f64 = 86_400.0;
    /// Evaluations per study run.
    pub const MAX_BUDGET: usize = 1_000_000;
    /// Rows of one tank-test file.
    pub const MAX_TANK_ROWS: usize = 10_000_000;
    /// Size of one input file (bytes).
    pub const MAX_FILE_BYTES: u64 = 1 << 30;
    /// Most worker threads `--jobs` accepts; 0 there means all cores.
    pub const MAX_JOBS: usize = 1024;
}

/// Errors raised while loading vehicle files and data tables.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file that could not be read, as given.
        path: PathBuf,
        /// The operating-system error from opening or reading it.
        source: std::io::Error,
    },
    /// The file is not valid for its schema (syntax, unknown key, wrong type).
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file whose text or schema is wrong.
        path: PathBuf,
        /// 1-based line number (0 when unknown).
        line: usize,
        /// What is wrong, on one line: the TOML parser's message or the rule the file breaks.
        message: String,
    },
    /// A value in the file is not physical.
    #[error("{path}: {source}")]
    Invalid {
        /// The file that holds the refused value.
        path: PathBuf,
        /// The failing rule.
        source: ParamError,
    },
    /// A `--set key=value` override that cannot be applied.
    #[error("{path}: --set {}: {message}", shown(assignment))]
    Override {
        /// The vehicle file the override was applied to.
        path: PathBuf,
        /// The override as given.
        assignment: String,
        /// Why it failed.
        message: String,
    },
    /// A problem of a data file as a whole (not of one row): a run whose inputs or length the
    /// model cannot take.
    #[error("{path}: {message}")]
    Data {
        /// The data file that cannot be used.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A column of a data table whose type cannot be used.
    #[error("{path}: column `{}`: {message}", shown(column))]
    Column {
        /// The data table that holds the column.
        path: PathBuf,
        /// Name of the column as written in the table's header.
        column: String,
        /// Why it failed.
        message: String,
    },
    /// A row of a data table that cannot be used.
    #[error("{path}: row {row}, column `{}`: {message}", shown(column))]
    Table {
        /// The data table that holds the row.
        path: PathBuf,
        /// The row: in a CSV file its 1-based line, counting the header and any blank or
        /// comment lines (see [`crate::csv`]); in a Parquet table the 1-based data row.
        row: usize,
        /// Name of the column whose value in that row cannot be used.
        column: String,
        /// Why it failed.
        message: String,
    },
}

/// Longest user value quoted in a message (characters); longer ones are cut with `…`.
pub const SHOWN_CHARS: usize = 80;

/// A user-supplied value as quoted in an error message: invisible and control characters
/// escaped (`\n`, `\u{feff}`), and cut to [`SHOWN_CHARS`] with `…`, so that a message stays
/// one readable line whatever the input holds.
#[must_use]
pub fn shown(value: &str) -> String {
    let mut out = String::new();
    for (n, c) in value.chars().enumerate() {
        if n >= SHOWN_CHARS {
            out.push('…');
            break;
        }
        out.push_str(&escape_char(c));
    }
    out
}

/// A path as quoted in an error message (see [`shown`]).
#[must_use]
pub fn shown_path(p: &std::path::Path) -> String {
    let s = p.to_string_lossy();
    if s.chars().count() <= 2 * SHOWN_CHARS {
        s.chars().map(escape_char).collect()
    } else {
        let tail: String = s
            .chars()
            .rev()
            .take(SHOWN_CHARS)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        format!("…{}", tail.chars().map(escape_char).collect::<String>())
    }
}

fn escape_char(c: char) -> String {
    match c {
        '\n' => "\\n".into(),
        '\r' => "\\r".into(),
        '\t' => "\\t".into(),
        c if c.is_control()
            || matches!(c, '\u{feff}' | '\u{200b}'..='\u{200f}' | '\u{2028}'..='\u{202e}' | '\u{2060}'..='\u{2064}' | '\u{00ad}') =>
        {
            format!("\\u{{{:04x}}}", c as u32)
        }
        c => c.to_string(),
    }
}

/// The longest error line (characters).
pub const MAX_LINE: usize = 300;

/// Makes any message one line of at most [`MAX_LINE`] characters: invisible characters
/// escaped, the middle of an over-long message cut with `…` (its start names the file, its end
/// what was expected).
#[must_use]
pub fn one_line(message: &str) -> String {
    let escaped: String = message.chars().map(escape_char).collect();
    let n = escaped.chars().count();
    if n <= MAX_LINE {
        return escaped;
    }
    let head: String = escaped.chars().take(MAX_LINE * 2 / 3).collect();
    let tail: String = escaped
        .chars()
        .skip(n - (MAX_LINE - MAX_LINE * 2 / 3 - 1))
        .collect();
    format!("{head}…{tail}")
}

/// Text of a file with a leading UTF-8 byte-order mark removed.
#[must_use]
pub fn without_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// Opens an input file for a bounded read: refuses a folder and anything that is not a
/// regular file (a device such as `/dev/zero` or `/dev/urandom` never ends, a named pipe
/// without a writer never opens), and a regular file larger than
/// [`limits::MAX_FILE_BYTES`].
///
/// # Errors
/// The operating-system error, or one saying what the path is instead of a file.
pub fn open_input(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    let meta = std::fs::metadata(path)?;
    if meta.is_dir() {
        return Err(std::io::Error::other("is a folder, not a file"));
    }
    if !meta.is_file() {
        return Err(std::io::Error::other(format!(
            "is {}, not a regular file: give the path of a file",
            special_kind(&meta)
        )));
    }
    if meta.len() > limits::MAX_FILE_BYTES {
        return Err(too_large(meta.len()));
    }
    std::fs::File::open(path)
}

/// What a non-regular file is, in words.
fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_fifo() {
            return "a named pipe";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    let _ = meta;
    "a special file"
}

fn too_large(bytes: u64) -> std::io::Error {
    std::io::Error::other(format!(
        "{bytes} bytes or more; input files are limited to {} bytes",
        limits::MAX_FILE_BYTES
    ))
}

/// Reads a whole input file through [`open_input`], stopping at the size limit: a file that
/// grows while it is read, or one whose stated length is 0 (as in `/proc`), is still
/// bounded.
///
/// # Errors
/// As [`open_input`], or more than [`limits::MAX_FILE_BYTES`] read.
pub fn read_input(path: &std::path::Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read as _;
    let f = open_input(path)?;
    let mut buf = Vec::new();
    f.take(limits::MAX_FILE_BYTES + 1).read_to_end(&mut buf)?;
    if buf.len() as u64 > limits::MAX_FILE_BYTES {
        return Err(too_large(buf.len() as u64));
    }
    Ok(buf)
}

/// Reads a text file: refuses one larger than [`limits::MAX_FILE_BYTES`] and anything that is
/// not a regular file ([`read_input`]), drops a UTF-8 BOM.
///
/// # Errors
/// [`LoadError::Io`] naming the path.
pub fn read_text(path: &std::path::Path) -> Result<String, LoadError> {
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(text) = crate::defaults::embedded(path) {
        return Ok(text.to_string());
    }
    if crate::defaults::is_embedded(path) {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            "no embedded default of that name",
        )));
    }
    let bytes = read_input(path).map_err(io)?;
    let text = String::from_utf8(bytes).map_err(|_| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "stream did not contain valid UTF-8",
        ))
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(t) => t.to_string(),
        None => text,
    })
}

/// `ensure!`-style helper for validation code: `Err(ParamError)` unless `cond`.
pub(crate) fn check(cond: bool, key: &str, value: f64, reason: &str) -> Result<(), ParamError> {
    if cond {
        Ok(())
    } else {
        Err(ParamError::new(key, value, reason))
    }
}

/// Requires a finite, strictly positive value.
pub(crate) fn positive(key: &str, value: f64) -> Result<(), ParamError> {
    check(
        value.is_finite() && value > 0.0,
        key,
        value,
        "must be positive and finite",
    )
}

/// Requires a finite, non-negative value.
pub(crate) fn non_negative(key: &str, value: f64) -> Result<(), ParamError> {
    check(
        value.is_finite() && value >= 0.0,
        key,
        value,
        "must be non-negative and finite",
    )
}

/// Requires a finite value in the closed interval [lo, hi].
pub(crate) fn in_range(key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
    check(
        value.is_finite() && value >= lo && value <= hi,
        key,
        value,
        &format!("must lie in [{lo}, {hi}]"),
    )
}

/// Errors of a study file.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// A value that is wrong, naming the file, line and key.
    #[error("{path}:{line}: `{}`: {message}", shown(key))]
    Key {
        /// The study file.
        path: PathBuf,
        /// 1-based line (best effort: the line where the key is written).
        line: usize,
        /// The key, e.g. `variables[2].lower`.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A TOML syntax error or an unknown key.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The study file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// The TOML parser's message, on one line.
        message: String,
    },
    /// A referenced file (vehicle, catalogue) failed to load.
    #[error(transparent)]
    Load(#[from] LoadError),
}
