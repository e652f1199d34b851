//! Speed of a whole diagnosis: Cascaded Tanks (target < 10 s; rungs chosen on uEst/yEst, yVal
//! scored once as the untouched test) and, with `DIAG_BENCH_LONG=1`, a 2-hour flume recording
//! at 10 Hz against the whole library (target < 60 s).
use bench_rig::conceal::own::{generate, suite};
use criterion::{criterion_main, Criterion};
use diagnosis::{diagnose, Request};
use std::path::PathBuf;
use std::time::Duration;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tanks(c: &mut Criterion) {
    let mut req = Request::new(
        root().join("models/cascaded-tanks.toml"),
        root().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.test_columns = Some("u=uVal[V],y=yVal[V]".into());
    req.sample_time_s = Some(4.0);
    let mut g = c.benchmark_group("diagnose");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    g.bench_function("cascaded tanks, whole library, yVal untouched", |b| {
        b.iter(|| diagnose(&req).unwrap())
    });
    if std::env::var_os("DIAG_BENCH_LONG").is_some() {
        let model = root().join("models/padova-flume.toml");
        let text = std::fs::read_to_string(&model).unwrap();
        let case = &suite(7200.0)[0];
        let p = std::env::temp_dir().join("diag-bench-2h.csv");
        std::fs::write(&p, generate(&text, case).unwrap().to_csv()).unwrap();
        let req = Request::new(
            model,
            p,
            "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]",
        );
        g.bench_function("flume 2 h at 10 Hz, whole library", |b| {
            b.iter(|| diagnose(&req).unwrap())
        });
    }
    g.finish();
}

/// The benchmark group `criterion_main!` runs: [`tanks`] with criterion's default
/// configuration and the command line's options (what `criterion_group!(benches, tanks)`
/// expands to, written out so that it carries this doc).
pub fn benches() {
    let mut criterion: Criterion<_> = Criterion::default().configure_from_args();
    tanks(&mut criterion);
}

criterion_main!(benches);
