//! The `[drive]` table checked and assembled into the drive chain (src/drive.rs).

use crate::check::{Ctx, Rule};
use crate::drive::{Drive, DriveSpec};
use crate::error::{ModelError, ModelErrorKind as K};
use toml::Spanned;

use crate::model::{Num, RawDrive};

/// Largest microstep division a model may declare (see `microsteps_per_step`).
pub const MAX_MICROSTEPS_PER_STEP: i64 = 4096;

pub(crate) fn build_drive(cx: &Ctx<'_>, d: &Spanned<RawDrive>) -> Result<Drive, ModelError> {
    let r = d.get_ref();
    let (pg, st, dr, wg, ls, es, ld) = (
        &r.pulse_generator,
        &r.stepper,
        &r.driver,
        &r.worm_gear,
        &r.lead_screw,
        &r.end_stops,
        &r.load,
    );
    let pos = |f: &str, v: &Num, what: &str| cx.num(f, v, Rule::Positive, what);
    let nonneg = |f: &str, v: &Num, what: &str| cx.num(f, v, Rule::NonNegative, what);
    let full_steps_per_rev = cx.int(
        "full_steps_per_rev",
        &st.full_steps_per_rev,
        4,
        "a whole number of full steps >= 4",
    )?;
    if full_steps_per_rev % 4 != 0 {
        return Err(ModelError::new(
            K::InvalidValue,
            cx.origin,
            cx.at(&st.full_steps_per_rev),
            "full_steps_per_rev",
            "a multiple of 4 (two-phase hybrid: Nr = steps/4)",
            full_steps_per_rev.to_string(),
        ));
    }
    let spec = DriveSpec {
        name: r.name.get_ref().clone(),
        max_rate_steps_per_s: pos(
            "max_rate_steps_per_s",
            &pg.max_rate_steps_per_s,
            "a positive rate in step/s",
        )?,
        acceleration_steps_per_s2: pos(
            "acceleration_steps_per_s2",
            &pg.acceleration_steps_per_s2,
            "a positive acceleration in step/s^2",
        )?,
        tick_s: pos("tick_s", &pg.tick_s, "a positive time in s")?,
        full_steps_per_rev,
        // the full-fidelity drive tabulates one electrical cycle (4 x microsteps entries);
        // drivers stop at 256 (a few at 1024), so 4096 bounds a hostile value's table
        microsteps_per_step: cx.int_in(
            "microsteps_per_step",
            &st.microsteps_per_step,
            1,
            MAX_MICROSTEPS_PER_STEP,
            "a whole number from 1 to 4096",
        )?,
        resistance_ohm: pos(
            "resistance_ohm",
            &st.resistance_ohm,
            "a positive resistance in ohm",
        )?,
        inductance_h: pos(
            "inductance_h",
            &st.inductance_h,
            "a positive inductance in H",
        )?,
        inertia_kg_m2: pos(
            "inertia_kg_m2",
            &st.inertia_kg_m2,
            "a positive inertia in kg m^2",
        )?,
        current_rms_a: pos(
            "current_rms_a",
            &st.current_rms_a,
            "a positive current in A",
        )?,
        nominal_torque_n_m: pos(
            "nominal_torque_n_m",
            &st.nominal_torque_n_m,
            "a positive torque in N m",
        )?,
        viscous_damping_n_m_s_per_rad: nonneg(
            "viscous_damping_n_m_s_per_rad",
            &st.viscous_damping_n_m_s_per_rad,
            "a damping >= 0",
        )?,
        detent_torque_n_m: nonneg(
            "detent_torque_n_m",
            &st.detent_torque_n_m,
            "a torque >= 0 in N m",
        )?,
        iron_loss_resistance_ohm: pos(
            "iron_loss_resistance_ohm",
            &st.iron_loss_resistance_ohm,
            "a positive resistance in ohm",
        )?,
        bus_voltage_v: pos(
            "bus_voltage_v",
            &dr.bus_voltage_v,
            "a positive voltage in V",
        )?,
        current_loop_bandwidth_hz: pos(
            "current_loop_bandwidth_hz",
            &dr.current_loop_bandwidth_hz,
            "a positive bandwidth in Hz",
        )?,
        worm_ratio: pos("ratio", &wg.ratio, "a positive gear ratio")?,
        worm_efficiency: cx.num(
            "efficiency",
            &wg.efficiency,
            Rule::Fraction,
            "an efficiency in (0, 1]",
        )?,
        lead_mm: pos("lead_mm", &ls.lead_mm, "a positive lead in mm")?,
        screw_efficiency: cx.num(
            "efficiency",
            &ls.efficiency,
            Rule::Fraction,
            "an efficiency in (0, 1]",
        )?,
        min_travel_mm: cx.num(
            "min_travel_mm",
            &es.min_travel_mm,
            Rule::Finite,
            "a finite travel in mm",
        )?,
        max_travel_mm: cx.num(
            "max_travel_mm",
            &es.max_travel_mm,
            Rule::Finite,
            "a finite travel in mm",
        )?,
        moving_mass_kg: nonneg("moving_mass_kg", &ld.moving_mass_kg, "a mass >= 0 in kg")?,
        friction_torque_n_m: nonneg(
            "friction_torque_n_m",
            &ld.friction_torque_n_m,
            "a torque >= 0 in N m",
        )?,
    };
    if spec.max_travel_mm <= spec.min_travel_mm {
        return Err(ModelError::new(
            K::InvalidValue,
            cx.origin,
            cx.at(&es.max_travel_mm),
            "max_travel_mm",
            "a travel above min_travel_mm",
            format!("{:?}", spec.max_travel_mm),
        ));
    }
    let drive = Drive::derive(spec);
    for (f, v) in [
        ("min_travel_mm", &es.min_travel_mm),
        ("max_travel_mm", &es.max_travel_mm),
    ] {
        let steps = v.get_ref() * drive.steps_per_mm;
        if (steps - steps.round()).abs() > 1e-6 || steps.abs() > 1e15 {
            return Err(ModelError::new(
                K::InvalidValue,
                cx.origin,
                cx.at(v),
                f,
                "a travel that is a whole number of steps",
                format!("{steps} steps"),
            ));
        }
    }
    if drive.max_steps <= drive.min_steps {
        return Err(ModelError::new(
            K::InvalidValue,
            cx.origin,
            cx.at(&es.max_travel_mm),
            "max_travel_mm",
            "a travel at least one step above min_travel_mm",
            format!(
                "{:?} ({} steps, as many as the lower end)",
                drive.spec.max_travel_mm, drive.max_steps
            ),
        ));
    }
    Ok(drive)
}
