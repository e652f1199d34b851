//! 14 400 control periods of 0.1 s (24 min of flume time) with a sinusoidal command
//! (6.5 mm crest amplitude, 480 s period), reduced and full fidelity on the two-volume model,
//! and reduced fidelity on the Saint-Venant sea basin (models/padova-flume-sv.toml).

use criterion::{criterion_main, Criterion};
use plant_emulator::{parse_model, Fidelity, Seconds, Steps};
use std::hint::black_box;

const NOMINAL: &str = include_str!("../../models/padova-flume.toml");
const SAINT_VENANT: &str = include_str!("../../models/padova-flume-sv.toml");

fn run(c: &mut Criterion, f: Fidelity, label: &str) {
    run_model(c, NOMINAL, f, label)
}

fn run_model(c: &mut Criterion, model: &str, f: Fidelity, label: &str) {
    let plant = parse_model(model, label).expect("model").with_fidelity(f);
    let (s0, hold) = plant.equilibrium(33.5, 1).expect("eq");
    let spmm = plant.steps_per_mm();
    let mut y = vec![0.0; plant.sensors().len()];
    c.bench_function(label, |b| {
        b.iter(|| {
            let mut s = s0.clone();
            for k in 0..14_400 {
                let t = k as f64 * 0.1;
                let mm = 6.5 * (std::f64::consts::TAU * t / 480.0).sin();
                let u = Steps(hold.0 + (mm * spmm).round() as i64);
                plant.step(&mut s, u, Seconds(0.1));
                plant.sense(&mut s, &mut y);
            }
            black_box(s.level_m()[1])
        })
    });
}

fn reduced(c: &mut Criterion) {
    run(c, Fidelity::Reduced, "reduced_14400_periods");
}

fn full(c: &mut Criterion) {
    run(c, Fidelity::Full, "full_14400_periods");
}

fn saint_venant(c: &mut Criterion) {
    run_model(
        c,
        SAINT_VENANT,
        Fidelity::Reduced,
        "saint_venant_reduced_14400_periods",
    );
}

// The groups are what `criterion_group!` expands to, written out so that they have docs.

/// Reduced fidelity on the two-volume model, criterion's default settings.
fn benches_reduced() {
    reduced(&mut Criterion::default().configure_from_args());
}

/// Reduced fidelity on the Saint-Venant sea basin, criterion's default settings.
fn benches_saint_venant() {
    saint_venant(&mut Criterion::default().configure_from_args());
}

/// Full fidelity (eq 1) on the two-volume model: 10 samples, each run is long.
fn benches_full() {
    full(&mut Criterion::default().sample_size(10).configure_from_args());
}

criterion_main!(benches_reduced, benches_saint_venant, benches_full);
