//! Parameter changes: scaling for plant variations ([`Plant::with_scaled_parameter`]) and
//! setting a value, what a fit of the model does ([`Plant::with_parameter`]). Both go through
//! one setter, so a field is scalable exactly when it is settable, under the rule the model
//! file holds it to (src/build.rs).

use crate::check::Rule;
use crate::drive::Drive;
use crate::error::{ModelError, ModelErrorKind as K};
use crate::hydraulics::{ElementKind, VolumeP};
use crate::plant::Plant;
use crate::sensors::SensorKind;

/// How a parameter changes: by a factor or to a value (named in error messages).
#[derive(Clone, Copy)]
enum Change {
    Scale(f64),
    Set(f64),
}

impl Change {
    fn of(self, old: f64) -> f64 {
        match self {
            Change::Scale(f) => old * f,
            Change::Set(v) => v,
        }
    }
    fn origin(self) -> &'static str {
        match self {
            Change::Scale(_) => "with_scaled_parameter",
            Change::Set(_) => "with_parameter",
        }
    }
    /// Whether the change itself is finite (a non-finite factor is let through on purpose).
    fn finite(self) -> bool {
        match self {
            Change::Scale(f) | Change::Set(f) => f.is_finite(),
        }
    }
    fn found(self) -> String {
        match self {
            Change::Scale(f) => format!("{f:?}"),
            Change::Set(v) => format!("the value {v:?}"),
        }
    }
}

fn unknown(c: Change, component: &str, field: &str, what: &str) -> ModelError {
    ModelError::new(
        K::UnknownParameter,
        c.origin(),
        None,
        format!("{component}.{field}"),
        what,
        "no such parameter",
    )
}

fn out_of_range(c: Change, component: &str, field: &str, what: &str) -> ModelError {
    ModelError::new(
        K::InvalidValue,
        c.origin(),
        None,
        format!("{component}.{field}"),
        what,
        c.found(),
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
        self.changed(component, field, Change::Scale(factor))
    }

    /// The plant with parameter `component.field` set to `value` (in the field's unit, as the
    /// model file writes it): the parameters [`Plant::with_scaled_parameter`] scales, under the
    /// same rules (a non-finite value is refused, as in a model file). A fit moves the `[uncertain]` fields with it (`kind.name.field` there is
    /// `name`, `field` here).
    pub fn with_parameter(
        &self,
        component: &str,
        field: &str,
        value: f64,
    ) -> Result<Plant, ModelError> {
        self.changed(component, field, Change::Set(value))
    }

    /// The plant integrated with a finer hydraulic sub-step `max_substep_s` \[s\] (finite,
    /// positive, at most the model's own): the same rig through another integrator setting, so a
    /// recording it makes is not the one the model file's own settings would give (a test of a
    /// fit on data it did not make). Refused when a step of `max_dt_s` would take more than
    /// [`crate::bounds::MAX_SUBSTEPS_PER_STEP`] sub-steps or a sensor's delay would no longer fit
    /// its history ([`crate::bounds::max_delay_s`]).
    pub fn with_max_substep_s(&self, max_substep_s: f64) -> Result<Plant, ModelError> {
        let bad = |what: &str| {
            ModelError::new(
                K::InvalidValue,
                "with_max_substep_s",
                None,
                "solver.max_substep_s",
                what,
                format!("{max_substep_s:?}"),
            )
        };
        if !(max_substep_s.is_finite()
            && max_substep_s > 0.0
            && max_substep_s <= self.solver.max_substep_s)
        {
            return Err(bad(&format!(
                "a finite sub-step in (0, {}] s (the model's own or finer)",
                self.solver.max_substep_s
            )));
        }
        let mut p = self.clone();
        p.solver.max_substep_s = max_substep_s;
        if !crate::bounds::counts(p.solver.steps(p.tick_s()))
            .iter()
            .all(|c| c.ok())
        {
            return Err(bad("a sub-step that keeps a step of max_dt_s within bounds::MAX_SUBSTEPS_PER_STEP sub-steps"));
        }
        if p.sensors
            .iter()
            .any(|s| s.delay_s > crate::bounds::max_delay_s(max_substep_s))
        {
            return Err(bad(
                "a sub-step whose sensor histories still hold every sensor's delay",
            ));
        }
        Ok(p)
    }

    fn changed(&self, component: &str, field: &str, c: Change) -> Result<Plant, ModelError> {
        let mut p = self.clone();
        let setter = Setter {
            c,
            component,
            field,
        };
        if let Some(v) = p.net.volumes.iter_mut().find(|v| v.name == component) {
            setter.volume(v)?;
        } else if let Some(r) = p.net.reservoirs.iter_mut().find(|r| r.name == component) {
            match field {
                "volume_m3" => setter.apply(&mut r.volume_m3, Rule::NonNegative)?,
                _ => return Err(unknown(c, component, field, "volume_m3")),
            }
        } else if let Some(e) = p.net.elements.iter_mut().find(|e| e.name == component) {
            setter.element(&mut e.kind)?;
        } else if let Some(s) = p.sensors.iter_mut().find(|s| s.name == component) {
            setter.sensor(&mut s.kind, &mut s.delay_s, p.solver.max_substep_s)?;
        } else if let Some(d) = p.drive.as_mut().filter(|d| d.spec.name == component) {
            setter.drive(d)?;
        } else {
            return Err(unknown(c, component, field, "the name of a component"));
        }
        p.finite = p.finite && c.finite();
        // The channel is laid out from the areas and carries the orifice, weir and pump values:
        // rebuild it from the changed plant (a non-finite plant keeps the old one and refuses to
        // step anyway).
        if let (Some(sea), true) = (&p.sea, p.finite) {
            let rebuilt = p.sea_channel(sea.spec).map_err(|e| {
                ModelError::new(
                    K::InvalidValue,
                    c.origin(),
                    None,
                    format!("{component}.{field}"),
                    "a change the Saint-Venant sea basin still fits",
                    format!("{} ({e})", c.found()),
                )
            })?;
            p.sea = Some(rebuilt);
        }
        Ok(p)
    }
}

/// One change of one named field.
struct Setter<'a> {
    c: Change,
    component: &'a str,
    field: &'a str,
}

impl Setter<'_> {
    fn apply(&self, x: &mut f64, rule: Rule) -> Result<(), ModelError> {
        let v = self.c.of(*x);
        // a non-finite factor is let through on purpose (robustness tests); a value set is not
        let refused = match self.c {
            Change::Scale(_) => self.c.finite() && !rule.ok(v),
            Change::Set(_) => !rule.ok(v),
        };
        if refused {
            return Err(ModelError::new(
                K::InvalidValue,
                self.c.origin(),
                None,
                format!("{}.{}", self.component, self.field),
                "a change that keeps the parameter in range",
                format!("{} (value {v:?})", self.c.found()),
            ));
        }
        *x = v;
        Ok(())
    }

    fn unknown(&self, what: &str) -> ModelError {
        unknown(self.c, self.component, self.field, what)
    }

    fn volume(&self, v: &mut VolumeP) -> Result<(), ModelError> {
        match self.field {
            "area_m2" => {
                let old = v.area_m2;
                self.apply(&mut v.area_m2, Rule::Positive)?;
                // a plan area against level scales as a whole with its area at level 0
                if let Some(t) = &mut v.table {
                    *t = t.scaled(v.area_m2 / old);
                }
            }
            "max_level_m" => self.apply(&mut v.max_level_m, Rule::Positive)?,
            "initial_level_m" => self.apply(&mut v.initial_level_m, Rule::NonNegative)?,
            "overflow_level_m" => match &mut v.overflow {
                Some(o) => self.apply(&mut o.level_m, Rule::Positive)?,
                None => return Err(self.unknown("a parameter of this volume (it has no rim)")),
            },
            "overflow_fraction" => match &mut v.overflow {
                Some(o) => self.apply(&mut o.fraction, Rule::NonNegative)?,
                None => return Err(self.unknown("a parameter of this volume (it has no rim)")),
            },
            _ => {
                return Err(self.unknown(
                    "area_m2, max_level_m, initial_level_m, overflow_level_m or overflow_fraction",
                ))
            }
        }
        if v.initial_level_m > v.max_level_m {
            return Err(out_of_range(
                self.c,
                self.component,
                self.field,
                "a change that keeps initial_level_m no higher than max_level_m",
            ));
        }
        Ok(())
    }

    fn element(&self, kind: &mut ElementKind) -> Result<(), ModelError> {
        use ElementKind as E;
        let (x, rule) = match (kind, self.field) {
            (E::Orifice { area_m2, .. }, "area_m2") => (area_m2, Rule::Positive),
            (E::Orifice { laminar_head_m, .. }, "laminar_head_m") => {
                (laminar_head_m, Rule::Positive)
            }
            (E::Orifice { terms, .. }, "discharge_coefficient") => {
                (&mut terms.discharge_coefficient, Rule::Fraction)
            }
            (E::Orifice { terms, .. }, "laminar_m2_s") => {
                (&mut terms.laminar_m2_s, Rule::NonNegative)
            }
            (E::Orifice { terms, .. }, "head_exponent") => (&mut terms.head_exponent, Rule::Finite),
            (E::Orifice { terms, .. }, "reference_head_m") => {
                (&mut terms.reference_head_m, Rule::Positive)
            }
            (E::Weir { width_m, .. } | E::Gate { width_m, .. }, "width_m") => {
                (width_m, Rule::Positive)
            }
            (
                E::Weir {
                    discharge_coefficient,
                    ..
                }
                | E::Gate {
                    discharge_coefficient,
                    ..
                },
                "discharge_coefficient",
            ) => (discharge_coefficient, Rule::Fraction),
            (
                E::Weir {
                    crest_at_zero_m, ..
                },
                "crest_at_zero_m",
            ) => (crest_at_zero_m, Rule::NonNegative),
            (E::Gate { height_m, .. }, "height_m") => (height_m, Rule::NonNegative),
            (E::Pump { flow_m3_s }, "flow_m3_s") => (flow_m3_s, Rule::NonNegative),
            (
                E::VoltPump {
                    curve: crate::components::FlowCurve::Linear { m3_s_per_v },
                },
                "flow_m3_s_per_v",
            ) => (m3_s_per_v, Rule::NonNegative),
            (E::Leak { conductance_m2_s }, "conductance_m2_s") => {
                (conductance_m2_s, Rule::NonNegative)
            }
            _ => return Err(self.unknown("a parameter of this element")),
        };
        self.apply(x, rule)
    }

    fn sensor(
        &self,
        kind: &mut SensorKind,
        delay_s: &mut f64,
        max_substep_s: f64,
    ) -> Result<(), ModelError> {
        use SensorKind as S;
        if self.field == "delay_s" {
            self.apply(delay_s, Rule::NonNegative)?;
            if *delay_s > crate::bounds::max_delay_s(max_substep_s) {
                return Err(out_of_range(
                    self.c,
                    self.component,
                    self.field,
                    "a change that keeps the delay within what its history holds (bounds::max_delay_s)",
                ));
            }
            return Ok(());
        }
        let (x, rule) = match (kind, self.field) {
            (S::Probe { noise_sigma_cm, .. }, "noise_sigma_cm") => {
                (noise_sigma_cm, Rule::NonNegative)
            }
            (S::Probe { offset_cm, .. }, "offset_cm") => (offset_cm, Rule::Finite),
            (S::Probe { resolution_cm, .. }, "resolution_mm") => (resolution_cm, Rule::NonNegative),
            (S::Potentiometer { noise_sigma_mm, .. }, "noise_sigma_mm") => {
                (noise_sigma_mm, Rule::NonNegative)
            }
            (S::Potentiometer { offset_mm, .. }, "offset_mm") => (offset_mm, Rule::Finite),
            (S::Potentiometer { resolution_mm, .. }, "resolution_mm") => {
                (resolution_mm, Rule::NonNegative)
            }
            (S::Level { gain_per_m, .. }, "gain_per_m") => (gain_per_m, Rule::Finite),
            (S::Level { offset, .. }, "offset") => (offset, Rule::Finite),
            (S::Level { noise_sigma, .. }, "noise_sigma") => (noise_sigma, Rule::NonNegative),
            (S::Level { resolution, .. }, "resolution") => (resolution, Rule::NonNegative),
            _ => return Err(self.unknown("a parameter of this sensor")),
        };
        self.apply(x, rule)
    }

    fn drive(&self, d: &mut Drive) -> Result<(), ModelError> {
        let mut s = d.spec.clone();
        // The rule of each field is the model file's (build.rs): positive, or >= 0.
        let (x, rule) = match self.field {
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
                return Err(self.unknown("a scalable drive parameter (kinematic ratios are fixed)"))
            }
        };
        self.apply(x, rule)?;
        *d = Drive::derive(s);
        Ok(())
    }
}
