//! No gate passes on nothing: every gate kind the summary evaluates (thresholds, `[[compare]]`,
//! `[faults.must_hold]`, sweep quantile gates) fails, with its reason, over an empty or
//! all-invalid window; and passes over a measured one (the instrument can tell).

use crate::common::{repo, tmp};
use bench_rig::faults::{self, FaultReport};
use bench_rig::run::{run_controller, Outcome};
use bench_rig::scenario::{self, Scenario};
use bench_rig::summary::{plant_for, run_scenario_with};
use bench_rig::sweep::{self, RunFigures, SweepPart, SweepRun};
use bench_rig::verdict::{self, not_measured, Window};
use reports::{MetricsAccumulator, TrackingMetrics};
use wire::{Seconds, Steps};

/// `n` periods of h = 0.1 s, transient at 1 s, with errors `e(k)`.
fn metrics(n: u64, e: impl Fn(u64) -> f64) -> TrackingMetrics {
    let mut m = MetricsAccumulator::new(Seconds(1.0));
    for k in 0..n {
        m.push(Seconds(k as f64 * 0.1), e(k), Steps(0), Seconds(0.1));
    }
    m.finish()
}

#[test]
fn a_window_all_invalid_or_empty_or_below_95_percent_valid_is_not_a_measurement() {
    let full = metrics(100, |_| 0.01);
    assert_eq!(not_measured(&full, Window::Run), None);
    assert_eq!(not_measured(&full, Window::AfterTransient), None);
    assert!(verdict::valid_samples(&full).passed);

    let nan = metrics(100, |_| f64::NAN);
    assert_eq!(nan.itse_cm2_s2, 0.0, "the figure a gate used to pass on");
    assert_eq!(
        not_measured(&nan, Window::Run).as_deref(),
        Some("valid samples 0 of 100 (min 95 %)")
    );
    let v = verdict::valid_samples(&nan);
    assert!(!v.passed && v.value == 1.0, "{v:?}");
    assert!(not_measured(&nan, Window::AfterTransient)
        .unwrap()
        .contains("0 of 90"));

    // 94 of 100 valid: below the floor; 95 of 100: at it.
    let six = metrics(100, |k| if k < 6 { f64::NAN } else { 0.01 });
    assert!(not_measured(&six, Window::Run).is_some());
    let five = metrics(100, |k| if k < 5 { f64::NAN } else { 0.01 });
    assert_eq!(not_measured(&five, Window::Run), None);

    // A run that ends before its transient: the after-transient window is empty.
    let short = metrics(5, |_| 0.01);
    assert_eq!(not_measured(&short, Window::Run), None);
    let why = not_measured(&short, Window::AfterTransient).unwrap();
    assert!(
        why.contains("0 of 0") && why.contains("transient_s = 1 s"),
        "{why}"
    );
    let none = metrics(0, |_| 0.01);
    assert!(!verdict::valid_samples(&none).passed);
}

const TWO_PIS: &str = r#"
[scenario]
name = "nothing"
model = "MODEL"
duration_s = 120.0
control_period_s = 0.1
seed = 2019
initial_level_cm = 33.5
transient_s = 60.0
controlled_sensor = "probe_inlet"

[reference]
kind = "sinusoid"
mean_cm = 33.5
amplitude_cm = 0.75
period_s = 480.0

[[controller]]
name = "A"
kind = "pi"
kp_steps_per_cm = 150000.0
ti_s = 7.0
[controller.thresholds]
itse_max_cm2_s2 = 1e9
max_abs_error_after_transient_cm = 10.0
rms_error_after_transient_cm = 10.0
tv_u_max_steps = 1e12
must_complete = false

[[controller]]
name = "B"
kind = "pi"
kp_steps_per_cm = 150000.0
ti_s = 7.0
[controller.thresholds]
must_complete = false

[[compare]]
metric = "itse_cm2_s2"
numerator = "A"
denominator = "B"
min_ratio = 0.5
"#;

fn two_pis() -> Scenario {
    let model = repo().join("models/padova-flume.toml");
    let text = TWO_PIS.replace("MODEL", &model.display().to_string());
    scenario::parse(&text, &repo().join("scenarios/nothing.toml")).unwrap()
}

/// Runs the scenario with `edit` applied to every run the real loop made.
fn summary_with(
    tag: &str,
    edit: impl Fn(&mut bench_rig::run::ControllerRun),
) -> bench_rig::summary::Summary {
    let sc = two_pis();
    run_scenario_with(&sc, &tmp(tag), None, None, &mut |sc, plant, spec, dir| {
        let mut r = run_controller(sc, plant, spec, dir)?;
        edit(&mut r);
        Ok(r)
    })
    .unwrap()
}

#[test]
fn every_threshold_and_the_comparison_fail_with_the_reason_when_the_run_measured_nothing() {
    let good = summary_with("nothing-lib-good", |_| {});
    assert!(
        good.verdict == reports::verdict::Word::Pass,
        "the normal case: {:?}",
        bench_rig::summary::failures(&good)
    );
    assert!(good.comparisons[0].passed && good.comparisons[0].reason.is_none());

    // Every error non-finite (what a NaN reference made): the sums are 0.0, every figure
    // "holds" its limit by value; each verdict must fail, with the reason.
    let bad = summary_with("nothing-lib-nan", |r| {
        let n = r.metrics.samples;
        r.metrics = metrics(n, |_| f64::NAN);
    });
    assert_eq!(bad.verdict, reports::verdict::Word::Fail);
    let a = &bad.controllers[0];
    for check in [
        "itse_cm2_s2",
        "max_abs_error_after_transient_cm",
        "rms_error_after_transient_cm",
        "tv_u_steps",
        "invalid_sample_fraction",
    ] {
        let v = a.verdicts.iter().find(|v| v.check == check).unwrap();
        assert!(
            !v.passed
                && v.reason
                    .as_deref()
                    .is_some_and(|r| r.starts_with("valid samples") && r.contains(" 0 of ")),
            "{v:?}"
        );
    }
    // B has no threshold of its own, and still fails: its run measured nothing.
    assert_eq!(bad.controllers[1].verdict, reports::verdict::Word::Fail);
    let lines = bench_rig::summary::failures(&bad);
    assert!(
        lines.iter().any(
            |l| l == "nothing / B: invalid_sample_fraction: valid samples 0 of 1200 (min 95 %)"
        ),
        "{lines:?}"
    );
}

#[test]
fn a_comparison_whose_denominator_lost_half_its_samples_or_did_not_complete_fails_with_the_reason()
{
    // B's ITSE unchanged, its ratio still 1 >= 0.5: by value the comparison would pass.
    let half = summary_with("nothing-lib-half", |r| {
        if r.name == "B" {
            r.metrics.non_finite_errors = r.metrics.samples / 2;
        }
    });
    let c = &half.comparisons[0];
    assert!(c.ratio >= c.min_ratio, "{c:?}");
    assert!(!c.passed, "{c:?}");
    assert!(c
        .reason
        .as_deref()
        .unwrap()
        .contains("`B`: valid samples 600 of 1200"));

    let stopped = summary_with("nothing-lib-stopped", |r| {
        if r.name == "B" {
            r.outcome = Outcome::PlantUnhealthy {
                t_s: 120.0,
                detail: "test".into(),
            };
        }
    });
    let c = &stopped.comparisons[0];
    assert!(c.ratio >= c.min_ratio && !c.passed, "{c:?}");
    assert!(c
        .reason
        .as_deref()
        .unwrap()
        .contains("`B` did not complete"));
}

#[test]
fn a_fault_invariant_over_no_period_or_with_nothing_to_hold_fails_with_its_reason() {
    let sc = scenario::load(&repo().join("scenarios/faults-sensor.toml")).unwrap();
    let plant = plant_for(&sc, None).unwrap();
    let report = |periods: u64, corrupted: u64| FaultReport {
        faults: Vec::new(),
        nan_commands: 0,
        travel_min_mm: 10.0,
        travel_max_mm: 20.0,
        max_periods_to_safe_state: 0,
        periods,
        corrupted_periods: corrupted,
        link: None,
        actuator: None,
    };
    let measured = metrics(4800, |_| 0.01);
    let good = faults::verdicts(&sc, &plant, &report(4800, 100), &measured);
    assert_eq!(good.len(), 4);
    assert!(
        good.iter().all(|v| v.passed && v.reason.is_none()),
        "{good:?}"
    );

    let empty = faults::verdicts(&sc, &plant, &report(0, 0), &metrics(0, |_| 0.01));
    assert!(
        empty
            .iter()
            .all(|v| !v.passed && v.reason.as_deref() == Some("no control period was run")),
        "{empty:?}"
    );

    let unheld = faults::verdicts(&sc, &plant, &report(4800, 0), &measured);
    let safe = unheld
        .iter()
        .find(|v| v.check == "safe_state_within_periods")
        .unwrap();
    assert!(!safe.passed && safe.reason.as_deref().unwrap().contains("nothing to hold"));

    let nan = faults::verdicts(
        &sc,
        &plant,
        &report(4800, 100),
        &metrics(4800, |_| f64::NAN),
    );
    let itse = nan.iter().find(|v| v.check == "true_itse_cm2_s2").unwrap();
    assert!(itse.value == 0.0 && !itse.passed, "{itse:?}");
    assert!(itse
        .reason
        .as_deref()
        .unwrap()
        .contains("valid samples 0 of 4800"));
}

fn figures(completed: bool, itse: f64, valid: u64) -> RunFigures {
    RunFigures {
        controller: "i-PI (rule)".into(),
        completed,
        itse_cm2_s2: itse,
        max_abs_error_after_transient_cm: 0.05,
        rms_error_after_transient_cm: 0.02,
        tv_u_steps: 1000.0,
        samples: 14400,
        valid_samples: valid,
        samples_after_transient: 12000,
        valid_samples_after_transient: valid.min(12000),
    }
}

fn merged(runs: Vec<RunFigures>) -> sweep::SweepSummary {
    let n = runs.len();
    let text = std::fs::read_to_string(repo().join("scenarios/robustness.toml"))
        .unwrap()
        .replacen("runs = 200", &format!("runs = {n}"), 1);
    let sc = scenario::parse(&text, &repo().join("scenarios/robustness.toml")).unwrap();
    let part = SweepPart {
        scenario: "robustness".into(),
        runs: n as u64,
        partition: (1, 1),
        parameters: Vec::new(),
        results: runs
            .into_iter()
            .enumerate()
            .map(|(i, f)| SweepRun {
                i: i as u64,
                seed: i as u64,
                factors: Vec::new(),
                controllers: vec![f],
            })
            .collect(),
    };
    sweep::merge(&sc, &[part]).unwrap()
}

#[test]
fn a_sweep_gate_reaching_a_run_that_did_not_complete_or_measured_nothing_fails_with_the_reason() {
    // The shipped gate: i-PI's ITSE, q = 0.95, max 300.
    let good = merged((0..20).map(|_| figures(true, 100.0, 14400)).collect());
    assert!(
        good.verdict == reports::verdict::Word::Pass && good.gates[0].reason.is_none(),
        "{:?}",
        good.gates
    );

    // One run of 20 stopped early (its small ITSE over few periods): q = 0.95 is rank 19 of 20,
    // so the gate still passes on the 19 measured runs; two such runs reach it.
    let mut runs: Vec<RunFigures> = (0..20).map(|_| figures(true, 100.0, 14400)).collect();
    runs[3] = figures(false, 1.0, 14400);
    let one = merged(runs.clone());
    assert!(
        one.verdict == reports::verdict::Word::Pass && one.gates[0].unmeasured_runs == 1,
        "{:?}",
        one.gates
    );
    runs[7] = figures(true, 0.0, 0); // every error non-finite: ITSE 0.0
    let two = merged(runs);
    let g = &two.gates[0];
    assert!(!g.passed && g.value.is_infinite(), "{g:?}");
    assert!(
        g.reason.as_deref().unwrap().contains("2 of 20 runs"),
        "{g:?}"
    );

    // Every run's ITSE non-finite or unmeasured: a quantile over no finite value fails.
    let none = merged((0..4).map(|_| figures(true, f64::NAN, 14400)).collect());
    assert!(
        none.verdict == reports::verdict::Word::Fail && none.gates[0].reason.is_some(),
        "{:?}",
        none.gates
    );
}

#[test]
fn a_sweep_without_a_gate_is_ungated_not_passed() {
    let text = std::fs::read_to_string(repo().join("scenarios/robustness.toml"))
        .unwrap()
        .replacen("runs = 200", "runs = 2", 1);
    let cut = text.find("[[sweep.gate]]").unwrap();
    let sc = scenario::parse(&text[..cut], &repo().join("scenarios/robustness.toml")).unwrap();
    let part = SweepPart {
        scenario: "robustness".into(),
        runs: 2,
        partition: (1, 1),
        parameters: Vec::new(),
        results: (0..2)
            .map(|i| SweepRun {
                i,
                seed: i,
                factors: Vec::new(),
                controllers: vec![figures(true, 100.0, 14400)],
            })
            .collect(),
    };
    let s = sweep::merge(&sc, &[part]).unwrap();
    assert!(s.gates.is_empty());
    assert_eq!(s.verdict, reports::verdict::Word::Ungated);
    // the instrument: the same runs under the shipped gates pass
    let gated = merged((0..2).map(|_| figures(true, 100.0, 14400)).collect());
    assert_eq!(gated.verdict, reports::verdict::Word::Pass);
}
