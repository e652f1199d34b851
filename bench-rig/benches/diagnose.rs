//! Speed of a whole diagnosis: Cascaded Tanks (target < 10 s; rungs chosen on uEst/yEst, yVal
//! scored once as the untouched test) and, with `DIAG_BENCH_LONG=1`, 2-hour flume recordings at
//! 10 Hz against the whole library (target < 60 s): the own suite's backlash case, and the
//! independent suite's cases named in `DIAG_BENCH_CASES` (comma-separated; default the slowest
//! of the sweep in docs/diagnosis.md, "Speed").
use bench_rig::conceal::own::{generate, suite};
use criterion::{criterion_main, Criterion};
use diagnosis::{diagnose, Request};
use std::path::PathBuf;
use std::time::Duration;

/// The independent suite's slowest case at 2 hours in the sweep of docs/diagnosis.md ("Speed").
const SLOWEST: &str = "sea-spill";

/// All five columns of a concealed recording.
const COLUMNS: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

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
        let req = Request::new(model, p, COLUMNS);
        g.bench_function("flume 2 h at 10 Hz, whole library", |b| {
            b.iter(|| diagnose(&req).unwrap())
        });
        let bench = bench_rig::conceal::Bench::embedded().unwrap();
        let names = std::env::var("DIAG_BENCH_CASES").unwrap_or_else(|_| SLOWEST.into());
        for name in names.split(',').filter(|n| !n.is_empty()) {
            let case = bench_rig::conceal::suite::case_named(name, 7200.0).unwrap();
            let p = std::env::temp_dir().join(format!("diag-bench-2h-{name}.csv"));
            let rec = bench_rig::conceal::generate(&bench, &case).unwrap();
            std::fs::write(&p, rec.to_csv()).unwrap();
            let req = Request::new(root().join("models/padova-flume.toml"), p, COLUMNS);
            g.bench_function(
                format!("independent {name}, 2 h at 10 Hz, whole library"),
                |b| b.iter(|| diagnose(&req).unwrap()),
            );
        }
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
