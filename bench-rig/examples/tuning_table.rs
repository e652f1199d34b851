//! The tables of docs/tuning.md: the foundation's controllers against those `tidebench tune`
//! proposes on the paper scenarios, and the retuned controllers after +-30 % plant changes.
//!
//! `cargo run --release -p bench-rig --example tuning_table` (prints markdown).

use anyhow::{Context, Result};
use bench_rig::run::{run_controller, Outcome};
use bench_rig::scenario::{self, Scenario};
use bench_rig::summary::plant_for;
use bench_rig::tune;
use std::path::PathBuf;

fn itse(sc: &Scenario, name: &str, out: &std::path::Path) -> Result<String> {
    let plant = plant_for(sc, None)?;
    let spec = sc
        .file
        .controllers
        .iter()
        .find(|c| c.name == name)
        .with_context(|| format!("no controller {name}"))?;
    let run = run_controller(sc, &plant, spec, out)?;
    Ok(match run.outcome {
        Outcome::Completed => format!("{:.0}", run.metrics.itse_cm2_s2),
        _ => "failed".into(),
    })
}

fn tuned(base: &Scenario, root: &std::path::Path) -> Result<(Scenario, tune::Tuning)> {
    let t = tune::tune(base, 5)?;
    let path = root.join("scenarios/.tuned.toml");
    let text = tune::tuned_scenario_text(base, &t, &path, "tuning_table")?;
    Ok((scenario::parse(&text, &path)?, t))
}

fn main() -> Result<()> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let work = std::env::temp_dir().join(format!("tuning-table-{}", std::process::id()));
    std::fs::create_dir_all(&work)?;
    println!("ITSE [cm^2 s^2], 1440 s runs (measured level):\n");
    println!("| scenario | PI (Table 3) | i-PI (rule) | PI (SIMC, tuned) | PI (AMIGO, tuned) | i-PI (tuned) | i-PI delay-aware (tuned) | d |");
    println!("|---|---|---|---|---|---|---|---|");
    for name in ["paper-sinusoid", "paper-ebb", "paper-flood"] {
        let base = scenario::load(&root.join(format!("scenarios/{name}.toml")))?;
        let (t_sc, t) = tuned(&base, &root)?;
        let da = if t.ipi_delay.is_some() {
            itse(&t_sc, tune::IPI_DELAY_NAME, &work)?
        } else {
            "-".into()
        };
        println!(
            "| {name} | {} | {} | {} | {} | {} | {da} | {} |",
            itse(&base, "PI (Table 3)", &work)?,
            itse(&base, "i-PI (rule)", &work)?,
            itse(&t_sc, tune::SIMC_NAME, &work)?,
            itse(&t_sc, tune::AMIGO_NAME, &work)?,
            itse(&t_sc, tune::IPI_NAME, &work)?,
            t.delay_samples
        );
    }
    println!("\nRetuned after a plant change (paper-sinusoid, `tidebench tune scenarios/paper-sinusoid.toml --scale X --out F`), ITSE [cm^2 s^2]:\n");
    println!("| change | b [cm/(s step)] | PI (Table 3), not retuned | i-PI (rule), not retuned | PI (AMIGO, retuned) | i-PI (retuned) |");
    println!("|---|---|---|---|---|---|");
    let base = scenario::load(&root.join("scenarios/paper-sinusoid.toml"))?;
    for flag in [
        "weir.discharge_coefficient=0.7",
        "weir.discharge_coefficient=1.3",
        "inlet.area_m2=0.7",
        "inlet.area_m2=1.3",
        "pump.flow_m3_s=0.7",
        "pump.flow_m3_s=1.3",
    ] {
        let changed = tune::with_scales(
            &base,
            &[tune::parse_scale(flag).map_err(anyhow::Error::msg)?],
        );
        let (t_sc, t) = tuned(&changed, &root)?;
        println!(
            "| {flag} | {:.3e} | {} | {} | {} | {} |",
            t.fopdt.input_gain_cm_per_s_step.mean,
            itse(&changed, "PI (Table 3)", &work)?,
            itse(&changed, "i-PI (rule)", &work)?,
            itse(&t_sc, tune::AMIGO_NAME, &work)?,
            itse(&t_sc, tune::IPI_NAME, &work)?,
        );
    }
    let _ = std::fs::remove_dir_all(&work);
    Ok(())
}
