//! The TOML model format: raw serde schema (every numeric field carries its unit as a suffix and a
//! span for error messages) and the mapping of TOML/serde errors to [`ModelError`].
//!
//! Layout: one `[model]` header, an optional `[solver]`, then arrays of components by kind:
//! `[[reservoir]]`, `[[drain]]`, `[[volume]]`, `[[orifice]]`, `[[weir]]`, `[[gate]]`,
//! `[[pump]]`, `[[inflow]]`, `[[leak]]`, `[[probe]]`, `[[level_sensor]]`, `[[potentiometer]]`,
//! an optional `[input]` (what the command is: steps, volts or a flow; none for a rig without
//! input), and, for a rig driven in steps, one `[drive]` table whose sub-tables are the drive chain in order
//! (`pulse_generator` -> `stepper` + `driver` -> `worm_gear` -> `lead_screw` -> `end_stops`,
//! with `load` the torque the chain reflects back). Connections are by name: `from`/`to` on
//! flow elements, `volume` on weirs and probes, `drive` on weirs, `crest` (a weir) on
//! potentiometers. An optional `[sea]` table picks the sea-basin model (src/sea.rs).
//! See models/padova-flume.toml for the nominal model with provenance.

use serde::Deserialize;
use toml::Spanned;

use crate::error::{ModelError, ModelErrorKind};

/// A number with its byte span in the source.
pub(crate) type Num = Spanned<f64>;
/// A name (or reference to a name) with its span.
pub(crate) type Name = Spanned<String>;

/// Root of a model file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawModel {
    pub model: RawHeader,
    #[serde(default)]
    pub solver: Option<RawSolver>,
    #[serde(default)]
    pub reservoir: Vec<RawReservoir>,
    #[serde(default)]
    pub volume: Vec<RawVolume>,
    #[serde(default)]
    pub orifice: Vec<RawOrifice>,
    #[serde(default)]
    pub weir: Vec<RawWeir>,
    #[serde(default)]
    pub pump: Vec<RawPump>,
    #[serde(default)]
    pub drain: Vec<RawDrain>,
    #[serde(default)]
    pub gate: Vec<RawGate>,
    #[serde(default)]
    pub inflow: Vec<RawInflow>,
    #[serde(default)]
    pub leak: Vec<RawLeak>,
    #[serde(default)]
    pub level_sensor: Vec<RawLevelSensor>,
    #[serde(default)]
    pub input: Option<RawInput>,
    #[serde(default)]
    pub probe: Vec<RawProbe>,
    #[serde(default)]
    pub potentiometer: Vec<RawPotentiometer>,
    #[serde(default)]
    pub drive: Option<Spanned<RawDrive>>,
    #[serde(default)]
    pub sea: Option<RawSea>,
    #[serde(default)]
    pub uncertain: Option<RawUncertain>,
}

/// Component kinds, i.e. the allowed top-level tables (used to classify unknown kinds).
pub(crate) const ROOT_KEYS: &[&str] = &[
    "model",
    "solver",
    "reservoir",
    "volume",
    "orifice",
    "weir",
    "pump",
    "drain",
    "gate",
    "inflow",
    "leak",
    "level_sensor",
    "input",
    "probe",
    "potentiometer",
    "drive",
    "sea",
    "uncertain",
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeader {
    pub name: String,
    #[serde(default)]
    pub fidelity: Option<Name>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    pub max_substep_s: Option<Num>,
    pub motor_substep_s: Option<Num>,
    pub max_dt_s: Option<Num>,
}

/// `[sea]`: which sea-basin model `Plant::step` integrates (src/sea.rs).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSea {
    pub model: Name,
    #[serde(default)]
    pub cells: Option<Spanned<i64>>,
    #[serde(default)]
    pub manning_n_s_m13: Option<Num>,
    #[serde(default)]
    pub cfl: Option<Num>,
}

/// `[uncertain]`: field path -> `[low, high]` bounds, each with its span (resolved and checked
/// against the file by src/uncertain.rs).
pub(crate) type RawUncertain = std::collections::BTreeMap<String, Spanned<toml::Value>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReservoir {
    pub name: Name,
    pub volume_m3: Num,
}

/// A volume: prismatic (`area_m2`) or with a plan area against level (`area_by_level_m_m2`,
/// points `[level_m, area_m2]`); exactly one of the two. `overflow_level_m` gives it a rim
/// (src/components.rs), `overflow_to` the node that catches `overflow_fraction` of the spill.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVolume {
    pub name: Name,
    #[serde(default)]
    pub area_m2: Option<Num>,
    #[serde(default)]
    pub area_by_level_m_m2: Option<Spanned<Vec<Spanned<[f64; 2]>>>>,
    pub max_level_m: Num,
    #[serde(default)]
    pub initial_level_m: Option<Num>,
    /// Elevation of the floor above the datum of drains and reservoirs (default 0).
    #[serde(default)]
    pub floor_m: Option<Num>,
    #[serde(default)]
    pub overflow_level_m: Option<Num>,
    #[serde(default)]
    pub overflow_to: Option<Name>,
    #[serde(default)]
    pub overflow_fraction: Option<Num>,
}

/// A Torricelli orifice from a volume to a volume, reservoir or drain (eq 4 and the optional
/// terms of src/components.rs).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOrifice {
    pub name: Name,
    pub from: Name,
    pub to: Name,
    pub area_m2: Num,
    #[serde(default)]
    pub laminar_head_m: Option<Num>,
    #[serde(default)]
    pub discharge_coefficient: Option<Num>,
    #[serde(default)]
    pub laminar_m2_s: Option<Num>,
    #[serde(default)]
    pub head_exponent: Option<Num>,
    #[serde(default)]
    pub reference_head_m: Option<Num>,
}

/// A drain: a node at level 0 that takes (or gives) any volume.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDrain {
    pub name: Name,
}

/// A gate of fixed height between a volume and a node (`kind` undershot or overshot).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGate {
    pub name: Name,
    pub from: Name,
    pub to: Name,
    pub kind: Name,
    pub width_m: Num,
    pub discharge_coefficient: Num,
    /// The opening (undershot) or the crest above the floor (overshot).
    pub height_m: Num,
}

/// The rig's input as a flow into a node (`[input] unit` a flow).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInflow {
    pub name: Name,
    #[serde(default)]
    pub from: Option<Name>,
    pub to: Name,
}

/// A linear leak between two nodes.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLeak {
    pub name: Name,
    pub from: Name,
    pub to: Name,
    pub conductance_m2_s: Num,
}

/// A level sensor on a volume in its own unit (`unit`: V, mA, cm, mm, m); `gain_per_m`,
/// `offset`, `noise_sigma`, `resolution` are in that unit (per m of level for the gain).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLevelSensor {
    pub name: Name,
    pub volume: Name,
    pub unit: Name,
    pub gain_per_m: Num,
    #[serde(default)]
    pub offset: Option<Num>,
    #[serde(default)]
    pub noise_sigma: Option<Num>,
    #[serde(default)]
    pub resolution: Option<Num>,
    #[serde(default)]
    pub delay_s: Option<Num>,
}

/// `[input]`: what the rig's command is (`unit`: steps for the drive; V for voltage-driven
/// pumps; m3/s or L/s for an inflow), its port name and its range (in `unit`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawInput {
    pub name: Name,
    pub unit: Name,
    #[serde(default)]
    pub min: Option<Num>,
    #[serde(default)]
    pub max: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWeir {
    pub name: Name,
    pub volume: Name,
    pub to: Name,
    pub drive: Name,
    pub width_m: Num,
    pub discharge_coefficient: Num,
    pub crest_at_zero_m: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPump {
    pub name: Name,
    pub from: Name,
    pub to: Name,
    /// A constant flow; or, driven by the `[input]` voltage, a gain or a curve (exactly one).
    #[serde(default)]
    pub flow_m3_s: Option<Num>,
    #[serde(default)]
    pub flow_m3_s_per_v: Option<Num>,
    #[serde(default)]
    pub flow_curve_v_m3_s: Option<Spanned<Vec<Spanned<[f64; 2]>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawProbe {
    pub name: Name,
    pub volume: Name,
    pub noise_sigma_cm: Num,
    pub resolution_mm: Num,
    #[serde(default)]
    pub offset_cm: Option<Num>,
    #[serde(default)]
    pub delay_s: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPotentiometer {
    pub name: Name,
    pub crest: Name,
    pub noise_sigma_mm: Num,
    pub resolution_mm: Num,
    #[serde(default)]
    pub offset_mm: Option<Num>,
    #[serde(default)]
    pub delay_s: Option<Num>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDrive {
    pub name: Name,
    pub pulse_generator: RawPulseGenerator,
    pub stepper: RawStepper,
    pub driver: RawDriver,
    pub worm_gear: RawWormGear,
    pub lead_screw: RawLeadScrew,
    pub end_stops: RawEndStops,
    pub load: RawLoad,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPulseGenerator {
    pub max_rate_steps_per_s: Num,
    pub acceleration_steps_per_s2: Num,
    pub tick_s: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStepper {
    pub full_steps_per_rev: Spanned<i64>,
    pub microsteps_per_step: Spanned<i64>,
    pub resistance_ohm: Num,
    pub inductance_h: Num,
    pub inertia_kg_m2: Num,
    pub current_rms_a: Num,
    pub nominal_torque_n_m: Num,
    pub viscous_damping_n_m_s_per_rad: Num,
    pub detent_torque_n_m: Num,
    pub iron_loss_resistance_ohm: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDriver {
    pub bus_voltage_v: Num,
    pub current_loop_bandwidth_hz: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWormGear {
    pub ratio: Num,
    pub efficiency: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLeadScrew {
    pub lead_mm: Num,
    pub efficiency: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEndStops {
    pub min_travel_mm: Num,
    pub max_travel_mm: Num,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLoad {
    pub moving_mass_kg: Num,
    pub friction_torque_n_m: Num,
}

/// 1-based (line, column) of a byte offset; columns count characters.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut line = 1;
    let mut line_start = 0;
    for (i, c) in text.char_indices() {
        if i >= offset {
            break;
        }
        if c == '\n' {
            line += 1;
            line_start = i + 1;
        }
    }
    let col = text
        .get(line_start..offset.min(text.len()))
        .map_or(1, |s| s.chars().count() + 1);
    (line, col)
}

/// The key written before `=` on the line holding `offset`, if any.
fn key_on_line(text: &str, offset: usize) -> Option<String> {
    let start = text.get(..offset)?.rfind('\n').map_or(0, |i| i + 1);
    let line = text.get(start..)?.lines().next()?;
    let (key, _) = line.split_once('=')?;
    Some(key.trim().trim_matches('"').to_string())
}

/// Text between the first pair of backticks in `s`.
fn first_backticked(s: &str) -> Option<&str> {
    let (_, rest) = s.split_once('`')?;
    let (inside, _) = rest.split_once('`')?;
    Some(inside)
}

/// All backticked words after "expected one of".
fn expected_list(msg: &str) -> Vec<String> {
    msg.split_once("expected")
        .map(|(_, rest)| {
            rest.split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Parse the text into the raw schema, mapping every TOML/serde failure to a [`ModelError`].
pub(crate) fn parse_raw(text: &str, origin: &str) -> Result<RawModel, ModelError> {
    toml::from_str::<RawModel>(text).map_err(|e| map_toml_error(text, origin, &e))
}

fn map_toml_error(text: &str, origin: &str, e: &toml::de::Error) -> ModelError {
    let msg = e.message().trim().to_string();
    let span_start = e.span().map(|s| s.start);
    let lc = span_start.map(|o| line_col(text, o));
    if let Some(rest) = msg.strip_prefix("unknown field ") {
        let field = first_backticked(rest).unwrap_or("?").to_string();
        let expected = expected_list(rest);
        let is_root =
            expected.iter().any(|k| k == "volume") && expected.iter().any(|k| k == "drive");
        if is_root {
            return ModelError::new(
                ModelErrorKind::UnknownKind,
                origin,
                lc,
                field.as_str(),
                format!("a component kind, one of {}", ROOT_KEYS.join(", ")),
                format!("unknown kind `{field}`"),
            );
        }
        let prefix = format!("{field}_");
        if let Some(with_unit) = expected.iter().find(|k| k.starts_with(&prefix)) {
            return ModelError::new(
                ModelErrorKind::MissingUnit,
                origin,
                lc,
                field.as_str(),
                format!("the unit as a suffix of the field name (`{with_unit}`)"),
                format!("`{field}` without a unit"),
            );
        }
        return ModelError::new(
            ModelErrorKind::UnknownField,
            origin,
            lc,
            field.as_str(),
            format!("one of {}", expected.join(", ")),
            "an unknown field".to_string(),
        );
    }
    if let Some(rest) = msg.strip_prefix("missing field ") {
        let field = first_backticked(rest).unwrap_or("?");
        return ModelError::new(
            ModelErrorKind::MissingField,
            origin,
            lc,
            field,
            "the field to be present".to_string(),
            "nothing".to_string(),
        );
    }
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        let field = span_start
            .and_then(|o| key_on_line(text, o))
            .unwrap_or_else(|| "?".to_string());
        let (found, expected) = rest
            .split_once(", expected ")
            .unwrap_or((rest, "another type"));
        return ModelError::new(
            ModelErrorKind::WrongType,
            origin,
            lc,
            field,
            expected.to_string(),
            found.to_string(),
        );
    }
    ModelError::new(
        ModelErrorKind::Syntax,
        origin,
        lc,
        "(document)",
        "valid TOML".to_string(),
        msg.lines().next().unwrap_or("").to_string(),
    )
}
