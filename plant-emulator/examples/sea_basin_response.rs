//! Where the Saint-Venant channel and the two-volume sea basin part: amplitude ratio and delay
//! of the inlet level behind the weir level, crest forced sinusoidally (7.5 mm, around the
//! 33.5 cm equilibrium) over periods from 2 s to 1 h. Prints a markdown table; with
//! `--figure DIR` also writes `DIR/sea-basin-ratio.{svg,png}` and `DIR/sea-basin-lag.{svg,png}`.
//!
//! `cargo run --release -p plant-emulator --example sea_basin_response -- --figure docs/img`
use plant_emulator::saint_venant::SaintVenantConfig;
use plant_emulator::sea_response::{inlet_response, InletResponse, SeaModel};
use reports::chart::{render, Chart, Series};

const CREST_AMPLITUDE_M: f64 = 0.0075;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let figure_dir = match args.iter().position(|a| a == "--figure") {
        Some(i) => Some(std::path::PathBuf::from(
            args.get(i + 1).ok_or("--figure needs a directory")?,
        )),
        None => None,
    };
    let plant = plant_emulator::load_model(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/padova-flume.toml"
    )))?;
    let sv = SeaModel::SaintVenant(SaintVenantConfig::default());
    // 2 s .. 3600 s, 12 points per decade.
    let periods: Vec<f64> = (0..=40)
        .map(|k| 2.0 * 10f64.powf(k as f64 / 12.0))
        .filter(|t| *t <= 3600.0)
        .collect();
    let mut rows: Vec<(InletResponse, InletResponse)> = Vec::new();
    println!("| period s | two-volume ratio | two-volume delay s | Saint-Venant ratio | Saint-Venant delay s |");
    println!("|---:|---:|---:|---:|---:|");
    for &t in &periods {
        let n = if t <= 60.0 { 24 } else { 6 };
        let a = inlet_response(&plant, SeaModel::TwoVolume, CREST_AMPLITUDE_M, t, n)?;
        let b = inlet_response(&plant, sv, CREST_AMPLITUDE_M, t, n)?;
        println!(
            "| {t:.1} | {:.4} | {:.3} | {:.4} | {:.3} |",
            a.amplitude_ratio, a.lag_s, b.amplitude_ratio, b.lag_s
        );
        rows.push((a, b));
    }
    if let Some(dir) = figure_dir {
        std::fs::create_dir_all(&dir)?;
        let x: Vec<f64> = periods.iter().map(|t| t.log10()).collect();
        let col = |f: &dyn Fn(&(InletResponse, InletResponse)) -> f64| -> Vec<f64> {
            rows.iter().map(f).collect()
        };
        let (r2, rs) = (col(&|r| r.0.amplitude_ratio), col(&|r| r.1.amplitude_ratio));
        let (l2, ls) = (col(&|r| r.0.lag_s), col(&|r| r.1.lag_s));
        let c = chart(
            &x,
            "Inlet / weir level amplitude ratio",
            "amplitude ratio (-)",
            &r2,
            &rs,
        );
        let (svg, _) = render(&c, &dir.join("sea-basin-ratio"))?;
        let c = chart(
            &x,
            "Delay of the inlet level behind the weir level",
            "delay (s)",
            &l2,
            &ls,
        );
        let (svg2, _) = render(&c, &dir.join("sea-basin-lag"))?;
        eprintln!("wrote {} and {}", svg.display(), svg2.display());
    }
    Ok(())
}

fn chart<'a>(
    x: &'a [f64],
    title: &'a str,
    y_label: &'a str,
    a: &'a [f64],
    b: &'a [f64],
) -> Chart<'a> {
    Chart::new(
        title,
        "log10(forcing period / s)",
        y_label,
        vec![
            Series::line("two volumes", x, a),
            Series::line("Saint-Venant, 16 cells", x, b),
        ],
    )
}
