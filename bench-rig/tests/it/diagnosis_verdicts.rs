//! The three verdicts, the sensor subsets and the calibration marks, on recordings of the
//! diagnosis's own generator (`bench_rig::conceal::own`: the same equations it fits, so these show
//! the machinery works; the independent suite in bench-rig/tests/concealed_independent.rs shows
//! it on data the fitted equations did not make).
use bench_rig::conceal::own::{generate, suite, Case};
use diagnosis::{diagnose, DiagnoseError, Report, Request};
use std::path::PathBuf;

const ALL: &str = "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn case(name: &str, duration_s: f64) -> Case {
    suite(duration_s)
        .into_iter()
        .find(|c| c.name == name)
        .unwrap()
}

/// Write `csv` to a scratch file and diagnose it against the nominal model with `columns`.
fn run(tag: &str, csv: &str, columns: &str) -> Report {
    let p = std::env::temp_dir().join(format!("diag-verdicts-{tag}-{}.csv", std::process::id()));
    std::fs::write(&p, csv).unwrap();
    let r = diagnose(&Request::new(
        root().join("models/padova-flume.toml"),
        p.clone(),
        columns,
    ));
    let _ = std::fs::remove_file(&p);
    let r = r.unwrap();
    eprintln!("{}", r.terminal_summary());
    r
}

/// The nominal model with `[uncertain]` marking only what `bench_rig::conceal::own` drifts (Cq, Af,
/// Q0), written to a scratch file: that generator's drive and sensor offsets are exactly the
/// model file's, so this is its true description (as in tests/concealed_suite.rs).
fn own_marks_model(tag: &str) -> PathBuf {
    let text = model_text();
    let cut = text.find("[uncertain]").unwrap();
    let keep = [
        "\"weir.weir.discharge_coefficient\"",
        "\"orifice.inlet.area_m2\"",
        "\"pump.pump.flow_m3_s\"",
    ];
    let marks: Vec<&str> = text[cut..]
        .lines()
        .filter(|l| keep.iter().any(|k| l.starts_with(k)))
        .collect();
    let p = std::env::temp_dir().join(format!(
        "diag-verdicts-model-{tag}-{}.toml",
        std::process::id()
    ));
    std::fs::write(
        &p,
        format!("{}[uncertain]\n{}\n", &text[..cut], marks.join("\n")),
    )
    .unwrap();
    p
}

/// As [`run`], against `model`.
fn run_with(tag: &str, csv: &str, columns: &str, model: PathBuf) -> Report {
    let p = std::env::temp_dir().join(format!("diag-verdicts-{tag}-{}.csv", std::process::id()));
    std::fs::write(&p, csv).unwrap();
    let r = diagnose(&Request::new(model, p.clone(), columns));
    let _ = std::fs::remove_file(&p);
    let r = r.unwrap();
    eprintln!("{}", r.terminal_summary());
    r
}

/// Diagnose a short null recording against the model file `text` (written to a scratch
/// file), expecting an error: the file's path and the error.
fn diagnose_on_model(tag: &str, text: &str) -> (PathBuf, DiagnoseError) {
    let model = std::env::temp_dir().join(format!("diag-{tag}-{}.toml", std::process::id()));
    std::fs::write(&model, text).unwrap();
    let csv = std::env::temp_dir().join(format!("diag-{tag}-{}.csv", std::process::id()));
    let rec = generate(&model_text(), &case("none", 60.0)).unwrap();
    std::fs::write(&csv, rec.to_csv()).unwrap();
    let e = diagnose(&Request::new(model.clone(), csv, ALL)).unwrap_err();
    (model, e)
}

fn model_text() -> String {
    std::fs::read_to_string(root().join("models/padova-flume.toml")).unwrap()
}

#[test]
fn a_recording_with_nothing_hidden_is_consistent_and_every_channel_sits_at_its_noise() {
    let csv = generate(&model_text(), &case("none", 720.0))
        .unwrap()
        .to_csv();
    let r = run("none", &csv, ALL);
    assert_eq!(r.verdict.kind(), "consistent", "{:?}", r.verdict);
    assert_eq!(r.channel_fit.len(), 3);
    for f in &r.channel_fit {
        // the generator's noise: 0.01 cm, 0.01 mm, 0.01 cm (plus quantisation)
        assert!((0.7..1.6).contains(&(f.noise_sigma / 0.01)), "{f:?}");
        assert!(f.noise_units < 1.5, "{f:?}");
    }
}

/// Add `amplitude * sin(2 pi t / period)` to column `col` of a generated CSV.
fn with_interference(csv: &str, col: usize, amplitude: f64, period_s: f64) -> String {
    let mut out = String::new();
    for (i, line) in csv.lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let mut v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            v[col] += amplitude * (2.0 * std::f64::consts::PI * v[0] / period_s).sin();
            out.push_str(
                &v.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
            );
        }
        out.push('\n');
    }
    out
}

#[test]
fn an_interference_no_library_effect_has_is_unexplained_and_located_on_its_channel() {
    let clean = generate(&model_text(), &case("none", 720.0))
        .unwrap()
        .to_csv();
    // the instrument first: on the clean recording the sea probe is at its noise
    let before = run("clean", &clean, ALL);
    let sea = |r: &Report| {
        r.channel_fit
            .iter()
            .find(|f| f.channel == "probe_sea")
            .unwrap()
            .noise_units
    };
    assert!(sea(&before) < 1.5, "{}", sea(&before));
    // a 37 s, 0.05 cm (five noise sigmas) interference on the sea probe: no effect of the
    // library is a periodic signal that no flow forces
    let r = run(
        "interference",
        &with_interference(&clean, 4, 0.05, 37.0),
        ALL,
    );
    let diagnosis::Verdict::Unexplained { mismatches, .. } = &r.verdict else {
        panic!("{:?}", r.verdict)
    };
    assert_eq!(mismatches.len(), 1, "{mismatches:?}");
    let m = &mismatches[0];
    assert_eq!(m.channel, "probe_sea");
    assert!(m.noise_units > 2.5, "{m:?}");
    assert!(m.missing_component.contains("sea probe"), "{m:?}");
}

#[test]
fn a_recording_without_the_sea_probe_is_diagnosed_and_says_so() {
    let csv = generate(&model_text(), &case("backlash", 720.0))
        .unwrap()
        .to_csv();
    let r = run_with(
        "no-sea",
        &csv,
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm]",
        own_marks_model("no-sea"),
    );
    let names: Vec<&str> = r.channels.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(names, ["probe_inlet", "weir_pot"]);
    assert!(
        r.unmapped_sensors
            .iter()
            .any(|s| s.starts_with("probe_sea")),
        "{:?}",
        r.unmapped_sensors
    );
    assert!(!r.recalibrated.is_empty());
    assert_eq!(r.verdict.kind(), "named", "{:?}", r.verdict);
    assert!(
        r.ladder[0].added.starts_with("backlash"),
        "{}",
        r.ladder[0].added
    );
    // no effect at the unmapped sensor was offered
    assert!(r
        .ladder
        .iter()
        .all(|x| x.candidates.iter().all(|c| !c.0.contains("probe_sea"))));
}

#[test]
fn a_recording_of_the_inlet_probe_and_the_command_alone_is_diagnosed() {
    let csv = generate(&model_text(), &case("sensor saturation", 720.0))
        .unwrap()
        .to_csv();
    let r = run_with(
        "inlet-only",
        &csv,
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm]",
        own_marks_model("inlet-only"),
    );
    assert_eq!(r.channels.len(), 1);
    assert_eq!(r.unmapped_sensors.len(), 2, "{:?}", r.unmapped_sensors);
    assert!(
        r.ladder
            .first()
            .is_some_and(|x| x.added.starts_with("sensor saturation")),
        "{:?}",
        r.verdict
    );
}

#[test]
fn the_recalibration_reports_every_marked_field_with_its_interval() {
    let csv = generate(&model_text(), &case("none", 480.0))
        .unwrap()
        .to_csv();
    let r = run("marks", &csv, ALL);
    let names: Vec<&str> = r.recalibrated.iter().map(|x| x.name.as_str()).collect();
    for want in [
        "weir.weir.discharge_coefficient",
        "orifice.inlet.area_m2",
        "pump.pump.flow_m3_s",
        "drive.pulse_generator.max_rate_steps_per_s",
        "drive.pulse_generator.ramp_s",
        "probe.probe_inlet.offset_cm",
        "probe.probe_sea.offset_cm",
        "potentiometer.weir_pot.offset_mm",
        "sea_level_initial_m",
    ] {
        assert!(names.contains(&want), "{want} not in {names:?}");
    }
    // the generator drifted Cq by +3 % (case `none`, first of three): the recalibration finds it
    let cq = r
        .recalibrated
        .iter()
        .find(|x| x.name == "weir.weir.discharge_coefficient")
        .unwrap();
    assert!((cq.value / 0.42 - 1.03).abs() < 0.01, "{cq:?}");
    assert!(cq.ci95[0] <= cq.value && cq.value <= cq.ci95[1], "{cq:?}");
    // the improved model file is a model file the emulator loads, with the recalibrated value
    let improved = plant_emulator::parse_model(&r.improved_model_toml, "improved-model.toml")
        .unwrap_or_else(|e| panic!("{e}\n{}", r.improved_model_toml));
    let m = improved
        .uncertain()
        .iter()
        .find(|m| m.path == cq.name)
        .unwrap();
    assert_eq!(m.value, cq.value);
}

#[test]
fn a_mark_the_diagnosis_cannot_recalibrate_names_the_file_line_and_field() {
    let text = model_text().replace(
        "[uncertain]\n",
        "[uncertain]\n\"volume.sea.max_level_m\" = [0.5, 0.7]\n",
    );
    let line = text
        .lines()
        .position(|l| l.contains("max_level_m\" ="))
        .unwrap()
        + 1;
    let (model, e) = diagnose_on_model("bad-mark", &text);
    let shown = e.to_string();
    assert!(matches!(e, DiagnoseError::Model { .. }), "{shown}");
    assert!(
        shown.contains(&format!("{}:{line}", model.display())),
        "{shown}"
    );
    assert!(
        shown.contains("volume.sea.max_level_m") && shown.contains("cannot recalibrate"),
        "{shown}"
    );
}

#[test]
fn a_mapped_channel_the_model_has_no_sensor_for_is_named() {
    let text = model_text().replace("probe_sea", "probe_far");
    let (_, e) = diagnose_on_model("no-sensor", &text);
    let shown = e.to_string();
    assert!(matches!(e, DiagnoseError::Columns(_)), "{shown}");
    assert!(
        shown.contains("probe_sea") && shown.contains("no sensor named"),
        "{shown}"
    );
}
