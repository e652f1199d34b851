//! `tidebench run`: every controller of a scenario, in process or over Zenoh; the table,
//! summary.json, the report and the recordings.

use crate::error::{CliError, Status};
use crate::{load, out, publish};
use bench_rig::summary;
use hil::args::{FidelityArg, HilArgs, TransportArg};
use std::path::PathBuf;

/// `tidebench run` (default: the embedded paper sinusoid).
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file (default: the embedded scenarios/paper-sinusoid.toml).
    scenario: Option<PathBuf>,
    /// Output folder (default: a fresh folder under reports/runs/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's stepper fidelity.
    #[arg(long, value_enum)]
    fidelity: Option<FidelityArg>,
    /// Exit 1 when the run's verdict is `fail` (a threshold or comparison broken) or `ungated`
    /// (nothing set to hold); without it a run reports its verdicts and exits 0 (`check`
    /// always gates).
    #[arg(long)]
    strict: bool,
    /// Also write each recording as Parquet, `recording-<controller>.parquet` beside its CSV:
    /// every column under its CSV name (Float64, Int64/UInt64 for the integer columns, Utf8
    /// for text), the units, scenario and end record (rows, digest) as file metadata.
    #[arg(long)]
    parquet: bool,
    /// Print the command's result as JSON on stdout (the tables and notes go to stderr).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    hil: HilArgs,
}

impl RunArgs {
    /// The flags set that only a closed-loop run uses (an open-loop scenario refuses them).
    fn closed_loop_flags(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.fidelity.is_some() {
            v.push("--fidelity");
        }
        if self.parquet {
            v.push("--parquet");
        }
        if self.hil.transport != TransportArg::InProcess {
            v.push("--transport");
        }
        v.extend(self.hil.zenoh_only_set());
        v
    }

    /// What an open-loop scenario takes of these flags.
    fn open_loop(&self) -> super::emulate::OpenLoopArgs {
        super::emulate::OpenLoopArgs {
            out: self.out.clone(),
            strict: self.strict,
            duration_s: self.hil.duration_s,
            closed_loop_flags: self.closed_loop_flags(),
        }
    }
}

/// Runs the scenario and writes its outputs (an open-loop one: [`super::emulate`]).
pub fn run(a: &RunArgs) -> Result<Status, CliError> {
    let started = std::time::Instant::now();
    crate::out::set_json(a.json);
    if let Some(em) = super::emulate::open_loop(a.scenario.as_deref())? {
        return super::emulate::run(&a.open_loop(), em);
    }
    let hil = &a.hil;
    let ignored = hil.zenoh_only_set();
    if hil.transport == TransportArg::InProcess && !ignored.is_empty() {
        return Err(CliError::input(format!(
            "{} only apply with --transport zenoh (this run is in process); add --transport zenoh, or leave {} out",
            ignored.join(", "),
            if ignored.len() == 1 { "it" } else { "them" }
        )));
    }
    let mut sc = load::scenario(a.scenario.as_deref())?;
    if let Some(d) = hil.duration_s {
        // In process or over Zenoh (where the plant emulator runs `d` s), the run is `d` s
        // long and the summary says so.
        sc.periods_with_duration(d).map_err(CliError::input)?;
        *sc.file.scenario.duration_s.get_mut() = d;
    }
    let out = out::claim(a.out.clone(), &sc.file.scenario.name)?;
    let dir = out.path();
    let fidelity = a.fidelity.map(FidelityArg::spec);
    let mut ahead = bench_rig::mcaps::Readahead::with_mcaps();
    let s = match hil.transport {
        TransportArg::InProcess => summary::run_scenario_with(
            &sc,
            dir,
            fidelity,
            None,
            &mut load::reading_ahead(&mut ahead, load::timed_run),
        )?,
        TransportArg::Zenoh => {
            if !sc.path.is_file() && !bench_rig::embedded::is_embedded(&sc.path) {
                return Err(CliError::input(
                    "--transport zenoh needs a scenario file or a shipped scenario (the node binaries load it)",
                ));
            }
            let only = hil.only_names(&sc);
            summary::run_scenario_with(
                &sc,
                dir,
                fidelity,
                only.as_deref(),
                &mut load::reading_ahead(&mut ahead, |sc, plant, spec, d| {
                    hil::runner::run_one(hil, a.fidelity, sc, plant, spec, d, &out::progress)
                }),
            )?
        }
    };
    say_raw!("{}", summary::table(&s));
    say!("  wrote {}", dir.join("summary.json").display());
    publish::publish(&sc, &s, dir, fidelity, ahead, a.parquet)?;
    say!("  {}", end_to_end(started.elapsed().as_secs_f64(), &s));
    crate::out::emit_json(&s)?;
    if a.strict && s.verdict == reports::verdict::Word::Fail {
        for f in summary::failures(&s) {
            eprintln!("fail: {f}");
        }
        return Ok(Status::Finding);
    }
    if a.strict && s.verdict == reports::verdict::Word::Ungated {
        // nothing passes on nothing: a strict run that gated nothing has not held anything
        eprintln!("ungated: the scenario sets no threshold or comparison, so --strict has nothing to hold (not a pass)");
        return Ok(Status::Finding);
    }
    Ok(Status::Done)
}

/// The run's own timing: `<t> s end to end, <r> x its control loops' <l> s` (the loops: each
/// controller's `wall_time_s` in summary.json, the whole: this command from its start to the
/// last file written, identification, figures and MCAP included).
fn end_to_end(total_s: f64, s: &summary::Summary) -> String {
    let loops_s: f64 = s.controllers.iter().map(|c| c.run.wall_time_s).sum();
    let ratio = if loops_s > 0.0 {
        format!("{:.2}", total_s / loops_s)
    } else {
        "-".into()
    };
    format!("{total_s:.3} s end to end, {ratio} x its control loops' {loops_s:.3} s")
}
