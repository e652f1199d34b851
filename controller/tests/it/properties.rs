//! Property tests of the controller crate's public contract.
//!
//! The `no_std` build is checked separately: `cargo build -p controller --no-default-features`.

use controller::derivative::{
    Algebraic, DerivativeEstimator, Discretisation, Estimator, Levant, ESTIMATOR_WINDOW_MAX,
};
use controller::model_free::{Kind, ModelFree, ModelFreeGains};
use controller::pi::{Pi, PiGains};
use controller::reference::{M2M4Tide, Reference, Sinusoid};
use controller::tuning::{ipi_equivalent, ipi_from_rule, IpiRule};
use controller::{ActuatorLimits, Controller, RefSample, Seconds, Steps};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

/// proptest's settings with `cases` cases, failures saved beside this file in
/// `properties.proptest-regressions` (and read back from there first). proptest's default
/// would look for `tests/proptest-regressions/properties.txt` instead, because this file's
/// folder holds the binary's `main.rs`.
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::with_cases(cases)
    }
}

fn rs(y: f64, dy: f64) -> RefSample {
    RefSample {
        y_cm: y,
        dy_cm_per_s: dy,
    }
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        Just(Kind::IP),
        Just(Kind::IPI),
        Just(Kind::IPD),
        Just(Kind::IPID)
    ]
}

fn estimator() -> impl Strategy<Value = Estimator> {
    prop_oneof![
        (2usize..=ESTIMATOR_WINDOW_MAX).prop_map(|n| Algebraic::new(n).unwrap().into()),
        (1e-3f64..10.0).prop_map(|l| Levant::new(l, Discretisation::Explicit).unwrap().into()),
        (1e-3f64..10.0).prop_map(|l| Levant::new(l, Discretisation::Implicit).unwrap().into()),
    ]
}

fn mf_gains() -> impl Strategy<Value = ModelFreeGains> {
    (1e-4f64..1e-1, 1.0f64..1e4, 0.1f64..100.0, 0.0f64..10.0).prop_map(|(a, kp, ti, td)| {
        ModelFreeGains {
            alpha_cm_per_s_step: a,
            kp_steps_per_cm: kp,
            ti_s: ti,
            td_s: td,
        }
    })
}

fn pi_gains() -> impl Strategy<Value = PiGains> {
    (1.0f64..2e5, 0.1f64..100.0).prop_map(|(kp, ti)| PiGains {
        kp_steps_per_cm: kp,
        ti_s: ti,
    })
}

fn limits() -> impl Strategy<Value = ActuatorLimits> {
    (
        -1_000_000i64..=0,
        0i64..=2_000_000,
        prop_oneof![1.0f64..1e5, Just(f64::INFINITY)],
    )
        .prop_map(|(min, span, rate)| ActuatorLimits {
            min: Steps(min),
            max: Steps(min + span),
            max_rate_steps_per_s: rate,
        })
}

/// A random input sequence: (y, r, dr, dt) per update.
fn inputs(len: usize) -> impl Strategy<Value = Vec<(f64, f64, f64, f64)>> {
    prop::collection::vec(
        (
            -100.0f64..100.0,
            -100.0f64..100.0,
            -10.0f64..10.0,
            1e-3f64..1.0,
        ),
        1..len,
    )
}

/// Either controller, so every property covers both.
fn controllers() -> impl Strategy<Value = (Box<dyn ControllerDbg>, ActuatorLimits)> {
    let mf = (kind(), mf_gains(), estimator(), limits()).prop_map(|(k, g, e, l)| {
        (
            Box::new(ModelFree::new(k, g, e, l).unwrap()) as Box<dyn ControllerDbg>,
            l,
        )
    });
    let pi = (pi_gains(), limits(), prop::option::of(0.01f64..=1.0)).prop_map(|(g, l, tt)| {
        let mut c = Pi::new(g, l).unwrap();
        if let Some(frac) = tt {
            c = c.with_tracking_time(frac * g.ti_s).unwrap();
        }
        (Box::new(c) as Box<dyn ControllerDbg>, l)
    });
    prop_oneof![mf, pi]
}

trait ControllerDbg: Controller + std::fmt::Debug {
    fn boxed_clone(&self) -> Box<dyn ControllerDbg>;
}
impl<T: Controller + std::fmt::Debug + Clone + 'static> ControllerDbg for T {
    fn boxed_clone(&self) -> Box<dyn ControllerDbg> {
        Box::new(self.clone())
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn output_always_within_position_and_rate_limits(
        (mut c, lim) in controllers(),
        u0_frac in 0.0f64..=1.0,
        seq in inputs(300),
    ) {
        let span = (lim.max.0 - lim.min.0) as f64;
        let u0 = Steps(lim.min.0 + (u0_frac * span) as i64);
        c.reset(u0, seq[0].0);
        let mut prev = u0;
        for &(y, r, dr, dt) in &seq {
            let o = c.update(y, rs(r, dr), Seconds(dt));
            prop_assert!(o.sample_valid);
            prop_assert!(o.u >= lim.min && o.u <= lim.max, "{o:?}");
            let bound = (lim.max_rate_steps_per_s * dt).floor();
            prop_assert!(((o.u.0 - prev.0) as f64).abs() <= bound, "{o:?} prev {prev:?} bound {bound}");
            prop_assert!(o.u_unlimited.is_finite());
            prev = o.u;
        }
    }

    /// Invalid samples are transparent: a controller that also received NaN/inf samples (and
    /// bad `dt`s) behaves exactly like one that never saw them, and holds its command on them.
    #[test]
    fn nan_inputs_never_change_the_command_nor_the_state(
        (mut c, _lim) in controllers(),
        seq in inputs(200),
        bad in prop::collection::vec((0usize..5, any::<bool>()), 200),
    ) {
        c.reset(Steps(0), 0.0);
        let mut twin = c.boxed_clone();
        let mut last = Steps(0);
        let mut n_bad = 0;
        for (i, &(y, r, dr, dt)) in seq.iter().enumerate() {
            let (which, inject) = bad[i];
            if inject {
                let (by, br, bdr, bdt) = match which {
                    0 => (f64::NAN, r, dr, dt),
                    1 => (y, f64::INFINITY, dr, dt),
                    2 => (y, r, f64::NAN, dt),
                    3 => (y, r, dr, f64::NAN),
                    _ => (f64::NEG_INFINITY, r, dr, 0.0),
                };
                let o = c.update(by, rs(br, bdr), Seconds(bdt));
                n_bad += 1;
                prop_assert!(!o.sample_valid);
                prop_assert_eq!(o.u, last);
                prop_assert!(!o.u_unlimited.is_nan());
            }
            let o = c.update(y, rs(r, dr), Seconds(dt));
            let ot = twin.update(y, rs(r, dr), Seconds(dt));
            prop_assert_eq!(o, ot);
            last = o.u;
        }
        prop_assert_eq!(c.invalid_samples(), n_bad);
        prop_assert_eq!(twin.invalid_samples(), 0);
    }

    /// Pins integral windup: starting at the end stop, 10 000 updates with the reference far
    /// out of reach, then a reachable reference on the other side: the command must leave the
    /// limit at once. (Starting at the stop means nothing is integrated before saturation, so
    /// whatever keeps the command stuck was accumulated while saturated, i.e. windup.)
    #[test]
    fn integral_windup_bounded_under_sustained_saturation(
        (mut c, lim) in controllers(),
        high in any::<bool>(),
        far_cm in 1.0f64..1.0e4,
    ) {
        let y = 33.5;
        let limit = if high { lim.max } else { lim.min };
        c.reset(limit, y);
        let far = if high { far_cm } else { -far_cm };
        let dt = Seconds(0.1);
        for _ in 0..10_000 {
            let o = c.update(y, rs(y + far, 0.0), dt);
            prop_assert_eq!(o.u, limit);
        }
        let back = if high { -0.5 } else { 0.5 };
        let o = c.update(y, rs(y + back, 0.0), dt);
        let moved_inward = if high { o.u < limit } else { o.u > limit };
        prop_assert!(
            moved_inward || lim.max_step_per_period(dt) == 0.0 || lim.min == lim.max,
            "still at the limit after the reference came back: {:?}", o
        );
    }

    /// F must be computed from the command actually applied (limited, rounded), never from
    /// the law's raw value.
    #[test]
    fn f_hat_uses_the_applied_command(
        k in kind(),
        g in mf_gains(),
        est in estimator(),
        lim in limits(),
        seq in inputs(200),
    ) {
        let mut c = ModelFree::new(k, g, est, lim).unwrap();
        c.reset(lim.min, seq[0].0);
        let mut applied = lim.min;
        for &(y, r, dr, dt) in &seq {
            let o = c.update(y, rs(r, dr), Seconds(dt));
            let expect = o.dy_hat_cm_per_s - g.alpha_cm_per_s_step * applied.0 as f64;
            prop_assert!((o.f_hat_cm_per_s - expect).abs() <= 1e-9 * (1.0 + expect.abs()));
            applied = o.u;
        }
    }

    /// The unsaturated i-PI with a backward-difference derivative is the incremental
    /// PI + double integrator of `ipi_equivalent`, update for update.
    #[test]
    fn unsaturated_ipi_equals_its_expanded_pi_double_integrator(
        g in mf_gains(),
        h in 0.01f64..1.0,
        y0 in -10.0f64..10.0,
        r0 in -10.0f64..10.0,
        seq in prop::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 1..200),
    ) {
        let lim = ActuatorLimits {
            min: Steps(-(1i64 << 52)),
            max: Steps(1i64 << 52),
            max_rate_steps_per_s: f64::INFINITY,
        };
        let est: Estimator = Algebraic::new(2).unwrap().into();
        let mut c = ModelFree::new(Kind::IPI, g, est, lim).unwrap();
        let u0 = Steps(12_345);
        c.reset(u0, y0);
        let eq = ipi_equivalent(&g, Seconds(h));
        let (mut u_prev, mut e_prev, mut integral, mut r_prev) = (u0, r0 - y0, 0.0, r0);
        for &(y, r) in &seq {
            let dr = (r - r_prev) / h;
            let o = c.update(y, rs(r, dr), Seconds(h));
            let e = r - y;
            integral += e * h;
            let raw = u_prev.0 as f64
                + eq.kp_steps_per_cm * (e - e_prev)
                + eq.ki_steps_per_cm_s * h * e
                + eq.kii_steps_per_cm_s2 * h * integral;
            let scale = 1.0 + raw.abs() + eq.kp_steps_per_cm * 20.0;
            prop_assert!((o.u_unlimited - raw).abs() <= 1e-9 * scale, "{} vs {}", o.u_unlimited, raw);
            // Same rounding of (numerically) the same value: identical commands unless the two
            // values straddle a half step, which a 1e-9 agreement makes vanishingly rare.
            let u = Steps(raw.round() as i64);
            if ((raw - raw.floor()) - 0.5).abs() > 1e-6 * scale {
                prop_assert_eq!(o.u, u);
            }
            prop_assert!(!o.saturated);
            u_prev = o.u;
            e_prev = e;
            r_prev = r;
        }
    }

    #[test]
    fn algebraic_estimator_is_exact_on_ramps(
        window in 2usize..=64,
        slope in -100.0f64..100.0,
        intercept in -100.0f64..100.0,
        dt in 1e-3f64..1.0,
        extra in 0usize..200,
    ) {
        let mut a = Algebraic::<64>::new(window).unwrap();
        a.reset(intercept);
        for k in 1..=(window + extra) {
            let v = a.update(intercept + slope * dt * k as f64, Seconds(dt));
            let tol = 1e-8 * (1.0 + slope.abs() + intercept.abs() / (dt * window as f64));
            prop_assert!((v - slope).abs() <= tol, "k={} v={} slope={}", k, v, slope);
        }
    }

    #[test]
    fn m2m4_range_is_exact_and_derivative_matches_finite_differences(
        mean in -50.0f64..50.0,
        range in 0.01f64..10.0,
        period in 10.0f64..50_000.0,
        ratio in 0.0f64..0.5,
        psi in 0.0f64..360.0,
    ) {
        let tide = M2M4Tide::new(mean, range, period, ratio, psi).unwrap();
        let hi = tide.sample(Seconds(tide.high_water_s())).y_cm;
        let lo = tide.sample(Seconds(tide.low_water_s())).y_cm;
        prop_assert!((hi - lo - range).abs() <= 1e-9 * range.max(1.0), "range {}", hi - lo);
        prop_assert!(((hi + lo) / 2.0 - mean).abs() <= 1e-9 * (1.0 + mean.abs()));
        let slack = 1e-12 * (1.0 + mean.abs() + range);
        let w = 2.0 * std::f64::consts::PI / period;
        let dscale = tide.a2_cm() * w * (1.0 + 2.0 * ratio);
        let n = 20_000;
        for i in 0..n {
            let t = period * i as f64 / n as f64;
            let s = tide.sample(Seconds(t));
            // The computed extrema are the true ones: no sample beyond them.
            prop_assert!(s.y_cm <= hi + slack && s.y_cm >= lo - slack, "t={} y={}", t, s.y_cm);
            if i % 100 == 0 {
                let h = period * 1e-5;
                let fd = (tide.sample(Seconds(t + h)).y_cm - tide.sample(Seconds(t - h)).y_cm) / (2.0 * h);
                prop_assert!((fd - s.dy_cm_per_s).abs() <= 1e-6 * dscale, "t={} fd={} d={}", t, fd, s.dy_cm_per_s);
            }
        }
        // Asymmetry: flood (psi near 90) rises faster, ebb (near 270) falls faster.
        if ratio > 0.01 && (psi - 90.0).abs() < 45.0 {
            prop_assert!(tide.rise_duration_s() < tide.fall_duration_s());
        }
        if ratio > 0.01 && (psi - 270.0).abs() < 45.0 {
            prop_assert!(tide.rise_duration_s() > tide.fall_duration_s());
        }
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Sanity check of the tracking test above: with alpha three times too small
    /// (b/alpha = 3 > alpha_ratio_bound(0) = 2) the same loop does not track.
    #[test]
    fn ipi_with_alpha_beyond_the_ratio_bound_fails_to_track(tau in 0.5f64..5.0, b in 1e-4f64..1e-2) {
        let h = 0.1;
        let rule = IpiRule { input_gain_cm_per_s_step: b, noise_sigma_cm: 1e-3, delay_s: 0.0, h: Seconds(h), max_rate_steps_per_s: 1e9 };
        let mut g = ipi_from_rule(&rule).unwrap().gains;
        g.alpha_cm_per_s_step = b / 3.0;
        let mut c = ModelFree::new(Kind::IPI, g, Algebraic::new(2).unwrap().into(), ActuatorLimits {
            min: Steps(-100_000_000), max: Steps(100_000_000), max_rate_steps_per_s: 1e9,
        }).unwrap();
        let reference = Sinusoid::new(33.5, 0.75, 200.0, 0.0).unwrap();
        let mut y = 33.5;
        let u0 = Steps(((y - 20.0) / (tau * b)).round() as i64);
        c.reset(u0, y);
        let decay = (-h / tau).exp();
        let mut worst: f64 = 0.0;
        for k in 0..4000 {
            let r = reference.sample(Seconds(k as f64 * h));
            worst = worst.max((r.y_cm - y).abs());
            let u = c.update(y, r, Seconds(h)).u;
            let y_inf = 20.0 + tau * b * u.0 as f64;
            y = y_inf + (y - y_inf) * decay;
        }
        prop_assert!(worst > 0.03, "worst {}", worst);
    }

    /// Levant's differentiator on sinusoids whose second derivative stays within L/2
    /// converges, after a transient, to within a few L dt of the true derivative (the sampled
    /// differentiator's accuracy is O(L dt), Levant 1998), for both discretisations.
    #[test]
    fn levant_converges_on_smooth_signals(
        l in 0.1f64..10.0,
        amp_frac in 0.05f64..1.0,
        omega in 0.2f64..2.0,
        phase in 0.0f64..6.3,
        offset in -50.0f64..50.0,
        implicit in any::<bool>(),
    ) {
        let disc = if implicit { Discretisation::Implicit } else { Discretisation::Explicit };
        let h = 0.01;
        // |y''| = a omega^2 <= L/2.
        let a = amp_frac * 0.5 * l / (omega * omega);
        let y = |t: f64| offset + a * (omega * t + phase).sin();
        let dy = |t: f64| a * omega * (omega * t + phase).cos();
        let mut d = Levant::new(l, disc).unwrap();
        d.reset(y(0.0));
        let transient = 3000; // 30 s
        let mut worst: f64 = 0.0;
        for k in 1..=(transient + 2000) {
            let t = k as f64 * h;
            let z1 = d.update(y(t), Seconds(h));
            if k > transient {
                worst = worst.max((z1 - dy(t)).abs());
            }
        }
        prop_assert!(worst <= 3.0 * l * h, "worst {} bound {}", worst, 3.0 * l * h);
    }

    /// Model-freeness: the i-PI, given only the rule's parameters from b (`ipi_from_rule`) and no
    /// plant model, tracks a sinusoid on a first-order toy plant that exists only here.
    #[test]
    fn ipi_tracks_a_sinusoid_on_an_unknown_first_order_plant(
        tau in 0.5f64..5.0,
        // one step moves the equilibrium level by tau b <= 5e-3 cm, well below the tolerance
        b in 1e-5f64..1e-3,
        period in 120.0f64..600.0,
        y_base in 20.0f64..32.5, // below the lowest reference level: u stays > 0
        use_levant in any::<bool>(),
    ) {
        // Toy plant dy/dt = -(y - y_base)/tau + b u, integrated exactly over each ZOH period.
        let h = 0.1;
        let rule = IpiRule { input_gain_cm_per_s_step: b, noise_sigma_cm: 1e-3, delay_s: 0.0, h: Seconds(h), max_rate_steps_per_s: 1e9 };
        let g = ipi_from_rule(&rule).unwrap().gains;
        // The rule keeps b/alpha = 3 h w_n inside the discrete stability bound.
        prop_assert!(b / g.alpha_cm_per_s_step < controller::tuning::alpha_ratio_bound(0));
        let est: Estimator = if use_levant {
            Levant::new(1.0, Discretisation::Implicit).unwrap().into()
        } else {
            Algebraic::new(2).unwrap().into()
        };
        let mut c = ModelFree::new(Kind::IPI, g, est, ActuatorLimits {
            min: Steps(0), max: Steps(100_000_000), max_rate_steps_per_s: 1e9,
        }).unwrap();
        let reference = Sinusoid::new(33.5, 0.75, period, 0.0).unwrap();
        // Start at the equilibrium of the reference's initial level.
        let mut y = 33.5;
        let u0 = Steps(((y - y_base) / (tau * b)).round() as i64);
        let mut u = u0;
        c.reset(u0, y);
        let decay = (-h / tau).exp();
        let steps = (2.0 * period / h) as usize;
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            let t = k as f64 * h;
            let r = reference.sample(Seconds(t));
            if k as f64 * h > period {
                worst = worst.max((r.y_cm - y).abs());
            }
            u = c.update(y, r, Seconds(h)).u;
            let y_inf = y_base + tau * b * u.0 as f64;
            y = y_inf + (y - y_inf) * decay;
        }
        let _ = u;
        // 4 % of the 0.75 cm amplitude. The residual is the one-period lag of the F estimate seen
        // through the deliberately slow (n_lag = 5) error dynamics; a wrong alpha (b/alpha
        // outside the stability bound) diverges.
        prop_assert!(worst < 0.03, "worst tracking error {} cm", worst);
    }
}

#[test]
fn levant_estimator_enum_and_trait_agree() {
    let mut a = Levant::new(1.0, Discretisation::Implicit).unwrap();
    let mut b: Estimator = a.into();
    a.reset(1.0);
    b.reset(1.0);
    for k in 0..100 {
        let y = (k as f64 * 0.05).sin();
        assert_eq!(a.update(y, Seconds(0.05)), b.update(y, Seconds(0.05)));
    }
}
