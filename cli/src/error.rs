//! How a command ends, and the one place that turns that into the process's exit status.
//!
//! | status | meaning |
//! |---|---|
//! | 0 | done: every threshold held, a replay reproduced, a diagnosis found the model consistent |
//! | 1 | done, with a finding: a threshold broken, a replay diverged or its recording was cut short, missing physics named |
//! | 2 | bad input: a scenario, model, recording or argument (the message names file and field) |
//! | 3 | the run could not be made or written (a process, the network, the disk) |
//! | 4 | a diagnosis found a mismatch above the noise that its library does not explain |

use bench_rig::summary::BenchError;
use std::process::ExitCode;

/// A command that ran to its end, and what it found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Exit 0.
    Done,
    /// Exit 1: a threshold broken, a replay diverged or its recording was cut short (truncated),
    /// missing physics named.
    Finding,
    /// Exit 4: a mismatch the diagnosis's library does not explain.
    Unexplained,
}

/// A command that could not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Exit 2: the input is wrong (file, line and field in the message).
    #[error("{0}")]
    Input(String),
    /// Exit 3: the run could not be made or its outputs not written.
    #[error("{0}")]
    Run(String),
}

impl CliError {
    /// Bad input, from anything that displays.
    pub fn input(e: impl std::fmt::Display) -> Self {
        CliError::Input(e.to_string())
    }

    /// A failed run, from anything that displays.
    pub fn run(e: impl std::fmt::Display) -> Self {
        CliError::Run(e.to_string())
    }

    /// `path: error` as a failed run (a file or folder that could not be written).
    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        CliError::Run(format!("{}: {e}", path.display()))
    }
}

impl From<BenchError> for CliError {
    fn from(e: BenchError) -> Self {
        match e {
            BenchError::Model(_) | BenchError::Scenario(_) => CliError::Input(e.to_string()),
            _ => CliError::Run(e.to_string()),
        }
    }
}

/// The exit status of a command's result; errors are printed here, once.
pub fn exit_code(result: Result<Status, CliError>) -> ExitCode {
    let code = match result {
        Ok(Status::Done) => 0,
        Ok(Status::Finding) => 1,
        Ok(Status::Unexplained) => 4,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                CliError::Input(_) => 2,
                CliError::Run(_) => 3,
            }
        }
    };
    ExitCode::from(code)
}

/// Each subcommand's exit statuses, shown at the end of its `--help` (and checked against the
/// README's command table by a test).
pub mod statuses {
    /// `run`.
    pub const RUN: &str = "Exit status: 0 done (with --strict: the run's verdict is pass); 1 with --strict, the run's verdict is fail or ungated; 2 bad input; 3 the run could not be made or written.";
    /// `check`.
    pub const CHECK: &str = "Exit status: 0 every threshold set holds; 1 a threshold is broken, or none is set anywhere (nothing was checked); 2 bad input (nothing runs); 3 a run could not be made or written.";
    /// `latency`.
    pub const LATENCY: &str = "Exit status: 0 measured; 2 bad input; 3 the measurement could not be made (a node, the network).";
    /// `design`.
    pub const DESIGN: &str = "Exit status: 0 done; 2 bad input; 3 the step test could not be made.";
    /// `tune`.
    pub const TUNE: &str = "Exit status: 0 the tuned scenario written; 2 bad input; 3 the tests could not be made or written.";
    /// `diagnose`.
    pub const DIAGNOSE: &str = "Exit status: 0 consistent; 1 missing physics named; 4 unexplained (a mismatch the library does not explain); 2 bad input; 3 the model cannot be simulated or the outputs not written.";
    /// `conceal`.
    pub const CONCEAL: &str =
        "Exit status: 0 written; 2 bad input; 3 the recording could not be made or written.";
    /// `sweep`.
    pub const SWEEP: &str = "Exit status: 0 every gate holds (or none is set: ungated); 1 a gate is broken; 2 bad input; 3 a file could not be written.";
    /// `sweep-merge`.
    pub const SWEEP_MERGE: &str = "Exit status: 0 every gate holds (or none is set: ungated); 1 a gate is broken; 2 bad input (a missing or foreign share); 3 a file could not be written.";
    /// `replay`.
    pub const REPLAY: &str = "Exit status: 0 reproduced; 1 diverged or truncated; 2 bad input (a damaged recording, a foreign model); 3 the replay could not be made.";
    /// `completions`.
    pub const COMPLETIONS: &str = "Exit status: 0 printed; 2 an unknown shell.";
    /// `shipped`.
    pub const SHIPPED: &str = "Exit status: 0 listed or written; 3 a file could not be written.";
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_outcome_has_its_documented_exit_status() {
        let code = |r| format!("{:?}", exit_code(r));
        assert_eq!(code(Ok(Status::Done)), format!("{:?}", ExitCode::from(0)));
        assert_eq!(
            code(Ok(Status::Finding)),
            format!("{:?}", ExitCode::from(1))
        );
        assert_eq!(
            code(Ok(Status::Unexplained)),
            format!("{:?}", ExitCode::from(4))
        );
        assert_eq!(
            code(Err(CliError::input("x"))),
            format!("{:?}", ExitCode::from(2))
        );
        assert_eq!(
            code(Err(CliError::run("x"))),
            format!("{:?}", ExitCode::from(3))
        );
    }
}
