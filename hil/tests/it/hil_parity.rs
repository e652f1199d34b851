//! Acceptance 1 of issue 3: the paper sinusoid over Zenoh in lockstep (plant-emulator and
//! controller binaries, loopback) gives byte-identical recordings to the in-process run, for PI
//! (Table 3) and i-PI (rule); the summary digests agree too.

use std::path::{Path, PathBuf};
use std::process::Command;
use testkit::repo;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tidebench-hil-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(out: &Path, extra: &[&str]) -> serde_json::Value {
    let o = Command::new(testkit::bin("tidebench"))
        .arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--out", out.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap();
    // Exit 0 or 1 (a threshold of the literal Table 3 i-PI is not part of this run).
    assert!(
        matches!(o.status.code(), Some(0) | Some(1)),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn lockstep_over_zenoh_is_bit_identical_to_in_process() {
    let only = ["--only", "PI (Table 3)", "--only", "i-PI (rule)"];
    let zen = tmp("zenoh");
    let mut args = vec!["--transport", "zenoh"];
    args.extend(only);
    let sz = run(&zen, &args);
    let inp = tmp("inproc");
    let si = run(&inp, &[]);
    for name in ["PI (Table 3)", "i-PI (rule)"] {
        let find = |s: &serde_json::Value| {
            s["controllers"]
                .as_array()
                .unwrap()
                .iter()
                .find(|c| c["name"] == name)
                .unwrap_or_else(|| panic!("{name} missing"))
                .clone()
        };
        let (z, i) = (find(&sz), find(&si));
        assert_eq!(z["outcome"]["status"], "completed", "{z}");
        assert_eq!(z["link"]["transport"], "zenoh");
        let file = z["recording"].as_str().unwrap();
        let a = std::fs::read(zen.join(file)).unwrap();
        let b = std::fs::read(inp.join(file)).unwrap();
        assert!(a.len() > 100_000, "{file}: {} bytes", a.len());
        assert!(a == b, "{name}: recordings differ");
        assert_eq!(z["digest"], i["digest"], "{name}");
        assert_eq!(z["metrics"], i["metrics"], "{name}");
        assert_eq!(z["true_error_metrics"], i["true_error_metrics"], "{name}");
    }
    // A HIL run's report adds the round-trip percentile figure; an in-process one has none.
    for ext in ["png", "svg"] {
        assert!(
            zen.join(format!("latency.{ext}")).is_file(),
            "latency.{ext} missing"
        );
        assert!(!inp.join(format!("latency.{ext}")).exists());
    }
    let html = std::fs::read_to_string(zen.join("report.html")).unwrap();
    assert!(
        html.contains("latency.png"),
        "report.html does not show the latency figure"
    );
}
