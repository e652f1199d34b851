//! The scenario side of fault injection: `[[fault]]` tables, `[faults]` settings with the
//! `[faults.must_hold]` invariants, their validation (errors with file:line:col), and the compiled
//! schedule in control periods. Format documented in scenarios/README.md.

use serde::Deserialize;
use toml::Spanned;

/// At most this many faults per scenario (one bit each in the recording's masks).
pub const MAX_FAULTS: usize = 32;
/// Longest delay, jitter or stale age a link fault may ask for, in control periods (the size of
/// the preallocated in-flight rings).
pub const MAX_LINK_PERIODS: u64 = 256;

/// One `[[fault]]` table. Which parameters a kind takes is checked by [`compile`].
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// See [`FaultKind`] for the names.
    pub kind: Spanned<String>,
    /// `plant_to_controller` or `controller_to_plant` (link kinds), a sensor name of the model
    /// (sensor kinds), `drive` (stall, missed_steps, end_stop) or `pump` (pump_trip).
    pub target: Spanned<String>,
    /// Start of the window, s since the start of the run.
    pub start_s: Spanned<f64>,
    /// Length of the window, s (exactly one of `duration_s` and `end_s`).
    #[serde(default)]
    pub duration_s: Option<Spanned<f64>>,
    /// End of the window, s.
    #[serde(default)]
    pub end_s: Option<Spanned<f64>>,
    /// Per-period (per-frame) probability in [0, 1]: drop, duplicate, reorder, stale, spike,
    /// dropout.
    #[serde(default)]
    pub probability: Option<Spanned<f64>>,
    /// Extra transport delay, s (delay).
    #[serde(default)]
    pub delay_s: Option<Spanned<f64>>,
    /// Largest extra delay, drawn uniformly per frame, s (jitter).
    #[serde(default)]
    pub jitter_s: Option<Spanned<f64>>,
    /// Age of the frame replayed in place of the current one, s (stale).
    #[serde(default)]
    pub age_s: Option<Spanned<f64>>,
    /// Offset added to the reading, cm (bias).
    #[serde(default)]
    pub bias_cm: Option<Spanned<f64>>,
    /// Size of a spike, cm, sign drawn per spike (spike).
    #[serde(default)]
    pub amplitude_cm: Option<Spanned<f64>>,
    /// Standard deviation of the added Gaussian noise, cm (noise_burst).
    #[serde(default)]
    pub sigma_cm: Option<Spanned<f64>>,
    /// The reading during the window, cm (out_of_range).
    #[serde(default)]
    pub value_cm: Option<Spanned<f64>>,
    /// Steps lost per period while the drive moves (missed_steps).
    #[serde(default)]
    pub missed_steps_per_period: Option<Spanned<i64>>,
    /// Position of the spurious end stop, steps (end_stop).
    #[serde(default)]
    pub end_stop_steps: Option<Spanned<i64>>,
    /// Time the pump takes to come back to full flow after the window (linear ramp), s
    /// (pump_trip; 0: back at once).
    #[serde(default)]
    pub restart_ramp_s: Option<Spanned<f64>>,
}

/// `[faults]`: settings shared by the scenario's faults.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSettings {
    /// Plausible range of the controlled reading, cm: a sample outside it is rejected at the
    /// controller's input like a non-finite one (the command is held and the sample counted).
    /// Unset: only non-finite samples are rejected. Finite, and below `valid_level_max_cm`.
    #[serde(default)]
    pub valid_level_min_cm: Option<f64>,
    /// Upper end of the plausible range, cm (unset: no upper bound); finite.
    #[serde(default)]
    pub valid_level_max_cm: Option<f64>,
    /// `[faults.must_hold]`: the invariants gated by `tidebench check`.
    #[serde(default)]
    pub must_hold: MustHold,
}

/// `[faults.must_hold]`: invariants every controller of the scenario must keep; each becomes a
/// verdict that `tidebench check` gates.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MustHold {
    /// No applied command was computed from a non-finite value (`u_unlimited_steps` finite in
    /// every period).
    #[serde(default)]
    pub no_nan_command: bool,
    /// The true crest travel stays in [weir_travel_min_mm, weir_travel_max_mm] (default: the
    /// drive's whole travel).
    #[serde(default)]
    pub weir_within_travel: bool,
    /// Lower end of the allowed crest travel, mm (default: the drive's lower travel limit);
    /// finite, below the upper end.
    #[serde(default)]
    pub weir_travel_min_mm: Option<f64>,
    /// Upper end of the allowed crest travel, mm (default: the drive's upper travel limit);
    /// finite.
    #[serde(default)]
    pub weir_travel_max_mm: Option<f64>,
    /// While a fault corrupts the controlled reading (nan, dropout, out_of_range on the
    /// controlled sensor), the command is held from at most this many periods into each
    /// corrupted stretch on.
    #[serde(default)]
    pub safe_state_within_periods: Option<u64>,
    /// ITSE bound for every controller of the scenario, cm^2 s^2 (finite, >= 0).
    #[serde(default)]
    pub itse_max_cm2_s2: Option<f64>,
}

/// Refuses `[faults]` settings that no run can be held to: a plausible range or an allowed
/// crest travel with an end that is not finite or a lower end not below the upper (every
/// reading, every travel outside: the range would reject all or hold nothing), an ITSE bound
/// that is not finite and >= 0.
pub fn check_settings(
    s: &FaultSettings,
    cx: &super::locate::Cx<'_>,
) -> Result<(), super::ScenarioError> {
    use super::locate::Seg::Key;
    let m = &s.must_hold;
    let ranges = [
        (
            &[Key("faults")][..],
            ("valid_level_min_cm", s.valid_level_min_cm),
            ("valid_level_max_cm", s.valid_level_max_cm),
            "cm",
        ),
        (
            &[Key("faults"), Key("must_hold")][..],
            ("weir_travel_min_mm", m.weir_travel_min_mm),
            ("weir_travel_max_mm", m.weir_travel_max_mm),
            "mm",
        ),
    ];
    for (table, (lo_name, lo), (hi_name, hi), unit) in ranges {
        let at = |field| [table, &[Key(field)]].concat();
        for (name, v) in [(lo_name, lo), (hi_name, hi)] {
            if let Some(x) = v.filter(|x| !x.is_finite()) {
                let what = format!("a finite value in {unit}");
                return Err(cx.invalid(&at(name), name, &what, format!("{x:?}")));
            }
        }
        if let (Some(lo), Some(hi)) = (lo, hi) {
            if lo >= hi {
                let what = format!("a value above {lo_name} = {lo} {unit}");
                return Err(cx.invalid(&at(hi_name), hi_name, &what, format!("{hi:?}")));
            }
        }
    }
    if let Some(x) = m.itse_max_cm2_s2.filter(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(cx.invalid(
            &[Key("faults"), Key("must_hold"), Key("itse_max_cm2_s2")],
            "itse_max_cm2_s2",
            "a finite value >= 0 in cm^2 s^2",
            format!("{x:?}"),
        ));
    }
    Ok(())
}

/// Which side of the plant/controller link a link fault acts on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Sensor samples on their way to the controller.
    PlantToController,
    /// Commands on their way to the plant.
    ControllerToPlant,
}

/// A fault with its parameters in control periods and native units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    // Link.
    /// `delay`: every frame sent in the window arrives `periods` periods later.
    Delay {
        /// Extra delay, `round(delay_s / h)`, 1 to [`MAX_LINK_PERIODS`] periods.
        periods: u64,
    },
    /// `jitter`: every frame sent in the window arrives 0 to `max_periods` periods later
    /// (uniform per frame).
    Jitter {
        /// Largest extra delay, `round(jitter_s / h)`, 1 to [`MAX_LINK_PERIODS`] periods.
        max_periods: u64,
    },
    /// `drop`: a frame is lost.
    Drop {
        /// Chance per frame, in [0, 1].
        probability: f64,
    },
    /// `duplicate`: a frame arrives twice; the receiver rejects the copy by sequence number.
    Duplicate {
        /// Chance per frame, in [0, 1].
        probability: f64,
    },
    /// `reorder`: a frame arrives one period late, after that period's frame, and is rejected
    /// as older.
    Reorder {
        /// Chance per frame, in [0, 1].
        probability: f64,
    },
    /// `stale`: the frame sent `age_periods` ago is sent again in place of this one (which is
    /// lost) and rejected as stale.
    Stale {
        /// Chance per frame, in [0, 1].
        probability: f64,
        /// Age of the replayed frame, `round(age_s / h)`, 1 to [`MAX_LINK_PERIODS`] periods.
        age_periods: u64,
    },
    /// `frozen`: the payload stays what it was when the window opened; the sequence number
    /// counts on, so the receiver takes it as new.
    Frozen,
    // Sensor.
    /// `stuck`: the probe reads what it read in the window's first period.
    Stuck,
    /// `bias`: an offset on the reading.
    Bias {
        /// Added to every reading in the window, cm (any finite value).
        bias_cm: f64,
    },
    /// `spike`: now and then the reading jumps by a fixed amount, either way.
    Spike {
        /// Chance per period, in [0, 1].
        probability: f64,
        /// Size of a spike, cm (> 0); the sign is drawn per spike.
        amplitude_cm: f64,
    },
    /// `noise_burst`: extra white Gaussian noise on the reading.
    NoiseBurst {
        /// Its standard deviation, cm (> 0).
        sigma_cm: f64,
    },
    /// `dropout`: now and then the reading is missing (NaN).
    Dropout {
        /// Chance per period, in [0, 1].
        probability: f64,
    },
    /// `out_of_range`: the probe reads a fixed value.
    OutOfRange {
        /// The reading in the window, cm (any finite value; outside `[faults]
        /// valid_level_*_cm` the controller rejects it).
        value_cm: f64,
    },
    /// `nan`: the probe reads NaN.
    Nan,
    // Actuator and plant.
    /// `stall`: the rotor stops where it is when the window opens; every step commanded in the
    /// window is lost for good (the stepper is open loop).
    Stall,
    /// `missed_steps`: while the command moves, some of each period's steps are lost for good.
    MissedSteps {
        /// Most steps lost per period (> 0), never more than the period's move.
        steps_per_period: i64,
    },
    /// `end_stop`: a spurious end stop the crest cannot pass, from the side it is on when the
    /// window opens.
    EndStop {
        /// Its position \[steps\].
        steps: i64,
    },
    /// `pump_trip`: no pump flow in the window, then a linear ramp back to rated flow.
    PumpTrip {
        /// Length of the ramp, `round(restart_ramp_s / h)` periods (0: back at once).
        restart_ramp_periods: u64,
    },
}

impl FaultKind {
    /// The name used in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Delay { .. } => "delay",
            FaultKind::Jitter { .. } => "jitter",
            FaultKind::Drop { .. } => "drop",
            FaultKind::Duplicate { .. } => "duplicate",
            FaultKind::Reorder { .. } => "reorder",
            FaultKind::Stale { .. } => "stale",
            FaultKind::Frozen => "frozen",
            FaultKind::Stuck => "stuck",
            FaultKind::Bias { .. } => "bias",
            FaultKind::Spike { .. } => "spike",
            FaultKind::NoiseBurst { .. } => "noise_burst",
            FaultKind::Dropout { .. } => "dropout",
            FaultKind::OutOfRange { .. } => "out_of_range",
            FaultKind::Nan => "nan",
            FaultKind::Stall => "stall",
            FaultKind::MissedSteps { .. } => "missed_steps",
            FaultKind::EndStop { .. } => "end_stop",
            FaultKind::PumpTrip { .. } => "pump_trip",
        }
    }
    /// Whether the fault makes the reading unusable (what `safe_state_within_periods` watches).
    pub fn corrupts_reading(&self) -> bool {
        matches!(
            self,
            FaultKind::Nan | FaultKind::Dropout { .. } | FaultKind::OutOfRange { .. }
        )
    }
}

/// What a fault acts on.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// One direction of the plant/controller link (link kinds).
    Link(Direction),
    /// Index of the sensor in the model's order, and its name.
    Sensor(usize, String),
    /// The weir drive, between the command and the stepper (stall, missed_steps, end_stop).
    Drive,
    /// The pump (pump_trip).
    Pump,
}

/// One compiled fault: active in periods `start_k <= k < end_k`; bit `index` in the masks.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// Position of the `[[fault]]` table in the scenario, 0 first (< [`MAX_FAULTS`]).
    pub index: usize,
    /// What the fault does, its parameters in control periods and native units.
    pub kind: FaultKind,
    /// What it acts on.
    pub target: Target,
    /// First period of the window, `round(start_s / h)`.
    pub start_k: u64,
    /// First period after the window, `round(end_s / h)`, at least `start_k + 1`.
    pub end_k: u64,
    /// The window as written, s (for tables).
    pub start_s: f64,
    /// End of the window as written (or `start_s + duration_s`), s.
    pub end_s: f64,
}

impl Fault {
    /// Whether period `k` is inside the window, `start_k <= k < end_k`.
    #[inline]
    pub fn active(&self, k: u64) -> bool {
        self.start_k <= k && k < self.end_k
    }
    /// Whether the fault is on or still recovering (a tripped pump ramping back up) in period
    /// `k`: the recording's `fault_active` bit.
    #[inline]
    pub fn on_or_recovering(&self, k: u64) -> bool {
        match self.kind {
            FaultKind::PumpTrip {
                restart_ramp_periods,
            } => self.start_k <= k && k < self.end_k + restart_ramp_periods,
            _ => self.active(k),
        }
    }
    /// The fault's bit in the recording's `fault_active` and `fault_effect` masks,
    /// `1 << index`.
    #[inline]
    pub fn bit(&self) -> u32 {
        1 << self.index
    }
    /// `kind on target`, for messages and tables.
    pub fn label(&self) -> String {
        let t = match &self.target {
            Target::Link(Direction::PlantToController) => "plant_to_controller".to_string(),
            Target::Link(Direction::ControllerToPlant) => "controller_to_plant".to_string(),
            Target::Sensor(_, n) => n.clone(),
            Target::Drive => "drive".into(),
            Target::Pump => "pump".into(),
        };
        format!("{} on {t}", self.kind.name())
    }
}

/// A validation failure: byte offset in the scenario text and message (the scenario parser turns
/// it into file:line:col).
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError {
    /// Byte offset in the scenario text of the offending value (of the table's `kind` for a
    /// missing parameter, of its `start_s` for a missing window end).
    pub offset: usize,
    /// The field, what was expected and what was found.
    pub message: String,
}

const LINK: &[&str] = &[
    "delay",
    "jitter",
    "drop",
    "duplicate",
    "reorder",
    "stale",
    "frozen",
];
const SENSOR: &[&str] = &[
    "stuck",
    "bias",
    "spike",
    "noise_burst",
    "dropout",
    "out_of_range",
    "nan",
];
const DRIVE: &[&str] = &["stall", "missed_steps", "end_stop"];

/// Parameters each kind needs (all others must be absent).
fn params_of(kind: &str) -> &'static [&'static str] {
    match kind {
        "delay" => &["delay_s"],
        "jitter" => &["jitter_s"],
        "drop" | "duplicate" | "reorder" | "dropout" => &["probability"],
        "stale" => &["probability", "age_s"],
        "bias" => &["bias_cm"],
        "spike" => &["probability", "amplitude_cm"],
        "noise_burst" => &["sigma_cm"],
        "out_of_range" => &["value_cm"],
        "missed_steps" => &["missed_steps_per_period"],
        "end_stop" => &["end_stop_steps"],
        "pump_trip" => &["restart_ramp_s"],
        _ => &[],
    }
}

/// Checks one `[[fault]]` and compiles it for control period `h_s` in a run of `duration_s`.
/// `sensors` are the model's sensor names and units, in order.
pub fn compile(
    f: &FaultSpec,
    index: usize,
    h_s: f64,
    duration_s: f64,
    sensors: &[(String, &str)],
) -> Result<Fault, SpecError> {
    let err = |span: std::ops::Range<usize>, message: String| SpecError {
        offset: span.start,
        message,
    };
    let kind = f.kind.get_ref().as_str();
    let all: Vec<&str> = LINK
        .iter()
        .chain(SENSOR)
        .chain(DRIVE)
        .chain(["pump_trip"].iter())
        .copied()
        .collect();
    if !all.contains(&kind) {
        return Err(err(
            f.kind.span(),
            format!(
                "field `kind`: expected one of {}, found `{kind}`",
                all.join(", ")
            ),
        ));
    }
    let given: [(&str, Option<std::ops::Range<usize>>); 11] = [
        ("probability", f.probability.as_ref().map(|v| v.span())),
        ("delay_s", f.delay_s.as_ref().map(|v| v.span())),
        ("jitter_s", f.jitter_s.as_ref().map(|v| v.span())),
        ("age_s", f.age_s.as_ref().map(|v| v.span())),
        ("bias_cm", f.bias_cm.as_ref().map(|v| v.span())),
        ("amplitude_cm", f.amplitude_cm.as_ref().map(|v| v.span())),
        ("sigma_cm", f.sigma_cm.as_ref().map(|v| v.span())),
        ("value_cm", f.value_cm.as_ref().map(|v| v.span())),
        (
            "missed_steps_per_period",
            f.missed_steps_per_period.as_ref().map(|v| v.span()),
        ),
        (
            "end_stop_steps",
            f.end_stop_steps.as_ref().map(|v| v.span()),
        ),
        (
            "restart_ramp_s",
            f.restart_ramp_s.as_ref().map(|v| v.span()),
        ),
    ];
    let needs = params_of(kind);
    for (name, span) in &given {
        match (span, needs.contains(name)) {
            (Some(s), false) => {
                return Err(err(
                    s.clone(),
                    format!("field `{name}`: expected no `{name}` for fault kind `{kind}`"),
                ))
            }
            (None, true) => {
                return Err(err(
                    f.kind.span(),
                    format!("field `{name}`: fault kind `{kind}` needs `{name}`"),
                ))
            }
            _ => {}
        }
    }
    // Window.
    let start = *f.start_s.get_ref();
    if !(start.is_finite() && start >= 0.0) {
        return Err(err(
            f.start_s.span(),
            format!("field `start_s`: expected a time >= 0 in s, found {start}"),
        ));
    }
    let end = match (&f.duration_s, &f.end_s) {
        (Some(d), None) => {
            let x = *d.get_ref();
            if !(x.is_finite() && x > 0.0) {
                return Err(err(
                    d.span(),
                    format!("field `duration_s`: expected a positive duration in s, found {x}"),
                ));
            }
            start + x
        }
        (None, Some(e)) => {
            let x = *e.get_ref();
            if !(x.is_finite() && x > start) {
                return Err(err(
                    e.span(),
                    format!("field `end_s`: expected a time after start_s = {start} s, found {x}"),
                ));
            }
            x
        }
        _ => {
            return Err(err(
                f.start_s.span(),
                "expected exactly one of `duration_s` and `end_s`".into(),
            ))
        }
    };
    if start >= duration_s {
        return Err(err(
            f.start_s.span(),
            format!("field `start_s`: expected a time inside the run (< duration_s = {duration_s} s), found {start}"),
        ));
    }
    let start_k = (start / h_s).round() as u64;
    let end_k = ((end / h_s).round() as u64).max(start_k + 1);
    // Target.
    let tgt = f.target.get_ref().as_str();
    let target = if LINK.contains(&kind) {
        match tgt {
            "plant_to_controller" => Target::Link(Direction::PlantToController),
            "controller_to_plant" => Target::Link(Direction::ControllerToPlant),
            _ => {
                return Err(err(
                    f.target.span(),
                    format!("field `target`: expected `plant_to_controller` or `controller_to_plant` for link fault `{kind}`, found `{tgt}`"),
                ))
            }
        }
    } else if SENSOR.contains(&kind) {
        match sensors.iter().position(|(n, _)| n == tgt) {
            Some(i) if sensors[i].1 == "cm" => Target::Sensor(i, tgt.to_string()),
            Some(i) => {
                return Err(err(
                    f.target.span(),
                    format!(
                        "field `target`: sensor faults act on level probes (cm); `{tgt}` reads {}",
                        sensors[i].1
                    ),
                ))
            }
            None => {
                return Err(err(
                    f.target.span(),
                    format!(
                    "field `target`: expected a sensor of the model (one of: {}), found `{tgt}`",
                    sensors
                        .iter()
                        .map(|s| s.0.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                ))
            }
        }
    } else if DRIVE.contains(&kind) {
        if tgt != "drive" {
            return Err(err(
                f.target.span(),
                format!("field `target`: expected `drive` for fault `{kind}`, found `{tgt}`"),
            ));
        }
        Target::Drive
    } else {
        if tgt != "pump" {
            return Err(err(
                f.target.span(),
                format!("field `target`: expected `pump` for fault `{kind}`, found `{tgt}`"),
            ));
        }
        Target::Pump
    };
    // Parameters.
    let prob = || -> Result<f64, SpecError> {
        let v = f.probability.as_ref().expect("checked above");
        let p = *v.get_ref();
        if (0.0..=1.0).contains(&p) {
            Ok(p)
        } else {
            Err(err(
                v.span(),
                format!("field `probability`: expected a probability in [0, 1], found {p}"),
            ))
        }
    };
    let periods = |v: &Option<Spanned<f64>>, name: &str, min: u64| -> Result<u64, SpecError> {
        let v = v.as_ref().expect("checked above");
        let x = *v.get_ref();
        let n = (x / h_s).round();
        if !(x.is_finite() && x >= 0.0 && n >= min as f64 && n <= MAX_LINK_PERIODS as f64) {
            return Err(err(
                v.span(),
                format!(
                    "field `{name}`: expected {min} to {MAX_LINK_PERIODS} control periods (h = {h_s} s), found {x} s"
                ),
            ));
        }
        Ok(n as u64)
    };
    let finite = |v: &Option<Spanned<f64>>, name: &str, positive: bool| -> Result<f64, SpecError> {
        let v = v.as_ref().expect("checked above");
        let x = *v.get_ref();
        if x.is_finite() && (!positive || x > 0.0) {
            Ok(x)
        } else {
            Err(err(
                v.span(),
                format!(
                    "field `{name}`: expected a {} value in cm, found {x}",
                    if positive { "positive" } else { "finite" }
                ),
            ))
        }
    };
    let kind = match kind {
        "delay" => FaultKind::Delay {
            periods: periods(&f.delay_s, "delay_s", 1)?,
        },
        "jitter" => FaultKind::Jitter {
            max_periods: periods(&f.jitter_s, "jitter_s", 1)?,
        },
        "drop" => FaultKind::Drop {
            probability: prob()?,
        },
        "duplicate" => FaultKind::Duplicate {
            probability: prob()?,
        },
        "reorder" => FaultKind::Reorder {
            probability: prob()?,
        },
        "stale" => FaultKind::Stale {
            probability: prob()?,
            age_periods: periods(&f.age_s, "age_s", 1)?,
        },
        "frozen" => FaultKind::Frozen,
        "stuck" => FaultKind::Stuck,
        "bias" => FaultKind::Bias {
            bias_cm: finite(&f.bias_cm, "bias_cm", false)?,
        },
        "spike" => FaultKind::Spike {
            probability: prob()?,
            amplitude_cm: finite(&f.amplitude_cm, "amplitude_cm", true)?,
        },
        "noise_burst" => FaultKind::NoiseBurst {
            sigma_cm: finite(&f.sigma_cm, "sigma_cm", true)?,
        },
        "dropout" => FaultKind::Dropout {
            probability: prob()?,
        },
        "out_of_range" => FaultKind::OutOfRange {
            value_cm: finite(&f.value_cm, "value_cm", false)?,
        },
        "nan" => FaultKind::Nan,
        "stall" => FaultKind::Stall,
        "missed_steps" => {
            let v = f.missed_steps_per_period.as_ref().expect("checked above");
            if *v.get_ref() <= 0 {
                return Err(err(
                    v.span(),
                    format!(
                        "field `missed_steps_per_period`: expected a positive number of steps, found {}",
                        v.get_ref()
                    ),
                ));
            }
            FaultKind::MissedSteps {
                steps_per_period: *v.get_ref(),
            }
        }
        "end_stop" => FaultKind::EndStop {
            steps: *f.end_stop_steps.as_ref().expect("checked above").get_ref(),
        },
        _ => {
            let v = f.restart_ramp_s.as_ref().expect("checked above");
            let x = *v.get_ref();
            if !(x.is_finite() && x >= 0.0) {
                return Err(err(
                    v.span(),
                    format!("field `restart_ramp_s`: expected a time >= 0 in s, found {x}"),
                ));
            }
            FaultKind::PumpTrip {
                restart_ramp_periods: (x / h_s).round() as u64,
            }
        }
    };
    Ok(Fault {
        index,
        kind,
        target,
        start_k,
        end_k,
        start_s: start,
        end_s: end,
    })
}
