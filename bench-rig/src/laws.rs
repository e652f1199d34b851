//! Builds the controllers and references a scenario names, as enums (static dispatch, no
//! allocation on the update path).

use crate::scenario::{
    ControllerSpec, DerivativeSpec, DiscretisationSpec, LawKind, ReferenceSpec, Scenario,
};
use controller::delay_aware::DelayAwareIpi;
use controller::derivative::{Algebraic, Discretisation, Estimator, Levant};
use controller::model_free::{Kind, ModelFree, ModelFreeGains};
use controller::pi::{Pi, PiGains};
use controller::reference::{Constant, M2M4Tide, NaturalSpline, Reference, Sinusoid, Triangle};
use controller::{ActuatorLimits, ControlOutput, Controller, RefSample};
use wire::{Seconds, Steps};

/// Any controller a scenario can name. The model-free variant carries the algebraic
/// estimator's fixed window inline; boxing it would allocate, which the loop must not.
#[allow(clippy::large_enum_variant)]
pub enum AnyController {
    /// `kind = "pi"`: the position-form PI with back-calculation anti-windup.
    Pi(Pi),
    /// `ip`, `ipi`, `ipd`, `ipid`: the intelligent controllers on the ultra-local model
    /// dy/dt = F + alpha u (Fliess and Join), F estimated against the command actually applied.
    ModelFree(ModelFree),
    /// `ipi-delay`: the i-PI with F estimated against the command `delay_samples` periods back
    /// and the ultra-local model as a Smith predictor.
    DelayAware(DelayAwareIpi),
}

impl Controller for AnyController {
    fn update(&mut self, y_cm: f64, r: RefSample, dt: Seconds) -> ControlOutput {
        match self {
            AnyController::Pi(c) => c.update(y_cm, r, dt),
            AnyController::ModelFree(c) => c.update(y_cm, r, dt),
            AnyController::DelayAware(c) => c.update(y_cm, r, dt),
        }
    }
    fn reset(&mut self, u0: Steps, y0_cm: f64) {
        match self {
            AnyController::Pi(c) => c.reset(u0, y0_cm),
            AnyController::ModelFree(c) => c.reset(u0, y0_cm),
            AnyController::DelayAware(c) => c.reset(u0, y0_cm),
        }
    }
    fn invalid_samples(&self) -> u64 {
        match self {
            AnyController::Pi(c) => c.invalid_samples(),
            AnyController::ModelFree(c) => c.invalid_samples(),
            AnyController::DelayAware(c) => c.invalid_samples(),
        }
    }
}

/// The model-free gains a spec carries (None for the PI).
pub fn model_free_gains(spec: &ControllerSpec) -> Option<ModelFreeGains> {
    let kind = spec.law_kind();
    kind.is_model_free().then(|| ModelFreeGains {
        alpha_cm_per_s_step: ControllerSpec::gain(&spec.alpha_cm_per_s_step),
        kp_steps_per_cm: ControllerSpec::gain(&spec.kp_steps_per_cm),
        ti_s: if kind.has_integral() {
            ControllerSpec::gain(&spec.ti_s)
        } else {
            f64::INFINITY
        },
        td_s: ControllerSpec::gain(&spec.td_s),
    })
}

/// Builds the controller of a validated spec.
pub fn build_controller(
    spec: &ControllerSpec,
    limits: ActuatorLimits,
) -> Result<AnyController, String> {
    let kind = spec.law_kind();
    if kind == LawKind::Pi {
        let gains = PiGains {
            kp_steps_per_cm: ControllerSpec::gain(&spec.kp_steps_per_cm),
            ti_s: ControllerSpec::gain(&spec.ti_s),
        };
        return Pi::new(gains, limits)
            .map(AnyController::Pi)
            .map_err(|e| format!("{}: {e}", spec.name));
    }
    let gains =
        model_free_gains(spec).ok_or_else(|| format!("{}: no model-free gains", spec.name))?;
    let estimator = match spec.derivative.as_ref() {
        Some(DerivativeSpec::Levant {
            l_cm_per_s2,
            discretisation,
        }) => {
            let disc = match discretisation {
                DiscretisationSpec::Explicit => Discretisation::Explicit,
                DiscretisationSpec::Implicit => Discretisation::Implicit,
            };
            Estimator::Levant(
                Levant::new(*l_cm_per_s2, disc).map_err(|e| format!("{}: {e}", spec.name))?,
            )
        }
        Some(DerivativeSpec::Algebraic { window_samples }) => Estimator::Algebraic(
            Algebraic::new(*window_samples).map_err(|e| format!("{}: {e}", spec.name))?,
        ),
        None => {
            return Err(format!(
                "{}: a model-free law needs a derivative estimator",
                spec.name
            ))
        }
    };
    if kind == LawKind::IpiDelay {
        let d = spec
            .delay_samples
            .as_ref()
            .map(|d| *d.get_ref())
            .unwrap_or(0);
        let bp = spec
            .predictor_gain_cm_per_s_step
            .as_ref()
            .map(|v| *v.get_ref());
        return DelayAwareIpi::new(gains, d, bp, estimator, limits)
            .map(AnyController::DelayAware)
            .map_err(|e| format!("{}: {e}", spec.name));
    }
    let k = match kind {
        LawKind::Ip => Kind::IP,
        LawKind::Ipi => Kind::IPI,
        LawKind::Ipd => Kind::IPD,
        _ => Kind::IPID,
    };
    ModelFree::new(k, gains, estimator, limits)
        .map(AnyController::ModelFree)
        .map_err(|e| format!("{}: {e}", spec.name))
}

/// Any reference a scenario can name.
pub enum AnyReference {
    /// `kind = "sinusoid"`: mean + a sin(2 pi t / T + phase).
    Sinusoid(Sinusoid),
    /// `kind = "tide"`: M2 plus its M4 overtide, scaled to the requested range and mid-range.
    Tide(M2M4Tide),
    /// `kind = "triangle"`: the symmetric triangular wave.
    Triangle(Triangle),
    /// `kind = "constant"`: a set point.
    Constant(Constant),
    /// `kind = "gauge"`: the natural cubic spline through a tide-gauge record's processed
    /// points.
    Gauge(NaturalSpline),
}

impl Reference for AnyReference {
    fn sample(&self, t: Seconds) -> RefSample {
        match self {
            AnyReference::Sinusoid(r) => r.sample(t),
            AnyReference::Tide(r) => r.sample(t),
            AnyReference::Triangle(r) => r.sample(t),
            AnyReference::Constant(r) => r.sample(t),
            AnyReference::Gauge(r) => r.sample(t),
        }
    }
}

/// Builds the reference of a spec.
pub fn build_reference(spec: &ReferenceSpec) -> Result<AnyReference, String> {
    Ok(match spec {
        ReferenceSpec::Gauge { points, .. } => {
            let t: Vec<f64> = points.iter().map(|p| p.0).collect();
            let y: Vec<f64> = points.iter().map(|p| p.1).collect();
            AnyReference::Gauge(NaturalSpline::new(&t, &y).map_err(|e| format!("reference: {e}"))?)
        }
        _ => build_formula_reference(spec)?,
    })
}

fn build_formula_reference(spec: &ReferenceSpec) -> Result<AnyReference, String> {
    Ok(match *spec {
        ReferenceSpec::Sinusoid {
            mean_cm,
            amplitude_cm,
            period_s,
            phase_deg,
        } => AnyReference::Sinusoid(Sinusoid {
            mean_cm,
            amplitude_cm,
            period_s,
            phase_rad: phase_deg.to_radians(),
        }),
        ReferenceSpec::Tide {
            mean_cm,
            range_cm,
            period_s,
            ratio_a4_a2,
            psi_deg,
        } => AnyReference::Tide(
            M2M4Tide::new(mean_cm, range_cm, period_s, ratio_a4_a2, psi_deg)
                .map_err(|e| format!("reference: {e}"))?,
        ),
        ReferenceSpec::Triangle {
            mean_cm,
            amplitude_cm,
            period_s,
        } => AnyReference::Triangle(Triangle {
            mean_cm,
            amplitude_cm,
            period_s,
        }),
        ReferenceSpec::Constant { level_cm } => AnyReference::Constant(Constant { y_cm: level_cm }),
        ReferenceSpec::Gauge { .. } => {
            return Err("a gauge reference is built from its points".into())
        }
    })
}

/// The level a run of `sc` starts at: its `initial_level_cm`, or its reference at t = 0.
pub fn initial_level_cm(sc: &Scenario) -> Result<f64, String> {
    if let Some(l) = &sc.file.scenario.initial_level_cm {
        return Ok(*l.get_ref());
    }
    let r = build_reference(&sc.file.reference)?;
    Ok(r.sample(Seconds(0.0)).y_cm)
}
