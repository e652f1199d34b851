//! MCAP recordings: written beside the CSV, read back by the mcap crate's reader with every
//! channel and attachment present, and by the Python `mcap` package (a reader nobody here wrote)
//! when it is installed (`.ci/run` installs it; under `TIDEBENCH_REQUIRE=1` its absence fails).

use bench_rig::scenario;
use bench_rig::summary::run_scenario;
use std::path::Path;

#[test]
fn mcap_recording_reads_back_with_every_channel_and_attachment() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let mut sc = scenario::load(&repo.join("scenarios/paper-flood.toml")).unwrap();
    sc.file.controllers.retain(|c| c.name == "i-PI (rule)");
    sc.file.comparisons.clear();
    let out = std::env::temp_dir().join(format!("tidebench-mcap-{}", std::process::id()));
    let summary = run_scenario(&sc, &out, None).unwrap();
    let written = bench_rig::mcaps::write(&sc, &summary, &out).unwrap();
    let (_, stats) = &written[0];
    let csv = out.join(&summary.controllers[0].run.recording);
    let header = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    // Every numeric column but the time axis (and the text column `health`) is a channel.
    let expected: Vec<String> = header
        .split(',')
        .filter(|c| *c != "t_s" && *c != "health")
        .map(|c| c.to_string())
        .collect();
    assert_eq!(stats.channels, expected.len());
    assert_eq!(stats.messages, 14_400 * expected.len() as u64);
    assert_eq!(stats.dropped_rows, 0);
    let bytes = std::fs::read(csv.with_extension("mcap")).unwrap();
    let summary_rec = mcap::Summary::read(&bytes).unwrap().unwrap();
    let topics: std::collections::BTreeSet<String> = summary_rec
        .channels
        .values()
        .map(|c| c.topic.clone())
        .collect();
    for col in &expected {
        assert!(
            topics.contains(&format!("/tidebench/i-pi-rule/{col}")),
            "no channel for {col}"
        );
    }
    let names: Vec<&str> = summary_rec
        .attachment_indexes
        .iter()
        .map(|a| a.name.as_str())
        .collect();
    assert_eq!(names, vec!["scenario.toml", "model.toml"]);
    assert_eq!(summary_rec.metadata_indexes.len(), 2);
    assert_eq!(
        summary_rec.stats.as_ref().unwrap().message_count,
        stats.messages
    );

    let python_mcap = std::process::Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .status()
        .is_ok_and(|s| s.success());
    if !python_mcap {
        testkit::require(
            "python3 with the mcap package (pip install mcap==1.6.0), to read the file back",
            "`import mcap.reader` fails",
        );
    } else {
        let script = repo.join("examples/python/read_mcap.py");
        let o = std::process::Command::new("python3")
            .arg(&script)
            .arg(csv.with_extension("mcap"))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{stdout}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            stdout.contains(&format!("channels {}", expected.len())),
            "{stdout}"
        );
        assert!(
            stdout.contains("attachments model.toml,scenario.toml"),
            "{stdout}"
        );
        assert!(
            stdout.contains(&format!("messages {}", stats.messages)),
            "{stdout}"
        );
    }
}
