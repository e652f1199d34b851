//! The recorded columns a replay feeds the controller, read strictly: a row with another
//! number of cells than the header (a blank line is a row of one empty cell), or a cell of
//! `t_s`, `y_cm`, `yr_cm`, `dyr_cm_per_s` that is not a number (the recorder writes `NaN`,
//! `inf`, `-inf` for readings that were not finite: those are numbers) or a `u_steps` that is
//! not a whole number of steps, is an error naming the file, the line and the column; never a
//! NaN that would show up as a divergence.
//!
//! Rows are split by the `csv` crate (RFC 4180: a quoted cell or header name may hold a
//! comma; `\r\n` ends a line as `\n` does), the header being line 1 whatever it holds; a
//! quoted cell that runs on past its line is damage (the recorder writes one row per line).
//! Only complete lines count (a row cut in the middle by a killed process is left out, as
//! [`readback`] does), the rows end at an end marker (recordings made before the sidecar), and
//! how the file ends is [`readback::check_bytes`]'s answer: complete, truncated, or damaged (a
//! sidecar or marker that disagrees with the rows, or lines after a marker: an error naming
//! its line). That check reads the recorder's bytes line by line, so it still counts a quoted
//! comma as a cell boundary. A UTF-8 byte-order mark before the header is skipped.

use super::ReplayError;
use crate::recording::readback::{self, Ending, ReadbackError};
use crate::recording::END_MARKER;
use reports::lines::{self, Lines};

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
    let mut r = columns(text, origin)?;
    r.ending = readback::check_bytes(bytes, origin, end).map_err(|e| match e {
        ReadbackError::Bad { line, detail, .. } => damaged(origin, line, detail),
        e => ReplayError::Input(e.to_string()),
    })?;
    Ok(r)
}

/// The five columns of `text`, the recording's complete lines, up to an end marker; the
/// ending is left truncated after no row, for [`read`] to ask [`readback`].
fn columns(text: &str, origin: &str) -> Result<Recorded, ReplayError> {
    if text.is_empty() {
        return Err(damaged(origin, 1, "no complete header line".into()));
    }
    let (header, body) = lines::header(text);
    let header: Vec<&str> = header.iter().collect();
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
    read_rows(&mut r, body, origin, header.len(), &idx)?;
    Ok(r)
}

/// The data rows of `body`, the text after the header line (line 2 on), into `r`, up to an
/// end marker; `width` is the header's, `idx` where the [`NEEDED`] columns are in it.
fn read_rows(
    r: &mut Recorded,
    body: &str,
    origin: &str,
    width: usize,
    idx: &[usize; 5],
) -> Result<(), ReplayError> {
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(body.as_bytes());
    let mut lines = Lines::new(body, 2, None);
    let mut cells = csv::StringRecord::new();
    let blank = |line| ReplayError::Ragged {
        path: origin.into(),
        line,
        found: 1,
        expected: width,
    };
    loop {
        match csv.read_record(&mut cells) {
            Ok(true) => {}
            Ok(false) => break,
            // a &str in memory read by a flexible reader: no I/O, UTF-8 or width error expected
            Err(e) => return Err(damaged(origin, lines.next_line(), format!("not CSV: {e}"))),
        }
        let span = lines.record(csv.position());
        if let Some(line) = span.skipped {
            return Err(blank(line));
        }
        if body.as_bytes()[span.bytes.start..].starts_with(END_MARKER.as_bytes()) {
            return Ok(());
        }
        if span.last > span.first {
            let detail = format!(
                "a quoted cell runs on to line {} (an unbalanced `\"`? the recorder writes one row per line)",
                span.last
            );
            return Err(damaged(origin, span.first, detail));
        }
        push_row(r, &cells, span.first, width, idx, origin)?;
    }
    lines.finish().map_or(Ok(()), |line| Err(blank(line)))
}

/// One data row's five cells into `r`; `n` is its 1-based line.
fn push_row(
    r: &mut Recorded,
    cells: &csv::StringRecord,
    n: usize,
    width: usize,
    idx: &[usize; 5],
    origin: &str,
) -> Result<(), ReplayError> {
    if cells.len() != width {
        return Err(ReplayError::Ragged {
            path: origin.into(),
            line: n,
            found: cells.len(),
            expected: width,
        });
    }
    let num = |k: usize| {
        let cell = &cells[idx[k]];
        cell.trim().parse::<f64>().map_err(|_| ReplayError::Cell {
            path: origin.into(),
            line: n,
            column: NEEDED[k],
            found: cell.into(),
            expected: "a number",
        })
    };
    let (t, y, yr, dyr) = (num(0)?, num(1)?, num(2)?, num(3)?);
    let u_cell = &cells[idx[4]];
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

    const ROW: &str = "0,0,33,0,33,100,ok\n";

    #[test]
    fn a_quoted_cell_holding_a_comma_is_read_as_one_cell() {
        // the row reader alone: readback, which decides the ending, counts the comma (module doc)
        let text = format!("{HEAD}0,0,33,0,33.5,100,\"late, ok\"\n0.1,1,\"33.0\",0,33.6,101,ok\n");
        let r = columns(&text, "rec.csv").unwrap();
        assert_eq!((r.y_cm, r.u_steps), (vec![33.5, 33.6], vec![100, 101]));
        let e = columns(&text.replace("33.0", "33,0"), "rec.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: column `yr_cm`: `33,0` is not a number"
        );
    }

    #[test]
    fn crlf_line_ends_read_like_lf_and_errors_name_the_same_lines() {
        let head = "t_s,y_cm,yr_cm,dyr_cm_per_s,u_steps\n";
        let lf = format!("{head}0,33.5,33,0,100\n0.1,33.6,33,0,101\n");
        let crlf = lf.replace('\n', "\r\n");
        let (a, b) = (
            read(lf.as_bytes(), "rec.csv", None),
            read(crlf.as_bytes(), "rec.csv", None),
        );
        let (a, b) = (a.unwrap(), b.unwrap());
        assert_eq!((&b.y_cm, &b.u_steps), (&vec![33.5, 33.6], &vec![100, 101]));
        assert_eq!((a.t_s, a.u_steps), (b.t_s, b.u_steps));
        assert!(
            matches!(b.ending, Ending::Truncated { rows: 2, .. }),
            "{}",
            b.ending
        );
        let e = read(crlf.replace("101", "101.5").as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: column `u_steps`: `101.5` is not a whole number of steps"
        );
        let e = read(
            crlf.replace("\r\n0.1", "\r\n\r\n0.1").as_bytes(),
            "rec.csv",
            None,
        );
        assert_eq!(
            e.unwrap_err().to_string(),
            "rec.csv:3: 1 cells, the header has 5"
        );
    }

    #[test]
    fn a_quoted_header_name_is_matched() {
        let text = format!("{}{ROW}", HEAD.replace("y_cm", "\"y_cm\""));
        let r = read(text.as_bytes(), "rec.csv", None).unwrap();
        assert_eq!((r.y_cm, r.u_steps), (vec![33.0], vec![100]));
    }

    #[test]
    fn a_blank_line_is_a_one_cell_row_and_rows_end_at_the_end_marker_not_at_another_hash_line() {
        for (text, line) in [
            (format!("{HEAD}{ROW}\n{ROW}"), 3),
            (format!("{HEAD}{ROW}{ROW}\n"), 4),
            (format!("{HEAD}{ROW}# a note\n{ROW}"), 3),
        ] {
            let e = read(text.as_bytes(), "rec.csv", None).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("rec.csv:{line}: 1 cells, the header has 7")
            );
        }
        let marked = format!("{HEAD}{ROW}# end rows=1 x\n\"\n");
        let e = read(marked.as_bytes(), "rec.csv", None).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("rec.csv:3: damaged recording: an end marker in the middle"),
            "{e}"
        );
    }

    #[test]
    fn a_quoted_cell_running_on_past_its_line_is_damage_named_by_the_line_it_starts() {
        let text = format!("{HEAD}{ROW}0.1,1,33,0,33,101,\"ok\n{ROW}{ROW}");
        let e = read(text.as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: damaged recording: a quoted cell runs on to line 5 (an unbalanced `\"`? the recorder writes one row per line)"
        );
    }
}
