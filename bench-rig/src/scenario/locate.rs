//! Where a value stands in a scenario's text, by its path in the document
//! (`controller[2].thresholds.itse_max_cm2_s2`), for errors about fields that carry no span of
//! their own (plain numbers and strings of the schema, entries of maps, tables of arrays).
//!
//! The text is parsed once more with `toml_edit`, which keeps the place of every key and value;
//! this happens only when an error is made, so a valid file pays nothing for it.

use super::ScenarioError;

/// One step of a path: a key of a table, or an index into an array of tables.
#[derive(Clone, Copy, Debug)]
pub enum Seg<'a> {
    /// A key of a table or inline table.
    Key(&'a str),
    /// The n-th (0-based) table of an array of tables, or element of an array.
    Ix(usize),
}

/// Byte offset of the value at `path`, or of the deepest table on the way that has a place (the
/// value's table when the value itself is absent); 0 when nothing on the path is found.
pub fn offset(text: &str, path: &[Seg<'_>]) -> usize {
    let Ok(doc) = toml_edit::ImDocument::parse(text) else {
        return 0;
    };
    let mut item = doc.as_item();
    let mut best = 0;
    for seg in path {
        let next = match *seg {
            Seg::Key(k) => item.get(k),
            Seg::Ix(i) => item.get(i),
        };
        let Some(next) = next else {
            break;
        };
        if let Some(span) = next.span() {
            best = span.start;
        }
        item = next;
    }
    best
}

/// `path:line:col: field `field`: expected {expected}, found {found}`, at the value at `doc`.
pub fn invalid(
    shown: &str,
    text: &str,
    doc: &[Seg<'_>],
    field: &str,
    expected: &str,
    found: impl std::fmt::Display,
) -> ScenarioError {
    let (line, col) = super::line_col(text, offset(text, doc));
    ScenarioError::Invalid {
        path: shown.to_string(),
        line,
        col,
        message: format!("field `{field}`: expected {expected}, found {found}"),
    }
}

/// The file being validated: its text and the name its errors show, and the errors at a place.
#[derive(Clone, Copy)]
pub struct Cx<'a> {
    /// The scenario's text.
    pub text: &'a str,
    /// The file as given, for messages.
    pub shown: &'a str,
}

impl Cx<'_> {
    /// `field `field`: expected .., found ..` at the byte span of a value.
    pub fn at(
        &self,
        span: std::ops::Range<usize>,
        field: &str,
        expected: &str,
        found: String,
    ) -> ScenarioError {
        let (line, col) = super::line_col(self.text, span.start);
        ScenarioError::Invalid {
            path: self.shown.to_string(),
            line,
            col,
            message: format!("field `{field}`: expected {expected}, found {found}"),
        }
    }

    /// The same at the value at `doc` (see [`offset`]).
    pub fn invalid(
        &self,
        doc: &[Seg<'_>],
        field: &str,
        expected: &str,
        found: impl std::fmt::Display,
    ) -> ScenarioError {
        invalid(self.shown, self.text, doc, field, expected, found)
    }

    /// Refuses a spanned number that is not finite and positive.
    pub fn positive(
        &self,
        v: &toml::Spanned<f64>,
        field: &str,
        what: &str,
    ) -> Result<(), ScenarioError> {
        let x = *v.get_ref();
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(self.at(v.span(), field, what, format!("{x}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[scenario]\nname = \"x\"\n\n[[controller]]\nname = \"a\"\n\n[[controller]]\nname = \"b\"\n[controller.thresholds]\nitse_max_cm2_s2 = nan\n\n[plant]\nsensor_delay_s = { probe = 1e308 }\n";

    fn line(path: &[Seg<'_>]) -> usize {
        crate::scenario::line_col(TEXT, offset(TEXT, path)).0
    }

    #[test]
    fn values_in_arrays_of_tables_and_inline_tables_are_found_on_their_line() {
        use Seg::{Ix, Key};
        assert_eq!(line(&[Key("controller"), Ix(0), Key("name")]), 5);
        assert_eq!(line(&[Key("controller"), Ix(1), Key("name")]), 8);
        let itse = [
            Key("controller"),
            Ix(1),
            Key("thresholds"),
            Key("itse_max_cm2_s2"),
        ];
        assert_eq!(line(&itse), 10);
        let delay = [Key("plant"), Key("sensor_delay_s"), Key("probe")];
        assert_eq!(line(&delay), 13);
        // An absent value: its table's line.
        assert_eq!(line(&[Key("controller"), Ix(0), Key("ti_s")]), 4);
    }
}
