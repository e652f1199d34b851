//! The property every scenario and model file must have, whatever its values: loading either
//! refuses it with an error naming the file (and, for a value, its line), or accepts a file
//! whose run is bounded: at most `scenario::MAX_PERIODS` periods, each plant step at most
//! `bounds::MAX_SUBSTEPS_PER_STEP` sub-steps of each kind, and a short run of every controller
//! that prepares, builds and runs without a panic (exit 3 is for runs that fail after load).
//!
//! The hostile-input fuzzers (`hostile_input.rs`) check it on random mutations; the test here
//! checks it on every number of every shipped file set to each end of a range (tiny, huge,
//! NaN, infinite, zero, negative).

use bench_rig::run::{self, Lockstep, Row, RowSink};
use bench_rig::scenario::{self, Scenario};
use bench_rig::transport::{InProcessController, InProcessPlant};
use plant_emulator::bounds::MAX_SUBSTEPS_PER_STEP;
use plant_emulator::{Plant, Seconds, Steps};
use std::path::Path;
use testkit::repo;

/// Periods of each controller's short run.
const SHORT_PERIODS: u64 = 20;

/// The values each number is set to: the ends of every range a field can have.
pub const RANGE_ENDS: &[&str] = &[
    "1e-300", "5e-324", "1e308", "-1e308", "nan", "inf", "-inf", "0", "-0.0", "-1",
];

/// Counts the rows of a short run.
struct Rows(u64);

impl RowSink for Rows {
    type Error = std::convert::Infallible;
    fn row(&mut self, _row: &Row<'_>) -> Result<(), Self::Error> {
        self.0 += 1;
        Ok(())
    }
}

/// Asserts the error names `file` (its text starts with it), so the user can find the value.
fn names_the_file(e: &str, files: &[&str]) {
    assert!(
        files.iter().any(|f| e.starts_with(f)),
        "an error that names none of {files:?}: {e}"
    );
}

/// Loads `text` as a scenario at `path`; true when it is accepted, after asserting the
/// accepted run is bounded and a short run of each controller goes.
pub fn scenario_refused_or_bounded(text: &str, path: &Path) -> bool {
    let shown = path.display().to_string();
    let sc = match scenario::parse(text, path) {
        Ok(sc) => sc,
        Err(e) => {
            names_the_file(&e.to_string(), &[&shown]);
            return false;
        }
    };
    let h = *sc.file.scenario.control_period_s.get_ref();
    let periods = (*sc.file.scenario.duration_s.get_ref() / h).round();
    assert!(
        (1.0..=scenario::MAX_PERIODS as f64).contains(&periods),
        "{periods} periods accepted"
    );
    let plant = match bench_rig::summary::plant_for(&sc, None) {
        Ok(p) => p,
        Err(e) => {
            names_the_file(&e.to_string(), &[&shown, &sc.model_origin]);
            return false;
        }
    };
    assert!(
        plant.max_substeps_per_step() <= MAX_SUBSTEPS_PER_STEP,
        "a plant of {} sub-steps per step accepted",
        plant.max_substeps_per_step()
    );
    for c in &sc.file.controllers {
        short_run(&sc, &plant, c);
    }
    true
}

/// A few periods of one controller, as `run_controller` runs it but with no recording.
fn short_run(sc: &Scenario, plant: &Plant, c: &scenario::ControllerSpec) {
    let p = run::prepare(sc, plant).unwrap_or_else(|e| panic!("accepted, then: {e}"));
    let ctrl = bench_rig::laws::build_controller(c, p.limits)
        .unwrap_or_else(|e| panic!("accepted, then: {e}"));
    let mut spec = p.spec;
    spec.periods = spec.periods.min(SHORT_PERIODS);
    let pl = InProcessPlant {
        plant,
        state: p.state,
    };
    let cl = InProcessController { controller: ctrl };
    let mut rows = Rows(0);
    let mut sensors = vec![0.0; plant.sensors().len()];
    let mut truth = vec![0.0; plant.truth_channels().len()];
    let end = if bench_rig::faults::enabled(sc) {
        let (mut fp, mut fc) = bench_rig::faults::wrap(sc, plant, pl, cl)
            .unwrap_or_else(|e| panic!("accepted, then: {e}"));
        let (s, t) = (&mut sensors, &mut truth);
        run::run_loop(
            &spec,
            &p.reference,
            &mut fp,
            &mut fc,
            &mut rows,
            &mut Lockstep,
            s,
            t,
        )
    } else {
        let (mut pl, mut cl) = (pl, cl);
        let (s, t) = (&mut sensors, &mut truth);
        run::run_loop(
            &spec,
            &p.reference,
            &mut pl,
            &mut cl,
            &mut rows,
            &mut Lockstep,
            s,
            t,
        )
    };
    let end = match end {
        Ok(end) => end,
        Err(never) => match never {},
    };
    assert!(end.periods_run <= spec.periods && rows.0 == end.periods_run);
}

/// Builds `text` as a model; true when it is accepted, after asserting its steps are bounded
/// and a few steps at each fidelity go.
pub fn model_refused_or_bounded(text: &str) -> bool {
    let plant = match plant_emulator::parse_model(text, "fuzzed.toml") {
        Ok(p) => p,
        Err(e) => {
            names_the_file(&e.to_string(), &["fuzzed.toml"]);
            return false;
        }
    };
    assert!(
        plant.max_substeps_per_step() <= MAX_SUBSTEPS_PER_STEP,
        "a plant of {} sub-steps per step accepted",
        plant.max_substeps_per_step()
    );
    let dt = Seconds(plant.max_dt_s().min(0.1));
    for f in [
        plant_emulator::Fidelity::Reduced,
        plant_emulator::Fidelity::Full,
    ] {
        let p = plant.with_fidelity(f);
        if let Ok((mut state, hold)) = p.equilibrium(20.0, 1) {
            for k in 0..3 {
                p.step(&mut state, Steps(hold.0 + 100 * k), dt);
            }
        }
    }
    true
}

/// Byte ranges of the numbers of `b` outside comments (a digit not preceded by a letter, digit
/// or `_`, with a leading `-`).
fn numbers_outside_comments(b: &[u8]) -> Vec<(usize, usize)> {
    crate::hostile_input::numbers(b)
        .into_iter()
        .filter(|&(s, _)| {
            let line_start = b[..s]
                .iter()
                .rposition(|&c| c == b'\n')
                .map_or(0, |i| i + 1);
            !b[line_start..s].contains(&b'#')
        })
        .collect()
}

/// Every number of `seeds` set to every [`RANGE_ENDS`] value, through `body`; returns (cases,
/// accepted).
fn every_number_at_every_end(
    seeds: &[(std::path::PathBuf, Vec<u8>)],
    body: impl Fn(&str) -> bool,
) -> (u64, u64) {
    let (mut cases, mut accepted) = (0, 0);
    for (file, b) in seeds {
        for (s, e) in numbers_outside_comments(b) {
            for end in RANGE_ENDS {
                let mut m = b.clone();
                m.splice(s..e, end.bytes());
                let text = String::from_utf8_lossy(&m);
                let ok = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&text)))
                    .unwrap_or_else(|_| {
                        let was = String::from_utf8_lossy(&b[s..e]);
                        panic!(
                            "{}: the number `{was}` at byte {s} set to {end}",
                            file.display()
                        )
                    });
                cases += 1;
                accepted += u64::from(ok);
            }
        }
    }
    (cases, accepted)
}

#[test]
fn every_number_of_every_shipped_file_at_each_end_of_a_range_is_refused_or_runs_bounded() {
    let path = repo().join("scenarios/fuzzed.toml");
    let seeds = crate::hostile_input::seed_files("scenarios");
    let (n, a) = every_number_at_every_end(&seeds, |t| scenario_refused_or_bounded(t, &path));
    eprintln!("range ends: scenario: {n} cases, {a} accepted as valid");
    assert!(
        n > 1000 && a > 0,
        "{n} cases, {a} accepted: the sweep did not reach the files"
    );
    let seeds = crate::hostile_input::seed_files("models");
    let (n, a) = every_number_at_every_end(&seeds, model_refused_or_bounded);
    eprintln!("range ends: model: {n} cases, {a} accepted as valid");
    assert!(
        n > 1000 && a > 0,
        "{n} cases, {a} accepted: the sweep did not reach the files"
    );
}
