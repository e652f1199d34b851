//! The shipped scenarios, through the CLI, and over Zenoh.

use std::path::Path;

fn shipped() -> Vec<String> {
    ["faults-link", "faults-sensor", "faults-actuator"]
        .iter()
        .map(|n| {
            crate::common::repo()
                .join(format!("scenarios/{n}.toml"))
                .display()
                .to_string()
        })
        .collect()
}

#[test]
fn check_gates_the_shipped_fault_scenarios_and_writes_the_table() {
    let out = crate::common::tmp("faults-check");
    let table = out.join("faults.md");
    let mut args = vec!["check".to_string()];
    args.extend(shipped());
    args.extend([
        "--out".into(),
        out.display().to_string(),
        "--faults-table".into(),
        table.display().to_string(),
    ]);
    let a: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let (code, stdout, stderr) = crate::common::tidebench(&a);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let md = std::fs::read_to_string(&table).unwrap();
    for kind in [
        "delay",
        "jitter",
        "drop",
        "duplicate",
        "reorder",
        "stale",
        "frozen",
        "stuck",
        "bias",
        "spike",
        "noise_burst",
        "dropout",
        "out_of_range",
        "nan",
        "stall",
        "missed_steps",
        "end_stop",
        "pump_trip",
    ] {
        assert!(
            md.contains(&format!("| {kind} on ")),
            "{kind} missing from the table"
        );
    }
    assert!(!md.contains("**NO**"));
    assert!(md.contains("| no_nan_command | 0 | 0 | yes |"));
}

fn tmp_path(p: &Path, name: &str) -> String {
    p.join(name).display().to_string()
}

#[test]
fn a_fault_scenario_over_zenoh_gives_the_in_process_recording() {
    let sc = crate::common::repo()
        .join("scenarios/faults-link.toml")
        .display()
        .to_string();
    let base = crate::common::tmp("faults-zenoh");
    let (zen, inp) = (tmp_path(&base, "zenoh"), tmp_path(&base, "inproc"));
    let (code, o, e) = crate::common::tidebench(&[
        "run",
        &sc,
        "--out",
        &zen,
        "--transport",
        "zenoh",
        "--only",
        "i-PI (rule)",
    ]);
    assert_eq!(code, 0, "{o}\n{e}");
    let (code, o, e) = crate::common::tidebench(&["run", &sc, "--out", &inp]);
    assert_eq!(code, 0, "{o}\n{e}");
    let file = bench_rig::run::recording_file_name("i-PI (rule)");
    let a = std::fs::read(Path::new(&zen).join(&file)).unwrap();
    let b = std::fs::read(Path::new(&inp).join(&file)).unwrap();
    assert!(a.len() > 100_000);
    assert!(
        a == b,
        "the Zenoh run's recording differs from the in-process one"
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(Path::new(&zen).join("summary.json")).unwrap())
            .unwrap();
    let c = &s["controllers"][0];
    assert_eq!(c["link"]["transport"], "zenoh");
    assert_eq!(c["outcome"]["status"], "completed");
    let acted: u64 = c["faults"]["faults"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["effect_periods"].as_u64().unwrap())
        .sum();
    assert!(acted > 500, "{acted}");
}
