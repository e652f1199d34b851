//! The model file's `[sea]` choice: the Saint-Venant channel inside `Plant::step` in place of the
//! two volumes (src/sea.rs). Bad `[sea]` tables are typed errors; the default is untouched; the
//! channel plant keeps the plant's contracts (exact equilibrium, conservation, health, the pump
//! hook, scaling). Closed-loop comparisons are in bench-rig/tests/saint_venant_loop.rs.

use crate::common::{nominal, NOMINAL, SV};
use plant_emulator::saint_venant::split_cells;
use plant_emulator::{parse_model, Health, ModelErrorKind as K, Plant, Seconds, Steps};

fn sv() -> Plant {
    parse_model(SV, "padova-flume-sv.toml").expect("Saint-Venant model")
}

/// The nominal model with `[sea]` set to `table` (inserted before `[solver]`).
fn with_sea(table: &str) -> String {
    NOMINAL.replacen("[solver]", &format!("[sea]\n{table}\n\n[solver]"), 1)
}

/// The shipped channel model is the nominal one plus its `[sea]` table: the two cannot drift.
#[test]
fn sv_model_file_is_the_nominal_model_plus_a_sea_table() {
    let strip = |t: &str| -> Vec<String> {
        let mut in_sea = false;
        t.lines()
            .filter(|l| !l.starts_with('#'))
            .filter(|l| {
                if l.starts_with('[') {
                    in_sea = l.trim() == "[sea]";
                }
                !in_sea
            })
            .filter(|l| !l.trim().is_empty())
            .map(|l| l.replace("\"padova-flume-sv\"", "\"padova-flume\""))
            .collect()
    };
    assert_eq!(strip(NOMINAL), strip(SV));
    assert!(sv().saint_venant().is_some());
    assert!(nominal().saint_venant().is_none());
}

fn reject(text: &str, kind: K, field: &str) -> String {
    let e = parse_model(text, "models/bad.toml").expect_err("must be rejected");
    assert_eq!(e.kind(), kind, "{e}");
    assert_eq!(e.field(), field, "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with("models/bad.toml"), "{shown}");
    shown
}

#[test]
fn bad_sea_section_is_a_typed_error_not_a_panic() {
    let shown = reject(
        &with_sea("model = \"saint_venant\""),
        K::InvalidValue,
        "sea.model",
    );
    assert!(
        shown.contains("\"two-volume\" or \"saint-venant\"") && shown.contains("saint_venant"),
        "{shown}"
    );
    assert!(
        shown.contains(&format!(
            "models/bad.toml:{}:",
            with_sea("model = \"saint_venant\"")
                .lines()
                .position(|l| l.contains("saint_venant"))
                .expect("line")
                + 1
        )),
        "{shown}"
    );
    for cells in ["0", "2", "-16", "1001", "100000000000"] {
        let shown = reject(
            &with_sea(&format!("model = \"saint-venant\"\ncells = {cells}")),
            K::InvalidValue,
            "sea.cells",
        );
        assert!(shown.contains("3..=1000"), "{shown}");
    }
    reject(
        &with_sea("model = \"saint-venant\"\ncells = \"16\""),
        K::WrongType,
        "cells",
    );
    reject(
        &with_sea("model = \"saint-venant\"\ncells = 16.5"),
        K::WrongType,
        "cells",
    );
    reject(
        &with_sea("model = \"saint-venant\"\ncfl = 0.9"),
        K::InvalidValue,
        "sea.cfl",
    );
    reject(
        &with_sea("model = \"saint-venant\"\nmanning_n_s_m13 = -0.01"),
        K::InvalidValue,
        "sea.manning_n_s_m13",
    );
    reject(
        &with_sea("model = \"saint-venant\"\nmanning = 0.01"),
        K::MissingUnit,
        "manning",
    );
    reject(
        &with_sea("model = \"saint-venant\"\nlength_m = 3.0"),
        K::UnknownField,
        "length_m",
    );
    reject(&with_sea("cells = 16"), K::MissingField, "model");
    reject(
        &with_sea("model = \"two-volume\"\ncells = 16"),
        K::InvalidValue,
        "sea.cells",
    );
    reject(&with_sea("model = 2"), K::WrongType, "model");
    // A plant the channel does not fit: a third volume.
    let three = with_sea("model = \"saint-venant\"").replace(
        "[[orifice]]",
        "[[volume]]\nname = \"extra\"\narea_m2 = 1.0\nmax_level_m = 0.6\n\n[[orifice]]",
    );
    let shown = reject(&three, K::InvalidValue, "sea.model");
    assert!(shown.contains("two volumes"), "{shown}");
    // Areas the 1.6 m sea basin cannot hold (Ac / W beyond it).
    let wide = with_sea("model = \"saint-venant\"").replacen("area_m2 = 2.0 ", "area_m2 = 7.0 ", 1);
    let shown = reject(&wide, K::InvalidValue, "sea.model");
    assert!(shown.contains("must all be positive"), "{shown}");
}

/// `[sea] model = "two-volume"` is the default, bit for bit.
#[test]
fn two_volume_sea_table_is_the_default_bit_for_bit() {
    let a = nominal();
    let b = parse_model(&with_sea("model = \"two-volume\""), "2v.toml").expect("model");
    assert!(b.saint_venant().is_none());
    let (mut sa, hold) = a.equilibrium(33.5, 3).expect("eq");
    let (mut sb, _) = b.equilibrium(33.5, 3).expect("eq");
    for k in 0..600 {
        let u = Steps(hold.0 + if (k / 100) % 2 == 0 { 20_000 } else { -20_000 });
        a.step(&mut sa, u, Seconds(0.1));
        b.step(&mut sb, u, Seconds(0.1));
    }
    assert_eq!(sa.level_m(), sb.level_m());
    assert_eq!(sa.transferred_m3(), sb.transferred_m3());
    assert!(sb.cell_level_m().is_empty());
}

#[test]
fn cells_split_in_proportion_to_section_length_at_least_one_each() {
    let lengths = [0.5, 1.1, 5.3];
    assert_eq!(split_cells(16, lengths).expect("16"), [1, 3, 12]);
    assert_eq!(split_cells(3, lengths).expect("3"), [1, 1, 1]);
    for total in 3..=400 {
        let n = split_cells(total, lengths).expect("split");
        assert_eq!(n.iter().sum::<usize>(), total);
        assert!(n.iter().all(|&k| k >= 1), "{total}: {n:?}");
        // Within one cell of the share once every share is at least one cell (the weir side's
        // from 14 cells on); below, the minimum of one cell may take up to one more elsewhere.
        let slack = if total >= 14 { 1.0 } else { 2.0 };
        for (k, l) in n.iter().zip(lengths) {
            let share = total as f64 * l / 6.9;
            assert!((*k as f64 - share).abs() < slack, "{total}: {n:?}");
        }
    }
    assert!(split_cells(2, lengths).is_err());
    assert!(split_cells(1001, lengths).is_err());
}

/// The equilibrium is an exact steady state of the channel too (all cells level, no flow), and a
/// moving crest conserves water: cells plus reservoir stay at their total to rounding, and what
/// the elements report as transferred is what left and entered the cells.
#[test]
fn channel_plant_holds_its_equilibrium_and_conserves_water() {
    let p = sv();
    let basin = p.saint_venant().expect("channel");
    assert_eq!(basin.cells(), 16);
    let (mut s, hold) = p.equilibrium(33.5, 1).expect("eq");
    let h0 = s.level_m()[1];
    for _ in 0..600 {
        assert_eq!(p.step(&mut s, hold, Seconds(0.1)).health, Health::Ok);
    }
    for h in s.cell_level_m() {
        assert!((h - h0).abs() < 1e-9, "{h} vs {h0}");
    }
    let stored = |s: &plant_emulator::PlantState| {
        basin.volume_m3(s.cells().expect("cells")) + s.reservoir_volume_m3().iter().sum::<f64>()
    };
    let total0 = stored(&s);
    let cells0 = basin.volume_m3(s.cells().expect("cells"));
    let moved0 = s.transferred_m3().to_vec();
    for k in 0..3000 {
        let t = k as f64 * 0.1;
        let u = Steps(hold.0 + (150_000.0 * (t / 60.0 * std::f64::consts::TAU).sin()) as i64);
        assert_eq!(p.step(&mut s, u, Seconds(0.1)).health, Health::Ok);
    }
    let total1 = stored(&s);
    assert!(
        (total1 - total0).abs() < 1e-9 * total0,
        "{total0} -> {total1}"
    );
    // Element order: orifice, weir, pump.
    let d: Vec<f64> = s
        .transferred_m3()
        .iter()
        .zip(&moved0)
        .map(|(a, b)| a - b)
        .collect();
    let cells1 = basin.volume_m3(s.cells().expect("cells"));
    assert!(
        ((cells1 - cells0) - (d[2] - d[1])).abs() < 1e-9,
        "{} vs {}",
        cells1 - cells0,
        d[2] - d[1]
    );
    assert!(d[0].abs() > 1e-4, "the panels must pass water: {d:?}");
}

/// The probes read the cells at their places, and `level_m` is those cells.
#[test]
fn probes_read_the_weir_cell_and_the_inlet_cell() {
    let p = sv();
    let basin = p.saint_venant().expect("channel");
    let (mut s, hold) = p.equilibrium(33.5, 1).expect("eq");
    for _ in 0..50 {
        p.step(&mut s, Steps(hold.0 + 100_000), Seconds(0.1));
    }
    let cells = s.cell_level_m().to_vec();
    assert_eq!(s.level_m()[0], cells[basin.cell_of_volume(0)]);
    assert_eq!(s.level_m()[1], cells[basin.cell_of_volume(1)]);
    assert_eq!(basin.cell_of_volume(0), 0);
    assert_eq!(basin.cell_of_volume(1), basin.inlet_cell());
    // The raised crest spills less: the weir cell rises, and the inlet lags it.
    assert!(cells[0] > cells[basin.inlet_cell()], "{cells:?}");
    let mut truth = vec![0.0; p.truth_channels().len()];
    p.truth(&s, &mut truth);
    assert_eq!(truth[0], cells[0] * 100.0);
    assert_eq!(truth[1], cells[basin.inlet_cell()] * 100.0);
    // The inlet's truth flow is the panel face's, positive into the lagoon while it fills.
    let inlet_flow = p
        .truth_channels()
        .iter()
        .position(|c| c.name == "inlet.flow")
        .expect("inlet.flow");
    assert_eq!(
        truth[inlet_flow],
        basin.panel_flow_m3_s(s.cells().expect("cells")) * 1e3
    );
    assert!(truth[inlet_flow] > 0.0);
}

/// Health, never a panic: a flood beyond the walls is OutOfRange on a cell, a non-finite
/// parameter NonFinite, and the health is sticky.
#[test]
fn channel_trouble_is_reported_as_health() {
    let flood = sv()
        .with_scaled_parameter("pump", "flow_m3_s", 200.0)
        .expect("scaled");
    let (mut s, _) = sv().equilibrium(33.5, 1).expect("eq");
    let mut seen = Health::Ok;
    for _ in 0..600 {
        seen = flood.step(&mut s, Steps(0), Seconds(0.1)).health;
        if seen != Health::Ok {
            break;
        }
    }
    assert!(
        matches!(
            seen,
            Health::OutOfRange {
                quantity: "sea cell level_m",
                ..
            }
        ),
        "{seen:?}"
    );
    let before = s.cell_level_m().to_vec();
    assert_eq!(flood.step(&mut s, Steps(0), Seconds(0.1)).health, seen);
    assert_eq!(s.cell_level_m(), &before[..]);
    let nan = sv()
        .with_scaled_parameter("inlet", "area_m2", f64::NAN)
        .expect("accepted");
    let (mut s, hold) = sv().equilibrium(33.5, 1).expect("eq");
    assert!(matches!(
        nan.step(&mut s, hold, Seconds(0.1)).health,
        Health::NonFinite { .. }
    ));
    // Levels no flume has (1e14 m): the CFL would need millions of sub-steps per step; the
    // step refuses instead of grinding.
    let deep = parse_model(
        &SV.replace(
            "max_level_m = 0.6",
            "max_level_m = 1e15\ninitial_level_m = 1e14\n#",
        ),
        "deep.toml",
    )
    .expect("model");
    let mut s = deep.initial_state(1);
    assert!(
        matches!(
            deep.step(&mut s, Steps(0), Seconds(0.1)).health,
            Health::OutOfRange {
                quantity: "sea sub-steps per step",
                ..
            }
        ),
        "{:?}",
        s.health()
    );
    // A two-volume state on the channel plant: refused, not misread.
    let (mut s2, hold) = nominal().equilibrium(33.5, 1).expect("eq");
    assert!(matches!(
        sv().step(&mut s2, hold, Seconds(0.1)).health,
        Health::OutOfRange { .. }
    ));
}

/// The pump-trip hook acts on the channel: with the pump off the basin drains over the weir.
#[test]
fn pump_trip_drains_the_channel() {
    let p = sv();
    let (mut s, hold) = p.equilibrium(33.5, 1).expect("eq");
    s.set_pump_flow_factor(0.0);
    let h0 = s.level_m()[1];
    for _ in 0..1200 {
        assert_eq!(p.step(&mut s, hold, Seconds(0.1)).health, Health::Ok);
    }
    assert!(s.level_m()[1] < h0 - 0.005, "{} vs {h0}", s.level_m()[1]);
}

/// Scaling a parameter rebuilds the channel from the scaled plant: with the crest dropped 20 mm
/// the lagoon drains through the panels at a few L/s, and twice the exchange area needs a quarter
/// of the head across the panels for the same flow (eq 4, turbulent; a half if it were laminar);
/// scaling the lagoon so the channel no longer fits is an error.
#[test]
fn scaled_parameters_reach_the_channel() {
    let head_m = |p: &Plant| {
        let (mut s, hold) = p.equilibrium(33.5, 1).expect("eq");
        for _ in 0..300 {
            p.step(&mut s, Steps(hold.0 - 400_000), Seconds(0.1));
        }
        let b = p.saint_venant().expect("channel");
        let k = (0..b.cells())
            .position(|i| b.volume_of_cell(i) == 1)
            .expect("a cell beyond the panels");
        s.cell_level_m()[k] - s.cell_level_m()[k - 1]
    };
    let base = head_m(&sv());
    let wider = head_m(
        &sv()
            .with_scaled_parameter("inlet", "area_m2", 2.0)
            .expect("scaled"),
    );
    assert!(base > 1e-4, "{base}");
    assert!(wider > 0.0 && wider < 0.4 * base, "{wider} vs {base}");
    let e = sv()
        .with_scaled_parameter("lagoon", "area_m2", 0.01)
        .expect_err("does not fit");
    assert_eq!(e.kind(), K::InvalidValue, "{e}");
}
