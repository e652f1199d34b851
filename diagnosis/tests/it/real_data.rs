//! Acceptance on the real benchmarks shipped under data/: fit and select on the estimation
//! record only, then score the benchmark's own test record once, untouched.
use diagnosis::engine::FittedModel;
use diagnosis::{diagnose, DiagnoseError, Request};

/// Cascaded Tanks: estimation uEst/yEst (rungs chosen on its last 30 %, the library default),
/// untouched test uVal/yVal.
fn tanks_request() -> Request {
    let mut req = Request::new(
        testkit::repo().join("models/cascaded-tanks.toml"),
        testkit::repo().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.test_columns = Some("u=uVal[V],y=yVal[V]".into());
    req.sample_time_s = Some(4.0);
    req
}

/// EMPS: estimation DATA_EMPS (alternate 2 s blocks held out), untouched test DATA_EMPS_PULSES.
fn emps_request() -> Request {
    let mut req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    req.test_recording = Some(testkit::repo().join("data/emps/DATA_EMPS_PULSES.csv"));
    req.test_columns = Some("t=t[s],u=vir[V],q=qm[m]".into());
    req
}

#[test]
fn cascaded_tanks_chosen_on_uest_alone_names_nothing_and_scores_yval_untouched_under_0_80_v() {
    let r = diagnose(&tanks_request()).unwrap();
    eprintln!("{}", r.terminal_summary());
    // the fixed rule admits no rung on the last 30 % of uEst/yEst (the lower rim reaches
    // held-out z 1.47, under 1.645; the upper rim's z 2.08 comes with an interval that reaches
    // no rim at all): the final model is the recalibrated baseline,
    // and since that is far above the sensor's noise the verdict says the library does not
    // explain it
    assert!(r.ladder.is_empty(), "{:?}", r.verdict);
    assert_eq!(r.verdict.kind(), "unexplained", "{:?}", r.verdict);
    let test = r.test.as_ref().expect("a test section");
    assert_eq!(test.samples, vec![1024]);
    assert!(test.final_effects.is_empty(), "{:?}", test.final_effects);
    // the untouched figure: 0.766 V on yVal; bound 0.80 V (margin 0.034 V, 4 %)
    let untouched = test.rms_final[0];
    assert!(
        untouched.is_finite() && untouched <= 0.80,
        "yVal RMS {untouched} V"
    );
    // localisation of the baseline residual on uEst/yEst: the top tenth of the level holds
    // 43 % of the energy in 10 % of the time (z 2.9, under the flagging z of 3); the
    // change-point scan finds the probe's isolated upward steps at falling level near 5 V
    let top = r.localisation[0]
        .findings
        .iter()
        .find(|f| f.what.contains("(top tenth)") && f.what.contains("level y above"))
        .expect("top-tenth level regime");
    assert!(top.energy_share > 3.0 * top.time_share, "{top:?}");
    let groups = diagnosis::localise::step_groups(&r.localisation[0].steps);
    let falling = groups
        .iter()
        .find(|g| g.0 == "upward steps at falling level")
        .expect("steps at falling level");
    assert!(
        falling.1 >= 2 && falling.3 > 4.0 && falling.4 < 6.0,
        "{groups:?}"
    );
    let dir = testkit::tmp("diag-tanks-test");
    let files = diagnosis::write_outputs(&r, &dir).unwrap();
    assert!(files.iter().all(|f| f.exists()));
    let json = std::fs::read_to_string(dir.join("report.json")).unwrap();
    assert!(json.contains("\"test\"") && json.contains("untouched: never seen"));
}

/// The Cascaded Tanks' component model on uEst/yEst with the last 30 % held out, as
/// `diagnose` builds it.
fn tanks_on_uest_last_30_percent_held_out() -> diagnosis::network::Network {
    use diagnosis::network::{experiments, load, Network};
    let mut req = Request::new(
        testkit::repo().join("models/cascaded-tanks.toml"),
        testkit::repo().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.sample_time_s = Some(4.0);
    let text = std::fs::read_to_string(&req.model).unwrap();
    let plant = load(&text, "cascaded-tanks.toml").unwrap();
    let (exps, mapped, _) = experiments(&req, &plant).unwrap();
    Network::new(&plant, exps, &mapped, "cascaded-tanks.toml").unwrap()
}

/// Why the ladder stops at once on the Cascaded Tanks: the first round's candidates, which a
/// report does not list when none passes (the report keeps accepted rungs only). Same fits and
/// tests as the ladder's first round, on the same split (the last 30 % of uEst/yEst held out).
#[test]
fn cascaded_tanks_no_first_rung_candidate_meets_the_rule_on_the_last_30_percent_of_uest() {
    use diagnosis::engine::{self, null_excluded, paired_z, EngineOptions};
    use diagnosis::model::Rig;
    use diagnosis::problem::Problem;
    let rig = tanks_on_uest_last_30_percent_held_out();
    let p = Problem::new(&rig);
    let o = EngineOptions::default();
    let base = engine::recalibrate(&p, o.lm).unwrap();
    let base_h2 = p.residuals(&[], &base.theta).unwrap().heldout_w2;
    let bp = rig.base_params();
    let mut passing = Vec::new();
    for eff in rig.library() {
        let effs = vec![eff.clone()];
        let mut theta0 = base.theta.clone();
        theta0.extend(eff.params.iter().map(|q| q.value));
        let Ok(m) = p.fit(&effs, &bp, &theta0, o.lm) else {
            continue;
        };
        let z = paired_z(&base_h2, &p.residuals(&effs, &m.theta).unwrap().heldout_w2);
        let gain = 1.0 - m.heldout_wmse / base.heldout_wmse;
        let (aic_ok, ci_ok) = (m.aic < base.aic - 2.0, null_excluded(&m));
        eprintln!(
            "{:<38} {:<22.22} held-out {:.3} V  z {z:5.2}  gain {:5.1} %  AIC {:+7.1}  null excluded {ci_ok}",
            eff.name(), eff.place, m.heldout_rms[0], 100.0 * gain, m.aic - base.aic
        );
        if z > o.min_z_step && gain > o.min_rel_gain && aic_ok && ci_ok {
            passing.push(eff.name());
        }
    }
    eprintln!("baseline held-out {:.3} V", base.heldout_rms[0]);
    assert!(passing.is_empty(), "{passing:?}");
}

/// Relative distance of a fitted value to a published one.
fn rel(fitted: f64, published: f64) -> f64 {
    (fitted - published).abs() / published.abs()
}

/// The fitted value of parameter `name`.
fn value(m: &FittedModel, name: &str) -> f64 {
    m.params.iter().find(|p| p.name == name).unwrap().value
}

/// The symmetric EMPS model (after the offset rung) against the published IDIM-LS values
/// (Janot, Gautier, Brunot 2019): 0.16 %, 0.78 %, 0.92 %, 3.8 %; bounds 2 %, offset 5 %.
fn symmetric_within_published(sym: &FittedModel) {
    for (n, published, bound) in [
        ("mass_kg", 95.1089, 0.02),
        ("fv_n_s_per_m", 203.5034, 0.02),
        ("fc_n", 20.3935, 0.02),
        ("offset_n", -3.1648, 0.05),
    ] {
        let d = rel(value(sym, n), published);
        eprintln!(
            "symmetric {n}: {:.4} vs {published}: {:.2} %",
            value(sym, n),
            100.0 * d
        );
        assert!(
            d < bound,
            "{n} = {} vs published {published}",
            value(sym, n)
        );
    }
}

/// The final EMPS model (asymmetric, offset dropped) against the published asymmetric model:
/// M 95.15 kg, Fv+ 166.7, Fc+ 20.14, Fv- 240.4, Fc- 20.63; every distance under 1.6 %, bound 2 %.
fn asymmetric_within_published(fin: &FittedModel) {
    let (fv, fc) = (value(fin, "fv_n_s_per_m"), value(fin, "fc_n"));
    let asym = [
        ("M", value(fin, "mass_kg"), 95.15),
        ("Fv+", fv, 166.7),
        ("Fc+", fc, 20.14),
        ("Fv-", fv + value(fin, "dfv_negative_n_s_per_m"), 240.4),
        ("Fc-", fc + value(fin, "dfc_negative_n"), 20.63),
    ];
    for (n, fitted, published) in asym {
        let d = rel(fitted, published);
        eprintln!(
            "asymmetric {n}: {fitted:.4} vs {published}: {:.2} %",
            100.0 * d
        );
        assert!(d < 0.02, "{n} = {fitted} vs published {published}");
    }
}

#[test]
fn emps_names_coulomb_viscous_offset_then_asymmetry_within_two_percent_and_scores_pulses_untouched()
{
    let r = diagnose(&emps_request()).unwrap();
    eprintln!("{}", r.terminal_summary());
    let names: Vec<&str> = r.ladder.iter().map(|x| x.added.as_str()).collect();
    let pos = |s: &str| names.iter().position(|n| n.starts_with(s));
    let (c, v, o, a) = (
        pos("Coulomb"),
        pos("viscous"),
        pos("force offset"),
        pos("asymmetric"),
    );
    assert!(c.is_some() && v.is_some() && o.is_some(), "{names:?}");
    assert_eq!(
        a,
        Some(3),
        "asymmetric friction is the next rung: {names:?}"
    );
    symmetric_within_published(&r.ladder[c.unwrap().max(v.unwrap()).max(o.unwrap())].model);
    asymmetric_within_published(&r.ladder.last().unwrap().model);
    // untouched: the pulses record's force residual, 2.22 N (baseline 38.7 N, force RMS 54 N);
    // bound 2.45 N (margin 10 %)
    let test = r.test.as_ref().expect("a test section");
    eprintln!("{test:?}");
    assert!(test.samples[0] > 2000, "{:?}", test.samples);
    assert!(
        test.rms_final[0] < 2.45,
        "pulses force RMS {} N",
        test.rms_final[0]
    );
    assert!(test.rms_final[0] < 0.1 * test.rms_baseline[0], "{test:?}");
}

#[test]
fn a_test_mapping_that_is_the_estimation_mapping_is_refused_as_not_untouched() {
    let mut req = emps_request();
    req.test_recording = None;
    let err = diagnose(&req).unwrap_err();
    assert!(
        matches!(&err, DiagnoseError::Columns(m) if m.contains("would not be untouched")),
        "{err}"
    );
}

#[test]
fn a_test_recording_without_test_columns_or_with_too_few_rows_is_an_error() {
    let mut req = emps_request();
    req.test_columns = None;
    let err = diagnose(&req).unwrap_err();
    assert!(matches!(&err, DiagnoseError::Columns(m) if m.contains("without test columns")));
    let short = testkit::tmp("diag-short").join("diag-short-test-record.csv");
    let rows: String = (0..5)
        .map(|k| format!("{},0.0,0.0\n", k as f64 * 1e-3))
        .collect();
    std::fs::write(&short, format!("t,qm,vir\n{rows}")).unwrap();
    let mut req = emps_request();
    req.test_recording = Some(short.clone());
    let err = diagnose(&req).unwrap_err();
    assert!(
        matches!(&err, DiagnoseError::NotEnoughData(m) if m.contains("diag-short")),
        "{err}"
    );
}
