//! Reading a recording back to tell a complete run from one that was cut short.
//!
//! A recording that [`super::Recorder::finish`] closed has its end record in a sidecar
//! ([`super::end`]: rows, last `t_s`, digest); one made before the sidecar ends with the marker
//! line `# end rows=<n> last_t_s=<t> digest=<hex>` instead. [`check`] reads a file, checks that
//! every complete data row has as many cells as the header and a numeric `t_s`, and reports
//! either [`Ending::Complete`] (the sidecar or the marker agrees with the rows) or
//! [`Ending::Truncated`] (neither: a killed process or a failed disk), with the last row that
//! made it and whether a partial line follows it.
//!
//! Hand-written rather than read through the `csv` crate, on purpose: the row count and the
//! FNV-1a digest it checks are the recorder's, of the bytes of each `\n`-ended line it wrote
//! (one row per line, never a quoted cell), so the check walks those raw lines, the partial one
//! after the last `\n` and the marker line included. A CSV parser gives unquoted cells, not
//! the bytes; it would join lines at a stray `"`, end one at a lone `\r`, or skip the marker as
//! a comment, and so count other rows than the recorder wrote and hide the damage this check is
//! there to find. A quoted comma therefore counts as a cell boundary here.

use super::end::End;
use super::{END_MARKER, FNV_OFFSET, FNV_PRIME};
use std::path::Path;

/// How a recording ends.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// The run finished: the sidecar (or the marker) is there and agrees with the rows.
    Complete {
        /// Data rows, as the marker says and the file has.
        rows: u64,
        /// `t_s` of the last data row \[s\] (None: no row).
        last_t_s: Option<f64>,
        /// The sidecar's (or the marker's) digest (16 hex digits), equal to the rows' FNV-1a.
        digest: String,
    },
    /// No sidecar and no end marker: the recording stops after `rows` complete rows (the last at `last_t_s`);
    /// `partial_line` is a half-written row after them (ignored).
    Truncated {
        /// Complete data rows.
        rows: u64,
        /// `t_s` of the last complete row \[s\] (None: not even one).
        last_t_s: Option<f64>,
        /// Bytes follow the last newline (a row cut in the middle).
        partial_line: bool,
    },
}

impl std::fmt::Display for Ending {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = |t: &Option<f64>| match t {
            Some(t) => format!("t={t} s"),
            None => "no row".to_string(),
        };
        match self {
            Ending::Complete {
                rows,
                last_t_s,
                digest,
            } => write!(
                f,
                "complete: {rows} rows, last at {}, digest {digest}",
                t(last_t_s)
            ),
            Ending::Truncated {
                rows,
                last_t_s,
                partial_line,
            } => write!(
                f,
                "truncated after row {rows} at {} (no end record{})",
                t(last_t_s),
                if *partial_line {
                    "; a partial row after it is ignored"
                } else {
                    ""
                }
            ),
        }
    }
}

/// Why a recording cannot be read back.
#[derive(Debug, thiserror::Error)]
pub enum ReadbackError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The recording.
        path: String,
        /// Why it could not be read.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a recording, or not a consistent one: no header starting with `t_s`,
    /// a complete row with another number of cells than the header or a non-numeric `t_s`,
    /// an end marker whose row count or digest disagrees with the rows, or lines after it.
    #[error("{path}:{line}: {detail}")]
    Bad {
        /// The recording (or the `origin` given to [`check_bytes`]).
        path: String,
        /// 1-based line of the problem (0: the file as a whole, e.g. not UTF-8).
        line: usize,
        /// What is wrong.
        detail: String,
    },
}

/// Reads the recording at `path` and its sidecar, and says how it ends; see the module doc.
pub fn check(path: &Path) -> Result<Ending, ReadbackError> {
    let bytes = intake::read(path, intake::RECORDING).map_err(|source| ReadbackError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let end = sidecar(path)?;
    check_bytes(&bytes, &path.display().to_string(), end.as_ref())
}

/// The sidecar of the recording at `path` ([`super::end::read`]), a bad one as
/// [`ReadbackError::Bad`] naming the sidecar.
pub fn sidecar(path: &Path) -> Result<Option<End>, ReadbackError> {
    super::end::read(path).map_err(|detail| ReadbackError::Bad {
        path: super::end::end_path(path).display().to_string(),
        line: 0,
        detail,
    })
}

/// [`check`] on bytes already read, with their end record if there is one; `origin` names them
/// in errors.
pub fn check_bytes(bytes: &[u8], origin: &str, end: Option<&End>) -> Result<Ending, ReadbackError> {
    let bad = |line: usize, detail: String| ReadbackError::Bad {
        path: origin.to_string(),
        line,
        detail,
    };
    // A UTF-8 byte-order mark before the header is not part of it.
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    // Only complete lines (ending in '\n') count; what follows the last newline is partial.
    let (complete, partial) = match bytes.iter().rposition(|&b| b == b'\n') {
        Some(i) => (&bytes[..=i], &bytes[i + 1..]),
        None => (&bytes[..0], bytes),
    };
    let text = std::str::from_utf8(complete).map_err(|e| bad(0, format!("not UTF-8: {e}")))?;
    let mut lines = text.split_inclusive('\n');
    let Some(header) = lines.next() else {
        return Err(bad(1, "no complete header line".into()));
    };
    let width = header.trim_end().split(',').count();
    if !header.starts_with("t_s,") {
        return Err(bad(1, "the header does not start with `t_s`".into()));
    }
    let mut rows = 0u64;
    let mut last_t_s = None;
    let mut digest = FNV_OFFSET;
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        if let Some(rest) = line.strip_prefix(END_MARKER) {
            let after = text.lines().count() - n + usize::from(!partial.is_empty());
            if after > 0 {
                return Err(bad(
                    n,
                    format!("an end marker in the middle: {after} lines follow it (a recording ends at its marker)"),
                ));
            }
            let field = |k: &str| {
                rest.split_whitespace()
                    .find_map(|kv| kv.strip_prefix(k).and_then(|v| v.strip_prefix('=')))
            };
            let said: u64 = field("rows")
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(n, "end marker without rows=".into()))?;
            let said_digest = field("digest")
                .ok_or_else(|| bad(n, "end marker without digest=".into()))?
                .to_string();
            if said != rows {
                return Err(bad(
                    n,
                    format!("end marker says {said} rows, the file has {rows}"),
                ));
            }
            if said_digest != format!("{digest:016x}") {
                return Err(bad(
                    n,
                    format!("end marker digest {said_digest}, the rows give {digest:016x}"),
                ));
            }
            return Ok(Ending::Complete {
                rows,
                last_t_s,
                digest: said_digest,
            });
        }
        let cells: Vec<&str> = line.trim_end().split(',').collect();
        if cells.len() != width {
            return Err(bad(
                n,
                format!("{} cells, the header has {width}", cells.len()),
            ));
        }
        let t: f64 = cells[0]
            .parse()
            .map_err(|_| bad(n, format!("t_s `{}` is not a number", cells[0])))?;
        for b in line.as_bytes() {
            digest ^= *b as u64;
            digest = digest.wrapping_mul(FNV_PRIME);
        }
        rows += 1;
        last_t_s = Some(t);
    }
    let Some(e) = end else {
        return Ok(Ending::Truncated {
            rows,
            last_t_s,
            partial_line: !partial.is_empty(),
        });
    };
    let digest = format!("{digest:016x}");
    let last = text.lines().count() + 1;
    if !partial.is_empty() || e.rows != rows || e.digest != digest {
        return Err(bad(
            last,
            format!(
                "the end record says {} rows with digest {}, the file has {rows} rows with digest {digest}{}",
                e.rows,
                e.digest,
                if partial.is_empty() { "" } else { " and a partial line" }
            ),
        ));
    }
    Ok(Ending::Complete {
        rows,
        last_t_s,
        digest,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fnv(s: &str) -> String {
        let mut d = FNV_OFFSET;
        for b in s.as_bytes() {
            d ^= *b as u64;
            d = d.wrapping_mul(FNV_PRIME);
        }
        format!("{d:016x}")
    }

    #[test]
    fn a_marked_recording_is_complete_and_its_digest_is_checked() {
        let rows = "0,0\n0.1,1\n";
        let good = format!(
            "t_s,seq\n{rows}# end rows=2 last_t_s=0.1 digest={}\n",
            fnv(rows)
        );
        assert_eq!(
            check_bytes(good.as_bytes(), "r", None).unwrap(),
            Ending::Complete {
                rows: 2,
                last_t_s: Some(0.1),
                digest: fnv(rows)
            }
        );
        let tampered = good.replace("0.1,1", "0.1,2");
        let e = check_bytes(tampered.as_bytes(), "r", None).unwrap_err();
        assert!(e.to_string().contains("digest"), "{e}");
        let short = format!(
            "t_s,seq\n0,0\n# end rows=2 last_t_s=0.1 digest={}\n",
            fnv(rows)
        );
        assert!(check_bytes(short.as_bytes(), "r", None).is_err());
    }

    #[test]
    fn a_recording_with_its_sidecar_is_complete_and_a_sidecar_that_disagrees_is_an_error() {
        let rows = "0,0\n0.1,1\n";
        let csv = format!("t_s,seq\n{rows}");
        let end = End {
            recording: "r.csv".into(),
            rows: 2,
            last_t_s: Some(0.1),
            digest: fnv(rows),
        };
        assert_eq!(
            check_bytes(csv.as_bytes(), "r", Some(&end)).unwrap(),
            Ending::Complete {
                rows: 2,
                last_t_s: Some(0.1),
                digest: fnv(rows)
            }
        );
        // the instrument: without its sidecar the same bytes are a cut-short recording
        assert!(matches!(
            check_bytes(csv.as_bytes(), "r", None).unwrap(),
            Ending::Truncated { rows: 2, .. }
        ));
        let tampered = csv.replace("0.1,1", "0.1,2");
        let e = check_bytes(tampered.as_bytes(), "r", Some(&end)).unwrap_err();
        assert!(e.to_string().contains("digest"), "{e}");
        let cut = "t_s,seq\n0,0\n";
        let e = check_bytes(cut.as_bytes(), "r", Some(&end)).unwrap_err();
        assert!(e.to_string().contains("says 2 rows"), "{e}");
    }

    #[test]
    fn a_recording_without_marker_is_truncated_after_its_last_complete_row() {
        let e = check_bytes(b"t_s,seq\n0,0\n0.1,1\n0.2,", "r", None).unwrap();
        assert_eq!(
            e,
            Ending::Truncated {
                rows: 2,
                last_t_s: Some(0.1),
                partial_line: true
            }
        );
        assert_eq!(
            e.to_string(),
            "truncated after row 2 at t=0.1 s (no end record; a partial row after it is ignored)"
        );
    }

    #[test]
    fn an_end_marker_in_the_middle_is_an_error_naming_its_line_and_a_bom_is_skipped() {
        let rows = "0,0\n0.1,1\n";
        let marker = format!("# end rows=2 last_t_s=0.1 digest={}\n", fnv(rows));
        let good = format!("\u{feff}t_s,seq\n{rows}{marker}");
        assert!(matches!(
            check_bytes(good.as_bytes(), "r", None).unwrap(),
            Ending::Complete { rows: 2, .. }
        ));
        let moved = format!("t_s,seq\n0,0\n{marker}0.1,1\n");
        let e = check_bytes(moved.as_bytes(), "rec.csv", None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rec.csv:3: an end marker in the middle: 1 lines follow it (a recording ends at its marker)"
        );
    }

    #[test]
    fn a_ragged_complete_row_is_an_error_naming_its_line() {
        let e = check_bytes(b"t_s,seq\n0,0\n0.1\n", "rec.csv", None).unwrap_err();
        assert_eq!(e.to_string(), "rec.csv:3: 1 cells, the header has 2");
    }
}
