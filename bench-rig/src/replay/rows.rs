//! The recorded columns a replay feeds the controller, read strictly: a row with another
//! number of cells than the header, or a cell of `t_s`, `y_cm`, `yr_cm`, `dyr_cm_per_s` that is
//! not a number (the recorder writes `NaN`, `inf`, `-inf` for readings that were not finite:
//! those are numbers) or a `u_steps` that is not a whole number of steps, is an error naming
//! the file, the line and the column; never a NaN that would show up as a divergence.
//!
//! Only complete lines count (a row cut in the middle by a killed process is left out, as
//! [`readback`] does), the rows end at an end marker (recordings made before the sidecar), and
//! how the file ends is [`readback::check_bytes`]'s answer: complete, truncated, or damaged (a
//! sidecar or marker that disagrees with the rows, or lines after a marker: an error naming
//! its line). A UTF-8 byte-order
//! mark before the header is skipped.

use super::ReplayError;
use crate::recording::readback::{self, Ending, ReadbackError};
use crate::recording::END_MARKER;

/// The columns a replay needs, one value per complete data row, and how the file ends.
#[derive(Clone, Debug)]
pub struct Recorded {
    /// `t_s` \[s\].
    pub t_s: Vec<f64>,
    /// `y_cm`, the controlled reading (NaN where the recorder wrote `NaN`).
    pub y_cm: Vec<f64>,
    /// `yr_cm`, the reference.
    pub yr_cm: Vec<f64>,
    /// `dyr_cm_per_s`, its derivative.
    pub dyr_cm_per_s: Vec<f64>,
    /// `u_steps`, the command the run applied.
    pub u_steps: Vec<i64>,
    /// Complete (the sidecar or end marker agrees with the rows) or truncated (neither).
    pub ending: Ending,
}

/// The UTF-8 byte-order mark some editors put before the first byte.
pub const BOM: &[u8] = b"\xef\xbb\xbf";

const NEEDED: [&str; 5] = ["t_s", "y_cm", "yr_cm", "dyr_cm_per_s", "u_steps"];

/// Reads the recording's bytes with its end record (the sidecar, if there is one); `origin`
/// names it in errors (module doc).
pub fn read(
    bytes: &[u8],
    origin: &str,
    end: Option<&crate::recording::end::End>,
) -> Result<Recorded, ReplayError> {
    let bytes = bytes.strip_prefix(BOM).unwrap_or(bytes);
    let complete = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(i) => &bytes[..=i],
        None => &bytes[..0],
    };
    let text = std::str::from_utf8(complete).map_err(|e| {
        let line = 1 + complete[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        damaged(origin, line, format!("not UTF-8 ({e})"))
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| damaged(origin, 1, "no complete header line".into()))?
        .split(',')
        .collect();
    let at = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            ReplayError::Input(format!(
                "{origin}:1: no column `{name}` (the header has: {})",
                header.join(", ")
            ))
        })
    };
    let idx = [
        at(NEEDED[0])?,
        at(NEEDED[1])?,
        at(NEEDED[2])?,
        at(NEEDED[3])?,
        at(NEEDED[4])?,
    ];
    let mut r = Recorded {
        t_s: Vec::new(),
        y_cm: Vec::new(),
        yr_cm: Vec::new(),
        dyr_cm_per_s: Vec::new(),
        u_steps: Vec::new(),
        ending: Ending::Truncated {
            rows: 0,
            last_t_s: None,
            partial_line: false,
        },
    };
    for (i, line) in lines.enumerate() {
        if line.starts_with(END_MARKER) {
            break;
        }
        push_row(&mut r, line, i + 2, header.len(), &idx, origin)?;
    }
    r.ending = readback::check_bytes(bytes, origin, end).map_err(|e| match e {
        ReadbackError::Bad { line, detail, .. } => damaged(origin, line, detail),
        e => ReplayError::Input(e.to_string()),
    })?;
    Ok(r)
}

/// One data row's five cells into `r`; `n` is its 1-based line.
fn push_row(
    r: &mut Recorded,
    line: &str,
    n: usize,
    width: usize,
    idx: &[usize; 5],
    origin: &str,
) -> Result<(), ReplayError> {
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != width {
        return Err(ReplayError::Ragged {
            path: origin.into(),
            line: n,
            found: cells.len(),
            expected: width,
        });
    }
    let num = |k: usize| {
        let cell = cells[idx[k]];
        cell.trim().parse::<f64>().map_err(|_| ReplayError::Cell {
            path: origin.into(),
            line: n,
            column: NEEDED[k],
            found: cell.into(),
            expected: "a number",
        })
    };
    let (t, y, yr, dyr) = (num(0)?, num(1)?, num(2)?, num(3)?);
    let u_cell = cells[idx[4]];
    let u = u_cell
        .trim()
        .parse::<i64>()
        .map_err(|_| ReplayError::Cell {
            path: origin.into(),
            line: n,
            column: NEEDED[4],
            found: u_cell.into(),
            expected: "a whole number of steps",
        })?;
    r.t_s.push(t);
    r.y_cm.push(y);
    r.yr_cm.push(yr);
    r.dyr_cm_per_s.push(dyr);
    r.u_steps.push(u);
    Ok(())
}

fn damaged(origin: &str, line: usize, detail: String) -> ReplayError {
    ReplayError::Damaged {
        path: origin.into(),
        line,
        detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "t_s,seq,yr_cm,dyr_cm_per_s,y_cm,u_steps,health\n";

    #[test]
    fn nan_as_the_recorder_writes_it_is_a_reading_and_text_is_an_error_naming_line_and_column() {
        let ok = format!("{HEAD}0,0,33,0,NaN,100,ok\n0.1,1,33,0,33.1,101,ok\n");
        let r = read(ok.as_bytes(), "rec.csv", None).unwrap();
        assert!(r.y_cm[0].is_nan() && r.y_cm[1] == 33.1);
        assert_eq!(r.u_steps, vec![100, 101]);
        let bad = ok.replace("33.1", "abc");
        let e = read(bad.as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: column `y_cm`: `abc` is not a number"
        );
        let bad = ok.replace("101", "101.5");
        let e = read(bad.as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: column `u_steps`: `101.5` is not a whole number of steps"
        );
    }

    #[test]
    fn a_ragged_row_a_bom_and_a_cut_last_row() {
        let e = read(format!("{HEAD}0,0,33,0\n").as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(e.to_string(), "rec.csv:2: 4 cells, the header has 7");
        let text = format!("\u{feff}{HEAD}0,0,33,0,33,100,ok\n0.1,1,33");
        let r = read(text.as_bytes(), "rec.csv", None).unwrap();
        assert_eq!(r.t_s, vec![0.0]);
        assert!(matches!(
            r.ending,
            Ending::Truncated {
                rows: 1,
                partial_line: true,
                ..
            }
        ));
    }
}
