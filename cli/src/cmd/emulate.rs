//! `tidebench run` on an open-loop scenario (`[emulation]`: a rig without a stepper drive, its
//! input on a schedule): the recording, summary.json, and the `diagnose` command for it.

use crate::error::{CliError, Status};
use bench_rig::emulation::{self, Emulation};
use std::path::{Path, PathBuf};

/// What `tidebench run` hands an open-loop run (its own flags, read by `run`).
pub struct OpenLoopArgs {
    /// `--out`.
    pub out: Option<PathBuf>,
    /// `--strict`.
    pub strict: bool,
    /// `--duration-s`.
    pub duration_s: Option<f64>,
    /// The closed-loop-only flags that were set (refused here rather than ignored).
    pub closed_loop_flags: Vec<&'static str>,
}

/// The open-loop scenario at `path` (a file or a shipped name), when it is one; `None` for a
/// closed-loop scenario or a file that cannot be read (the closed-loop loader says why).
pub fn open_loop(path: Option<&Path>) -> Result<Option<Emulation>, CliError> {
    let Some(p) = path.map(crate::load::resolved) else {
        return Ok(None);
    };
    let Ok(text) = bench_rig::embedded::read_to_string(&p, intake::SCENARIO) else {
        return Ok(None);
    };
    if !emulation::file::is_emulation(&text) {
        return Ok(None);
    }
    emulation::parse(&text, &p)
        .map(Some)
        .map_err(CliError::input)
}

/// Runs it; the flags that belong to closed-loop runs are refused rather than ignored.
pub fn run(a: &OpenLoopArgs, mut em: Emulation) -> Result<Status, CliError> {
    let closed_loop_only = &a.closed_loop_flags;
    if !closed_loop_only.is_empty() {
        return Err(CliError::input(format!(
            "{}: an open-loop scenario ([emulation]) has no controller, so {} do not apply; leave {} out",
            em.path.display(),
            closed_loop_only.join(", "),
            if closed_loop_only.len() == 1 { "it" } else { "them" }
        )));
    }
    if let Some(d) = a.duration_s {
        // the same cap as the file's own duration_s: at most MAX_PERIODS samples
        let dt = *em.file.emulation.sample_period_s.get_ref();
        bench_rig::scenario::periods_of_duration(d, dt).map_err(CliError::input)?;
        *em.file.emulation.duration_s.get_mut() = d;
    }
    let out = crate::out::claim(a.out.clone(), &em.file.emulation.name)?;
    let s = emulation::run(&em, out.path(), &crate::load::StdClock::new())?;
    say_raw!("{}", emulation::table(&s, out.path()));
    say!("  wrote {}", out.path().join("summary.json").display());
    crate::out::emit_json(&s)?;
    if a.strict {
        eprintln!("ungated: an open-loop emulation sets nothing to hold, so --strict has nothing to pass (not a pass)");
        return Ok(Status::Finding);
    }
    if s.health != "ok" {
        return Err(CliError::run(format!(
            "the emulation stopped: plant health {} (the recording keeps every row up to it)",
            s.health
        )));
    }
    Ok(Status::Done)
}
