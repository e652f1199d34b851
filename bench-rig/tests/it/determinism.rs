//! Determinism digest: the same scenario and seed give bit-identical recordings; another seed
//! does not.

use bench_rig::scenario;
use bench_rig::summary::run_scenario;
use std::path::Path;

fn run(seed: Option<u64>, tag: &str) -> (Vec<(String, String)>, std::path::PathBuf) {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut sc = scenario::load(&repo.join("scenarios/paper-sinusoid.toml")).unwrap();
    if let Some(s) = seed {
        sc.file.scenario.seed = s;
    }
    let out = std::env::temp_dir().join(format!(
        "tidebench-determinism-{}-{tag}",
        std::process::id()
    ));
    let s = run_scenario(&sc, &out, None).unwrap();
    let digests = s
        .controllers
        .iter()
        .map(|c| (c.run.recording.clone(), c.run.digest.clone()))
        .collect();
    (digests, out)
}

#[test]
fn same_scenario_and_seed_give_bit_identical_recordings() {
    let (a, da) = run(None, "a");
    let (b, db) = run(None, "b");
    assert_eq!(a, b);
    for (file, _) in &a {
        let x = std::fs::read(da.join(file)).unwrap();
        let y = std::fs::read(db.join(file)).unwrap();
        assert!(x.len() > 100_000, "{file} is suspiciously short");
        assert!(x == y, "{file} differs between two runs of the same seed");
    }
}

#[test]
fn another_seed_gives_another_noise_realisation() {
    let (a, _) = run(None, "c");
    let (b, _) = run(Some(7), "d");
    assert_ne!(a[0].1, b[0].1, "the seed does not reach the sensor noise");
}
