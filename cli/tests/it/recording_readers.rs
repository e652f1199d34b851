//! A recording is a plain CSV (header and rows, its end record in a sidecar), so pandas and
//! polars read it on their default options, every numeric column as numbers.

use crate::common::{repo, tidebench_outside, tmp};

fn python_has(module: &str) -> bool {
    std::process::Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .status()
        .is_ok_and(|s| s.success())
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
