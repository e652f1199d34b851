//! A recording is a plain CSV (header and rows, its end record in a sidecar), so pandas and
//! polars read it on their default options, every numeric column as numbers; its Parquet copy
//! (`--parquet`) is the CSV, column for column and value for value, as polars reads both.

use crate::common::{repo, tidebench_outside, tmp};

fn python_has(module: &str) -> bool {
    std::process::Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .status()
        .is_ok_and(|s| s.success())
}

/// Whether polars is missing (then [`testkit::require`] has said so, or failed the test in CI).
fn without_polars() -> bool {
    if python_has("polars") {
        return false;
    }
    testkit::require(
        "python3 with polars (pip install polars==2.2.0)",
        "`import polars` fails",
    );
    true
}

#[test]
fn pandas_and_polars_read_a_recording_on_their_default_options_as_numbers() {
    if !python_has("pandas") || !python_has("polars") {
        return testkit::require(
            "python3 with pandas and polars (pip install pandas==3.1.2 polars==2.2.0)",
            "`import pandas` or `import polars` fails",
        );
    }
    let dir = tmp("recording-readers");
    let out = dir.join("run");
    let (code, stdout, stderr) =
        tidebench_outside(&["run", "--duration-s", "60", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}{stderr}");
    let csv = out.join("recording-i-pi-rule.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    // the instrument: the file is the recording, and nothing but its header and rows
    assert!(text.starts_with("t_s,seq,"));
    assert!(!text.lines().any(|l| l.starts_with('#')), "no comment line");
    let o = std::process::Command::new("python3")
        .arg(repo().join("examples/python/read_recording.py"))
        .arg(&csv)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let get = |k: &str| {
        said.lines()
            .find_map(|l| l.strip_prefix(&format!("{k} ")))
            .unwrap_or_else(|| panic!("no `{k}` in: {said}"))
            .to_string()
    };
    assert_eq!(get("non_numeric"), "none");
    assert_eq!(get("pandas_t_s_dtype"), "float64");
    assert_eq!(get("polars_t_s_dtype"), "Float64");
    assert_eq!(get("pandas_rows"), "600");
    assert_eq!(get("polars_rows"), "600");
    assert_eq!(get("end_rows"), "600");
    let doubled: f64 = get("pandas_last_t_s_doubled").parse().unwrap();
    assert!((doubled - 2.0 * 59.9).abs() < 1e-9, "{doubled}");
}

/// `run --parquet` in a fresh folder; polars reads `recording-<controller>.parquet` and finds the
/// CSV's columns, rows and values (floats bit for bit: both are the recorder's f64s, the CSV's
/// printed in their shortest round-trip form), typed, with the units and end record as metadata.
#[test]
fn polars_reads_the_parquet_recording_as_the_csv_column_for_column_and_bit_for_bit() {
    if without_polars() {
        return;
    }
    let dir = tmp("recording-parquet");
    let out = dir.join("run");
    let args = ["run", "--duration-s", "60", "--parquet", "--out"];
    let (code, stdout, stderr) = tidebench_outside(&[&args[..], &[out.to_str().unwrap()]].concat());
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(
        format!("{stdout}{stderr}").contains("Parquet recordings"),
        "{stdout}{stderr}"
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let mut read = 0;
    for c in s["controllers"].as_array().unwrap() {
        let csv = out.join(c["recording"].as_str().unwrap());
        let said = read_parquet(&csv.with_extension("parquet"));
        let get = |k: &str| {
            said.lines()
                .find_map(|l| l.strip_prefix(&format!("{k} ")))
                .unwrap_or_else(|| panic!("no `{k}` in: {said}"))
                .to_string()
        };
        assert_eq!(get("differences"), "none", "{said}");
        assert_eq!(get("columns_equal"), "True");
        assert_eq!(get("parquet_rows"), "600");
        assert_eq!(get("csv_rows"), "600");
        let dtypes = get("dtypes");
        for typed in [
            "t_s=Float64",
            "seq=UInt64",
            "u_steps=Int64",
            "y_cm=Float64",
            "health=String",
        ] {
            assert!(dtypes.contains(typed), "{typed} not in {dtypes}");
        }
        assert_eq!(get("meta.unit.y_cm"), "cm");
        assert_eq!(get("meta.unit.t_s"), "s");
        assert_eq!(get("meta.scenario"), s["scenario"].as_str().unwrap());
        assert_eq!(get("meta.controller"), c["name"].as_str().unwrap());
        assert_eq!(get("meta.end.rows"), "600");
        assert_eq!(get("meta.end.digest"), c["digest"].as_str().unwrap());
        read += 1;
    }
    // the instrument: every controller's file was read
    assert!(read >= 2, "{read}");
    assert!(
        !std::fs::read_dir(&out).unwrap().any(|e| e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".tmp")),
        "no temporary file is left"
    );
}

/// `check --parquet` writes, in each scenario's folder, a Parquet copy of every controller's
/// recording that polars reads as that CSV; `check` without the flag writes none.
#[test]
fn check_parquet_writes_each_scenarios_recordings_as_parquet_and_check_alone_writes_none() {
    if without_polars() {
        return;
    }
    let dir = tmp("check-parquet");
    let scenario = repo().join("scenarios/paper-flood.toml");
    let parquets_in = |out: &std::path::Path| -> Vec<std::path::PathBuf> {
        let mut p: Vec<_> = std::fs::read_dir(out.join("paper-flood"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "parquet"))
            .collect();
        p.sort();
        p
    };
    for (flag, out) in [(true, dir.join("with")), (false, dir.join("without"))] {
        let mut args = vec![
            "check",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if flag {
            args.push("--parquet");
        }
        let (code, stdout, stderr) = tidebench_outside(&args);
        assert_eq!(code, 0, "{stdout}{stderr}");
        let csvs = std::fs::read_dir(out.join("paper-flood"))
            .unwrap()
            .filter(|e| {
                let n = e.as_ref().unwrap().file_name();
                let n = n.to_string_lossy();
                n.starts_with("recording-") && n.ends_with(".csv")
            })
            .count();
        // the instrument: the scenario's folder holds its recordings
        assert!(csvs >= 2, "{csvs} recordings in {}", out.display());
        let parquets = parquets_in(&out);
        match flag {
            false => assert!(parquets.is_empty(), "{parquets:?}"),
            true => {
                assert_eq!(parquets.len(), csvs, "{parquets:?}");
                for p in &parquets {
                    let said = read_parquet(p);
                    assert!(said.contains("differences none"), "{said}");
                    assert!(said.contains("meta.scenario paper-flood"), "{said}");
                }
            }
        }
    }
}

/// What examples/python/read_recording_parquet.py says of `parquet` (it exits 0: no difference).
fn read_parquet(parquet: &std::path::Path) -> String {
    let o = std::process::Command::new("python3")
        .arg(repo().join("examples/python/read_recording_parquet.py"))
        .arg(parquet)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{}: {said}{}",
        parquet.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    said
}
