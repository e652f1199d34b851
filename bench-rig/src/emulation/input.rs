//! The schedule an open-loop rig's input follows, in the input's own unit (V, m3/s, L/s or
//! steps, as the model's `[input]` says), held over each sample period (zero-order hold).

use crate::scenario::locate::{Cx, Seg};
use crate::scenario::ScenarioError;
use rand::{Rng, SeedableRng};
use serde::Deserialize;

/// The most points of a `table` schedule.
pub const MAX_POINTS: usize = 100_000;

/// `[input]`, by `kind`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum InputSchedule {
    /// `constant`: `value` throughout.
    Constant {
        /// The input, in its unit.
        value: f64,
    },
    /// `table`: `points = [[t_s, value], ...]`, times increasing from 0; the value of the last
    /// point at or before t (a staircase).
    Table {
        /// `(t_s, value)` pairs.
        points: Vec<[f64; 2]>,
    },
    /// `prbs`: every `hold_s` the input is `low` or `high` with equal odds (ChaCha8 seeded by
    /// `seed`): the pseudo-random binary sequence of an identification experiment.
    Prbs {
        /// The low level, in the input's unit.
        low: f64,
        /// The high level.
        high: f64,
        /// How long each level is held \[s\] (> 0).
        hold_s: f64,
        /// Seed of the sequence (default 0).
        #[serde(default)]
        seed: u64,
    },
}

impl InputSchedule {
    /// Refuses a schedule that holds nothing sensible, at its field.
    pub fn check(&self, cx: &Cx<'_>, duration_s: f64) -> Result<(), ScenarioError> {
        let at = |field: &'static str| [Seg::Key("input"), Seg::Key(field)];
        match self {
            InputSchedule::Constant { value } if !value.is_finite() => {
                Err(cx.invalid(&at("value"), "value", "a finite number", value))
            }
            InputSchedule::Table { points } => check_table(points, cx),
            InputSchedule::Prbs {
                low, high, hold_s, ..
            } => {
                if !(low.is_finite() && high.is_finite() && low < high) {
                    return Err(cx.invalid(
                        &at("high"),
                        "high",
                        "a finite number above `low`",
                        high,
                    ));
                }
                if !(hold_s.is_finite() && *hold_s > 0.0 && duration_s / hold_s <= 1e8) {
                    return Err(cx.invalid(
                        &at("hold_s"),
                        "hold_s",
                        "a positive hold, at most 1e8 of them in the run",
                        hold_s,
                    ));
                }
                Ok(())
            }
            InputSchedule::Constant { .. } => Ok(()),
        }
    }

    /// Every value the schedule can take, with the field that holds it (to check them
    /// against the input's range).
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        match self {
            InputSchedule::Constant { value } => vec![("value", *value)],
            InputSchedule::Table { points } => points.iter().map(|p| ("points", p[1])).collect(),
            InputSchedule::Prbs { low, high, .. } => vec![("low", *low), ("high", *high)],
        }
    }

    /// A player of the schedule from t = 0.
    pub fn player(&self) -> Player<'_> {
        let rng = match self {
            InputSchedule::Prbs { seed, .. } => rand_chacha::ChaCha8Rng::seed_from_u64(*seed),
            _ => rand_chacha::ChaCha8Rng::seed_from_u64(0),
        };
        Player {
            schedule: self,
            next: 0,
            level: f64::NAN,
            rng,
        }
    }
}

fn check_table(points: &[[f64; 2]], cx: &Cx<'_>) -> Result<(), ScenarioError> {
    let at = [Seg::Key("input"), Seg::Key("points")];
    if points.is_empty() || points.len() > MAX_POINTS {
        return Err(cx.invalid(
            &at,
            "points",
            &format!("1 to {MAX_POINTS} [t_s, value] pairs"),
            format!("{} pairs", points.len()),
        ));
    }
    if points[0][0] != 0.0 {
        return Err(cx.invalid(&at, "points", "a first point at t_s = 0", points[0][0]));
    }
    for (i, w) in points.windows(2).enumerate() {
        if !(w[1][0] > w[0][0] && w[1][0].is_finite()) {
            return Err(cx.invalid(
                &at,
                "points",
                "times increasing strictly and finite",
                format!("t_s = {} after {} (point {})", w[1][0], w[0][0], i + 2),
            ));
        }
    }
    if let Some(p) = points.iter().position(|p| !p[1].is_finite()) {
        return Err(cx.invalid(
            &at,
            "points",
            "finite values",
            format!("{} (point {})", points[p][1], p + 1),
        ));
    }
    Ok(())
}

/// Plays a schedule forward in time (calls with non-decreasing t).
pub struct Player<'a> {
    schedule: &'a InputSchedule,
    /// Table: the next point; PRBS: the next hold's index.
    next: usize,
    level: f64,
    rng: rand_chacha::ChaCha8Rng,
}

impl Player<'_> {
    /// The input at `t_s`.
    pub fn at(&mut self, t_s: f64) -> f64 {
        match self.schedule {
            InputSchedule::Constant { value } => *value,
            InputSchedule::Table { points } => {
                while self.next < points.len() && points[self.next][0] <= t_s {
                    self.level = points[self.next][1];
                    self.next += 1;
                }
                self.level
            }
            InputSchedule::Prbs {
                low, high, hold_s, ..
            } => {
                // hold i covers [i hold_s, (i + 1) hold_s)
                while (self.next as f64) * hold_s <= t_s {
                    self.level = if self.rng.gen::<bool>() { *high } else { *low };
                    self.next += 1;
                }
                self.level
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_a_staircase_from_its_points_and_a_prbs_holds_one_of_its_two_levels_a_hold_long() {
        let t = InputSchedule::Table {
            points: vec![[0.0, 1.0], [10.0, 3.0], [25.0, 2.0]],
        };
        let mut p = t.player();
        let got: Vec<f64> = [0.0, 9.9, 10.0, 24.0, 25.0, 1e6]
            .iter()
            .map(|x| p.at(*x))
            .collect();
        assert_eq!(got, [1.0, 1.0, 3.0, 3.0, 2.0, 2.0]);
        let prbs = InputSchedule::Prbs {
            low: 2.0,
            high: 8.0,
            hold_s: 5.0,
            seed: 9,
        };
        let play = || {
            let mut p = prbs.player();
            (0..400).map(|k| p.at(k as f64 * 0.5)).collect::<Vec<f64>>()
        };
        let a = play();
        assert_eq!(a, play(), "the same seed, the same sequence");
        assert!(a.iter().all(|v| *v == 2.0 || *v == 8.0));
        // constant within each 5 s hold (10 samples), and both levels taken
        assert!(a.chunks(10).all(|c| c.iter().all(|v| *v == c[0])));
        assert!(a.contains(&2.0) && a.contains(&8.0));
    }
}
