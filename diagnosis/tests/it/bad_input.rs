//! Bad input gets a clear error naming the problem; nothing panics.
use diagnosis::{diagnose, DiagnoseError, Request};
use std::path::PathBuf;

/// `body` written to a file `name` in a fresh scratch folder of its own.
fn tmp(name: &str, body: &str) -> PathBuf {
    let p = testkit::tmp(&format!("diag-bad-{name}")).join(name);
    std::fs::write(&p, body).unwrap();
    p
}

#[test]
fn column_not_in_recording_is_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=volts[V],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Columns(_)) && e.to_string().contains("volts"),
        "{e}"
    );
}

#[test]
fn unknown_unit_is_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[furlong],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Unit { .. }) && e.to_string().contains("furlong"),
        "{e}"
    );
}

#[test]
fn backwards_time_names_the_line() {
    let mut body = String::from("t,qm,vir\n");
    for k in 0..100 {
        let t = if k == 50 { 0.01 } else { k as f64 * 1e-3 };
        body.push_str(&format!("{t},{},{}\n", k as f64 * 1e-5, 1.0));
    }
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        tmp("time.csv", &body),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(e.to_string().contains("line 52"), "{e}");
}

#[test]
fn model_that_cannot_be_simulated_is_named() {
    let m = tmp("model.toml", "[model]\nfamily = \"cascaded-tanks\"\n[parameters]\nk1_sqrt_v_per_s = 0.05\nk2_sqrt_v_per_s = nan\nk3_sqrt_v_per_s = 0.05\nk4_per_s = 0.05\nsubsteps = 4\n");
    let mut req = Request::new(
        m,
        testkit::repo().join("data/cascaded-tanks/dataBenchmark.csv"),
        "u=uEst[V],y=yEst[V]",
    );
    req.sample_time_s = Some(4.0);
    let e = diagnose(&req).unwrap_err();
    assert!(e.to_string().contains("k2_sqrt_v_per_s"), "{e}");
    let m = tmp("model2.toml", "[model]\nfamily = \"steam-engine\"\n");
    let e = diagnose(&Request::new(
        m,
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s]",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("steam-engine"), "{e}");
}

#[test]
fn missing_port_and_missing_file_are_named() {
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/emps/DATA_EMPS.csv"),
        "t=t[s],u=vir[V]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(e.to_string().contains("`q"), "{e}");
    let req = Request::new(
        testkit::repo().join("models/emps-force.toml"),
        testkit::repo().join("data/nope.csv"),
        "t=t[s],u=vir[V],q=qm[m]",
    );
    assert!(matches!(
        diagnose(&req).unwrap_err(),
        DiagnoseError::Io { .. }
    ));
}

/// A Saint-Venant model file (`[sea] model = "saint-venant"`) is refused with a message, not
/// diagnosed silently with the two-volume equations of the flume family.
#[test]
fn a_saint_venant_model_is_refused_not_diagnosed_as_two_volumes() {
    let mut body = String::from("t_s,u_steps,probe_inlet_cm,weir_pot_mm,probe_sea_cm\n");
    for k in 0..200 {
        body.push_str(&format!("{},1000000,33.5,50.0,33.5\n", k as f64 * 0.1));
    }
    let req = Request::new(
        testkit::repo().join("models/padova-flume-sv.toml"),
        tmp("sv.csv", &body),
        "t=t_s[s],u=u_steps[steps],probe_inlet=probe_inlet_cm[cm],weir_pot=weir_pot_mm[mm],probe_sea=probe_sea_cm[cm]",
    );
    let e = diagnose(&req).unwrap_err();
    assert!(
        matches!(e, DiagnoseError::Model { .. }) && e.to_string().contains("saint-venant"),
        "{e}"
    );
}
