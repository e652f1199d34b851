//! Cost of one controller update (the hot path of the HIL loop).
//!
//! Run: `cargo bench -p controller --bench update -- --warm-up-time 1 --measurement-time 3`.

use controller::derivative::{Algebraic, DerivativeEstimator, Discretisation, Levant};
use controller::model_free::{Kind, ModelFree};
use controller::pi::Pi;
use controller::{paper, ActuatorLimits, Controller, RefSample, Seconds, Steps};
use criterion::{black_box, criterion_main, Criterion};

const H: Seconds = Seconds(0.1);

/// A slowly varying measurement so every branch of the laws gets exercised; tabulated once so
/// the measured loop contains no `sin`.
fn y_at(k: u64) -> f64 {
    static TABLE: std::sync::OnceLock<Vec<f64>> = std::sync::OnceLock::new();
    let t = TABLE.get_or_init(|| {
        (0..4800)
            .map(|i| 33.5 + 0.75 * (i as f64 * (core::f64::consts::TAU / 4800.0)).sin())
            .collect()
    });
    t[(k % 4800) as usize]
}

fn bench_ipi_levant(c: &mut Criterion) {
    for (name, disc) in [
        ("ipi_levant_explicit", Discretisation::Explicit),
        ("ipi_levant_implicit", Discretisation::Implicit),
    ] {
        let est = Levant::new(0.01, disc).unwrap().into();
        let mut ctl = ModelFree::new(Kind::IPI, paper::IPI, est, ActuatorLimits::NOMINAL).unwrap();
        ctl.reset(Steps(1_000_000), 33.5);
        let mut k = 0u64;
        let r = RefSample {
            y_cm: 33.6,
            dy_cm_per_s: 0.001,
        };
        c.bench_function(name, |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                black_box(ctl.update(black_box(y_at(k)), black_box(r), black_box(H)))
            })
        });
    }
}

fn bench_pi(c: &mut Criterion) {
    let mut ctl = Pi::new(paper::PI, ActuatorLimits::NOMINAL).unwrap();
    ctl.reset(Steps(1_000_000), 33.5);
    let mut k = 0u64;
    let r = RefSample {
        y_cm: 33.5,
        dy_cm_per_s: 0.0,
    };
    c.bench_function("pi", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            black_box(ctl.update(black_box(y_at(k)), black_box(r), black_box(H)))
        })
    });
}

fn bench_algebraic(c: &mut Criterion) {
    for window in [16usize, 64] {
        let mut est = Algebraic::<64>::new(window).unwrap();
        est.reset(33.5);
        let mut k = 0u64;
        c.bench_function(&format!("algebraic_window_{window}"), |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                black_box(est.update(black_box(y_at(k)), black_box(H)))
            })
        });
    }
}

/// The benchmark group: every benchmark of this file with criterion's defaults and the command
/// line's options (what `criterion_group!` expands to, written out so that it has a doc).
fn benches() {
    let mut c = Criterion::default().configure_from_args();
    bench_ipi_levant(&mut c);
    bench_pi(&mut c);
    bench_algebraic(&mut c);
}

criterion_main!(benches);
