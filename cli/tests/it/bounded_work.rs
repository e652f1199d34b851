//! Issue 13, "Bounded work": absurd numbers in a run's figures are drawn as "out of range", not
//! hung on; the files a command reads (scenario, model, recording) are read within a stated cap,
//! checked while reading (`/dev/zero` has no size); a long read says how far it got.

use crate::common::{pi_scenario, pi_variant, repo, tidebench, tmp};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `tidebench args`, killed after `limit` if it has not ended (a guard against a hang, not a
/// timing): (exit code, stdout, stderr), None when it had to be killed.
fn tidebench_guarded(args: &[&str], limit: Duration) -> Option<(i32, String, String)> {
    let dir = tmp(&format!("guarded-{}", args[0]));
    let (o, e) = (dir.join("stdout"), dir.join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_tidebench"))
        .args(args)
        .stdout(Stdio::from(std::fs::File::create(&o).unwrap()))
        .stderr(Stdio::from(std::fs::File::create(&e).unwrap()))
        .spawn()
        .unwrap();
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            child.wait().unwrap();
            break None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }?;
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_default();
    Some((status.code().unwrap_or(-1), read(&o), read(&e)))
}

#[test]
fn an_amplitude_of_1e308_runs_and_its_report_draws_out_of_range_panels() {
    let dir = tmp("amplitude-1e308");
    let sc = pi_variant(
        &dir,
        "huge.toml",
        &[
            ("amplitude_cm = 0.75", "amplitude_cm = 1e308"),
            ("duration_s = 1440.0", "duration_s = 120.0"),
            ("transient_s = 240.0", "transient_s = 10.0"),
        ],
    );
    let out = dir.join("out");
    // before: the run ended, then the report spun in plotters' key points for minutes
    let (code, stdout, err) = tidebench_guarded(
        &["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()],
        Duration::from_secs(600),
    )
    .expect("the report hung: killed after 600 s");
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("wrote") && stdout.contains("report.html"),
        "{stdout}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for figure in [
        "out of range: level at the inlet",
        "out of range: e [cm] from",
    ] {
        assert!(
            html.contains(figure),
            "the figure says what it cannot show: `{figure}`"
        );
    }
    // the table gives the huge error in exponent form, not as a 309-digit number
    assert!(stdout.contains("1.000e308"), "{stdout}");
}

/// `tidebench args` with its address space capped at 1 GiB (`ulimit -v`): a read of a file
/// without a size that does not stop at its cap runs out of memory here instead of at 24 GB.
fn tidebench_in_1_gib(args: &[&str]) -> (i32, String, String) {
    let mut cmd = format!(
        "ulimit -v 1048576 && exec '{}'",
        env!("CARGO_BIN_EXE_tidebench")
    );
    for a in args {
        cmd.push_str(&format!(" '{a}'"));
    }
    let o = Command::new("sh").args(["-c", &cmd]).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into(),
        String::from_utf8_lossy(&o.stderr).into(),
    )
}

#[test]
fn a_model_of_dev_zero_is_refused_at_the_model_cap_with_exit_2_in_bounded_memory() {
    if !Path::new("/dev/zero").exists() {
        return testkit::require("/dev/zero", "this system has none");
    }
    let dir = tmp("model-dev-zero");
    // the instrument: the capped shell runs an ordinary scenario load (design: a step test)
    let sc = pi_scenario(&dir, 300.0);
    let (code, _, err) = tidebench_in_1_gib(&["design", sc.to_str().unwrap()]);
    assert_eq!(code, 0, "tidebench works within 1 GiB: {err}");
    let zero = pi_variant(
        &dir,
        "zero.toml",
        &[(
            &format!(
                "model = \"{}\"",
                repo().join("models/padova-flume.toml").display()
            ),
            "model = \"/dev/zero\"",
        )],
    );
    let cap_said = "more than the 1048576 bytes a model file may have (intake::MODEL";
    let (code, _, err) = tidebench_in_1_gib(&[
        "run",
        zero.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("zero.toml:") && err.contains("field `model`") && err.contains(cap_said),
        "{err}"
    );
    // the diagnosis and the concealed recordings read model files too
    let rec = dir.join("r.csv");
    std::fs::write(&rec, "t_s,u_steps,probe_inlet_cm\n").unwrap();
    for args in [
        vec![
            "diagnose",
            "--model",
            "/dev/zero",
            "--recording",
            rec.to_str().unwrap(),
            "--columns",
            "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm]",
            "--out",
            dir.join("d").to_str().unwrap(),
        ],
        vec![
            "conceal",
            "--model",
            "/dev/zero",
            "--out",
            dir.join("c.csv").to_str().unwrap(),
        ],
    ] {
        let (code, _, err) = tidebench_in_1_gib(&args);
        assert_eq!(code, 2, "{}: {err}", args[0]);
        assert!(
            err.contains("/dev/zero") && err.contains(cap_said),
            "{}: {err}",
            args[0]
        );
    }
}

#[test]
fn a_scenario_over_its_cap_is_refused_with_its_size_and_one_at_the_cap_loads() {
    let dir = tmp("scenario-cap");
    let sc = pi_scenario(&dir, 300.0);
    let text = std::fs::read_to_string(&sc).unwrap();
    let cap = intake::SCENARIO.max_bytes as usize;
    // padded with a comment line to exactly the cap, then one byte more
    let padded = |n: usize| {
        let mut t = text.clone();
        t.push('#');
        t.push_str(&"x".repeat(n - t.len() - 1));
        t.push('\n');
        assert_eq!(t.len(), n);
        t
    };
    let at = dir.join("at-cap.toml");
    std::fs::write(&at, padded(cap)).unwrap();
    bench_rig::scenario::load(&at).expect("a scenario of exactly the cap loads");
    let over = dir.join("over-cap.toml");
    std::fs::write(&over, padded(cap + 1)).unwrap();
    let (code, _, err) = tidebench(&[
        "run",
        over.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "{}: cannot read scenario: 1048577 bytes, more than the 1048576 bytes a scenario file may have (intake::SCENARIO): refused",
            over.display()
        )),
        "{err}"
    );
    assert!(!dir.join("o").exists(), "nothing was run or written");
}

#[test]
fn a_long_recording_read_by_replay_or_diagnose_prints_progress_lines_on_stderr() {
    let dir = tmp("read-progress");
    let sc = pi_scenario(&dir, 300.0);
    let out = dir.join("out");
    let (code, _, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let rec = out.join("recording-pi-table-3.csv");
    // the instrument: a short recording replays without a progress line
    let (code, _, err) = tidebench(&["replay", rec.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("reading "), "{err}");
    // comment lines after its rows make the same recording 2.5 progress steps long; the
    // strict reader (replay::rows) reads it all, with progress, then refuses it as damaged
    let step = intake::PROGRESS_EVERY_BYTES as usize;
    let mut f = std::fs::OpenOptions::new().append(true).open(&rec).unwrap();
    let line = format!("#{}\n", "p".repeat(1022));
    let have = std::fs::metadata(&rec).unwrap().len() as usize;
    for _ in 0..(5 * step / 2 - have) / line.len() {
        f.write_all(line.as_bytes()).unwrap();
    }
    drop(f);
    let total_mib = std::fs::metadata(&rec).unwrap().len() as f64 / (1u64 << 20) as f64;
    let (code, _, err) = tidebench(&["replay", rec.to_str().unwrap()]);
    assert_eq!(code, 2, "the padded recording is refused once read: {err}");
    assert!(err.contains("1 cells, the header has"), "{err}");
    let shown = rec.display();
    for want in [
        format!("reading {shown}: 32 of {total_mib:.0} MiB"),
        format!("reading {shown}: 64 of {total_mib:.0} MiB"),
        format!("reading {shown}: {total_mib:.0} MiB, done"),
    ] {
        assert!(err.contains(&want), "no `{want}` in: {err}");
    }
    // the diagnosis reads it with the same lines (then fits it)
    let (_, _, err) = tidebench(&[
        "diagnose",
        "--model",
        repo().join("models/padova-flume.toml").to_str().unwrap(),
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],nope=nope[cm]",
        "--out",
        dir.join("d").to_str().unwrap(),
    ]);
    assert!(err.contains(&format!("reading {shown}: 32 of")), "{err}");
}
