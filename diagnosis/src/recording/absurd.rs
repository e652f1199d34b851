//! Absurd readings. Every fit of the diagnosis is least squares, so one reading of `1e308` in a
//! column of levels near 33 cm outweighs every other sample: the recalibration fails or its
//! intervals span the parameter's whole range. A reading is absurd when it lies more than
//! [`ABSURD_SPREADS`] times its channel's central spread from the channel's median; the
//! central spread is the range of the channel's readings without the most extreme 1 % (at
//! least 2) on each side, or, when those are all equal, the median's magnitude. An absurd
//! reading is an error naming the file, the line and the column, or, with
//! [`ReadOptions::gaps_allowed`], a gap. Readings that are merely unusual (a glitch of a few
//! centimetres, a short excursion) are kept: the fit sees them, and the localisation of the
//! residual shows where they are.
//!
//! Why this rule and not a physical range: the model files do not give one for every sensor
//! (the cascaded tanks and EMPS families have none), and a rule in units of the channel's own
//! spread needs none. Why 1000: it is far beyond what any reading of a working sensor does
//! (a level probe 1000 tide ranges away from its median, a potentiometer 1000 travels), so it
//! refuses only numbers no sensor of that channel produced; a robust fit would be needed to
//! bound the effect of smaller outliers, and the fits here are not robust.

use super::cells::RawRows;
use super::{ColumnMap, ReadOptions};
use crate::error::DiagnoseError;

/// How many central spreads from its channel's median make a reading absurd.
pub const ABSURD_SPREADS: f64 = 1000.0;

/// A channel's median and central spread (module doc), in the model's unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// The median of the channel's finite readings.
    pub median: f64,
    /// The lowest central reading.
    pub low: f64,
    /// The highest central reading.
    pub high: f64,
    /// `high - low`, or `|median|` when that is 0.
    pub spread: f64,
}

impl Scale {
    /// The scale of `values` (the finite ones); None when there are too few to trim (5) or the
    /// spread is 0 (a channel all zero: nothing to measure against).
    pub fn of(values: impl Iterator<Item = f64>) -> Option<Scale> {
        let mut v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        let n = v.len();
        let trim = (n / 100).max(2);
        if n < 2 * trim + 1 {
            return None;
        }
        v.sort_unstable_by(f64::total_cmp);
        let (low, high, median) = (v[trim], v[n - 1 - trim], v[n / 2]);
        let spread = if high > low { high - low } else { median.abs() };
        (spread > 0.0).then_some(Scale {
            median,
            low,
            high,
            spread,
        })
    }

    /// Whether `x` is not absurd on this scale.
    pub fn admits(&self, x: f64) -> bool {
        (x - self.median).abs() <= ABSURD_SPREADS * self.spread
    }
}

/// Refuses (or, with `gaps_allowed`, makes gaps of) the rows of `raw` holding an absurd
/// reading in any mapped column, or a reading that overflowed in the unit conversion.
pub fn refuse(
    raw: &mut RawRows,
    path: &str,
    map: &[ColumnMap],
    opts: ReadOptions,
) -> Result<(), DiagnoseError> {
    let w = map.len();
    for (c, m) in map.iter().enumerate() {
        let samples = (0..raw.gap.len()).filter(|&r| !raw.gap[r]);
        let scale = Scale::of(samples.map(|r| raw.values[r * w + c]));
        for r in 0..raw.gap.len() {
            let x = raw.values[r * w + c];
            if raw.gap[r] || (x.is_finite() && scale.is_none_or(|s| s.admits(x))) {
                continue;
            }
            if !opts.gaps_allowed {
                return Err(DiagnoseError::Recording {
                    path: path.into(),
                    line: raw.lines[r],
                    detail: describe(x, scale, raw.factors[c], m),
                });
            }
            raw.gap[r] = true;
            raw.counts.gap_absurd += 1;
        }
    }
    Ok(())
}

/// The error's text, in the file's unit.
fn describe(x: f64, scale: Option<Scale>, factor: f64, m: &ColumnMap) -> String {
    let (col, port, u) = (&m.column, &m.port, &m.unit);
    let f = |v: f64| short(v / factor);
    match scale {
        Some(s) => format!(
            "column `{col}` (port `{port}`): {} {u} is absurd for this channel: more than {ABSURD_SPREADS} times the spread of its central readings ({}..{} {u}) from their median {} {u} (--gaps-allowed counts such a row as a gap)",
            f(x), f(s.low), f(s.high), f(s.median)
        ),
        None => format!(
            "column `{col}` (port `{port}`): {} {u} overflows in the conversion to the model's unit (--gaps-allowed counts such a row as a gap)",
            f(x)
        ),
    }
}

/// A number for a message: plain when moderate, else in exponent form.
fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{}", (v * 1e4).round() / 1e4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_scale_ignores_the_extremes_and_the_rule_spares_an_excursion() {
        // 1000 readings near 33.5 cm with a slow excursion to 40 cm and one 1e308
        let mut v: Vec<f64> = (0..1000)
            .map(|k| 33.5 + 0.75 * (k as f64 / 50.0).sin())
            .collect();
        v[10] = 40.0;
        v[500] = 1e308;
        let s = Scale::of(v.iter().copied()).unwrap();
        assert!(s.high < 34.3 && s.low > 32.7, "{s:?}");
        assert!(s.admits(40.0) && s.admits(-1000.0));
        assert!(!s.admits(1e308) && !s.admits(1e6));
    }

    #[test]
    fn a_channel_of_equal_readings_is_measured_by_its_median_and_one_of_zeros_not_at_all() {
        let s = Scale::of([5.0; 50].into_iter()).unwrap();
        assert_eq!(s.spread, 5.0);
        assert!(s.admits(4000.0) && !s.admits(6000.0));
        assert_eq!(Scale::of([0.0; 50].into_iter()), None);
        assert_eq!(Scale::of([1.0, 2.0].into_iter()), None);
    }
}
