//! Parameter scaling for plant variations ([`Plant::with_scaled_parameter`]).

use crate::build::Rule;
use crate::drive::Drive;
use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::ElementKind;
use crate::plant::Plant;
use crate::sensors::SensorKind;

fn unknown(component: &str, field: &str, what: &str) -> ModelError {
    ModelError::new(
        K::UnknownParameter,
        "with_scaled_parameter",
        None,
        format!("{component}.{field}"),
        what,
        "no such parameter",
    )
}

fn out_of_range(component: &str, field: &str, factor: f64, what: &str) -> ModelError {
    ModelError::new(
        K::InvalidValue,
        "with_scaled_parameter",
        None,
        format!("{component}.{field}"),
        what,
        format!("{factor:?}"),
    )
}

impl Plant {
    /// Scale a named parameter for plant variations, e.g. `("inlet", "area_m2", 1.3)`,
    /// `("weir", "discharge_coefficient", 0.9)`, `("pump", "flow_m3_s", 1.05)`, a sensor's
    /// noise sigma, `resolution_mm` (its quantisation step), offset or `delay_s`, or a drive
    /// parameter such as `("drive", "resistance_ohm", 1.1)`. Errors on unknown names or when a
    /// finite factor gives an invalid value (e.g. a negative area). A non-finite factor is
    /// accepted so robustness tests can inject it: the plant then reports
    /// `Health::NonFinite` on its first step and refuses `equilibrium`.
    pub fn with_scaled_parameter(
        &self,
        component: &str,
        field: &str,
        factor: f64,
    ) -> Result<Plant, ModelError> {
        let mut p = self.clone();
        let bad = |v: f64, rule: Rule| {
            if factor.is_finite() && !rule.ok(v) {
                Err(ModelError::new(
                    K::InvalidValue,
                    "with_scaled_parameter",
                    None,
                    format!("{component}.{field}"),
                    "a factor that keeps the parameter in range",
                    format!("{factor:?} (value {v:?})"),
                ))
            } else {
                Ok(())
            }
        };
        let scale = |x: &mut f64, rule: Rule| -> Result<(), ModelError> {
            let v = *x * factor;
            bad(v, rule)?;
            *x = v;
            Ok(())
        };
        if let Some(v) = p.net.volumes.iter_mut().find(|v| v.name == component) {
            match field {
                "area_m2" => scale(&mut v.area_m2, Rule::Positive)?,
                "max_level_m" => scale(&mut v.max_level_m, Rule::Positive)?,
                "initial_level_m" => scale(&mut v.initial_level_m, Rule::NonNegative)?,
                _ => {
                    return Err(unknown(
                        component,
                        field,
                        "area_m2, max_level_m or initial_level_m",
                    ))
                }
            }
            if v.initial_level_m > v.max_level_m {
                return Err(out_of_range(
                    component,
                    field,
                    factor,
                    "a factor that keeps initial_level_m no higher than max_level_m",
                ));
            }
        } else if let Some(r) = p.net.reservoirs.iter_mut().find(|r| r.name == component) {
            match field {
                "volume_m3" => scale(&mut r.volume_m3, Rule::NonNegative)?,
                _ => return Err(unknown(component, field, "volume_m3")),
            }
        } else if let Some(e) = p.net.elements.iter_mut().find(|e| e.name == component) {
            match (&mut e.kind, field) {
                (ElementKind::Orifice { area_m2, .. }, "area_m2") => {
                    scale(area_m2, Rule::Positive)?
                }
                (ElementKind::Orifice { laminar_head_m, .. }, "laminar_head_m") => {
                    scale(laminar_head_m, Rule::Positive)?
                }
                (ElementKind::Weir { width_m, .. }, "width_m") => scale(width_m, Rule::Positive)?,
                (
                    ElementKind::Weir {
                        discharge_coefficient,
                        ..
                    },
                    "discharge_coefficient",
                ) => scale(discharge_coefficient, Rule::Fraction)?,
                (
                    ElementKind::Weir {
                        crest_at_zero_m, ..
                    },
                    "crest_at_zero_m",
                ) => scale(crest_at_zero_m, Rule::NonNegative)?,
                (ElementKind::Pump { flow_m3_s }, "flow_m3_s") => {
                    scale(flow_m3_s, Rule::NonNegative)?
                }
                _ => return Err(unknown(component, field, "a parameter of this element")),
            }
        } else if let Some(s) = p.sensors.iter_mut().find(|s| s.name == component) {
            match (&mut s.kind, field) {
                (SensorKind::Probe { noise_sigma_cm, .. }, "noise_sigma_cm") => {
                    scale(noise_sigma_cm, Rule::NonNegative)?
                }
                (SensorKind::Probe { offset_cm, .. }, "offset_cm") => {
                    scale(offset_cm, Rule::Finite)?
                }
                (SensorKind::Probe { resolution_cm, .. }, "resolution_mm") => {
                    scale(resolution_cm, Rule::NonNegative)?
                }
                (SensorKind::Potentiometer { noise_sigma_mm, .. }, "noise_sigma_mm") => {
                    scale(noise_sigma_mm, Rule::NonNegative)?
                }
                (SensorKind::Potentiometer { offset_mm, .. }, "offset_mm") => {
                    scale(offset_mm, Rule::Finite)?
                }
                (SensorKind::Potentiometer { resolution_mm, .. }, "resolution_mm") => {
                    scale(resolution_mm, Rule::NonNegative)?
                }
                (_, "delay_s") => {
                    scale(&mut s.delay_s, Rule::NonNegative)?;
                    if s.delay_s > crate::bounds::max_delay_s(p.solver.max_substep_s) {
                        return Err(out_of_range(
                            component,
                            field,
                            factor,
                            "a factor that keeps the delay within what its history holds (bounds::max_delay_s)",
                        ));
                    }
                }
                _ => return Err(unknown(component, field, "a parameter of this sensor")),
            }
        } else if component == p.drive.spec.name {
            let mut s = p.drive.spec.clone();
            // The rule of each field is the model file's (build.rs): positive, or >= 0.
            let (x, rule) = match field {
                "max_rate_steps_per_s" => (&mut s.max_rate_steps_per_s, Rule::Positive),
                "acceleration_steps_per_s2" => (&mut s.acceleration_steps_per_s2, Rule::Positive),
                "resistance_ohm" => (&mut s.resistance_ohm, Rule::Positive),
                "inductance_h" => (&mut s.inductance_h, Rule::Positive),
                "inertia_kg_m2" => (&mut s.inertia_kg_m2, Rule::Positive),
                "current_rms_a" => (&mut s.current_rms_a, Rule::Positive),
                "nominal_torque_n_m" => (&mut s.nominal_torque_n_m, Rule::Positive),
                "viscous_damping_n_m_s_per_rad" => {
                    (&mut s.viscous_damping_n_m_s_per_rad, Rule::NonNegative)
                }
                "detent_torque_n_m" => (&mut s.detent_torque_n_m, Rule::NonNegative),
                "iron_loss_resistance_ohm" => (&mut s.iron_loss_resistance_ohm, Rule::Positive),
                "bus_voltage_v" => (&mut s.bus_voltage_v, Rule::Positive),
                "current_loop_bandwidth_hz" => (&mut s.current_loop_bandwidth_hz, Rule::Positive),
                "moving_mass_kg" => (&mut s.moving_mass_kg, Rule::NonNegative),
                "friction_torque_n_m" => (&mut s.friction_torque_n_m, Rule::NonNegative),
                _ => {
                    return Err(unknown(
                        component,
                        field,
                        "a scalable drive parameter (kinematic ratios are fixed)",
                    ))
                }
            };
            scale(x, rule)?;
            p.drive = Drive::derive(s);
        } else {
            return Err(unknown(component, field, "the name of a component"));
        }
        p.finite = p.finite && factor.is_finite();
        // The channel is laid out from the areas and carries the orifice, weir and pump values:
        // rebuild it from the scaled plant (a non-finite plant keeps the old one and refuses to
        // step anyway).
        if let (Some(sea), true) = (&p.sea, p.finite) {
            let rebuilt = p.sea_channel(sea.spec).map_err(|e| {
                ModelError::new(
                    K::InvalidValue,
                    "with_scaled_parameter",
                    None,
                    format!("{component}.{field}"),
                    "a factor the Saint-Venant sea basin still fits",
                    format!("{factor:?} ({e})"),
                )
            })?;
            p.sea = Some(rebuilt);
        }
        Ok(p)
    }
}
