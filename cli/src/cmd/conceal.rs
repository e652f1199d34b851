//! `tidebench conceal`: a seeded closed-loop flume recording with one hidden effect (or none),
//! from either concealed suite, to test the diagnosis on.

use crate::error::{CliError, Status};
use std::path::PathBuf;

/// Which concealed suite `tidebench conceal` draws from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SuiteArg {
    /// bench_rig::conceal::own: the diagnosis's own flume equations (reduced drive, white noise).
    Own,
    /// bench_rig::conceal: independent hydraulics and hidden effects around the full-fidelity
    /// drive, coloured noise, sampling jitter.
    Independent,
}

#[derive(clap::Args, Clone, Debug)]
/// `tidebench conceal` (docs/diagnosis.md).
pub struct ConcealArgs {
    /// Which suite: `own` (the diagnosis's generator) or `independent` (bench_rig::conceal).
    #[arg(long, value_enum, default_value = "own")]
    pub suite: SuiteArg,
    /// Case name of the suite (`--list` shows them), e.g. `backlash`, `none`.
    #[arg(long, default_value = "backlash")]
    pub case: String,
    /// Index among the cases of that name (the own suite has three `none`).
    #[arg(long, default_value_t = 0)]
    pub index: usize,
    /// Noise seed (default: the suite's seed for the case).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Length of the recording, s.
    #[arg(long, default_value_t = 1440.0)]
    pub duration_s: f64,
    /// Plant model the recording is generated on (default: the shipped models/padova-flume.toml,
    /// embedded, `embedded:models/padova-flume.toml`; the
    /// independent suite's default is the copy compiled into the binary).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Independent suite: the Saint-Venant model file of its `saint-venant` case (default: the
    /// compiled-in models/padova-flume-sv.toml).
    #[arg(long)]
    pub sv_model: Option<PathBuf>,
    /// Output CSV (columns t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm).
    #[arg(long, default_value = "concealed.csv")]
    pub out: PathBuf,
    /// List the cases of both suites and exit.
    #[arg(long)]
    pub list: bool,
}

/// The column mapping a `tidebench run` / `conceal` flume recording needs.
pub use bench_rig::conceal::recording::COLUMNS as FLUME_COLUMNS;

fn list_suites(duration_s: f64) {
    println!("suite own (bench_rig::conceal::own; --index picks among equal names):");
    for c in &bench_rig::conceal::own::suite(duration_s) {
        println!(
            "  {:<22} seed {:<5} drift Cq {:+.0} %, Af {:+.0} %, Qin {:+.0} %",
            c.name,
            c.seed,
            100.0 * c.drift[0],
            100.0 * c.drift[1],
            100.0 * c.drift[2]
        );
    }
    println!("suite independent (bench_rig::conceal, --suite independent):");
    for c in &bench_rig::conceal::suite::suite(duration_s) {
        println!("  {}", bench_rig::conceal::cases::describe(c));
    }
}

fn read_text(p: &std::path::Path) -> Result<String, CliError> {
    crate::load::text(p, intake::MODEL)
}

/// The model a recording is generated on without `--model`: the shipped flume, embedded.
const EMBEDDED_MODEL: &str = "embedded:models/padova-flume.toml";

/// Writes the recording of the chosen case (or lists the cases).
pub fn run(a: &ConcealArgs) -> Result<Status, CliError> {
    if !(a.duration_s.is_finite() && a.duration_s > 0.0 && a.duration_s <= 86_400.0) {
        return Err(CliError::Input(format!(
            "--duration-s {} must be in (0, 86400] s",
            a.duration_s
        )));
    }
    if a.list {
        list_suites(a.duration_s);
        return Ok(Status::Done);
    }
    match a.suite {
        SuiteArg::Own => conceal_own(a)?,
        SuiteArg::Independent => conceal_independent(a)?,
    }
    Ok(Status::Done)
}

fn conceal_own(a: &ConcealArgs) -> Result<(), CliError> {
    let suite = bench_rig::conceal::own::suite(a.duration_s);
    let Some(mut case) = suite
        .iter()
        .filter(|c| c.name == a.case)
        .nth(a.index)
        .cloned()
    else {
        let names: Vec<&str> = suite.iter().map(|c| c.name.as_str()).collect();
        return Err(CliError::Input(format!(
            "no case `{}` #{} (cases: {})",
            a.case,
            a.index,
            names.join(", ")
        )));
    };
    if let Some(s) = a.seed {
        case.seed = s;
    }
    let mut held = crate::out::claim_file(&a.out)?;
    let model = a
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from(EMBEDDED_MODEL));
    let text = read_text(&model)?;
    let rec = bench_rig::conceal::own::generate(&text, &case).map_err(CliError::input)?;
    held.write(rec.to_csv().as_bytes())?;
    println!(
        "wrote {} ({} rows, case `{}`, seed {}); diagnose it with:\n  tidebench diagnose --model {} --recording {} --columns '{FLUME_COLUMNS}'",
        a.out.display(),
        rec.t_s.len(),
        case.name,
        case.seed,
        model.display(),
        a.out.display()
    );
    Ok(())
}

fn independent_bench(a: &ConcealArgs) -> Result<bench_rig::conceal::Bench, CliError> {
    let fail = CliError::input;
    let mut bench = match &a.sv_model {
        None => bench_rig::conceal::Bench::embedded().map_err(fail)?,
        Some(p) => {
            let sc = bench_rig::scenario::embedded_default().map_err(CliError::input)?;
            let text = read_text(p)?;
            bench_rig::conceal::Bench::new(sc, &text, &p.display().to_string()).map_err(fail)?
        }
    };
    if let Some(p) = &a.model {
        let text = read_text(p)?;
        bench = bench
            .with_model(&text, &p.display().to_string())
            .map_err(fail)?;
    }
    Ok(bench)
}

fn conceal_independent(a: &ConcealArgs) -> Result<(), CliError> {
    let mut case =
        bench_rig::conceal::suite::case_named(&a.case, a.duration_s).map_err(CliError::input)?;
    if let Some(s) = a.seed {
        case.seed = s;
    }
    let bench = independent_bench(a)?;
    let mut held = crate::out::claim_file(&a.out)?;
    let started = std::time::Instant::now(); // the CLI owns the wall clock
    let rec = bench_rig::conceal::generate(&bench, &case).map_err(|e| match e {
        bench_rig::conceal::ConcealError::Unhealthy { .. } => CliError::run(e),
        _ => CliError::input(e),
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    held.write(rec.to_csv().as_bytes())?;
    let model = a
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from(EMBEDDED_MODEL));
    println!(
        "wrote {} ({} rows, independent case `{}`, seed {}; generated in {wall_s:.2} s wall, {:.0} x real time); diagnose it with:\n  tidebench diagnose --model {} --recording {} --columns '{FLUME_COLUMNS}'",
        a.out.display(),
        rec.t_s.len(),
        case.name,
        case.seed,
        case.duration_s / wall_s.max(1e-9),
        model.display(),
        a.out.display()
    );
    Ok(())
}
