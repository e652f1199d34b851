//! The footprint table of the independent concealed suite (docs/diagnosis.md, "An independent
//! concealed suite"): for every case, the RMS difference to the same case with nothing hidden
//! (same drift and seeds), in noise units of each channel, as a markdown table.
//!
//! `cargo run --release -p bench-rig --example conceal_footprints [-- --duration-s 1440 --threads 2]`

use bench_rig::conceal::{footprint, suite, Bench};

fn arg(name: &str, default: f64) -> Result<f64, String> {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse::<f64>().ok())
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| format!("{name}: expected a positive number")),
    }
}

fn main() -> std::process::ExitCode {
    let run = || -> Result<String, String> {
        let duration_s = arg("--duration-s", 1440.0)?;
        let threads = arg("--threads", 2.0)? as usize;
        let bench = Bench::embedded().map_err(|e| e.to_string())?;
        let cases = suite::suite(duration_s);
        let rows =
            footprint::footprint_table(&bench, &cases, threads).map_err(|e| e.to_string())?;
        Ok(format!(
            "Footprints over {duration_s} s (RMS difference to the same case with nothing hidden, in noise sigmas: probes {} cm, potentiometer {} mm):\n\n{}",
            bench.constants().probe_inlet.sigma,
            bench.constants().weir_pot.sigma,
            footprint::markdown(&rows)
        ))
    };
    match run() {
        Ok(t) => {
            print!("{t}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}
