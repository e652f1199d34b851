//! The three verdicts of a diagnosis, never confused: per channel, the held-out free-run
//! residual's RMS in units of that channel's noise (estimated from the data, [`crate::noise`])
//! against [`CONSISTENT_NOISE_UNITS`].
//!
//! - **consistent**: nothing named, and every channel at the noise floor: the (recalibrated)
//!   model explains the recording.
//! - **named**: the ladder named effects, and with them every channel is at the noise floor.
//! - **unexplained**: some channel stays above the floor after whatever the ladder named (or
//!   with nothing named): which channel, by how many noise units, where the residual lives,
//!   and what kind of component would be missing there.

use serde::Serialize;

use crate::localise::ChannelLocalisation;

/// A channel is at the noise floor while its residual RMS is at most this many noise sigmas.
/// Fixed before the suites ran: twice the noise leaves room for a non-noise part of up to
/// sqrt(3) sigma, well above what recalibration leaves of a few per cent of drift.
pub const CONSISTENT_NOISE_UNITS: f64 = 2.0;

/// How one channel fits.
#[derive(Clone, Debug, Serialize)]
pub struct ChannelFit {
    /// Channel name.
    pub channel: String,
    /// Unit.
    pub unit: String,
    /// Noise sigma estimated from the data [unit].
    pub noise_sigma: f64,
    /// Lag-1 correlation of the noise (0 = white).
    pub noise_phi: f64,
    /// The residual's differences were correlated beyond the noise estimate's validity, so
    /// `noise_sigma` is their white-noise reading (`NoiseEstimate::beyond_validity`).
    pub noise_beyond_validity: bool,
    /// Held-out free-run RMS of the residual [unit].
    pub rms: f64,
    /// `rms / noise_sigma`.
    pub noise_units: f64,
    /// Above [`CONSISTENT_NOISE_UNITS`].
    pub above_noise: bool,
}

/// A channel the model does not explain.
#[derive(Clone, Debug, Serialize)]
pub struct Mismatch {
    /// Channel.
    pub channel: String,
    /// Residual RMS in noise units.
    pub noise_units: f64,
    /// Where the residual lives (flagged windows, regimes, bands; the input cross-correlation).
    pub lives: Vec<String>,
    /// What kind of component would be missing there.
    pub missing_component: String,
}

/// The verdict.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// Nothing named; every channel at the noise floor.
    Consistent,
    /// Effects named; with them every channel at the noise floor.
    Named {
        /// `effect at place: param value [lo, hi]` lines, in ladder order.
        effects: Vec<String>,
        /// A runner-up the held-out data cannot tell from the first rung, and the experiment
        /// that would.
        ambiguous_with: Option<(String, String)>,
    },
    /// Some channel above the noise floor after the ladder.
    Unexplained {
        /// The channels above the floor.
        mismatches: Vec<Mismatch>,
        /// What the ladder named on the way (it did not bring those channels to the floor).
        partial: Vec<String>,
    },
}

impl Verdict {
    /// The effects the ladder named, whether or not they brought every channel to the noise
    /// (`Named`'s effects, `Unexplained`'s partial list; none when consistent).
    pub fn named_effects(&self) -> &[String] {
        match self {
            Verdict::Consistent => &[],
            Verdict::Named { effects, .. } => effects,
            Verdict::Unexplained { partial, .. } => partial,
        }
    }

    /// `consistent`, `named` or `unexplained` (the `kind` of report.json's `verdict`).
    pub fn kind(&self) -> &'static str {
        match self {
            Verdict::Consistent => "consistent",
            Verdict::Named { .. } => "named",
            Verdict::Unexplained { .. } => "unexplained",
        }
    }
}

/// The per-channel fits from held-out RMS and noise.
pub fn channel_fits(
    channels: &[(String, String)],
    rms: &[f64],
    noise: &[crate::noise::NoiseEstimate],
) -> Vec<ChannelFit> {
    channels
        .iter()
        .zip(rms.iter().zip(noise))
        .map(|((c, u), (&r, n))| {
            let units = r / n.sigma;
            ChannelFit {
                channel: c.clone(),
                unit: u.clone(),
                noise_sigma: n.sigma,
                noise_phi: n.phi,
                noise_beyond_validity: n.beyond_validity,
                rms: r,
                noise_units: units,
                // a channel with no finite RMS or noise is not "at the floor"
                above_noise: units.is_nan() || units > CONSISTENT_NOISE_UNITS,
            }
        })
        .collect()
}

/// Where a residual lives, in words, from its localisation: the flagged findings, most
/// significant first, and the input cross-correlation when it is strong.
pub fn lives(l: &ChannelLocalisation) -> Vec<String> {
    let mut v: Vec<String> = l
        .findings
        .iter()
        .filter(|f| f.flagged)
        .take(4)
        .map(|f| {
            format!(
                "{} {}: {:.0} % of the energy in {:.0} % of the time (z {:.1})",
                f.kind,
                f.what,
                100.0 * f.energy_share,
                100.0 * f.time_share,
                f.z
            )
        })
        .collect();
    let (lag, c) = l.input_xcorr_peak;
    if c.abs() > 0.2 {
        v.push(format!(
            "correlated with the input's increments (r = {c:.2} at lag {lag} samples): it follows the input's moves"
        ));
    }
    if v.is_empty() {
        v.push("spread over the whole record (no window, regime or band stands out)".into());
    }
    v
}
