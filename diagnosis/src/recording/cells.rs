//! The first pass over a recording's text: the header (a UTF-8 byte-order mark skipped, names
//! trimmed and unquoted), then every data row's mapped cells, converted to the model's units.
//! A row is a sample, or a gap: the documented gap marker (an empty cell, a non-finite
//! number), or, only with [`ReadOptions::gaps_allowed`], a row with another number of cells
//! than the header or a mapped cell that is not a number. Without it those are errors naming
//! the file, the line and the column.

use super::{unit_factor, ColumnMap, ReadOptions, RowCounts};
use crate::error::DiagnoseError;

/// The rows of a recording, flat: `values[r * width + c]` is mapped column `c` of row `r`.
#[derive(Clone, Debug, Default)]
pub struct RawRows {
    /// Converted values, `width` = the mapping's length per row (NaN in a gap row).
    pub values: Vec<f64>,
    /// 1-based line of each row.
    pub lines: Vec<usize>,
    /// Whether each row is a gap.
    pub gap: Vec<bool>,
    /// The unit factor of each mapped column (file unit to model unit).
    pub factors: Vec<f64>,
    /// What the rows were.
    pub counts: RowCounts,
}

/// Reads `text` (module doc); `path` names it in errors.
pub fn read(
    text: &str,
    path: &str,
    map: &[ColumnMap],
    units: &[&[(&str, f64)]],
    opts: ReadOptions,
) -> Result<RawRows, DiagnoseError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text.lines().enumerate();
    let header = lines
        .next()
        .ok_or_else(|| DiagnoseError::Recording {
            path: path.into(),
            line: 1,
            detail: "empty file".into(),
        })?
        .1;
    let names: Vec<&str> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"'))
        .collect();
    let mut idx = Vec::new();
    let mut raw = RawRows::default();
    for (m, table) in map.iter().zip(units) {
        idx.push(column_index(&names, m, path)?);
        raw.factors.push(unit_factor(&m.port, &m.unit, table)?);
    }
    for (ln, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        if line.starts_with('#') {
            raw.counts.comments += 1;
            continue;
        }
        raw.counts.rows += 1;
        let row = Row {
            path,
            line: ln + 1,
            cells: line.split(',').collect(),
        };
        push(&mut raw, &row, names.len(), &idx, map, opts)?;
    }
    Ok(raw)
}

/// One data row: its file, 1-based line and cells.
struct Row<'a> {
    path: &'a str,
    line: usize,
    cells: Vec<&'a str>,
}

impl Row<'_> {
    fn error(&self, detail: String) -> DiagnoseError {
        DiagnoseError::Recording {
            path: self.path.into(),
            line: self.line,
            detail,
        }
    }
}

const AS_GAP: &str = "--gaps-allowed counts such a row as a gap";

/// Appends `row` to `raw` as a sample or a gap, or refuses it (module doc).
fn push(
    raw: &mut RawRows,
    row: &Row<'_>,
    width: usize,
    idx: &[usize],
    map: &[ColumnMap],
    opts: ReadOptions,
) -> Result<(), DiagnoseError> {
    let start = raw.values.len();
    let gap = if row.cells.len() != width {
        if !opts.gaps_allowed {
            return Err(row.error(format!(
                "{} cells, the header has {width} ({AS_GAP})",
                row.cells.len()
            )));
        }
        raw.counts.gap_ragged += 1;
        raw.values.resize(start + map.len(), f64::NAN);
        true
    } else {
        let (mut marker, mut text) = (false, false);
        for ((&i, m), k) in idx.iter().zip(map).zip(&raw.factors) {
            let cell = row.cells[i].trim().trim_matches('"');
            let v = match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => v * k,
                Ok(_) => {
                    marker = true;
                    f64::NAN
                }
                Err(_) if cell.is_empty() => {
                    marker = true;
                    f64::NAN
                }
                Err(_) if opts.gaps_allowed => {
                    text = true;
                    f64::NAN
                }
                Err(_) => {
                    return Err(row.error(format!(
                        "column `{}` (port `{}`): `{cell}` is not a number (an empty cell or `nan` marks a gap; {AS_GAP})",
                        m.column, m.port
                    )))
                }
            };
            raw.values.push(v);
        }
        // a row is counted once, by its worst cell
        if text {
            raw.counts.gap_non_numeric += 1;
        } else if marker {
            raw.counts.gap_empty_or_non_finite += 1;
        }
        text || marker
    };
    raw.lines.push(row.line);
    raw.gap.push(gap);
    Ok(())
}

/// The header position of `m`'s column, or an error naming it and the header's columns.
fn column_index(names: &[&str], m: &ColumnMap, path: &str) -> Result<usize, DiagnoseError> {
    names.iter().position(|n| *n == m.column).ok_or_else(|| {
        DiagnoseError::Columns(format!(
            "column `{}` (for `{}`) not in {path}; it has: {}",
            m.column,
            m.port,
            names
                .iter()
                .filter(|n| !n.is_empty())
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::super::{parse_mapping, TIME_UNITS};
    use super::*;

    fn rows(text: &str, gaps_allowed: bool) -> Result<RawRows, DiagnoseError> {
        let m = parse_mapping("t=t[s],y=y[s]").unwrap();
        read(
            text,
            "rec.csv",
            &m,
            &[TIME_UNITS, TIME_UNITS],
            ReadOptions { gaps_allowed },
        )
    }

    #[test]
    fn text_and_ragged_rows_are_refused_by_line_and_column_unless_gaps_are_allowed() {
        let text = "t,y,note\n0,1,a\n1,abc,b\n2,3\n3,,c\n4,nan,d\n5,6,e\n";
        let e = rows(text, false).unwrap_err();
        assert!(
            e.to_string().starts_with(
                "recording rec.csv line 3: column `y` (port `y`): `abc` is not a number"
            ),
            "{e}"
        );
        let e = rows(&text.replace("abc", "2"), false).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("recording rec.csv line 4: 2 cells, the header has 3"),
            "{e}"
        );
        let r = rows(text, true).unwrap();
        assert_eq!(r.gap, vec![false, true, true, true, true, false]);
        assert_eq!(
            (
                r.counts.gap_non_numeric,
                r.counts.gap_ragged,
                r.counts.gap_empty_or_non_finite
            ),
            (1, 1, 2)
        );
    }

    #[test]
    fn a_byte_order_mark_and_quotes_are_not_part_of_the_names() {
        let r = rows("\u{feff}\"t\",y\n0,1\n", false).unwrap();
        assert_eq!(r.values, vec![0.0, 1.0]);
    }
}
