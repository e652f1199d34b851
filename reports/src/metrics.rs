//! Tracking metrics of a closed-loop run, accumulated one control period at a time.
//!
//! With e_k the tracking error at t_k = k h (h the control period, t measured from the start of the
//! run) and u_k the command sent in that period, the integrals are rectangle sums over the
//! sample-and-hold signal (the error is held for one period, as the controller sees it):
//!
//! | metric | definition | unit |
//! |---|---|---|
//! | ITSE | sum t_k e_k^2 h | cm^2 s^2 (the paper prints "cm^2 s") |
//! | ISE | sum e_k^2 h | cm^2 s |
//! | IAE | sum abs(e_k) h | cm s |
//! | ITAE | sum t_k abs(e_k) h | cm s^2 |
//! | RMS | sqrt(ISE / T) | cm |
//! | max abs(e) | over the run, and over t >= transient | cm |
//! | TV(u) | sum abs(u_k - u_(k-1)) | steps travelled |
//! | reversals | sign changes of u_k - u_(k-1), zero moves skipped | count |
//!
//! ITSE weights late errors by t, so it grows with the square of the run length T: every ITSE is
//! reported together with `run_length_s`.

use serde::{Deserialize, Serialize};
use wire::{Seconds, Steps};

/// The metrics of one run. Field names carry their units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingMetrics {
    /// Length of the run over which the integrals were taken \[s\].
    pub run_length_s: f64,
    /// Start of the "after transient" window \[s from the start of the run\].
    pub transient_s: f64,
    /// Number of control periods accumulated.
    pub samples: u64,
    /// Integral of time times squared error, `sum t_k e_k^2 h` \[cm^2 s^2\].
    pub itse_cm2_s2: f64,
    /// Integral of squared error, `sum e_k^2 h` \[cm^2 s\].
    pub ise_cm2_s: f64,
    /// Integral of absolute error, `sum |e_k| h` \[cm s\].
    pub iae_cm_s: f64,
    /// Integral of time times absolute error, `sum t_k |e_k| h` \[cm s^2\].
    pub itae_cm_s2: f64,
    /// RMS of the error over the whole run, `sqrt(ISE / T)` \[cm\].
    pub rms_error_cm: f64,
    /// Largest absolute error over the whole run \[cm\].
    pub max_abs_error_cm: f64,
    /// Largest absolute error from `transient_s` on \[cm\].
    pub max_abs_error_after_transient_cm: f64,
    /// RMS over the window after the transient \[cm\].
    pub rms_error_after_transient_cm: f64,
    /// Total variation of the command, `sum |u_k - u_(k-1)|` \[steps travelled\].
    pub tv_u_steps: f64,
    /// Direction reversals of the command (sign changes of `u_k - u_(k-1)`, zero moves skipped).
    pub reversals: u64,
    /// Samples whose error was not finite; they are excluded from the sums and counted here.
    pub non_finite_errors: u64,
    /// Control periods that start at or after `transient_s` (the "after transient" window).
    pub samples_after_transient: u64,
    /// Of those, the periods whose error was finite: the samples the "after transient" figures
    /// are taken over (0 when the window is empty or every error in it was non-finite).
    pub valid_samples_after_transient: u64,
}

impl TrackingMetrics {
    /// Periods whose error was finite, over the whole run: the samples ITSE, ISE, IAE, ITAE,
    /// RMS and max abs(e) are taken over (`samples - non_finite_errors`).
    pub fn valid_samples(&self) -> u64 {
        self.samples.saturating_sub(self.non_finite_errors)
    }
}

/// Streaming accumulator; `push` once per control period, `finish` at the end.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    transient_s: f64,
    samples: u64,
    itse: f64,
    ise: f64,
    iae: f64,
    itae: f64,
    max_abs: f64,
    max_abs_after: f64,
    ise_after: f64,
    t_after: f64,
    tv: f64,
    reversals: u64,
    last_u: Option<i64>,
    last_dir: i8,
    non_finite: u64,
    run_length: f64,
    samples_after: u64,
    valid_after: u64,
}

impl MetricsAccumulator {
    /// `transient` is the start of the window for the "after transient" figures.
    pub fn new(transient: Seconds) -> Self {
        MetricsAccumulator {
            transient_s: transient.s(),
            samples: 0,
            itse: 0.0,
            ise: 0.0,
            iae: 0.0,
            itae: 0.0,
            max_abs: 0.0,
            max_abs_after: 0.0,
            ise_after: 0.0,
            t_after: 0.0,
            tv: 0.0,
            reversals: 0,
            last_u: None,
            last_dir: 0,
            non_finite: 0,
            run_length: 0.0,
            samples_after: 0,
            valid_after: 0,
        }
    }

    /// Adds the period that starts at `t` and lasts `dt`, with error `e_cm` and command `u`.
    pub fn push(&mut self, t: Seconds, e_cm: f64, u: Steps, dt: Seconds) {
        let (t, dt) = (t.s(), dt.s());
        self.samples += 1;
        self.run_length += dt;
        if let Some(prev) = self.last_u {
            let du = u.count().saturating_sub(prev);
            self.tv += (du as f64).abs();
            let dir = du.signum() as i8;
            if dir != 0 {
                if self.last_dir != 0 && dir != self.last_dir {
                    self.reversals += 1;
                }
                self.last_dir = dir;
            }
        }
        self.last_u = Some(u.count());
        let after = t >= self.transient_s;
        self.samples_after += after as u64;
        if !e_cm.is_finite() {
            self.non_finite += 1;
            return;
        }
        let e2 = e_cm * e_cm;
        let ae = e_cm.abs();
        self.itse += t * e2 * dt;
        self.ise += e2 * dt;
        self.iae += ae * dt;
        self.itae += t * ae * dt;
        self.max_abs = self.max_abs.max(ae);
        if after {
            self.valid_after += 1;
            self.max_abs_after = self.max_abs_after.max(ae);
            self.ise_after += e2 * dt;
            self.t_after += dt;
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> TrackingMetrics {
        let rms = |ise: f64, t: f64| if t > 0.0 { (ise / t).sqrt() } else { 0.0 };
        TrackingMetrics {
            run_length_s: self.run_length,
            transient_s: self.transient_s,
            samples: self.samples,
            itse_cm2_s2: self.itse,
            ise_cm2_s: self.ise,
            iae_cm_s: self.iae,
            itae_cm_s2: self.itae,
            rms_error_cm: rms(self.ise, self.run_length),
            max_abs_error_cm: self.max_abs,
            max_abs_error_after_transient_cm: self.max_abs_after,
            rms_error_after_transient_cm: rms(self.ise_after, self.t_after),
            tv_u_steps: self.tv,
            reversals: self.reversals,
            non_finite_errors: self.non_finite,
            samples_after_transient: self.samples_after,
            valid_samples_after_transient: self.valid_after,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn run(errors: &[f64], us: &[i64], h: f64) -> TrackingMetrics {
        let mut m = MetricsAccumulator::new(Seconds(0.5));
        for (k, (e, u)) in errors.iter().zip(us).enumerate() {
            m.push(Seconds(k as f64 * h), *e, Steps(*u), Seconds(h));
        }
        m.finish()
    }

    #[test]
    fn constant_error_gives_closed_form_integrals() {
        // e = 2 cm held for N periods of h: ISE = 4 N h, ITSE = 4 h^2 N (N-1)/2.
        let n = 100;
        let h = 0.1;
        let m = run(&vec![2.0; n], &vec![0; n], h);
        let nf = n as f64;
        assert!((m.ise_cm2_s - 4.0 * nf * h).abs() < 1e-9);
        assert!((m.itse_cm2_s2 - 4.0 * h * h * nf * (nf - 1.0) / 2.0).abs() < 1e-9);
        assert!((m.iae_cm_s - 2.0 * nf * h).abs() < 1e-9);
        assert!((m.rms_error_cm - 2.0).abs() < 1e-12);
        assert!((m.run_length_s - nf * h).abs() < 1e-9);
    }

    #[test]
    fn itse_grows_with_the_square_of_run_length() {
        let short = run(&vec![1.0; 1000], &vec![0; 1000], 0.1);
        let long = run(&vec![1.0; 2000], &vec![0; 2000], 0.1);
        let ratio = long.itse_cm2_s2 / short.itse_cm2_s2;
        assert!((ratio - 4.0).abs() < 0.01, "ratio {ratio}");
    }

    #[test]
    fn total_variation_and_reversals_count_moves_not_holds() {
        // 0 -> 10 -> 10 -> 4 -> 4 -> 9: TV = 10 + 6 + 5 = 21, reversals: up, (hold), down, up = 2.
        let m = run(&[0.0; 6], &[0, 10, 10, 4, 4, 9], 0.1);
        assert_eq!(m.tv_u_steps, 21.0);
        assert_eq!(m.reversals, 2);
    }

    #[test]
    fn after_transient_window_ignores_early_errors() {
        let m = run(&[5.0, 5.0, 5.0, 5.0, 5.0, 0.1, 0.2], &[0; 7], 0.1);
        assert_eq!(m.max_abs_error_cm, 5.0);
        assert_eq!(m.max_abs_error_after_transient_cm, 0.2);
    }

    #[test]
    fn nan_error_is_counted_not_summed() {
        let m = run(&[1.0, f64::NAN, 1.0], &[0, 0, 0], 1.0);
        assert_eq!(m.non_finite_errors, 1);
        assert!(m.ise_cm2_s.is_finite());
        assert_eq!(m.ise_cm2_s, 2.0);
        assert_eq!(m.valid_samples(), 2);
    }

    #[test]
    fn the_after_transient_window_counts_its_periods_and_its_valid_ones() {
        // transient 0.5 s, h = 0.1 s: periods 5 and 6 start at or after it; one of them is NaN.
        let m = run(&[1.0, 1.0, 1.0, 1.0, 1.0, f64::NAN, 0.2], &[0; 7], 0.1);
        assert_eq!(m.samples_after_transient, 2);
        assert_eq!(m.valid_samples_after_transient, 1);
        // A run that ends before the transient has an empty window.
        let short = run(&[1.0, 1.0, 1.0], &[0; 3], 0.1);
        assert_eq!(short.samples_after_transient, 0);
        assert_eq!(short.valid_samples_after_transient, 0);
        assert_eq!(short.valid_samples(), 3);
    }

    proptest! {
        #[test]
        fn metrics_are_non_negative_and_ordered(errors in proptest::collection::vec(-10.0f64..10.0, 1..200),
                                                 us in proptest::collection::vec(-1000i64..1000, 200)) {
            let m = run(&errors, &us[..errors.len()], 0.1);
            prop_assert!(m.itse_cm2_s2 >= 0.0 && m.ise_cm2_s >= 0.0 && m.iae_cm_s >= 0.0);
            prop_assert!(m.max_abs_error_after_transient_cm <= m.max_abs_error_cm);
            prop_assert!(m.rms_error_cm <= m.max_abs_error_cm + 1e-12);
            prop_assert!(m.reversals as f64 <= m.tv_u_steps);
        }
    }
}
