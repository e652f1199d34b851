//! `tidebench tune`: identify the scenario's plant (repeated step tests, in process or through
//! the link) and write a scenario with PI, i-PI and delay-aware i-PI parameters (docs/tuning.md).

use crate::error::{CliError, Status};
use crate::{load, out};
use bench_rig::scenario::{self, Scenario};
use bench_rig::summary::BenchError;
use hil::args::TransportArg;
use hil::tune_link::TuneLinkArgs;
use std::path::{Path, PathBuf};

/// `tidebench tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// Scenario file whose plant is identified.
    scenario: PathBuf,
    /// Where to write the tuned scenario.
    #[arg(long)]
    out: PathBuf,
    /// Change the plant before tuning, `component.field=factor` (repeatable), e.g.
    /// `weir.discharge_coefficient=1.3`; kept in the tuned scenario's plant table.
    #[arg(long = "scale")]
    scales: Vec<String>,
    /// Step tests with independent noise seeds (the uncertainty is their spread).
    #[arg(long, default_value_t = 5)]
    repeats: u32,
    #[command(flatten)]
    link: TuneLinkArgs,
}

/// Tunes and writes the scenario (the one file `--out`, locked while the tuning runs); prints
/// the identification.
pub fn run(a: &TuneArgs) -> Result<Status, CliError> {
    let sc = load::scenario(Some(&a.scenario))?;
    let mut held = out::claim_file(&a.out)?;
    let (text, identification) = tune_cmd(&sc, &a.out, &a.scales, a.repeats, &a.link)?;
    held.write(text.as_bytes())?;
    scenario::load(&a.out).map_err(CliError::input)?;
    println!("{identification}wrote {}", a.out.display());
    Ok(Status::Done)
}

fn tune_cmd(
    sc: &Scenario,
    out: &Path,
    scales: &[String],
    repeats: u32,
    link: &TuneLinkArgs,
) -> Result<(String, String), BenchError> {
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
        TransportArg::Zenoh => hil::tune_link::tune(sc, repeats, link)?,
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
    Ok((text, tune::describe(&t)))
}
