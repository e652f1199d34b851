//! `tidebench latency` draws what it measured: the HdrHistogram percentile plot (latency
//! against 1/(1-q) on a log axis) of both round trips, as PNG and SVG beside latency.hlog.

use std::process::{Command, Stdio};
use std::time::Duration;

#[test]
fn the_latency_run_writes_a_percentile_plot_of_both_round_trips() {
    let port = hil::free_loopback_port().unwrap();
    let out = std::env::temp_dir().join(format!("tidebench-lat-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let scenario = crate::common::repo().join("scenarios/paper-sinusoid.toml");
    let child = Command::new(testkit::bin("tidebench"))
        .arg("latency")
        .args(["--samples", "200", "--warmup", "5", "--rate-hz", "200"])
        .args(["--port", &port.to_string(), "--out", out.to_str().unwrap()])
        .arg("--scenario")
        .arg(&scenario)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let st = hil::ChildGuard::new("tidebench", child).finish(Duration::from_secs(90));
    assert_eq!(
        st.and_then(|s| s.code()),
        Some(0),
        "tidebench latency failed"
    );
    let png = std::fs::read(out.join("latency-percentiles.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("latency-percentiles.svg")).unwrap();
    for label in [
        "bare ping-pong",
        "through the controller",
        "round trip [µs]",
        "99%",
    ] {
        assert!(svg.contains(label), "the plot has no `{label}`");
    }
    // two lines of data besides the legend's samples
    assert!(svg.matches("<polyline").count() >= 4, "{svg:.400}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("latency.json")).unwrap()).unwrap();
    assert_eq!(v["percentile_plot"], "latency-percentiles.svg");
    let _ = std::fs::remove_dir_all(&out);
}
