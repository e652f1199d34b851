//! Reads a recording CSV back as named columns of numbers (non-numeric cells become NaN, and a
//! column with text keeps its cells' text too). Lines starting with `#` (the end marker of
//! recordings made before the sidecar) are not data and are skipped.

use std::collections::HashMap;
use std::path::Path;

/// A recording as columns.
#[derive(Debug, Clone, Default)]
pub struct Columns {
    /// Column names from the header line, in file order.
    pub names: Vec<String>,
    /// One vector per column (same order as `names`), one value per data row; NaN for a cell
    /// that is not a number.
    pub data: Vec<Vec<f64>>,
    /// For a column with a cell that is not a number (`health`, a flags column), every cell's
    /// text; `None` for an all-numeric column.
    pub text: Vec<Option<Vec<String>>>,
    index: HashMap<String, usize>,
    /// Every cell's text as the file has it, per column, when read with
    /// [`Columns::parse_keeping_cells`] (empty otherwise).
    cells: Vec<CellText>,
}

/// One column's cells as text: one arena and each cell's end in it, so a writer can re-emit a
/// number exactly as the recording printed it instead of formatting it again.
#[derive(Debug, Clone, Default)]
struct CellText {
    arena: String,
    ends: Vec<usize>,
}

impl CellText {
    fn push(&mut self, cell: &str) {
        self.arena.push_str(cell);
        self.ends.push(self.arena.len());
    }

    fn get(&self, row: usize) -> Option<&str> {
        let end = *self.ends.get(row)?;
        let start = row.checked_sub(1).map_or(0, |r| self.ends[r]);
        self.arena.get(start..end)
    }
}

/// Appends one cell: its number (NaN for text), and its text once the column has had a cell
/// that is not a number (the column's earlier cells written out then).
fn push_cell(nums: &mut Vec<f64>, text: &mut Option<Vec<String>>, cell: &str) {
    let v = cell.parse::<f64>().ok();
    if v.is_none() && text.is_none() {
        *text = Some(nums.iter().map(|x| x.to_string()).collect());
    }
    if let Some(t) = text {
        t.push(cell.to_string());
    }
    nums.push(v.unwrap_or(f64::NAN));
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ColumnsError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The text has no header line.
    #[error("{path}: empty file, expected a header line")]
    Empty {
        /// The file (or the origin given to [`Columns::parse`]).
        path: String,
    },
    /// A data row has a different number of cells than the header.
    #[error("{path}:{line}: {found} cells, the header has {expected}")]
    Ragged {
        /// The file (or the origin given to [`Columns::parse`]).
        path: String,
        /// 1-based line number of the row.
        line: usize,
        /// Cells in that row.
        found: usize,
        /// Cells in the header.
        expected: usize,
    },
}

impl Columns {
    /// Parses CSV text (comma separated, one header line; RFC 4180 quoting, through the `csv`
    /// crate).
    pub fn parse(text: &str, origin: &str) -> Result<Columns, ColumnsError> {
        Self::parse_with(text, origin, false)
    }

    /// [`Columns::parse`], keeping every cell's text as the file has it too
    /// ([`Columns::cell_text`]): for a writer that re-emits the numbers (the MCAP's messages)
    /// without formatting each again, which was most of the MCAP's cost.
    pub fn parse_keeping_cells(text: &str, origin: &str) -> Result<Columns, ColumnsError> {
        Self::parse_with(text, origin, true)
    }

    /// The text of row `row`'s cell in column `column` (trimmed), when read with
    /// [`Columns::parse_keeping_cells`]; `None` otherwise or out of range.
    pub fn cell_text(&self, column: usize, row: usize) -> Option<&str> {
        self.cells.get(column)?.get(row)
    }

    fn parse_with(text: &str, origin: &str, keep_cells: bool) -> Result<Columns, ColumnsError> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let names: Vec<String> = match r.headers() {
            Ok(h) if !(h.is_empty() || h.len() == 1 && h[0].trim().is_empty()) => {
                h.iter().map(|s| s.trim().to_string()).collect()
            }
            _ => {
                return Err(ColumnsError::Empty {
                    path: origin.into(),
                })
            }
        };
        let mut data = vec![Vec::new(); names.len()];
        let mut text_cells: Vec<Option<Vec<String>>> = vec![None; names.len()];
        let mut cells = vec![CellText::default(); if keep_cells { names.len() } else { 0 }];
        let mut rec = csv::StringRecord::new();
        loop {
            match r.read_record(&mut rec) {
                Ok(false) => break,
                Ok(true) => {}
                // not UTF-8 or an I/O error: what was read is kept, as a truncated file would be
                Err(_) => break,
            }
            if rec.len() == 1 && rec[0].trim().is_empty() {
                continue;
            }
            if rec.len() != names.len() {
                return Err(ColumnsError::Ragged {
                    path: origin.into(),
                    line: rec.position().map(|p| p.line() as usize).unwrap_or(0),
                    found: rec.len(),
                    expected: names.len(),
                });
            }
            for (c, cell) in rec.iter().enumerate() {
                push_cell(&mut data[c], &mut text_cells[c], cell.trim());
                if let Some(kept) = cells.get_mut(c) {
                    kept.push(cell.trim());
                }
            }
        }
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        Ok(Columns {
            names,
            data,
            text: text_cells,
            index,
            cells,
        })
    }

    /// Reads a CSV file of at most [`intake::RECORDING`] bytes.
    pub fn read(path: &Path) -> Result<Columns, ColumnsError> {
        Self::read_with(path, &mut |_| {})
    }

    /// [`Columns::read`], reporting the read's progress (a long recording) to `progress`.
    pub fn read_with(
        path: &Path,
        progress: &mut dyn FnMut(intake::Progress),
    ) -> Result<Columns, ColumnsError> {
        let text =
            intake::read_to_string_with(path, intake::RECORDING, progress).map_err(|source| {
                ColumnsError::Io {
                    path: path.display().to_string(),
                    source,
                }
            })?;
        Self::parse(&text, &path.display().to_string())
    }

    /// [`Columns::read`] with every cell's text kept ([`Columns::parse_keeping_cells`]).
    pub fn read_keeping_cells(path: &Path) -> Result<Columns, ColumnsError> {
        let text = intake::read_to_string_with(path, intake::RECORDING, &mut |_| {}).map_err(
            |source| ColumnsError::Io {
                path: path.display().to_string(),
                source,
            },
        )?;
        Self::parse_keeping_cells(&text, &path.display().to_string())
    }

    /// The column called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.index.get(name).map(|&i| self.data[i].as_slice())
    }

    /// The text of the column called `name`, if it has a cell that is not a number.
    pub fn text(&self, name: &str) -> Option<&[String]> {
        self.index.get(name).and_then(|&i| self.text[i].as_deref())
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.first().map(|c| c.len()).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_columns_and_marks_text_as_nan() {
        let c = Columns::parse("t_s,y_cm,health\n0,1.5,ok\n0.1,2.5,ok\n", "x").unwrap();
        assert_eq!(c.rows(), 2);
        assert_eq!(c.get("y_cm").unwrap(), &[1.5, 2.5]);
        assert!(c.get("health").unwrap()[0].is_nan());
        assert_eq!(c.text("health").unwrap(), &["ok", "ok"]);
        assert!(
            c.text("y_cm").is_none(),
            "an all-numeric column keeps no text"
        );
        assert!(c.get("nope").is_none());
        let late = Columns::parse("t_s,health\n0,1\n0.1,non_finite:y\n", "x").unwrap();
        assert_eq!(late.text("health").unwrap(), &["1", "non_finite:y"]);
    }

    #[test]
    fn the_end_marker_is_not_a_row() {
        let c = Columns::parse("t_s,y_cm\n0,1.5\n# end rows=1 last_t_s=0 digest=0\n", "x").unwrap();
        assert_eq!(c.rows(), 1);
    }

    #[test]
    fn ragged_row_names_its_line() {
        let e = Columns::parse("a,b\n1,2\n3\n", "rec.csv").unwrap_err();
        assert_eq!(e.to_string(), "rec.csv:3: 1 cells, the header has 2");
    }
}
