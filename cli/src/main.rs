//! `tidebench`: the command line over the bench-rig library and hil's runner. `main` parses,
//! dispatches to one file per subcommand ([`cmd`]) and turns the result into the exit status
//! in one place ([`error::exit_code`]: 0 done, 1 a finding, 2 bad input, 3 a failed run,
//! 4 an unexplained mismatch).

/// `println!` for the human lines of a command: on stdout, or on stderr under `--json` (where
/// stdout is the command's JSON result alone).
macro_rules! say {
    ($($t:tt)*) => {
        if $crate::out::json() { eprintln!($($t)*) } else { println!($($t)*) }
    };
}

/// `print!` of [`say!`].
macro_rules! say_raw {
    ($($t:tt)*) => {
        if $crate::out::json() { eprint!($($t)*) } else { print!($($t)*) }
    };
}

mod cmd;
mod error;
mod load;
mod out;
mod publish;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "tidebench",
    version,
    about = "Hardware-in-the-loop bench for the Padova tide generator",
    after_help = "Exit status: 0 done; 1 a finding (a threshold broken, a replay diverged, physics named); 2 bad input; 3 a run that could not be made or written; 4 an unexplained mismatch. Each subcommand's --help says which of these it gives."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario in lockstep and write recordings and summary.json (default: the embedded
    /// paper sinusoid).
    #[command(after_help = error::statuses::RUN)]
    Run(cmd::run::RunArgs),
    /// Zenoh latency: the bare ping-pong between two processes and the sensor-to-command round
    /// trip through the real controller process, side by side, with HdrHistogram logs.
    #[command(after_help = error::statuses::LATENCY)]
    Latency(hil::args::LatencyArgs),
    /// Run scenarios and exit 1 when any threshold they set is broken.
    #[command(after_help = error::statuses::CHECK)]
    Check(cmd::check::CheckArgs),
    /// Identify the scenario's plant with a step test and print the PI (SIMC, AMIGO) and i-PI
    /// (the documented rule) parameters it gives.
    #[command(after_help = error::statuses::DESIGN)]
    Design(cmd::design::DesignArgs),
    /// Identify the scenario's plant (repeated step tests: FOPDT with its uncertainty) and write
    /// a scenario with PI (SIMC, AMIGO), i-PI and, with a dead time, delay-aware i-PI
    /// parameters, which `tidebench check` runs (docs/tuning.md).
    #[command(after_help = error::statuses::TUNE)]
    Tune(cmd::tune::TuneArgs),
    /// Locate and name what a model leaves out of a recording, add it, and prove the fit
    /// improves on held-out data (docs/diagnosis.md).
    #[command(after_help = error::statuses::DIAGNOSE)]
    Diagnose(cmd::diagnose::DiagnoseArgs),
    /// Write a closed-loop flume recording with one hidden effect (or none) and a few per cent
    /// of parameter drift, seeded, for testing the diagnosis (docs/diagnosis.md).
    #[command(after_help = error::statuses::CONCEAL)]
    Conceal(cmd::conceal::ConcealArgs),
    /// Run the scenario's sweep table (plant variations and seeds) in parallel, gate on quantiles;
    /// exit 1 when a gate fails. With --partition K/N, run only that share (write its part).
    #[command(after_help = error::statuses::SWEEP)]
    Sweep(cmd::sweep::SweepArgs),
    /// Merge the parts of a partitioned sweep into the summary one machine would write.
    #[command(after_help = error::statuses::SWEEP_MERGE)]
    SweepMerge(cmd::sweep_merge::SweepMergeArgs),
    /// Re-run the controller of a recording on its recorded sensor stream and compare the
    /// commands; exit 1 at a divergence (naming its time) or when the recording was cut short
    /// (truncated), 0 when all of a complete recording's match, 2 when it is damaged.
    #[command(after_help = error::statuses::REPLAY)]
    Replay(cmd::replay::ReplayArgs),
    /// Print the shell completion script of every subcommand and option (bash, zsh, fish,
    /// elvish, powershell), e.g. `tidebench completions bash > ~/.local/share/bash-completion/completions/tidebench`.
    #[command(after_help = error::statuses::COMPLETIONS)]
    Completions(cmd::completions::CompletionsArgs),
    /// List the scenarios, models and data files shipped inside the binary (a scenario runs
    /// by its name, `tidebench run paper-ebb`), or write them out with --write DIR.
    #[command(after_help = error::statuses::SHIPPED)]
    Shipped(cmd::shipped::ShippedArgs),
}

fn main() -> ExitCode {
    // A closed pipe (`tidebench ... | head`) ends the process quietly, as for any Unix tool,
    // instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: resetting a signal disposition to its default before any thread exists.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    hil::logging::init();
    let result = match Cli::parse().cmd {
        Cmd::Run(a) => cmd::run::run(&a),
        Cmd::Latency(a) => cmd::latency::run(&a),
        Cmd::Check(a) => cmd::check::run(&a),
        Cmd::Design(a) => cmd::design::run(&a),
        Cmd::Tune(a) => cmd::tune::run(&a),
        Cmd::Diagnose(a) => cmd::diagnose::run(&a),
        Cmd::Conceal(a) => cmd::conceal::run(&a),
        Cmd::Sweep(a) => cmd::sweep::run(&a),
        Cmd::SweepMerge(a) => cmd::sweep_merge::run(&a),
        Cmd::Replay(a) => cmd::replay::run(&a),
        Cmd::Completions(a) => cmd::completions::run(&a),
        Cmd::Shipped(a) => cmd::shipped::run(&a),
    };
    error::exit_code(result)
}
