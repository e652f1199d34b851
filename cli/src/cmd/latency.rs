//! `tidebench latency`: z_ping/z_pong-style round trips over Zenoh (hil's runner), with
//! HdrHistogram percentiles and interval logs.

use crate::error::{CliError, Status};
use crate::out;
use hil::args::LatencyArgs;

/// Measures and writes latency.json and the logs.
pub fn run(a: &LatencyArgs) -> Result<Status, CliError> {
    let mut a = a.clone();
    let held = out::claim(a.out.take(), "latency")?;
    a.out = Some(held.path().to_path_buf());
    hil::runner::latency(&a).map_err(|e| CliError::Run(format!("{e:#}")))?;
    Ok(Status::Done)
}
