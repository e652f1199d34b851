//! The `[uncertain]` table of a model file: which numeric fields the file is unsure of, with the
//! bounds a recalibration may move them within. The emulator runs the file's values; the
//! diagnosis (`tidebench diagnose`) recalibrates the marked fields on a recording.
//!
//! Syntax: one entry per field, the key a path to the field and the value `[low, high]` in the
//! field's own unit (the unit is the field name's suffix):
//!
//! ```toml
//! [uncertain]
//! "weir.weir.discharge_coefficient" = [0.30, 0.55]     # kind.component-name.field
//! "drive.pulse_generator.max_rate_steps_per_s" = [18000.0, 22000.0]  # table.sub-table.field
//! ```
//!
//! A path starts with a component kind (`volume`, `orifice`, `weir`, `pump`, `probe`,
//! `potentiometer`, `reservoir`: the next segment is the component's `name`) or a table (`drive`,
//! `solver`, `sea`: the next segments are its sub-tables). Checked at load: the path names a
//! numeric field the file has, the bounds are finite with `low < high`, and the file's value
//! lies within them; otherwise a [`ModelError`] naming the file, the entry's line and the path.

use crate::error::{ModelError, ModelErrorKind as K};
use crate::model::{line_col, RawUncertain};

/// One field the model file marks uncertain.
#[derive(Clone, Debug, PartialEq)]
pub struct UncertainField {
    /// Path, e.g. `weir.weir.discharge_coefficient`.
    pub path: String,
    /// The file's value, in the field's unit.
    pub value: f64,
    /// Lower bound, same unit.
    pub low: f64,
    /// Upper bound, same unit.
    pub high: f64,
    /// 1-based line of the entry in the file.
    pub line: usize,
}

impl UncertainField {
    /// The field's name (the last path segment, which carries the unit suffix).
    pub fn field(&self) -> &str {
        self.path.rsplit('.').next().unwrap_or(&self.path)
    }
}

/// Component kinds written as arrays of named tables.
const NAMED_KINDS: &[&str] = &[
    "volume",
    "orifice",
    "weir",
    "pump",
    "probe",
    "potentiometer",
    "reservoir",
    "drain",
    "gate",
    "inflow",
    "leak",
    "level_sensor",
];

/// Resolve and check every entry of `raw` against the file's text.
pub(crate) fn resolve(
    raw: Option<&RawUncertain>,
    text: &str,
    origin: &str,
) -> Result<Vec<UncertainField>, ModelError> {
    let Some(raw) = raw else {
        return Ok(Vec::new());
    };
    let doc: toml::Table = toml::from_str(text).map_err(|e| {
        ModelError::new(
            K::Syntax,
            origin,
            None,
            "(document)",
            "valid TOML",
            e.to_string(),
        )
    })?;
    let mut out = Vec::with_capacity(raw.len());
    for (path, bounds) in raw {
        let lc = line_col(text, bounds.span().start);
        let err = |kind, expected: String, found: String| {
            ModelError::new(
                kind,
                origin,
                Some(lc),
                format!("uncertain.\"{path}\""),
                expected,
                found,
            )
        };
        let value = lookup(&doc, path).ok_or_else(|| {
            err(
                K::UnknownParameter,
                "a path `kind.name.field` or `table.sub.field` to a numeric field of this file"
                    .into(),
                format!("no numeric field at `{path}`"),
            )
        })?;
        let pair = bounds
            .get_ref()
            .as_array()
            .filter(|a| a.len() == 2)
            .and_then(|a| Some([number(&a[0])?, number(&a[1])?]));
        let [low, high] = pair.ok_or_else(|| {
            err(
                K::WrongType,
                "[low, high], two numbers".into(),
                bounds.get_ref().to_string(),
            )
        })?;
        if !(low.is_finite() && high.is_finite() && low < high) {
            return Err(err(
                K::InvalidValue,
                "finite bounds with low < high".into(),
                format!("[{low}, {high}]"),
            ));
        }
        if !(low..=high).contains(&value) {
            return Err(err(
                K::InvalidValue,
                format!("bounds that contain the file's value {value}"),
                format!("[{low}, {high}]"),
            ));
        }
        out.push(UncertainField {
            path: path.clone(),
            value,
            low,
            high,
            line: lc.0,
        });
    }
    Ok(out)
}

fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The numeric value at `path` in the document, if there is one.
fn lookup(doc: &toml::Table, path: &str) -> Option<f64> {
    let mut seg = path.split('.');
    let kind = seg.next()?;
    let mut cur: &toml::Value = doc.get(kind)?;
    if NAMED_KINDS.contains(&kind) {
        let name = seg.next()?;
        cur = cur
            .as_array()?
            .iter()
            .find(|c| c.get("name").and_then(|n| n.as_str()) == Some(name))?;
    }
    for s in seg {
        cur = cur.as_table()?.get(s)?;
    }
    number(cur)
}
