//! Acceptance on the real benchmarks shipped under data/.
use diagnosis::{diagnose, Request};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn cascaded_tanks_names_overflow_and_flags_the_high_band() {
    let mut req = Request::new(
        root().join("models/cascaded-tanks.toml"),
        root().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.holdout_columns = Some("u=uVal[V],y=yVal[V]".into());
    req.sample_time_s = Some(4.0);
    let r = diagnose(&req).unwrap();
    eprintln!("{}", r.terminal_summary());
    let effects = r.verdict.named_effects();
    assert!(
        effects
            .iter()
            .any(|e| e.starts_with("overflow at upper tank")),
        "{effects:?}"
    );
    let high = r.localisation[0]
        .findings
        .iter()
        .find(|f| f.what.contains("level y above") && f.flagged)
        .unwrap();
    assert!(high.flagged, "{high:?}");
    // the change-point scan finds the probe's isolated steps at falling level: the residual
    // jumps where the reading drops ~0.4 V within one sample, near 5 V, after high levels
    let groups = diagnosis::localise::step_groups(&r.localisation[0].steps);
    let falling = groups
        .iter()
        .find(|g| g.0 == "upward steps at falling level")
        .expect("steps at falling level");
    assert!(
        falling.1 >= 5 && falling.3 > 4.0 && falling.4 < 6.0,
        "{groups:?}"
    );
    assert!(
        effects.iter().any(|e| e.starts_with("sensor saturation")),
        "{effects:?}"
    );
    // each rung's effect was admitted with a leading-parameter interval that excluded its
    // null value (the engine's naming rule)
    for rung in &r.ladder {
        let m = &rung.model;
        let e = m.effects.last().unwrap();
        let [lo, hi] = m.params[m.params.len() - e.params.len()].ci95;
        let null = e.params[0].value;
        assert!(
            null < lo || null > hi,
            "{}: null {null} in [{lo}, {hi}]",
            rung.added
        );
    }
    let after = r.heldout_rms_after[0];
    assert!(after < 0.5 * r.heldout_rms_before[0], "{after}");
    // the bar, under the selection rule fixed on the synthetic suite
    assert!(after <= 0.30, "validation RMS {after} V");
    let dir = std::env::temp_dir().join("diag-tanks-test");
    let files = diagnosis::write_outputs(&r, &dir).unwrap();
    assert!(files.iter().all(|f| f.exists()));
}

#[test]
fn emps_names_coulomb_viscous_offset_within_five_percent_then_asymmetry() {
    let req = Request::new(
        root().join("models/emps-force.toml"),
        root().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    let r = diagnose(&req).unwrap();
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
    let sym = &r.ladder[c.unwrap().max(v.unwrap()).max(o.unwrap())].model;
    let get = |n: &str| sym.params.iter().find(|p| p.name == n).unwrap().value;
    for (n, published) in [
        ("mass_kg", 95.1089),
        ("fv_n_s_per_m", 203.5034),
        ("fc_n", 20.3935),
        ("offset_n", -3.1648),
    ] {
        let rel = (get(n) - published).abs() / published.abs();
        assert!(rel < 0.05, "{n} = {} vs published {published}", get(n));
    }
    assert_eq!(
        a,
        Some(3),
        "asymmetric friction is the next rung: {names:?}"
    );
}
