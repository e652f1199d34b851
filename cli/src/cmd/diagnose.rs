//! `tidebench diagnose`: the diagnosis library on a recording, its report written out.

use crate::error::{CliError, Status};
use std::path::PathBuf;

#[derive(clap::Args, Clone, Debug)]
/// `tidebench diagnose` (docs/diagnosis.md).
pub struct DiagnoseArgs {
    /// Model file (models/padova-flume.toml, models/cascaded-tanks.toml, models/draining-tank.toml,
    /// models/emps-force.toml, or any plant-emulator model file of a rig),
    /// or a shipped one by its embedded name (`embedded:models/padova-flume.toml`).
    #[arg(long)]
    pub model: PathBuf,
    /// Recording, CSV with a header row.
    #[arg(long)]
    pub recording: PathBuf,
    /// Column mapping `port=column[unit],...` (`t`, `u` and the model's measured ports).
    #[arg(long)]
    pub columns: String,
    /// Mapping of a separately recorded held-out experiment in the same file.
    #[arg(long)]
    pub holdout_columns: Option<String>,
    /// Held-out share of the record when there is no held-out mapping.
    #[arg(long, default_value_t = 0.3)]
    pub holdout_fraction: f64,
    /// Sample time when the mapping has no `t`.
    #[arg(long)]
    pub sample_time_s: Option<f64>,
    /// Count damaged rows as gaps instead of refusing the recording: a row with another number
    /// of cells than the header, a mapped cell that is not a number, an absurd reading
    /// (docs/diagnosis.md, "Recordings"). Empty cells and `nan` are gaps without it.
    #[arg(long)]
    pub gaps_allowed: bool,
    /// Output folder for report.json, the improved model and the plots (default: a fresh
    /// folder under reports/runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the command's result as JSON on stdout (the tables and notes go to stderr).
    #[arg(long)]
    json: bool,
}

/// Runs the diagnosis, prints its summary and writes report.json, the improved model and the
/// plots.
pub fn run(a: &DiagnoseArgs) -> Result<Status, CliError> {
    crate::out::set_json(a.json);
    let stem = a
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    let out = crate::out::claim(a.out.clone(), &format!("diagnose-{stem}"))?;
    let mut req = diagnosis::Request::new(a.model.clone(), a.recording.clone(), &a.columns);
    if bench_rig::embedded::is_embedded(&a.model) {
        req.model_text = Some(crate::load::text(&a.model, intake::MODEL)?);
    }
    req.holdout_columns = a.holdout_columns.clone();
    req.holdout_fraction = a.holdout_fraction;
    req.sample_time_s = a.sample_time_s;
    req.gaps_allowed = a.gaps_allowed;
    req.read_progress = Some(crate::out::reading);
    let report = crate::out::with_heartbeat("diagnose", || diagnosis::diagnose(&req)).map_err(
        |e| match e {
            // a model that loads but cannot be simulated on the recording is a run failure
            diagnosis::DiagnoseError::Simulation(_) => CliError::run(e),
            _ => CliError::input(e),
        },
    )?;
    say_raw!("{}", report.terminal_summary());
    let paths = diagnosis::write_outputs(&report, out.path()).map_err(CliError::run)?;
    for p in paths {
        say!("  wrote {}", p.display());
    }
    crate::out::emit_json(&report)?;
    Ok(status_of_verdict(report.verdict.kind()))
}

/// What a diagnosis that ran found: consistent (the model explains the recording to the noise,
/// exit 0), named (missing physics named and the improved model written, exit 1), unexplained
/// (a mismatch above the noise the library does not explain, exit 4).
pub fn status_of_verdict(kind: &str) -> Status {
    match kind {
        "consistent" => Status::Done,
        "named" => Status::Finding,
        _ => Status::Unexplained,
    }
}
