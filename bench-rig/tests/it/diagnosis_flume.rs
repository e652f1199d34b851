//! The flume family: the fast reimplementation agrees with plant_emulator on the nominal model,
//! and the generator is deterministic.
use bench_rig::conceal::own::{generate, suite};
use diagnosis::flume::{Flume, Present};
use diagnosis::model::{Experiment, Rig};
use plant_emulator::{parse_model, Seconds, Steps};

fn model_text() -> String {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    std::fs::read_to_string(root.join("models/padova-flume.toml")).unwrap()
}

#[test]
fn flume_agrees_with_plant_emulator() {
    let text = model_text();
    let plant = parse_model(&text, "padova-flume").unwrap();
    let (mut st, hold) = plant.equilibrium(33.5, 1).unwrap();
    let names = plant.truth_channels();
    let lagoon = names.iter().position(|c| c.name == "lagoon.level").unwrap();
    let sea = names.iter().position(|c| c.name == "sea.level").unwrap();
    let mut truth = vec![0.0; names.len()];
    let n = 3000;
    let (mut t, mut u, mut y_lagoon, mut y_sea, mut crest) =
        (vec![], vec![], vec![], vec![], vec![]);
    for k in 0..n {
        let tk = k as f64 * 0.1;
        // a slow sinusoid plus a fast square component: 0.4 mm and 0.1 mm of crest travel
        let cmd = hold.0 as f64
            + 8000.0 * (tk / 40.0).sin()
            + if (k / 37) % 2 == 0 { 2000.0 } else { -2000.0 };
        plant.truth(&st, &mut truth);
        t.push(tk);
        u.push(cmd.round());
        y_lagoon.push(truth[lagoon]);
        y_sea.push(truth[sea]);
        crest.push(st.crest_travel_mm());
        plant.step(&mut st, Steps(cmd.round() as i64), Seconds(0.1));
    }
    let true_crest = crest.clone();
    let ex = Experiment {
        name: "x".into(),
        t_s: t,
        u,
        y: vec![y_lagoon.clone(), true_crest, y_sea.clone()],
        train: vec![true; n],
        segment_starts: vec![0],
    };
    let rig = Flume::new(&plant, &text, "padova-flume", vec![ex], Present::ALL, 2).unwrap();
    let mut th: Vec<f64> = rig.base_params().iter().map(|p| p.value).collect();
    let k = th.len();
    th[k - 2] = y_sea[0] * 0.01;
    th[k - 1] = y_lagoon[0] * 0.01;
    let mut out = Vec::new();
    rig.simulate(&[], &th, &mut out).unwrap();
    let max_dev = out[0][0]
        .iter()
        .zip(&y_lagoon)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("max |lagoon level difference| = {max_dev:e} cm");
    // the level swings by ~0.1 cm; the reimplementation must agree to 1/10 of the probe noise
    assert!(
        max_dev < 1e-3,
        "max |lagoon level difference| = {max_dev} cm"
    );
    // the drive replay is plant-emulator's own reduced pulse generator, ticking at 5 ms instead
    // of the model file's 1 ms: the crest agrees to a small fraction of the potentiometer's
    // 0.01 mm noise once the plant's drive, which starts at the equilibrium's hold, has reached
    // the first command (the replay starts at rest on it)
    let crest_dev = out[0][1][10..]
        .iter()
        .zip(&crest[10..])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("max |crest difference| = {crest_dev:e} mm");
    let crest_rms = (out[0][1][10..]
        .iter()
        .zip(&crest[10..])
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / (n - 10) as f64)
        .sqrt();
    eprintln!("RMS crest difference = {crest_rms:e} mm");
    assert!(crest_dev < 3e-3, "max |crest difference| = {crest_dev} mm");
    assert!(crest_rms < 1e-3, "RMS crest difference = {crest_rms} mm");
    let swing = y_lagoon.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - y_lagoon.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(
        swing > 0.02,
        "the test must move the level: swing {swing} cm"
    );
}

#[test]
fn generator_is_seeded_and_deterministic() {
    let text = model_text();
    let case = &suite(120.0)[0];
    let a = generate(&text, case).unwrap().to_csv();
    let b = generate(&text, case).unwrap().to_csv();
    assert_eq!(a, b);
    let mut other = case.clone();
    other.seed += 1;
    assert_ne!(a, generate(&text, &other).unwrap().to_csv());
}
