//! Encode + decode cost of each frame kind.

use criterion::{black_box, criterion_main, Criterion};
use wire::{Command, SensorSample, Source, Status};

fn sample() -> SensorSample {
    SensorSample {
        final_sample: false,
        reset: false,
        sample_invalid: false,
        seq: 12_345,
        t_s: 1234.5,
        sent_ns: 987_654_321,
        y_cm: 33.9,
        sea_cm: 34.1,
        weir_mm: 41.25,
        yr_cm: 33.75,
        dyr_cm_per_s: -0.0098,
        dt_s: 0.1,
        applied_steps: 825_000,
    }
}

fn command() -> Command {
    Command {
        saturated: false,
        sample_valid: true,
        holding: false,
        seq: 12_345,
        answers_seq: 12_345,
        sent_ns: 987_700_000,
        echo_sent_ns: 987_654_321,
        target_steps: 825_140,
        u_unlimited_steps: 825_140.4,
        f_hat_cm_per_s: -4125.0,
        dy_hat_cm_per_s: -0.0101,
    }
}

fn status() -> Status {
    Status {
        watchdog_tripped: false,
        safe_state: false,
        peer_missing: false,
        fault_injected: false,
        source: Source::Controller,
        seq: 77,
        sent_ns: 987_700_000,
        last_seq_seen: 12_345,
        malformed: 0,
        stale: 1,
        late: 2,
        gaps: 3,
    }
}

fn codec(c: &mut Criterion) {
    let s = sample();
    c.bench_function("sample encode+decode", |b| {
        b.iter(|| {
            let mut buf = [0u8; SensorSample::LEN];
            black_box(&s).encode(&mut buf);
            SensorSample::decode(black_box(&buf)).unwrap()
        })
    });
    let k = command();
    c.bench_function("command encode+decode", |b| {
        b.iter(|| {
            let mut buf = [0u8; Command::LEN];
            black_box(&k).encode(&mut buf);
            Command::decode(black_box(&buf)).unwrap()
        })
    });
    let st = status();
    c.bench_function("status encode+decode", |b| {
        b.iter(|| {
            let mut buf = [0u8; Status::LEN];
            black_box(&st).encode(&mut buf);
            Status::decode(black_box(&buf)).unwrap()
        })
    });
}

/// The benchmark group: every benchmark of this file with criterion's defaults and the command
/// line's options (what `criterion_group!` expands to, written out so that it has a doc).
fn benches() {
    let mut c = Criterion::default().configure_from_args();
    codec(&mut c);
}

criterion_main!(benches);
