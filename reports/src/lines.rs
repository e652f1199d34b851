//! The lines of the records a `csv` reader reads, for errors that name a record's line.
//!
//! The `csv` reader skips empty lines and (with a comment byte) comment lines without saying
//! so, and the position it gives a record is where it stood before skipping them (after a CRLF
//! line end, before that line's `\n`): its line is not the record's. [`Lines`] follows the
//! reader instead, from one record's end (the reader's [`csv::Reader::position`] after it) to
//! the next, skipping what csv-core skips before a record: line-end bytes (`\r`, `\n`) and,
//! with a comment byte, a line starting with it up to its `\n`. Lines are counted by `\n`, as
//! `str::lines` and csv-core count them; a record's last line is the reader's line after it.

use std::ops::Range;

/// The text a `csv` reader reads, followed record by record (module doc).
#[derive(Clone, Debug)]
pub struct Lines<'a> {
    text: &'a [u8],
    comment: Option<u8>,
    /// The file's line of the text's first line.
    base: usize,
    /// Byte where the previous record ended.
    at: usize,
    /// The file's line of byte `at`.
    line: usize,
    /// Last line of the previous record (the line before the text at first).
    last: usize,
    comments: usize,
}

/// Where one record is: its bytes and the lines it covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Span {
    /// The record's bytes in the text, with its line end when the reader took it.
    pub bytes: Range<usize>,
    /// The line where the record begins.
    pub first: usize,
    /// The line where it ends: after `first` when a quoted cell holds a line end.
    pub last: usize,
    /// The first line the reader skipped between the previous record and this one (an empty
    /// line, or a comment), if it skipped any.
    pub skipped: Option<usize>,
}

impl<'a> Lines<'a> {
    /// At the start of `text`, the text a `csv` reader reads (with its default terminator,
    /// `\r`, `\n` or `\r\n`), whose first line is line `base` of its file; `comment` is the
    /// reader's comment byte.
    pub fn new(text: &'a str, base: usize, comment: Option<u8>) -> Self {
        Lines {
            text: text.as_bytes(),
            comment,
            base,
            at: 0,
            line: base,
            last: base.saturating_sub(1),
            comments: 0,
        }
    }

    /// The record the reader has just read: `end` is its position after it.
    pub fn record(&mut self, end: &csv::Position) -> Span {
        let end_byte = (end.byte() as usize).clamp(self.at, self.text.len());
        let start = self.at + self.skip(self.at, end_byte);
        let first = self.line + newlines(&self.text[self.at..start]);
        let after_end = self.base + end.line() as usize - 1;
        let last = after_end - usize::from(end_byte > start && self.text[end_byte - 1] == b'\n');
        let span = Span {
            bytes: start..end_byte,
            first,
            last: last.max(first),
            skipped: self.skipped(first),
        };
        (self.at, self.line, self.last) = (end_byte, after_end, span.last);
        span
    }

    /// After the reader's last record: the first line it skipped after that record, if any.
    pub fn finish(&mut self) -> Option<usize> {
        let end = self.text.len();
        let start = self.at + self.skip(self.at, end);
        // the text's last line: the line of its end, or the one before when it ends with `\n`
        let last = self.line + newlines(&self.text[self.at..start])
            - usize::from(self.text.ends_with(b"\n"));
        self.at = end;
        self.skipped(last + 1)
    }

    /// The line after the previous record's last: where the reader goes on (for an error of
    /// the reader itself).
    pub fn next_line(&self) -> usize {
        self.last + 1
    }

    /// Comment lines the reader skipped so far.
    pub fn comments(&self) -> usize {
        self.comments
    }

    /// `last + 1` when the line `before` comes after it (a line skipped between them).
    fn skipped(&self, before: usize) -> Option<usize> {
        (before > self.last + 1).then_some(self.last + 1)
    }

    /// The length of what csv-core skips from byte `from` before a record (or `to`), counting
    /// its comment lines.
    fn skip(&mut self, from: usize, to: usize) -> usize {
        let span = &self.text[from..to];
        let mut i = 0;
        while let Some(&b) = span.get(i) {
            if b == b'\n' || b == b'\r' {
                i += 1;
            } else if Some(b) == self.comment {
                self.comments += 1;
                i = span[i..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(span.len(), |n| i + n + 1);
            } else {
                break;
            }
        }
        i
    }
}

/// The first line of `text` as one record, its quoted cells unquoted (no names for an empty
/// line), and the text after it: a header, read as `str::lines` ends a line (at `\n`, a `\r`
/// before it dropped), so the header is line 1 whatever it holds.
pub fn header(text: &str) -> (csv::StringRecord, &str) {
    let (line, rest) = match text.split_once('\n') {
        Some((line, rest)) => (line.strip_suffix('\r').unwrap_or(line), rest),
        None => (text, ""),
    };
    let mut names = csv::StringRecord::new();
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_reader(line.as_bytes());
    // a &str in memory holds no I/O or UTF-8 error: no record is an empty line
    if !csv.read_record(&mut names).unwrap_or(false) {
        names.clear();
    }
    (names, rest)
}

fn newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every record of `text` read with `comment`, then what `finish` says.
    fn spans(text: &str, comment: Option<u8>) -> (Vec<Span>, Option<usize>, usize) {
        let mut csv = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(comment)
            .from_reader(text.as_bytes());
        let mut lines = Lines::new(text, 2, comment);
        let mut record = csv::ByteRecord::new();
        let mut out = Vec::new();
        while csv.read_byte_record(&mut record).unwrap() {
            out.push(lines.record(csv.position()));
        }
        let after = lines.finish();
        (out, after, lines.comments())
    }

    fn lines_of(spans: &[Span]) -> Vec<(usize, usize, Option<usize>)> {
        spans.iter().map(|s| (s.first, s.last, s.skipped)).collect()
    }

    #[test]
    fn records_after_empty_and_comment_lines_are_named_by_their_own_line_with_lf_or_crlf() {
        for end in ["\n", "\r\n"] {
            let text = "a,b\n\n# c\nd,e\n\"f\ng\",h\ni,j\n\n".replace('\n', end);
            let (s, after, comments) = spans(&text, Some(b'#'));
            assert_eq!(
                lines_of(&s),
                vec![(2, 2, None), (5, 5, Some(3)), (6, 7, None), (8, 8, None)],
                "{end:?}"
            );
            assert_eq!((after, comments), (Some(9), 1), "{end:?}");
            assert_eq!(&text.as_bytes()[s[1].bytes.start..][..3], b"d,e");
        }
    }

    #[test]
    fn without_a_comment_byte_a_hash_line_is_a_record_and_a_last_line_without_its_end_counts() {
        let (s, after, comments) = spans("# x\n1,2", None);
        assert_eq!(lines_of(&s), vec![(2, 2, None), (3, 3, None)]);
        assert_eq!((after, comments), (None, 0));
        let (s, after, _) = spans("1,2\n", None);
        assert_eq!((lines_of(&s), after), (vec![(2, 2, None)], None));
    }
}
