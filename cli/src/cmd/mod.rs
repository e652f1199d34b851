//! One file per subcommand: its arguments and its `run`, which returns a [`crate::error::Status`]
//! or a [`crate::error::CliError`] (main turns either into the exit status).

pub mod check;
pub mod completions;
pub mod conceal;
pub mod design;
pub mod diagnose;
pub mod emulate;
pub mod latency;
pub mod replay;
pub mod run;
pub mod shipped;
pub mod sweep;
pub mod sweep_merge;
pub mod tune;
