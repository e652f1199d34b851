//! Recordings: CSV with a header row, a column mapping `port=column[unit],...` and unit
//! conversion to the model's units. A row with an empty or non-finite value in a mapped column
//! is a gap: the recording is split into segments there. Time that does not increase is an
//! error naming the line.

use crate::error::DiagnoseError;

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

/// Parse `t=t_s[s],u=u_steps[steps],y=probe_inlet_cm[cm]`.
pub fn parse_mapping(spec: &str) -> Result<Vec<ColumnMap>, DiagnoseError> {
    let mut out = Vec::new();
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
        out.push(ColumnMap {
            port: port.trim().into(),
            column: column.trim().into(),
            unit: unit.trim().into(),
        });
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

/// Mapped columns read from a CSV, converted, with segment starts.
#[derive(Clone, Debug)]
pub struct Table {
    /// One vector per mapped port, in mapping order (model units).
    pub columns: Vec<Vec<f64>>,
    /// Sample indices where a segment starts (after a gap); starts with 0.
    pub segment_starts: Vec<usize>,
}

/// Read the mapped columns of `text`. `units[i]` is the table for mapping entry `i`. When the
/// mapping has a `t` port, time must increase (else an error names the line); gaps split.
pub fn read_csv(
    text: &str,
    path: &str,
    map: &[ColumnMap],
    units: &[&[(&str, f64)]],
) -> Result<Table, DiagnoseError> {
    let mut lines = text.lines().enumerate();
    let header = lines
        .next()
        .ok_or_else(|| DiagnoseError::Recording {
            path: path.into(),
            line: 1,
            detail: "empty file".into(),
        })?
        .1;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let mut idx = Vec::new();
    let mut fac = Vec::new();
    for (m, table) in map.iter().zip(units) {
        let i = names.iter().position(|n| *n == m.column).ok_or_else(|| {
            DiagnoseError::Columns(format!(
                "column `{}` (for `{}`) not in {path}; it has: {}",
                m.column,
                m.port,
                names
                    .iter()
                    .filter(|n| !n.is_empty())
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        idx.push(i);
        fac.push(unit_factor(&m.port, &m.unit, table)?);
    }
    let t_col = map.iter().position(|m| m.port == "t");
    let mut cols = vec![Vec::new(); map.len()];
    let mut starts = vec![0usize];
    let mut gap = false;
    for (ln, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        let vals: Vec<Option<f64>> = idx
            .iter()
            .zip(&fac)
            .map(|(&i, &k)| {
                f.get(i)
                    .and_then(|s| s.trim().parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .map(|v| v * k)
            })
            .collect();
        if vals.iter().any(|v| v.is_none()) {
            gap = true;
            continue;
        }
        let vals: Vec<f64> = vals.into_iter().flatten().collect();
        if let Some(tc) = t_col {
            if let Some(&prev) = cols[tc].last() {
                if vals[tc] <= prev {
                    return Err(DiagnoseError::Recording {
                        path: path.into(),
                        line: ln + 1,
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
            c.push(v);
        }
    }
    if cols[0].is_empty() {
        return Err(DiagnoseError::NotEnoughData(format!(
            "{path}: no complete row for the mapped columns"
        )));
    }
    Ok(Table {
        columns: cols,
        segment_starts: starts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_split_and_backwards_time_is_named() {
        let m = parse_mapping("t=t[ms],y=y[s]").unwrap();
        let u: Vec<&[(&str, f64)]> = vec![TIME_UNITS, TIME_UNITS];
        let t = read_csv("t,y\n0,1\n1000,2\n2000,NaN\n3000,4\n", "x", &m, &u).unwrap();
        assert_eq!(t.columns[0], vec![0.0, 1.0, 3.0]);
        assert_eq!(t.segment_starts, vec![0, 2]);
        let e = read_csv("t,y\n0,1\n1000,2\n500,3\n", "x", &m, &u).unwrap_err();
        assert!(e.to_string().contains("line 4"), "{e}");
    }
}
