//! Loading the scenario a command names (or the embedded default), and the wall clock the CLI
//! lends the library for the real-time factor.

use crate::error::CliError;
use bench_rig::mcaps::Readahead;
use bench_rig::run::{run_controller_timed, ControllerRun, RunError, WallClock};
use bench_rig::scenario::{self, ControllerSpec, Scenario};
use plant_emulator::Plant;
use std::path::Path;

/// The scenario file at `path`, or the embedded paper sinusoid; a bad file is bad input. A
/// `path` that is no file but the name of a shipped scenario (`paper-ebb`, `paper-ebb.toml`) is
/// that scenario, embedded (`tidebench shipped` lists them).
pub fn scenario(path: Option<&Path>) -> Result<Scenario, CliError> {
    match path {
        Some(p) => {
            let p = resolved(p);
            if let Ok(text) = bench_rig::embedded::read_to_string(&p, intake::SCENARIO) {
                if bench_rig::emulation::file::is_emulation(&text) {
                    return Err(CliError::Input(format!(
                        "{}: an open-loop scenario ([emulation]: no controller, nothing to gate); only `tidebench run` takes it",
                        p.display()
                    )));
                }
            }
            scenario::load(&p)
        }
        None => scenario::embedded_default(),
    }
    .map_err(CliError::input)
}

/// `p`, or the embedded scenario its bare name stands for when there is no such file.
pub fn resolved(p: &Path) -> std::path::PathBuf {
    let bare = p.components().count() == 1;
    match p.to_str() {
        Some(name) if bare && !p.exists() => bench_rig::embedded::scenario_named(name)
            .map(Into::into)
            .unwrap_or_else(|| p.to_path_buf()),
        _ => p.to_path_buf(),
    }
}

/// The text of a model or data file: a path, or an embedded name (`embedded:models/...`).
pub fn text(p: &Path, cap: intake::Cap) -> Result<String, CliError> {
    bench_rig::embedded::read_to_string(p, cap)
        .map_err(|e| CliError::Input(format!("{}: {e}", p.display())))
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

/// `runner` with every finished run's recording read back at once on a thread of its own
/// (`ahead`), while the next controller runs ([`bench_rig::mcaps::Readahead`]).
pub fn reading_ahead<'a>(
    ahead: &'a mut Readahead,
    mut runner: impl FnMut(&Scenario, &Plant, &ControllerSpec, &Path) -> Result<ControllerRun, RunError>
        + 'a,
) -> impl FnMut(&Scenario, &Plant, &ControllerSpec, &Path) -> Result<ControllerRun, RunError> + 'a {
    move |sc, plant, spec, dir| {
        let run = runner(sc, plant, spec, dir)?;
        ahead.start(dir, &run.recording, &run.name);
        Ok(run)
    }
}
