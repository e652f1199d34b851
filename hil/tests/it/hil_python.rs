//! Acceptance 2 of issue 3: a controller nobody here wrote joins. examples/python/pi_controller.py
//! (eclipse-zenoh, struct.unpack of docs/wire-format.md, nothing else) closes the loop with the
//! plant emulator (`--controller external`) and the bench records and scores the run.
//!
//! Needs `pip install eclipse-zenoh==1.10.2` (.ci/run does it and sets
//! TIDEBENCH_REQUIRE_PYTHON=1, so a missing package fails CI). Without that variable and without
//! the package, the test says so on stderr and passes.

use std::process::{Command, Stdio};
use testkit::repo;

struct Kill(std::process::Child);
impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_python_pi_closes_the_loop_and_is_scored() {
    let ok = Command::new("python3")
        .args(["-c", "import zenoh"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        testkit::require(
            "python3 with eclipse-zenoh (pip install eclipse-zenoh==1.10.2)",
            "`import zenoh` fails",
        );
        return;
    }
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let out = std::env::temp_dir().join(format!("tidebench-hil-py-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let bench = Command::new(testkit::bin("tidebench"))
        .arg("run")
        .arg(repo().join("scenarios/paper-sinusoid.toml"))
        .args(["--transport", "zenoh", "--controller", "external"])
        .args(["--port", &port.to_string(), "--duration-s", "480"])
        .args(["--startup-timeout-s", "30", "--out", out.to_str().unwrap()])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut bench = Kill(bench);
    let py = Command::new("python3")
        .arg(repo().join("examples/python/pi_controller.py"))
        .args(["--connect", &format!("tcp/127.0.0.1:{port}")])
        .spawn()
        .unwrap();
    let mut py = Kill(py);
    let st = bench.0.wait().unwrap();
    let py_st = py.0.wait().unwrap();
    assert!(matches!(st.code(), Some(0) | Some(1)), "tidebench: {st:?}");
    assert!(py_st.success(), "python controller: {py_st:?}");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let c = &s["controllers"][0];
    assert_eq!(c["name"], "external", "{c}");
    assert_eq!(c["kind"], "external");
    assert_eq!(c["outcome"]["status"], "completed", "{c}");
    assert_eq!(c["metrics"]["samples"], 4800, "{c}");
    let itse = c["metrics"]["itse_cm2_s2"].as_f64().unwrap();
    let max_e = c["metrics"]["max_abs_error_after_transient_cm"]
        .as_f64()
        .unwrap();
    // A working PI on this flume: bounded error (the Rust PI (Table 3) stays within 0.25 cm).
    assert!(
        itse.is_finite() && max_e > 0.0 && max_e < 1.0,
        "itse {itse}, max |e| {max_e}"
    );
    let rec = std::fs::read_to_string(out.join(c["recording"].as_str().unwrap())).unwrap();
    // Header and 4800 rows (the end record is in the sidecar).
    assert_eq!(rec.lines().count(), 4801);
    assert!(c["digest"].as_str().unwrap().len() == 16);
}
