//! Localisation of a free-run residual: which time windows, operating regimes and frequency
//! bands carry its energy, and how significantly.
//!
//! Significance of a regime with mask m: `z = (mean_m(r^2) - mean(r^2)) / (sd(r^2) sqrt(tau / n_m))`
//! where `tau = 1 + 2 sum_k rho_k(r^2)` (integrated autocorrelation time of `r^2`, summed while
//! rho > 0.05, at most 200 lags) accounts for correlated residuals. A regime is flagged when its
//! energy share exceeds its time share by a factor 1.5 and z > 3.

use crate::normal::SIGMA_PER_MAD;
use realfft::RealFftPlanner;
use serde::Serialize;

/// One flagged (or examined) place of the residual.
#[derive(Clone, Debug, Serialize)]
pub struct Finding {
    /// Kind: `window`, `regime` or `band`.
    pub kind: &'static str,
    /// What, e.g. `lower-tank level y above 7.1 V` or `t 1200-1800 s`.
    pub what: String,
    /// Share of the residual energy it carries.
    pub energy_share: f64,
    /// Share of the samples (or of the spectrum) it occupies.
    pub time_share: f64,
    /// Significance (z-score, see the module doc).
    pub z: f64,
    /// Flagged.
    pub flagged: bool,
    /// A window's samples `[from, to)` in the joined record (all experiments in order); `None`
    /// for a regime or a band. Not in report.json (the `what` says it in seconds).
    #[serde(skip)]
    pub samples: Option<(usize, usize)>,
}

/// Everything found on one channel.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelLocalisation {
    /// Channel name.
    pub channel: String,
    /// RMS of the residual.
    pub rms: f64,
    /// Windows, regimes and bands, most significant first.
    pub findings: Vec<Finding>,
    /// Lag \[samples\] of the largest residual/input cross-correlation, and that correlation.
    pub input_xcorr_peak: (i64, f64),
    /// Ljung-Box-style whiteness statistic over 20 lags, per window of the record (one per
    /// tenth); white noise gives ~20.
    pub whiteness_q20: Vec<f64>,
    /// Integrated autocorrelation time of the residual \[samples\].
    pub tau_samples: f64,
    /// Change points: single-sample steps of the residual (see [`residual_steps`]).
    pub steps: Vec<ResidualStep>,
}

/// A step of the residual between two consecutive samples of one experiment.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ResidualStep {
    /// Experiment index.
    pub experiment: usize,
    /// Sample (the one after the step).
    pub sample: usize,
    /// Size of the step, `r[k] - r[k-1]` (channel unit).
    pub size: f64,
    /// Measured channel value at the step.
    pub level: f64,
    /// Whether the measured channel was falling across the step.
    pub falling: bool,
}

/// Change points of a residual `r` (one experiment, measured channel `y`): samples whose change
/// `d[k] = r[k] - r[k-1]` stands out from the changes on both sides of it: `e[k]` is the smaller
/// (same sign, else 0) of `d[k] - median(d[k-3..k])` and `d[k] - median(d[k+1..=k+3])` (a ramp,
/// or a transient whose rate the model gets wrong, moves its neighbours too and a kink matches
/// one side; an isolated jump matches neither), and a step is `|e[k]| > k_sigma * sigma` with
/// `sigma = 1.4826 MAD(d[k] - median(d[k-3..=k+3]))`, the robust scale (Hampel's median
/// absolute deviation, consistent for Gaussian changes). A model that lacks a switching effect
/// (a relay, a latch, a sensor that jumps) leaves such steps; smooth mismatch does not.
/// Non-finite changes are skipped.
pub fn residual_steps(experiment: usize, r: &[f64], y: &[f64], k_sigma: f64) -> Vec<ResidualStep> {
    let n = r.len().min(y.len());
    if n < 16 {
        return Vec::new();
    }
    let d: Vec<f64> = (0..n)
        .map(|k| if k == 0 { f64::NAN } else { r[k] - r[k - 1] })
        .collect();
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // e[k]: the change against the changes before and after it, the smaller of the two
    // (a kink, where the rate changes, matches one side and gives e ~ 0)
    let mut e = vec![f64::NAN; n];
    // scale: the change against all six neighbours' median
    let mut scale = Vec::with_capacity(n);
    let mut side = Vec::with_capacity(6);
    let mut side_median = |range: std::ops::Range<usize>| {
        side.clear();
        side.extend(range.map(|j| d[j]).filter(|v| v.is_finite()));
        if side.len() < 2 {
            f64::NAN
        } else {
            med(&mut side)
        }
    };
    for k in 2..n.saturating_sub(1) {
        let before = d[k] - side_median(k.saturating_sub(3).max(1)..k);
        let after = d[k] - side_median(k + 1..(k + 4).min(n));
        let both = d[k] - side_median(k.saturating_sub(3).max(1)..(k + 4).min(n));
        if both.is_finite() && d[k].is_finite() {
            // the neighbourhood median above includes d[k] itself; with six others it moves
            // by at most one rank, which the robust scale tolerates
            scale.push(both);
        }
        if before.is_finite() && after.is_finite() {
            e[k] = if before.signum() != after.signum() {
                0.0
            } else if before.abs() < after.abs() {
                before
            } else {
                after
            };
        }
    }
    if scale.len() < 8 {
        return Vec::new();
    }
    let m = med(&mut scale);
    let mut dev: Vec<f64> = scale.iter().map(|v| (v - m).abs()).collect();
    let sigma = SIGMA_PER_MAD * med(&mut dev);
    if sigma <= 0.0 {
        return Vec::new();
    }
    (1..n)
        .filter(|&k| e[k].is_finite() && e[k].abs() > k_sigma * sigma)
        .map(|k| ResidualStep {
            experiment,
            sample: k,
            size: e[k],
            level: y[k],
            falling: y[k] < y[k - 1],
        })
        .collect()
}

/// Groups of steps by sign of the step and direction of the level: (label, count, median size,
/// lowest and highest level), largest group first.
pub fn step_groups(steps: &[ResidualStep]) -> Vec<(String, usize, f64, f64, f64)> {
    let mut out = Vec::new();
    for (neg, falling) in [(true, true), (true, false), (false, true), (false, false)] {
        let mut g: Vec<&ResidualStep> = steps
            .iter()
            .filter(|s| (s.size < 0.0) == neg && s.falling == falling)
            .collect();
        if g.is_empty() {
            continue;
        }
        g.sort_by(|a, b| a.size.total_cmp(&b.size));
        let lo = g.iter().map(|s| s.level).fold(f64::INFINITY, f64::min);
        let hi = g.iter().map(|s| s.level).fold(f64::NEG_INFINITY, f64::max);
        let label = format!(
            "{} steps at {} level",
            if neg { "downward" } else { "upward" },
            if falling { "falling" } else { "rising" }
        );
        out.push((label, g.len(), g[g.len() / 2].size, lo, hi));
    }
    out.sort_by_key(|g| std::cmp::Reverse(g.1));
    out
}

/// Integrated autocorrelation time of `x` (see module doc).
pub fn autocorr_time(x: &[f64]) -> f64 {
    let n = x.len();
    if n < 4 {
        return 1.0;
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let v: f64 = x.iter().map(|a| (a - m).powi(2)).sum::<f64>();
    if v <= 0.0 {
        return 1.0;
    }
    let mut tau = 1.0;
    for k in 1..200.min(n / 4) {
        let c: f64 = (0..n - k).map(|i| (x[i] - m) * (x[i + k] - m)).sum::<f64>() / v;
        if c < 0.05 {
            break;
        }
        tau += 2.0 * c;
    }
    tau
}

fn z_of(mask: &[bool], r2: &[f64], tau: f64) -> (f64, f64, f64) {
    let n = r2.len() as f64;
    let nm = mask.iter().filter(|&&b| b).count() as f64;
    if nm < 2.0 {
        return (0.0, 0.0, 0.0);
    }
    let total: f64 = r2.iter().sum();
    let mean = total / n;
    let sd = (r2.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let sum_m: f64 = r2
        .iter()
        .zip(mask)
        .filter(|(_, &b)| b)
        .map(|(v, _)| v)
        .sum();
    let z = if sd > 0.0 {
        (sum_m / nm - mean) / (sd * (tau / nm).sqrt())
    } else {
        0.0
    };
    (sum_m / total.max(1e-300), nm / n, z)
}

fn finding(kind: &'static str, what: String, mask: &[bool], r2: &[f64], tau: f64) -> Finding {
    let (e, t, z) = z_of(mask, r2, tau);
    Finding {
        kind,
        what,
        energy_share: e,
        time_share: t,
        z,
        flagged: t > 0.0 && e > 1.5 * t && z > 3.0,
        samples: None,
    }
}

/// Level bands of a channel: its lower, middle and upper thirds by value.
pub fn level_bands(y: &[f64], label: &str, unit: &str) -> Vec<(String, Vec<bool>)> {
    let mut s: Vec<f64> = y.iter().copied().filter(|v| v.is_finite()).collect();
    if s.is_empty() {
        return Vec::new();
    }
    s.sort_by(|a, b| a.total_cmp(b));
    let q1 = s[s.len() / 3];
    let q2 = s[2 * s.len() / 3];
    let top = s[s.len() * 9 / 10];
    vec![
        (
            format!("{label} below {q1:.3} {unit}"),
            y.iter().map(|&v| v < q1).collect(),
        ),
        (
            format!("{label} {q1:.3}-{q2:.3} {unit}"),
            y.iter().map(|&v| v >= q1 && v < q2).collect(),
        ),
        (
            format!("{label} above {q2:.3} {unit} (high band)"),
            y.iter().map(|&v| v >= q2).collect(),
        ),
        (
            format!("{label} above {top:.3} {unit} (top tenth)"),
            y.iter().map(|&v| v >= top).collect(),
        ),
    ]
}

/// Input regimes: within `settle` samples after a direction reversal of the input, after a fast
/// move (top tenth of |du|), and high input (top tenth of u).
pub fn input_regimes(u: &[f64], label: &str, settle: usize) -> Vec<(String, Vec<bool>)> {
    let n = u.len();
    let du: Vec<f64> = (0..n)
        .map(|k| if k == 0 { 0.0 } else { u[k] - u[k - 1] })
        .collect();
    let mut rev = vec![false; n];
    let mut fast = vec![false; n];
    let mut last_sign = 0.0;
    let mut a: Vec<f64> = du.iter().map(|v| v.abs()).collect();
    a.sort_by(|x, y| x.total_cmp(y));
    let thr = a[n * 9 / 10].max(1e-300);
    for k in 0..n {
        let s = if du[k] > 0.0 {
            1.0
        } else if du[k] < 0.0 {
            -1.0
        } else {
            0.0
        };
        if s != 0.0 && last_sign != 0.0 && s != last_sign {
            rev[k..(k + settle).min(n)]
                .iter_mut()
                .for_each(|b| *b = true);
        }
        if s != 0.0 {
            last_sign = s;
        }
        if du[k].abs() >= thr {
            fast[k..(k + settle).min(n)]
                .iter_mut()
                .for_each(|b| *b = true);
        }
    }
    let mut us: Vec<f64> = u.to_vec();
    us.sort_by(|x, y| x.total_cmp(y));
    let hi = us[n * 9 / 10];
    vec![
        (format!("after direction reversals of {label}"), rev),
        (format!("after fast moves of {label}"), fast),
        (
            format!("{label} high (top tenth, above {hi:.4})"),
            u.iter().map(|&v| v >= hi).collect(),
        ),
    ]
}

/// Localise residual `r` (sample time `dt_s`) of one channel against named regimes and input `u`.
pub fn localise(
    channel: &str,
    r: &[f64],
    u: &[f64],
    dt_s: f64,
    regimes: &[(String, Vec<bool>)],
) -> ChannelLocalisation {
    let n = r.len();
    let r2: Vec<f64> = r.iter().map(|v| v * v).collect();
    let tau2 = autocorr_time(&r2);
    let tau = autocorr_time(r);
    let mut findings = Vec::new();
    let nw = 10.min(n.max(1));
    for w in 0..nw {
        let (a, b) = (w * n / nw, (w + 1) * n / nw);
        let mask: Vec<bool> = (0..n).map(|k| k >= a && k < b).collect();
        let what = format!("t {:.0}-{:.0} s", a as f64 * dt_s, b as f64 * dt_s);
        findings.push(Finding {
            samples: Some((a, b)),
            ..finding("window", what, &mask, &r2, tau2)
        });
    }
    for (name, mask) in regimes {
        if mask.len() == n {
            findings.push(finding("regime", name.clone(), mask, &r2, tau2));
        }
    }
    findings.extend(bands(r, dt_s));
    findings.sort_by(|a, b| b.z.total_cmp(&a.z));
    let rms = (r2.iter().sum::<f64>() / n.max(1) as f64).sqrt();
    ChannelLocalisation {
        channel: channel.to_string(),
        rms,
        findings,
        input_xcorr_peak: xcorr_peak(r, u, 50),
        whiteness_q20: (0..10)
            .map(|w| ljung_box(&r[w * n / 10..(w + 1) * n / 10], 20))
            .collect(),
        tau_samples: tau,
        steps: Vec::new(),
    }
}

/// Periodogram of `x` (n = `x.len()` samples): `P_f = |X_f|^2` with
/// `X_f = sum_{k<n} x_k exp(-2 pi i f k / n)`, for the bins `f = 0..=n/2` (bin f is the frequency
/// `f / (n h)` for a sample time h), in the unit of x squared (no window, no normalisation:
/// Parseval's `sum_k x_k^2 = (1/n) sum_{f<n} |X_f|^2`). Any n >= 1 (rustfft factors n, with
/// Rader's or Bluestein's algorithm for prime factors); empty for an empty `x`. Source: the
/// discrete Fourier transform's definition (Oppenheim & Schafer, "Discrete-Time Signal
/// Processing", ch. 8), computed by `realfft`'s real-input FFT in O(n log n). It replaced a direct O(n^2)
/// DFT: against that direct evaluation it agrees to 1e-12 of the largest bin (test
/// `the_fft_periodogram_is_the_direct_dft_to_a_trillionth_of_its_peak`; measured 2e-15 to
/// 6e-15 for n from 1024 to 8191), and it takes 0.1 ms instead of 170-260 ms at the 4236-4800
/// points of a decimated 2 h or 1440 s flume record (2-core machine, release build).
pub fn periodogram(x: &[f64]) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(x.len());
    let mut input = x.to_vec();
    let mut spectrum = fft.make_output_vec();
    fft.process(&mut input, &mut spectrum)
        .expect("the buffers are the plan's own lengths, the only thing a forward FFT checks");
    spectrum.iter().map(|c| c.norm_sqr()).collect()
}

/// Octave bands of the periodogram of `r` (sample time `dt_s`), decimated by block means of
/// `floor(len / 4096)` samples to between 4096 and 8191 points (all of a shorter record):
/// energy share of each band against its share of the frequency axis (module doc; the z
/// below).
fn bands(r: &[f64], dt_s: f64) -> Vec<Finding> {
    let step = (r.len() / 4096).max(1);
    let x: Vec<f64> = r
        .chunks(step)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    if x.len() < 16 {
        return Vec::new();
    }
    octave_findings(&periodogram(&x), x.len(), dt_s * step as f64)
}

/// The octave bands `[lo, 2 lo)` of bins `1..n/2` of a periodogram `p` (bins `0..=n/2` of `n`
/// samples `h_s` apart, [`periodogram`]).
///
/// Significance, under a flat (white) spectrum: each bin's power over its mean is `chi^2_2 / 2`
/// (exponential), so the band's mean power over the spectrum's, `ratio = share_e / share_f`, is
/// `chi^2_{2 nb} / (2 nb)` for `nb` bins, mean 1 and variance `1 / nb`, and
/// `z = (ratio - 1) sqrt(nb)` its standardised excess (the normal approximation). Hand-written
/// on purpose rather than the exact tail `-Phi^-1(Q_chi2(2 nb ratio; 2 nb))` (statrs): the
/// findings of windows, regimes and bands are sorted together by z, and the windows' and
/// regimes' z are standardised excesses too; the exact tail's probit underflows past z = 38
/// (f64, computed as `-Phi^-1(Q)`), where the bands that flag sit (z in the hundreds); and the
/// flag below cannot differ:
/// with the other two criteria (energy share above 0.2 and above 1.5 times the frequency
/// share), at every decimated length n >= 606 a band that passes them has both z > 3 and an
/// exact tail below `1 - Phi(3)` (test
/// `the_normal_z_of_a_band_flags_as_the_exact_chi_square_tail_would`; a record of 606 samples
/// or more decimates to n >= 606). Below that the approximation is liberal (n = 16, one bin:
/// z > 3 at an exact tail of e^-4 = 1.8 %; n = 605, bins 256-302: 0.137 % for 0.135 %).
fn octave_findings(p: &[f64], n: usize, h_s: f64) -> Vec<Finding> {
    let nf = n / 2;
    let p = &p[1..nf];
    let total: f64 = p.iter().sum::<f64>().max(1e-300);
    let mut out = Vec::new();
    let mut lo = 1usize;
    while lo < nf {
        let hi = (lo * 2).min(nf);
        let e: f64 = p[lo - 1..hi - 1].iter().sum();
        let share = (hi - lo) as f64 / (nf - 1) as f64;
        let nb = (hi - lo) as f64;
        let z = (e / total / share - 1.0) * nb.sqrt();
        out.push(Finding {
            kind: "band",
            what: format!(
                "{:.4}-{:.4} Hz",
                lo as f64 / (n as f64 * h_s),
                hi as f64 / (n as f64 * h_s)
            ),
            energy_share: e / total,
            time_share: share,
            z,
            flagged: e / total > 1.5 * share && z > 3.0 && e / total > 0.2,
            samples: None,
        });
        lo = hi;
    }
    out
}

fn xcorr_peak(r: &[f64], u: &[f64], max_lag: usize) -> (i64, f64) {
    let n = r.len().min(u.len());
    if n < 4 {
        return (0, 0.0);
    }
    let du: Vec<f64> = (0..n)
        .map(|k| if k == 0 { 0.0 } else { u[k] - u[k - 1] })
        .collect();
    let norm = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
    let (nr, nu) = (norm(&r[..n]), norm(&du));
    let mut best = (0i64, 0.0f64);
    for lag in 0..max_lag.min(n / 2) {
        let c: f64 = (lag..n).map(|k| r[k] * du[k - lag]).sum::<f64>() / (nr * nu);
        if c.abs() > best.1.abs() {
            best = (lag as i64, c);
        }
    }
    best
}

fn ljung_box(x: &[f64], h: usize) -> f64 {
    let n = x.len();
    if n <= h + 1 {
        return 0.0;
    }
    let m = x.iter().sum::<f64>() / n as f64;
    let v: f64 = x.iter().map(|a| (a - m).powi(2)).sum::<f64>().max(1e-300);
    (1..=h)
        .map(|k| {
            let c: f64 = (0..n - k).map(|i| (x[i] - m) * (x[i + k] - m)).sum::<f64>() / v;
            c * c / (n - k) as f64
        })
        .sum::<f64>()
        * n as f64
        * (n as f64 + 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_steps_find_a_jump_at_a_falling_crossing_and_not_a_ramp() {
        let n = 400;
        let y: Vec<f64> = (0..n).map(|k| 10.0 - 0.02 * k as f64).collect();
        // uniform noise (LCG), a slow ramp and a fast transient the model gets the rate of
        // wrong (smooth mismatch), plus one step of -0.5 at k = 200
        let mut seed: u64 = 12345;
        let r: Vec<f64> = (0..n)
            .map(|k| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let noise = 0.02 * ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
                let transient = if (100..110).contains(&k) {
                    0.08 * (k - 100) as f64
                } else if k >= 110 {
                    0.8
                } else {
                    0.0
                };
                noise + 0.001 * k as f64 + transient + if k >= 200 { -0.5 } else { 0.0 }
            })
            .collect();
        let s = residual_steps(0, &r, &y, 6.0);
        assert_eq!(s.len(), 1, "{s:?}");
        assert_eq!(s[0].sample, 200);
        assert!(s[0].falling && (s[0].size + 0.5).abs() < 0.1);
        let g = step_groups(&s);
        assert_eq!(g[0].0, "downward steps at falling level");
        let smooth: Vec<f64> = r
            .iter()
            .enumerate()
            .map(|(k, v)| if k >= 200 { v + 0.5 } else { *v })
            .collect();
        assert!(residual_steps(0, &smooth, &y, 6.0).is_empty());
    }

    #[test]
    fn flags_the_band_where_a_residual_lives() {
        let n = 3000;
        let y: Vec<f64> = (0..n).map(|k| (k as f64 * 0.01).sin()).collect();
        let mut r: Vec<f64> = (0..n)
            .map(|k| 0.01 * ((k * 7919 % 13) as f64 - 6.0))
            .collect();
        for k in 0..n {
            if y[k] > 0.6 {
                r[k] += 0.5;
            }
        }
        let reg = level_bands(&y, "y", "V");
        let l = localise("y", &r, &y, 1.0, &reg);
        let high = l
            .findings
            .iter()
            .find(|f| f.what.contains("high band"))
            .unwrap();
        assert!(high.flagged, "{high:?}");
        let low = l
            .findings
            .iter()
            .find(|f| f.what.contains("below"))
            .unwrap();
        assert!(!low.flagged);
    }

    /// The O(n^2) DFT the FFT replaced, as it was: `|sum_k x_k e^{-i w k}|^2` for the bins
    /// `0..=n/2`, each phase `w k` evaluated directly.
    fn direct_periodogram(x: &[f64]) -> Vec<f64> {
        let n = x.len();
        (0..=n / 2)
            .map(|f| {
                let w = 2.0 * std::f64::consts::PI * f as f64 / n as f64;
                let (mut c, mut s) = (0.0, 0.0);
                for (k, v) in x.iter().enumerate() {
                    c += v * (w * k as f64).cos();
                    s += v * (w * k as f64).sin();
                }
                c * c + s * s
            })
            .collect()
    }

    /// Uniform noise in [-0.5, 0.5) from a 64-bit LCG (Knuth's MMIX constants).
    fn lcg(n: usize, mut seed: u64) -> Vec<f64> {
        (0..n)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    #[test]
    fn the_fft_periodogram_is_the_direct_dft_to_a_trillionth_of_its_peak() {
        // powers of two, the decimated lengths of a 1440 s and a 2 h record at 10 Hz
        // (4800, 4236), a prime (4099: Rader/Bluestein in rustfft) and short odd ones
        for n in [16, 17, 101, 4096, 4099, 4236, 4800, 8191] {
            let x: Vec<f64> = lcg(n, n as u64)
                .iter()
                .enumerate()
                .map(|(k, e)| 0.3 + 0.7 * (0.05 * k as f64).sin() + e)
                .collect();
            let (fast, slow) = (periodogram(&x), direct_periodogram(&x));
            assert_eq!(fast.len(), n / 2 + 1);
            let peak = slow.iter().copied().fold(0.0, f64::max);
            let worst = fast
                .iter()
                .zip(&slow)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                worst <= 1e-9 * peak,
                "n = {n}: {worst:e} of a peak of {peak:e}"
            );
        }
        assert!(periodogram(&[]).is_empty());
    }

    #[test]
    fn a_sinusoid_on_bin_j_puts_its_amplitude_times_n_over_2_squared_there_and_nothing_elsewhere() {
        // A cos(2 pi j k / n + phi), 0 < j < n/2: X_j = A n/2 e^{i phi}, X_f = 0 for f != j
        let (a, phi) = (0.75, 0.4);
        for (n, j) in [(4096, 37), (4099, 500), (4800, 1)] {
            let x: Vec<f64> = (0..n)
                .map(|k| {
                    let w = 2.0 * std::f64::consts::PI * j as f64 / n as f64;
                    a * (w * k as f64 + phi).cos()
                })
                .collect();
            let p = periodogram(&x);
            let expect = (a * n as f64 / 2.0).powi(2);
            assert!(
                (p[j] / expect - 1.0).abs() < 1e-12,
                "n = {n}: {} for {expect}",
                p[j]
            );
            let leak = p
                .iter()
                .enumerate()
                .filter(|&(f, _)| f != j)
                .map(|(_, v)| *v)
                .fold(0.0, f64::max);
            assert!(leak < 1e-18 * expect, "n = {n}: {leak:e}");
        }
    }

    #[test]
    fn the_octave_bands_of_the_fft_are_those_of_the_direct_dft() {
        // the band-flagging test's residual, and a 2 h record at 10 Hz (decimated to 4236)
        // with a 0.02 Hz oscillation in it
        let short: Vec<f64> = (0..3000)
            .map(|k| 0.01 * ((k * 7919 % 13) as f64 - 6.0))
            .collect();
        let long: Vec<f64> = lcg(72_000, 7)
            .iter()
            .enumerate()
            .map(|(k, e)| e + 0.4 * (2.0 * std::f64::consts::PI * 0.02 * k as f64 * 0.1).sin())
            .collect();
        let mut flagged = 0;
        for (r, dt) in [(&short, 1.0), (&long, 0.1)] {
            let step = (r.len() / 4096).max(1);
            let x: Vec<f64> = r
                .chunks(step)
                .map(|c| c.iter().sum::<f64>() / c.len() as f64)
                .collect();
            let h = dt * step as f64;
            let old = octave_findings(&direct_periodogram(&x), x.len(), h);
            let new = bands(r, dt);
            assert_eq!(old.len(), new.len());
            for (o, f) in old.iter().zip(&new) {
                assert_eq!((o.what.as_str(), o.flagged), (f.what.as_str(), f.flagged));
                assert!(
                    (o.energy_share - f.energy_share).abs() < 1e-12,
                    "{o:?} {f:?}"
                );
                assert_eq!(o.time_share, f.time_share);
                assert!((o.z - f.z).abs() < 1e-9 * o.z.abs().max(1.0), "{o:?} {f:?}");
                flagged += usize::from(f.flagged);
            }
        }
        // the long record's oscillation band is flagged: the comparison covers a flag too
        assert!(flagged >= 1);
    }

    #[test]
    fn the_normal_z_of_a_band_flags_as_the_exact_chi_square_tail_would() {
        use statrs::distribution::{ChiSquared, ContinuousCDF, Normal};
        let normal = Normal::new(0.0, 1.0).unwrap();
        // statrs against textbook values: 1 - Phi(3) = 0.0013499 and the chi-square upper 5 %
        // point of 20 dof, 31.410 (NIST/SEMATECH e-Handbook of Statistical Methods, tables
        // 1.3.6.7.1 and 1.3.6.7.4)
        let tail3 = normal.sf(3.0);
        assert!((tail3 - 0.0013499).abs() < 1e-7, "{tail3}");
        let q = ChiSquared::new(20.0).unwrap().sf(31.410);
        assert!((q - 0.05).abs() < 1e-4, "{q}");
        // At the least ratio a band can flag with (share of the energy above 0.2 and 1.5 times
        // its share of the axis), both z >= 3 and the exact tail <= 1 - Phi(3): then z > 3
        // and the exact test agree for every ratio that can flag.
        let agrees = |n: usize| {
            let nf = n / 2;
            let mut lo = 1;
            let mut ok = true;
            while lo < nf {
                let hi = (lo * 2).min(nf);
                let nb = (hi - lo) as f64;
                let ratio = 1.5f64.max(0.2 * (nf - 1) as f64 / nb);
                let z = (ratio - 1.0) * nb.sqrt();
                let exact = ChiSquared::new(2.0 * nb).unwrap().sf(2.0 * nb * ratio);
                ok &= z >= 3.0 && exact <= tail3;
                lo = hi;
            }
            ok
        };
        assert!((606..=8191).all(agrees));
        // and the bound is sharp: at 605 points the band of bins 256-302 would differ
        assert!(!agrees(605));
    }
}
