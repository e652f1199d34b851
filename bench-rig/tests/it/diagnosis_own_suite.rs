//! Acceptance: the concealed-effects suite. Each case hides one effect at about the noise level
//! (or none) plus a few per cent of calibratable drift; the diagnosis must name the right effect
//! in at least 10 of the effect cases and nothing on every case without one.
use bench_rig::conceal::own::{generate, signature_in_noise_units, suite};
use diagnosis::{diagnose, Request};

/// Which library effect name the diagnosis must give for each generator case name.
fn expected(case: &str) -> Option<&'static str> {
    Some(match case {
        "backlash" => "backlash",
        "transport delay" => "transport delay",
        "sensor offset" => "sensor offset at inlet",
        "sensor lag" => "sensor lag",
        "sensor saturation" => "sensor saturation",
        "spill" => "overflow",
        "leakage" => "leakage",
        "pump curve" => "pump curve",
        "head-dependent Cd" => "head-dependent discharge coefficient",
        "inlet inertia" => "inlet water inertia",
        "dead zone" => "dead zone",
        "missed steps" => "missed steps above a rate",
        "seiche" => "basin seiche mode",
        _ => return None,
    })
}

#[test]
fn concealed_effects_suite() {
    run_suite(0);
}

/// The same suite with fresh noise seeds (the drift and the hidden values are the suite's):
/// the selection rule was fixed on the seeds above, so this is the out-of-sample check.
#[test]
fn concealed_effects_suite_on_fresh_noise_seeds() {
    run_suite(1000);
}

/// The nominal model file with `[uncertain]` marking only what this suite's generator drifts
/// (discharge coefficient, inlet area, pump flow), written to a scratch file: this suite's
/// flume has exact sensor offsets and the model file's drive, so a model file that says so is
/// its true description. (With the nominal file's marks, an inlet-probe offset of 0.03 cm is
/// explained within the marked bounds by a sea-probe offset and a 1.3 % change of Cq, and a
/// leak of 1e-3 m^2/s by the pump flow: `tests/verdicts.rs` and docs/diagnosis.md.)
fn suite_model(root: &std::path::Path) -> (std::path::PathBuf, String) {
    let text = std::fs::read_to_string(root.join("models/padova-flume.toml")).unwrap();
    let cut = text
        .find("[uncertain]")
        .expect("the nominal model marks its uncertain fields");
    let marks: Vec<&str> = text[cut..]
        .lines()
        .filter(|l| {
            l.starts_with("\"weir.weir.discharge_coefficient\"")
                || l.starts_with("\"orifice.inlet.area_m2\"")
                || l.starts_with("\"pump.pump.flow_m3_s\"")
        })
        .collect();
    assert_eq!(marks.len(), 3);
    let own = format!("{}[uncertain]\n{}\n", &text[..cut], marks.join("\n"));
    let path = std::env::temp_dir().join(format!("diag-suite-model-{}.toml", std::process::id()));
    std::fs::write(&path, &own).unwrap();
    (path, text)
}

fn run_suite(seed_offset: u64) {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let (model, text) = suite_model(&root);
    let mut right = 0;
    let mut effect_cases = 0;
    let mut false_alarms = 0;
    let mut none_cases = 0;
    let mut table = String::new();
    for (i, mut case) in suite(1440.0).into_iter().enumerate() {
        case.seed += seed_offset;
        let p = std::env::temp_dir().join(format!("diag-suite-{seed_offset}-{i}.csv"));
        std::fs::write(&p, generate(&text, &case).unwrap().to_csv()).unwrap();
        let req = Request::new(model.clone(), p.clone(), "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]");
        let r = diagnose(&req).unwrap();
        let _ = std::fs::remove_file(&p);
        // the effect named first, if it survives the backward re-checks to the final model
        let named: Vec<String> = r
            .ladder
            .last()
            .map(|x| {
                x.model
                    .effects
                    .iter()
                    .map(|e| format!("{} at {}", e.name(), e.place))
                    .collect()
            })
            .unwrap_or_default();
        let first = r
            .first_named()
            .map(|x| x.added.clone())
            .unwrap_or_else(|| "nothing".into());
        match expected(&case.name) {
            Some(want) => {
                effect_cases += 1;
                // right: the first rung, or the runner-up the report names as one the held-out
                // data cannot tell from it (an ambiguity is an answer: "X or Y, and this
                // experiment would tell them apart")
                let twin = r
                    .first_named()
                    .and_then(|x| x.ambiguous_with.clone())
                    .unwrap_or_default();
                if first.starts_with(want) || twin.starts_with(want) {
                    right += 1;
                }
            }
            None => {
                none_cases += 1;
                if !r.ladder.is_empty() {
                    false_alarms += 1;
                }
            }
        }
        let sig = signature_in_noise_units(&text, &case).unwrap();
        table.push_str(&format!(
            "{:<20} signature/noise [{:.2}, {:.2}, {:.2}] -> {first} (final: {named:?}; ambiguous with {:?})\n",
            case.name, sig[0], sig[1], sig[2], r.first_named().and_then(|x| x.ambiguous_with.clone())
        ));
    }
    eprintln!("{table}");
    assert!(none_cases >= 3 && effect_cases + none_cases >= 12);
    assert_eq!(false_alarms, 0, "{table}");
    assert!(right >= 10, "{right} of {effect_cases} right\n{table}");
}

/// Timing of a 2-hour recording at 10 Hz against the whole library (the criterion bench
/// `DIAG_BENCH_LONG=1 cargo bench -p bench-rig --bench diagnose` measures the same); run with `--ignored`.
#[test]
#[ignore]
fn two_hour_recording_wall_time() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let model = root.join("models/padova-flume.toml");
    let text = std::fs::read_to_string(&model).unwrap();
    let p = std::env::temp_dir().join("diag-2h.csv");
    std::fs::write(&p, generate(&text, &suite(7200.0)[0]).unwrap().to_csv()).unwrap();
    let req = Request::new(model, p, "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]");
    let r = diagnose(&req).unwrap();
    eprintln!(
        "2 h recording: {:.1} s wall\n{}",
        r.wall_time_s,
        r.terminal_summary()
    );
    assert!(r
        .ladder
        .first()
        .is_some_and(|x| x.added.starts_with("backlash")));
}
