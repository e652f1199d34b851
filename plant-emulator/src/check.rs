//! The checking context of a model file: the text and origin an error names, and the range
//! rule each numeric field is held to (src/build.rs, src/build_drive.rs, src/build_rig.rs).

use toml::Spanned;

use crate::error::{ModelError, ModelErrorKind as K};
use crate::model::{line_col, Name, Num};

/// What an error names: the file's text (for line and column) and its origin.
pub(crate) struct Ctx<'a> {
    pub(crate) text: &'a str,
    pub(crate) origin: &'a str,
}

/// Range rules of numeric fields.
#[derive(Clone, Copy)]
pub(crate) enum Rule {
    Positive,
    NonNegative,
    Finite,
    Fraction,
}

impl Rule {
    pub(crate) fn ok(self, v: f64) -> bool {
        match self {
            Rule::Positive => v.is_finite() && v > 0.0,
            Rule::NonNegative => v.is_finite() && v >= 0.0,
            Rule::Finite => v.is_finite(),
            Rule::Fraction => v.is_finite() && v > 0.0 && v <= 1.0,
        }
    }
}

impl Ctx<'_> {
    pub(crate) fn at<T>(&self, s: &Spanned<T>) -> Option<(usize, usize)> {
        Some(line_col(self.text, s.span().start))
    }
    pub(crate) fn num(
        &self,
        field: &str,
        v: &Num,
        rule: Rule,
        what: &str,
    ) -> Result<f64, ModelError> {
        let x = *v.get_ref();
        if rule.ok(x) {
            Ok(x)
        } else {
            Err(ModelError::new(
                K::InvalidValue,
                self.origin,
                self.at(v),
                field,
                what,
                format!("{x:?}"),
            ))
        }
    }
    pub(crate) fn opt(
        &self,
        field: &str,
        v: &Option<Num>,
        d: f64,
        rule: Rule,
        what: &str,
    ) -> Result<f64, ModelError> {
        v.as_ref().map_or(Ok(d), |v| self.num(field, v, rule, what))
    }
    pub(crate) fn int(
        &self,
        field: &str,
        v: &Spanned<i64>,
        min: i64,
        what: &str,
    ) -> Result<i64, ModelError> {
        self.int_in(field, v, min, i64::MAX, what)
    }
    pub(crate) fn int_in(
        &self,
        field: &str,
        v: &Spanned<i64>,
        min: i64,
        max: i64,
        what: &str,
    ) -> Result<i64, ModelError> {
        let x = *v.get_ref();
        if (min..=max).contains(&x) {
            Ok(x)
        } else {
            Err(ModelError::new(
                K::InvalidValue,
                self.origin,
                self.at(v),
                field,
                what,
                x.to_string(),
            ))
        }
    }
    pub(crate) fn undefined(&self, field: &str, n: &Name, what: &str) -> ModelError {
        ModelError::new(
            K::UndefinedName,
            self.origin,
            self.at(n),
            field,
            what,
            format!("`{}`, which is not defined", n.get_ref()),
        )
    }
}
