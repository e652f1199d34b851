//! The loop: one control period at a time; in lockstep on simulated time, same result every run.
//! [`run_loop`] is generic over the transport ([`PlantLink`], [`ControllerLink`]), the clock
//! ([`Pacer`]) and where rows go ([`RowSink`]), so the Zenoh binaries run this same code.
//!
//! Per period k (t = k h): the plant is sensed, the reference sampled from its formula, the frame
//! handed to the controller link, the answer recorded and applied for h. Nothing allocates inside
//! the loop; the recording goes through a buffered writer.

pub use crate::row::{Row, RowSink};
pub use crate::scenario::names::{recording_file_name, slug};

use crate::laws::{build_controller, build_reference, initial_level_cm, AnyReference};
use crate::recording::{Recorder, RecorderOptions};
use crate::scenario::{ControllerSpec, Scenario};
use crate::transport::{
    ControllerLink, InProcessController, InProcessPlant, PlantLink, SensorFrame,
};
use controller::reference::Reference;
use controller::ActuatorLimits;
use plant_emulator::{Health, Plant, PlantState};
use reports::{MetricsAccumulator, TrackingMetrics};
use serde::Serialize;
use std::path::{Path, PathBuf};
use wire::{Seconds, Steps};

/// Why a run could not be made at all (as opposed to a run that ended early, which is data).
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scenario and the plant do not make a run: a controlled sensor the model lacks, a
    /// reference or controller that cannot be built, no equilibrium at the initial level, a
    /// fault that does not compile. The message names the scenario file.
    #[error("{0}")]
    Setup(String),
    /// The recording could not be created or written (an unwritable folder, a full disk).
    #[error("recording {path}: {source}")]
    Recording {
        /// The recording file.
        path: String,
        /// The writer's own error.
        #[source]
        source: std::io::Error,
    },
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Outcome {
    /// Every period was run.
    Completed,
    /// The plant reported a non-finite or out-of-range state; the run stopped there.
    PlantUnhealthy {
        /// End of the period in which the plant became unhealthy, (k + 1) h \[s\].
        t_s: f64,
        /// The plant's health report, e.g. which quantity left its range and its value.
        detail: String,
    },
    /// The link to the controller failed.
    LinkFailed {
        /// Time of the sample that got no answer, k h \[s\].
        t_s: f64,
        /// The link's error (a timeout, a closed session).
        detail: String,
    },
}

/// Everything a run of one controller produced.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerRun {
    /// The controller's `name` in the scenario.
    pub name: String,
    /// Its `kind` as the scenario spells it (`pi`, `ipi`, `ipi-delay`, ...).
    pub kind: String,
    /// How the run ended.
    pub outcome: Outcome,
    /// Metrics on the measured error yr - y (what a lab computes from its log).
    pub metrics: TrackingMetrics,
    /// Metrics on the true error yr - y_true (noise-free level; emulator only).
    pub true_error_metrics: Option<TrackingMetrics>,
    /// Wall-clock time the loop took \[s\], from the caller's [`WallClock`] (0 untimed).
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second (infinite when untimed).
    pub real_time_factor: f64,
    /// FNV-1a digest of every recorded value's bits: equal digests, identical recordings.
    pub digest: String,
    /// File name of the recording in the run's folder, `recording-<slug>.csv`.
    pub recording: String,
    /// Periods in which the command hit a rate or position limit.
    pub saturated_periods: u64,
    /// Samples the controller rejected as invalid.
    pub invalid_samples: u64,
    /// Periods that ended with the drive at an end stop.
    pub end_stop_periods: u64,
    /// HIL runs only: the transport, its mode and its timing (deadline misses, late commands,
    /// tick jitter, round-trip percentiles), as the plant emulator measured them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link: Option<serde_json::Value>,
    /// Scenarios with faults only: how often each was on and acted, and what the invariants
    /// measure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub faults: Option<crate::faults::FaultReport>,
}

/// Actuator limits: the drive's own, narrowed by the scenario's `[limits]`.
pub fn limits_for(sc: &Scenario, plant: &Plant) -> ActuatorLimits {
    let (min, max) = plant.travel_limits();
    let mut l = ActuatorLimits {
        min,
        max,
        max_rate_steps_per_s: plant.max_step_rate_steps_per_s(),
    };
    if let Some(s) = &sc.file.limits {
        if let Some(v) = s.min_steps {
            l.min = Steps(v.max(min.0));
        }
        if let Some(v) = s.max_steps {
            l.max = Steps(v.min(max.0));
        }
        if let Some(v) = s.max_rate_steps_per_s {
            l.max_rate_steps_per_s = v.min(l.max_rate_steps_per_s);
        }
    }
    l
}

/// Index of the truth channel that holds the noise-free controlled level, if the plant has one.
pub fn true_level_index(plant: &Plant, sensor: &str) -> Option<usize> {
    plant.truth_index_of_sensor(sensor)
}

/// The clock seam: lockstep never waits; a real-time pacer (in the binaries, which own the wall
/// clock) sleeps until period `k` is due.
pub trait Pacer {
    /// Returns when period `k` (0 first) is due: at once in lockstep, at its start on the wall
    /// clock in real time.
    fn tick(&mut self, k: u64);
}

/// Simulated time: every period is due at once.
pub struct Lockstep;

impl Pacer for Lockstep {
    #[inline]
    fn tick(&mut self, _k: u64) {}
}

/// What the loop needs to know of a scenario besides the plant and the controller.
#[derive(Clone, Copy, Debug)]
pub struct LoopSpec {
    /// Control period h.
    pub h: Seconds,
    /// Periods to run: `duration_s / h`, rounded.
    pub periods: u64,
    /// Index of the controlled sensor in the model's sensor order.
    pub y_index: usize,
    /// The command that holds the initial state (bumpless start).
    pub u0: Steps,
}

/// Why the loop stopped early (or `Completed`), and how many periods it recorded.
#[derive(Clone, Debug)]
pub struct LoopEnd {
    /// How the loop ended.
    pub outcome: Outcome,
    /// Periods handed to the sink: all of them when completed; with an unhealthy plant, up to
    /// and including the period that made it so; with a failed link, those before the failure.
    pub periods_run: u64,
}

/// The loop, for every transport.
///
/// Per period k (t = k h): wait for the pacer, sense, sample the reference, exchange with the
/// controller (the first frame carries the bumpless reset to `spec.u0`), apply the answer for h,
/// hand the row to the sink. Allocates nothing itself; `sensors` and `truth` are the caller's
/// preallocated buffers (model order).
#[allow(clippy::too_many_arguments)]
pub fn run_loop<R, P, C, S, K>(
    spec: &LoopSpec,
    reference: &R,
    plant: &mut P,
    ctrl: &mut C,
    sink: &mut S,
    pacer: &mut K,
    sensors: &mut [f64],
    truth: &mut [f64],
) -> Result<LoopEnd, S::Error>
where
    R: Reference,
    P: PlantLink,
    C: ControllerLink,
    S: RowSink,
    K: Pacer,
{
    let h = spec.h;
    // One reading is taken and discarded before the loop (the noise stream of issue 2's runs).
    plant.sense(sensors);
    let mut outcome = Outcome::Completed;
    let mut k = 0;
    while k < spec.periods {
        pacer.tick(k);
        let t = Seconds(k as f64 * h.s());
        plant.begin_period(k);
        plant.sense(sensors);
        plant.truth(truth);
        let r = reference.sample(t);
        let y = sensors[spec.y_index];
        let frame = SensorFrame {
            seq: k,
            t,
            y_cm: y,
            reference: r,
            sensors,
            reset: if k == 0 { Some(spec.u0) } else { None },
            final_sample: k + 1 == spec.periods,
        };
        let cmd = match ctrl.exchange(&frame, h) {
            Ok(c) => c,
            Err(e) => {
                outcome = Outcome::LinkFailed {
                    t_s: t.s(),
                    detail: e.to_string(),
                };
                break;
            }
        };
        let out = cmd.output;
        let report = plant.apply(out.u, h);
        let (pa, pe) = plant.fault_bits();
        let (ca, ce) = ctrl.fault_bits();
        sink.row(&Row {
            k,
            t,
            reference: r,
            y_cm: y,
            out,
            sensors,
            truth,
            health: report.health,
            at_end_stop: report.at_end_stop,
            fault_active: pa | ca,
            fault_effect: pe | ce,
        })?;
        k += 1;
        if report.health != Health::Ok {
            outcome = Outcome::PlantUnhealthy {
                t_s: t.s() + h.s(),
                detail: format!("{:?}", report.health),
            };
            break;
        }
    }
    Ok(LoopEnd {
        outcome,
        periods_run: k,
    })
}

/// The bench's side of every row: the recording and the metrics, exactly as in process.
pub struct Scoring {
    rec: Recorder,
    path: PathBuf,
    file_name: String,
    h: Seconds,
    true_y_index: Option<usize>,
    acc: MetricsAccumulator,
    acc_true: MetricsAccumulator,
    saturated: u64,
    end_stops: u64,
    invalid: u64,
    faults: Option<crate::faults::FaultTally>,
}

impl Scoring {
    /// Creates `recording-<controller>.csv` in `out_dir`, flushed once per second of run time
    /// when `realtime`, every [`crate::recording::BLOCK_ROWS`] rows in lockstep.
    pub fn create(
        sc: &Scenario,
        plant: &Plant,
        controller_name: &str,
        out_dir: &Path,
        realtime: bool,
    ) -> Result<Scoring, RunError> {
        let h = Seconds(*sc.file.scenario.control_period_s.get_ref());
        let file_name = recording_file_name(controller_name);
        let path = out_dir.join(&file_name);
        let faults = if crate::faults::enabled(sc) {
            let f = crate::faults::compile_all(sc, plant)
                .map_err(|e| RunError::Setup(e.to_string()))?;
            Some(crate::faults::FaultTally::new(sc, plant, f))
        } else {
            None
        };
        let opts = RecorderOptions {
            fault_columns: faults.is_some(),
            ..if realtime {
                RecorderOptions::for_period(h)
            } else {
                RecorderOptions::for_lockstep()
            }
        };
        let rec = Recorder::create(&path, plant, opts).map_err(|source| RunError::Recording {
            path: path.display().to_string(),
            source,
        })?;
        let transient = Seconds(sc.transient_s());
        Ok(Scoring {
            rec,
            path,
            file_name,
            h,
            true_y_index: true_level_index(plant, sc.file.scenario.controlled_sensor.get_ref()),
            acc: MetricsAccumulator::new(transient),
            acc_true: MetricsAccumulator::new(transient),
            saturated: 0,
            end_stops: 0,
            invalid: 0,
            faults,
        })
    }

    /// Closes the recording and makes the run's record. `wall_time_s` is measured by the caller.
    pub fn finish(
        self,
        spec: &ControllerSpec,
        outcome: Outcome,
        wall_time_s: f64,
    ) -> Result<ControllerRun, RunError> {
        let end = self.rec.finish().map_err(|source| RunError::Recording {
            path: self.path.display().to_string(),
            source,
        })?;
        let metrics = self.acc.finish();
        Ok(ControllerRun {
            name: spec.name.clone(),
            kind: spec.kind.get_ref().clone(),
            outcome,
            real_time_factor: if wall_time_s > 0.0 {
                metrics.run_length_s / wall_time_s
            } else {
                f64::INFINITY
            },
            metrics,
            true_error_metrics: self.true_y_index.map(|_| self.acc_true.finish()),
            wall_time_s,
            digest: end.digest,
            recording: self.file_name,
            saturated_periods: self.saturated,
            invalid_samples: self.invalid,
            end_stop_periods: self.end_stops,
            link: None,
            faults: self.faults.map(|t| t.finish()),
        })
    }
}

impl RowSink for Scoring {
    type Error = RunError;

    fn row(&mut self, row: &Row<'_>) -> Result<(), RunError> {
        let (t, h, out) = (row.t, self.h, row.out);
        let r = row.reference;
        self.acc.push(t, r.y_cm - row.y_cm, out.u, h);
        if let Some(i) = self.true_y_index {
            self.acc_true.push(t, r.y_cm - row.truth[i], out.u, h);
        }
        self.saturated += out.saturated as u64;
        self.invalid += !out.sample_valid as u64;
        self.end_stops += row.at_end_stop as u64;
        if let Some(f) = self.faults.as_mut() {
            f.row(row);
        }
        self.rec
            .record(row, 0)
            .map_err(|source| RunError::Recording {
                path: self.path.display().to_string(),
                source,
            })
    }
}

/// Everything the loop needs from a scenario and its plant, checked.
pub struct Prepared {
    /// Period, run length, controlled sensor and bumpless start command.
    pub spec: LoopSpec,
    /// The scenario's reference.
    pub reference: AnyReference,
    /// The controller's actuator limits ([`limits_for`]).
    pub limits: ActuatorLimits,
    /// The plant at rest at the initial level, its noise seeded with the scenario seed.
    pub state: PlantState,
}

/// Builds the loop's inputs: the controlled sensor, the reference, the limits and the plant at
/// its initial equilibrium (with the command that holds it).
pub fn prepare(sc: &Scenario, plant: &Plant) -> Result<Prepared, RunError> {
    let h = Seconds(*sc.file.scenario.control_period_s.get_ref());
    let duration = *sc.file.scenario.duration_s.get_ref();
    let periods = (duration / h.s()).round() as u64;
    let sensor = sc.file.scenario.controlled_sensor.get_ref();
    let y_index = plant
        .sensors()
        .iter()
        .position(|c| &c.name == sensor)
        .ok_or_else(|| {
            RunError::Setup(format!(
                "{}: controlled_sensor `{sensor}` is not a sensor of model `{}` (it has: {})",
                sc.path.display(),
                plant.name(),
                plant
                    .sensors()
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
    let reference = build_reference(&sc.file.reference)
        .map_err(|e| RunError::Setup(format!("{}: {e}", sc.path.display())))?;
    let limits = limits_for(sc, plant);
    let level0 =
        initial_level_cm(sc).map_err(|e| RunError::Setup(format!("{}: {e}", sc.path.display())))?;
    let (state, u0) = plant
        .equilibrium(level0, sc.file.scenario.seed)
        .map_err(|e| {
            RunError::Setup(format!(
                "{}: initial_level_cm {level0}: {e}",
                sc.path.display()
            ))
        })?;
    Ok(Prepared {
        spec: LoopSpec {
            h,
            periods,
            y_index,
            u0,
        },
        reference,
        limits,
        state,
    })
}

/// The wall-clock seam. The library never reads the wall clock: a caller that wants the
/// real-time factor passes one (the `tidebench` CLI's reads `std::time::Instant`); without one
/// ([`NoWallClock`]) a run reports `wall_time_s` 0 and an infinite real-time factor.
pub trait WallClock {
    /// Seconds from an arbitrary origin, never decreasing.
    fn now_s(&self) -> f64;
}

/// No wall clock: nothing is timed.
pub struct NoWallClock;

impl WallClock for NoWallClock {
    fn now_s(&self) -> f64 {
        0.0
    }
}

/// Runs one controller of the scenario in lockstep and writes its recording into `out_dir`
/// (untimed: [`run_controller_timed`] with [`NoWallClock`]).
pub fn run_controller(
    sc: &Scenario,
    plant: &Plant,
    spec: &ControllerSpec,
    out_dir: &Path,
) -> Result<ControllerRun, RunError> {
    run_controller_timed(sc, plant, spec, out_dir, &NoWallClock)
}

/// [`run_controller`], with the loop's wall time read from `clock`.
pub fn run_controller_timed(
    sc: &Scenario,
    plant: &Plant,
    spec: &ControllerSpec,
    out_dir: &Path,
    clock: &dyn WallClock,
) -> Result<ControllerRun, RunError> {
    let p = prepare(sc, plant)?;
    let ctrl = build_controller(spec, p.limits)
        .map_err(|e| RunError::Setup(format!("{}: {e}", sc.path.display())))?;
    let mut plant_link = InProcessPlant {
        plant,
        state: p.state,
    };
    let mut ctrl_link = InProcessController { controller: ctrl };
    let mut scoring = Scoring::create(sc, plant, &spec.name, out_dir, false)?;
    let mut sensors = vec![0.0; plant.sensors().len()];
    let mut truth = vec![0.0; plant.truth_channels().len()];
    if crate::faults::enabled(sc) {
        let (mut fp, mut fc) = crate::faults::wrap(sc, plant, plant_link, ctrl_link)
            .map_err(|e| RunError::Setup(e.to_string()))?;
        let started = clock.now_s();
        let end = run_loop(
            &p.spec,
            &p.reference,
            &mut fp,
            &mut fc,
            &mut scoring,
            &mut Lockstep,
            &mut sensors,
            &mut truth,
        )?;
        let wall = clock.now_s() - started;
        let mut run = scoring.finish(spec, end.outcome, wall)?;
        if let Some(f) = run.faults.as_mut() {
            f.link = Some(fc.counters);
            f.actuator = Some(fp.counters);
        }
        return Ok(run);
    }
    let started = clock.now_s();
    let end = run_loop(
        &p.spec,
        &p.reference,
        &mut plant_link,
        &mut ctrl_link,
        &mut scoring,
        &mut Lockstep,
        &mut sensors,
        &mut truth,
    )?;
    let wall = clock.now_s() - started;
    scoring.finish(spec, end.outcome, wall)
}
