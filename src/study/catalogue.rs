//! Catalogue tables (`data/motors.csv`): one row per product, a `name` column, numeric
//! columns in SI units, and list cells separated by `;` (`gear_ratios = 5;11;20`).
//!
//! Every cell must be present: a missing value is an error naming the file, row and column,
//! never a silent default. A column whose name carries a unit (`resistance_ohm`, `mass_kg`:
//! [`crate::names::unit`]) holds a product's rated magnitudes: each of its cells (each element
//! of a list) must be a finite number ≥ 0, checked when the catalogue loads, so a negative
//! resistance or a word where a current belongs is refused before any design is built.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::LoadError;

/// A loaded catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct Catalogue {
    /// Where it came from.
    pub path: PathBuf,
    /// Header, in file order.
    pub columns: Vec<String>,
    /// Rows (cells as text, by column).
    pub rows: Vec<CatalogueRow>,
}

/// One catalogue row.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogueRow {
    /// 1-based line number in the file (for errors).
    pub line: usize,
    /// The `name` cell.
    pub name: String,
    cells: HashMap<String, String>,
}

impl Catalogue {
    /// Loads a catalogue and checks that every row has every cell.
    ///
    /// # Errors
    /// [`LoadError::Io`] or [`LoadError::Table`] naming the row and column.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let text = crate::error::read_text(path)?;
        Self::parse(path, &text)
    }

    /// Parses catalogue text (`path` names it in errors).
    ///
    /// # Errors
    /// As [`Catalogue::load`].
    pub fn parse(path: &Path, text: &str) -> Result<Self, LoadError> {
        let dialect = crate::csv::Dialect {
            quoted: true,
            ..crate::csv::Dialect::PLAIN
        };
        let table = crate::csv::parse(path, text, dialect)?;
        let err = |line: usize, column: &str, message: String| {
            crate::csv::error(path, line, column, message)
        };
        let columns = table.header;
        if !columns.iter().any(|c| c == "name") {
            return Err(err(
                table.header_line,
                "name",
                "the header has no `name` column".into(),
            ));
        }
        let mut rows = Vec::new();
        for crate::csv::Row { line, cells } in table.rows {
            if let Some((c, _)) = columns.iter().zip(&cells).find(|(_, v)| v.is_empty()) {
                return Err(err(line, c, "missing value".into()));
            }
            for (c, v) in columns.iter().zip(&cells) {
                if crate::names::unit(c).is_none_or(|u| u == "–") {
                    continue;
                }
                for part in v.split(';') {
                    let x = crate::csv::number(path, line, c, part.trim())?;
                    if x < 0.0 {
                        return Err(err(
                            line,
                            c,
                            format!("{x}: a rated magnitude in a column with a unit must be ≥ 0"),
                        ));
                    }
                }
            }
            let cells: HashMap<String, String> = columns.iter().cloned().zip(cells).collect();
            let name = cells["name"].clone();
            if rows.iter().any(|r: &CatalogueRow| r.name == name) {
                return Err(err(line, "name", format!("duplicate name `{name}`")));
            }
            rows.push(CatalogueRow { line, name, cells });
        }
        if rows.is_empty() {
            return Err(err(table.header_line, "", "no rows".into()));
        }
        Ok(Self {
            path: path.to_path_buf(),
            columns,
            rows,
        })
    }

    /// A numeric cell.
    ///
    /// # Errors
    /// An unknown column or a cell that is not a finite number.
    pub fn number(&self, row: &CatalogueRow, column: &str) -> Result<f64, LoadError> {
        let cell = self.cell(row, column)?;
        crate::csv::number(&self.path, row.line, column, cell)
    }

    /// A list cell of numbers separated by `;`.
    ///
    /// # Errors
    /// As [`Catalogue::number`], for any element.
    pub fn numbers(&self, row: &CatalogueRow, column: &str) -> Result<Vec<f64>, LoadError> {
        let cell = self.cell(row, column)?;
        cell.split(';')
            .map(|p| crate::csv::number(&self.path, row.line, column, p.trim()))
            .collect()
    }

    /// A text cell.
    ///
    /// # Errors
    /// An unknown column.
    pub fn cell<'r>(&self, row: &'r CatalogueRow, column: &str) -> Result<&'r str, LoadError> {
        row.cells.get(column).map(String::as_str).ok_or_else(|| {
            crate::csv::error(
                &self.path,
                row.line,
                column,
                format!("no such column (columns: {})", self.columns.join(", ")),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "name,kind,r_ohm,ratios,source\n\
                       A,motor,1.5,5;11,\"maker, datasheet\"\n\
                       B,servo_motor,3,200,x\n";

    #[test]
    fn parses_quoted_cells_and_lists() {
        let c = Catalogue::parse(Path::new("m.csv"), CSV).unwrap();
        assert_eq!(c.rows.len(), 2);
        assert_eq!(c.cell(&c.rows[0], "source").unwrap(), "maker, datasheet");
        assert_eq!(c.numbers(&c.rows[0], "ratios").unwrap(), vec![5.0, 11.0]);
        assert!(c.number(&c.rows[1], "kind").is_err());
    }

    #[test]
    fn a_negative_or_textual_rating_names_row_and_column() {
        let neg = "name,r_ohm\nA,1.5\nB,-3\n";
        let e = Catalogue::parse(Path::new("m.csv"), neg)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.csv") && e.contains("r_ohm") && e.contains("≥ 0"),
            "{e}"
        );
        let word = "name,r_ohm\nA,abc\n";
        let e = Catalogue::parse(Path::new("m.csv"), word)
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.csv") && e.contains("r_ohm"), "{e}");
    }

    #[test]
    fn a_missing_cell_names_row_and_column() {
        let bad = "name,kind,r_ohm\nA,motor,\n";
        let e = Catalogue::parse(Path::new("m.csv"), bad)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "m.csv: row 2, column `r_ohm`: missing value");
        let short = "name,kind,r_ohm\nA,motor\n";
        let e = Catalogue::parse(Path::new("m.csv"), short)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 2, column `r_ohm`"), "{e}");
    }
}
