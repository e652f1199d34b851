//! The rapier3d multibody drive against the lumped drive (reduced and full) on the paper
//! scenarios (closed loop, Table 3 PI, 480 s): max |difference| and RMS of the crest travel,
//! the multibody trajectory digest, and wall times. Needs the `rapier` feature:
//!
//! `cargo run --release -p plant-emulator --features rapier --example drive_cross_check`
#[path = "../tests/common/mod.rs"]
mod common;

use common::{closed_loop, diff, full_crest, DT};
use controller::reference::{M2M4Tide, Reference, Sinusoid};
use plant_emulator::rapier_drive::{trajectory_digest, RapierDrive, RapierDriveParams};
use std::time::Instant;

const BACKLASH_MM: f64 = 0.05;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = plant_emulator::load_model(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/padova-flume.toml"
    )))?;
    let params = RapierDriveParams::from_plant(&p, BACKLASH_MM)?;
    println!("{params:#?}");
    let sinusoid = Sinusoid::new(33.5, 0.75, 480.0, 0.0)?;
    let ebb = M2M4Tide::ebb(33.5, 1.5, 480.0, 0.15)?;
    let flood = M2M4Tide::flood(33.5, 1.5, 480.0, 0.15)?;
    let cases: [(&str, &dyn Reference); 3] =
        [("sinusoid", &sinusoid), ("ebb", &ebb), ("flood", &flood)];
    println!("| scenario (480 s) | multibody - reduced: max / RMS um | multibody - full: max / RMS um | multibody - (reduced - b/2): max um | full - reduced: max um | rapier wall s |");
    println!("|---|---:|---:|---:|---:|---:|");
    for (name, r) in cases {
        let (hold, us, reduced) = closed_loop(&p, r, 480.0);
        let full = full_crest(&p, &us);
        let t0 = Instant::now();
        let mut d = RapierDrive::new(&p, params, hold)?;
        let mb = d.follow(&us, DT.0)?;
        let wall = t0.elapsed().as_secs_f64();
        let low: Vec<f64> = reduced.iter().map(|x| x - 0.5 * BACKLASH_MM).collect();
        let (a, b) = diff(&mb, &reduced);
        let (c, e) = diff(&mb, &full);
        let (l, _) = diff(&mb, &low);
        let (f, _) = diff(&full, &reduced);
        println!(
            "| {name} | {:.2} / {:.2} | {:.2} / {:.2} | {:.4} | {:.4} | {wall:.1} |",
            a * 1e3,
            b * 1e3,
            c * 1e3,
            e * 1e3,
            l * 1e3,
            f * 1e3
        );
        println!(
            "<!-- {name}: multibody digest {:#018x} -->",
            trajectory_digest(&mb)
        );
    }
    Ok(())
}
