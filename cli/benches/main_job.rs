//! The main job's speed: `tidebench run` end to end (the README's main job on its embedded
//! default: identification, the three control loops, recordings, figures, MCAP, report) beside
//! its control loops alone (each controller's lockstep run with its recording, as summary.json's
//! `wall_time_s` times them), in one criterion run, so their ratio is measured side by side:
//!
//!     cargo bench -p tidebench --bench main_job
//!
//! Issue 14 asks the whole run to come within 2 x of its loops' own time.

use bench_rig::run::run_controller;
use bench_rig::scenario;
use bench_rig::summary::plant_for;
use criterion::{criterion_main, BatchSize, Criterion};

fn main_job(c: &mut Criterion) {
    let sc = scenario::embedded_default().unwrap();
    let plant = plant_for(&sc, None).unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-main-job-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut g = c.benchmark_group("main_job_paper_sinusoid");
    g.sample_size(20);
    g.bench_function("control_loops", |b| {
        b.iter(|| {
            for spec in &sc.file.controllers {
                run_controller(&sc, &plant, spec, &out).unwrap();
            }
        })
    });
    // a fresh folder for every run, as a user's `tidebench run` makes (its removal untimed)
    let mut n = 0u64;
    g.bench_function("tidebench_run", |b| {
        b.iter_batched(
            || {
                n += 1;
                let dir = out.join(format!("run-{n}"));
                let _ = std::fs::remove_dir_all(out.join(format!("run-{}", n - 1)));
                dir
            },
            |dir| {
                let o = std::process::Command::new(env!("CARGO_BIN_EXE_tidebench"))
                    .args(["run", "--out", dir.to_str().unwrap()])
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&out);
}

/// The benchmark group `criterion_main!` runs: [`main_job`] with criterion's default
/// configuration and the command line's options.
pub fn benches() {
    let mut criterion: Criterion<_> = Criterion::default().configure_from_args();
    main_job(&mut criterion);
}

criterion_main!(benches);
