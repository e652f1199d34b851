//! Whole runs.

#[allow(unused_imports)]
use super::*;

const HEADER: &str = r#"
[scenario]
name = "t"
model = "MODEL"
duration_s = 120.0
control_period_s = 0.1
seed = 2019
initial_level_cm = 33.5
controlled_sensor = "probe_inlet"

[reference]
kind = "sinusoid"
mean_cm = 33.5
amplitude_cm = 0.75
period_s = 480.0
"#;

const CONTROLLERS: &str = r#"
[[controller]]
name = "PI"
kind = "pi"
kp_steps_per_cm = 150000.0
ti_s = 7.0
[controller.thresholds]
must_complete = true

[[controller]]
name = "i-PI"
kind = "ipi"
alpha_cm_per_s_step = 3.00e-6
kp_steps_per_cm = 35300.0
ti_s = 37.8
derivative = { kind = "levant", l_cm_per_s2 = 2.09e-3, discretisation = "implicit" }
"#;

fn model() -> String {
    crate::common::repo()
        .join("models/padova-flume.toml")
        .display()
        .to_string()
}

fn write_scenario(tag: &str, faults: &str) -> PathBuf {
    let dir = crate::common::tmp(&format!("faults-{tag}"));
    let text = format!("{}{faults}{CONTROLLERS}", HEADER.replace("MODEL", &model()));
    let path = dir.join("scenario.toml");
    std::fs::write(&path, text).unwrap();
    path
}

struct Run {
    summary: Summary,
    dir: PathBuf,
}

impl Run {
    fn cols(&self, controller: &str) -> Columns {
        let file = bench_rig::run::recording_file_name(controller);
        Columns::read(&self.dir.join(file)).unwrap()
    }
    fn verdict(&self, controller: &str, check: &str) -> (bool, f64) {
        let c = self
            .summary
            .controllers
            .iter()
            .find(|c| c.run.name == controller)
            .unwrap();
        let v = c
            .verdicts
            .iter()
            .find(|v| v.check == check)
            .unwrap_or_else(|| panic!("no verdict {check}"));
        (v.passed, v.value)
    }
}

fn run(tag: &str, faults: &str) -> Run {
    let path = write_scenario(tag, faults);
    let sc = scenario::load(&path).unwrap();
    let dir = path.parent().unwrap().join("out");
    let summary = summary::run_scenario(&sc, &dir, None).unwrap();
    Run { summary, dir }
}

/// Rows k with t in [a, b).
fn window(c: &Columns, a: f64, b: f64) -> std::ops::Range<usize> {
    let t = c.get("t_s").unwrap();
    let lo = t.iter().position(|x| *x >= a - 1e-9).unwrap();
    let hi = t.iter().position(|x| *x >= b - 1e-9).unwrap_or(t.len());
    lo..hi
}

#[test]
fn the_recording_timestamps_each_fault_in_its_own_bit() {
    let r = run(
        "bits",
        r#"
[[fault]]
kind = "bias"
target = "probe_inlet"
start_s = 10.0
duration_s = 5.0
bias_cm = 0.1

[[fault]]
kind = "drop"
target = "plant_to_controller"
start_s = 12.0
end_s = 30.0
probability = 0.5
"#,
    );
    let c = r.cols("PI");
    let active = c.get("fault_active").unwrap();
    let t = c.get("t_s").unwrap();
    for (k, a) in active.iter().enumerate() {
        let tk = t[k] + 1e-9;
        let want = (10.0..15.0).contains(&tk) as u32 | ((12.0..30.0).contains(&tk) as u32) << 1;
        assert_eq!(*a as u32, want, "t = {}", t[k]);
    }
    let effect = c.get("fault_effect").unwrap();
    assert!(effect
        .iter()
        .zip(active)
        .all(|(e, a)| (*e as u32) & !(*a as u32) == 0));
    let f = r.summary.controllers[0].run.faults.as_ref().unwrap();
    assert_eq!(f.faults[0].active_periods, 50);
    assert_eq!(f.faults[0].effect_periods, 50);
    assert_eq!(f.faults[1].active_periods, 180);
    assert!(near_binomial(f.faults[1].effect_periods, 180, 0.5));
}

#[test]
fn a_stuck_sensor_yields_constant_samples() {
    let r = run(
        "stuck",
        r#"
[[fault]]
kind = "stuck"
target = "probe_inlet"
start_s = 20.0
duration_s = 10.0
"#,
    );
    let c = r.cols("i-PI");
    let y = c.get("y_cm").unwrap();
    let w = window(&c, 20.0, 30.0);
    assert_eq!(w.len(), 100);
    assert!(y[w.clone()].iter().all(|v| *v == y[w.start]));
    // Outside the window the noisy probe does not repeat itself for 100 periods.
    let before = &y[w.start - 100..w.start];
    assert!(before.iter().any(|v| *v != before[0]));
}

#[test]
fn bias_spike_and_noise_burst_change_the_reading_by_their_size() {
    let r = run(
        "bias",
        r#"
[[fault]]
kind = "bias"
target = "probe_inlet"
start_s = 10.0
duration_s = 20.0
bias_cm = 0.25

[[fault]]
kind = "spike"
target = "probe_inlet"
start_s = 40.0
duration_s = 30.0
probability = 0.1
amplitude_cm = 3.0

[[fault]]
kind = "noise_burst"
target = "probe_inlet"
start_s = 80.0
duration_s = 30.0
sigma_cm = 0.2
"#,
    );
    let c = r.cols("PI");
    let (y, truth) = (
        c.get("probe_inlet_cm").unwrap(),
        c.get("true_lagoon_level_cm").unwrap(),
    );
    // The probe: sigma 0.01 cm around the truth (models/padova-flume.toml).
    let mean = |w: std::ops::Range<usize>| {
        w.clone().map(|k| y[k] - truth[k]).sum::<f64>() / w.len() as f64
    };
    let bias = mean(window(&c, 10.0, 30.0));
    assert!((bias - 0.25).abs() < 0.005, "bias {bias}");
    let w = window(&c, 40.0, 70.0);
    let spikes = w
        .clone()
        .filter(|k| (y[*k] - truth[*k]).abs() > 2.9)
        .count() as u64;
    assert!(
        near_binomial(spikes, w.len() as u64, 0.1),
        "{spikes} spikes"
    );
    let w = window(&c, 80.0, 110.0);
    let m = mean(w.clone());
    let sd = (w
        .clone()
        .map(|k| (y[k] - truth[k] - m).powi(2))
        .sum::<f64>()
        / w.len() as f64)
        .sqrt();
    assert!((sd - 0.2).abs() < 0.02, "noise sd {sd}");
}

#[test]
fn nan_and_dropout_hold_the_command_and_are_counted() {
    let faults = r#"
[faults.must_hold]
no_nan_command = true
safe_state_within_periods = 0

[[fault]]
kind = "nan"
target = "probe_inlet"
start_s = 20.0
duration_s = 10.0

[[fault]]
kind = "dropout"
target = "probe_inlet"
start_s = 40.0
duration_s = 40.0
probability = 0.3
"#;
    let r = run("nan", faults);
    for name in ["PI", "i-PI"] {
        let c = r.cols(name);
        let (u, valid, y) = (
            c.get("u_steps").unwrap(),
            c.get("sample_valid").unwrap(),
            c.get("y_cm").unwrap(),
        );
        let w = window(&c, 20.0, 30.0);
        assert!(u[w.clone()].iter().all(|v| *v == u[w.start - 1]), "{name}");
        assert!(valid[w.clone()].iter().all(|v| *v == 0.0), "{name}");
        let w = window(&c, 40.0, 80.0);
        let nan = w.clone().filter(|k| y[*k].is_nan()).count() as u64;
        assert!(near_binomial(nan, w.len() as u64, 0.3), "{name}: {nan}");
        for k in w.filter(|k| y[*k].is_nan()) {
            assert_eq!(
                u[k],
                u[k - 1],
                "{name}: the command moved on a missing reading"
            );
        }
        let run = &r
            .summary
            .controllers
            .iter()
            .find(|c| c.run.name == name)
            .unwrap()
            .run;
        assert!(
            run.invalid_samples >= 100,
            "{name}: {}",
            run.invalid_samples
        );
        assert_eq!(r.verdict(name, "no_nan_command"), (true, 0.0));
        assert_eq!(r.verdict(name, "safe_state_within_periods"), (true, 0.0));
        // The invariants hold, but a run that lost about 18 % of its readings (10 s NaN and
        // 30 % of 40 s of 120) is not a measurement of its tracking: below the 95 % floor.
        let (held, lost) = r.verdict(name, "invalid_sample_fraction");
        assert!(!held && lost > 0.1 && lost < 0.3, "{name}: {lost}");
    }
    assert_eq!(r.summary.verdict, reports::verdict::Word::Fail);
}

#[test]
fn an_out_of_range_reading_is_held_only_with_a_plausible_range_and_check_says_so() {
    let fault = r#"
[[fault]]
kind = "out_of_range"
target = "probe_inlet"
start_s = 20.0
duration_s = 10.0
value_cm = 120.0
"#;
    let must = "[faults.must_hold]\nsafe_state_within_periods = 2\n";
    // Without a range the controller takes 120 cm for a reading: the command moves, the
    // safe-state invariant is broken and reported.
    let bad = run("oor-bad", &format!("{must}{fault}"));
    let (passed, value) = bad.verdict("PI", "safe_state_within_periods");
    assert!(!passed && value > 2.0, "{value}");
    assert_eq!(bad.summary.verdict, reports::verdict::Word::Fail);
    let f = summary::failures(&bad.summary);
    assert!(
        f.iter().any(|l| l.contains("safe_state_within_periods")),
        "{f:?}"
    );
    // With the lagoon's range the reading is rejected, the command held.
    let good = run(
        "oor-good",
        &format!("[faults]\nvalid_level_min_cm = 0.0\nvalid_level_max_cm = 60.0\n{must}{fault}"),
    );
    for name in ["PI", "i-PI"] {
        assert_eq!(good.verdict(name, "safe_state_within_periods"), (true, 0.0));
    }
}

#[test]
fn a_stall_stops_the_weir_and_its_steps_are_lost() {
    let r = run(
        "stall",
        r#"
[[fault]]
kind = "stall"
target = "drive"
start_s = 20.0
duration_s = 20.0
"#,
    );
    let c = r.cols("PI");
    let (u, rotor) = (
        c.get("u_steps").unwrap(),
        c.get("true_rotor_position_steps").unwrap(),
    );
    let w = window(&c, 20.0, 40.0);
    assert!(rotor[w.clone()].iter().all(|x| *x == rotor[w.start]));
    let moved = u[w.clone()].iter().any(|x| *x != u[w.start]);
    assert!(moved, "the command should keep moving during the stall");
    // After the stall the crest is off the command by the steps lost, for good.
    let lost = r.summary.controllers[0]
        .run
        .faults
        .as_ref()
        .unwrap()
        .actuator
        .unwrap()
        .lost_steps;
    // Every step commanded beyond the stall position is lost (the loop's command ends far from
    // where it started the stall).
    assert_eq!(lost as f64, u[w.end - 1] - rotor[w.start]);
}

#[test]
fn missed_steps_leave_the_crest_behind_the_command() {
    let r = run(
        "missed",
        r#"
[[fault]]
kind = "missed_steps"
target = "drive"
start_s = 20.0
duration_s = 20.0
missed_steps_per_period = 5
"#,
    );
    let c = r.cols("i-PI");
    let u = c.get("u_steps").unwrap();
    let w = window(&c, 20.0, 40.0);
    // The layer's count is what the recorded commands imply (the drive's side of it is pinned on
    // an ideal drive by stall_and_missed_steps_lose_steps_for_good_on_an_ideal_drive).
    let mut lost = 0.0;
    for k in w.clone() {
        let d = u[k] - u[k - 1];
        lost += d.signum() * d.abs().min(5.0);
    }
    assert_ne!(lost, 0.0);
    let layer = r.summary.controllers[1]
        .run
        .faults
        .as_ref()
        .unwrap()
        .actuator
        .unwrap();
    assert_eq!(layer.lost_steps as f64, lost);
}

#[test]
fn an_end_stop_holds_the_crest_and_a_narrow_travel_band_fails_the_check() {
    // Find where the weir is, then put a stop just above it.
    let probe = run("endstop-probe", "[faults]\n");
    let rotor0 = probe.cols("PI").get("true_rotor_position_steps").unwrap()[0];
    let stop = rotor0 as i64 + 200;
    let steps_per_mm = {
        let sc = scenario::load(&write_scenario("endstop-sc", "")).unwrap();
        summary::plant_for(&sc, None).unwrap().steps_per_mm()
    };
    let band_hi_mm = (rotor0 + 100.0) / steps_per_mm;
    let r = run(
        "endstop",
        &format!(
            r#"
[faults.must_hold]
weir_within_travel = true
weir_travel_max_mm = {band_hi_mm}

[[fault]]
kind = "end_stop"
target = "drive"
start_s = 0.0
end_s = 120.0
end_stop_steps = {stop}
"#
        ),
    );
    for name in ["PI", "i-PI"] {
        let c = r.cols(name);
        let rotor = c.get("true_rotor_position_steps").unwrap();
        assert!(rotor.iter().all(|x| *x <= stop as f64), "{name}");
        assert_eq!(
            rotor.iter().cloned().fold(f64::MIN, f64::max),
            stop as f64,
            "{name}: the stop was never reached"
        );
        // The crest went 100 steps past the band's top: reported, by how far.
        let (passed, out_mm) = r.verdict(name, "weir_within_travel_mm");
        assert!(!passed, "{name}");
        assert!(
            (out_mm - 100.0 / steps_per_mm).abs() < 1e-9,
            "{name}: {out_mm}"
        );
    }
    // The drive's own travel holds.
    let ok = run("endstop-ok", &format!("[faults.must_hold]\nweir_within_travel = true\n[[fault]]\nkind = \"end_stop\"\ntarget = \"drive\"\nstart_s = 0.0\nend_s = 120.0\nend_stop_steps = {stop}\n"));
    assert!(ok.verdict("PI", "weir_within_travel_mm").0);
}

#[test]
fn a_pump_trip_stops_the_pump_and_the_restart_ramps_it_back() {
    let r = run(
        "pump",
        r#"
[[fault]]
kind = "pump_trip"
target = "pump"
start_s = 20.0
duration_s = 10.0
restart_ramp_s = 5.0
"#,
    );
    let c = r.cols("PI");
    let q = c.get("true_pump_flow_l_per_s").unwrap();
    let rated = q[0];
    assert!(rated > 0.0);
    // A row's truth is read at the start of its period: it shows the previous period's pump.
    let w = window(&c, 20.0, 30.0);
    assert_eq!(q[w.start], rated);
    assert!(q[w.start + 1..w.end + 1].iter().all(|x| *x == 0.0));
    let ramp = window(&c, 30.0, 35.0);
    let rq = &q[ramp.start + 1..ramp.end + 1];
    assert!(rq.windows(2).all(|p| p[1] > p[0]) && rq[0] > 0.0 && *rq.last().unwrap() < rated);
    assert!(q[ramp.end + 1..].iter().all(|x| *x == rated));
    let f = r.summary.controllers[0].run.faults.as_ref().unwrap();
    assert_eq!(f.faults[0].effect_periods, 150);
    assert_eq!(
        f.faults[0].active_periods, 150,
        "the restart ramp counts as on"
    );
}

#[test]
fn a_fault_scenario_is_reproducible_and_a_fault_free_one_has_no_fault_columns() {
    let faults = r#"
[[fault]]
kind = "jitter"
target = "controller_to_plant"
start_s = 10.0
duration_s = 50.0
jitter_s = 0.4

[[fault]]
kind = "spike"
target = "probe_inlet"
start_s = 10.0
duration_s = 50.0
probability = 0.1
amplitude_cm = 1.0
"#;
    let a = run("repro-a", faults);
    let b = run("repro-b", faults);
    for (x, y) in a.summary.controllers.iter().zip(&b.summary.controllers) {
        assert_eq!(x.run.digest, y.run.digest);
    }
    let plain = run("plain", "");
    let head = std::fs::read_to_string(plain.dir.join("recording-pi.csv")).unwrap();
    let head = head.lines().next().unwrap();
    assert!(head.ends_with(",health"), "{head}");
    assert!(plain.summary.controllers[0].run.faults.is_none());
}

#[test]
fn bad_fault_tables_are_rejected_with_file_line_and_column() {
    let cases = [
        ("kind = \"melt\"\ntarget = \"drive\"\nstart_s = 1.0\nduration_s = 1.0\n", "expected one of delay"),
        ("kind = \"drop\"\ntarget = \"plant_to_controller\"\nstart_s = 1.0\nduration_s = 1.0\n", "needs `probability`"),
        ("kind = \"drop\"\ntarget = \"plant_to_controller\"\nstart_s = 1.0\nduration_s = 1.0\nprobability = 1.5\n", "probability in [0, 1]"),
        ("kind = \"stall\"\ntarget = \"drive\"\nstart_s = 1.0\nduration_s = 1.0\nbias_cm = 1.0\n", "expected no `bias_cm`"),
        ("kind = \"nan\"\ntarget = \"weir_pot\"\nstart_s = 1.0\nduration_s = 1.0\n", "level probes"),
        ("kind = \"nan\"\ntarget = \"probe_x\"\nstart_s = 1.0\nduration_s = 1.0\n", "expected a sensor of the model"),
        ("kind = \"stall\"\ntarget = \"drive\"\nstart_s = 1.0\n", "exactly one of `duration_s` and `end_s`"),
        ("kind = \"delay\"\ntarget = \"plant_to_controller\"\nstart_s = 1.0\nduration_s = 1.0\ndelay_s = 1000.0\n", "control periods"),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let path = write_scenario(&format!("bad-{i}"), &format!("[[fault]]\n{body}"));
        let sc = scenario::load(&path).unwrap();
        let e = summary::plant_for(&sc, None).unwrap_err().to_string();
        assert!(e.contains(want), "case {i}: {e}");
        let loc = format!("{}:", path.display());
        assert!(e.starts_with(&loc), "case {i}: {e}");
        // line:col after the path, inside the [[fault]] table (which starts after the header).
        let rest = &e[loc.len()..];
        let line: usize = rest.split(':').next().unwrap().parse().unwrap();
        assert!(line > HEADER.lines().count(), "case {i}: {e}");
    }
    // An unknown field is a parse error already.
    let path = write_scenario("bad-field", "[[fault]]\nkind = \"stall\"\ntarget = \"drive\"\nstart_s = 1.0\nduration_s = 1.0\nsize_cm = 1.0\n");
    let e = scenario::load(&path).unwrap_err().to_string();
    assert!(e.contains("size_cm"), "{e}");
}
