//! The command-line options of the runs over Zenoh, shared by the `tidebench` CLI (which
//! flattens them into its subcommands) and this crate's runner.

use crate::auth::RunNonce;
use bench_rig::scenario::{FidelitySpec, Scenario};
use clap::ValueEnum;
use std::path::PathBuf;

/// `--fidelity`: the stepper model of the run (overrides the scenario's).
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum FidelityArg {
    /// The reduced drive (pulses to travel).
    Reduced,
    /// The full-fidelity drive (eq. 1: motor currents, detent).
    Full,
}

impl FidelityArg {
    /// The scenario-file value it stands for.
    pub fn spec(self) -> FidelitySpec {
        match self {
            FidelityArg::Reduced => FidelitySpec::Reduced,
            FidelityArg::Full => FidelitySpec::Full,
        }
    }

    /// Its spelling on a command line (`--fidelity reduced`).
    pub fn flag(self) -> &'static str {
        match self {
            FidelityArg::Reduced => "reduced",
            FidelityArg::Full => "full",
        }
    }
}

/// `--transport`: how the bench reaches the controller.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum TransportArg {
    /// The controller is called directly (lockstep, deterministic).
    InProcess,
    /// The tidebench-plant and tidebench-controller binaries over Zenoh on loopback
    /// (docs/hil.md).
    Zenoh,
}

/// `--mode`: how the plant emulator paces a run over Zenoh.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum ModeArg {
    /// The plant emulator waits for every command: simulated time, as fast as the commands
    /// come.
    Lockstep,
    /// Paced on the wall clock at the control period: a command not in by its deadline is a
    /// deadline miss and the last one is held (the watchdog counts it, docs/watchdog.md).
    Realtime,
}

/// `--controller`, `--plant`: whether tidebench starts that side of the loop itself.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum Side {
    /// Spawned by tidebench (the default).
    Spawned,
    /// Not started: tidebench waits for any process that speaks the wire format.
    External,
}

/// `--startup-timeout-s` when not given \[s\].
pub const DEFAULT_STARTUP_TIMEOUT_S: f64 = 10.0;

/// The transport options of `tidebench run` (flattened into it): in process, or over Zenoh
/// with the node binaries and how they are started and paced.
#[derive(clap::Args, Clone, Debug)]
pub struct HilArgs {
    /// In process (the default), or over Zenoh between the node binaries (docs/hil.md).
    #[arg(long, value_enum, default_value = "in-process")]
    pub transport: TransportArg,
    /// Zenoh only: lockstep (wait for every command) or realtime (paced on the wall clock).
    #[arg(long, value_enum, default_value = "lockstep")]
    pub mode: ModeArg,
    /// Zenoh only: `external` starts no controller and waits for one.
    #[arg(long, value_enum, default_value = "spawned")]
    pub controller: Side,
    /// Zenoh only: `external` starts no plant emulator and waits for one.
    #[arg(long, value_enum, default_value = "spawned")]
    pub plant: Side,
    /// Zenoh only: run just these controllers of the scenario (repeatable). With
    /// `--controller external` the first controller of the scenario (or this one) labels the
    /// run and gives its thresholds.
    #[arg(long = "only")]
    pub only: Vec<String>,
    /// Zenoh only: a Zenoh json5 configuration file for every process (used as given).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Zenoh only: the plant emulator listens on tcp/127.0.0.1:PORT (default: a free port).
    #[arg(long)]
    pub port: Option<u16>,
    /// Zenoh only: the key prefix of the rig (`<prefix>/sample`, `<prefix>/command`, ...).
    #[arg(long, default_value = wire::DEFAULT_PREFIX)]
    pub prefix: String,
    /// Override the scenario's run length, s (a short in-process try, or a 10-minute real-time
    /// run over Zenoh).
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Zenoh only: how long to wait for each peer to appear.
    #[arg(long, default_value_t = DEFAULT_STARTUP_TIMEOUT_S)]
    pub startup_timeout_s: f64,
    /// Zenoh only: the run's nonce, 16 hex digits; the bench takes only records that carry it
    /// (docs/hil.md, "Who may write the record"). Default: a random one per run, passed to the
    /// spawned plant. With `--plant external`, give the plant's own `--run-nonce`; without it
    /// the bench takes the nonce of the plant's first row.
    #[arg(long, value_parser = parse_run_nonce)]
    pub run_nonce: Option<RunNonce>,
}

fn parse_run_nonce(s: &str) -> Result<RunNonce, String> {
    RunNonce::parse(s).map_err(|e| e.to_string())
}

impl HilArgs {
    /// The Zenoh-only options this command line sets away from their defaults (`--mode`,
    /// `--controller`, ...), by flag: each is refused without `--transport zenoh`, where it
    /// would otherwise be ignored without a word.
    pub fn zenoh_only_set(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        let mut flag = |set: bool, name: &'static str| {
            if set {
                v.push(name);
            }
        };
        flag(self.mode != ModeArg::Lockstep, "--mode");
        flag(self.controller != Side::Spawned, "--controller");
        flag(self.plant != Side::Spawned, "--plant");
        flag(!self.only.is_empty(), "--only");
        flag(self.zenoh_config.is_some(), "--zenoh-config");
        flag(self.port.is_some(), "--port");
        flag(self.prefix != wire::DEFAULT_PREFIX, "--prefix");
        flag(
            self.startup_timeout_s != DEFAULT_STARTUP_TIMEOUT_S,
            "--startup-timeout-s",
        );
        flag(self.run_nonce.is_some(), "--run-nonce");
        v
    }

    /// The controllers of `sc` this run is limited to: `--only`, or with an external controller
    /// the first of the scenario (it labels the run); `None`: all of them.
    pub fn only_names(&self, sc: &Scenario) -> Option<Vec<String>> {
        if !self.only.is_empty() {
            Some(self.only.clone())
        } else if self.controller == Side::External {
            sc.file.controllers.first().map(|c| vec![c.name.clone()])
        } else {
            None
        }
    }
}

/// The options of `tidebench latency`.
#[derive(clap::Args, Clone, Debug)]
pub struct LatencyArgs {
    /// Round trips per second (0: back to back, as z_ping does).
    #[arg(long, default_value_t = 100.0)]
    pub rate_hz: f64,
    /// Measured round trips of each kind (after the warm-up).
    #[arg(long, default_value_t = 2000)]
    pub samples: u64,
    /// Warm-up round trips of each kind, not recorded.
    #[arg(long, default_value_t = 200)]
    pub warmup: u64,
    /// Payload of the bare ping-pong (the SensorSample is 84 bytes).
    #[arg(long, default_value_t = 84)]
    pub payload_bytes: usize,
    /// Scenario whose controller answers the samples (default: the shipped scenarios/paper-sinusoid.toml, embedded).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Controller of that scenario (default: its first).
    #[arg(long)]
    pub controller: Option<String>,
    /// Also run this scenario in lockstep over Zenoh (same run) and compare its cost per period
    /// with the back-to-back bare round trip.
    #[arg(long)]
    pub lockstep: Option<PathBuf>,
    /// Output folder for latency.json and latency.hlog (default: a fresh folder under
    /// reports/runs/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Key prefix of the measurement (the controller's samples go under `<prefix>/ctrl`).
    #[arg(long, default_value = "tidebench/latency")]
    pub prefix: String,
    /// Loopback port the bench's router listens on (default: a free one).
    #[arg(long)]
    pub port: Option<u16>,
}
