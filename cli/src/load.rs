//! Loading the scenario a command names (or the embedded default), and the wall clock the CLI
//! lends the library for the real-time factor.

use crate::error::CliError;
use bench_rig::run::{run_controller_timed, ControllerRun, RunError, WallClock};
use bench_rig::scenario::{self, ControllerSpec, Scenario};
use plant_emulator::Plant;
use std::path::Path;

/// The scenario file at `path`, or the embedded paper sinusoid; a bad file is bad input.
pub fn scenario(path: Option<&Path>) -> Result<Scenario, CliError> {
    match path {
        Some(p) => scenario::load(p),
        None => scenario::embedded_default(),
    }
    .map_err(CliError::input)
}

/// Monotonic seconds since this clock was made (`std::time::Instant`).
pub struct StdClock(std::time::Instant);

impl StdClock {
    /// A clock starting now.
    pub fn new() -> Self {
        StdClock(std::time::Instant::now())
    }
}

impl WallClock for StdClock {
    fn now_s(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}

/// One controller in process, timed on the wall clock (the runner of `run` and `check`).
pub fn timed_run(
    sc: &Scenario,
    plant: &Plant,
    spec: &ControllerSpec,
    dir: &Path,
) -> Result<ControllerRun, RunError> {
    run_controller_timed(sc, plant, spec, dir, &StdClock::new())
}
