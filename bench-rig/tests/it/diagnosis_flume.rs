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

/// A flume rig on 600 s of the own suite's backlash case, the last 30 % held out, in two
/// segments with an unbridged 5 s gap between them (each restarts from the measured levels).
fn rig_on_a_recording() -> (Flume, usize) {
    let text = model_text();
    let plant = parse_model(&text, "padova-flume").unwrap();
    let rec = generate(&text, &suite(600.0)[0]).unwrap();
    let n = rec.t_s.len();
    let t: Vec<f64> = (0..n)
        .map(|k| rec.t_s[k] + if k >= n / 2 { 5.0 } else { 0.0 })
        .collect();
    let ex = Experiment {
        name: "x".into(),
        t_s: t,
        u: rec.u_steps.clone(),
        y: vec![rec.probe_inlet_cm, rec.weir_pot_mm, rec.probe_sea_cm],
        train: (0..n).map(|k| k < n * 7 / 10).collect(),
        segment_starts: vec![0, n / 2],
    };
    let rig = Flume::new(&plant, &text, "padova-flume", vec![ex], Present::ALL, 2).unwrap();
    (rig, n)
}

/// A structure with an effect at every kind of port that changes the hydraulics or their
/// outputs (delay and backlash on the drive, inlet inertia and a sea seiche in the state, a
/// lag on the inlet probe), each away from its null value.
fn busy_structure(rig: &Flume) -> (Vec<diagnosis::effects::Effect>, Vec<f64>) {
    use diagnosis::effects::EffectKind as K;
    let lib = rig.library();
    let pick = |k: K, site: &str| {
        lib.iter()
            .find(|e| e.kind == k && (site.is_empty() || e.site == site))
            .unwrap_or_else(|| panic!("{k:?} at {site:?} in the library"))
            .clone()
    };
    let effects = vec![
        pick(K::TransportDelay, ""),
        pick(K::Backlash, ""),
        pick(K::InletInertia, ""),
        pick(K::SeicheMode, "sea"),
        pick(K::SensorLag, "inlet_probe"),
    ];
    let mut th: Vec<f64> = rig.base_params().iter().map(|p| p.value).collect();
    for e in &effects {
        match e.starts.first() {
            Some(s) => th.extend(s),
            None => th.extend(e.params.iter().map(|p| p.value + 0.1 * (p.hi - p.lo))),
        }
    }
    (effects, th)
}

#[test]
fn a_fit_run_to_the_training_horizon_gives_the_whole_runs_training_residuals_to_the_bit() {
    use diagnosis::model::Horizon;
    use diagnosis::problem::Problem;
    let (rig, n) = rig_on_a_recording();
    let (effects, th) = busy_structure(&rig);
    // the instrument: the short run really stops (nothing after the last training sample) and
    // the structure really acts (its outputs differ from the nominal model's)
    let end = rig.experiments()[0].train_end();
    assert!(end > n / 2 && end < n, "train end {end} of {n}");
    let mut short = Vec::new();
    rig.simulate_to(&effects, &th, Horizon::Train, &mut short)
        .unwrap();
    let inlet = &short[0][0];
    assert!(inlet[end - 1].is_finite() && inlet.get(end).is_none_or(|v| v.is_nan()));
    let nominal: Vec<f64> = rig.base_params().iter().map(|p| p.value).collect();
    let p = Problem::new(&rig);
    let bare = p.residuals(&[], &nominal).unwrap().train_w;
    let whole = p.residuals(&effects, &th).unwrap().train_w;
    assert_ne!(bare, whole);
    let fast = p.train_residuals(&effects, &th).unwrap();
    assert_eq!(whole.len(), fast.len());
    let differ = whole
        .iter()
        .zip(&fast)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    assert_eq!(differ, 0, "{differ} of {} residuals differ", whole.len());
}

#[test]
fn simulations_stepped_together_give_each_lone_runs_numbers_to_the_bit() {
    use diagnosis::model::Horizon;
    let (together, _) = rig_on_a_recording();
    let (alone, _) = rig_on_a_recording();
    let (effects, th) = busy_structure(&together);
    // six parameter vectors (more than one batch of lanes, one of them twice): each of the
    // first five moves a different parameter, hydraulic or of the drive
    let k = th.len();
    let moved: Vec<Vec<f64>> = [0, 1, 2, k - 2, k - 5, 0]
        .iter()
        .enumerate()
        .map(|(j, &i)| {
            let mut t = th.clone();
            t[i] *= 1.0 + 1e-3 * (j % 5 + 1) as f64;
            t
        })
        .collect();
    let refs: Vec<&[f64]> = moved.iter().map(|t| t.as_slice()).collect();
    let mut outs: Vec<Vec<Vec<Vec<f64>>>> = vec![Vec::new(); refs.len()];
    for r in together.simulate_many(&effects, &refs, Horizon::All, &mut outs) {
        r.unwrap();
    }
    assert_ne!(outs[0][0][0], outs[1][0][0], "the instrument: lanes differ");
    for (t, many) in refs.iter().zip(&outs) {
        let mut one = Vec::new();
        alone.simulate(&effects, t, &mut one).unwrap();
        for (a, b) in one[0].iter().zip(&many[0]) {
            let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(
                same,
                "a channel differs between the lone and the batched run"
            );
        }
    }
}
