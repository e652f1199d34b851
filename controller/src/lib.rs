//! Control laws for the tidebench laboratory tide generator.
//!
//! Two families, both driving the weir stepper position `u` \[steps\] so that the level `y` \[cm\]
//! in front of the lagoon inlet tracks a reference:
//!
//! * [`pi::Pi`]: a position-form PI with back-calculation anti-windup (the paper's baseline,
//!   tuned by [`tuning::simc_pi`] (Skogestad 2003) or [`tuning::amigo_pi`] (Åström & Hägglund
//!   2006)).
//! * [`model_free::ModelFree`]: the i-P / i-PI / i-PD / i-PID "intelligent" controllers of
//!   Fliess & Join, "Model-free control", Int. J. Control 86(12), 2013, built on the ultra-local
//!   model `dy/dt = F + alpha u`, with the derivative of `y` estimated by Levant's robust exact
//!   differentiator ([`derivative::Levant`], Levant 1998, Automatica 34(3)) or by the algebraic
//!   estimator of Mboup, Join & Fliess 2009, Numer. Algorithms 50 ([`derivative::Algebraic`]).
//!
//! # Architecture invariants
//! * `no_std` core (the default `std` feature only adds `std::error::Error` impls); no
//!   allocation anywhere; floating-point maths through `libm`.
//! * The crate never knows the plant model (the i-PI is model-free by construction) and never
//!   knows the transport or the wall clock: time always comes in as `dt: Seconds`.
//! * Every controller applies the same [`ActuatorLimits`] and reports a [`ControlOutput`].
//!
//! Check of the `no_std` build: `cargo build -p controller --no-default-features`.
//!
//! # Example
//! ```
//! use controller::derivative::{Discretisation, Levant};
//! use controller::model_free::{Kind, ModelFree};
//! use controller::reference::{Reference, Sinusoid};
//! use controller::{paper, ActuatorLimits, Controller, Seconds, Steps};
//!
//! let est = Levant::new(0.01, Discretisation::Implicit).unwrap().into();
//! let mut c = ModelFree::new(Kind::IPI, paper::IPI, est, ActuatorLimits::NOMINAL).unwrap();
//! let tide = Sinusoid::new(33.5, 0.75, 480.0, 0.0).unwrap();
//! c.reset(Steps(1_000_000), 33.5); // bumpless: the command currently applied, the level now
//! let out = c.update(33.5, tide.sample(Seconds(0.0)), Seconds(0.1));
//! assert!(out.sample_valid && out.u >= Steps(0) && out.u <= Steps(2_000_000));
//! ```
#![cfg_attr(not(feature = "std"), no_std)]

pub mod delay_aware;
pub mod derivative;
mod error;
mod limits;
pub mod model_free;
pub mod paper;
pub mod pi;
pub mod reference;
pub mod tuning;

pub use error::GainError;
pub use limits::ActuatorLimits;
pub use wire::{Seconds, Steps};

/// One reference sample: the value and its exact time derivative.
///
/// The derivative always comes from the reference's formula, never from differencing samples
/// (the model-free law feeds it forward, so a differenced derivative would inject noise and a
/// half-period delay).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefSample {
    /// Reference level yr \[cm\].
    pub y_cm: f64,
    /// Its exact time derivative dyr/dt [cm/s].
    pub dy_cm_per_s: f64,
}

impl RefSample {
    /// A sample with both fields finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.y_cm.is_finite() && self.dy_cm_per_s.is_finite()
    }
}

/// What every controller reports per update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Command actually sent \[steps\], after the rate limit, the position clamp and rounding.
    pub u: Steps,
    /// The law's raw value \[steps\] before any limit or rounding (anti-windup diagnostics).
    /// On an invalid sample it is the held command.
    pub u_unlimited: f64,
    /// True when the rate or the position limit changed the command this update (rounding to
    /// whole steps alone does not count).
    pub saturated: bool,
    /// False when the measurement, the reference sample or `dt` was not usable (non-finite, or
    /// `dt <= 0`): the previous command is held and the controller state is frozen.
    pub sample_valid: bool,
    /// Model-free controllers: the estimate `F_k = dy_hat_k - alpha u_{k-1}` [cm/s] of the
    /// ultra-local model. The PI reports `0.0` (it has no such term). Held on an invalid sample.
    pub f_hat_cm_per_s: f64,
    /// The derivative estimate dy_hat [cm/s] the law used. The PI reports `0.0`.
    pub dy_hat_cm_per_s: f64,
}

/// The interface every control law implements.
pub trait Controller {
    /// One control period.
    ///
    /// `y_cm` is the measured controlled level \[cm\], `r` the reference sample at this instant,
    /// `dt` the control period \[s\]. A non-finite `y_cm` or `r`, or a `dt` that is not finite and
    /// positive, is reported (`sample_valid = false`): the previous command is held, the internal
    /// state is not touched and the invalid-sample counter is incremented. Never panics.
    fn update(&mut self, y_cm: f64, r: RefSample, dt: Seconds) -> ControlOutput;

    /// Bumpless (re)start: the command currently applied is `u0`, the level is `y0_cm`.
    ///
    /// Integrators and estimators are initialised so that the first update with `e = 0` (and a
    /// level still at `y0_cm`, reference derivative zero) returns `u0`. Also clears the
    /// invalid-sample counter.
    fn reset(&mut self, u0: Steps, y0_cm: f64);

    /// Number of updates that got an invalid sample since the last reset.
    fn invalid_samples(&self) -> u64;
}

/// True when an update's inputs are usable (see [`Controller::update`]).
#[inline]
pub(crate) fn inputs_valid(y_cm: f64, r: &RefSample, dt: Seconds) -> bool {
    y_cm.is_finite() && r.is_finite() && dt.0.is_finite() && dt.0 > 0.0
}
