//! `tidebench completions SHELL`: the shell's completion script for every subcommand and
//! option, generated from the same command-line definition `main` parses (clap_complete), on
//! stdout.

use crate::error::{CliError, Status};
use clap::CommandFactory;

/// `tidebench completions`.
#[derive(clap::Args)]
pub struct CompletionsArgs {
    /// The shell to complete in.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

/// Writes the script to stdout.
pub fn run(a: &CompletionsArgs) -> Result<Status, CliError> {
    let mut cmd = crate::Cli::command();
    clap_complete::generate(a.shell, &mut cmd, "tidebench", &mut std::io::stdout());
    Ok(Status::Done)
}
