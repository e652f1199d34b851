//! Prints the recording digest of every controller of every shipped scenario (`scenarios/*.toml`,
//! in-process lockstep, the scenario's own fidelity), one line each: `file controller digest`.
//! `scenarios/digests.txt` is this output; the test `shipped_scenarios_keep_their_digests`
//! compares a fresh run with it, so a refactor that changes behaviour cannot pass unseen.

fn main() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap();
    let mut files: Vec<_> = std::fs::read_dir(repo.join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let out = std::env::temp_dir().join(format!("tidebench-digests-{}", std::process::id()));
    for f in files {
        let sc = bench_rig::scenario::load(&f).unwrap();
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let s = bench_rig::summary::run_scenario(&sc, &out.join(&name), None).unwrap();
        for c in &s.controllers {
            println!("{name} {} {}", c.run.recording, c.run.digest);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
