//! Seeded noise of the independent suite: coloured (AR(1)) probe noise, white potentiometer
//! noise, the sampling jitter, and quantisation.
//!
//! Every source draws from its own ChaCha8 stream of the case's seed (stream numbers below), one
//! draw per sample whatever the hidden effect does, so two recordings of one case and seed with
//! and without the hidden effect see the very same noise (the footprint compares them).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Stream numbers of the case's seed.
#[derive(Clone, Copy, Debug)]
pub enum Stream {
    /// Inlet probe noise.
    InletProbe = 1,
    /// Sea probe noise.
    SeaProbe = 2,
    /// Potentiometer noise.
    Pot = 3,
    /// Sampling instants.
    Jitter = 4,
}

/// The generator of one source.
pub fn rng(seed: u64, stream: Stream) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream as u64);
    r
}

/// Stationary first-order autoregressive noise: `e_k = phi e_{k-1} + sqrt(1 - phi^2) sigma n_k`,
/// `n_k ~ N(0, 1)`, started from its stationary law (`e_0 = sigma n_0`), so every sample has
/// standard deviation `sigma` and neighbouring samples correlation `phi`.
/// Units: those of `sigma`. Valid for `|phi| < 1`. Source: Box & Jenkins (1976), "Time series
/// analysis", 3.2.4. (An ultrasonic probe's reading is smoothed by its own averaging over
/// several echoes, which makes its noise correlated from one 10 Hz sample to the next.)
#[derive(Clone, Debug)]
pub struct Ar1 {
    phi: f64,
    sigma: f64,
    e: Option<f64>,
    rng: ChaCha8Rng,
}

impl Ar1 {
    /// AR(1) noise of stationary `sigma` and correlation `phi`.
    pub fn new(phi: f64, sigma: f64, rng: ChaCha8Rng) -> Ar1 {
        Ar1 {
            phi,
            sigma,
            e: None,
            rng,
        }
    }

    /// The next sample.
    pub fn next_sample(&mut self) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        let e = match self.e {
            None => self.sigma * n,
            Some(prev) => self.phi * prev + (1.0 - self.phi * self.phi).sqrt() * self.sigma * n,
        };
        self.e = Some(e);
        e
    }
}

/// White Gaussian noise of standard deviation `sigma`.
#[derive(Clone, Debug)]
pub struct White {
    sigma: f64,
    rng: ChaCha8Rng,
}

impl White {
    /// White noise.
    pub fn new(sigma: f64, rng: ChaCha8Rng) -> White {
        White { sigma, rng }
    }

    /// The next sample.
    pub fn next_sample(&mut self) -> f64 {
        let n: f64 = StandardNormal.sample(&mut self.rng);
        self.sigma * n
    }
}

/// The lateness of each sample \[s\]: uniform on `[0, max_s)`. A lab PC's acquisition loop wakes
/// late by a scheduler-dependent amount and never early; the sample is taken (and the command
/// sent) at `t_k + delta_k` but logged at the nominal `t_k`.
#[derive(Clone, Debug)]
pub struct Jitter {
    max_s: f64,
    rng: ChaCha8Rng,
}

impl Jitter {
    /// Jitter up to `max_s`.
    pub fn new(max_s: f64, rng: ChaCha8Rng) -> Jitter {
        Jitter { max_s, rng }
    }

    /// The next lateness \[s\].
    pub fn next_delay_s(&mut self) -> f64 {
        let u: f64 = self.rng.gen();
        self.max_s * u
    }
}

/// `step * round(x / step)` (no quantisation for `step <= 0`).
pub fn quantise(x: f64, step: f64) -> f64 {
    if step > 0.0 {
        (x / step).round() * step
    } else {
        x
    }
}
