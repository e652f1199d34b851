//! ITSE against the level-probe delay for the PI (SIMC), the plain i-PI (the foundation's
//! rule) and the delay-aware i-PI, each tuned by `tidebench tune`'s code for that delay, on the
//! paper's sinusoid (scenarios/paper-sinusoid.toml with `[plant] sensor_delay_s`).
//!
//! `cargo run --release -p bench-rig --example itse_vs_delay` (from the repository root)
//! writes docs/img/itse-vs-delay.{svg,png} and prints the table of docs/delay.md.

use anyhow::{Context, Result};
use bench_rig::run::{run_controller, Outcome};
use bench_rig::summary::plant_for;
use bench_rig::{scenario, tune};
use reports::chart::{render, Chart, Series};
use std::path::{Path, PathBuf};

const DELAYS_S: [f64; 7] = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let base_path = root.join("scenarios/paper-sinusoid.toml");
    let base = std::fs::read_to_string(&base_path).context("paper-sinusoid.toml")?;
    let at = base.find("[reference]").context("no [reference]")?;
    let work = std::env::temp_dir().join(format!("itse-vs-delay-{}", std::process::id()));
    std::fs::create_dir_all(&work)?;
    let names = [tune::SIMC_NAME, tune::IPI_NAME, tune::IPI_DELAY_NAME];
    let mut itse: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    println!("| probe delay [s] | d [samples] | PI (SIMC) ITSE | i-PI (rule) ITSE | delay-aware i-PI ITSE | plain / delay-aware |");
    println!("|---|---|---|---|---|---|");
    for delay in DELAYS_S {
        let text = format!(
            "{}[plant]\nsensor_delay_s = {{ probe_inlet = {delay:?} }}\n\n{}",
            &base[..at],
            &base[at..]
        );
        let sc = scenario::parse(&text, &base_path)?;
        let t = tune::tune(&sc, 5)?;
        let out = root.join("scenarios/.itse-vs-delay.toml");
        let tuned_text = tune::tuned_scenario_text(&sc, &t, &out, "itse_vs_delay")?;
        let tuned = scenario::parse(&tuned_text, &out)?;
        let plant = plant_for(&tuned, None)?;
        let mut row = Vec::new();
        for (i, name) in names.iter().enumerate() {
            // Without a dead time of a period, tune proposes no delay-aware i-PI: it is the
            // plain i-PI then (d = 0 is the plain law bit for bit).
            let spec = tuned
                .file
                .controllers
                .iter()
                .find(|c| c.name == *name)
                .or_else(|| {
                    tuned
                        .file
                        .controllers
                        .iter()
                        .find(|c| c.name == tune::IPI_NAME)
                })
                .context("tuned controller")?;
            let run = run_controller(&tuned, &plant, spec, &work)?;
            let v = match run.outcome {
                Outcome::Completed => run.metrics.itse_cm2_s2,
                _ => f64::INFINITY,
            };
            itse[i].push(v);
            row.push(v);
        }
        println!(
            "| {delay} | {} | {:.0} | {:.0} | {:.0} | {:.1} |",
            t.delay_samples,
            row[0],
            row[1],
            row[2],
            row[1] / row[2]
        );
    }
    let _ = std::fs::remove_dir_all(&work);
    let logs: Vec<Vec<f64>> = itse
        .iter()
        .map(|v| v.iter().map(|x| x.log10()).collect())
        .collect();
    let labels = ["PI (SIMC)", "i-PI (rule)", "i-PI delay-aware"];
    let chart = Chart::new(
        "ITSE against level-probe delay, paper sinusoid, 1440 s",
        "probe delay [s]",
        "log10 ITSE [cm^2 s^2]",
        labels
            .iter()
            .zip(&logs)
            .map(|(n, y)| Series::line(n, &DELAYS_S, y))
            .collect(),
    );
    let stem: &Path = &root.join("docs/img/itse-vs-delay");
    let (svg, png) = render(&chart, stem)?;
    println!("wrote {} and {}", svg.display(), png.display());
    Ok(())
}
