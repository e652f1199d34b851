//! Sensors: ultrasonic level probe on a volume (cm), weir potentiometer (mm of crest travel),
//! and the general level sensor (`[[level_sensor]]`: a transmitter in V, mA, cm, mm or m).
//!
//! Measurement model (probe, potentiometer): `y = quantise(x_true + offset + sigma n, resolution)`, `n ~ N(0,1)`
//! drawn from the state's ChaCha8 generator, `quantise(v, r) = r round(v / r)` (r = 0: none).
//! Nominal values are the shared spec's chosen ones: probe sigma 0.01 cm, resolution 0.05 mm;
//! potentiometer sigma 0.01 mm, resolution 0.01 mm.
//!
//! Level sensor: `y = quantise(G h + offset + sigma n, resolution)`, `h` the volume's level (m),
//! `G` the gain in the sensor's unit per m (e.g. a 0-10 V transmitter over 0.25 m: 40 V/m; a
//! 4-20 mA one: offset 4 mA, 64 mA/m), offset, sigma and resolution in the sensor's unit. Valid
//! inside the transmitter's span (it is linear; the diagnosis's saturation effect adds a limit).
//!
//! Transport delay (every kind, `delay_s` in the model file, default 0): the sensor reports the
//! quantity as it was `delay_s` earlier, `y(t) = quantise(x_true(t - D) + offset + sigma n, r)`
//! (a pure dead time, e.g. a probe read through a slow acquisition chain, a stilling well or a
//! remote logger). Noise and quantisation act at the reading, not at the delayed sample.
//! The delayed value is the true quantity at the newest earlier reading taken at or before
//! `t - D` (sample and hold on the reading instants: exact when `D` is a multiple of the
//! reading period, as in the bench's loop). Before the first reading is `D` old, the first
//! reading is held (the plant was at rest before it). The history is a ring preallocated when
//! the state is created, sized for readings as often as every solver sub-step; readings more
//! frequent than that drop the oldest entry, which shortens the delay instead of allocating.

use crate::bounds::MAX_DELAY_ENTRIES;

/// What a sensor measures.
#[derive(Clone, Debug)]
pub(crate) enum SensorKind {
    Probe {
        volume: usize,
        noise_sigma_cm: f64,
        resolution_cm: f64,
        offset_cm: f64,
    },
    Potentiometer {
        noise_sigma_mm: f64,
        resolution_mm: f64,
        offset_mm: f64,
    },
    Level {
        volume: usize,
        gain_per_m: f64,
        offset: f64,
        noise_sigma: f64,
        resolution: f64,
        unit: &'static str,
    },
}

/// The units a `[[level_sensor]]` may read in.
pub(crate) const LEVEL_SENSOR_UNITS: &[&str] = &["V", "mV", "mA", "cm", "mm", "m"];

#[derive(Clone, Debug)]
pub(crate) struct Sensor {
    pub name: String,
    pub kind: SensorKind,
    /// Pure transport delay D \[s\], `>= 0`.
    pub delay_s: f64,
}

/// The history of one sensor's true quantity, for its transport delay (module doc).
/// Preallocated: `push_and_read` never allocates.
#[derive(Clone, Debug)]
pub(crate) struct DelayLine {
    delay_s: f64,
    t_s: Vec<f64>,
    value: Vec<f64>,
    /// Index of the oldest entry.
    tail: usize,
    len: usize,
}

impl DelayLine {
    /// A line for delay `delay_s` whose readings come at least `min_interval_s` apart.
    pub(crate) fn new(delay_s: f64, min_interval_s: f64) -> DelayLine {
        let cap = if delay_s > 0.0 && min_interval_s > 0.0 {
            ((delay_s / min_interval_s).ceil() as usize)
                .saturating_add(2)
                .min(MAX_DELAY_ENTRIES)
        } else if delay_s > 0.0 {
            MAX_DELAY_ENTRIES
        } else {
            0
        };
        DelayLine {
            delay_s,
            t_s: vec![0.0; cap],
            value: vec![0.0; cap],
            tail: 0,
            len: 0,
        }
    }

    /// Records the true value `v` read at `t_s` and returns the value `delay_s` earlier.
    #[inline]
    pub(crate) fn push_and_read(&mut self, t_s: f64, v: f64) -> f64 {
        let cap = self.t_s.len();
        if cap == 0 {
            return v;
        }
        if self.len == cap {
            self.tail = (self.tail + 1) % cap;
            self.len -= 1;
        }
        let head = (self.tail + self.len) % cap;
        self.t_s[head] = t_s;
        self.value[head] = v;
        self.len += 1;
        // Drop entries superseded by a newer one that is already old enough.
        let due = t_s - self.delay_s + 1e-9;
        while self.len >= 2 && self.t_s[(self.tail + 1) % cap] <= due {
            self.tail = (self.tail + 1) % cap;
            self.len -= 1;
        }
        self.value[self.tail]
    }
}

/// Round `v` to a multiple of `resolution` (no rounding for a zero resolution).
#[inline]
pub(crate) fn quantise(v: f64, resolution: f64) -> f64 {
    if resolution > 0.0 {
        (v / resolution).round() * resolution
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::DelayLine;

    #[test]
    fn delay_line_returns_the_reading_one_delay_earlier() {
        let mut d = DelayLine::new(0.3, 0.1);
        let out: Vec<f64> = (0..8)
            .map(|k| d.push_and_read(k as f64 * 0.1, k as f64))
            .collect();
        // Held at the first reading until it is 0.3 s old, then 3 readings behind.
        assert_eq!(out, vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn zero_delay_is_the_identity_and_holds_nothing() {
        let mut d = DelayLine::new(0.0, 0.1);
        assert_eq!(d.push_and_read(0.0, 5.0), 5.0);
        assert_eq!(d.push_and_read(0.1, 7.0), 7.0);
        assert!(d.t_s.is_empty());
    }

    #[test]
    fn readings_faster_than_the_sizing_shorten_the_delay_instead_of_growing() {
        // Sized for readings 0.1 s apart (cap 4), read every 0.01 s: never panics, never grows.
        let mut d = DelayLine::new(0.2, 0.1);
        let cap = d.t_s.len();
        let mut last = 0.0;
        for k in 0..1000 {
            last = d.push_and_read(k as f64 * 0.01, k as f64);
        }
        assert_eq!(d.t_s.len(), cap);
        assert!(last > 990.0 && last < 999.0, "{last}");
    }
}
