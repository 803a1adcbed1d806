//! The one CSV reading path of the crate's tables (tank-test data, the motor catalogue, the
//! propeller tables): a header line and rows of cells, split on commas (with RFC 4180 quoting
//! where the table asks for it) and trimmed.
//!
//! **Numbering.** A row is named by its 1-based line number in the file: the header is the
//! first line that is neither blank nor a comment (line 1 when nothing precedes it), and blank
//! lines and `#` comment lines are skipped but counted. Every error is one
//! [`LoadError::Table`] line naming the file, the line, the column and the offending value.
//!
//! This module is at the bottom layer: it imports nothing but [`crate::error`].

use std::path::Path;

use crate::error::{shown, LoadError};

/// How a table is split.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dialect {
    /// Whether cells may be quoted (`"maker, datasheet"`, `""` for a quote); otherwise a quote
    /// is an ordinary character.
    pub quoted: bool,
    /// Whether header names are lower-cased (column names are then case-insensitive).
    pub lowercase_header: bool,
    /// Most data rows the file may hold; one more is an error at its line.
    pub max_rows: usize,
}

impl Dialect {
    /// Unquoted cells, header as written, no row limit.
    pub const PLAIN: Self = Self {
        quoted: false,
        lowercase_header: false,
        max_rows: usize::MAX,
    };
}

/// One data row of a table.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// The row's 1-based line number in the file.
    pub line: usize,
    /// Its cells, trimmed, as many as the header has columns.
    pub cells: Vec<String>,
}

/// A table as read: the header and the data rows, every cell as text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    /// The column names, trimmed, in file order.
    pub header: Vec<String>,
    /// The header's 1-based line number in the file.
    pub header_line: usize,
    /// The data rows in file order.
    pub rows: Vec<Row>,
}

/// The error of a table cell: the file, the 1-based line, the column and the message (which
/// quotes the value).
#[must_use]
pub fn error(path: &Path, line: usize, column: &str, message: impl Into<String>) -> LoadError {
    LoadError::Table {
        path: path.to_path_buf(),
        row: line,
        column: column.to_string(),
        message: message.into(),
    }
}

/// The error of a cell whose text is not a finite number, quoting the text.
#[must_use]
pub fn not_a_number(path: &Path, line: usize, column: &str, cell: &str) -> LoadError {
    error(
        path,
        line,
        column,
        format!("`{}` is not a number", shown(cell)),
    )
}

/// Parses a finite number, or fails naming the file, line, column and the text.
///
/// # Errors
/// [`not_a_number`] for a cell that does not parse or is not finite (NaN, infinity).
pub fn number(path: &Path, line: usize, column: &str, cell: &str) -> Result<f64, LoadError> {
    cell.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| not_a_number(path, line, column, cell))
}

/// Splits one record on commas, honouring RFC 4180 quotes when `quoted`; cells are trimmed.
fn split(line: &str, quoted: bool) -> Result<Vec<String>, String> {
    if !quoted {
        return Ok(line.split(',').map(|c| c.trim().to_string()).collect());
    }
    let mut out = Vec::new();
    let mut cell = String::new();
    let mut chars = line.chars().peekable();
    let mut inside = false;
    while let Some(c) = chars.next() {
        match (inside, c) {
            (true, '"') if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            (true, '"') => inside = false,
            (false, '"') if cell.is_empty() => inside = true,
            (false, ',') => out.push(std::mem::take(&mut cell)),
            (_, c) => cell.push(c),
        }
    }
    if inside {
        return Err("unterminated quoted cell".into());
    }
    out.push(cell);
    Ok(out.into_iter().map(|c| c.trim().to_string()).collect())
}

/// Reads CSV text (`path` names it in errors; a leading byte-order mark is dropped): the
/// header, then every data row with exactly as many cells as the header.
///
/// # Errors
/// [`LoadError::Table`] for an empty file, an unterminated quote, a row with another number
/// of cells than the header (naming the first missing column, or the last when there are too
/// many), or more rows than [`Dialect::max_rows`].
pub fn parse(path: &Path, text: &str, dialect: Dialect) -> Result<Table, LoadError> {
    let text = crate::error::without_bom(text);
    let mut lines = text.lines().enumerate().filter_map(|(i, l)| {
        let t = l.trim();
        (!t.is_empty() && !t.starts_with('#')).then_some((i + 1, l))
    });
    let (header_line, head) = lines
        .next()
        .ok_or_else(|| error(path, 1, "", "empty file: no header line"))?;
    let mut header = split(head, dialect.quoted).map_err(|m| error(path, header_line, "", m))?;
    if dialect.lowercase_header {
        header = header.iter().map(|h| h.to_ascii_lowercase()).collect();
    }
    let mut rows = Vec::new();
    for (line, l) in lines {
        if rows.len() >= dialect.max_rows {
            return Err(error(
                path,
                line,
                "",
                format!(
                    "more than {} rows: the file is limited to that many",
                    dialect.max_rows
                ),
            ));
        }
        let cells = split(l, dialect.quoted).map_err(|m| error(path, line, "", m))?;
        if cells.len() != header.len() {
            let column = header
                .get(cells.len().min(header.len() - 1))
                .map_or("", String::as_str);
            return Err(error(
                path,
                line,
                column,
                format!(
                    "{} cells, the header has {}: `{}`",
                    cells.len(),
                    header.len(),
                    shown(l.trim())
                ),
            ));
        }
        rows.push(Row { line, cells });
    }
    Ok(Table {
        header,
        header_line,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_named_by_their_line_with_comments_and_blanks_counted() {
        let t = parse(
            Path::new("t.csv"),
            "# a comment\n\nA, b\n1,2\n\n  # another\n3 , 4\n",
            Dialect {
                lowercase_header: true,
                ..Dialect::PLAIN
            },
        )
        .unwrap();
        assert_eq!(
            (t.header_line, t.header.clone()),
            (3, vec!["a".into(), "b".into()])
        );
        let lines: Vec<usize> = t.rows.iter().map(|r| r.line).collect();
        assert_eq!(lines, vec![4, 7]);
        assert_eq!(t.rows[1].cells, vec!["3", "4"]);
    }

    #[test]
    fn errors_name_file_line_column_and_value() {
        let p = Path::new("t.csv");
        let e = parse(p, "a,b,c\n1,2,3\n1,2\n", Dialect::PLAIN).unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: row 3, column `c`: 2 cells, the header has 3: `1,2`"
        );
        let e = parse(
            p,
            "a,b\n\"x,1\n",
            Dialect {
                quoted: true,
                ..Dialect::PLAIN
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: row 2, column ``: unterminated quoted cell"
        );
        let e = parse(
            p,
            "a\n1\n2\n",
            Dialect {
                max_rows: 1,
                ..Dialect::PLAIN
            },
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("t.csv: row 3, "), "{e}");
        assert_eq!(
            number(p, 4, "a", "NaN").unwrap_err().to_string(),
            "t.csv: row 4, column `a`: `NaN` is not a number"
        );
        let e = parse(p, "\u{feff}\n# only a comment\n", Dialect::PLAIN).unwrap_err();
        assert!(
            e.to_string().contains("row 1") && e.to_string().contains("empty"),
            "{e}"
        );
    }

    #[test]
    fn quoted_cells_keep_commas_and_quotes() {
        let t = parse(
            Path::new("t.csv"),
            "name,source\nA,\"maker, \"\"datasheet\"\"\"\n",
            Dialect {
                quoted: true,
                ..Dialect::PLAIN
            },
        )
        .unwrap();
        assert_eq!(t.rows[0].cells[1], "maker, \"datasheet\"");
    }
}
