//! One test per class of malformed model: each must be rejected with a `ModelError` whose
//! Display names the origin, the line and column, the field, and what was expected.

use crate::common::NOMINAL;
use plant_emulator::{load_model, parse_model, ModelErrorKind as K};

/// The nominal text with the first occurrence of `from` replaced.
fn variant(from: &str, to: &str) -> String {
    assert!(
        NOMINAL.contains(from),
        "fixture text `{from}` not in the model"
    );
    NOMINAL.replacen(from, to, 1)
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .expect("needle")
}

fn reject(text: &str, kind: K) -> String {
    let e = parse_model(text, "models/bad.toml").expect_err("must be rejected");
    assert_eq!(e.kind(), kind, "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with("models/bad.toml"), "{shown}");
    shown
}

#[test]
fn nominal_model_builds() {
    let p = parse_model(NOMINAL, "padova").expect("nominal model");
    assert_eq!(p.name(), "padova-flume");
    assert_eq!(p.steps_per_mm(), 20000.0);
}

#[test]
fn negative_area_names_line_column_field_and_value() {
    let text = variant("area_m2 = 2.0 ", "area_m2 = -2.0");
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "area_m2 = -2.0");
    assert_eq!(
        shown,
        format!("models/bad.toml:{line}:11: field `area_m2`: expected a positive area in m^2, found -2.0")
    );
}

#[test]
fn zero_area_is_rejected() {
    let shown = reject(&variant("area_m2 = 0.05", "area_m2 = 0.0"), K::InvalidValue);
    assert!(shown.contains("field `area_m2`"), "{shown}");
}

#[test]
fn wrong_type_names_the_field() {
    let text = variant("width_m = 0.5", "width_m = \"wide\"");
    let shown = reject(&text, K::WrongType);
    let line = line_of(&text, "width_m = \"wide\"");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:")),
        "{shown}"
    );
    assert!(
        shown.contains("field `width_m`") && shown.contains("expected"),
        "{shown}"
    );
}

#[test]
fn unknown_field_is_rejected() {
    let text = variant("laminar_head_m = 1e-5", "laminar_head_m = 1e-5\ncolour = 3");
    let shown = reject(&text, K::UnknownField);
    assert!(
        shown.contains(&format!(":{}:", line_of(&text, "colour"))),
        "{shown}"
    );
    assert!(shown.contains("field `colour`"), "{shown}");
}

#[test]
fn missing_unit_suffix_is_named() {
    let text = variant("area_m2 = 25.6", "area = 25.6");
    let shown = reject(&text, K::MissingUnit);
    assert!(
        shown.contains(&format!(":{}:", line_of(&text, "area = 25.6"))),
        "{shown}"
    );
    assert!(
        shown.contains("field `area`") && shown.contains("`area_m2`"),
        "{shown}"
    );
}

#[test]
fn missing_field_is_rejected() {
    let shown = reject(&variant("flow_m3_s = 0.006", ""), K::MissingField);
    assert!(shown.contains("field `flow_m3_s`"), "{shown}");
}

#[test]
fn unknown_component_kind_is_rejected() {
    let text = format!("{NOMINAL}\n[[valve]]\nname = \"v\"\n");
    let shown = reject(&text, K::UnknownKind);
    assert!(
        shown.contains("field `valve`") && shown.contains("component kind"),
        "{shown}"
    );
    assert!(
        shown.contains(&format!(":{}:", line_of(&text, "[[valve]]"))),
        "{shown}"
    );
}

#[test]
fn connection_to_undefined_name_is_rejected() {
    let text = variant("to = \"lagoon\"", "to = \"lagon\"");
    let shown = reject(&text, K::UndefinedName);
    let line = line_of(&text, "\"lagon\"");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:6: field `to`")),
        "{shown}"
    );
}

#[test]
fn duplicate_names_are_rejected() {
    let text = variant("name = \"lagoon\"", "name = \"sea\"");
    let shown = reject(&text, K::DuplicateName);
    assert!(
        shown.contains(&format!(":{}:", line_of(&text, "# Vc2"))),
        "{shown}"
    );
}

#[test]
fn weir_without_drive_is_rejected() {
    let cut = NOMINAL.find("[drive]").expect("drive table");
    let text = NOMINAL.get(..cut).expect("prefix").to_string();
    let shown = reject(&text, K::MissingComponent);
    assert!(shown.contains("field `drive`"), "{shown}");
}

#[test]
fn syntax_error_is_located() {
    let text = variant("ratio = 25.0", "ratio = = 25.0");
    let shown = reject(&text, K::Syntax);
    assert!(
        shown.contains(&format!(":{}:", line_of(&text, "ratio = ="))),
        "{shown}"
    );
}

#[test]
fn bad_fidelity_name_is_rejected() {
    reject(
        &variant("fidelity = \"reduced\"", "fidelity = \"medium\""),
        K::InvalidValue,
    );
}

#[test]
fn travel_that_is_not_whole_steps_is_rejected() {
    reject(
        &variant("max_travel_mm = 100.0", "max_travel_mm = 100.00001"),
        K::InvalidValue,
    );
}

#[test]
fn missing_file_names_the_path() {
    let e = load_model(std::path::Path::new("models/does-not-exist.toml")).expect_err("no file");
    assert_eq!(e.kind(), K::Io);
    assert!(
        e.to_string().starts_with("models/does-not-exist.toml"),
        "{e}"
    );
}

#[test]
fn scaling_an_unknown_parameter_is_rejected() {
    let p = parse_model(NOMINAL, "nominal").expect("nominal");
    assert_eq!(
        p.with_scaled_parameter("nope", "area_m2", 1.0)
            .unwrap_err()
            .kind(),
        K::UnknownParameter
    );
    assert_eq!(
        p.with_scaled_parameter("inlet", "width_m", 1.0)
            .unwrap_err()
            .kind(),
        K::UnknownParameter
    );
    assert_eq!(
        p.with_scaled_parameter("inlet", "area_m2", -1.0)
            .unwrap_err()
            .kind(),
        K::InvalidValue
    );
    assert!(p
        .with_scaled_parameter("weir", "discharge_coefficient", 0.9)
        .is_ok());
    assert!(p.with_scaled_parameter("pump", "flow_m3_s", 1.05).is_ok());
}

/// Bug (found by the hostile-model proptest in CI): `microsteps_per_step = 16000000000000` was a
/// valid whole number, and building the full-fidelity drive tried to allocate its electrical
/// cycle table, 64 TB, and aborted. Now refused with the limit.
#[test]
fn a_huge_microstep_division_is_refused_not_allocated() {
    let text = variant(
        "microsteps_per_step = 16 ",
        "microsteps_per_step = 16000000000000 ",
    );
    let shown = reject(&text, K::InvalidValue);
    assert!(
        shown.contains("microsteps_per_step") && shown.contains("4096"),
        "{shown}"
    );
    let ok = variant("microsteps_per_step = 16 ", "microsteps_per_step = 4096 ");
    assert!(parse_model(&ok, "models/ok.toml").is_ok());
}

#[test]
fn the_nominal_model_marks_its_uncertain_fields_with_bounds_around_their_values() {
    let p = parse_model(NOMINAL, "padova").expect("nominal model");
    let marks = p.uncertain();
    for path in [
        "weir.weir.discharge_coefficient",
        "orifice.inlet.area_m2",
        "pump.pump.flow_m3_s",
        "drive.pulse_generator.max_rate_steps_per_s",
        "drive.pulse_generator.acceleration_steps_per_s2",
        "probe.probe_inlet.offset_cm",
        "probe.probe_sea.offset_cm",
        "potentiometer.weir_pot.offset_mm",
    ] {
        let m = marks
            .iter()
            .find(|m| m.path == path)
            .unwrap_or_else(|| panic!("{path} not marked"));
        assert!(
            m.low < m.value && m.value < m.high || m.low <= m.value && m.value <= m.high,
            "{m:?}"
        );
        assert_eq!(m.line, line_of(NOMINAL, &format!("\"{path}\"")), "{m:?}");
    }
    assert_eq!(
        marks
            .iter()
            .find(|m| m.path == "weir.weir.discharge_coefficient")
            .unwrap()
            .value,
        0.42
    );
}

#[test]
fn an_uncertain_mark_on_a_field_that_does_not_exist_names_its_line_and_path() {
    let text = variant("\"orifice.inlet.area_m2\"", "\"orifice.inlet.aera_m2\"");
    let shown = reject(&text, K::UnknownParameter);
    let line = line_of(&text, "\"orifice.inlet.aera_m2\"");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:")),
        "{shown}"
    );
    assert!(
        shown.contains("uncertain.\"orifice.inlet.aera_m2\""),
        "{shown}"
    );
    // a component name that does not exist is the same error
    let text = variant("\"orifice.inlet.area_m2\"", "\"orifice.outlet.area_m2\"");
    reject(&text, K::UnknownParameter);
}

#[test]
fn uncertain_bounds_that_exclude_the_files_value_are_refused() {
    let text = variant("= [0.30, 0.60]", "= [0.50, 0.60]");
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "= [0.50, 0.60]");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:")),
        "{shown}"
    );
    assert!(shown.contains("contain the file's value 0.42"), "{shown}");
}

#[test]
fn uncertain_bounds_that_are_not_an_ordered_finite_pair_are_refused() {
    for bad in ["= [0.60, 0.30]", "= [0.30, nan]", "= [0.30]", "= \"wide\""] {
        let text = variant("= [0.30, 0.60]", bad);
        let e = parse_model(&text, "models/bad.toml").expect_err(bad);
        assert!(
            matches!(e.kind(), K::InvalidValue | K::WrongType),
            "{bad}: {e}"
        );
        assert!(
            e.to_string().contains("discharge_coefficient"),
            "{bad}: {e}"
        );
    }
}

/// Bug (issue 13): `max_substep_s`, `motor_substep_s` or `tick_s` of 1e-300 validated (each is
/// positive), and the first step asked for 10^302 sub-steps: a run that ground on with no
/// output. Each is now refused at load, at its own line, naming the field and the cap; a step
/// just inside the cap still builds.
#[test]
fn a_sub_step_or_tick_of_1e_300_s_is_refused_at_load_naming_its_line_and_the_cap() {
    for (from, to) in [
        ("max_substep_s = 0.01 ", "max_substep_s = 1e-300 "),
        ("motor_substep_s = 5e-5 ", "motor_substep_s = 1e-300 "),
        ("tick_s = 0.001 ", "tick_s = 1e-300 "),
    ] {
        let text = variant(from, to);
        let shown = reject(&text, K::InvalidValue);
        let field = from.split(' ').next().unwrap();
        let line = line_of(&text, to.trim());
        assert!(
            shown.starts_with(&format!("models/bad.toml:{line}:")),
            "{shown}"
        );
        assert!(
            shown.contains(&format!("field `{field}`")) && shown.contains("1e7 sub-steps"),
            "{shown}"
        );
        // 60 s / 7e-6 s is 8.6e6 sub-steps: inside the cap.
        let ok = variant(from, &format!("{field} = 7e-6 "));
        assert!(parse_model(&ok, "models/ok.toml").is_ok(), "{field} = 7e-6");
    }
    assert_eq!(plant_emulator::bounds::MAX_SUBSTEPS_PER_STEP, 1e7);
}

/// A longest step of 1e308 s makes the default sub-steps too many as well: the error stands at
/// `max_dt_s`, the value that asks for them.
#[test]
fn a_longest_step_of_1e308_s_is_refused_at_max_dt_s() {
    let text =
        variant("max_dt_s = 60.0 ", "max_dt_s = 1e308 ").replacen("max_substep_s = 0.01 ", "", 1);
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "max_dt_s = 1e308");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:")) && shown.contains("`max_dt_s`"),
        "{shown}"
    );
}

/// A sensor delay longer than its preallocated history (2^20 - 2 sub-steps) was accepted and
/// silently shortened (the oldest entry dropped); `delay_s = 1e308` is now refused, in the
/// model file and through `with_sensor_delay` and scaling, and 10 000 s (inside at 0.01 s)
/// still builds.
#[test]
fn a_sensor_delay_longer_than_its_history_holds_is_refused() {
    let with_delay = |d: &str| {
        variant(
            "resolution_mm = 0.05",
            &format!("resolution_mm = 0.05\ndelay_s = {d}"),
        )
    };
    let text = with_delay("1e308");
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "delay_s = 1e308");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:")) && shown.contains("`delay_s`"),
        "{shown}"
    );
    assert!(parse_model(&with_delay("10000.0"), "models/ok.toml").is_ok());
    let p = parse_model(NOMINAL, "nominal").unwrap();
    let max = plant_emulator::bounds::max_delay_s(0.01);
    assert!((max - 10485.74).abs() < 1e-6, "{max}");
    assert_eq!(
        p.with_sensor_delay("probe_inlet", 1e308)
            .unwrap_err()
            .kind(),
        K::InvalidValue
    );
    assert!(p.with_sensor_delay("probe_inlet", max).is_ok());
    let delayed = p.with_sensor_delay("probe_inlet", 1.0).unwrap();
    assert_eq!(
        delayed
            .with_scaled_parameter("probe_inlet", "delay_s", 1e300)
            .unwrap_err()
            .kind(),
        K::InvalidValue
    );
}

/// A volume that starts above its own wall (`initial_level_m` over `max_level_m`) was built and
/// reported out of range at its first step; now refused at load, and by scaling.
#[test]
fn an_initial_level_above_the_volumes_maximum_is_refused() {
    let text = variant(
        "max_level_m = 0.6 ",
        "max_level_m = 0.6\ninitial_level_m = 0.7 ",
    );
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "initial_level_m = 0.7");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:"))
            && shown.contains("`initial_level_m`")
            && shown.contains("max_level_m"),
        "{shown}"
    );
    let ok = variant(
        "max_level_m = 0.6 ",
        "max_level_m = 0.6\ninitial_level_m = 0.3 ",
    );
    let p = parse_model(&ok, "models/ok.toml").unwrap();
    let volume = "sea"; // the first [[volume]], whose max_level_m the variant follows
    assert!(p
        .with_scaled_parameter(volume, "initial_level_m", 1.5)
        .is_ok());
    assert_eq!(
        p.with_scaled_parameter(volume, "initial_level_m", 3.0)
            .unwrap_err()
            .kind(),
        K::InvalidValue
    );
}

/// The other end: a sub-step or tick of 1e308 s (longer than the longest step, `max_dt_s`)
/// validated; a tick that long never let the pulse generator plan again. Refused, naming it.
#[test]
fn a_sub_step_or_tick_longer_than_the_longest_step_is_refused() {
    for (from, to) in [
        ("max_substep_s = 0.01 ", "max_substep_s = 1e308 "),
        ("motor_substep_s = 5e-5 ", "motor_substep_s = 1e308 "),
        ("tick_s = 0.001 ", "tick_s = 1e308 "),
    ] {
        let text = variant(from, to);
        let shown = reject(&text, K::InvalidValue);
        let field = from.split(' ').next().unwrap();
        let line = line_of(&text, to.trim());
        assert!(
            shown.starts_with(&format!("models/bad.toml:{line}:"))
                && shown.contains(&format!("field `{field}`"))
                && shown.contains("at most max_dt_s = 60 s"),
            "{shown}"
        );
    }
}

/// `max_travel_mm = 1e-300` is above `min_travel_mm = 0` in mm, but both ends round to step 0:
/// a drive with no travel validated. Refused at `max_travel_mm`.
#[test]
fn an_end_stop_range_of_no_whole_step_is_refused() {
    let from = NOMINAL
        .lines()
        .find(|l| l.starts_with("max_travel_mm"))
        .unwrap();
    let text = NOMINAL.replacen(from, "max_travel_mm = 1e-300", 1);
    let shown = reject(&text, K::InvalidValue);
    let line = line_of(&text, "max_travel_mm = 1e-300");
    assert!(
        shown.starts_with(&format!("models/bad.toml:{line}:"))
            && shown.contains("at least one step above min_travel_mm"),
        "{shown}"
    );
}
