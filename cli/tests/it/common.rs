//! Helpers the CLI's integration tests share.

use std::path::{Path, PathBuf};
pub use testkit::{repo, tmp};

/// Runs the `tidebench` binary; returns (exit code, stdout, stderr).
pub fn tidebench(args: &[&str]) -> (i32, String, String) {
    testkit::run_bin(std::path::Path::new(env!("CARGO_BIN_EXE_tidebench")), args)
}

/// Runs the `tidebench` binary from the system's temporary folder, as a user outside the
/// repository would; returns (exit code, stdout, stderr).
pub fn tidebench_outside(args: &[&str]) -> (i32, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .current_dir(std::env::temp_dir())
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

/// The paper scenario with only its PI controller (no identification step), `duration_s` long,
/// its model path made absolute, written as `dir/pi.toml`.
pub fn pi_scenario(dir: &Path, duration_s: f64) -> PathBuf {
    pi_variant(
        dir,
        "pi.toml",
        &[(
            "duration_s = 1440.0",
            &format!("duration_s = {duration_s:.1}"),
        )],
    )
}

/// The paper scenario with only its PI controller, its model path made absolute and each
/// `(from, to)` replaced (each must be there), written as `dir/name`.
pub fn pi_variant(dir: &Path, name: &str, replace: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml")).unwrap();
    // Everything from the second controller on (the other laws and the comparisons) goes.
    let first = text.find("[[controller]]").unwrap();
    let second = first + 1 + text[first + 1..].find("[[controller]]").unwrap();
    let mut text = text[..second].replace(
        "../models/padova-flume.toml",
        repo().join("models/padova-flume.toml").to_str().unwrap(),
    );
    for (from, to) in replace {
        assert!(text.contains(from), "no `{from}` in the paper scenario");
        text = text.replace(from, to);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `tidebench conceal --case none --duration-s 600 --out dir/c.csv` run outside the repository
/// (its model the embedded flume): the recording, the `--columns` mapping its printed hint gives
/// for `tidebench diagnose`, and its stdout.
pub fn concealed_none(dir: &Path) -> (PathBuf, String, String) {
    let rec = dir.join("c.csv");
    let (code, stdout, stderr) = tidebench_outside(&[
        "conceal",
        "--case",
        "none",
        "--duration-s",
        "600",
        "--out",
        rec.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let hint = stdout
        .lines()
        .find(|l| l.contains("tidebench diagnose"))
        .unwrap_or_else(|| panic!("no diagnose hint in: {stdout}"));
    let columns = hint
        .split("--columns '")
        .nth(1)
        .unwrap()
        .trim_end_matches('\'')
        .to_string();
    (rec, columns, stdout)
}

/// The arguments of `tidebench diagnose` on the embedded flume model, `rec` mapped by
/// `columns`, into `out`, then `extra`.
pub fn diagnose_embedded_args<'a>(
    rec: &'a Path,
    columns: &'a str,
    out: &'a Path,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "diagnose",
        "--model",
        "embedded:models/padova-flume.toml",
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        columns,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args
}
