//! `tidebench tune --transport zenoh` (bench-rig/src/tune_link.rs): the step tests through the
//! HIL link, real processes over tcp/127.0.0.1 (hil::config::loopback: multicast scouting and
//! gossip off). The spawned plant-emulator runs in lockstep, so the five ~1500 s experiments
//! take seconds.
//!
//! Stated tolerance: the link's FOPDT means must agree with the in-process tune's within three
//! standard errors of their difference, `3 sqrt(s_link^2/n_link + s_in^2/n_in)` with `s` the
//! sample standard deviations both tunes print (their reported spread) and `n` their repeats;
//! for theta, plus half a control period (the fit's theta grid). Nothing here is fitted to the
//! outcome: a bias of the closed-loop-started experiment larger than its own noise fails it.

use crate::common::{exe, repo, tmp};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use zenoh::Wait;

/// Runs `tidebench` with a bounded wait (a hang fails the test instead of blocking CI).
fn tidebench_bounded(args: &[&str], limit: Duration) -> (i32, String, String, Duration) {
    let started = Instant::now();
    let mut child = Command::new(exe("tidebench"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain both pipes on threads so a chatty child cannot block on a full pipe.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let code = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st.code().unwrap_or(-1);
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("tidebench {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (
        code,
        t_out.join().unwrap(),
        t_err.join().unwrap(),
        started.elapsed(),
    )
}

/// (mean, std) of `name = M +- S` in tune's printed FOPDT line.
fn field(stdout: &str, name: &str) -> (f64, f64) {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("FOPDT ("))
        .unwrap_or_else(|| panic!("no FOPDT line in:\n{stdout}"));
    let rest = line
        .split(&format!(" {name} = "))
        .nth(1)
        .unwrap_or_else(|| panic!("no `{name}` in {line}"));
    let mut it = rest.split_whitespace();
    let mean: f64 = it.next().unwrap().parse().unwrap();
    assert_eq!(it.next(), Some("+-"), "{line}");
    let std: f64 = it.next().unwrap().trim_end_matches(',').parse().unwrap();
    (mean, std)
}

fn repeats_of(stdout: &str) -> f64 {
    let line = stdout.lines().find(|l| l.starts_with("FOPDT (")).unwrap();
    line["FOPDT (".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// Asserts the stated tolerance (module doc) between two tunes' printed FOPDT.
fn assert_agree(link: &str, inproc: &str, h_s: f64, what: &str) {
    let (nl, ni) = (repeats_of(link), repeats_of(inproc));
    for (name, floor) in [("K", 0.0), ("tau", 0.0), ("theta", 0.5 * h_s)] {
        let (ml, sl) = field(link, name);
        let (mi, si) = field(inproc, name);
        let tol = 3.0 * (sl * sl / nl + si * si / ni).sqrt() + floor;
        assert!(
            (ml - mi).abs() <= tol,
            "{what}: {name} through the link {ml} +- {sl} ({nl} tests) vs in process {mi} +- {si} \
             ({ni} tests): |difference| {} > tolerance {tol}",
            (ml - mi).abs()
        );
    }
}

#[test]
fn tune_over_the_link_matches_the_in_process_tune_and_check_accepts_its_file() {
    let dir = tmp("tune-link");
    // paper-ebb starts at the tide's level at t = 0 (34.2 cm), not at the 33.5 cm operating
    // level: the link experiment has to bring it there in closed loop first.
    let base = repo().join("scenarios/paper-ebb.toml");
    let out = dir.join("tuned-link.toml");
    let (code, link, stderr, took) = tidebench_bounded(
        &[
            "tune",
            base.to_str().unwrap(),
            "--transport",
            "zenoh",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(240),
    );
    assert_eq!(code, 0, "{link}\n{stderr}");
    eprintln!("tune through the link: {took:?}");
    assert!(link.contains("through the HIL link"), "{link}");
    assert!(
        stderr.contains("step test 5/5 through the link: settled in"),
        "{stderr}"
    );
    let (code, inproc, stderr2) = crate::common::tidebench(&[
        "tune",
        base.to_str().unwrap(),
        "--out",
        dir.join("tuned-in.toml").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{inproc}\n{stderr2}");
    assert_agree(&link, &inproc, 0.1, "paper-ebb");
    // The file is a scenario `check` runs, with the link's identification in its header.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("--transport zenoh") && text.contains("experiment: through the HIL link"),
        "{text}"
    );
    let (code, stdout, stderr) = crate::common::tidebench(&[
        "check",
        out.to_str().unwrap(),
        "--out",
        dir.join("check").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scenario with link faults: `drop` on the plant-to-controller direction, 5 % of the samples,
/// for the whole experiment (the fault layer the plant-emulator wraps its Zenoh link with).
fn lossy_scenario(dir: &Path) -> std::path::PathBuf {
    let base = std::fs::read_to_string(repo().join("scenarios/paper-ebb.toml")).unwrap();
    let model = repo().join("models/padova-flume.toml");
    let text = base.replace("../models/padova-flume.toml", model.to_str().unwrap())
        + "\n[[fault]]\nkind = \"drop\"\ntarget = \"plant_to_controller\"\nstart_s = 0.0\n\
           duration_s = 1000000.0\nprobability = 0.05\n";
    let p = dir.join("lossy.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn samples_lost_on_the_link_are_reported_and_the_fit_uses_what_arrived() {
    let dir = tmp("tune-link-lossy");
    let sc = lossy_scenario(&dir);
    let out = dir.join("tuned.toml");
    let (code, stdout, stderr, _) = tidebench_bounded(
        &[
            "tune",
            sc.to_str().unwrap(),
            "--transport",
            "zenoh",
            "--repeats",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        Duration::from_secs(240),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stderr.contains("lost before seq"), "{stderr}");
    // Lost over the two holds and records: about 5 % of 2 x 9600 samples.
    let lost: f64 = stdout
        .split(" sample(s) lost over the holds and records")
        .next()
        .and_then(|s| s.rsplit("; ").next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no lost-sample count in:\n{stdout}"));
    let expected = 2.0 * 9600.0;
    assert!(
        (0.03..=0.07).contains(&(lost / expected)),
        "{lost} of {expected} lost; the drop probability is 0.05"
    );
    // And the fit on what arrived still agrees with the loss-free in-process tune.
    let (code, inproc, stderr2) = crate::common::tidebench(&[
        "tune",
        repo().join("scenarios/paper-ebb.toml").to_str().unwrap(),
        "--out",
        dir.join("in.toml").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr2}");
    assert_agree(
        &stdout,
        &inproc,
        0.1,
        "paper-ebb with 5 % of the samples dropped",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_dead_plant_is_a_clear_error_naming_its_key_not_a_hang() {
    let base = repo().join("scenarios/paper-ebb.toml");
    let dir = tmp("tune-link-dead");
    // (router there, plant's liveliness token there): a hung plant (alive, silent), a router
    // with no plant behind it, and nothing listening at all.
    for (router, token) in [(true, true), (true, false), (false, false)] {
        let prefix = format!("tidebench/dead{}{}", u8::from(router), u8::from(token));
        let port = hil::free_loopback_port().unwrap();
        let session = router.then(|| {
            hil::open(hil::config::loopback(hil::config::Role::Listen, port).unwrap()).unwrap()
        });
        let tok = session.as_ref().filter(|_| token).map(|s| {
            s.liveliness()
                .declare_token(format!("{prefix}/alive/plant"))
                .wait()
                .unwrap()
        });
        let (code, stdout, stderr, took) = tidebench_bounded(
            &[
                "tune",
                base.to_str().unwrap(),
                "--transport",
                "zenoh",
                "--plant",
                "external",
                "--port",
                &port.to_string(),
                "--prefix",
                &prefix,
                "--startup-timeout-s",
                "2",
                "--sample-timeout-s",
                "2",
                "--out",
                dir.join("never.toml").to_str().unwrap(),
            ],
            Duration::from_secs(60),
        );
        assert_eq!(code, 3, "{stdout}\n{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        let key = if router && !token {
            format!("{prefix}/alive/plant")
        } else {
            format!("{prefix}/sample")
        };
        assert!(
            stderr.contains("error:") && stderr.contains(&format!("`{key}`")),
            "router {router}, token {token}: the error must name `{key}`:\n{stderr}"
        );
        if token {
            assert!(stderr.contains("is still there"), "{stderr}");
        }
        assert!(
            !dir.join("never.toml").exists(),
            "no tuned file from no data"
        );
        eprintln!("dead plant (router {router}, token {token}): error after {took:?}");
        drop(tok);
        if let Some(s) = session {
            let _ = s.close().wait();
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
