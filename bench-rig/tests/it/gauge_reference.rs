//! The real-tide reference (scenarios/mayport-ebb.toml): the gauge window is de-meaned, scaled
//! to the requested range, time-compressed, and keeps the record's ebb dominance (the level rises
//! for longer than it falls) with a derivative that is the spline's own.

use bench_rig::laws::build_reference;
use bench_rig::scenario::{self, ReferenceSpec};
use controller::reference::Reference;
use std::path::Path;
use wire::Seconds;

#[test]
fn mayport_reference_is_scaled_compressed_and_ebb_dominant() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let sc = scenario::load(&repo.join("scenarios/mayport-ebb.toml")).unwrap();
    let ReferenceSpec::Gauge {
        points,
        mean_cm,
        range_cm,
        compression,
        ..
    } = &sc.file.reference
    else {
        panic!("not a gauge reference")
    };
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    assert!((hi - lo - range_cm).abs() < 1e-9, "range {}", hi - lo);
    let mean = points.iter().map(|p| p.1).sum::<f64>() / points.len() as f64;
    assert!((mean - mean_cm).abs() < 1e-9);
    // Hourly records: consecutive points 3600/compression flume seconds apart.
    assert!((points[1].0 - points[0].0 - 3600.0 / compression).abs() < 1e-9);
    let r = build_reference(&sc.file.reference).unwrap();
    // Extrema of the compressed reference over the run, from sign changes of its derivative.
    let h = 0.1;
    let n = (*sc.file.scenario.duration_s.get_ref() / h) as usize;
    let mut extrema = Vec::new();
    let mut prev = r.sample(Seconds(0.0)).dy_cm_per_s;
    for k in 1..n {
        let s = r.sample(Seconds(k as f64 * h));
        let d = 1e-4;
        let fd = (r.sample(Seconds(k as f64 * h + d)).y_cm
            - r.sample(Seconds(k as f64 * h - d)).y_cm)
            / (2.0 * d);
        assert!(
            (fd - s.dy_cm_per_s).abs() < 1e-6,
            "derivative at {}",
            k as f64 * h
        );
        if s.dy_cm_per_s.signum() != prev.signum() && prev != 0.0 {
            extrema.push((k as f64 * h, s.dy_cm_per_s < 0.0)); // true: a high water
        }
        prev = s.dy_cm_per_s;
    }
    let (mut rise, mut fall) = (Vec::new(), Vec::new());
    for w in extrema.windows(2) {
        let dt = w[1].0 - w[0].0;
        if dt < 60.0 {
            continue; // wiggles of the spline between hourly points, not tides
        }
        if w[1].1 {
            rise.push(dt)
        } else {
            fall.push(dt)
        }
    }
    assert!(
        rise.len() >= 2 && fall.len() >= 2,
        "rise {rise:?} fall {fall:?}"
    );
    let mean_rise = rise.iter().sum::<f64>() / rise.len() as f64;
    let mean_fall = fall.iter().sum::<f64>() / fall.len() as f64;
    assert!(
        mean_rise > mean_fall,
        "rise {mean_rise} s, fall {mean_fall} s: not ebb dominant"
    );
}
