//! Sweeps: a sweep partitioned into 4 shares and merged gives a byte-identical summary to the
//! unpartitioned sweep; gates fail with exit 1; empty or inverted ranges, unknown parameters and
//! unreadable shares are clear errors (exit 2) with no summary claiming success.

use crate::common::{repo, tidebench};
use std::path::{Path, PathBuf};

/// The shipped robustness study, shortened (12 runs of 600 s) so the test stays quick.
fn small(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = std::fs::read_to_string(repo().join("scenarios/robustness.toml"))
        .unwrap()
        .replace(
            "../models/padova-flume.toml",
            repo().join("models/padova-flume.toml").to_str().unwrap(),
        )
        .replace("runs = 200", "runs = 12")
        .replace("duration_s = 1440.0", "duration_s = 600.0");
    let path = dir.join("sweep.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

#[test]
fn four_shares_merged_equal_the_whole_sweep_byte_for_byte() {
    let dir = std::env::temp_dir().join(format!("tidebench-sweep-{}", std::process::id()));
    let sc = small(&dir, |t| t);
    let whole = dir.join("whole");
    let (code, out, err) = tidebench(&[
        "sweep",
        sc.to_str().unwrap(),
        "--out",
        whole.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    let parts_dir = dir.join("parts");
    let mut parts = Vec::new();
    for k in 1..=4 {
        let (code, out, err) = tidebench(&[
            "sweep",
            sc.to_str().unwrap(),
            "--partition",
            &format!("{k}/4"),
            "--out",
            parts_dir.to_str().unwrap(),
            "--threads",
            "1",
        ]);
        assert_eq!(code, 0, "{out}{err}");
        parts.push(
            parts_dir
                .join(format!("part-{k}-of-4.json"))
                .to_str()
                .unwrap()
                .to_string(),
        );
    }
    // Merge in a shuffled order: the result may not depend on it.
    let merged = dir.join("merged");
    let mut args = vec!["sweep-merge".to_string(), sc.to_str().unwrap().to_string()];
    args.extend([
        parts[2].clone(),
        parts[0].clone(),
        parts[3].clone(),
        parts[1].clone(),
    ]);
    args.extend(["--out".to_string(), merged.to_str().unwrap().to_string()]);
    let refs: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let (code, out, err) = tidebench(&refs);
    assert_eq!(code, 0, "{out}{err}");
    let a = std::fs::read(whole.join("sweep.json")).unwrap();
    let b = std::fs::read(merged.join("sweep.json")).unwrap();
    assert!(a == b, "merged summary differs from the unpartitioned one");
    let s: serde_json::Value = serde_json::from_slice(&a).unwrap();
    assert_eq!(s["results"].as_array().unwrap().len(), 12);
    // Each run drew its own factors inside the ranges.
    let f0: Vec<f64> = s["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["factors"][0].as_f64().unwrap())
        .collect();
    assert!(f0.iter().all(|f| (0.7..=1.3).contains(f)));
    assert!(f0.windows(2).any(|w| w[0] != w[1]));
    // A missing share is refused.
    let (code, _, err) = tidebench(&[
        "sweep-merge",
        sc.to_str().unwrap(),
        &parts[0],
        &parts[1],
        "--out",
        dir.join("m2").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("of 12 runs") || err.contains("exactly once"),
        "{err}"
    );
    assert!(
        !dir.join("m2/sweep.json").exists(),
        "a partial merge wrote a summary"
    );
}

#[test]
fn a_broken_gate_exits_1() {
    let dir = std::env::temp_dir().join(format!("tidebench-sweep-gate-{}", std::process::id()));
    let sc = small(&dir, |t| {
        t.replace("max = 300.0", "max = 1.0")
            .replace("runs = 12", "runs = 2")
    });
    let (code, out, err) = tidebench(&[
        "sweep",
        sc.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(out.contains("): fail"), "{out}");
    // stderr is not a terminal here, as in a CI log: the sweep says how far it got
    assert!(err.contains("progress: 2 of 2 (100 %)"), "{err}");
}

#[test]
fn empty_or_inverted_ranges_and_unknown_parameters_are_clear_errors() {
    let dir = std::env::temp_dir().join(format!("tidebench-sweep-bad-{}", std::process::id()));
    for (tag, edit, needle) in [
        (
            "inverted",
            (
                "min_factor = 0.7\nmax_factor = 1.3",
                "min_factor = 1.3\nmax_factor = 0.7",
            ),
            "inverted",
        ),
        (
            "empty",
            (
                "min_factor = 0.7\nmax_factor = 1.3",
                "min_factor = 1.0\nmax_factor = 1.0",
            ),
            "empty or inverted",
        ),
        (
            "zero-runs",
            ("runs = 12", "runs = 0"),
            "expected 1 to 100000 runs",
        ),
        (
            "unknown",
            ("field = \"discharge_coefficient\"", "field = \"colour\""),
            "weir.colour",
        ),
    ] {
        let sc = small(&dir.join(tag), |t| t.replacen(edit.0, edit.1, 1));
        let out = dir.join(tag).join("o");
        let (code, stdout, err) = tidebench(&[
            "sweep",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{tag}: {stdout}{err}");
        assert!(err.contains(needle), "{tag}: {err}");
        assert!(!err.contains("panicked"), "{tag}: {err}");
        assert!(!out.join("sweep.json").exists(), "{tag}: wrote a summary");
    }
}

#[test]
fn the_itse_figure_has_a_log_axis_and_the_line_of_its_itse_gate() {
    let dir = std::env::temp_dir().join(format!("tidebench-sweep-fig-{}", std::process::id()));
    let sc = small(&dir, |t| t.replace("runs = 12", "runs = 4"));
    let out_dir = dir.join("o");
    let (code, out, err) = tidebench(&[
        "sweep",
        sc.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out_dir.join("sweep-itse.png").is_file());
    let svg = std::fs::read_to_string(out_dir.join("sweep-itse.svg")).unwrap();
    // the PI's ITSE (~5e3 over 600 s) and the i-PI's (~2e1) on one axis: decades are ticks
    let texts: Vec<&str> = svg
        .split("</text>")
        .filter_map(|t| t.rsplit('>').next())
        .map(str::trim)
        .collect();
    for tick in ["100", "1000"] {
        assert!(
            texts.contains(&tick),
            "no tick {tick} on the ITSE axis: {texts:?}"
        );
    }
    // the ITSE gate; the gate on max |e| is another metric, not drawn here
    assert!(
        texts.contains(&"gate: i-PI (rule) q0.95 &lt;= 300"),
        "{texts:?}"
    );
    assert!(!texts.iter().any(|t| t.contains("&lt;= 0.1")), "{texts:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_on_a_terminal_draws_a_progress_bar_and_in_a_log_writes_lines() {
    // `script` (util-linux) gives the sweep a terminal: a pseudo-terminal as stdout and stderr
    let has_script = std::process::Command::new("script")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_script {
        return testkit::require("script (util-linux)", "`script --version` does not run");
    }
    let dir = std::env::temp_dir().join(format!("tidebench-sweep-tty-{}", std::process::id()));
    let sc = small(&dir, |t| t.replace("runs = 12", "runs = 2"));
    let cmd = format!(
        "{} sweep {} --out {}",
        env!("CARGO_BIN_EXE_tidebench"),
        sc.display(),
        dir.join("o").display()
    );
    let o = std::process::Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .env("TERM", "xterm")
        .output()
        .unwrap();
    let tty = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{tty}");
    // the instrument: the sweep did run and say so on the terminal
    assert!(tty.contains("sweep robustness: 2 runs"), "{tty}");
    assert!(tty.contains("] 2/2 ("), "a finished bar: {tty}");
    assert!(tty.contains("elapsed"), "{tty}");
    assert!(
        !tty.contains("progress: 2 of 2"),
        "no log lines on a terminal: {tty}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
