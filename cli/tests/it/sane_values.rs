//! Every accepted value is sane (issue 13): the values a hostile user found accepted without a
//! word, or refused only by a run that failed (exit 3, no file and line) after others had run,
//! are refused at load by the real `tidebench check` / `run` binary with exit 2, the file, line
//! and field, before anything is written.

use crate::common::{repo, tidebench, tmp};
use std::path::{Path, PathBuf};

/// The shipped paper sinusoid, its model beside it.
fn good() -> String {
    std::fs::read_to_string(repo().join("scenarios/paper-sinusoid.toml"))
        .unwrap()
        .replace("../models/padova-flume.toml", "padova-flume.toml")
}

/// The nominal model.
fn model() -> String {
    std::fs::read_to_string(repo().join("models/padova-flume.toml")).unwrap()
}

/// `text` as `bad.toml` in a fresh folder, with `model_text` as `padova-flume.toml` beside it.
fn write(tag: &str, text: &str, model_text: &str) -> (PathBuf, PathBuf) {
    let dir = tmp(&format!("sane-values-{tag}"));
    std::fs::write(dir.join("padova-flume.toml"), model_text).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    (path, dir.join("out"))
}

/// Every file written under `dir` (none when it does not exist).
fn written(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(written(&p));
        } else if p.file_name().is_some_and(|n| n != ".tidebench-lock") {
            // the output folder's lock (cli/src/out.rs) is taken before the scenario is read;
            // it is not an output
            out.push(p);
        }
    }
    out
}

/// Runs `tidebench <cmd> bad.toml --out out` and asserts exit 2, a message at `file:line:`
/// naming `field` and holding every needle, and nothing written (for `check`, nothing but
/// junit.xml and index.html with the error). Returns stderr.
fn refused(cmd: &str, tag: &str, text: &str, model_text: &str, at: (&str, usize)) -> String {
    refused_with(cmd, tag, text, model_text, at, &[])
}

fn refused_with(
    cmd: &str,
    tag: &str,
    text: &str,
    model_text: &str,
    (file_and_field, line): (&str, usize),
    needles: &[&str],
) -> String {
    let (path, out) = write(tag, text, model_text);
    let (code, stdout, err) =
        tidebench(&[cmd, path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2, "{tag}: {stdout}{err}");
    assert!(!err.contains("panicked"), "{tag}: {err}");
    let (file, field) = file_and_field.split_once(' ').unwrap();
    assert!(
        err.contains(&format!("{file}:{line}:")),
        "{tag}: no `{file}:{line}:` in: {err}"
    );
    assert!(err.contains(&format!("field `{field}`")), "{tag}: {err}");
    for n in needles {
        assert!(err.contains(n), "{tag}: `{n}` missing in: {err}");
    }
    let mut files = written(&out);
    if cmd == "check" {
        // check reports a bad input as an <error> in junit.xml (and a row of index.html), and
        // runs nothing
        let junit = std::fs::read_to_string(out.join("junit.xml")).unwrap_or_default();
        assert!(junit.contains("<error message=\""), "{tag}: {junit}");
        files.retain(|p| !p.ends_with("junit.xml") && !p.ends_with("index.html"));
    }
    assert!(files.is_empty(), "{tag}: wrote {files:?}");
    err
}

/// 1-based line of the first line of `text` holding `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .unwrap_or_else(|| panic!("`{needle}` not in the text"))
        + 1
}

/// The instrument: the unaltered files load and run (a short run, summary.json written), so
/// each refusal below is its edit's own.
#[test]
fn the_unaltered_scenario_and_model_run_so_each_refusal_is_its_edits_own() {
    let short = good()
        .replace("duration_s = 1440.0", "duration_s = 60.0")
        .replace("transient_s = 240.0", "transient_s = 30.0");
    let (path, out) = write("unaltered", &short, &model());
    let (code, stdout, err) = tidebench(&[
        "check",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{stdout}{err}");
    assert!(written(&out).iter().any(|p| p.ends_with("summary.json")));
}

#[test]
fn a_limits_rate_of_nan_or_0_is_refused_at_load_with_exit_2_naming_its_line() {
    for (tag, rate) in [("rate-nan", "nan"), ("rate-0", "0.0"), ("rate-inf", "inf")] {
        let t = format!("{}\n[limits]\nmax_rate_steps_per_s = {rate}\n", good());
        let line = line_of(&t, "max_rate_steps_per_s =");
        refused_with(
            "check",
            tag,
            &t,
            &model(),
            ("bad.toml max_rate_steps_per_s", line),
            &["a finite rate > 0"],
        );
    }
    // Above the drive's own 20 000 steps/s: a limit that limits nothing.
    let t = format!("{}\n[limits]\nmax_rate_steps_per_s = 1e308\n", good());
    let line = line_of(&t, "max_rate_steps_per_s =");
    refused_with(
        "check",
        "rate-huge",
        &t,
        &model(),
        ("bad.toml max_rate_steps_per_s", line),
        &["the drive's own"],
    );
}

#[test]
fn limits_with_min_above_max_or_outside_the_drive_are_refused_at_load_with_exit_2() {
    let t = format!(
        "{}\n[limits]\nmin_steps = 1500000\nmax_steps = 1000000\n",
        good()
    );
    refused_with(
        "check",
        "inverted",
        &t,
        &model(),
        ("bad.toml max_steps", line_of(&t, "max_steps =")),
        &["above min_steps = 1500000"],
    );
    // A lower end at or past the drive's upper end leaves no command range.
    let t = format!("{}\n[limits]\nmin_steps = 2000000\n", good());
    refused_with(
        "check",
        "min-at-top",
        &t,
        &model(),
        ("bad.toml min_steps", line_of(&t, "min_steps =")),
        &["the drive's travel [0, 2000000] steps"],
    );
}

#[test]
fn an_initial_level_the_plant_cannot_rest_at_is_refused_at_load_with_exit_2() {
    let t = good().replace("initial_level_cm = 33.5", "initial_level_cm = 500.0");
    refused_with(
        "run",
        "unreachable",
        &t,
        &model(),
        (
            "bad.toml initial_level_cm",
            line_of(&t, "initial_level_cm ="),
        ),
        &["not reachable", "500 cm"],
    );
    // Reachable, but held by a command outside the scenario's own limits.
    let t = format!("{}\n[limits]\nmax_steps = 1000\n", good());
    refused_with(
        "check",
        "outside-limits",
        &t,
        &model(),
        (
            "bad.toml initial_level_cm",
            line_of(&t, "initial_level_cm ="),
        ),
        &["inside the command range [0, 1000] steps"],
    );
}

#[test]
fn a_plausible_level_range_with_its_minimum_above_its_maximum_is_refused_with_exit_2() {
    let t = format!(
        "{}\n[faults]\nvalid_level_min_cm = 60.0\nvalid_level_max_cm = 0.0\n",
        good()
    );
    refused_with(
        "check",
        "level-range",
        &t,
        &model(),
        (
            "bad.toml valid_level_max_cm",
            line_of(&t, "valid_level_max_cm"),
        ),
        &["above valid_level_min_cm = 60"],
    );
    let t = format!("{}\n[faults]\nvalid_level_min_cm = nan\n", good());
    refused(
        "check",
        "level-nan",
        &t,
        &model(),
        (
            "bad.toml valid_level_min_cm",
            line_of(&t, "valid_level_min_cm"),
        ),
    );
}

#[test]
fn a_sensor_delay_of_1e308_s_or_longer_than_the_run_is_refused_with_exit_2() {
    for (tag, d) in [("delay-1e308", "1e308"), ("delay-2000", "2000.0")] {
        let t = format!(
            "{}\n[plant]\nsensor_delay_s = {{ probe_inlet = {d} }}\n",
            good()
        );
        let err = refused_with(
            "check",
            tag,
            &t,
            &model(),
            (
                "bad.toml sensor_delay_s.probe_inlet",
                line_of(&t, "sensor_delay_s"),
            ),
            &["shorter than the run (duration_s = 1440 s)"],
        );
        assert!(
            err.len() < 1000,
            "{tag}: the value is printed in full: {err}"
        );
    }
    // A sensor the model does not have: at the same line, naming it.
    let t = format!(
        "{}\n[plant]\nsensor_delay_s = {{ nowhere = 1.0 }}\n",
        good()
    );
    refused_with(
        "check",
        "delay-unknown",
        &t,
        &model(),
        (
            "bad.toml sensor_delay_s.nowhere",
            line_of(&t, "sensor_delay_s"),
        ),
        &["the name of a sensor"],
    );
}

#[test]
fn a_controlled_sensor_in_mm_is_refused_with_exit_2() {
    let t = good().replace(
        "controlled_sensor = \"probe_inlet\"",
        "controlled_sensor = \"weir_pot\"",
    );
    refused_with(
        "check",
        "mm-sensor",
        &t,
        &model(),
        (
            "bad.toml controlled_sensor",
            line_of(&t, "controlled_sensor"),
        ),
        &["`weir_pot`, which reads mm"],
    );
}

#[test]
fn a_comparison_of_a_metric_that_does_not_exist_is_refused_with_exit_2() {
    let t = good().replace("metric = \"itse_cm2_s2\"", "metric = \"itse_cm2\"");
    refused_with(
        "check",
        "metric",
        &t,
        &model(),
        ("bad.toml metric", line_of(&t, "metric = \"itse_cm2\"")),
        &["itse_cm2_s2", "`itse_cm2`"],
    );
    // A ratio of NaN holds nothing, one of 0 holds everything.
    for (tag, r) in [("ratio-nan", "nan"), ("ratio-0", "0.0")] {
        let t = good().replace("min_ratio = 4.0", &format!("min_ratio = {r}"));
        refused(
            "check",
            tag,
            &t,
            &model(),
            ("bad.toml min_ratio", line_of(&t, "min_ratio")),
        );
    }
}

#[test]
fn a_threshold_of_nan_or_below_0_is_refused_with_exit_2() {
    for (tag, v) in [("itse-nan", "nan"), ("itse-negative", "-1.0")] {
        let t = good().replace("itse_max_cm2_s2 = 200.0", &format!("itse_max_cm2_s2 = {v}"));
        refused(
            "check",
            tag,
            &t,
            &model(),
            (
                "bad.toml itse_max_cm2_s2",
                line_of(&t, &format!("itse_max_cm2_s2 = {v}")),
            ),
        );
    }
}

/// Bug: a 300-byte controller name passed, the first controllers ran, and its recording failed
/// with "File name too long" (exit 3), leaving no summary. Now refused at load, before any run.
#[test]
fn a_300_byte_controller_name_is_refused_at_load_before_any_controller_runs() {
    let long = "x".repeat(300);
    let t = good().replace("\"i-PI (rule)\"", &format!("\"{long}\""));
    refused_with(
        "check",
        "long-name",
        &t,
        &model(),
        ("bad.toml name", line_of(&t, &long)),
        &["at most 128 bytes", "300 bytes"],
    );
    let t = good().replace("\"i-PI (rule)\"", "\"(!)\"");
    refused(
        "check",
        "no-letter",
        &t,
        &model(),
        ("bad.toml name", line_of(&t, "\"(!)\"")),
    );
}

/// Bug: "PI (Table 3)" and "PI table 3" both wrote `recording-pi-table-3.csv`; the second
/// overwrote the first, summary.json held a digest of a file that was no longer there, and
/// replay reported a false divergence. Now refused at load, at the second name, naming both.
#[test]
fn two_controller_names_that_make_the_same_file_name_are_refused_naming_both() {
    let t = good().replace("\"i-PI (rule)\"", "\"PI table 3\"");
    refused_with(
        "check",
        "collide",
        &t,
        &model(),
        ("bad.toml name", line_of(&t, "\"PI table 3\"")),
        &[
            "`PI (Table 3)`",
            &format!("(line {})", line_of(&t, "\"PI (Table 3)\"")),
            "`PI table 3`",
            "recording-pi-table-3.csv",
        ],
    );
}

/// Bug: a model with `max_substep_s`, `motor_substep_s` or `tick_s` of 1e-300 passed, and the
/// run ground on with no output. Refused by `check` and `run` with exit 2 at the model's line.
#[test]
fn a_model_sub_step_of_1e_300_s_is_refused_by_check_and_run_with_exit_2() {
    for (tag, from) in [
        ("substep", "max_substep_s = 0.01 "),
        ("motor", "motor_substep_s = 5e-5 "),
        ("tick", "tick_s = 0.001 "),
    ] {
        let field = from.split(' ').next().unwrap();
        let m = model().replacen(from, &format!("{field} = 1e-300 "), 1);
        assert_ne!(m, model(), "{tag}: the model has no `{from}`");
        let line = line_of(&m, &format!("{field} = 1e-300"));
        for cmd in ["check", "run"] {
            refused_with(
                cmd,
                &format!("{tag}-{cmd}"),
                &good(),
                &m,
                (&format!("padova-flume.toml {field}"), line),
                &["1e7 sub-steps"],
            );
        }
    }
}
