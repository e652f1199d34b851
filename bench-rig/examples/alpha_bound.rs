//! The alpha stability bound against the plain i-PI on the emulated flume (bench-rig
//! src/alpha_bound.rs; docs/delay.md, "The stability bound").
//!
//! `cargo run --release -p bench-rig --example alpha_bound [probe_noise_factor [seed [duration_s]]]` (default
//! 0.001: the probe's noise and quantisation scaled by 1e-3; seed 2019; 600 s runs) prints the table of docs/delay.md:
//! for probe delays of 1, 2 and 4 s, b measured by the step test, d = the probe's delay in
//! periods, and the plain i-PI at b/alpha from 0.5 to 2 times 2 sin(pi/(4d+2)).

use anyhow::{Context, Result};
use bench_rig::alpha_bound::{BoundPlant, Setup, Verdict};
use std::path::PathBuf;

const DELAYS_S: [f64; 3] = [1.0, 2.0, 4.0];
const RATIOS: [f64; 11] = [0.5, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0];

fn main() -> Result<()> {
    let noise: f64 = match std::env::args().nth(1) {
        Some(s) => s.parse().context("probe_noise_factor: expected a number")?,
        None => 1e-3,
    };
    let seed: u64 = match std::env::args().nth(2) {
        Some(s) => s.parse().context("seed: expected an integer")?,
        None => 2019,
    };
    let duration_s: f64 = match std::env::args().nth(3) {
        Some(s) => s.parse().context("duration_s: expected a number")?,
        None => 600.0,
    };
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/padova-flume.toml");
    println!("probe noise and quantisation x {noise}, seed {seed}, {duration_s} s runs");
    println!();
    println!("| probe delay | d | b measured [cm/(s step)] | bound | b/alpha / bound | verdict | RMS du / top speed | rate-limited | period / (4d+2)h | max true error [cm] |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for delay in DELAYS_S {
        let bp = BoundPlant::new(
            &model,
            Setup {
                probe_delay_s: delay,
                probe_noise_factor: noise,
                duration_s,
                seed,
            },
        )?;
        eprintln!(
            "probe delay {delay} s: b = {:.4e}, step-test dead time {:.2} s, d = {}, bound {:.4}, predicted period {:.1} s",
            bp.input_gain_cm_per_s_step,
            bp.fopdt_delay_s,
            bp.delay_samples,
            bp.bound,
            bp.predicted_period_s()
        );
        for r in RATIOS {
            let run = bp.run_at(r)?;
            let verdict = match run.verdict() {
                Verdict::Holds => "holds",
                Verdict::BreaksDown => "breaks down",
                Verdict::Neither => "neither",
            };
            println!(
                "| {delay} s | {} | {:.3e} | {:.4} | {r} | {verdict} | {:.2} | {:.0} % | {:.2} | {:.3} |",
                bp.delay_samples,
                bp.input_gain_cm_per_s_step,
                bp.bound,
                run.rms_du_steps / run.top_speed_steps_per_period,
                100.0 * run.rate_limited_fraction,
                run.oscillation_period_s / run.predicted_period_s,
                run.max_abs_true_error_cm
            );
        }
    }
    Ok(())
}
