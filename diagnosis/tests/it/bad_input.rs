//! Bad input gets a clear error naming the problem; nothing panics.
use diagnosis::{diagnose, DiagnoseError, Request};
use std::path::PathBuf;

/// `body` written to a file `name` in a fresh scratch folder of its own.
fn tmp(name: &str, body: &str) -> PathBuf {
    let p = testkit::tmp(&format!("diag-bad-{name}")).join(name);
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn column_not_in_recording_is_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=volts[V],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Columns(_)) && e.to_string().contains("volts"),
        "{e}"
    );
}

#[test]
fn unknown_unit_is_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[furlong],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Unit { .. }) && e.to_string().contains("furlong"),
        "{e}"
    );
}

#[test]
fn backwards_time_names_the_line() {
    let mut body = String::from("t,qm,vir\n");
    for k in 0..100 {
        let t = if k == 50 { 0.01 } else { k as f64 * 1e-3 };
        body.push_str(&format!("{t},{},{}\n", k as f64 * 1e-5, 1.0));
    }
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        tmp("time.csv", &body),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(e.to_string().contains("line 52"), "{e}");
}

#[test]
fn model_that_cannot_be_simulated_is_named() {
    let good = std::fs::read_to_string(testkit::repo().join("models/cascaded-tanks.toml")).unwrap();
    let text = good.replacen("area_m2 = 1.8e-5 ", "area_m2 = nan ", 1);
    assert_ne!(text, good, "fixture");
    let line = text
        .lines()
        .position(|l| l.starts_with("area_m2 = nan"))
        .unwrap()
        + 1;
    let m = tmp("model.toml", &text);
    let mut req = Request::new(
        m,
        testkit::repo().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.sample_time_s = Some(4.0);
    let e = diagnose(&req).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains(&format!(":{line}:")) && shown.contains("field `area_m2`"),
        "{e}"
    );
    let m = tmp("model2.toml", "[model]\nfamily = \"steam-engine\"\n");
    let e = diagnose(&Request::new(
        m,
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s]",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("steam-engine"), "{e}");
}

#[test]
fn missing_port_and_missing_file_are_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[V]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(e.to_string().contains("`q"), "{e}");
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/nope.csv"),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    assert!(matches!(
        diagnose(&req).unwrap_err(),
        DiagnoseError::Io { .. }
    ));
}

/// A Saint-Venant model file (`[sea] model = "saint-venant"`) is refused with a message, not
/// diagnosed silently with the two-volume equations of the flume family.
#[test]
fn a_saint_venant_model_is_refused_not_diagnosed_as_two_volumes() {
    let mut body = String::from("t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm\n");
    for k in 0..200 {
        body.push_str(&format!("{},1000000,33.5,50.0,33.5\n", k as f64 * 0.1));
    }
    let req = Request::new(
        testkit::repo().join("models/padova-flume-sv.toml"),
        tmp("sv.csv", &body),
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Model { .. }) && e.to_string().contains("saint-venant"),
        "{e}"
    );
}

/// `l` (a CSV line) with its cell `col` set to `v`, or its last cell dropped (None).
fn with_cell(l: &str, col: usize, v: Option<&str>) -> String {
    let mut c: Vec<&str> = l.trim_end().split(',').collect();
    match v {
        Some(v) => c[col] = v,
        None => c.truncate(2),
    }
    format!("{}\n", c.join(","))
}

/// The EMPS estimation record (header `t,qm,qg,vir`) with the lines in `edits` (1-based,
/// cell of `qm` set, or None: the row cut to 2 cells).
fn emps_text(edits: &[(usize, Option<&str>)]) -> String {
    let text = std::fs::read_to_string(testkit::repo().join("data/emps/DATA_EMPS.csv")).unwrap();
    text.split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| match edits.iter().find(|(n, _)| *n == i + 1) {
            Some((_, v)) => with_cell(l, 1, *v),
            None => l.to_string(),
        })
        .collect()
}

/// A text cell, a ragged row and an absurd reading in the real EMPS record are refused before
/// any fit, naming the file, the line and the column.
#[test]
fn a_text_cell_a_ragged_row_or_an_absurd_reading_in_a_real_record_is_refused_naming_line_and_column(
) {
    let cases = [
        (
            "text.csv",
            (5000, Some("abc")),
            "line 5000: column `qm` (port `q`): `abc` is not a number",
        ),
        (
            "ragged.csv",
            (6000, None),
            "line 6000: 2 cells, the header has 4",
        ),
        (
            "absurd.csv",
            (7000, Some("1e308")),
            "line 7000: column `qm` (port `q`): 1e308 m is absurd for this channel",
        ),
    ];
    for (name, edit, expected) in cases {
        let p = tmp(name, &emps_text(&[edit]));
        let req = Request::new(
            testkit::repo().join("models/emps-force.toml"),
            p.clone(),
            "t=t[s],u=vir[V],q=qm[m]",
        );
        let e = diagnose(&req).unwrap_err();
        assert!(
            matches!(e, DiagnoseError::Recording { .. })
                && e.to_string()
                    .starts_with(&format!("recording {} {expected}", p.display())),
            "{name}: {e}"
        );
    }
}

/// The real EMPS record read with a byte-order mark before its header gives the same table
/// as without; with damaged rows and `gaps_allowed` the rows are gaps, counted by kind.
#[test]
fn a_byte_order_mark_is_skipped_and_gaps_allowed_counts_damaged_rows_by_kind() {
    use diagnosis::recording::{parse_mapping, read_csv, ReadOptions, TIME_UNITS};
    let text = std::fs::read_to_string(testkit::repo().join("data/emps/DATA_EMPS.csv")).unwrap();
    let map = parse_mapping("t=t[s],u=vir[V],q=qm[m]").unwrap();
    let units: [&[(&str, f64)]; 3] = [TIME_UNITS, &[("V", 1.0)], &[("m", 1.0)]];
    let strict = ReadOptions::default();
    let plain = read_csv(&text, "emps", &map, &units, strict).unwrap();
    let bom = read_csv(&format!("\u{feff}{text}"), "emps", &map, &units, strict).unwrap();
    assert_eq!(plain.columns, bom.columns);
    assert_eq!(plain.rows.samples, 24841);
    let damaged = emps_text(&[(5000, Some("abc")), (6000, None), (7000, Some("1e308"))]);
    let allowed = ReadOptions { gaps_allowed: true };
    let t = read_csv(&damaged, "emps", &map, &units, allowed).unwrap();
    let r = t.rows;
    assert_eq!(
        (r.gap_non_numeric, r.gap_ragged, r.gap_absurd),
        (1, 1, 1),
        "{r:?}"
    );
    assert_eq!(r.samples, 24841 - 3);
    assert_eq!(t.segment_starts.len(), 4, "each gap starts a segment");
}

#[test]
fn a_port_mapped_twice_is_named_as_a_duplicate_not_a_missing_port() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[V],q=qm[m],q=qg[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Columns(_))
            && e.to_string()
                .contains("port `q` is mapped twice: `q=qm[m]` and `q=qg[m]`"),
        "{e}"
    );
}
