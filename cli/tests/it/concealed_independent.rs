//! The independent concealed suite (bench_rig::conceal): properties of its generator, its
//! command line, and the acceptance of the diagnosis on it.
//!
//! The recordings are made by this crate's own two volumes and hidden effects around
//! `plant_emulator`'s full-fidelity drive, with AR(1) probe noise and sampling jitter; the
//! diagnosis fits `diagnosis::flume` (RK4 at 50 ms, its own effect library) to them.

use bench_rig::conceal::cases::{Case, Hidden, Ramp, Role};
use bench_rig::conceal::footprint::{footprint_table, CHANNELS};
use bench_rig::conceal::recording::COLUMNS;
use bench_rig::conceal::score::{expected, family_of, is_right, outcome};
use bench_rig::conceal::{generate, generate_traced, suite, Bench, Recording};
use diagnosis::{diagnose, Report, Request};

fn bench() -> Bench {
    Bench::embedded().expect("the embedded scenario and models")
}

fn case(name: &str, duration_s: f64) -> Case {
    suite::case_named(name, duration_s).expect("a case of the suite")
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    assert!(
        !a.is_empty() && a.len() == b.len(),
        "{} vs {} samples",
        a.len(),
        b.len()
    );
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

fn mean_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x - y).sum::<f64>() / a.len().max(1) as f64
}

#[test]
fn the_same_case_and_seed_give_the_same_csv_byte_for_byte_and_another_seed_does_not() {
    let b = bench();
    for name in ["transport-delay", "saint-venant"] {
        let c = case(name, 120.0);
        let one = generate(&b, &c).unwrap().to_csv();
        let two = generate(&b, &c).unwrap().to_csv();
        assert_eq!(one.len(), two.len(), "{name}");
        assert!(one == two, "{name}: two runs differ");
        assert_eq!(one.lines().count(), 1201, "{name}: header + 1200 rows");
        let mut other = c.clone();
        other.seed += 1;
        assert_ne!(generate(&b, &other).unwrap().to_csv(), one, "{name}");
    }
}

#[test]
fn the_csv_has_exactly_the_columns_of_the_own_suite() {
    let rec = generate(&bench(), &case("null-1", 1.0)).unwrap();
    let csv = rec.to_csv();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm"
    );
    assert_eq!(rec.t_s, (0..10).map(|k| k as f64 * 0.1).collect::<Vec<_>>());
}

/// The plain two-volume closed loop is the Plant's own two volumes, fed by the same drive's
/// crest, with the case's drift: with nothing hidden the recorded readings must differ from its
/// levels by the sensors' noise alone, and the suite's own water from the Plant's by far less
/// (they differ in the inlet law's regularisation at small heads and in the integrator).
#[test]
fn the_null_cases_residual_against_the_plain_two_volume_loop_is_at_the_noise_level() {
    let b = bench();
    let k = b.constants().clone();
    for c in suite::suite(720.0).iter().filter(|c| c.role == Role::Null) {
        let (rec, tr) = generate_traced(&b, c).unwrap();
        let plant_inlet: Vec<f64> = tr.plant_cm.iter().map(|p| p[0]).collect();
        let plant_sea: Vec<f64> = tr.plant_cm.iter().map(|p| p[1]).collect();
        let inlet = rms(&rec.probe_inlet_cm, &plant_inlet) / k.probe_inlet.sigma;
        let sea = rms(&rec.probe_sea_cm, &plant_sea) / k.probe_sea.sigma;
        let pot = rms(&rec.weir_pot_mm, &tr.weir_mm) / k.weir_pot.sigma;
        let water = rms(&tr.inlet_cm, &plant_inlet).max(rms(&tr.sea_cm, &plant_sea));
        let bias = mean_difference(&rec.probe_inlet_cm, &plant_inlet) / k.probe_inlet.sigma;
        eprintln!(
            "{}: residual / sigma inlet {inlet:.3}, pot {pot:.3}, sea {sea:.3}; bias inlet {bias:.3}; own water vs Plant {water:.2e} cm; drive off target {:.2} steps",
            c.name, tr.drive_off_target_steps
        );
        for (ch, v) in [("inlet", inlet), ("pot", pot), ("sea", sea)] {
            assert!(
                (0.85..1.2).contains(&v),
                "{}: {ch} residual {v} sigma",
                c.name
            );
        }
        assert!(bias.abs() < 0.1, "{}: inlet bias {bias} sigma", c.name);
        assert!(water < 0.1 * k.probe_inlet.sigma, "{}: {water} cm", c.name);
        assert!(
            tr.drive_off_target_steps < 1.0,
            "{}: the drive lost steps",
            c.name
        );
    }
}

/// Inside the loop the PI holds the inlet reading on the reference, so an effect anywhere in
/// the loop shows most on the weir (the actuator: over five times its footprint on either
/// probe); an effect on the sea probe or the potentiometer alone (its offset, its scale) never
/// reaches the loop.
#[test]
fn each_hidden_effect_moves_the_channel_it_should() {
    let b = bench();
    let cases: Vec<Case> = suite::suite(720.0)
        .into_iter()
        .filter(|c| c.hidden != Hidden::None)
        .collect();
    let rows = footprint_table(&b, &cases, 2).unwrap();
    for (c, r) in cases.iter().zip(&rows) {
        eprintln!("{:<24} {:?}", c.name, r.noise_units);
        let u = r.noise_units;
        match c.hidden {
            Hidden::ProbeOffset {
                at: bench_rig::conceal::cases::ProbeAt::Sea,
                ..
            }
            | Hidden::ProbeLag {
                at: bench_rig::conceal::cases::ProbeAt::Sea,
                ..
            } => {
                assert!(
                    u[0] == 0.0 && u[1] == 0.0 && u[2] > 1.0,
                    "{}: {u:?}",
                    c.name
                )
            }
            Hidden::PotOffset { offset_mm } => {
                // the offset itself, to within half the reading's quantum (an offset that is
                // not a whole number of quanta reads as a mix of the two quanta around it)
                let pot = b.constants().weir_pot;
                let want = offset_mm / pot.sigma;
                assert!(u[0] == 0.0 && u[2] == 0.0, "{}: {u:?}", c.name);
                assert!(
                    (u[1] - want).abs() <= 0.5 * pot.resolution / pot.sigma,
                    "{}: {u:?}",
                    c.name
                );
            }
            // a reading of the weir, not the weir: never in the loop
            Hidden::PotScale { .. } => {
                assert!(
                    u[0] == 0.0 && u[2] == 0.0 && u[1] > 1.0,
                    "{}: {u:?}",
                    c.name
                )
            }
            // at every size, the smallest of the suite's a fraction of one noise unit
            _ => assert!(
                CHANNELS[r.most_affected()] == "weir_pot" && u[1] > 5.0 * u[0].max(u[2]),
                "{}: {u:?}",
                c.name
            ),
        }
    }
}

#[test]
fn every_drive_of_the_suite_follows_its_pulses_at_full_fidelity() {
    // one case per distinct pulse generator (rate, ramp, tick), including every "no ramp"
    let b = bench();
    let mut seen: Vec<String> = Vec::new();
    for c in suite::suite(240.0) {
        let key = format!("{:?}", c.drive);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let mut plain = c.clone();
        plain.hidden = Hidden::None;
        let (_, tr) = generate_traced(&b, &plain).unwrap();
        assert!(
            tr.drive_off_target_steps < 1.0,
            "{}: {:?} ends {} steps off its target",
            c.name,
            c.drive,
            tr.drive_off_target_steps
        );
    }
    assert!(seen.len() >= 5, "{seen:?}");
}

/// The drive rotor's distance from its target [steps] after 144 s of PI-sized moves (a new
/// target every 0.1 s, up to 2000 steps from the last) and 1 s of holding the last one, at
/// full fidelity with the pulse generator of `ramp`.
fn steps_lost_with(ramp: Ramp) -> f64 {
    use plant_emulator::{Seconds, Steps};
    let b = bench();
    let mut c = case("null-1", 1.0);
    c.drive.ramp = ramp;
    c.drive.rate = 0.0;
    let plant = bench_rig::conceal::model::drive_plant(
        include_str!("../../../models/padova-flume.toml"),
        "models/padova-flume.toml",
        b.constants(),
        &c,
    )
    .unwrap();
    let (mut st, hold) = plant.equilibrium(33.5, 1).unwrap();
    let (mut x, mut target) = (12345u64, hold.0);
    for _ in 0..1440 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let r = (x >> 33) as f64 / (1u64 << 31) as f64 - 0.5;
        let u = (target as f64 + 3000.0 * r).clamp(hold.0 as f64 - 2e4, hold.0 as f64 + 2e4);
        target = u as i64;
        for _ in 0..10 {
            plant.step(&mut st, Steps(target), Seconds(0.01));
        }
    }
    plant.step(&mut st, Steps(target), Seconds(1.0));
    (st.crest_travel_mm() * plant.steps_per_mm() - target as f64).abs()
}

#[test]
fn an_unlimited_acceleration_makes_the_full_fidelity_drive_lose_steps_and_the_suites_no_ramp_does_not(
) {
    let nominal_s2 = 200_000.0; // models/padova-flume.toml, acceleration_steps_per_s2
    let lost: Vec<(String, f64)> = [
        ("1e12 step/s^2", Ramp::Times(1e12 / nominal_s2)),
        ("5e6 step/s^2", Ramp::Times(5e6 / nominal_s2)),
        ("3e6 step/s^2", Ramp::Times(3e6 / nominal_s2)),
        ("the suite's no ramp", Ramp::None),
        ("the model file's", Ramp::Times(1.0)),
    ]
    .into_iter()
    .map(|(n, r)| (n.to_string(), steps_lost_with(r)))
    .collect();
    eprintln!("rotor off target after 144 s: {lost:?}");
    assert!(lost[0].1 > 1000.0, "{lost:?}");
    assert!(lost[3].1 < 1.0 && lost[4].1 < 1.0, "{lost:?}");
}

#[test]
fn the_command_line_writes_an_independent_case_and_lists_both_suites() {
    let exe = env!("CARGO_BIN_EXE_tidebench");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(exe).args(args).output().unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stdout).to_string(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (code, out, err) = run(&["conceal", "--list"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("suite own") && out.contains("suite independent"),
        "{out}"
    );
    assert!(
        out.contains("compliant-coupling") && out.contains("sensor offset"),
        "{out}"
    );
    let dir = std::env::temp_dir().join(format!("conceal-indep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("x.csv");
    let (code, out, err) = run(&[
        "conceal",
        "--suite",
        "independent",
        "--case",
        "backlash",
        "--seed",
        "7",
        "--duration-s",
        "20",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("independent case `backlash`, seed 7"), "{out}");
    let mut c = case("backlash", 20.0);
    c.seed = 7;
    let want = generate(&bench(), &c).unwrap().to_csv();
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), want);
    let (code, _, err) = run(&["conceal", "--suite", "independent", "--case", "gremlins"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no case `gremlins`") && err.contains("sea-seiche"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---- acceptance --------------------------------------------------------------------------

fn diagnose_case(b: &Bench, c: &Case, dir: &std::path::Path) -> Report {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let rec: Recording = generate(b, c).unwrap();
    let p = dir.join(format!("{}.csv", c.name));
    std::fs::write(&p, rec.to_csv()).unwrap();
    let req = Request::new(root.join("models/padova-flume.toml"), p.clone(), COLUMNS);
    let r = diagnose(&req).unwrap();
    let _ = std::fs::remove_file(&p);
    r
}

/// `c` on the first of its detectability seeds (one the suite does not use), diagnosed in a
/// folder of its own that is removed afterwards.
fn diagnose_on_a_fresh_seed(c: &mut Case) -> Report {
    let dir = std::env::temp_dir().join(format!("conceal-{}-{}", c.name, std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    c.seed = bench_rig::conceal::detect::seeds(c)[0];
    let r = diagnose_case(&bench(), c, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    r
}

/// The final model's fitted parameter called `name`.
fn fitted<'a>(r: &'a Report, name: &str) -> &'a diagnosis::engine::Fitted {
    r.final_model()
        .params
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{name} is not reported"))
}

fn print_matrix(results: &[(Case, String, f64)]) {
    let mut families: Vec<&str> = results.iter().map(|(c, _, _)| expected(c)).collect();
    families.dedup();
    let mut cols: Vec<String> = Vec::new();
    for (_, got, _) in results {
        let f = family_of(got, &families);
        if !cols.contains(&f) {
            cols.push(f);
        }
    }
    let mut t = String::from("| case | role | expected | named first | right | diagnosis wall s |\n|---|---|---|---|---|---:|\n");
    for (c, got, wall) in results {
        t.push_str(&format!(
            "| {} | {} | {} | {} | {} | {wall:.1} |\n",
            c.name,
            bench_rig::conceal::cases::role_name(c.role),
            expected(c),
            got,
            if is_right(c, got) { "yes" } else { "no" }
        ));
    }
    t.push_str(
        "\nConfusion matrix (rows: right answer, columns: named first):\n\n| right \\ named |",
    );
    for col in &cols {
        t.push_str(&format!(" {col} |"));
    }
    t.push_str(&format!("\n|---|{}\n", "---:|".repeat(cols.len())));
    let mut rows: Vec<&str> = Vec::new();
    for (c, _, _) in results {
        if !rows.contains(&expected(c)) {
            rows.push(expected(c));
        }
    }
    for row in rows {
        t.push_str(&format!("| {row} |"));
        for col in &cols {
            let n = results
                .iter()
                .filter(|(c, got, _)| expected(c) == row && &family_of(got, &families) == col)
                .count();
            t.push_str(&format!(
                " {} |",
                if n == 0 { String::new() } else { n.to_string() }
            ));
        }
        t.push('\n');
    }
    eprintln!("{t}");
}

/// On data the fitted equations did not make, the diagnosis raises no false alarm: nothing is
/// named on the suite's three null cases (drift of Cq, Af, Q0 and of the drive's rate and ramp,
/// AR(1) probe noise, sampling jitter, the full-fidelity drive), and every channel of each
/// is at its noise.
#[test]
fn the_diagnosis_names_nothing_on_the_independent_null_cases() {
    let b = bench();
    let dir = std::env::temp_dir().join(format!("conceal-nulls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for c in suite::suite(1440.0)
        .into_iter()
        .filter(|c| c.role == Role::Null)
    {
        let r = diagnose_case(&b, &c, &dir);
        eprintln!("{}: {}", c.name, r.terminal_summary());
        assert!(r.ladder.is_empty(), "{}: {}", c.name, outcome(&r));
        assert_eq!(
            r.verdict.kind(),
            "consistent",
            "{}: {:?}",
            c.name,
            r.verdict
        );
        // the instrument: the drift was real, and the recalibration took it up
        let cq = r
            .recalibrated
            .iter()
            .find(|x| x.name == "weir.weir.discharge_coefficient")
            .unwrap();
        assert!(
            (cq.value / cq.file_value - 1.0).abs() > 0.005,
            "{}: {cq:?}",
            c.name
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The acceptance of the diagnosis on data it did not make: every case at 1440 s diagnosed
/// against models/padova-flume.toml with all five columns. Pass: at least 12 of the 14 main
/// effects named right (the first rung the final model keeps, or declared as its ambiguity:
/// `score::is_right`), nothing named on every null, both nuisances reported as unexplained, and
/// nothing named on the Saint-Venant plant, whose difference the recalibration takes under the
/// noise floor. The main effects sit at the detectability table's sizes by a rule fixed before
/// this ran (suite.rs); docs/diagnosis.md has the tables this prints
/// (`cargo test --release -p tidebench --test it concealed_independent::the_diagnosis_names -- --nocapture`).
#[test]
fn the_diagnosis_names_12_of_14_hidden_effects_nothing_on_the_nulls_and_the_nuisances_unexplained()
{
    let b = bench();
    let dir = std::env::temp_dir().join(format!("conceal-accept-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut results = Vec::new();
    for c in suite::suite(1440.0) {
        let r = diagnose_case(&b, &c, &dir);
        let got = outcome(&r);
        eprintln!("{:<24} -> {got} ({:.1} s)", c.name, r.wall_time_s);
        results.push((c, got, r.wall_time_s));
    }
    let _ = std::fs::remove_dir_all(&dir);
    print_matrix(&results);
    let count = |role: Role| results.iter().filter(|(c, _, _)| c.role == role).count();
    let right = |role: Role| {
        results
            .iter()
            .filter(|(c, got, _)| c.role == role && is_right(c, got))
            .count()
    };
    assert_eq!(count(Role::Effect), 14);
    assert!(count(Role::OtherPlace) >= 2 && count(Role::Null) == 3 && count(Role::Nuisance) == 2);
    assert_eq!(count(Role::UnderTheFloor), 1);
    let (effects, nulls, nuisances, floor) = (
        right(Role::Effect),
        right(Role::Null),
        right(Role::Nuisance),
        right(Role::UnderTheFloor),
    );
    eprintln!("main effects right {effects}/14, nulls with nothing named {nulls}/3, nuisances unexplained {nuisances}/2, under the floor with nothing named {floor}/1");
    assert!(effects >= 12, "{effects} of 14 main effects named right");
    assert_eq!(nulls, 3, "something was named on a null case");
    assert_eq!(nuisances, 2, "a nuisance was not reported as unexplained");
    assert_eq!(floor, 1, "a difference under the noise floor was reported");
}

/// The inlet-probe offset of 0.1 cm (five times its calibration bound), first detectability
/// seed, diagnosed once for the two tests that read it.
fn offset_beyond_its_bound() -> &'static (Case, Report) {
    static ONCE: std::sync::OnceLock<(Case, Report)> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        let b = bench();
        let dir = std::env::temp_dir().join(format!("conceal-offset-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut c = case("inlet-probe-offset", 1440.0);
        c.hidden = Hidden::ProbeOffset {
            at: bench_rig::conceal::cases::ProbeAt::Inlet,
            offset_cm: 0.1,
        };
        c.seed = bench_rig::conceal::detect::seeds(&c)[0];
        let r = diagnose_case(&b, &c, &dir);
        let _ = std::fs::remove_dir_all(&dir);
        (c, r)
    })
}

/// Regression (the screen credited a recalibrated field's move past its bound to every
/// candidate alike): an inlet-probe offset of 0.1 cm, five times the model file's +-0.02 cm
/// calibration bound, left both probe offsets on their bounds and the verdict "unexplained",
/// with the offset candidates screened no better than nothing. It must be named as a sensor
/// offset. At the inlet or at the sea probe: in closed loop, with the discharge coefficient
/// recalibrated, the absolute level is not observed, so the two probes' offsets are aliases
/// (docs/diagnosis.md); the instrument check is that the recording is unexplained without it.
#[test]
fn a_probe_offset_five_times_its_calibration_bound_is_named_an_offset_not_left_unexplained() {
    let (_, r) = offset_beyond_its_bound();
    let got = outcome(r);
    let inlet = r
        .channel_fit_baseline
        .iter()
        .find(|ch| ch.channel == "probe_inlet")
        .unwrap();
    assert!(inlet.above_noise, "the instrument: {inlet:?}");
    assert!(got.starts_with("sensor offset at "), "{got}");
    assert_eq!(r.verdict.kind(), "named", "{:?}", r.verdict);
}

/// Regression (the verdict looked the runner-up up in the library at the model file's values,
/// where an offset beyond a bound does not exist, and dropped the ambiguity without a word):
/// the inlet- and sea-probe offsets of the case above fit the held-out data alike, the engine
/// says so on its rung, and the verdict must say so too, with the experiment that parts them.
/// The instrument: the engine's rung carries the alias (else there is nothing to report).
#[test]
fn an_offset_named_at_one_probe_declares_the_other_probes_offset_as_its_alias() {
    let (c, r) = offset_beyond_its_bound();
    let _ = c;
    let rung = &r.ladder[0];
    let engine_alias = rung
        .ambiguous_with
        .clone()
        .expect("the instrument: the rung's alias");
    let pair = [rung.added.as_str(), engine_alias.as_str()];
    for probe in ["inlet level probe", "sea level probe"] {
        assert!(
            pair.iter()
                .any(|e| e.starts_with(&format!("sensor offset at {probe}"))),
            "{pair:?}"
        );
    }
    match &r.verdict {
        diagnosis::Verdict::Named {
            ambiguous_with: Some((alias, experiment)),
            ..
        } => {
            assert_eq!(alias, &engine_alias);
            assert!(!experiment.is_empty());
        }
        v => panic!("the verdict does not declare the alias: {v:?}"),
    }
    assert!(is_right(c, &outcome(r)), "{}", outcome(r));
}

/// Regression (an offset beyond its bound and the field it continues were fitted both free:
/// they sum to one offset, so neither had an interval and the candidate, 600 sigma better
/// held out, was refused as "not excluding its null"): a potentiometer offset of 0.25 mm,
/// five times the model file's +-0.05 mm bound, on the noise seed that was left
/// "unexplained", must be named an offset at the potentiometer with the field held on its
/// bound, and the two must add up to the hidden offset. Instrument: the potentiometer is
/// far above its noise before the ladder.
#[test]
fn a_potentiometer_offset_beyond_its_bound_is_fitted_with_its_field_held_on_the_bound() {
    let b = bench();
    let dir = std::env::temp_dir().join(format!("conceal-pot-offset-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut c = case("weir-pot-offset", 1440.0);
    c.hidden = Hidden::PotOffset { offset_mm: 0.25 };
    c.seed = bench_rig::conceal::detect::seeds(&c)[1];
    let r = diagnose_case(&b, &c, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    let pot = |fits: &[diagnosis::verdict::ChannelFit]| {
        fits.iter()
            .find(|f| f.channel == "weir_pot")
            .unwrap()
            .noise_units
    };
    assert!(
        pot(&r.channel_fit_baseline) > 10.0,
        "the instrument: {:?}",
        r.channel_fit_baseline
    );
    let got = outcome(&r);
    assert!(
        got.starts_with("sensor offset at weir potentiometer"),
        "{got}"
    );
    let m = &r.ladder[0].model;
    let value = |name: &str| m.params.iter().find(|p| p.name == name).unwrap();
    let field = value("potentiometer.weir_pot.offset_mm");
    let effect = m.params.last().unwrap();
    assert!(
        field.on_bound || (field.value - 0.05).abs() < 1e-9,
        "{field:?}"
    );
    assert!(effect.ci95.iter().all(|v| v.is_finite()), "{effect:?}");
    let total = field.value + effect.value;
    assert!(
        (total - 0.25).abs() < 0.01,
        "fitted {total} mm against the hidden 0.25 mm"
    );
    assert!(pot(&r.channel_fit) < 2.0, "{:?}", r.channel_fit);
}

/// Regression (the potentiometer's residual of a weir ringing on a compliant coupling was read
/// as AR(1) noise at the estimate's bound, ten times the sensor's noise, and the verdict was
/// "backlash, every channel at the noise"): the coupling at 4 s, damping 0.05, must be reported
/// unexplained on the potentiometer, with its noise read as white. Instrument: the noise
/// estimate is beyond its validity there (else the rule was never exercised).
#[test]
fn a_weir_ringing_on_a_compliant_coupling_is_unexplained_not_named_backlash() {
    let mut c = case("compliant-coupling", 1440.0);
    c.hidden = Hidden::CompliantCoupling {
        period_s: 4.0,
        zeta: 0.05,
    };
    let r = diagnose_on_a_fresh_seed(&mut c);
    let pot = r
        .channel_fit
        .iter()
        .find(|f| f.channel == "weir_pot")
        .unwrap();
    assert!(pot.noise_beyond_validity, "the instrument: {pot:?}");
    assert!(pot.above_noise, "{pot:?}");
    assert_eq!(r.verdict.kind(), "unexplained", "{:?}", r.verdict);
    assert!(is_right(&c, &outcome(&r)), "{}", outcome(&r));
}

/// Regression (the library's inlet inertia was a first-order lag of the exchange flow with a
/// fixed time constant, which a water column's momentum is not: the column's lag scales with the
/// flow, so a 2 m column was named an inlet-probe lag or a basin mode; and its three starts were
/// too far apart in the oscillation's period for the screen to rank it): a 2 m column, on a
/// seed the suite does not use, is named inlet inertia with its length. Instrument: the column
/// is visible, the final model's held-out error well under the recalibrated baseline's.
#[test]
fn an_inlet_water_column_is_named_inlet_inertia_with_its_length_not_a_probe_lag() {
    let mut c = case("inlet-inertia", 1440.0);
    assert_eq!(c.hidden, Hidden::InletInertia { column_m: 2.0 });
    let r = diagnose_on_a_fresh_seed(&mut c);
    let gain = 1.0 - r.final_model().heldout_wmse / r.baseline.heldout_wmse;
    assert!(gain > 0.1, "the instrument: held-out gain {gain}");
    assert!(is_right(&c, &outcome(&r)), "{}", outcome(&r));
    let column = fitted(&r, "inlet_column_m");
    assert!(
        (column.value - 2.0).abs() < 0.2 && column.ci95[0] > 0.0,
        "{column:?}"
    );
}

/// Regression (the library's dead zone acted on the crest after the drive, and a window's
/// free-run cost is flat but for a notch a few tens of steps wide at the true window, which no
/// finite-difference fit finds: a positioner's 8000-step window was named backlash with the
/// potentiometer left at 6 noise units): the suite's window (500 steps since the detectability
/// table), on a seed the suite does not use, is named a dead zone at the positioner with its
/// width. Instrument: backlash, the alias that won before, is still a candidate that beats the
/// baseline.
#[test]
fn a_positioner_dead_band_is_named_a_dead_zone_at_the_positioner_not_backlash() {
    let mut c = case("dead-band", 1440.0);
    let Hidden::DeadBand { band_steps } = c.hidden else {
        panic!("{:?}", c.hidden)
    };
    let r = diagnose_on_a_fresh_seed(&mut c);
    let rung = r.first_named().expect("a rung");
    assert!(
        rung.candidates
            .iter()
            .any(|(l, _, z)| l.starts_with("backlash") && *z > 1.645),
        "the instrument: {:?}",
        rung.candidates
    );
    assert!(is_right(&c, &outcome(&r)), "{}", outcome(&r));
    assert!(rung.added.contains("positioner"), "{}", rung.added);
    let w = fitted(&r, "positioner_band_mm");
    // to within the notch the window's cost has at the true value (a few tens of steps)
    assert!(
        (w.value * 20_000.0 - band_steps).abs() < 0.05 * band_steps,
        "{w:?} against {band_steps} steps"
    );
}
