//! `tidebench diagnose` and `tidebench conceal`: thin wrappers over the diagnosis library.

use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Args, Clone, Debug)]
pub struct DiagnoseArgs {
    /// Model file (models/padova-flume.toml, models/cascaded-tanks.toml, models/emps-force.toml).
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
    /// Output folder for report.json, the improved model and the plots (default: a fresh
    /// folder under reports/runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn diagnose(a: &DiagnoseArgs) -> ExitCode {
    let mut req = diagnosis::Request::new(a.model.clone(), a.recording.clone(), &a.columns);
    req.holdout_columns = a.holdout_columns.clone();
    req.holdout_fraction = a.holdout_fraction;
    req.sample_time_s = a.sample_time_s;
    let report = match diagnosis::diagnose(&req) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            // a model that loads but cannot be simulated on the recording is a run failure
            let code = if matches!(e, diagnosis::DiagnoseError::Simulation(_)) {
                3
            } else {
                2
            };
            return ExitCode::from(code);
        }
    };
    print!("{}", report.terminal_summary());
    let stem = a
        .model
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model");
    let dir = super::out_dir(a.out.clone(), &format!("diagnose-{stem}"));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: {}: {e}", dir.display());
        return ExitCode::from(3);
    }
    match diagnosis::write_outputs(&report, &dir) {
        Ok(paths) => {
            for p in paths {
                println!("  wrote {}", p.display());
            }
            ExitCode::from(verdict_exit_code(report.verdict.kind()))
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(3)
        }
    }
}

/// The exit status of a diagnosis that ran: 0 consistent (the model explains the recording to
/// the noise), 1 named (missing physics named; the improved model is written), 4 unexplained
/// (a mismatch above the noise that the library does not explain). 2 is bad input, 3 a
/// diagnosis that could not run.
pub fn verdict_exit_code(kind: &str) -> u8 {
    match kind {
        "consistent" => 0,
        "named" => 1,
        _ => 4,
    }
}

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
    /// Plant model the recording is generated on (default: models/padova-flume.toml; the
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
pub const FLUME_COLUMNS: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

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

fn read_text(p: &std::path::Path) -> Result<String, ExitCode> {
    std::fs::read_to_string(p).map_err(|e| {
        eprintln!("error: {}: {e}", p.display());
        ExitCode::from(2)
    })
}

fn write_recording(out: &std::path::Path, csv: &str) -> Result<(), ExitCode> {
    std::fs::write(out, csv).map_err(|e| {
        eprintln!("error: {}: {e}", out.display());
        ExitCode::from(3)
    })
}

pub fn conceal(a: &ConcealArgs) -> ExitCode {
    if !(a.duration_s.is_finite() && a.duration_s > 0.0 && a.duration_s <= 86_400.0) {
        eprintln!(
            "error: --duration-s {} must be in (0, 86400] s",
            a.duration_s
        );
        return ExitCode::from(2);
    }
    if a.list {
        list_suites(a.duration_s);
        return ExitCode::SUCCESS;
    }
    let done = match a.suite {
        SuiteArg::Own => conceal_own(a),
        SuiteArg::Independent => conceal_independent(a),
    };
    match done {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn conceal_own(a: &ConcealArgs) -> Result<(), ExitCode> {
    let suite = bench_rig::conceal::own::suite(a.duration_s);
    let Some(mut case) = suite
        .iter()
        .filter(|c| c.name == a.case)
        .nth(a.index)
        .cloned()
    else {
        let names: Vec<&str> = suite.iter().map(|c| c.name.as_str()).collect();
        eprintln!(
            "error: no case `{}` #{} (cases: {})",
            a.case,
            a.index,
            names.join(", ")
        );
        return Err(ExitCode::from(2));
    };
    if let Some(s) = a.seed {
        case.seed = s;
    }
    let model = a
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from("models/padova-flume.toml"));
    let text = read_text(&model)?;
    let rec = bench_rig::conceal::own::generate(&text, &case).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    write_recording(&a.out, &rec.to_csv())?;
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

fn independent_bench(a: &ConcealArgs) -> Result<bench_rig::conceal::Bench, ExitCode> {
    let fail = |e: bench_rig::conceal::ConcealError| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    };
    let mut bench = match &a.sv_model {
        None => bench_rig::conceal::Bench::embedded().map_err(fail)?,
        Some(p) => {
            let sc = bench_rig::scenario::embedded_default().map_err(|e| {
                eprintln!("error: {e}");
                ExitCode::from(2)
            })?;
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

fn conceal_independent(a: &ConcealArgs) -> Result<(), ExitCode> {
    let mut case = bench_rig::conceal::suite::case_named(&a.case, a.duration_s).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })?;
    if let Some(s) = a.seed {
        case.seed = s;
    }
    let bench = independent_bench(a)?;
    let started = std::time::Instant::now();
    let rec = bench_rig::conceal::generate(&bench, &case).map_err(|e| {
        eprintln!("error: {e}");
        match e {
            bench_rig::conceal::ConcealError::Unhealthy { .. } => ExitCode::from(3),
            _ => ExitCode::from(2),
        }
    })?;
    let wall_s = started.elapsed().as_secs_f64();
    write_recording(&a.out, &rec.to_csv())?;
    let model = a
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from("models/padova-flume.toml"));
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
