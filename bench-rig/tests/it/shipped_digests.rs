//! No behaviour change goes unseen: every shipped scenario's recordings have the digests
//! `scenarios/digests.txt` records (written by `cargo run --release -p bench-rig --example
//! scenario_digests` before the layout step of issue 12, and by the same command whenever a
//! change of behaviour is meant; the diff of that file then shows it in review).

use bench_rig::summary::run_scenario;

fn shipped() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(testkit::repo().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn shipped_scenarios_keep_their_digests() {
    let recorded = std::fs::read_to_string(testkit::repo().join("scenarios/digests.txt")).unwrap();
    let recorded: Vec<&str> = recorded.lines().collect();
    let out = testkit::tmp("digests");
    let mut now = Vec::new();
    for f in shipped() {
        let sc = bench_rig::scenario::load(&f).unwrap();
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let s = run_scenario(&sc, &out.join(&name), None).unwrap();
        for c in &s.controllers {
            now.push(format!("{name} {} {}", c.run.recording, c.run.digest));
        }
    }
    // the instrument: every shipped scenario is in the file, and the file is not empty
    assert!(recorded.len() >= shipped().len() * 2, "{recorded:?}");
    let missing: Vec<_> = now
        .iter()
        .filter(|l| !recorded.contains(&l.as_str()))
        .collect();
    let gone: Vec<_> = recorded
        .iter()
        .filter(|l| !now.iter().any(|n| n == *l))
        .collect();
    assert!(
        missing.is_empty() && gone.is_empty(),
        "digests changed:\n now: {missing:#?}\n recorded, not given now: {gone:#?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
