//! The recorded channels: two ultrasonic probes and the weir potentiometer, with the hidden
//! sensor effects (offset, lag, saturation of a probe; offset of the potentiometer).
//!
//! Reading of a probe at the sampling instant (cm):
//! `y = quantise(min(l + offset + e, y_max), r)`, `e` the probe's AR(1) noise (noise.rs), `r` its
//! resolution, `l` the level the probe sees: the water level at the probe, or with a lag the
//! level in a stilling well that follows it through a laminar connection (see [`StillingWell`]).
//! The clipping acts on the reading (the probe's output stage), so noise peaks above `y_max`
//! are clipped too. Potentiometer (mm): `x = quantise(weir + offset + n, r)`, `n` white.

use super::noise::{quantise, Ar1, White};

/// A probe read through a stilling well: the well's level `l` follows the outside level `h`
/// through a narrow (laminar, Hagen-Poiseuille) connection, `A_w dl/dt = C (h - l)`, a
/// first-order lag of time constant `tau = A_w / C` \[s\]. Integrated exactly over each hydraulic
/// step with `h` held at the step's end value: `l += (1 - exp(-dt / tau)) (h - l)`.
/// Valid while the connection's flow stays laminar (mm/s through a mm-sized pipe).
/// Source: Hagen-Poiseuille; stilling wells as in ISO 4373 (water level measuring devices).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StillingWell {
    /// Time constant \[s\].
    pub tau_s: f64,
    /// The well's level \[cm\].
    pub level_cm: f64,
}

impl StillingWell {
    /// Advance by `dt_s` toward the outside level `outside_cm`.
    pub fn follow(&mut self, outside_cm: f64, dt_s: f64) {
        let f = 1.0 - (-dt_s / self.tau_s).exp();
        self.level_cm += f * (outside_cm - self.level_cm);
    }
}

/// The hidden effects of one probe (null by default).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProbeEffects {
    /// Offset added to the reading \[cm\].
    pub offset_cm: f64,
    /// Time constant of a stilling well \[s\] (0 = the probe sees the water directly).
    pub lag_s: f64,
    /// Largest reading the probe gives \[cm\] (None = no clipping).
    pub max_cm: Option<f64>,
}

/// One probe channel.
#[derive(Clone, Debug)]
pub struct Probe {
    effects: ProbeEffects,
    well: Option<StillingWell>,
    noise: Ar1,
    resolution_cm: f64,
}

impl Probe {
    /// A probe with noise `noise` and resolution `resolution_cm`, its well (if any) at rest at
    /// `level_cm`.
    pub fn new(effects: ProbeEffects, noise: Ar1, resolution_cm: f64, level_cm: f64) -> Probe {
        let well = (effects.lag_s > 0.0).then_some(StillingWell {
            tau_s: effects.lag_s,
            level_cm,
        });
        Probe {
            effects,
            well,
            noise,
            resolution_cm,
        }
    }

    /// Follow the water level at the probe over a hydraulic step of `dt_s`.
    pub fn track(&mut self, level_cm: f64, dt_s: f64) {
        if let Some(w) = self.well.as_mut() {
            w.follow(level_cm, dt_s);
        }
    }

    /// The reading \[cm\] with the water at the probe at `level_cm` now.
    pub fn read(&mut self, level_cm: f64) -> f64 {
        let seen = self.well.map_or(level_cm, |w| w.level_cm);
        let raw = seen + self.effects.offset_cm + self.noise.next_sample();
        let clipped = self.effects.max_cm.map_or(raw, |m| raw.min(m));
        quantise(clipped, self.resolution_cm)
    }
}

/// The weir potentiometer.
#[derive(Clone, Debug)]
pub struct Pot {
    offset_mm: f64,
    scale_error: f64,
    noise: White,
    resolution_mm: f64,
}

impl Pot {
    /// A potentiometer with an offset \[mm\] and a scale error \[-\] (hidden, 0 for none),
    /// noise and resolution: `reading = (1 + e) travel + offset + noise`, quantised. Units: mm.
    /// Valid over the travel the potentiometer covers. Source: a linear potentiometer's gain
    /// and offset, e.g. Bentley (2005), "Principles of measurement systems", 2.1.
    pub fn new(offset_mm: f64, scale_error: f64, noise: White, resolution_mm: f64) -> Pot {
        Pot {
            offset_mm,
            scale_error,
            noise,
            resolution_mm,
        }
    }

    /// The reading \[mm\] with the weir at `weir_mm` of travel.
    pub fn read(&mut self, weir_mm: f64) -> f64 {
        quantise(
            (1.0 + self.scale_error) * weir_mm + self.offset_mm + self.noise.next_sample(),
            self.resolution_mm,
        )
    }
}
