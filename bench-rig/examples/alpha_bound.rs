//! The alpha stability bound against the plain i-PI on the emulated flume (bench-rig
//! src/alpha_bound.rs; docs/delay.md, "The stability bound").
//!
//! `cargo run --release -p bench-rig --example alpha_bound [probe_noise_factor [seed
//! [duration_s]]]` (defaults: the probe's noise and quantisation scaled by 1e-3, seed 2019,
//! 1440 s runs, as tests/alpha_bound_on_flume.rs) prints the tables of docs/delay.md: for probe
//! delays of 1, 2 and 4 s, b measured by the step test, d = the probe's delay in periods, and
//! the plain i-PI's verdict at b/alpha from 0.5 to 2 times 2 sin(pi/(4d+2)).

use anyhow::{Context, Result};
use bench_rig::alpha_bound::{BoundPlant, BoundRun, Setup, Verdict};
use std::path::PathBuf;

const DELAYS_S: [f64; 3] = [1.0, 2.0, 4.0];
const RATIOS: [f64; 11] = [0.5, 0.7, 0.8, 0.9, 0.95, 1.0, 1.05, 1.1, 1.25, 1.5, 2.0];

fn arg<T: std::str::FromStr>(i: usize, name: &str, default: T) -> Result<T> {
    match std::env::args().nth(i) {
        Some(s) => s
            .parse()
            .ok()
            .with_context(|| format!("{name}: `{s}` is not a number")),
        None => Ok(default),
    }
}

fn cell(run: &BoundRun) -> String {
    let limited = 100.0 * run.rate_limited_fraction;
    match run.verdict() {
        Verdict::Holds => format!("holds {limited:.0} %"),
        Verdict::BreaksDown => format!(
            "**breaks** {limited:.0} %, {:.2}",
            run.oscillation_period_s / run.predicted_period_s
        ),
        Verdict::Neither => format!(
            "neither {limited:.0} %, {:.2}",
            run.oscillation_period_s / run.predicted_period_s
        ),
    }
}

fn main() -> Result<()> {
    let noise: f64 = arg(1, "probe_noise_factor", 1e-3)?;
    let seed: u64 = arg(2, "seed", 2019)?;
    let duration_s: f64 = arg(3, "duration_s", 1440.0)?;
    let model = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/padova-flume.toml");
    println!("probe noise and quantisation x {noise}, seed {seed}, {duration_s} s runs");
    println!();
    println!("| probe delay | d | b measured [cm/(s step)] | step-test dead time [s] | bound | predicted period [s] |");
    println!("|---|---|---|---|---|---|");
    let mut plants = Vec::new();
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
        println!(
            "| {delay} s | {} | {:.4e} | {:.2} | {:.4} | {:.1} |",
            bp.delay_samples,
            bp.input_gain_cm_per_s_step,
            bp.fopdt_delay_s,
            bp.bound,
            bp.predicted_period_s()
        );
        plants.push(bp);
    }
    println!();
    print!("| (b/alpha) / bound |");
    for bp in &plants {
        print!(" d = {} |", bp.delay_samples);
    }
    println!();
    println!("|---|{}", "---|".repeat(plants.len()));
    for r in RATIOS {
        print!("| {r} |");
        for bp in &plants {
            print!(" {} |", cell(&bp.run_at(r)?));
        }
        println!();
    }
    Ok(())
}
