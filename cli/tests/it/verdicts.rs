//! One verdict vocabulary (pass, fail, ungated, error) in the terminal, summary.json,
//! index.html, junit.xml and the MCAP metadata; `run --strict`; `check` validates every input
//! before it runs any.

use crate::common::{pi_variant, tidebench_outside, tmp};

fn json(path: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn a_controller_without_a_threshold_is_ungated_in_every_output_not_passed() {
    let dir = tmp("verdict-ungated");
    let out = dir.join("run");
    let (code, stdout, stderr) =
        tidebench_outside(&["run", "--duration-s", "300", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    // the instrument: the gated controllers pass, so a word other than `pass` is not noise
    let s = json(&out.join("summary.json"));
    let word = |i: usize| s["controllers"][i]["verdict"].as_str().unwrap().to_string();
    assert_eq!((word(0), word(1)), ("pass".into(), "pass".into()), "{s}");
    assert_eq!(s["controllers"][2]["name"], "i-PI (Table 3, literal)");
    assert_eq!(word(2), "ungated");
    assert_eq!(s["counts"]["ungated"], 1, "{s}");
    assert!(
        s.get("passed").is_none(),
        "one vocabulary: no `passed` beside `verdict`"
    );
    let row = stdout
        .lines()
        .find(|l| l.contains("i-PI (Table 3, literal)"))
        .unwrap();
    assert!(row.trim_end().ends_with("ungated"), "{row}");
    assert!(
        stdout.contains("ungated, no threshold set: i-PI (Table 3, literal)"),
        "{stdout}"
    );
    let mcap = out.join("recording-i-pi-table-3-literal.mcap");
    let p = reports::mcap_file::read_provenance(&mcap).unwrap();
    assert_eq!(p.meta("run", "verdict"), Some("ungated"));
    let html = read(&out.join("report.html"));
    assert!(html.contains(">ungated<"), "report.html names the word");
}

#[test]
fn check_writes_an_ungated_controller_as_skipped_in_junit() {
    let dir = tmp("verdict-skipped");
    let sc = dir.join("sinusoid.toml");
    let text = read(&crate::common::repo().join("scenarios/paper-sinusoid.toml"))
        .replace(
            "../models/padova-flume.toml",
            crate::common::repo()
                .join("models/padova-flume.toml")
                .to_str()
                .unwrap(),
        )
        .replace("duration_s = 1440.0", "duration_s = 300.0");
    std::fs::write(&sc, text).unwrap();
    let out = dir.join("check");
    let (code, stdout, stderr) = tidebench_outside(&[
        "check",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let x = read(&out.join("junit.xml"));
    let doc = roxmltree::Document::parse(&x).unwrap();
    let case = |name: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name("testcase") && n.attribute("name") == Some(name))
            .unwrap()
    };
    let has = |name: &str, tag: &str| case(name).children().any(|c| c.has_tag_name(tag));
    assert!(!has("PI (Table 3)", "skipped") && !has("PI (Table 3)", "failure"));
    assert!(has("i-PI (Table 3, literal)", "skipped"), "{x}");
    assert!(x.contains("skipped=\"1\""), "{x}");
    let index = read(&out.join("index.html"));
    assert!(
        index.contains("<td class=\"ungated\">ungated</td>"),
        "{index}"
    );
    assert!(stdout.contains("1 ungated"), "{stdout}");
}

#[test]
fn run_strict_exits_1_on_a_broken_threshold_and_plain_run_exits_0() {
    let dir = tmp("verdict-strict");
    let sc = pi_variant(
        &dir,
        "tight.toml",
        &[
            ("duration_s = 1440.0", "duration_s = 120.0"),
            ("transient_s = 240.0", "transient_s = 60.0"),
            ("itse_max_cm2_s2 = 30000.0", "itse_max_cm2_s2 = 0.001"),
        ],
    );
    let run = |strict: bool, name: &str| {
        let out = dir.join(name);
        let mut args = vec!["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()];
        if strict {
            args.push("--strict");
        }
        let r = tidebench_outside(&args);
        (r, json(&out.join("summary.json")))
    };
    let ((code, stdout, stderr), s) = run(false, "plain");
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(
        s["verdict"], "fail",
        "the instrument: the threshold is broken"
    );
    let ((code, stdout, stderr), s) = run(true, "strict");
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert_eq!(s["verdict"], "fail");
    assert!(
        stderr.contains("fail: paper-sinusoid / PI (Table 3): itse_cm2_s2"),
        "{stderr}"
    );
}

#[test]
fn check_validates_every_file_before_running_any_and_writes_an_error_for_each_bad_one() {
    let dir = tmp("verdict-validate");
    let good = pi_variant(
        &dir,
        "good.toml",
        &[
            ("duration_s = 1440.0", "duration_s = 60.0"),
            ("transient_s = 240.0", "transient_s = 30.0"),
        ],
    );
    let unreachable = pi_variant(
        &dir,
        "unreachable.toml",
        &[("initial_level_cm = 33.5", "initial_level_cm = 80.0")],
    );
    let missing = dir.join("missing.toml");
    let out = dir.join("check");
    let args = [
        "check",
        good.to_str().unwrap(),
        missing.to_str().unwrap(),
        unreachable.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = tidebench_outside(&args);
    assert_eq!(code, 2, "{stdout}{stderr}");
    assert!(
        !out.join("paper-sinusoid").exists(),
        "the good file was not run while another was bad"
    );
    let x = read(&out.join("junit.xml"));
    let doc = roxmltree::Document::parse(&x).unwrap();
    let errors: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("error"))
        .map(|n| n.attribute("message").unwrap())
        .collect();
    assert_eq!(errors.len(), 2, "{x}");
    assert!(errors[0].contains("missing.toml") && errors[0].contains("cannot read"));
    assert!(errors[1].contains("unreachable.toml") && errors[1].contains("initial_level_cm"));
    assert!(read(&out.join("index.html")).contains("<td class=\"error\">error</td>"));
    assert!(
        stderr.contains("2 of 3 scenario file(s) did not load"),
        "{stderr}"
    );
    // the same check without the bad files runs
    let (code, stdout, stderr) = tidebench_outside(&[
        "check",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(out.join("paper-sinusoid/summary.json").is_file());
}

#[test]
fn json_puts_the_result_alone_on_stdout_for_run_check_sweep_and_diagnose() {
    let dir = tmp("verdict-json");
    let parse = |what: &str, stdout: &str| -> serde_json::Value {
        serde_json::from_str(stdout).unwrap_or_else(|e| panic!("{what}: {e}: {stdout}"))
    };
    let out = dir.join("run");
    let (code, stdout, stderr) = tidebench_outside(&[
        "run",
        "--duration-s",
        "300",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let said = parse("run", &stdout);
    assert_eq!(said, json(&out.join("summary.json")));
    assert!(
        stderr.contains("ITSE"),
        "the table goes to stderr: {stderr}"
    );
    let sc = pi_variant(
        &dir,
        "short.toml",
        &[
            ("duration_s = 1440.0", "duration_s = 60.0"),
            ("transient_s = 240.0", "transient_s = 30.0"),
        ],
    );
    let (code, stdout, stderr) = tidebench_outside(&[
        "check",
        sc.to_str().unwrap(),
        "--json",
        "--out",
        dir.join("check").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let c = parse("check", &stdout);
    assert_eq!(c["verdict"], "pass", "{c}");
    assert_eq!(c["cases"][0]["case"], "PI (Table 3)");
    let sweep = dir.join("sweep.toml");
    let text = read(&crate::common::repo().join("scenarios/robustness.toml"))
        .replace(
            "../models/padova-flume.toml",
            crate::common::repo()
                .join("models/padova-flume.toml")
                .to_str()
                .unwrap(),
        )
        .replace("runs = 200", "runs = 2")
        .replace("duration_s = 1440.0", "duration_s = 300.0");
    std::fs::write(&sweep, text).unwrap();
    let (code, stdout, stderr) = tidebench_outside(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--json",
        "--out",
        dir.join("sweep").to_str().unwrap(),
    ]);
    assert!(matches!(code, 0 | 1), "{stderr}");
    let s = parse("sweep", &stdout);
    assert_eq!(s["runs"], 2, "{s}");
    let (rec, columns, _) = crate::common::concealed_none(&dir);
    let diag = dir.join("diag");
    let args = crate::common::diagnose_embedded_args(&rec, &columns, &diag, &["--json"]);
    let (code, stdout, stderr) = tidebench_outside(&args);
    assert!(matches!(code, 0 | 1 | 4), "{stderr}");
    let d = parse("diagnose", &stdout);
    assert_eq!(d, json(&dir.join("diag/report.json")));
}

#[test]
fn check_and_run_strict_of_scenarios_that_gate_nothing_exit_1_not_0() {
    let dir = tmp("verdict-nothing-gated");
    let short = [
        ("duration_s = 1440.0", "duration_s = 60.0"),
        ("transient_s = 240.0", "transient_s = 30.0"),
    ];
    let gated = pi_variant(&dir, "gated.toml", &short);
    let mut bare = short.to_vec();
    bare.push(("itse_max_cm2_s2 = 30000.0", ""));
    bare.push(("max_abs_error_after_transient_cm = 0.35", ""));
    let ungated = pi_variant(&dir, "ungated.toml", &bare);
    let check = |sc: &std::path::Path, out: &str| {
        tidebench_outside(&[
            "check",
            sc.to_str().unwrap(),
            "--out",
            dir.join(out).to_str().unwrap(),
        ])
    };
    // the instrument: the same scenario with its thresholds passes
    let (code, stdout, stderr) = check(&gated, "gated");
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (code, stdout, stderr) = check(&ungated, "ungated");
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stderr.contains("nothing was checked (not a pass)"),
        "{stderr}"
    );
    assert!(read(&dir.join("ungated/junit.xml")).contains("<skipped"));
    // run --strict holds the same line: ungated is not a pass
    let (code, _, stderr) = tidebench_outside(&[
        "run",
        ungated.to_str().unwrap(),
        "--strict",
        "--out",
        dir.join("strict").to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("not a pass"), "{stderr}");
    let (code, _, stderr) = tidebench_outside(&[
        "run",
        gated.to_str().unwrap(),
        "--strict",
        "--out",
        dir.join("strict-gated").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
}
