//! `tidebench latency` decides whom it trusts (issue 13, "every listener decides whom it
//! trusts"): a stranger on loopback who answers its pings or its controller's samples first is
//! counted and refused, never timed. Real processes: the `tidebench` binary and its echo and
//! controller nodes, and a real Zenoh session connected to the bench's router.

use crate::common::connect_to_plant;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;
use zenoh::Wait;

fn latency_report(forge: bool) -> serde_json::Value {
    let port = hil::free_loopback_port().unwrap();
    let out = std::env::temp_dir().join(format!(
        "tidebench-lat-trust-{}-{forge}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let child = Command::new(testkit::bin("tidebench"))
        .arg("latency")
        .args(["--samples", "60", "--warmup", "5", "--rate-hz", "50"])
        .args(["--port", &port.to_string(), "--out", out.to_str().unwrap()])
        .args([
            "--scenario",
            crate::common::repo()
                .join("scenarios/paper-sinusoid.toml")
                .to_str()
                .unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let guard = hil::ChildGuard::new("tidebench", child);
    let stop = Arc::new(AtomicBool::new(false));
    let forger = forge.then(|| {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let s = connect_to_plant(port);
            let keys = hil::Keys::new("tidebench/latency");
            let ctrl = hil::Keys::new("tidebench/latency/ctrl");
            let (pong, cmd) = (keys.pong.clone(), ctrl.command.clone());
            let mut sent = 0u64;
            while !stop.load(Ordering::Relaxed) {
                // a pong for every sequence number the bench may be waiting on, unidentified
                for i in 0..80u64 {
                    let mut p = vec![0u8; 84];
                    p[..8].copy_from_slice(&i.to_le_bytes());
                    let _ = s.put(&pong, p).wait();
                    let _ = s.put(&cmd, vec![0u8; 16]).wait();
                    sent += 2;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            sent
        })
    });
    let st = guard.finish(Duration::from_secs(90));
    stop.store(true, Ordering::Relaxed);
    let sent = forger.map(|f| f.join().unwrap()).unwrap_or(0);
    assert_eq!(
        st.and_then(|s| s.code()),
        Some(0),
        "tidebench latency failed"
    );
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("latency.json")).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    eprintln!(
        "forge {forge}: sent {sent}, report foreign pongs {} commands {}",
        v["foreign_pongs"], v["foreign_commands"]
    );
    v
}

#[test]
fn pongs_and_commands_from_a_stranger_are_counted_and_refused_never_timed() {
    // the instrument: without a stranger nothing is refused and every round trip is timed
    let clean = latency_report(false);
    assert_eq!(clean["foreign_pongs"], 0);
    assert_eq!(clean["foreign_commands"], 0);
    assert_eq!(clean["lost_bare"], 0);
    let forged = latency_report(true);
    assert!(forged["foreign_pongs"].as_u64().unwrap() > 0, "{forged}");
    assert!(forged["foreign_commands"].as_u64().unwrap() > 0, "{forged}");
    assert_eq!(forged["lost_bare"], 0, "{forged}");
    assert_eq!(forged["lost_controller"], 0, "{forged}");
}
