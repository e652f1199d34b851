//! Issue 13 item 7, damaged recordings under `tidebench diagnose`: a non-numeric cell, a ragged
//! row and an absurd reading (1e308) are refused with exit 2 naming file, line and column, or
//! counted as gaps with `--gaps-allowed` (and then the recalibration's intervals are those of
//! the undamaged file); the documented gap markers (an empty cell, `nan`) stay gaps; a UTF-8
//! byte-order mark is skipped; a port mapped twice is named as a duplicate.

use crate::common::{pi_scenario, repo, tidebench, tmp};
use std::path::{Path, PathBuf};

const MAP: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

/// A finished 300 s run of the PI alone; returns its recording (3000 rows).
fn recording(dir: &Path) -> PathBuf {
    let sc = pi_scenario(dir, 300.0);
    let out = dir.join("out");
    let (code, _, err) = tidebench(&["run", sc.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(matches!(code, 0 | 1), "{err}");
    out.join("recording-pi-table-3.csv")
}

fn diagnose(rec: &Path, out: &Path, extra: &[&str]) -> (i32, String, String) {
    let model = repo().join("models/padova-flume.toml");
    let args = [
        "diagnose",
        "--model",
        model.to_str().unwrap(),
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        MAP,
        "--out",
        out.to_str().unwrap(),
    ];
    tidebench(&[&args[..], extra].concat())
}

/// The discharge coefficient's 95 % interval from the terminal summary's recalibrated line,
/// `weir.weir.discharge_coefficient  4.2e-1 -> 4.19e-1 [4.09e-1, 4.30e-1] -`.
fn cq_interval(stdout: &str) -> (f64, f64) {
    let l = stdout
        .lines()
        .find(|l| {
            l.trim_start()
                .starts_with("weir.weir.discharge_coefficient")
        })
        .unwrap_or_else(|| panic!("no Cq line in {stdout}"));
    let inside = &l[l.find('[').unwrap() + 1..l.find(']').unwrap()];
    let (a, b) = inside.split_once(',').unwrap();
    (a.trim().parse().unwrap(), b.trim().parse().unwrap())
}

/// `text` with cell `col` of 1-based line `line` replaced by `v` (None: the row loses its
/// last cell, a ragged row).
fn damage(text: &str, line: usize, col: usize, v: Option<&str>) -> String {
    text.split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| {
            if i + 1 != line {
                return l.to_string();
            }
            let mut c: Vec<&str> = l.trim_end().split(',').collect();
            match v {
                Some(v) => c[col] = v,
                None => {
                    c.pop();
                }
            }
            format!("{}\n", c.join(","))
        })
        .collect()
}

/// The index of column `name` in the CSV text's header.
fn column(csv: &str, name: &str) -> usize {
    let header = csv.lines().next().unwrap();
    header.split(',').position(|h| h == name).unwrap()
}

#[test]
fn damaged_rows_are_refused_with_exit_2_naming_file_line_and_column_and_are_gaps_only_with_gaps_allowed(
) {
    let dir = tmp("diagnose-damaged");
    let rec = recording(&dir);
    let good = std::fs::read_to_string(&rec).unwrap();
    let col = column(&good, "probe_inlet_cm");
    let width = good.lines().next().unwrap().split(',').count();
    // The instrument: the undamaged recording is consistent, with a narrow Cq interval.
    let (code, stdout, err) = diagnose(&rec, &dir.join("d-good"), &[]);
    assert_eq!(code, 0, "{stdout}{err}");
    let (lo, hi) = cq_interval(&stdout);
    assert!(hi - lo < 0.05, "[{lo}, {hi}]");
    assert!(!stdout.contains("counted as gaps"), "{stdout}");

    let bad = dir.join("bad.csv");
    let shown = bad.display().to_string();
    let cases = [
        (
            damage(&good, 1001, col, Some("abc")),
            format!("recording {shown} line 1001: column `probe_inlet_cm` (port `probe_inlet`): `abc` is not a number"),
        ),
        (
            damage(&good, 1500, col, None),
            format!("recording {shown} line 1500: {} cells, the header has {width}", width - 1),
        ),
        (
            damage(&good, 2000, col, Some("1e308")),
            format!("recording {shown} line 2000: column `probe_inlet_cm` (port `probe_inlet`): 1e308 cm is absurd for this channel"),
        ),
    ];
    for (text, expected) in &cases {
        std::fs::write(&bad, text).unwrap();
        let (code, stdout, err) = diagnose(&bad, &dir.join("d-bad"), &[]);
        assert_eq!(code, 2, "{expected}: {stdout}{err}");
        assert!(
            err.contains(expected.as_str()),
            "expected `{expected}` in: {err}"
        );
    }
    // All three in one file, with --gaps-allowed: three gaps, counted and named, and the
    // interval is the undamaged file's (before: 1e308 made the fit fail or its interval span
    // the parameter's range).
    let all = damage(
        &damage(&damage(&good, 1001, col, Some("abc")), 1500, col, None),
        2000,
        col,
        Some("1e308"),
    );
    std::fs::write(&bad, all).unwrap();
    let (code, stdout, err) = diagnose(&bad, &dir.join("d-gaps"), &["--gaps-allowed"]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(
        stdout.contains("3 of 3000 rows counted as gaps because damaged (--gaps-allowed): 1 not a number, 1 ragged, 1 absurd"),
        "{stdout}"
    );
    let (glo, ghi) = cq_interval(&stdout);
    assert!(
        (ghi - glo) < 1.2 * (hi - lo) && glo < hi && ghi > lo,
        "[{glo}, {ghi}] against the undamaged [{lo}, {hi}]"
    );
}

#[test]
fn a_byte_order_mark_is_skipped_and_empty_or_nan_cells_stay_gaps_without_the_flag() {
    let dir = tmp("diagnose-bom");
    let rec = recording(&dir);
    let good = std::fs::read_to_string(&rec).unwrap();
    let col = column(&good, "probe_sea_cm");
    let text = format!(
        "\u{feff}{}",
        damage(&damage(&good, 700, col, Some("")), 1700, col, Some("nan"))
    );
    let bom = dir.join("bom.csv");
    std::fs::write(&bom, text).unwrap();
    let (code, stdout, err) = diagnose(&bom, &dir.join("d"), &[]);
    assert_eq!(code, 0, "{stdout}{err}");
    assert!(!stdout.contains("counted as gaps"), "{stdout}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("d/report.json")).unwrap()).unwrap();
    let rows = &report["recording_rows"][0];
    assert_eq!(rows["gap_empty_or_non_finite"], 2, "{rows}");
    assert_eq!(rows["samples"], 2998, "{rows}");
}

#[test]
fn a_port_mapped_twice_is_named_as_a_duplicate_with_exit_2() {
    let dir = tmp("diagnose-dup");
    let rec = dir.join("r.csv");
    std::fs::write(&rec, "t_s,u_steps,probe_inlet_cm\n0,1,33.5\n").unwrap();
    let model = repo().join("models/padova-flume.toml");
    let (code, _, err) = tidebench(&[
        "diagnose",
        "--model",
        model.to_str().unwrap(),
        "--recording",
        rec.to_str().unwrap(),
        "--columns",
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],probe_inlet=probe_inlet_cm[mm]",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("port `probe_inlet` is mapped twice: `probe_inlet=probe_inlet_cm[cm]` and `probe_inlet=probe_inlet_cm[mm]`"),
        "{err}"
    );
}
