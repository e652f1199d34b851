//! `tidebench run` on open-loop scenarios (`[emulation]`, issue 15): the shipped draining tank
//! and Cascaded Tanks, emulated as real processes and their recordings diagnosed with the
//! shipped model files, the command `run` prints for it; the same seed the same bytes; bad
//! files refused at their line and field; an emulation whose plant leaves its range stops
//! with the rows up to it kept; an open-loop scenario is nothing to gate.
//!
//! What the recordings prove: they are made by the same component model the diagnosis fits,
//! at a finer integrator sub-step (a twentieth and a quarter of the file's) and with noise, so
//! they show consistency and that the concealed term is found, not correctness on a rig.

use crate::common::{repo, tidebench, tidebench_outside, tmp};
use std::path::Path;

/// `tidebench run <scenario> --out <out>`, then the `diagnose it:` command it printed with
/// `--out <out>/diagnosis`; returns (diagnose's exit, its output).
fn run_then_diagnose(scenario: &str, out: &Path) -> (i32, String) {
    let (code, stdout, stderr) =
        tidebench_outside(&["run", scenario, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["kind"], "emulation");
    assert!(
        stdout.contains("diagnose it: tidebench diagnose"),
        "{stdout}"
    );
    let model = s["model_file"].as_str().unwrap().to_string();
    let rec = out.join("recording.csv");
    let diag = out.join("diagnosis");
    let (code, stdout, stderr) = tidebench_outside(&[
        "diagnose",
        "--model",
        &model,
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        s["diagnose_columns"].as_str().unwrap(),
        "--out",
        diag.to_str().unwrap(),
    ]);
    (code, format!("{stdout}{stderr}"))
}

/// The `value` of the `[[plant.set]]` of `field` in a shipped open-loop scenario.
fn concealed(file: &str, field: &str) -> f64 {
    let t: toml::Table =
        toml::from_str(&std::fs::read_to_string(repo().join(file)).unwrap()).unwrap();
    t["plant"]["set"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["field"].as_str() == Some(field))
        .and_then(|s| s["value"].as_float())
        .unwrap()
}

#[test]
fn the_shipped_draining_tank_is_emulated_by_name_and_its_concealed_head_dependent_coefficient_is_named(
) {
    let out = tmp("emulate-draining").join("run");
    let (code, shown) = run_then_diagnose("draining-tank", &out);
    assert_eq!(code, 1, "{shown}");
    let verdict = shown.split("verdict:").nth(1).unwrap();
    assert!(
        verdict.contains("head-dependent discharge coefficient at outlet"),
        "{shown}"
    );
    // the fitted exponent's interval holds the one the scenario concealed
    let beta = concealed("scenarios/open-loop/draining-tank.toml", "head_exponent");
    let ci = verdict.split("head_exponent = ").nth(1).unwrap();
    let nums: Vec<f64> = ci
        .split(['[', ']', ',', ' '])
        .filter_map(|x| x.parse().ok())
        .collect();
    assert!(
        nums.len() >= 3 && nums[1] <= beta && beta <= nums[2],
        "{beta} vs {ci}"
    );
    assert!(out.join("emulation.svg").is_file() && out.join("emulation.png").is_file());
}

#[test]
fn the_shipped_cascaded_tanks_prbs_run_is_consistent_with_the_shipped_model_file() {
    let out = tmp("emulate-cascaded").join("run");
    let (code, shown) = run_then_diagnose("cascaded-tanks-prbs", &out);
    assert_eq!(code, 0, "{shown}");
    assert!(shown.contains("verdict: consistent"), "{shown}");
    let rec = std::fs::read_to_string(out.join("recording.csv")).unwrap();
    assert!(
        rec.starts_with("t_s,u_v,y_v,true_upper_level_cm,true_lower_level_cm,"),
        "{}",
        &rec[..80]
    );
}

#[test]
fn an_emulation_with_the_same_seed_writes_the_same_bytes_and_another_seed_other_noise() {
    let dir = tmp("emulate-seed");
    let text = std::fs::read_to_string(repo().join("scenarios/open-loop/draining-tank.toml"))
        .unwrap()
        .replace("../../models/", &format!("{}/models/", repo().display()));
    let write = |name: &str, t: &str| {
        let p = dir.join(name);
        std::fs::write(&p, t).unwrap();
        p
    };
    let a = write("a.toml", &text);
    let b = write("b.toml", &text.replace("seed = 3", "seed = 4"));
    let rec = |p: &Path, out: &str| {
        let o = dir.join(out);
        let (code, stdout, stderr) =
            tidebench(&["run", p.to_str().unwrap(), "--out", o.to_str().unwrap()]);
        assert_eq!(code, 0, "{stdout}{stderr}");
        std::fs::read(o.join("recording.csv")).unwrap()
    };
    let (a1, a2, b1) = (rec(&a, "a1"), rec(&a, "a2"), rec(&b, "b1"));
    assert_eq!(a1, a2);
    assert_ne!(a1, b1);
    let lines = |b: &[u8]| b.iter().filter(|c| **c == b'\n').count();
    assert_eq!(lines(&a1), lines(&b1), "the same rows, other noise");
}

/// Writes `text` as `bad.toml` beside a copy of the shipped models; runs `run` on it.
fn refused(tag: &str, text: &str, extra: &[&str]) -> String {
    let dir = tmp(&format!("emulate-bad-{tag}"));
    for m in ["draining-tank", "cascaded-tanks"] {
        let src = repo().join(format!("models/{m}.toml"));
        std::fs::copy(src, dir.join(format!("{m}.toml"))).unwrap();
    }
    let p = dir.join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let mut args = vec!["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()];
    args.extend(extra);
    let (code, stdout, stderr) = tidebench(&args);
    assert_eq!(code, 2, "{tag}: {stdout}{stderr}");
    assert!(!out.join("recording.csv").exists(), "{tag}");
    stderr
}

const TANK: &str = "[emulation]\nname = \"t\"\nmodel = \"draining-tank.toml\"\nduration_s = 60.0\nsample_period_s = 1.0\n";
const CASCADE: &str = "[emulation]\nname = \"c\"\nmodel = \"cascaded-tanks.toml\"\nduration_s = 60.0\nsample_period_s = 4.0\n";

#[test]
fn a_bad_open_loop_scenario_is_refused_at_its_line_and_field_and_writes_nothing() {
    let cases: &[(&str, String, &str, &str)] = &[
        ("input-on-nothing", format!("{TANK}\n[input]\nkind = \"constant\"\nvalue = 1.0\n"), "bad.toml:7:", "the model has no input"),
        ("no-input", CASCADE.to_string(), "bad.toml:1:", "an [input] schedule for the model's input `u` (V)"),
        ("out-of-range", format!("{CASCADE}\n[input]\nkind = \"table\"\npoints = [[0.0, 2.0], [20.0, 12.0]]\n"), "bad.toml:9:", "within the input `u`'s range [0, 10] V"),
        ("unsorted", format!("{CASCADE}\n[input]\nkind = \"table\"\npoints = [[0.0, 2.0], [20.0, 3.0], [10.0, 4.0]]\n"), "bad.toml:9:", "times increasing"),
        ("unknown-kind", format!("{CASCADE}\n[input]\nkind = \"sine\"\nvalue = 3.0\n"), "bad.toml:8:", "field `kind`"),
        ("unknown-field", format!("{TANK}sample_rate_hz = 1.0\n"), "bad.toml:6:", "sample_rate_hz"),
        ("no-such-volume", format!("{TANK}initial_level_m = {{ tonk = 0.3 }}\n"), "bad.toml:6:", "one of: tank"),
        ("coarser-substep", format!("{TANK}\n[plant]\nmax_substep_s = 5.0\n"), "bad.toml:8:", "max_substep_s"),
        ("no-such-field", format!("{TANK}\n[[plant.set]]\ncomponent = \"outlet\"\nfield = \"diameter_m\"\nvalue = 0.01\n"), "bad.toml:9:", "outlet.diameter_m"),
        ("long-sample", TANK.replace("sample_period_s = 1.0", "sample_period_s = 61.0"), "bad.toml:5:", "sample_period_s"),
    ];
    for (tag, text, at, needle) in cases {
        let e = refused(tag, text, &[]);
        assert!(e.contains(at) && e.contains(needle), "{tag}: {e}");
    }
    // a run length on the command line is capped as the file's is (no unbounded run)
    let e = refused("endless", TANK, &["--duration-s", "1e300"]);
    assert!(
        e.contains("--duration-s") && e.contains("at most 100000000"),
        "{e}"
    );
    let e = refused("closed-loop-flag", TANK, &["--fidelity", "full"]);
    assert!(e.contains("--fidelity") && e.contains("open-loop"), "{e}");
}

#[test]
fn an_open_loop_scenario_is_nothing_to_gate_check_refuses_it_and_strict_does_not_pass_it() {
    let dir = tmp("emulate-gate");
    let (code, _, stderr) = tidebench(&[
        "check",
        "draining-tank",
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("only `tidebench run` takes it"), "{stderr}");
    let out = dir.join("s");
    let (code, _, stderr) = tidebench(&[
        "run",
        "draining-tank",
        "--strict",
        "--duration-s",
        "30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("ungated"), "{stderr}");
    // the run itself was made: --strict judges it, it does not stop it
    let rows = std::fs::read_to_string(out.join("recording.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 31);
}

#[test]
fn an_emulation_whose_tank_overflows_its_health_bound_stops_there_and_keeps_every_row() {
    // the Cascaded Tanks at a constant 10 V with a tenth of the upper outlet: the upper tank
    // would settle at 246 m, and passes its 5 m bound after about 400 s
    let text = format!("{CASCADE}\n[input]\nkind = \"constant\"\nvalue = 10.0\n\n[[plant.scale]]\ncomponent = \"upper_outlet\"\nfield = \"area_m2\"\nfactor = 0.1\n")
        .replace("duration_s = 60.0", "duration_s = 4000.0");
    let dir = tmp("emulate-overflow");
    std::fs::copy(
        repo().join("models/cascaded-tanks.toml"),
        dir.join("cascaded-tanks.toml"),
    )
    .unwrap();
    let p = dir.join("flood.toml");
    std::fs::write(&p, text).unwrap();
    let out = dir.join("out");
    let (code, stdout, stderr) =
        tidebench(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 3, "{stdout}{stderr}");
    assert!(stderr.contains("out_of_range"), "{stderr}");
    let rec = std::fs::read_to_string(out.join("recording.csv")).unwrap();
    let last = rec.lines().last().unwrap();
    assert!(last.contains(",out_of_range:"), "{last}");
    assert!(
        rec.lines().count() > 2 && rec.lines().count() < 10_001,
        "stopped early"
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        s["health"].as_str().unwrap().starts_with("out_of_range"),
        "{s}"
    );
}
