//! Tank-test data: CSV or Parquet tables with unit-suffixed columns (`data/tank_tests/README.md`).
//!
//! `t_s` is required. Measured channels: `u_m_s`, `x_m`, `y_m`, `psi_deg` or `psi_rad`,
//! `r_rad_s`, `servo_deg`. Inputs (constant or time series): `tail_freq_hz`,
//! `tail_amplitude_deg`, `tail_offset_deg` (tendon vehicle) or `motor_voltage_v`, `rudder_deg`
//! (propeller vehicle). An optional `run_id` column holds several runs in one file. Degrees are
//! converted to radians here, once.
//!
//! Every cell must be a finite number and time must increase within a run; a bad row is an
//! error naming the file, row and column, unless the caller asks to drop invalid rows, and
//! then the count of dropped rows is returned. Unknown columns are errors, never ignored.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::csv::error as table_err;
use crate::error::{limits, LoadError};

/// A measured channel, in SI units once loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Channel {
    /// Surge speed (m/s).
    U,
    /// North position (m).
    X,
    /// East position (m).
    Y,
    /// Heading (rad).
    Psi,
    /// Yaw rate (rad/s).
    R,
    /// Servo angle (rad).
    Servo,
}

impl Channel {
    /// Every channel, in the order of the enum (u, x, y, ψ, r, servo angle).
    pub const ALL: [Channel; 6] = [
        Channel::U,
        Channel::X,
        Channel::Y,
        Channel::Psi,
        Channel::R,
        Channel::Servo,
    ];

    /// SI column name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Channel::U => "u_m_s",
            Channel::X => "x_m",
            Channel::Y => "y_m",
            Channel::Psi => "psi_rad",
            Channel::R => "r_rad_s",
            Channel::Servo => "servo_rad",
        }
    }
}

/// An input of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum InputKind {
    /// Tail-beat frequency (Hz).
    TailFreq,
    /// Servo-arm amplitude (rad).
    TailAmplitude,
    /// Servo-arm centreline offset (rad).
    TailOffset,
    /// Main-motor voltage (V).
    MotorVoltage,
    /// Rudder angle (rad).
    Rudder,
    /// Propeller speed (rpm; torpedo AUV).
    PropellerRpm,
}

/// What a column is.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Column {
    Time,
    RunId,
    Measured(Channel, f64),
    Input(InputKind, f64),
}

/// Known columns: (name, meaning, factor to SI).
const COLUMNS: [(&str, Column); 13] = [
    ("t_s", Column::Time),
    ("run_id", Column::RunId),
    ("u_m_s", Column::Measured(Channel::U, 1.0)),
    ("x_m", Column::Measured(Channel::X, 1.0)),
    ("y_m", Column::Measured(Channel::Y, 1.0)),
    (
        "psi_deg",
        Column::Measured(Channel::Psi, std::f64::consts::PI / 180.0),
    ),
    ("psi_rad", Column::Measured(Channel::Psi, 1.0)),
    ("r_rad_s", Column::Measured(Channel::R, 1.0)),
    (
        "servo_deg",
        Column::Measured(Channel::Servo, std::f64::consts::PI / 180.0),
    ),
    ("tail_freq_hz", Column::Input(InputKind::TailFreq, 1.0)),
    (
        "tail_amplitude_deg",
        Column::Input(InputKind::TailAmplitude, std::f64::consts::PI / 180.0),
    ),
    (
        "tail_offset_deg",
        Column::Input(InputKind::TailOffset, std::f64::consts::PI / 180.0),
    ),
    (
        "motor_voltage_v",
        Column::Input(InputKind::MotorVoltage, 1.0),
    ),
];

/// `rudder_deg` and `propeller_rpm` are the 14th and 15th known columns (kept apart to keep
/// the table's type simple).
const RUDDER: (&str, Column) = (
    "rudder_deg",
    Column::Input(InputKind::Rudder, std::f64::consts::PI / 180.0),
);
const RPM: (&str, Column) = ("propeller_rpm", Column::Input(InputKind::PropellerRpm, 1.0));

fn column_of(name: &str) -> Result<Column, String> {
    if let Some((_, c)) = COLUMNS
        .iter()
        .chain([&RUDDER, &RPM])
        .find(|(n, _)| *n == name)
    {
        return Ok(*c);
    }
    let known: Vec<&str> = COLUMNS.iter().chain([&RUDDER, &RPM]).map(|c| c.0).collect();
    // A known quantity with an unknown unit suffix.
    let base = |n: &str| n.split('_').next().unwrap_or("").to_string();
    let same: Vec<&str> = known
        .iter()
        .filter(|k| base(k) == base(name) && base(name) != "run")
        .copied()
        .collect();
    if !same.is_empty() {
        return Err(format!(
            "unknown unit suffix in `{}`: use {}",
            crate::error::shown(name),
            same.join(" or ")
        ));
    }
    Err(format!(
        "unknown column `{}`; known columns: {}",
        crate::error::shown(name),
        known.join(", ")
    ))
}

/// One run: time, measured channels and inputs, all SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Run name (`run_id` cell, else the file stem).
    pub id: String,
    /// File it came from.
    pub source: PathBuf,
    /// Sample times (s), strictly increasing.
    pub t_s: Vec<f64>,
    /// The measured values of each channel the file gives, one per sample of `t_s`, in SI
    /// (m, m/s, rad, rad/s).
    pub measured: BTreeMap<Channel, Vec<f64>>,
    /// Inputs per sample.
    pub inputs: BTreeMap<InputKind, Vec<f64>>,
}

impl Run {
    /// Input value at sample `i`, or `None` when the run does not give it.
    #[must_use]
    pub fn input(&self, kind: InputKind, i: usize) -> Option<f64> {
        self.inputs.get(&kind).map(|v| v[i.min(v.len() - 1)])
    }

    /// Input value at time `t_s` (sample-and-hold), or `None`.
    #[must_use]
    pub fn input_at(&self, kind: InputKind, t_s: f64) -> Option<f64> {
        let i = self.t_s.partition_point(|&t| t <= t_s).saturating_sub(1);
        self.input(kind, i)
    }
}

/// The runs of one or more tank-test files, loaded and converted to SI.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Dataset {
    /// Runs in file order.
    pub runs: Vec<Run>,
    /// Rows dropped under `drop_invalid`.
    pub dropped: usize,
}

/// A table as text cells or numbers, row-major, before validation.
struct Raw {
    /// The column names in file order.
    header: Vec<String>,
    /// The header's row for errors: its line in a CSV file, 1 in a Parquet file.
    header_row: usize,
    /// (row number for errors, cells): a CSV row's line in the file, a Parquet row's
    /// 1-based index.
    rows: Vec<(usize, Vec<Cell>)>,
}

#[derive(Debug, Clone)]
enum Cell {
    Num(f64),
    Text(String),
    Empty,
}

fn read_csv(path: &Path, text: &str) -> Result<Raw, LoadError> {
    let dialect = crate::csv::Dialect {
        max_rows: limits::MAX_TANK_ROWS,
        ..crate::csv::Dialect::PLAIN
    };
    let table = crate::csv::parse(path, text, dialect)?;
    let rows = table
        .rows
        .into_iter()
        .map(|r| {
            let cells = r
                .cells
                .into_iter()
                .map(|c| {
                    if c.is_empty() {
                        Cell::Empty
                    } else {
                        c.parse::<f64>().map_or(Cell::Text(c), Cell::Num)
                    }
                })
                .collect();
            (r.line, cells)
        })
        .collect();
    Ok(Raw {
        header: table.header,
        header_row: table.header_line,
        rows,
    })
}

fn read_parquet(path: &Path) -> Result<Raw, LoadError> {
    use polars::prelude::*;
    let io = |e: PolarsError| table_err(path, 0, "", e.to_string());
    let io_err = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let f = crate::error::open_input(path).map_err(io_err)?;
    let mut reader = ParquetReader::new(f);
    // Check the column types before reading any data: only floats and integers (and a text
    // run_id) are tank-test data; anything else is refused by name, never cast.
    let schema = reader.schema().map_err(io)?;
    for (name, field) in schema.iter() {
        use polars::prelude::ArrowDataType as A;
        let dt = field.dtype();
        let numeric = matches!(
            dt,
            A::Float32
                | A::Float64
                | A::Int8
                | A::Int16
                | A::Int32
                | A::Int64
                | A::UInt8
                | A::UInt16
                | A::UInt32
                | A::UInt64
        );
        let text = matches!(dt, A::Utf8 | A::LargeUtf8 | A::Utf8View);
        if !(numeric || (text && name.as_str() == "run_id")) {
            return Err(LoadError::Column {
                path: path.to_path_buf(),
                column: name.to_string(),
                message: format!(
                    "is of type {}; tank-test columns hold floats or integers (run_id may be text)",
                    crate::error::shown(&format!("{dt:?}"))
                ),
            });
        }
    }
    let df = reader.finish().map_err(io)?;
    if df.height() > limits::MAX_TANK_ROWS {
        return Err(table_err(
            path,
            limits::MAX_TANK_ROWS + 1,
            "",
            format!(
                "{} rows: a tank-test file is limited to {}",
                df.height(),
                limits::MAX_TANK_ROWS
            ),
        ));
    }
    let header: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let n = df.height();
    let mut cols: Vec<Vec<Cell>> = Vec::new();
    for name in &header {
        let s = df
            .column(name)
            .map_err(io)?
            .as_materialized_series()
            .clone();
        let col: Vec<Cell> = if name == "run_id" && s.dtype() == &DataType::String {
            let ca = s.str().map_err(io)?;
            (0..n)
                .map(|i| ca.get(i).map_or(Cell::Empty, |x| Cell::Text(x.to_string())))
                .collect()
        } else {
            let c = s.cast(&DataType::Float64).map_err(io)?;
            let ca = c.f64().map_err(io)?;
            (0..n)
                .map(|i| ca.get(i).map_or(Cell::Empty, Cell::Num))
                .collect()
        };
        cols.push(col);
    }
    // Rows are numbered from 1 for the first data row (there is no header line).
    let rows = (0..n)
        .map(|i| (i + 1, cols.iter().map(|c| c[i].clone()).collect()))
        .collect();
    Ok(Raw {
        header,
        header_row: 1,
        rows,
    })
}

/// Loads one file (`.csv` or `.parquet`).
///
/// # Errors
/// [`LoadError::Table`] naming the file, row and column; [`LoadError::Io`].
pub fn load(path: &Path, drop_invalid: bool) -> Result<Dataset, LoadError> {
    let raw = match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => read_csv(path, &crate::error::read_text(path)?)?,
        Some("parquet") => read_parquet(path)?,
        _ => {
            return Err(table_err(
                path,
                0,
                "",
                "tank-test data must be a .csv or .parquet file",
            ))
        }
    };
    validate(path, raw, drop_invalid)
}

/// As [`load`], from CSV text already read (`path` names it in errors).
///
/// # Errors
/// As [`load`].
pub fn parse_csv(path: &Path, text: &str, drop_invalid: bool) -> Result<Dataset, LoadError> {
    validate(path, read_csv(path, text)?, drop_invalid)
}

fn validate(path: &Path, raw: Raw, drop_invalid: bool) -> Result<Dataset, LoadError> {
    let mut kinds = Vec::new();
    for name in &raw.header {
        let c = column_of(name).map_err(|m| table_err(path, raw.header_row, name, m))?;
        if kinds.contains(&c)
            || matches!(c, Column::Measured(Channel::Psi, _))
                && kinds
                    .iter()
                    .any(|k| matches!(k, Column::Measured(Channel::Psi, _)))
        {
            return Err(table_err(path, raw.header_row, name, "given twice"));
        }
        kinds.push(c);
    }
    if !kinds.contains(&Column::Time) {
        return Err(table_err(
            path,
            raw.header_row,
            "t_s",
            "missing required column `t_s`",
        ));
    }
    if !kinds.iter().any(|k| matches!(k, Column::Measured(..))) {
        return Err(table_err(
            path,
            raw.header_row,
            "",
            "no measured channel (u_m_s, x_m, y_m, psi_deg, psi_rad, r_rad_s, servo_deg)",
        ));
    }
    let stem = path
        .file_stem()
        .map_or_else(|| "run".to_string(), |s| s.to_string_lossy().into_owned());
    let mut ds = Dataset::default();
    let mut current: Option<Run> = None;
    for (row, cells) in raw.rows {
        // Validate the row.
        let mut bad = None;
        let mut id = stem.clone();
        for ((name, kind), cell) in raw.header.iter().zip(&kinds).zip(&cells) {
            match (kind, cell) {
                (Column::RunId, Cell::Num(x)) => id = format!("{x}"),
                (Column::RunId, Cell::Text(s)) => id.clone_from(s),
                (_, Cell::Empty) => bad = Some((name.clone(), "empty cell or NaN".to_string())),
                (_, Cell::Num(x)) if !x.is_finite() => {
                    bad = Some((name.clone(), format!("{x} is not finite")))
                }
                (_, Cell::Text(s)) => {
                    bad = Some((
                        name.clone(),
                        format!("`{}` is not a number", crate::error::shown(s)),
                    ));
                }
                _ => {}
            }
            if bad.is_some() {
                break;
            }
        }
        if let Some((col, msg)) = bad {
            if drop_invalid {
                ds.dropped += 1;
                continue;
            }
            return Err(table_err(path, row, &col, msg));
        }
        if current.as_ref().is_some_and(|r| r.id != id) {
            ds.runs.extend(current.take());
        }
        let run = current.get_or_insert_with(|| Run {
            id: id.clone(),
            source: path.to_path_buf(),
            t_s: Vec::new(),
            measured: BTreeMap::new(),
            inputs: BTreeMap::new(),
        });
        let mut t = f64::NAN;
        for (kind, cell) in kinds.iter().zip(&cells) {
            let Cell::Num(x) = cell else { continue };
            match kind {
                Column::Time if !(0.0..=limits::MAX_DURATION_S).contains(x) => {
                    return Err(table_err(
                        path,
                        row,
                        "t_s",
                        format!(
                            "{x} s: times must lie in [0, {}] s (a run starts at rest at 0 and is limited to one simulated day)",
                            limits::MAX_DURATION_S
                        ),
                    ));
                }
                Column::Time => t = *x,
                Column::Measured(c, k) => run.measured.entry(*c).or_default().push(x * k),
                Column::Input(i, k) => run.inputs.entry(*i).or_default().push(x * k),
                Column::RunId => {}
            }
        }
        if run.t_s.last().is_some_and(|&last| t <= last) {
            return Err(table_err(
                path,
                row,
                "t_s",
                format!(
                    "time {t} s does not increase (previous {} s) in run `{}`",
                    run.t_s[run.t_s.len() - 1],
                    run.id
                ),
            ));
        }
        run.t_s.push(t);
    }
    ds.runs.extend(current);
    if ds.runs.is_empty() {
        return Err(LoadError::Data {
            path: path.to_path_buf(),
            message: if ds.dropped > 0 {
                format!("no rows left: all {} were dropped as invalid", ds.dropped)
            } else {
                "no rows of data under the header".into()
            },
        });
    }
    if ds
        .runs
        .iter()
        .any(|r| ds.runs.iter().filter(|q| q.id == r.id).count() > 1)
    {
        return Err(table_err(
            path,
            0,
            "run_id",
            "a run's rows must be contiguous",
        ));
    }
    for r in &ds.runs {
        if r.t_s.len() < 2 {
            return Err(table_err(
                path,
                0,
                "t_s",
                format!("run `{}` has fewer than 2 rows", r.id),
            ));
        }
    }
    Ok(ds)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(name);
        std::fs::write(&p, text).unwrap();
        (d, p)
    }

    fn err(text: &str) -> String {
        let (_d, p) = write("runs.csv", text);
        load(&p, false)
            .unwrap_err()
            .to_string()
            .replace(&p.to_string_lossy().into_owned(), "runs.csv")
    }

    #[test]
    fn loads_runs_and_converts_degrees_once() {
        let (_d, p) = write(
            "runs.csv",
            "run_id,t_s,u_m_s,psi_deg,tail_freq_hz\na,0,0,0,1\na,0.1,0.01,90,1\nb,0,0,180,0.5\nb,0.1,0.02,180,0.5\n",
        );
        let ds = load(&p, false).unwrap();
        assert_eq!(ds.runs.len(), 2);
        assert_eq!(ds.runs[0].id, "a");
        let psi = &ds.runs[0].measured[&Channel::Psi];
        approx::assert_abs_diff_eq!(psi[1], std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
        assert_eq!(ds.runs[1].input(InputKind::TailFreq, 0), Some(0.5));
    }

    #[test]
    fn each_bad_input_names_file_row_and_column() {
        assert_eq!(
            err("t_s,u_m_s\n0,0\n0.2,0.1\n0.1,0.2\n"),
            "runs.csv: row 4, column `t_s`: time 0.1 s does not increase (previous 0.2 s) in run `runs`"
        );
        assert_eq!(
            err("t_s,u_m_s\n0,0\n0.1,\n"),
            "runs.csv: row 3, column `u_m_s`: empty cell or NaN"
        );
        assert_eq!(
            err("t_s,u_m_s\n0,0\n0.1,NaN\n"),
            "runs.csv: row 3, column `u_m_s`: NaN is not finite"
        );
        assert!(
            err("t_s,psi_grad\n0,0\n").contains("row 1, column `psi_grad`: unknown unit suffix")
        );
        assert!(err("t_s,speed\n0,0\n").contains("unknown column `speed`"));
        assert_eq!(
            err("u_m_s\n0\n1\n"),
            "runs.csv: row 1, column `t_s`: missing required column `t_s`"
        );
    }

    #[test]
    fn parquet_loads_like_csv_and_its_errors_name_the_row() {
        use polars::prelude::*;
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("runs.parquet");
        let mut df = DataFrame::new(
            3,
            vec![
                Column::new("run_id".into(), vec!["a", "a", "a"]),
                Column::new("t_s".into(), vec![0.0, 0.1, 0.2]),
                Column::new("psi_deg".into(), vec![0.0, 90.0, 180.0]),
                Column::new("tail_freq_hz".into(), vec![1.0, 1.0, 1.0]),
            ],
        )
        .unwrap();
        crate::report::table::write_parquet(&mut df, &p).unwrap();
        let ds = load(&p, false).unwrap();
        approx::assert_abs_diff_eq!(
            ds.runs[0].measured[&Channel::Psi][2],
            std::f64::consts::PI,
            epsilon = 1e-15
        );
        let mut bad = DataFrame::new(
            2,
            vec![
                Column::new("t_s".into(), vec![0.0, 0.1]),
                Column::new("u_m_s".into(), vec![Some(0.0), None]),
            ],
        )
        .unwrap();
        crate::report::table::write_parquet(&mut bad, &p).unwrap();
        let e = load(&p, false).unwrap_err().to_string();
        assert!(
            e.ends_with("row 2, column `u_m_s`: empty cell or NaN"),
            "{e}"
        );
    }

    #[test]
    fn drop_invalid_drops_and_counts() {
        let (_d, p) = write("runs.csv", "t_s,u_m_s\n0,0\n0.1,\n0.2,0.2\n");
        let ds = load(&p, true).unwrap();
        assert_eq!(ds.dropped, 1);
        assert_eq!(ds.runs[0].t_s, vec![0.0, 0.2]);
    }
}
