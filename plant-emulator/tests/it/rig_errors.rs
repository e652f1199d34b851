//! Model files of rigs that do not close (issue 15): a flow to a volume that does not exist, a
//! sensor on nothing, a rig with no measured output, unknown components and units, an input
//! that drives nothing. Each is refused with the file, the line and the field.

use plant_emulator::{parse_model, ModelErrorKind as K};

const DRAINING: &str = include_str!("../../../models/draining-tank.toml");
const TANKS: &str = include_str!("../../../models/cascaded-tanks.toml");

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .expect("needle")
}

/// `text` with `from` replaced, refused with `kind`; the error's Display.
fn refused(text: &str, from: &str, to: &str, kind: K) -> (String, String) {
    assert!(text.contains(from), "fixture `{from}`");
    let bad = text.replacen(from, to, 1);
    let e = parse_model(&bad, "models/rig.toml").expect_err("must be refused");
    assert_eq!(e.kind(), kind, "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with("models/rig.toml"), "{shown}");
    (shown, bad)
}

#[test]
fn a_flow_to_a_volume_that_does_not_exist_names_its_line_and_field() {
    let (shown, bad) = refused(
        DRAINING,
        "to = \"floor_drain\"",
        "to = \"sewer\"",
        K::UndefinedName,
    );
    let line = line_of(&bad, "to = \"sewer\"");
    assert!(
        shown.starts_with(&format!("models/rig.toml:{line}:")),
        "{shown}"
    );
    assert!(
        shown.contains("field `to`") && shown.contains("`sewer`"),
        "{shown}"
    );
}

#[test]
fn a_sensor_on_nothing_names_its_volume_line() {
    let (shown, bad) = refused(
        DRAINING,
        "volume = \"tank\"",
        "volume = \"tnak\"",
        K::UndefinedName,
    );
    let line = line_of(&bad, "volume = \"tnak\"");
    assert!(
        shown.starts_with(&format!("models/rig.toml:{line}:")) && shown.contains("field `volume`"),
        "{shown}"
    );
}

#[test]
fn a_rig_with_no_measured_output_is_refused() {
    let cut = DRAINING.find("[[level_sensor]]").unwrap();
    let end = DRAINING.find("[uncertain]").unwrap();
    let text = format!("{}{}", &DRAINING[..cut], &DRAINING[end..])
        .replace("\"level_sensor.level.offset\" = [3.9, 4.1]", "");
    let e = parse_model(&text, "models/rig.toml").expect_err("no sensor");
    assert_eq!(e.kind(), K::MissingComponent, "{e}");
    assert!(e.to_string().contains("no measured output"), "{e}");
}

#[test]
fn an_unknown_component_kind_names_its_line() {
    let (shown, bad) = refused(DRAINING, "[[drain]]", "[[sluice]]", K::UnknownKind);
    let line = line_of(&bad, "[[sluice]]");
    assert!(
        shown.starts_with(&format!("models/rig.toml:{line}:")) && shown.contains("sluice"),
        "{shown}"
    );
}

#[test]
fn an_unknown_sensor_unit_names_the_units_a_level_sensor_reads_in() {
    let (shown, _) = refused(
        DRAINING,
        "unit = \"mA\"",
        "unit = \"furlongs\"",
        K::InvalidValue,
    );
    assert!(
        shown.contains("field `unit`") && shown.contains("mA") && shown.contains("furlongs"),
        "{shown}"
    );
}

#[test]
fn an_unknown_input_unit_is_refused_at_its_line() {
    let (shown, bad) = refused(TANKS, "unit = \"V\"", "unit = \"psi\"", K::InvalidValue);
    let line = line_of(&bad, "unit = \"psi\"");
    assert!(
        shown.starts_with(&format!("models/rig.toml:{line}:")) && shown.contains("\"L/s\""),
        "{shown}"
    );
}

#[test]
fn a_voltage_pump_without_a_voltage_input_is_refused() {
    let cut = TANKS.find("[input]").unwrap();
    let end = TANKS.find("[[drain]]").unwrap();
    let text = format!("{}{}", &TANKS[..cut], &TANKS[end..]);
    let e = parse_model(&text, "models/rig.toml").expect_err("no input");
    assert_eq!(e.kind(), K::InvalidValue, "{e}");
    assert!(
        e.to_string().contains("unit = \\\"V\\\"") || e.to_string().contains("unit = \"V\""),
        "{e}"
    );
}

#[test]
fn an_input_that_drives_nothing_is_refused() {
    let (shown, _) = refused(
        TANKS,
        "flow_m3_s_per_v = 1.25e-5",
        "flow_m3_s = 1.25e-5",
        K::MissingComponent,
    );
    assert!(shown.contains("drives nothing"), "{shown}");
}

#[test]
fn a_plan_area_table_must_rise_from_level_zero() {
    let (shown, _) = refused(
        DRAINING,
        "[[0.0, 0.05], [0.5, 0.08]]",
        "[[0.1, 0.05], [0.5, 0.08]]",
        K::InvalidValue,
    );
    assert!(
        shown.contains("area_by_level_m_m2") && shown.contains("from level 0"),
        "{shown}"
    );
    let (both, _) = refused(
        DRAINING,
        "area_by_level_m_m2 =",
        "area_m2 = 0.05\narea_by_level_m_m2 =",
        K::InvalidValue,
    );
    assert!(both.contains("not both"), "{both}");
}

#[test]
fn a_pump_with_two_flows_names_the_three_forms() {
    let (shown, _) = refused(
        TANKS,
        "flow_m3_s_per_v = 1.25e-5",
        "flow_m3_s_per_v = 1.25e-5\nflow_m3_s = 1e-5",
        K::MissingField,
    );
    assert!(
        shown.contains("exactly one of flow_m3_s, flow_m3_s_per_v, flow_curve_v_m3_s"),
        "{shown}"
    );
}

#[test]
fn a_rim_that_spills_into_its_own_volume_is_refused() {
    let (shown, _) = refused(
        DRAINING,
        "initial_level_m = 0.45 ",
        "initial_level_m = 0.45\noverflow_level_m = 0.5\noverflow_to = \"tank\" ",
        K::InvalidValue,
    );
    assert!(shown.contains("field `overflow_to`"), "{shown}");
}
