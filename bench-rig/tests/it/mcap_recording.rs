//! MCAP recordings: written beside the CSV, read back by the mcap crate's reader with every
//! channel and attachment present, and by the Python `mcap` package (a reader nobody here wrote)
//! when it is installed (`.ci/run` installs it; under `TIDEBENCH_REQUIRE=1` its absence fails).

use crate::common::repo;

#[test]
fn mcap_recording_reads_back_with_every_channel_and_attachment() {
    let (sc, summary, out) = crate::common::run_rule_ipi_alone("paper-flood.toml", "mcap");
    let recordings = bench_rig::mcaps::read_recordings(&summary, &out).unwrap();
    let written = bench_rig::mcaps::write(&sc, &summary, &out, &recordings).unwrap();
    let (_, stats) = &written[0];
    let csv = out.join(&summary.controllers[0].run.recording);
    let header = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    // One channel, one message per control period carrying every column, `health` included.
    let expected: Vec<&str> = header.split(',').collect();
    assert!(expected.contains(&"health"));
    assert_eq!(stats.channels, 1);
    assert_eq!(stats.messages, 14_400);
    assert_eq!(stats.dropped_rows, 0);
    let bytes = std::fs::read(csv.with_extension("mcap")).unwrap();
    let summary_rec = mcap::Summary::read(&bytes).unwrap().unwrap();
    let topics: Vec<String> = summary_rec
        .channels
        .values()
        .map(|c| c.topic.clone())
        .collect();
    assert_eq!(topics, vec!["/tidebench/i-pi-rule/period".to_string()]);
    let rows = reports::columns::Columns::read(&csv).unwrap();
    for (k, m) in mcap::MessageStream::new(&bytes).unwrap().enumerate() {
        let v: serde_json::Value = serde_json::from_slice(&m.unwrap().data).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
        assert_eq!(keys.len(), expected.len(), "message {k}");
        for col in &expected {
            assert!(v.get(*col).is_some(), "message {k} has no {col}");
        }
        assert_eq!(
            v["y_cm"].as_f64(),
            rows.get("y_cm").map(|c| c[k]),
            "message {k}"
        );
        assert_eq!(v["health"], "ok");
    }
    // the layout plots paths of that channel, each a column of the message
    let layout: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("foxglove-layout.json")).unwrap()).unwrap();
    let paths: Vec<String> = layout["configById"]
        .as_object()
        .unwrap()
        .values()
        .flat_map(|p| p["paths"].as_array().unwrap().clone())
        .map(|p| p["value"].as_str().unwrap().to_string())
        .collect();
    assert!(paths.len() >= 5, "{paths:?}");
    for p in &paths {
        let col = p.strip_prefix("/tidebench/i-pi-rule/period.").unwrap();
        assert!(expected.contains(&col), "{p}");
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
        let script = repo().join("examples/python/read_mcap.py");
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
        assert!(stdout.contains("channels 1\n"), "{stdout}");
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

/// The MCAP whose messages a [`bench_rig::mcaps::Readahead`] writes while the next controller
/// runs, finished once the verdicts are known, is the MCAP `mcaps::write` writes after the
/// runs, byte for byte; one begun and never finished (its run's publishing failed) leaves no
/// file, neither the MCAP nor its temporary.
#[test]
fn an_mcap_begun_during_the_runs_is_the_one_written_after_them_and_one_left_unfinished_leaves_no_file(
) {
    let (sc, summary, out) = crate::common::run_rule_ipi_alone("paper-flood.toml", "mcap-ahead");
    let run = &summary.controllers[0].run;
    let mcap = out.join(&run.recording).with_extension("mcap");
    let begun = || {
        let mut ahead = bench_rig::mcaps::Readahead::with_mcaps();
        ahead.start(&out, &run.recording, &run.name);
        let (cols, open): (Vec<_>, Vec<_>) =
            ahead.finish(&summary, &out).unwrap().into_iter().unzip();
        (cols, open)
    };
    let (cols, open) = begun();
    bench_rig::mcaps::write_open(&sc, &summary, &out, &cols, open).unwrap();
    let ahead_bytes = std::fs::read(&mcap).unwrap();
    std::fs::remove_file(&mcap).unwrap();
    let recordings = bench_rig::mcaps::read_recordings(&summary, &out).unwrap();
    bench_rig::mcaps::write(&sc, &summary, &out, &recordings).unwrap();
    let after_bytes = std::fs::read(&mcap).unwrap();
    // the instrument: a whole MCAP with every period's message
    let stats = mcap::Summary::read(&after_bytes)
        .unwrap()
        .unwrap()
        .stats
        .unwrap();
    assert_eq!(stats.message_count, 14_400);
    assert!(ahead_bytes == after_bytes, "the two MCAPs differ");
    std::fs::remove_file(&mcap).unwrap();
    let (cols, open) = begun();
    for pending in open.into_iter().flatten() {
        drop(pending.wait().unwrap());
    }
    drop(cols);
    let left: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".mcap"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    let _ = std::fs::remove_dir_all(&out);
}
