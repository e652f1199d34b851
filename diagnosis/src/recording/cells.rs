//! The first pass over a recording's text, through the `csv` crate (RFC 4180: a quoted cell
//! may hold a comma, a `""` or a line end; `\r\n` ends a line as `\n` does): the header (line
//! 1, a UTF-8 byte-order mark skipped, names trimmed and unquoted), then every data row's
//! mapped cells, converted to the model's units. Blank lines are skipped; lines starting with
//! `#` are comments, counted. A row is a sample, or a gap: the documented gap marker (an empty
//! cell, a non-finite number), or, only with [`ReadOptions::gaps_allowed`], a row with another
//! number of cells than the header or a mapped cell that is not a number. Without it those are
//! errors naming the file, the line and the column. A quoted cell that runs on over lines is
//! read only in a column not mapped and a row of the header's width; otherwise (an unbalanced
//! `"` swallowing the lines after it) it is an error even with `gaps_allowed`: which lines were
//! rows is lost.

use super::{unit_factor, ColumnMap, ReadOptions, RowCounts};
use crate::error::DiagnoseError;
use reports::lines::{self, Lines, Span};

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
    if text.is_empty() {
        return Err(DiagnoseError::Recording {
            path: path.into(),
            line: 1,
            detail: "empty file".into(),
        });
    }
    let (header, body) = lines::header(text);
    let names: Vec<&str> = header.iter().map(|s| s.trim().trim_matches('"')).collect();
    let mut idx = Vec::new();
    let mut raw = RawRows::default();
    for (m, table) in map.iter().zip(units) {
        idx.push(column_index(&names, m, path)?);
        raw.factors.push(unit_factor(&m.port, &m.unit, table)?);
    }
    let columns = Columns {
        width: names.len(),
        idx: &idx,
        map,
        opts,
    };
    read_rows(&mut raw, body, path, &columns)?;
    Ok(raw)
}

/// What a data row is read against: the header's width and the mapped columns.
struct Columns<'a> {
    width: usize,
    /// Header position of each mapped column.
    idx: &'a [usize],
    map: &'a [ColumnMap],
    opts: ReadOptions,
}

/// The data rows of `body`, the text after the header line (line 2 on), into `raw`.
fn read_rows(
    raw: &mut RawRows,
    body: &str,
    path: &str,
    columns: &Columns<'_>,
) -> Result<(), DiagnoseError> {
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(body.as_bytes());
    let mut lines = Lines::new(body, 2, Some(b'#'));
    let mut cells = csv::StringRecord::new();
    loop {
        match csv.read_record(&mut cells) {
            Ok(true) => {}
            Ok(false) => break,
            // a &str in memory read by a flexible reader: no I/O, UTF-8 or width error expected
            Err(e) => return Err(not_csv(path, lines.next_line(), &e)),
        }
        let span = lines.record(csv.position());
        if cells.len() == 1 && body[span.bytes.clone()].trim().is_empty() {
            continue;
        }
        raw.counts.rows += 1;
        let row = Row {
            path,
            line: span.first,
            cells: &cells,
        };
        row.refuse_run_on(&span, columns)?;
        push(raw, &row, columns)?;
    }
    lines.finish();
    raw.counts.comments = lines.comments();
    Ok(())
}

/// An error of the `csv` reader itself as a recording error at `line`.
fn not_csv(path: &str, line: usize, e: &csv::Error) -> DiagnoseError {
    DiagnoseError::Recording {
        path: path.into(),
        line,
        detail: format!("not CSV: {e}"),
    }
}

/// One data row: its file, 1-based line (where it begins) and cells.
struct Row<'a> {
    path: &'a str,
    line: usize,
    cells: &'a csv::StringRecord,
}

impl Row<'_> {
    fn error(&self, detail: String) -> DiagnoseError {
        DiagnoseError::Recording {
            path: self.path.into(),
            line: self.line,
            detail,
        }
    }

    /// An error when a quoted cell of the row runs on past its line (`span`) into a row of
    /// another width than the header or into a mapped column (module doc).
    fn refuse_run_on(&self, span: &Span, columns: &Columns<'_>) -> Result<(), DiagnoseError> {
        let mapped_holds_line_end = || {
            columns
                .idx
                .iter()
                .any(|&i| self.cells.get(i).is_some_and(|c| c.contains(['\n', '\r'])))
        };
        if span.last == span.first || self.cells.len() == columns.width && !mapped_holds_line_end()
        {
            return Ok(());
        }
        Err(self.error(format!(
            "a quoted cell runs on to line {} (an unbalanced `\"`?): {} cells, the header has {}; \
             the lines it swallowed cannot be read, not even as gaps",
            span.last,
            self.cells.len(),
            columns.width
        )))
    }
}

const AS_GAP: &str = "--gaps-allowed counts such a row as a gap";

/// Appends `row` to `raw` as a sample or a gap, or refuses it (module doc).
fn push(raw: &mut RawRows, row: &Row<'_>, columns: &Columns<'_>) -> Result<(), DiagnoseError> {
    let width = columns.width;
    let gap = if row.cells.len() != width {
        if !columns.opts.gaps_allowed {
            return Err(row.error(format!(
                "{} cells, the header has {width} ({AS_GAP})",
                row.cells.len()
            )));
        }
        raw.counts.gap_ragged += 1;
        raw.values
            .resize(raw.values.len() + columns.map.len(), f64::NAN);
        true
    } else {
        push_cells(raw, row, columns)?
    };
    raw.lines.push(row.line);
    raw.gap.push(gap);
    Ok(())
}

/// Appends the mapped cells of `row`, a row of the header's width, converted (NaN for a gap
/// marker, or text with `gaps_allowed`); whether the row is a gap, counted once, by its worst
/// cell.
fn push_cells(
    raw: &mut RawRows,
    row: &Row<'_>,
    columns: &Columns<'_>,
) -> Result<bool, DiagnoseError> {
    let (mut marker, mut text) = (false, false);
    for ((&i, m), k) in columns.idx.iter().zip(columns.map).zip(&raw.factors) {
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
            Err(_) if columns.opts.gaps_allowed => {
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
    if text {
        raw.counts.gap_non_numeric += 1;
    } else if marker {
        raw.counts.gap_empty_or_non_finite += 1;
    }
    Ok(text || marker)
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

    #[test]
    fn a_quoted_cell_holding_a_comma_is_read_as_one_cell() {
        let r = rows("t,note,y\n0,\"a, b\",1\n1,\"say \"\"hi\"\", c\",2\n", false).unwrap();
        assert_eq!(r.values, vec![0.0, 1.0, 1.0, 2.0]);
        assert_eq!(r.gap, vec![false, false]);
    }

    #[test]
    fn crlf_line_ends_read_like_lf_and_errors_name_the_same_lines() {
        let lf = "t,y\n0,1\n\n# note\n1,2\n2,abc\n";
        let crlf = lf.replace('\n', "\r\n");
        let (a, b) = (rows(lf, true).unwrap(), rows(&crlf, true).unwrap());
        assert_eq!(b.lines, vec![2, 5, 6]);
        assert_eq!((&a.lines, a.counts), (&b.lines, b.counts));
        assert_eq!(b.values[..4], [0.0, 1.0, 1.0, 2.0]);
        assert_eq!(b.counts.comments, 1);
        let e = rows(&crlf, false).unwrap_err().to_string();
        assert!(
            e.starts_with("recording rec.csv line 6: column `y` (port `y`): `abc` is not a number"),
            "{e}"
        );
    }

    #[test]
    fn a_quoted_header_name_is_matched() {
        let r = rows("\"t\",\"note, free\",\"y\"\n0,x,1\n", false).unwrap();
        assert_eq!(r.values, vec![0.0, 1.0]);
    }

    #[test]
    fn a_quoted_cell_over_lines_is_read_in_a_note_and_refused_in_a_number_or_a_ragged_row() {
        let r = rows("t,note,y\n0,\"two\nlines\",1\n1,n,2\n", false).unwrap();
        assert_eq!((r.values, r.lines), (vec![0.0, 1.0, 1.0, 2.0], vec![2, 4]));
        for (text, cells) in [
            ("t,note,y\n0,n,\"1\n1,n,2\n2,n,3\n", 3),
            ("t,note,y\n0,\"n,1\n1,n,2\n", 2),
        ] {
            let e = rows(text, true).unwrap_err().to_string();
            let line = text.lines().count();
            assert!(
                e.starts_with(&format!(
                    "recording rec.csv line 2: a quoted cell runs on to line {line} (an unbalanced `\"`?): {cells} cells, the header has 3"
                )),
                "{e}"
            );
        }
    }
}
