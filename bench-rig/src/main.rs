//! `tidebench`: thin CLI over the bench-rig library. Exit codes: 0 success, 1 a threshold of
//! `check` failed, 2 bad input (scenario or model file, arguments), 3 a run could not be made.

use anyhow::Result;
use bench_rig::scenario::{self, FidelitySpec, Scenario};
use bench_rig::summary::{self, BenchError};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "tidebench",
    version,
    about = "Hardware-in-the-loop bench for the Padova tide generator"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Clone, Copy, ValueEnum)]
enum FidelityArg {
    Reduced,
    Full,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario in lockstep and write recordings and summary.json (default: the embedded
    /// paper sinusoid).
    Run {
        scenario: Option<PathBuf>,
        /// Output folder (default: a fresh folder under reports/runs/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scenario's stepper fidelity.
        #[arg(long, value_enum)]
        fidelity: Option<FidelityArg>,
        #[command(flatten)]
        hil: HilArgs,
    },
    /// Zenoh latency: the bare ping-pong between two processes and the sensor-to-command round
    /// trip through the real controller process, side by side, with HdrHistogram logs.
    Latency(LatencyArgs),
    /// Run scenarios and exit 1 when any threshold they set is broken.
    Check {
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, value_enum)]
        fidelity: Option<FidelityArg>,
        /// Also write the fault table (every fault tried, how often, what held) of the scenarios
        /// with faults to this markdown file (docs/faults.md's tables).
        #[arg(long)]
        faults_table: Option<PathBuf>,
    },
    /// Identify the scenario's plant with a step test and print the PI (SIMC, AMIGO) and i-PI
    /// (the documented rule) parameters it gives.
    Design { scenario: Option<PathBuf> },
    /// Identify the scenario's plant (repeated step tests: FOPDT with its uncertainty) and write
    /// a scenario with PI (SIMC, AMIGO), i-PI and, with a dead time, delay-aware i-PI
    /// parameters, which `tidebench check` runs (docs/tuning.md).
    Tune {
        scenario: PathBuf,
        /// Where to write the tuned scenario.
        #[arg(long)]
        out: PathBuf,
        /// Change the plant before tuning, `component.field=factor` (repeatable), e.g.
        /// `weir.discharge_coefficient=1.3`; kept in the tuned scenario's [plant].
        #[arg(long = "scale")]
        scales: Vec<String>,
        /// Step tests with independent noise seeds (the uncertainty is their spread).
        #[arg(long, default_value_t = 5)]
        repeats: u32,
        #[command(flatten)]
        link: tune_link::TuneLinkArgs,
    },
    /// Locate and name what a model leaves out of a recording, add it, and prove the fit
    /// improves on held-out data (docs/diagnosis.md).
    Diagnose(diagnose_cli::DiagnoseArgs),
    /// Write a closed-loop flume recording with one hidden effect (or none) and a few per cent
    /// of parameter drift, seeded, for testing the diagnosis (docs/diagnosis.md).
    Conceal(diagnose_cli::ConcealArgs),
    /// Run the scenario's [sweep] (plant variations and seeds) in parallel, gate on quantiles;
    /// exit 1 when a gate fails. With --partition K/N, run only that share (write its part).
    Sweep {
        scenario: PathBuf,
        #[arg(long)]
        partition: Option<String>,
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: the machine's cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Merge the parts of a partitioned sweep into the summary one machine would write.
    SweepMerge {
        scenario: PathBuf,
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Re-run the controller of a recording on its recorded sensor stream and compare the
    /// commands; exit 1 at a divergence (naming its time), 0 when they all match.
    Replay {
        /// A recording-<controller>.csv with its run's summary.json beside it.
        recording: PathBuf,
        /// The scenario file, when it is no longer where the summary says.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Change a gain before replaying, `field=value` (repeatable).
        #[arg(long = "set")]
        sets: Vec<String>,
        /// Largest command difference still counted as equal, steps.
        #[arg(long, default_value_t = 0)]
        tolerance_steps: i64,
    },
}

/// Writes report.html, its figures and the MCAP recordings beside summary.json.
fn publish(
    sc: &Scenario,
    s: &summary::Summary,
    dir: &Path,
    fidelity: Option<FidelitySpec>,
) -> Result<(), String> {
    let plant = summary::plant_for(sc, fidelity).map_err(|e| e.to_string())?;
    let report = bench_rig::report::write(sc, &plant, s, dir).map_err(|e| e.to_string())?;
    let mcaps = bench_rig::report::write_mcaps(sc, s, dir)?;
    for (name, st) in &mcaps {
        if st.non_finite > 0 || st.dropped_rows > 0 {
            println!(
                "  {name}: MCAP has {} non-finite values (null) and {} dropped rows",
                st.non_finite, st.dropped_rows
            );
        }
    }
    println!(
        "  wrote {} ({} figures, {} MCAP recordings)",
        report.html.display(),
        report.figures.len(),
        mcaps.len()
    );
    Ok(())
}

fn suite_cases(s: &summary::Summary, report_href: &str) -> Vec<reports::suite::SuiteCase> {
    let failures = summary::failures(s);
    let mut cases: Vec<reports::suite::SuiteCase> = s
        .controllers
        .iter()
        .map(|c| reports::suite::SuiteCase {
            scenario: s.scenario.clone(),
            case: c.run.name.clone(),
            passed: c.passed,
            failures: failures
                .iter()
                .filter(|f| f.starts_with(&format!("{} / {}:", s.scenario, c.run.name)))
                .cloned()
                .collect(),
            wall_time_s: c.run.wall_time_s,
            itse_cm2_s2: Some(c.run.metrics.itse_cm2_s2),
            max_abs_error_after_transient_cm: Some(c.run.metrics.max_abs_error_after_transient_cm),
            report_href: Some(report_href.to_string()),
        })
        .collect();
    for c in &s.comparisons {
        cases.push(reports::suite::SuiteCase {
            scenario: s.scenario.clone(),
            case: format!(
                "compare: {} {} / {} >= {}",
                c.metric, c.numerator, c.denominator, c.min_ratio
            ),
            passed: c.passed,
            failures: if c.passed {
                vec![]
            } else {
                vec![format!("ratio {:.3} is below {}", c.ratio, c.min_ratio)]
            },
            wall_time_s: 0.0,
            itse_cm2_s2: None,
            max_abs_error_after_transient_cm: None,
            report_href: Some(report_href.to_string()),
        });
    }
    cases
}

/// A progress bar on stderr when it is a terminal; nothing otherwise.
fn progress(done: usize, total: usize) {
    use std::io::{IsTerminal, Write};
    let mut e = std::io::stderr();
    if !e.is_terminal() || total == 0 {
        return;
    }
    let width = 40;
    let filled = done * width / total;
    let _ = write!(
        e,
        "\r[{}{}] {done}/{total}",
        "#".repeat(filled),
        " ".repeat(width - filled)
    );
    if done == total {
        let _ = writeln!(e);
    }
    let _ = e.flush();
}

fn write_sweep_summary(sc: &Scenario, s: &bench_rig::sweep::SweepSummary, dir: &Path) -> ExitCode {
    let path = dir.join("sweep.json");
    let json = serde_json::to_string_pretty(s).unwrap_or_default() + "\n";
    if let Err(e) = std::fs::write(&path, json) {
        eprintln!("error: {}: {e}", path.display());
        return ExitCode::from(3);
    }
    println!(
        "sweep {}: {} runs, parameters {}",
        s.scenario,
        s.runs,
        s.parameters.join(", ")
    );
    println!(
        "  {:<28} {:<34} {:>12} {:>12} {:>12} {:>10}",
        "controller", "metric", "p50", "p95", "max", "completed"
    );
    for sp in &s.spreads {
        println!(
            "  {:<28} {:<34} {:>12.4} {:>12.4} {:>12.4} {:>10}",
            sp.controller, sp.metric, sp.p50, sp.p95, sp.max, sp.completed
        );
    }
    // ITSE of every run against the first varied parameter's factor, per controller.
    if !s.parameters.is_empty() {
        let xs: Vec<Vec<f64>> = sc
            .file
            .controllers
            .iter()
            .map(|_| s.results.iter().map(|r| r.factors[0]).collect())
            .collect();
        let ys: Vec<Vec<f64>> = sc
            .file
            .controllers
            .iter()
            .map(|c| {
                s.results
                    .iter()
                    .map(|r| {
                        r.controllers
                            .iter()
                            .find(|f| f.controller == c.name)
                            .map(|f| f.itse_cm2_s2)
                            .unwrap_or(f64::NAN)
                    })
                    .collect()
            })
            .collect();
        let series = sc
            .file
            .controllers
            .iter()
            .enumerate()
            .map(|(i, c)| reports::chart::Series {
                name: &c.name,
                x: &xs[i],
                y: &ys[i],
                points: true,
            })
            .collect();
        let x_label = format!("factor on {}", s.parameters[0]);
        let chart = reports::chart::Chart {
            title: "ITSE of every run of the sweep",
            x_label: &x_label,
            y_label: "ITSE [cm² s²]",
            series,
        };
        if let Err(e) = reports::chart::render(&chart, &dir.join("sweep-itse")) {
            eprintln!("error: {e}");
            return ExitCode::from(3);
        }
    }
    let mut failed = false;
    for g in &s.gates {
        println!(
            "  gate {} {} q{} = {:.4} (max {}): {}",
            g.controller,
            g.metric,
            g.quantile,
            g.value,
            g.max,
            if g.passed { "pass" } else { "FAIL" }
        );
        failed |= !g.passed;
    }
    println!("  wrote {}", path.display());
    if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

fn sweep(
    scenario: &Path,
    partition: Option<&str>,
    out: Option<PathBuf>,
    threads: Option<usize>,
) -> ExitCode {
    let sc = match load(Some(scenario)) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let part = match partition.map(bench_rig::sweep::parse_partition).transpose() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let threads = threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let dir = out_dir(out, &format!("sweep-{}", sc.file.scenario.name));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: {}: {e}", dir.display());
        return ExitCode::from(3);
    }
    let started = std::time::Instant::now();
    let share = match bench_rig::sweep::run_part(&sc, part.unwrap_or((1, 1)), threads, &progress) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // Wall time goes to the terminal only: sweep.json must not depend on the machine.
    println!(
        "sweep {}: {} runs in {:.1} s on {threads} threads",
        sc.file.scenario.name,
        share.results.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some((k, n)) = part {
        let path = dir.join(format!("part-{k}-of-{n}.json"));
        return match std::fs::write(&path, serde_json::to_string(&share).unwrap_or_default()) {
            Ok(()) => {
                println!(
                    "sweep {}: share {k}/{n}, {} runs, wrote {}",
                    sc.file.scenario.name,
                    share.results.len(),
                    path.display()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {}: {e}", path.display());
                ExitCode::from(3)
            }
        };
    }
    match bench_rig::sweep::merge(&sc, &[share]) {
        Ok(s) => write_sweep_summary(&sc, &s, &dir),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn sweep_merge(scenario: &Path, parts: &[PathBuf], out: Option<PathBuf>) -> ExitCode {
    let sc = match load(Some(scenario)) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let mut shares = Vec::new();
    for p in parts {
        let share = std::fs::read_to_string(p)
            .map_err(|e| e.to_string())
            .and_then(|t| {
                serde_json::from_str::<bench_rig::sweep::SweepPart>(&t).map_err(|e| e.to_string())
            });
        match share {
            Ok(s) => shares.push(s),
            Err(e) => {
                eprintln!("error: {}: {e}", p.display());
                return ExitCode::from(2);
            }
        }
    }
    let dir = out_dir(out, &format!("sweep-{}", sc.file.scenario.name));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: {}: {e}", dir.display());
        return ExitCode::from(3);
    }
    match bench_rig::sweep::merge(&sc, &shares) {
        Ok(s) => write_sweep_summary(&sc, &s, &dir),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn fid(f: Option<FidelityArg>) -> Option<FidelitySpec> {
    f.map(|f| match f {
        FidelityArg::Reduced => FidelitySpec::Reduced,
        FidelityArg::Full => FidelitySpec::Full,
    })
}

fn load(path: Option<&Path>) -> Result<Scenario, ExitCode> {
    let r = match path {
        Some(p) => scenario::load(p),
        None => scenario::embedded_default(),
    };
    r.map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(2)
    })
}

fn fail(e: BenchError) -> ExitCode {
    eprintln!("error: {e}");
    match e {
        BenchError::Model(_) | BenchError::Scenario(_) => ExitCode::from(2),
        _ => ExitCode::from(3),
    }
}

fn out_dir(out: Option<PathBuf>, name: &str) -> PathBuf {
    out.unwrap_or_else(|| bench_rig::run::default_out_dir(Path::new("."), name))
}

fn main() -> ExitCode {
    // A closed pipe (`tidebench ... | head`) ends the process quietly, as for any Unix tool,
    // instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: resetting a signal disposition to its default before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Latency(a) => match hil_cli::latency(&a) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e:#}");
                ExitCode::from(3)
            }
        },
        Cmd::Run {
            scenario,
            out,
            fidelity,
            hil,
        } => {
            let mut sc = match load(scenario.as_deref()) {
                Ok(s) => s,
                Err(c) => return c,
            };
            if let (TransportArg::Zenoh, Some(d)) = (hil.transport, hil.duration_s) {
                // The plant emulator runs `d` s; the summary states the same run length.
                let h = *sc.file.scenario.control_period_s.get_ref();
                if let Err(e) = bench_rig::scenario::periods_of_duration(d, h) {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
                *sc.file.scenario.duration_s.get_mut() = d;
            }
            let dir = out_dir(out, &sc.file.scenario.name);
            let result = match hil.transport {
                TransportArg::InProcess => summary::run_scenario(&sc, &dir, fid(fidelity)),
                TransportArg::Zenoh => {
                    if !sc.path.is_file() {
                        eprintln!(
                            "error: --transport zenoh needs a scenario file (the binaries load it)"
                        );
                        return ExitCode::from(2);
                    }
                    if let Err(e) = std::fs::create_dir_all(&dir) {
                        eprintln!("error: {}: {e}", dir.display());
                        return ExitCode::from(3);
                    }
                    let only = hil.only_names(&sc);
                    summary::run_scenario_with(
                        &sc,
                        &dir,
                        fid(fidelity),
                        only.as_deref(),
                        &mut |sc, plant, spec, d| {
                            hil_cli::run_one(&hil, fidelity, sc, plant, spec, d)
                        },
                    )
                }
            };
            match result {
                Ok(s) => {
                    print!("{}", summary::table(&s));
                    println!("  wrote {}", dir.join("summary.json").display());
                    match publish(&sc, &s, &dir, fid(fidelity)) {
                        Ok(()) => ExitCode::SUCCESS,
                        Err(e) => {
                            eprintln!("error: report: {e}");
                            ExitCode::from(3)
                        }
                    }
                }
                Err(e) => fail(e),
            }
        }
        Cmd::Check {
            scenarios,
            out,
            fidelity,
            faults_table,
        } => {
            let mut failed = Vec::new();
            let mut cases = Vec::new();
            let mut with_faults = Vec::new();
            for p in &scenarios {
                let sc = match load(Some(p)) {
                    Ok(s) => s,
                    Err(c) => return c,
                };
                let dir = match &out {
                    Some(o) => o.join(bench_rig::run::slug(&sc.file.scenario.name)),
                    None => out_dir(None, &sc.file.scenario.name),
                };
                match summary::run_scenario(&sc, &dir, fid(fidelity)) {
                    Ok(s) => {
                        print!("{}", summary::table(&s));
                        if let Err(e) = publish(&sc, &s, &dir, fid(fidelity)) {
                            eprintln!("error: report: {e}");
                            return ExitCode::from(3);
                        }
                        failed.extend(summary::failures(&s));
                        let href = match &out {
                            Some(_) => format!(
                                "{}/report.html",
                                bench_rig::run::slug(&sc.file.scenario.name)
                            ),
                            None => dir.join("report.html").display().to_string(),
                        };
                        cases.extend(suite_cases(&s, &href));
                        if bench_rig::faults::enabled(&sc) {
                            with_faults.push(s);
                        }
                    }
                    Err(e) => return fail(e),
                }
            }
            let suite_dir = out.clone().unwrap_or_else(|| out_dir(None, "check"));
            let _ = std::fs::create_dir_all(&suite_dir);
            let index = suite_dir.join("index.html");
            let junit = suite_dir.join("junit.xml");
            let written = std::fs::write(
                &index,
                reports::suite::index_html("tidebench check", &cases),
            )
            .and_then(|_| {
                std::fs::write(&junit, reports::suite::junit_xml("tidebench check", &cases))
            });
            if let Some(path) = &faults_table {
                let runs: Vec<&summary::Summary> = with_faults.iter().collect();
                let md = bench_rig::faults_table::markdown(&runs, &path.display().to_string());
                print!("{md}");
                if let Err(e) = std::fs::write(path, &md) {
                    eprintln!("error: {}: {e}", path.display());
                    return ExitCode::from(3);
                }
                println!("check: wrote {}", path.display());
            }
            match written {
                Ok(()) => println!("check: wrote {} and {}", index.display(), junit.display()),
                Err(e) => {
                    eprintln!("error: {}: {e}", suite_dir.display());
                    return ExitCode::from(3);
                }
            }
            if failed.is_empty() {
                println!(
                    "check: {} scenario(s), every threshold holds",
                    scenarios.len()
                );
                ExitCode::SUCCESS
            } else {
                for f in &failed {
                    eprintln!("FAIL {f}");
                }
                eprintln!("check: {} threshold(s) broken", failed.len());
                ExitCode::from(1)
            }
        }
        Cmd::Diagnose(a) => diagnose_cli::diagnose(&a),
        Cmd::Conceal(a) => diagnose_cli::conceal(&a),
        Cmd::Sweep {
            scenario,
            partition,
            out,
            threads,
        } => sweep(&scenario, partition.as_deref(), out, threads),
        Cmd::SweepMerge {
            scenario,
            parts,
            out,
        } => sweep_merge(&scenario, &parts, out),
        Cmd::Replay {
            recording,
            scenario,
            sets,
            tolerance_steps,
        } => {
            let parsed: Result<Vec<_>, _> = sets
                .iter()
                .map(|s| bench_rig::replay::parse_set(s))
                .collect();
            let result = parsed.and_then(|sets| {
                bench_rig::replay::replay(&recording, scenario.as_deref(), &sets, tolerance_steps)
            });
            match result {
                Ok(r) => {
                    println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
                    match r.first_divergence {
                        None => {
                            println!(
                                "replay: {} commands of `{}` reproduced (max difference {} steps)",
                                r.rows, r.controller, r.max_abs_diff_steps
                            );
                            ExitCode::SUCCESS
                        }
                        Some(d) => {
                            eprintln!(
                                "replay: `{}` diverges at t = {} s (period {}): recorded {} steps, replayed {}",
                                r.controller, d.t_s, d.k, d.recorded_steps, d.replayed_steps
                            );
                            ExitCode::from(1)
                        }
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Cmd::Tune {
            scenario,
            out,
            scales,
            repeats,
            link,
        } => {
            let sc = match load(Some(&scenario)) {
                Ok(s) => s,
                Err(c) => return c,
            };
            match tune_cmd(&sc, &out, &scales, repeats, &link) {
                Ok(text) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(e),
            }
        }
        Cmd::Design { scenario } => {
            let sc = match load(scenario.as_deref()) {
                Ok(s) => s,
                Err(c) => return c,
            };
            match design_report(&sc) {
                Ok(text) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => fail(e),
            }
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
enum TransportArg {
    /// The controller is called directly (lockstep, deterministic).
    InProcess,
    /// The plant-emulator and controller binaries over Zenoh on loopback (docs/hil.md).
    Zenoh,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
enum ModeArg {
    Lockstep,
    Realtime,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
enum Side {
    /// Spawned by tidebench (the default).
    Spawned,
    /// Not started: tidebench waits for any process that speaks the wire format.
    External,
}

#[derive(clap::Args, Clone, Debug)]
struct HilArgs {
    #[arg(long, value_enum, default_value = "in-process")]
    transport: TransportArg,
    /// Zenoh only: lockstep (wait for every command) or realtime (paced on the wall clock).
    #[arg(long, value_enum, default_value = "lockstep")]
    mode: ModeArg,
    /// Zenoh only: `external` starts no controller and waits for one.
    #[arg(long, value_enum, default_value = "spawned")]
    controller: Side,
    /// Zenoh only: `external` starts no plant emulator and waits for one.
    #[arg(long, value_enum, default_value = "spawned")]
    plant: Side,
    /// Zenoh only: run just these controllers of the scenario (repeatable). With
    /// `--controller external` the first controller of the scenario (or this one) labels the
    /// run and gives its thresholds.
    #[arg(long = "only")]
    only: Vec<String>,
    /// Zenoh only: a Zenoh json5 configuration file for every process (used as given).
    #[arg(long)]
    zenoh_config: Option<PathBuf>,
    /// Zenoh only: the plant emulator listens on tcp/127.0.0.1:PORT (default: a free port).
    #[arg(long)]
    port: Option<u16>,
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    prefix: String,
    /// Zenoh only: override the scenario's run length (e.g. a 10-minute real-time run).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Zenoh only: how long to wait for each peer to appear.
    #[arg(long, default_value_t = 10.0)]
    startup_timeout_s: f64,
}

impl HilArgs {
    fn only_names(&self, sc: &Scenario) -> Option<Vec<String>> {
        if !self.only.is_empty() {
            Some(self.only.clone())
        } else if self.controller == Side::External {
            sc.file.controllers.first().map(|c| vec![c.name.clone()])
        } else {
            None
        }
    }
}

#[derive(clap::Args, Clone, Debug)]
struct LatencyArgs {
    /// Round trips per second (0: back to back, as z_ping does).
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// Measured round trips of each kind (after the warm-up).
    #[arg(long, default_value_t = 2000)]
    samples: u64,
    /// Warm-up round trips of each kind, not recorded.
    #[arg(long, default_value_t = 200)]
    warmup: u64,
    /// Payload of the bare ping-pong (the SensorSample is 84 bytes).
    #[arg(long, default_value_t = 84)]
    payload_bytes: usize,
    /// Scenario whose controller answers the samples (default scenarios/paper-sinusoid.toml).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Controller of that scenario (default: its first).
    #[arg(long)]
    controller: Option<String>,
    /// Also run this scenario in lockstep over Zenoh (same run) and compare its cost per period
    /// with the back-to-back bare round trip.
    #[arg(long)]
    lockstep: Option<PathBuf>,
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long, default_value = "tidebench/latency")]
    prefix: String,
}

mod diagnose_cli;
mod hil_cli;
mod tune_link;

fn tune_cmd(
    sc: &Scenario,
    out: &Path,
    scales: &[String],
    repeats: u32,
    link: &tune_link::TuneLinkArgs,
) -> Result<String, BenchError> {
    use bench_rig::tune;
    let parsed = scales
        .iter()
        .map(|s| tune::parse_scale(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(BenchError::Model)?;
    let t = match link.transport {
        TransportArg::InProcess => tune::tune(&tune::with_scales(sc, &parsed), repeats)?,
        TransportArg::Zenoh if !parsed.is_empty() => {
            return Err(BenchError::Model(
                "--scale changes the emulated plant in process; through the link the plant is \
                 what it is (put a change in the scenario's [plant] for the emulator)"
                    .into(),
            ))
        }
        TransportArg::Zenoh => tune_link::tune(sc, repeats, link)?,
    };
    let sc = tune::with_scales(sc, &parsed);
    let mut command = format!("tidebench tune {}", sc.path.display());
    for s in scales {
        command.push_str(&format!(" --scale {s}"));
    }
    command.push_str(&link.command_flags());
    command.push_str(&format!(" --repeats {repeats} --out {}", out.display()));
    let text = tune::tuned_scenario_text(&sc, &t, out, &command)?;
    // What is written must load: a tuned file `check` refuses is not an output (e.g. an
    // identification too short for the rules: a zero dead time gives AMIGO no finite gain).
    if let Err(e) = scenario::parse(&text, out) {
        eprint!("{}", tune::describe(&t));
        return Err(BenchError::Model(format!(
            "the tuned scenario would not load, not written: {e}"
        )));
    }
    std::fs::write(out, text).map_err(|source| BenchError::Io {
        path: out.display().to_string(),
        source,
    })?;
    scenario::load(out)?;
    Ok(format!("{}wrote {}\n", tune::describe(&t), out.display()))
}

fn design_report(sc: &Scenario) -> Result<String, BenchError> {
    let plant = summary::plant_for(sc, None)?;
    let id = summary::identify_plant(sc, &plant)?;
    let h = *sc.file.scenario.control_period_s.get_ref();
    let limits = bench_rig::run::limits_for(sc, &plant);
    let d = bench_rig::design::ipi_rule(&id, h, limits.max_rate_steps_per_s)
        .map_err(BenchError::Model)?;
    let f = id.fopdt();
    let simc = controller::tuning::simc_pi(&f, f.tau_s.max(10.0 * f.delay_s) / 4.0);
    let amigo = controller::tuning::amigo_pi(&f);
    Ok(format!(
        "step test on {} at {} cm (+{} steps at t = 0, h = {h} s):\n  \
         K = {:.4e} cm/step, tau = {:.2} s, theta = {:.2} s, b = K/tau = {:.4e} cm/(s step), noise sigma = {:.4} cm, fit rms = {:.4} cm\n\
         PI, SIMC (tau_c = tau/4): kp_steps_per_cm = {:.0}, ti_s = {:.1}\n\
         PI, AMIGO: kp_steps_per_cm = {:.0}, ti_s = {:.1}\n\
         i-PI, rule (omega_n = {:.4} rad/s, limited by {}):\n  \
         alpha_cm_per_s_step = {:.4e}\n  kp_steps_per_cm = {:.1}\n  ti_s = {:.2}\n  derivative = {{ kind = \"levant\", l_cm_per_s2 = {:.4e} }}\n",
        plant.name(), sc.operating_level_cm(), id.step_steps,
        id.gain_cm_per_step, id.tau_s, id.delay_s, id.input_gain_cm_per_s_step, id.noise_sigma_cm, id.fit_rms_cm,
        simc.kp_steps_per_cm, simc.ti_s, amigo.kp_steps_per_cm, amigo.ti_s,
        d.omega_n_rad_s, d.limited_by, d.alpha_cm_per_s_step, d.kp_steps_per_cm, d.ti_s, d.levant_l_cm_per_s2
    ))
}
