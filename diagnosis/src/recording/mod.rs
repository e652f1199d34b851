//! Recordings: CSV with a header row, a column mapping `port=column[unit],...` and unit
//! conversion to the model's units.
//!
//! A row with an empty cell or a non-finite number (`nan`, `NaN`, `inf`) in a mapped column is
//! a gap: the recording is split into segments there. Anything else that is not a sample is
//! an error naming the file, the line and the column, unless [`ReadOptions::gaps_allowed`]
//! (`tidebench diagnose --gaps-allowed`) asks to count it as a gap: a row with another number
//! of cells than the header ([`cells`]), a cell in a mapped column that is not a number, and
//! an absurd reading, one that lies more than [`absurd::ABSURD_SPREADS`] times the spread of
//! 98 % of its channel from the channel's median ([`absurd`]). Time that does not increase is
//! an error naming the line. A UTF-8 byte-order mark before the header is skipped; lines
//! starting with `#` (a tidebench recording's end marker) are comments. [`Table::rows`] counts
//! what was read and why a row is a gap.

pub mod absurd;
pub mod cells;

use crate::error::DiagnoseError;
use serde::Serialize;

/// One mapped column.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnMap {
    /// Model port (`t`, `u`, or an output channel name).
    pub port: String,
    /// CSV column name.
    pub column: String,
    /// Unit as given.
    pub unit: String,
}

/// Parse `t=t_s[s],u=u_steps[steps],y=probe_inlet_cm[cm]`. A port given twice is an error
/// naming both entries.
pub fn parse_mapping(spec: &str) -> Result<Vec<ColumnMap>, DiagnoseError> {
    let mut out: Vec<ColumnMap> = Vec::new();
    for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (port, rest) = item
            .split_once('=')
            .ok_or_else(|| DiagnoseError::Columns(format!("`{item}` is not port=column[unit]")))?;
        let (column, unit) = match rest.split_once('[') {
            Some((c, u)) => (
                c,
                u.strip_suffix(']').ok_or_else(|| {
                    DiagnoseError::Columns(format!("`{item}`: unit must end with ]"))
                })?,
            ),
            None => return Err(DiagnoseError::Columns(format!("`{item}` has no [unit]"))),
        };
        let m = ColumnMap {
            port: port.trim().into(),
            column: column.trim().into(),
            unit: unit.trim().into(),
        };
        if let Some(first) = out.iter().find(|o| o.port == m.port) {
            return Err(DiagnoseError::Columns(format!(
                "port `{}` is mapped twice: `{}={}[{}]` and `{item}` (one column per port)",
                m.port, first.port, first.column, first.unit
            )));
        }
        out.push(m);
    }
    if out.is_empty() {
        return Err(DiagnoseError::Columns("empty mapping".into()));
    }
    Ok(out)
}

/// Factor converting `unit` to the model unit of `port`, from a table `(unit, factor)`.
pub fn unit_factor(port: &str, unit: &str, table: &[(&str, f64)]) -> Result<f64, DiagnoseError> {
    table
        .iter()
        .find(|(u, _)| *u == unit)
        .map(|(_, f)| *f)
        .ok_or_else(|| DiagnoseError::Unit {
            port: port.into(),
            unit: unit.into(),
            known: table.iter().map(|(u, _)| *u).collect::<Vec<_>>().join(", "),
        })
}

/// Time units.
pub const TIME_UNITS: &[(&str, f64)] = &[("s", 1.0), ("ms", 1e-3), ("min", 60.0)];

/// How rows that are not samples are read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Count a ragged row, a non-numeric cell in a mapped column or an absurd reading as a gap
    /// instead of refusing the recording (`--gaps-allowed`).
    pub gaps_allowed: bool,
}

/// What a recording's rows were (report.json's `recording_rows`, one per mapping).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RowCounts {
    /// Data rows (not the header, blank lines or `#` comments).
    pub rows: usize,
    /// Rows that became samples.
    pub samples: usize,
    /// Gaps: an empty cell or a non-finite number in a mapped column (the gap marker).
    pub gap_empty_or_non_finite: usize,
    /// Gaps counted with `gaps_allowed`: a mapped cell that is not a number.
    pub gap_non_numeric: usize,
    /// Gaps counted with `gaps_allowed`: another number of cells than the header.
    pub gap_ragged: usize,
    /// Gaps counted with `gaps_allowed`: an absurd reading ([`absurd`]).
    pub gap_absurd: usize,
    /// Lines starting with `#`.
    pub comments: usize,
}

impl RowCounts {
    /// Rows that were damaged (not the gap marker) and counted as gaps.
    pub fn damaged(&self) -> usize {
        self.gap_non_numeric + self.gap_ragged + self.gap_absurd
    }
}

/// Mapped columns read from a CSV, converted, with segment starts.
#[derive(Clone, Debug)]
pub struct Table {
    /// One vector per mapped port, in mapping order (model units).
    pub columns: Vec<Vec<f64>>,
    /// Sample indices where a segment starts (after a gap); starts with 0.
    pub segment_starts: Vec<usize>,
    /// What the rows were.
    pub rows: RowCounts,
}

/// Read the mapped columns of `text` (module doc). `units[i]` is the table for mapping entry
/// `i`. When the mapping has a `t` port, time must increase (else an error names the line).
pub fn read_csv(
    text: &str,
    path: &str,
    map: &[ColumnMap],
    units: &[&[(&str, f64)]],
    opts: ReadOptions,
) -> Result<Table, DiagnoseError> {
    let mut raw = cells::read(text, path, map, units, opts)?;
    absurd::refuse(&mut raw, path, map, opts)?;
    let t_col = map.iter().position(|m| m.port == "t");
    let width = map.len();
    let mut cols = vec![Vec::new(); width];
    let mut starts = vec![0usize];
    let mut gap = false;
    for (r, vals) in raw.values.chunks(width).enumerate() {
        if raw.gap[r] {
            gap = true;
            continue;
        }
        if let Some(tc) = t_col {
            if let Some(&prev) = cols[tc].last() {
                if vals[tc] <= prev {
                    return Err(DiagnoseError::Recording {
                        path: path.into(),
                        line: raw.lines[r],
                        detail: format!(
                            "time {} s does not increase (previous {prev} s)",
                            vals[tc]
                        ),
                    });
                }
            }
        }
        if gap && !cols[0].is_empty() {
            starts.push(cols[0].len());
        }
        gap = false;
        for (c, v) in cols.iter_mut().zip(vals) {
            c.push(*v);
        }
    }
    if cols[0].is_empty() {
        return Err(DiagnoseError::NotEnoughData(format!(
            "{path}: no complete row for the mapped columns"
        )));
    }
    raw.counts.samples = cols[0].len();
    Ok(Table {
        columns: cols,
        segment_starts: starts,
        rows: raw.counts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_split_and_backwards_time_is_named() {
        let m = parse_mapping("t=t[ms],y=y[s]").unwrap();
        let u: Vec<&[(&str, f64)]> = vec![TIME_UNITS, TIME_UNITS];
        let o = ReadOptions::default();
        let t = read_csv("t,y\n0,1\n1000,2\n2000,NaN\n3000,4\n", "x", &m, &u, o).unwrap();
        assert_eq!(t.columns[0], vec![0.0, 1.0, 3.0]);
        assert_eq!(t.segment_starts, vec![0, 2]);
        assert_eq!(t.rows.gap_empty_or_non_finite, 1);
        let e = read_csv("t,y\n0,1\n1000,2\n500,3\n", "x", &m, &u, o).unwrap_err();
        assert!(e.to_string().contains("line 4"), "{e}");
    }

    #[test]
    fn a_port_mapped_twice_is_named_as_duplicate() {
        let e = parse_mapping("t=t_s[s],u=a[V],u=b[V]").unwrap_err();
        assert_eq!(
            e.to_string(),
            "column mapping: port `u` is mapped twice: `u=a[V]` and `u=b[V]` (one column per port)"
        );
    }
}
