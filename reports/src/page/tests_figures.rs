//! The run page's figures on a synthetic run of three controllers: the reference on top, one
//! colour per controller everywhere, the command with its saturation and F-hat, small files.

use super::*;
use crate::chart::style;
use crate::columns::Columns;

const HEADER: &str = "t_s,yr_cm,y_cm,e_cm,u_steps,saturated,f_hat_cm_per_s,true_crest_travel_mm";

/// A recording of `rows` periods of 0.1 s whose error is `amp` times a sine.
fn recording(rows: usize, amp: f64, saturated_every: usize) -> Columns {
    let mut text = String::from(HEADER);
    for k in 0..rows {
        let t = k as f64 * 0.1;
        let yr = 33.5 + 0.75 * (t / 80.0).sin();
        let e = amp * (t / 7.0).sin();
        let sat = u8::from(saturated_every > 0 && k % saturated_every == 0);
        let u = 1e6 + 3e5 * (t / 80.0).cos();
        text.push_str(&format!(
            "\n{t},{yr},{},{e},{u},{sat},{},{}",
            yr - e,
            -3.0 + e,
            50.0 + e
        ));
    }
    Columns::parse(&text, "synthetic").unwrap()
}

struct Run {
    recs: Vec<Columns>,
    metrics: crate::TrackingMetrics,
}

fn columns() -> ColumnNames {
    ColumnNames {
        t: "t_s".into(),
        reference: "yr_cm".into(),
        measured: "y_cm".into(),
        error: "e_cm".into(),
        command: "u_steps".into(),
        saturated: Some("saturated".into()),
        f_hat: Some("f_hat_cm_per_s".into()),
        true_level: None,
        crest: Some("true_crest_travel_mm".into()),
        inlet_flow: None,
    }
}

const NAMES: [&str; 3] = ["PI", "i-PI rule", "i-PI literal"];
const FILES: [&str; 3] = [
    "recording-pi.csv",
    "recording-rule.csv",
    "recording-literal.csv",
];

/// Writes the page of `run` into a fresh folder; returns the folder.
fn write(run: &Run, tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reports-page-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let controllers = (0..3)
        .map(|i| ControllerView {
            name: NAMES[i],
            recording: FILES[i],
            data: &run.recs[i],
            estimates_f: i > 0,
            metrics: &run.metrics,
            verdict: "pass",
            notes: vec![],
        })
        .collect();
    let view = RunView {
        title: "synthetic",
        subtitle: String::new(),
        columns: columns(),
        inlet_area_m2: None,
        transient_s: 60.0,
        controllers,
        footer_lines: vec![],
        latency: vec![],
    };
    write_run_report(&dir, &view).unwrap();
    dir
}

fn run(rows: usize) -> Run {
    Run {
        recs: vec![
            recording(rows, 0.2, 3),
            recording(rows, 0.03, 0),
            recording(rows, 2.0, 2),
        ],
        metrics: crate::MetricsAccumulator::new(wire::Seconds(60.0)).finish(),
    }
}

fn stroke(i: usize, width: u32) -> String {
    let (r, g, b) = style::of_index(i).rgb;
    format!("stroke=\"#{r:02X}{g:02X}{b:02X}\" stroke-width=\"{width}\"")
}

fn svg(dir: &Path, stem: &str) -> String {
    std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap()
}

#[test]
fn the_reference_is_drawn_after_every_controller_line() {
    let dir = write(&run(3000), "reference");
    let level = svg(&dir, "level");
    let reference = "stroke=\"#000000\" stroke-width=\"2\"";
    let first_reference = level.find(reference).expect("the reference is drawn");
    for (i, name) in NAMES.iter().enumerate() {
        // the 1 px data line (the legend's sample is 2 px and comes last)
        let line = level.rfind(&stroke(i, 1)).expect("the controller is drawn");
        assert!(line < first_reference, "{name} drawn over the reference");
    }
}

#[test]
fn every_controller_has_one_colour_in_every_figure() {
    let dir = write(&run(3000), "colours");
    for stem in ["level", "error", "error-after-transient", "weir"] {
        let text = svg(&dir, stem);
        for (i, name) in NAMES.iter().enumerate() {
            assert!(
                text.contains(&stroke(i, 1)),
                "{stem}: {name} not in its colour"
            );
        }
    }
    for (i, slug) in ["pi", "rule", "literal"].iter().enumerate() {
        let text = svg(&dir, &format!("command-{slug}"));
        assert!(text.contains(&stroke(i, 1)), "command of {}", NAMES[i]);
        for j in (0..3).filter(|j| *j != i) {
            assert!(
                !text.contains(&stroke(j, 1)),
                "command of {} has another's colour",
                NAMES[i]
            );
        }
    }
}

#[test]
fn the_command_figure_shades_the_saturated_periods_and_adds_f_hat_for_the_model_free() {
    let dir = write(&run(3000), "command");
    let (r, g, b) = style::SHADE_RGB;
    let shade = format!("fill=\"#{r:02X}{g:02X}{b:02X}\"");
    let pi = svg(&dir, "command-pi");
    assert!(pi.contains(&shade), "the PI's saturated periods are shaded");
    assert!(!pi.contains("F-hat"), "no F-hat for the PI");
    let rule = svg(&dir, "command-rule");
    assert!(rule.contains("F-hat [cm/s]") && rule.contains("command u [steps]"));
    // the rule i-PI is never limited: its shading has no rectangle of the shade's colour
    // beyond the legend's sample
    assert_eq!(
        rule.matches(&shade).count(),
        2,
        "one legend sample per panel"
    );
}

#[test]
fn the_zoomed_error_leaves_the_controller_a_decade_worse_off_scale_and_says_so() {
    let dir = write(&run(3000), "zoom");
    let zoom = svg(&dir, "error-after-transient");
    assert!(
        zoom.contains("i-PI literal (beyond the axis: max |e| 2.000 cm)"),
        "{zoom:.300}"
    );
    assert!(zoom.contains("PI (max |e| 0.200 cm)"));
}

#[test]
fn a_long_run_gives_small_svgs_and_page() {
    let dir = write(&run(100_000), "long");
    let mut checked = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "png") {
            continue;
        }
        checked += 1;
        let bytes = std::fs::metadata(&p).unwrap().len();
        let limit = if p.ends_with("report.html") {
            800_000
        } else {
            150_000
        };
        assert!(bytes < limit, "{}: {bytes} bytes", p.display());
    }
    assert_eq!(checked, 1 + 4 + 3, "report.html and the SVGs");
}
