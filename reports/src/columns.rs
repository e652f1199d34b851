//! Reads a recording CSV back as named columns of numbers (non-numeric cells become NaN).
//! Lines starting with `#` (the recorder's end-of-run marker) are not data and are skipped.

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
    index: HashMap<String, usize>,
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
    /// Parses CSV text (comma separated, one header line).
    pub fn parse(text: &str, origin: &str) -> Result<Columns, ColumnsError> {
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| ColumnsError::Empty {
            path: origin.into(),
        })?;
        let names: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut data = vec![Vec::new(); names.len()];
        for (i, line) in lines.enumerate() {
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != names.len() {
                return Err(ColumnsError::Ragged {
                    path: origin.into(),
                    line: i + 2,
                    found: cells.len(),
                    expected: names.len(),
                });
            }
            for (c, v) in data.iter_mut().zip(cells) {
                c.push(v.trim().parse::<f64>().unwrap_or(f64::NAN));
            }
        }
        let index = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        Ok(Columns { names, data, index })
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

    /// The column called `name`, if any.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.index.get(name).map(|&i| self.data[i].as_slice())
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
        assert!(c.get("nope").is_none());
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
