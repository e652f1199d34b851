//! `tidebench conceal` writes a seeded recording with a hidden effect and `tidebench diagnose`
//! names it, end to end through the two binaries' command lines.
use crate::common::{repo, tidebench, tmp};

const COLUMNS: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

#[test]
fn conceal_then_diagnose_names_the_hidden_backlash() {
    let dir = tmp("conceal");
    let csv = dir.join("backlash.csv");
    let model = repo().join("models/padova-flume.toml");
    let (code, out, err) = tidebench(&[
        "conceal",
        "--case",
        "backlash",
        "--seed",
        "4242",
        "--model",
        model.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("case `backlash`, seed 4242"), "{out}");
    let report = dir.join("report");
    let (code, out, err) = tidebench(&[
        "diagnose",
        "--model",
        model.to_str().unwrap(),
        "--recording",
        csv.to_str().unwrap(),
        "--columns",
        COLUMNS,
        "--out",
        report.to_str().unwrap(),
    ]);
    // exit 1: named (0 is consistent, 4 unexplained)
    assert_eq!(code, 1, "{out}{err}");
    let named = out.split("verdict: named:").nth(1).unwrap_or_default();
    let first = named.lines().nth(1).unwrap_or_default();
    assert!(first.trim_start().starts_with("backlash"), "{out}");
    assert!(report.join("report.json").exists());
    assert!(report.join("improved-model.toml").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn conceal_refuses_an_unknown_case_and_a_bad_length() {
    let (code, _, err) = tidebench(&["conceal", "--case", "gremlins", "--out", "/dev/null"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("no case `gremlins`") && err.contains("backlash"),
        "{err}"
    );
    let (code, _, err) = tidebench(&["conceal", "--duration-s=-5", "--out", "/dev/null"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--duration-s"), "{err}");
}
