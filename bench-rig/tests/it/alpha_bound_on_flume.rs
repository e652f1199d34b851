//! Issue 7: the alpha stability bound `b/alpha < 2 sin(pi/(4d+2))` predicts where the plain
//! i-PI breaks down on the emulated flume (bench-rig/src/alpha_bound.rs has the setting and
//! the criteria; docs/delay.md, "The stability bound", the full sweep from
//! `cargo run --release -p bench-rig --example alpha_bound`).
//!
//! The flume with a 1, 2 and 4 s level-probe delay (d = 10, 20, 40 periods), b from the step
//! test, the probe's noise and quantisation scaled by 1e-3 (a documented plant variation: the
//! hydraulics and the drive are the nominal ones). Band: the loop holds at 0.5x and 0.7x the
//! bound and breaks down (a rate-limited limit cycle at the predicted period) at 1.25x and 2x,
//! so the edge lies between 0.7x and 1.25x of the bound.

use bench_rig::alpha_bound::{BoundPlant, Setup, Verdict};
use std::path::PathBuf;

fn model() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/padova-flume.toml")
}

fn flume(probe_delay_s: f64, probe_noise_factor: f64) -> BoundPlant {
    BoundPlant::new(
        &model(),
        Setup {
            probe_delay_s,
            probe_noise_factor,
            duration_s: 1440.0,
            seed: 2019,
        },
    )
    .unwrap()
}

#[test]
fn alpha_bound_predicts_where_the_plain_ipi_breaks_down_on_the_flume() {
    for (delay_s, d) in [(1.0, 10), (2.0, 20), (4.0, 40)] {
        let bp = flume(delay_s, 1e-3);
        assert_eq!(bp.delay_samples, d);
        // b is measured; it agrees with the weir's linearisation within 5 %: a step moves the
        // crest 5e-6 cm (K: the level follows the crest), and the overflow's slope
        // dQ/dH = 1.5 Q/H (eq. 5 at the pump's 6 L/s) drains both basins (2 + 25.6 m^2),
        // tau = (Ac + At) / (1.5 Q/H).
        let head_m = (0.006 / (0.42 * 0.5 * (2.0f64 * 9.81).sqrt())).powf(2.0 / 3.0);
        let b_lin = 5e-6 / ((2.0 + 25.6) / (1.5 * 0.006 / head_m));
        let b = bp.input_gain_cm_per_s_step;
        assert!(
            (b / b_lin - 1.0).abs() < 0.05,
            "b = {b:e}, linearised {b_lin:e}"
        );
        for (ratio, expected) in [
            (0.5, Verdict::Holds),
            (0.7, Verdict::Holds),
            (1.25, Verdict::BreaksDown),
            (2.0, Verdict::BreaksDown),
        ] {
            let run = bp.run_at(ratio).unwrap();
            eprintln!("d = {d}, b/alpha = {ratio} x bound: {run:?}");
            assert_eq!(run.verdict(), expected, "d = {d}, {ratio} x bound: {run:?}");
        }
    }
}

#[test]
fn nominal_probe_noise_saturates_the_drive_below_the_bound() {
    // Why the experiment scales the probe: near the bound alpha is within a factor 1/bound of
    // b, and each period's noise step of the nominal probe (0.01 cm sigma, 0.05 mm
    // quantisation) asks `sigma sqrt 2 / (h alpha)` ~ 1e5 steps of the drive, which moves 2000.
    // The drive then runs flat out at the noise's rate, well below the bound: not the bound's
    // oscillation, and not a loop that holds.
    let bp = flume(2.0, 1.0);
    let run = bp.run_at(0.5).unwrap();
    assert_eq!(run.verdict(), Verdict::Neither, "{run:?}");
    assert!(run.rate_limited_fraction > 0.9, "{run:?}");
    assert!(
        run.oscillation_period_s < 0.2 * run.predicted_period_s,
        "{run:?}"
    );
}
