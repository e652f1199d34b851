//! Sweeps: many runs of a scenario with plant parameters drawn from ranges and their own noise
//! seeds, in parallel on the local cores, gated on quantiles of the metrics. `--partition K/N`
//! runs the runs i with i mod N = K - 1, so N machines of any batch system each run a
//! deterministic share; `merge` joins the shares into the summary one machine would have written,
//! byte for byte (the summary holds no wall-clock figure).

use crate::laws::build_controller;
use crate::run::{prepare, Lockstep, Outcome, Row, RowSink};
use crate::scenario::{Scenario, SweepSpec};
use crate::summary::plant_for;
use crate::transport::{InProcessController, InProcessPlant};
use crate::verdict::{enough_valid, Window, MIN_VALID_FRACTION};
use plant_emulator::Plant;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reports::MetricsAccumulator;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use wire::Seconds;

/// One controller's figures in one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunFigures {
    /// The controller's name.
    pub controller: String,
    /// Every period was run (the plant stayed healthy).
    pub completed: bool,
    /// ITSE of the measured error over the periods run \[cm^2 s^2\].
    pub itse_cm2_s2: f64,
    /// Largest |yr - y| from `transient_s` on \[cm\].
    pub max_abs_error_after_transient_cm: f64,
    /// RMS of yr - y from `transient_s` on \[cm\].
    pub rms_error_after_transient_cm: f64,
    /// Total variation of the command \[steps\].
    pub tv_u_steps: f64,
    /// Periods run.
    pub samples: u64,
    /// Periods whose measured error was finite.
    pub valid_samples: u64,
    /// Periods from `transient_s` on.
    pub samples_after_transient: u64,
    /// Of those, the periods whose measured error was finite.
    pub valid_samples_after_transient: u64,
}

impl RunFigures {
    /// Whether this run measured `metric`: it completed and the metric's window has enough
    /// valid samples (`verdict::enough_valid`). A gate counts a run that did not as its worst
    /// value.
    pub fn measured(&self, metric: &str) -> bool {
        let (valid, of) = match Window::of_metric(metric) {
            Window::Run => (self.valid_samples, self.samples),
            Window::AfterTransient => (
                self.valid_samples_after_transient,
                self.samples_after_transient,
            ),
        };
        self.completed && enough_valid(valid, of)
    }
}

/// One run of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRun {
    /// Run index, 0 to `runs - 1`: its factor stream and its seed offset.
    pub i: u64,
    /// Its noise seed, the scenario's `seed` + i.
    pub seed: u64,
    /// The factor of each `[[sweep.parameter]]`, in their order.
    pub factors: Vec<f64>,
    /// Every controller of the scenario, in file order, on this run's plant.
    pub controllers: Vec<RunFigures>,
}

/// A share of a sweep (or all of it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepPart {
    /// The scenario's `name` (a merge refuses shares of another).
    pub scenario: String,
    /// Runs of the whole sweep.
    pub runs: u64,
    /// (K, N), 1-based K.
    pub partition: (u64, u64),
    /// The varied parameters, `component.field`, in `[[sweep.parameter]]` order.
    pub parameters: Vec<String>,
    /// This share's runs (i mod N = K - 1), by index.
    pub results: Vec<SweepRun>,
}

/// Quantiles of one metric of one controller.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// The controller's name.
    pub controller: String,
    /// The metric, as named in [`RunFigures`].
    pub metric: String,
    /// Median over the runs (nearest rank, non-finite values left out).
    pub p50: f64,
    /// 95th percentile over the runs.
    pub p95: f64,
    /// Worst run.
    pub max: f64,
    /// Runs of this controller that completed.
    pub completed: u64,
}

/// A gate's verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GateVerdict {
    /// The controller gated.
    pub controller: String,
    /// The metric gated.
    pub metric: String,
    /// The quantile gated, in (0, 1].
    pub quantile: f64,
    /// That quantile of the metric over the runs (nearest rank), a run that did not measure
    /// it (did not complete, too few valid samples in the metric's window, a non-finite value)
    /// counted as +infinity, the worst; +infinity when the quantile reaches such a run, NaN
    /// when the controller has no run.
    pub value: f64,
    /// The gate's limit.
    pub max: f64,
    /// `value <= max` (false for an infinite or NaN value); written `"verdict": "pass"|"fail"`.
    #[serde(rename = "verdict", serialize_with = "crate::verdict::pass_or_fail")]
    pub passed: bool,
    /// Runs of the controller that did not measure the metric, and so counted as the worst.
    pub unmeasured_runs: u64,
    /// Why the gate failed when the value alone does not say it (its quantile reaches a run
    /// that did not measure the metric, or there is no run); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
}

/// The sweep's summary: the same whether made at once or merged from shares.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// The scenario's `name`.
    pub scenario: String,
    /// Runs of the sweep.
    pub runs: u64,
    /// The varied parameters, `component.field`.
    pub parameters: Vec<String>,
    /// p50, p95 and max of every metric of every controller.
    pub spreads: Vec<Spread>,
    /// Every `[[sweep.gate]]`'s verdict.
    pub gates: Vec<GateVerdict>,
    /// `pass` when every gate passed, `fail` when one did not, `ungated` without gates (a
    /// sweep that was asked nothing has not passed).
    pub verdict: reports::verdict::Word,
    /// Every run, by index.
    pub results: Vec<SweepRun>,
}

/// Why a sweep could not be made or merged.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SweepError(pub String);

struct MetricsOnly {
    acc: MetricsAccumulator,
    h: Seconds,
}

impl RowSink for MetricsOnly {
    type Error = std::convert::Infallible;
    fn row(&mut self, row: &Row<'_>) -> Result<(), Self::Error> {
        self.acc
            .push(row.t, row.reference.y_cm - row.y_cm, row.out.u, self.h);
        Ok(())
    }
}

/// Parses `K/N` (1 <= K <= N).
pub fn parse_partition(s: &str) -> Result<(u64, u64), SweepError> {
    let bad = || SweepError(format!("--partition `{s}`: expected K/N with 1 <= K <= N"));
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

fn spec(sc: &Scenario) -> Result<&SweepSpec, SweepError> {
    sc.file
        .sweep
        .as_ref()
        .ok_or_else(|| SweepError(format!("{}: no [sweep] table", sc.path.display())))
}

fn one_run(sc: &Scenario, base: &Plant, sw: &SweepSpec, i: u64) -> Result<SweepRun, SweepError> {
    let mut rng = ChaCha8Rng::seed_from_u64(sw.seed);
    rng.set_stream(i);
    let mut plant = base.clone();
    let mut factors = Vec::with_capacity(sw.parameters.len());
    for p in &sw.parameters {
        let f = p.min_factor + (p.max_factor - p.min_factor) * rng.gen::<f64>();
        plant = plant
            .with_scaled_parameter(&p.component, &p.field, f)
            .map_err(|e| {
                SweepError(format!(
                    "{}: [[sweep.parameter]] {}.{}: {e}",
                    sc.path.display(),
                    p.component,
                    p.field
                ))
            })?;
        factors.push(f);
    }
    let mut scn = sc.clone();
    scn.file.scenario.seed = sc.file.scenario.seed.wrapping_add(i);
    let mut controllers = Vec::new();
    for cs in &scn.file.controllers {
        let p = prepare(&scn, &plant).map_err(|e| SweepError(e.to_string()))?;
        let ctrl = build_controller(cs, p.limits).map_err(SweepError)?;
        let mut pl = InProcessPlant {
            plant: &plant,
            state: p.state,
        };
        let mut cl = InProcessController { controller: ctrl };
        let mut sink = MetricsOnly {
            acc: MetricsAccumulator::new(Seconds(scn.transient_s())),
            h: p.spec.h,
        };
        let mut sensors = vec![0.0; plant.sensors().len()];
        let mut truth = vec![0.0; plant.truth_channels().len()];
        let end = match crate::run::run_loop(
            &p.spec,
            &p.reference,
            &mut pl,
            &mut cl,
            &mut sink,
            &mut Lockstep,
            &mut sensors,
            &mut truth,
        ) {
            Ok(e) => e,
            Err(never) => match never {},
        };
        let m = sink.acc.finish();
        controllers.push(RunFigures {
            controller: cs.name.clone(),
            completed: end.outcome == Outcome::Completed,
            itse_cm2_s2: m.itse_cm2_s2,
            max_abs_error_after_transient_cm: m.max_abs_error_after_transient_cm,
            rms_error_after_transient_cm: m.rms_error_after_transient_cm,
            tv_u_steps: m.tv_u_steps,
            samples: m.samples,
            valid_samples: m.valid_samples(),
            samples_after_transient: m.samples_after_transient,
            valid_samples_after_transient: m.valid_samples_after_transient,
        });
    }
    Ok(SweepRun {
        i,
        seed: scn.file.scenario.seed,
        factors,
        controllers,
    })
}

/// Runs this partition's share of the sweep on `threads` threads.
pub fn run_part(
    sc: &Scenario,
    partition: (u64, u64),
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepPart, SweepError> {
    let sw = spec(sc)?;
    let base = plant_for(sc, None).map_err(|e| SweepError(e.to_string()))?;
    let (k, n) = partition;
    let mine: Vec<u64> = (0..sw.runs).filter(|i| i % n == k - 1).collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Result<SweepRun, SweepError>>> =
        Mutex::new(Vec::with_capacity(mine.len()));
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed);
                let Some(&i) = mine.get(j) else { break };
                let r = one_run(sc, &base, sw, i);
                if let Ok(mut v) = results.lock() {
                    v.push(r);
                }
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, mine.len());
            });
        }
    });
    let mut runs = Vec::with_capacity(mine.len());
    for r in results
        .into_inner()
        .map_err(|_| SweepError("a sweep thread panicked".into()))?
    {
        runs.push(r?);
    }
    runs.sort_by_key(|r| r.i);
    Ok(SweepPart {
        scenario: sc.file.scenario.name.clone(),
        runs: sw.runs,
        partition,
        parameters: sw
            .parameters
            .iter()
            .map(|p| format!("{}.{}", p.component, p.field))
            .collect(),
        results: runs,
    })
}

/// The quantile q of `v` (nearest rank on the sorted values; NaN if empty).
pub fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(|a, b| a.total_cmp(b));
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

/// The quantile q of a gate's values (nearest rank on the sorted values, +infinity kept: it is
/// a run that did not measure the metric; NaN if empty).
pub fn gate_quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s: Vec<f64> = v
        .iter()
        .map(|x| if x.is_nan() { f64::INFINITY } else { *x })
        .collect();
    s.sort_by(|a, b| a.total_cmp(b));
    let rank = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len());
    s[rank - 1]
}

fn metric(f: &RunFigures, name: &str) -> Option<f64> {
    Some(match name {
        "itse_cm2_s2" => f.itse_cm2_s2,
        "max_abs_error_after_transient_cm" => f.max_abs_error_after_transient_cm,
        "rms_error_after_transient_cm" => f.rms_error_after_transient_cm,
        "tv_u_steps" => f.tv_u_steps,
        _ => return None,
    })
}

/// Joins shares (any order) into the summary; every run index must appear exactly once.
pub fn merge(sc: &Scenario, parts: &[SweepPart]) -> Result<SweepSummary, SweepError> {
    let sw = spec(sc)?;
    let mut results: Vec<SweepRun> = parts
        .iter()
        .flat_map(|p| p.results.iter().cloned())
        .collect();
    results.sort_by_key(|r| r.i);
    for (expected, r) in results.iter().enumerate() {
        if r.i != expected as u64 {
            return Err(SweepError(format!("the shares do not cover runs 0..{} exactly once (run {expected} missing or repeated)", sw.runs)));
        }
    }
    if results.len() as u64 != sw.runs {
        return Err(SweepError(format!(
            "the shares hold {} of {} runs",
            results.len(),
            sw.runs
        )));
    }
    if parts.iter().any(|p| p.scenario != sc.file.scenario.name) {
        return Err(SweepError("the shares come from another scenario".into()));
    }
    let metrics = crate::scenario::SWEEP_GATE_METRICS;
    let mut spreads = Vec::new();
    for c in &sc.file.controllers {
        for &m in metrics {
            let vals: Vec<f64> = results
                .iter()
                .filter_map(|r| r.controllers.iter().find(|f| f.controller == c.name))
                .filter_map(|f| metric(f, m))
                .collect();
            let completed = results
                .iter()
                .filter_map(|r| r.controllers.iter().find(|f| f.controller == c.name))
                .filter(|f| f.completed)
                .count() as u64;
            spreads.push(Spread {
                controller: c.name.clone(),
                metric: m.into(),
                p50: quantile(&vals, 0.5),
                p95: quantile(&vals, 0.95),
                max: quantile(&vals, 1.0),
                completed,
            });
        }
    }
    let mut gates = Vec::new();
    for g in &sw.gates {
        if !metrics.contains(&g.metric.as_str()) {
            return Err(SweepError(format!(
                "[[sweep.gate]] metric `{}` is not one of {metrics:?}",
                g.metric
            )));
        }
        let figures: Vec<&RunFigures> = results
            .iter()
            .filter_map(|r| r.controllers.iter().find(|f| f.controller == g.controller))
            .collect();
        // A run that did not measure the metric is the worst run, never left out: a quantile
        // over the runs that happened to be measured would pass on nothing.
        let vals: Vec<f64> = figures
            .iter()
            .map(|f| match metric(f, &g.metric) {
                Some(x) if x.is_finite() && f.measured(&g.metric) => x,
                _ => f64::INFINITY,
            })
            .collect();
        let unmeasured = vals.iter().filter(|x| x.is_infinite()).count() as u64;
        let value = gate_quantile(&vals, g.quantile);
        let reason = if figures.is_empty() {
            Some(format!("no run of `{}`", g.controller))
        } else if value.is_infinite() {
            Some(format!(
                "the q = {} quantile reaches a run that did not measure `{}`: {unmeasured} of {} runs did not complete or had valid samples below {:.0} % of the window",
                g.quantile,
                g.metric,
                figures.len(),
                MIN_VALID_FRACTION * 100.0
            ))
        } else {
            None
        };
        gates.push(GateVerdict {
            controller: g.controller.clone(),
            metric: g.metric.clone(),
            quantile: g.quantile,
            value,
            max: g.max,
            passed: reason.is_none() && value <= g.max,
            unmeasured_runs: unmeasured,
            reason,
        });
    }
    Ok(SweepSummary {
        scenario: sc.file.scenario.name.clone(),
        runs: sw.runs,
        parameters: sw
            .parameters
            .iter()
            .map(|p| format!("{}.{}", p.component, p.field))
            .collect(),
        verdict: reports::verdict::Word::of_parts(
            gates.iter().map(|g| reports::verdict::Word::held(g.passed)),
        ),
        spreads,
        gates,
        results,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(|i| i as f64).collect();
        assert_eq!(quantile(&v, 0.95), 95.0);
        assert_eq!(quantile(&v, 0.5), 50.0);
        assert_eq!(quantile(&v, 1.0), 100.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn partitions_parse_and_reject_nonsense() {
        assert_eq!(parse_partition("2/4").unwrap(), (2, 4));
        for bad in ["0/4", "5/4", "a/b", "3", "1/0"] {
            assert!(parse_partition(bad).is_err(), "{bad}");
        }
    }
}
