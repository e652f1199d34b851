//! What the flume family recalibrates: every field the model file marks `[uncertain]`
//! (plant-emulator's `uncertain` table, with its bounds), each mapped to the quantity it sets in
//! the family's equations. A marked field the family cannot vary is an error naming the file,
//! the entry's line and the field; an unmarked field keeps the file's value.

use plant_emulator::UncertainField;

use crate::error::DiagnoseError;
use crate::param::Param;

/// Finite-difference step of the drive's rate and ramp time, relative to their bounds' width:
/// the pulse generator counts whole steps, so a change of 1e-6 of the box (0.008 steps/s of
/// rate) moves no pulse and the Jacobian column would be zero; 1 % of the box (80 steps/s, 4 ms
/// of ramp) moves the crest by several steps per move.
const DRIVE_FD_STEP: f64 = 1e-2;

/// The quantity a recalibrated field sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalKind {
    /// Weir discharge coefficient Cq [-].
    DischargeCoefficient,
    /// Weir crest height at zero travel \[m\].
    CrestAtZero,
    /// Effective inlet area Af [m^2].
    InletArea,
    /// Pump flow Q0 [m^3/s].
    PumpFlow,
    /// Sea control volume area Ac [m^2].
    SeaArea,
    /// Lagoon area At [m^2].
    LagoonArea,
    /// The drive's top step rate [steps/s].
    MaxRate,
    /// The drive's acceleration, fitted as its ramp time `max_rate / acceleration` \[s\] (the
    /// crest depends on 1/a, so the fit is far better conditioned in the ramp time).
    RampTime,
    /// Inlet probe offset \[cm\].
    InletProbeOffset,
    /// Sea probe offset \[cm\].
    SeaProbeOffset,
    /// Weir potentiometer offset \[mm\].
    PotOffset,
}

/// A recalibrated field: what it sets and its bounded parameter.
#[derive(Clone, Debug)]
pub struct Calibrated {
    /// What it sets.
    pub kind: CalKind,
    /// The model file's path of the field.
    pub path: String,
    /// The parameter (value, bounds) in the fitted form.
    pub param: Param,
}

/// The fields the family can recalibrate, as `(kind, component kind, name or "*", field)`.
const MAP: &[(CalKind, &str, &str, &str)] = &[
    (
        CalKind::DischargeCoefficient,
        "weir",
        "*",
        "discharge_coefficient",
    ),
    (CalKind::CrestAtZero, "weir", "*", "crest_at_zero_m"),
    (CalKind::InletArea, "orifice", "*", "area_m2"),
    (CalKind::PumpFlow, "pump", "*", "flow_m3_s"),
    (CalKind::SeaArea, "volume", "sea", "area_m2"),
    (CalKind::LagoonArea, "volume", "lagoon", "area_m2"),
    (
        CalKind::MaxRate,
        "drive",
        "pulse_generator",
        "max_rate_steps_per_s",
    ),
    (
        CalKind::RampTime,
        "drive",
        "pulse_generator",
        "acceleration_steps_per_s2",
    ),
    (
        CalKind::InletProbeOffset,
        "probe",
        "probe_inlet",
        "offset_cm",
    ),
    (CalKind::SeaProbeOffset, "probe", "probe_sea", "offset_cm"),
    (CalKind::PotOffset, "potentiometer", "weir_pot", "offset_mm"),
];

fn kind_of(path: &str) -> Option<CalKind> {
    let seg: Vec<&str> = path.split('.').collect();
    let [a, b, c] = seg.as_slice() else {
        return None;
    };
    MAP.iter()
        .find(|(_, k, n, f)| k == a && (*n == "*" || n == b) && f == c)
        .map(|m| m.0)
}

fn unit_of(kind: CalKind) -> &'static str {
    match kind {
        CalKind::DischargeCoefficient => "-",
        CalKind::CrestAtZero => "m",
        CalKind::InletArea | CalKind::SeaArea | CalKind::LagoonArea => "m^2",
        CalKind::PumpFlow => "m^3/s",
        CalKind::MaxRate => "steps/s",
        CalKind::RampTime => "s",
        CalKind::InletProbeOffset | CalKind::SeaProbeOffset => "cm",
        CalKind::PotOffset => "mm",
    }
}

/// Map the model file's marks to recalibrated parameters. `max_rate` is the file's top step
/// rate (the ramp time's bounds are taken at it).
pub fn from_marks(
    marks: &[UncertainField],
    max_rate_steps_per_s: f64,
    origin: &str,
) -> Result<Vec<Calibrated>, DiagnoseError> {
    let mut out = Vec::with_capacity(marks.len());
    for m in marks {
        let kind = kind_of(&m.path).ok_or_else(|| DiagnoseError::Model {
            path: format!("{origin}:{}", m.line),
            detail: format!(
                "field `uncertain.\"{}\"`: the flume diagnosis cannot recalibrate this field; it recalibrates {}",
                m.path,
                MAP.iter()
                    .map(|(_, k, n, f)| format!("{k}.{}.{f}", if *n == "*" { "<name>" } else { n }))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
        if out.iter().any(|c: &Calibrated| c.kind == kind) {
            return Err(DiagnoseError::Model {
                path: format!("{origin}:{}", m.line),
                detail: format!(
                    "field `uncertain.\"{}\"`: a second mark for the same quantity",
                    m.path
                ),
            });
        }
        let positive = !matches!(
            kind,
            CalKind::InletProbeOffset | CalKind::SeaProbeOffset | CalKind::PotOffset
        );
        if positive && m.low <= 0.0 {
            return Err(DiagnoseError::Model {
                path: format!("{origin}:{}", m.line),
                detail: format!(
                    "field `uncertain.\"{}\"`: bounds [{}, {}] must be positive for this quantity",
                    m.path, m.low, m.high
                ),
            });
        }
        let param = if kind == CalKind::RampTime {
            let r = max_rate_steps_per_s;
            Param::free(
                &m.path.replace("acceleration_steps_per_s2", "ramp_s"),
                "s",
                r / m.value,
                r / m.high,
                r / m.low,
            )
            .with_fd_step(DRIVE_FD_STEP)
        } else if kind == CalKind::MaxRate {
            Param::free(&m.path, unit_of(kind), m.value, m.low, m.high).with_fd_step(DRIVE_FD_STEP)
        } else {
            Param::free(&m.path, unit_of(kind), m.value, m.low, m.high)
        };
        out.push(Calibrated {
            kind,
            path: m.path.clone(),
            param,
        });
    }
    Ok(out)
}
