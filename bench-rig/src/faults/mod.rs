//! Fault injection, scripted in scenarios and timestamped in the recording.
//!
//! - `crate::scenario::fault_spec`: the `[[fault]]` and `[faults]` tables, their validation, the
//!   schedule in periods (part of the scenario format; re-exported here).
//! - [`link`]: [`FaultyController`], link faults on either direction for any `ControllerLink`.
//! - [`plant`]: [`FaultyPlant`], sensor and actuator faults for any `PlantLink`.
//! - this module: what a run's rows say about its faults ([`FaultTally`], fed by the same
//!   `Scoring` for every transport) and the `[faults.must_hold]` verdicts; the markdown table
//!   of docs/faults.md (`tidebench check --faults-table`) is [`crate::faults_table`].
//!
//! The decorators sit between `run::run_loop` and the real links, so the loop, the controller
//! and the transports do not change; a scenario without faults runs without them (its recording
//! and digest are exactly what they were).

pub mod link;
pub mod plant;

pub use crate::scenario::fault_spec::{
    Direction, Fault, FaultKind, FaultSettings, FaultSpec, MustHold, Target,
};
pub use link::{FaultyController, LinkCounters};
pub use plant::{fault_rng, ActuatorCounters, FaultyPlant};

use crate::scenario::{fault_spec, line_col, Scenario, ScenarioError};
use crate::verdict::Verdict;
use plant_emulator::Plant;
use serde::Serialize;

/// Whether the scenario scripts any fault or fault setting (then the fault layer is on).
pub fn enabled(sc: &Scenario) -> bool {
    !sc.file.faults.is_empty() || sc.file.fault_settings.is_some()
}

/// The scenario's faults compiled for its control period and the plant's sensors; errors carry
/// file:line:col.
pub fn compile_all(sc: &Scenario, plant: &Plant) -> Result<Vec<Fault>, ScenarioError> {
    let h = *sc.file.scenario.control_period_s.get_ref();
    let duration = *sc.file.scenario.duration_s.get_ref();
    let sensors: Vec<(String, &str)> = plant
        .sensors()
        .iter()
        .map(|c| (c.name.clone(), c.unit))
        .collect();
    let shown = sc.path.display().to_string();
    if sc.file.faults.len() > fault_spec::MAX_FAULTS {
        let (line, col) = line_col(&sc.text, sc.text.find("[[fault]]").unwrap_or(0));
        return Err(ScenarioError::Invalid {
            path: shown,
            line,
            col,
            message: format!(
                "expected at most {} [[fault]] tables, found {}",
                fault_spec::MAX_FAULTS,
                sc.file.faults.len()
            ),
        });
    }
    sc.file
        .faults
        .iter()
        .enumerate()
        .map(|(i, f)| {
            fault_spec::compile(f, i, h, duration, &sensors).map_err(|e| {
                let (line, col) = line_col(&sc.text, e.offset);
                ScenarioError::Invalid {
                    path: shown.clone(),
                    line,
                    col,
                    message: format!("[[fault]] {}: {}", i + 1, e.message),
                }
            })
        })
        .collect()
}

/// Wraps a run's two links in the fault layer for this scenario (the same call for every
/// transport: the `tidebench-plant` binary wraps its Zenoh controller link with it).
pub fn wrap<P: crate::transport::PlantLink, C: crate::transport::ControllerLink>(
    sc: &Scenario,
    plant: &Plant,
    plant_link: P,
    ctrl_link: C,
) -> Result<(FaultyPlant<P>, FaultyController<C>), ScenarioError> {
    let faults = compile_all(sc, plant)?;
    let seed = sc.file.scenario.seed;
    Ok((
        FaultyPlant::new(
            plant_link,
            &faults,
            seed,
            plant.truth_channels().len(),
            rotor_index(plant),
        ),
        FaultyController::new(
            ctrl_link,
            &faults,
            seed,
            plant.sensors().len(),
            valid_range_cm(sc),
        ),
    ))
}

/// The plausible range of the controlled reading from `[faults]` (unbounded when unset).
pub fn valid_range_cm(sc: &Scenario) -> (f64, f64) {
    let s = sc.file.fault_settings.as_ref();
    (
        s.and_then(|s| s.valid_level_min_cm)
            .unwrap_or(f64::NEG_INFINITY),
        s.and_then(|s| s.valid_level_max_cm)
            .unwrap_or(f64::INFINITY),
    )
}

/// Index of the rotor position (steps) among the plant's truth channels.
pub fn rotor_index(plant: &Plant) -> Option<usize> {
    plant
        .truth_channels()
        .iter()
        .position(|c| c.unit == "steps")
}

/// Index of the crest travel (mm) among the plant's truth channels.
pub fn travel_index(plant: &Plant) -> Option<usize> {
    plant.truth_channels().iter().position(|c| c.unit == "mm")
}

/// How often one fault was on and acted, from the recorded masks.
#[derive(Clone, Debug, Serialize)]
pub struct FaultCount {
    /// Position of the `[[fault]]` table, 0 first (its bit in the masks).
    pub index: usize,
    /// `kind on target`, e.g. `drop on plant_to_controller`.
    pub label: String,
    /// Start of the window as written \[s\].
    pub start_s: f64,
    /// End of the window as written \[s\].
    pub end_s: f64,
    /// Periods with the fault's `fault_active` bit set: its window open (for a pump trip, also
    /// while the pump ramps back).
    pub active_periods: u64,
    /// Periods with its `fault_effect` bit set: it changed something (a frame, a reading, the
    /// drive, the pump flow).
    pub effect_periods: u64,
}

/// A run's fault record (summary.json `faults`).
#[derive(Clone, Debug, Serialize)]
pub struct FaultReport {
    /// Every fault of the scenario, in `[[fault]]` order.
    pub faults: Vec<FaultCount>,
    /// Periods whose applied command came from a non-finite value.
    pub nan_commands: u64,
    /// Lowest true crest travel over the run, mm (+infinity when the plant has no crest-travel
    /// truth channel; then `weir_within_travel` fails, with nothing to check).
    pub travel_min_mm: f64,
    /// Highest true crest travel over the run, mm (-infinity without that channel).
    pub travel_max_mm: f64,
    /// Longest time, in periods, from the start of a stretch of corrupted controlled readings to
    /// the last change of the command inside it (0: held from the first corrupted period on).
    pub max_periods_to_safe_state: u64,
    /// Control periods the tally saw (the run's periods).
    pub periods: u64,
    /// Periods whose controlled reading a corrupting fault (`nan`, `dropout`, `out_of_range`
    /// on the controlled sensor) changed: what `safe_state_within_periods` is checked over.
    pub corrupted_periods: u64,
    /// Counters of the fault layer itself (in-process runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<LinkCounters>,
    /// Counters of the sensor and actuator layer (in-process runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actuator: Option<ActuatorCounters>,
}

/// Accumulates a [`FaultReport`] from the rows, for every transport. No allocation per row.
pub struct FaultTally {
    faults: Vec<Fault>,
    active: Vec<u64>,
    effect: Vec<u64>,
    corrupt_mask: u32,
    travel_index: Option<usize>,
    nan_commands: u64,
    travel_min_mm: f64,
    travel_max_mm: f64,
    prev_u: Option<i64>,
    run_pos: Option<u64>,
    max_to_safe: u64,
    periods: u64,
    corrupted: u64,
}

impl FaultTally {
    /// A tally for the compiled `faults` of `sc` on `plant`: it watches the corrupting faults
    /// (nan, dropout, out_of_range) on the scenario's controlled sensor for
    /// `safe_state_within_periods`, and the plant's crest-travel truth channel.
    pub fn new(sc: &Scenario, plant: &Plant, faults: Vec<Fault>) -> FaultTally {
        let y = plant
            .sensors()
            .iter()
            .position(|c| &c.name == sc.file.scenario.controlled_sensor.get_ref());
        let corrupt_mask = faults
            .iter()
            .filter(|f| {
                f.kind.corrupts_reading()
                    && matches!(f.target, Target::Sensor(i, _) if Some(i) == y)
            })
            .fold(0, |m, f| m | f.bit());
        let n = faults.len();
        FaultTally {
            faults,
            active: vec![0; n],
            effect: vec![0; n],
            corrupt_mask,
            travel_index: travel_index(plant),
            nan_commands: 0,
            travel_min_mm: f64::INFINITY,
            travel_max_mm: f64::NEG_INFINITY,
            prev_u: None,
            run_pos: None,
            max_to_safe: 0,
            periods: 0,
            corrupted: 0,
        }
    }

    /// Counts one period from its masks, its command and its truth channels.
    pub fn row(&mut self, row: &crate::row::Row<'_>) {
        for (i, f) in self.faults.iter().enumerate() {
            self.active[i] += (row.fault_active & f.bit() != 0) as u64;
            self.effect[i] += (row.fault_effect & f.bit() != 0) as u64;
        }
        self.nan_commands += !row.out.u_unlimited.is_finite() as u64;
        if let Some(x) = self.travel_index.and_then(|i| row.truth.get(i)) {
            self.travel_min_mm = self.travel_min_mm.min(*x);
            self.travel_max_mm = self.travel_max_mm.max(*x);
        }
        let u = row.out.u.0;
        self.periods += 1;
        if row.fault_effect & self.corrupt_mask != 0 {
            self.corrupted += 1;
            let pos = self.run_pos.map(|p| p + 1).unwrap_or(0);
            self.run_pos = Some(pos);
            if self.prev_u.is_some_and(|p| p != u) {
                self.max_to_safe = self.max_to_safe.max(pos + 1);
            }
        } else {
            self.run_pos = None;
        }
        self.prev_u = Some(u);
    }

    /// The report of the rows so far; the layer's own counters (`link`, `actuator`) are left
    /// to the caller, which owns the decorators.
    pub fn finish(self) -> FaultReport {
        FaultReport {
            faults: self
                .faults
                .iter()
                .enumerate()
                .map(|(i, f)| FaultCount {
                    index: f.index,
                    label: f.label(),
                    start_s: f.start_s,
                    end_s: f.end_s,
                    active_periods: self.active[i],
                    effect_periods: self.effect[i],
                })
                .collect(),
            nan_commands: self.nan_commands,
            travel_min_mm: self.travel_min_mm,
            travel_max_mm: self.travel_max_mm,
            max_periods_to_safe_state: self.max_to_safe,
            periods: self.periods,
            corrupted_periods: self.corrupted,
            link: None,
            actuator: None,
        }
    }
}

/// The `[faults.must_hold]` verdicts of one controller's run.
/// `itse`: the run's metrics on the true (noise-free) error when the plant has it, else on the
/// measured one (a sensor fault corrupts the measured error itself); `true_itse_cm2_s2` is its
/// ITSE.
///
/// No invariant passes on nothing: each fails with its reason when the run had no period;
/// `weir_within_travel_mm` when the plant has no crest-travel channel to check;
/// `safe_state_within_periods` when no corrupting fault acted on the controlled reading (there
/// was nothing to hold); `true_itse_cm2_s2` when its window has too few valid samples
/// (`verdict::MIN_VALID_FRACTION`).
pub fn verdicts(
    sc: &Scenario,
    plant: &Plant,
    report: &FaultReport,
    itse: &reports::TrackingMetrics,
) -> Vec<Verdict> {
    let Some(m) = sc.file.fault_settings.as_ref().map(|s| &s.must_hold) else {
        return Vec::new();
    };
    let no_period = (report.periods == 0).then(|| "no control period was run".to_string());
    let mut v = Vec::new();
    let mut max = |check: &str, limit: f64, value: f64, why: Option<String>| {
        v.push(Verdict::at_most(
            check,
            limit,
            value,
            no_period.clone().or(why),
        ))
    };
    if m.no_nan_command {
        max("no_nan_command", 0.0, report.nan_commands as f64, None);
    }
    if m.weir_within_travel {
        let (lo, hi) = plant.travel_limits();
        let lo_mm = m
            .weir_travel_min_mm
            .unwrap_or(lo.0 as f64 / plant.steps_per_mm());
        let hi_mm = m
            .weir_travel_max_mm
            .unwrap_or(hi.0 as f64 / plant.steps_per_mm());
        // How far outside [lo, hi] the crest went, mm (0 inside).
        let out = (lo_mm - report.travel_min_mm)
            .max(report.travel_max_mm - hi_mm)
            .max(0.0);
        let why = travel_index(plant).is_none().then(|| {
            format!(
                "model `{}` has no crest-travel truth channel (mm): the travel cannot be checked",
                plant.name()
            )
        });
        max("weir_within_travel_mm", 0.0, out, why);
    }
    if let Some(n) = m.safe_state_within_periods {
        let why = (report.corrupted_periods == 0).then(|| {
            format!(
                "no corrupting fault (nan, dropout, out_of_range) acted on the controlled sensor `{}`: there was nothing to hold",
                sc.file.scenario.controlled_sensor.get_ref()
            )
        });
        max(
            "safe_state_within_periods",
            n as f64,
            report.max_periods_to_safe_state as f64,
            why,
        );
    }
    if let Some(limit) = m.itse_max_cm2_s2 {
        let why = crate::verdict::not_measured(itse, crate::verdict::Window::Run);
        max("true_itse_cm2_s2", limit, itse.itse_cm2_s2, why);
    }
    v
}
