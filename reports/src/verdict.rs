//! The one verdict vocabulary: the same four words in the terminal, summary.json, index.html,
//! junit.xml and the MCAP metadata.
//!
//! - `pass`: every gate set held, and at least one gate was set.
//! - `fail`: some gate or precondition broke (a run that did not complete, a window short of
//!   valid samples, a threshold exceeded).
//! - `ungated`: nothing was asked of it, so nothing can be said to have passed: a controller
//!   with no threshold on its tracking, a sweep with no gate. JUnit calls it `<skipped/>`.
//! - `error`: it could not be run at all (an input that does not load); JUnit's `<error>`.

use serde::Serialize;

/// A verdict, written as its lower-case word ([`Word::as_str`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Word {
    /// Every gate held, and there was at least one.
    Pass,
    /// A gate or a precondition broke.
    Fail,
    /// No gate was set: not a pass.
    Ungated,
    /// It could not be run.
    Error,
}

impl Word {
    /// `pass`, `fail`, `ungated` or `error`.
    pub fn as_str(self) -> &'static str {
        match self {
            Word::Pass => "pass",
            Word::Fail => "fail",
            Word::Ungated => "ungated",
            Word::Error => "error",
        }
    }

    /// The verdict of a whole made of parts: `error` if a part is one, else `fail` if a part
    /// failed, else `pass` if some part passed, else (no part, or only ungated ones)
    /// `ungated`. A whole with ungated parts beside passed ones passes on what was gated; the
    /// counts ([`Counts`]) say how much was not.
    pub fn of_parts(parts: impl IntoIterator<Item = Word>) -> Word {
        let c = Counts::of(parts);
        if c.error > 0 {
            Word::Error
        } else if c.fail > 0 {
            Word::Fail
        } else if c.pass > 0 {
            Word::Pass
        } else {
            Word::Ungated
        }
    }

    /// `pass` when `held`, else `fail`: one gate's verdict.
    pub fn held(held: bool) -> Word {
        if held {
            Word::Pass
        } else {
            Word::Fail
        }
    }
}

impl std::fmt::Display for Word {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How many parts got each word.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Parts that passed.
    pub pass: usize,
    /// Parts that failed.
    pub fail: usize,
    /// Parts with no gate.
    pub ungated: usize,
    /// Parts that could not be run.
    pub error: usize,
}

impl Counts {
    /// Counts the words.
    pub fn of(parts: impl IntoIterator<Item = Word>) -> Counts {
        let mut c = Counts::default();
        for w in parts {
            match w {
                Word::Pass => c.pass += 1,
                Word::Fail => c.fail += 1,
                Word::Ungated => c.ungated += 1,
                Word::Error => c.error += 1,
            }
        }
        c
    }

    /// `3 pass, 1 fail, 1 ungated` (the words with a count above zero; `nothing` for none).
    pub fn line(&self) -> String {
        let parts: Vec<String> = [
            (self.pass, Word::Pass),
            (self.fail, Word::Fail),
            (self.ungated, Word::Ungated),
            (self.error, Word::Error),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, w)| format!("{n} {w}"))
        .collect();
        if parts.is_empty() {
            "nothing".into()
        } else {
            parts.join(", ")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_whole_of_nothing_or_of_ungated_parts_is_ungated_not_passed() {
        assert_eq!(Word::of_parts([]), Word::Ungated);
        assert_eq!(
            Word::of_parts([Word::Ungated, Word::Ungated]),
            Word::Ungated
        );
        assert_eq!(Word::of_parts([Word::Ungated, Word::Pass]), Word::Pass);
        assert_eq!(Word::of_parts([Word::Pass, Word::Fail]), Word::Fail);
        assert_eq!(Word::of_parts([Word::Fail, Word::Error]), Word::Error);
    }

    #[test]
    fn the_words_are_the_same_in_rust_and_in_json() {
        for w in [Word::Pass, Word::Fail, Word::Ungated, Word::Error] {
            let json = serde_json::to_string(&w).unwrap();
            assert_eq!(json, format!("\"{}\"", w.as_str()));
        }
        let c = Counts::of([Word::Pass, Word::Pass, Word::Ungated]);
        assert_eq!(c.line(), "2 pass, 1 ungated");
        assert_eq!(Counts::default().line(), "nothing");
    }
}
