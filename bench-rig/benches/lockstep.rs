//! Lockstep speed: the paper sinusoid (1440 s of flume time, h = 0.1 s) run in-process exactly as
//! `tidebench run` does it (recording written), per controller and stepper fidelity. The
//! real-time factor is 1440 s divided by the time criterion reports.

use bench_rig::run::run_controller;
use bench_rig::scenario::{self, FidelitySpec};
use bench_rig::summary::plant_for;
use criterion::{criterion_main, Criterion};
use std::path::Path;
use std::time::Duration;

fn lockstep(c: &mut Criterion) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let sc = scenario::load(&repo.join("scenarios/paper-sinusoid.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-bench-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    for (fidelity, tag, samples) in [
        (FidelitySpec::Reduced, "reduced", 20),
        (FidelitySpec::Full, "full", 10),
    ] {
        let plant = plant_for(&sc, Some(fidelity)).unwrap();
        let mut g = c.benchmark_group(format!("paper_sinusoid_1440s_{tag}"));
        g.sample_size(samples);
        if fidelity == FidelitySpec::Full {
            g.measurement_time(Duration::from_secs(50));
        }
        for name in ["PI (Table 3)", "i-PI (rule)"] {
            let spec = sc.file.controllers.iter().find(|s| s.name == name).unwrap();
            g.bench_function(bench_rig::run::slug(name), |b| {
                b.iter(|| run_controller(&sc, &plant, spec, &out).unwrap())
            });
        }
        g.finish();
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// The benchmark group `criterion_main!` runs: [`lockstep`] with criterion's default
/// configuration and the command line's options (what `criterion_group!(benches, lockstep)`
/// expands to, written out so that it carries this doc).
pub fn benches() {
    let mut criterion: Criterion<_> = Criterion::default().configure_from_args();
    lockstep(&mut criterion);
}

criterion_main!(benches);
