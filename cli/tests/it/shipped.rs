//! After `cargo install` there is no checkout: the shipped scenarios, models and data are in
//! the binary, listed and written out by `tidebench shipped`, run by name, and every default
//! that named a repository file names the embedded one.

use crate::common::{concealed_none, diagnose_embedded_args, repo, tidebench_outside, tmp};

#[test]
fn the_embedded_files_are_the_repositorys_byte_for_byte_and_every_shipped_file_is_embedded() {
    let files = bench_rig::embedded::FILES;
    for (path, text) in files {
        let on_disk = std::fs::read_to_string(repo().join(path)).unwrap();
        assert_eq!(&on_disk, text, "{path}");
    }
    let mut shipped = Vec::new();
    for (dir, ext) in [
        ("scenarios", "toml"),
        ("scenarios/open-loop", "toml"),
        ("models", "toml"),
        ("data/noaa-tide-gauges", "csv"),
    ] {
        for e in std::fs::read_dir(repo().join(dir)).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            if name.ends_with(ext) {
                shipped.push(format!("{dir}/{name}"));
            }
        }
    }
    assert!(shipped.len() >= 18, "{shipped:?}");
    for s in &shipped {
        assert!(files.iter().any(|(p, _)| p == s), "{s} is not embedded");
    }
}

#[test]
fn a_shipped_scenario_runs_by_name_outside_the_repository_and_writes_out_to_run_from_files() {
    let dir = tmp("shipped");
    let out = dir.join("run");
    let (code, stdout, stderr) = tidebench_outside(&[
        "run",
        "paper-ebb",
        "--duration-s",
        "60",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["scenario_file"], "embedded:scenarios/paper-ebb.toml");
    assert_eq!(s["model_file"], "embedded:models/padova-flume.toml");
    // the list names every file; the written copies keep their relative paths
    let (code, list, _) = tidebench_outside(&["shipped"]);
    assert_eq!(code, 0);
    assert_eq!(
        list.lines().filter(|l| l.starts_with("embedded:")).count(),
        bench_rig::embedded::FILES.len(),
        "{list}"
    );
    let files = dir.join("files");
    let (code, stdout, stderr) =
        tidebench_outside(&["shipped", "--write", files.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let written = files.join("scenarios/mayport-ebb.toml");
    let (code, stdout, stderr) = tidebench_outside(&[
        "run",
        written.to_str().unwrap(),
        "--duration-s",
        "60",
        "--out",
        dir.join("mayport").to_str().unwrap(),
    ]);
    assert_eq!(
        code, 0,
        "the model and gauge paths resolve beside the copy: {stdout}{stderr}"
    );
    let (code, stdout, _) = tidebench_outside(&["shipped", "--write", files.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("already there, left as they were"),
        "{stdout}"
    );
}

#[test]
fn conceal_and_diagnose_outside_the_repository_use_the_embedded_flume_model() {
    let dir = tmp("shipped-conceal");
    let (rec, columns, said) = concealed_none(&dir);
    assert!(
        said.contains("--model embedded:models/padova-flume.toml"),
        "{said}"
    );
    // a heartbeat every 0.5 s: stderr is not a terminal, as in a CI log
    let beat = dir.join("diag-heartbeat");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .env("TIDEBENCH_PROGRESS_EVERY_S", "0.5")
        .args(diagnose_embedded_args(&rec, &columns, &beat, &[]))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("diagnose: working, "), "{err}");
    let diag = dir.join("diag");
    let (code, stdout, stderr) =
        tidebench_outside(&diagnose_embedded_args(&rec, &columns, &diag, &[]));
    assert!(
        matches!(code, 0 | 1 | 4),
        "the diagnosis ran on the embedded model: {stdout}{stderr}"
    );
    assert!(diag.join("report.json").is_file());
}
