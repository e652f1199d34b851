//! The open-loop scenario file: `[emulation]` (what rig, how long, how often sampled), `[input]`
//! (the schedule the rig's input follows, in the input's own unit) and `[plant]` (the rig as it
//! really is, when it differs from its model file: set or scaled fields, a finer integrator
//! sub-step). `deny_unknown_fields` everywhere; every error names file, line, column and field.

use super::input::InputSchedule;
use crate::scenario::locate::{Cx, Seg};
use crate::scenario::{toml_error, ScenarioError, MAX_PERIODS};
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmulationFile {
    /// `[emulation]`.
    pub emulation: Header,
    /// `[input]`: required when the model has an input, refused when it has none.
    #[serde(default)]
    pub input: Option<Spanned<InputSchedule>>,
    /// `[plant]`: the emulated rig's departures from its model file.
    #[serde(default)]
    pub plant: Option<PlantChanges>,
}

/// `[emulation]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Names the run and its output folder.
    pub name: String,
    /// Free text, carried into summary.json.
    #[serde(default)]
    pub description: String,
    /// Model file, relative to this file.
    pub model: Spanned<String>,
    /// Run length \[s\]: positive, at most [`MAX_PERIODS`] samples.
    pub duration_s: Spanned<f64>,
    /// Sample period of the recording \[s\]: positive, not longer than `duration_s`, at most the
    /// model's `[solver] max_dt_s` (checked against the model).
    pub sample_period_s: Spanned<f64>,
    /// Seed of the sensor noise (default 0): the same seed gives a bit-identical recording.
    #[serde(default)]
    pub seed: u64,
    /// Volume name -> level at the start \[m\] (default: the model file's `initial_level_m`).
    #[serde(default)]
    pub initial_level_m: BTreeMap<String, f64>,
}

/// `[plant]`: applied in this order: `max_substep_s`, every `[[plant.set]]`, every
/// `[[plant.scale]]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantChanges {
    /// A finer hydraulic sub-step than the model file's \[s\] (`Plant::with_max_substep_s`).
    #[serde(default)]
    pub max_substep_s: Option<Spanned<f64>>,
    /// Fields set to a value, as `Plant::with_parameter`.
    #[serde(default)]
    pub set: Vec<SetField>,
    /// Fields multiplied by a factor, as `Plant::with_scaled_parameter`.
    #[serde(default)]
    pub scale: Vec<crate::scenario::PlantScale>,
}

/// One `[[plant.set]]`: `component.field` set to `value`, in the field's unit as the model
/// file writes it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetField {
    /// The model's component (`outlet`, `level`, `tank`, ...).
    pub component: String,
    /// Its field, as the model file names it (`head_exponent`, `offset`, ...).
    pub field: String,
    /// The value (finite).
    pub value: f64,
}

/// Whether `text` is an open-loop scenario (it has an `[emulation]` table) rather than a
/// closed-loop one; text that is not TOML is neither (the closed-loop parser reports it).
pub fn is_emulation(text: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("emulation"))
}

/// Parses and checks what needs no model.
pub fn parse(text: &str, shown: &str) -> Result<EmulationFile, ScenarioError> {
    let file: EmulationFile = toml::from_str(text).map_err(|e| toml_error(text, shown, &e))?;
    let cx = Cx { text, shown };
    let h = &file.emulation;
    cx.positive(
        &h.duration_s,
        "duration_s",
        "a positive, finite run length in s",
    )?;
    cx.positive(
        &h.sample_period_s,
        "sample_period_s",
        "a positive, finite sample period in s",
    )?;
    let (d, p) = (*h.duration_s.get_ref(), *h.sample_period_s.get_ref());
    let samples = (d / p).round();
    if samples < 1.0 || samples > MAX_PERIODS as f64 {
        return Err(cx.at(
            h.duration_s.span(),
            "duration_s",
            &format!("between one sample period and {MAX_PERIODS} of them"),
            format!("{d} s ({samples:e} samples of {p} s)"),
        ));
    }
    for (name, level) in &h.initial_level_m {
        if !(level.is_finite() && *level >= 0.0) {
            let doc = [
                Seg::Key("emulation"),
                Seg::Key("initial_level_m"),
                Seg::Key(name),
            ];
            return Err(cx.invalid(&doc, "initial_level_m", "a finite level >= 0 m", level));
        }
    }
    if let Some(i) = &file.input {
        i.get_ref().check(&cx, d)?;
    }
    if let Some(pl) = &file.plant {
        check_plant(pl, &cx)?;
    }
    Ok(file)
}

fn check_plant(pl: &PlantChanges, cx: &Cx<'_>) -> Result<(), ScenarioError> {
    if let Some(s) = &pl.max_substep_s {
        cx.positive(s, "max_substep_s", "a positive, finite sub-step in s")?;
    }
    for (i, s) in pl.set.iter().enumerate() {
        if !s.value.is_finite() {
            let doc = [
                Seg::Key("plant"),
                Seg::Key("set"),
                Seg::Ix(i),
                Seg::Key("value"),
            ];
            return Err(cx.invalid(&doc, "value", "a finite number", s.value));
        }
    }
    for (i, s) in pl.scale.iter().enumerate() {
        if !(s.factor.is_finite() && s.factor > 0.0) {
            let doc = [
                Seg::Key("plant"),
                Seg::Key("scale"),
                Seg::Ix(i),
                Seg::Key("factor"),
            ];
            return Err(cx.invalid(&doc, "factor", "a finite factor > 0", s.factor));
        }
    }
    Ok(())
}
