//! The flume's effect library: every effect at every place of the flume where its physics can
//! occur (drive: the command, the motor, the screw; sensors: each mapped probe and the weir
//! potentiometer; state: each volume, the pump, the weir, the inlet). Effects at a sensor the
//! recording does not map are not offered. An offset at a sensor whose offset the model file
//! marks uncertain is the calibrated field itself; it is offered only when the recalibration
//! put that field on a bound, as the offset beyond the bound (one-sided), so an effect and a
//! calibrated field never stand in for each other silently. A leak from the sea basin, `k hc`,
//! is the pump curve's term `-Q0 beta hc` once the pump flow is recalibrated: one effect, whose
//! place names both.

use crate::effects::{Effect, EffectKind};
use crate::param::Param;

/// What the library needs to know of the rig and its data.
pub struct LibraryContext {
    /// Sea probe and weir potentiometer mapped.
    pub has_sea: bool,
    /// Weir potentiometer mapped.
    pub has_pot: bool,
    /// Largest inlet reading \[cm\].
    pub inlet_max_cm: f64,
    /// Largest sea reading \[cm\] (NaN when unmapped).
    pub sea_max_cm: f64,
    /// Quantiles of the replayed crest speed [mm/s]: (max, 99 %, 90 %, 70 %).
    pub speeds_mm_s: [f64; 4],
    /// `g Af (1/Ac + 1/At)` [m/s^2] of the model file: a water column of length `L` in the
    /// inlet makes the sea and the lagoon a Helmholtz oscillator of period `2 pi sqrt(L / this)`.
    pub inlet_stiffness_m_per_s2: f64,
    /// The positioner window \[mm\] a scan of the potentiometer points at
    /// (`drive::scan_window`), when it is mapped.
    pub positioner_start_mm: Option<f64>,
    /// Per sensor site (`inlet_probe`, `sea_probe`, `pot`): `None` when its offset is not
    /// calibrated; else the index of its field among the base parameters and `0` calibrated
    /// inside its bounds, `+1 | -1` at its upper/lower bound.
    pub offset_at_bound: [(&'static str, Option<(usize, i8)>); 3],
}

const INLET: &str = "inlet level probe (probe_inlet)";
const SEA: &str = "sea level probe (probe_sea)";
const POT: &str = "weir potentiometer (weir_pot)";

/// The library for this rig and its data.
pub fn library(cx: &LibraryContext) -> Vec<Effect> {
    let mut v = drive_effects(cx);
    v.extend(sensor_effects(cx));
    v.extend(state_effects(cx));
    v
}

fn drive_effects(cx: &LibraryContext) -> Vec<Effect> {
    let p = Param::free;
    let [vmax, q99, q90, q70] = cx.speeds_mm_s;
    vec![
        Effect::new(
            EffectKind::Backlash,
            "between lead screw and weir",
            "input",
            vec![p("backlash_mm", "mm", 0.0, 0.0, 1.0)],
        )
        .with_starts(vec![vec![0.05], vec![0.2]]),
        Effect::new(
            EffectKind::TransportDelay,
            "command -> drive",
            "input",
            vec![p("delay_s", "s", 0.0, 0.0, 3.0)],
        )
        .with_starts(vec![vec![0.1], vec![0.3], vec![1.0]]),
        Effect::new(
            EffectKind::DeadZone,
            "drive (screw to weir, from rest)",
            "input",
            vec![p("dead_zone_mm", "mm", 0.0, 0.0, 1.0)],
        )
        .with_starts(vec![vec![0.02], vec![0.1]]),
        // the same window at the positioner, before the drive: the weir moves at the drive's
        // rate once a target is taken; its cost is a staircase in the window (the commands are
        // whole steps) with a narrow notch at the true one, so its first start is the scan of
        // the potentiometer, then a grid by fourfold from twice its noise; its difference step
        // is that noise (1 % of the box)
        Effect::new(
            EffectKind::DeadZone,
            "drive positioner (in-position window on the command)",
            "input",
            vec![p("positioner_band_mm", "mm", 0.0, 0.0, 1.0).with_fd_step(0.01)],
        )
        .at_site("positioner")
        .with_starts(
            cx.positioner_start_mm
                .into_iter()
                .chain([0.02, 0.08, 0.32])
                .map(|b| vec![b])
                .collect(),
        ),
        // null: above every speed the drive reaches
        Effect::new(
            EffectKind::MissedSteps,
            "stepper (steps lost above a crest speed)",
            "input",
            vec![p("missed_above_mm_s", "mm/s", 2.0 * vmax, 1e-3, 2.0 * vmax)],
        )
        .with_starts(vec![vec![q99], vec![q90], vec![q70]]),
    ]
}

/// A sensor's offset effect: free both ways when its offset is not calibrated, one-sided
/// beyond the bound it sits on when it is, absent when it is calibrated inside its bounds.
fn offset(
    cx: &LibraryContext,
    site: &'static str,
    place: &str,
    name: &str,
    unit: &'static str,
    span: f64,
) -> Option<Effect> {
    let at = cx
        .offset_at_bound
        .iter()
        .find(|s| s.0 == site)
        .and_then(|s| s.1);
    let (lo, hi, place, extends) = match at {
        None => (-span, span, place.to_string(), None),
        Some((_, 0)) => return None,
        Some((i, s)) if s > 0 => (
            0.0,
            span,
            format!("{place}, beyond the model file's upper bound"),
            Some(i),
        ),
        Some((i, _)) => (
            -span,
            0.0,
            format!("{place}, beyond the model file's lower bound"),
            Some(i),
        ),
    };
    let e = Effect::new(
        EffectKind::SensorOffset,
        &place,
        "output",
        vec![Param::free(name, unit, 0.0, lo, hi)],
    )
    .at_site(site);
    Some(match extends {
        Some(i) => e.extending(i),
        None => e,
    })
}

fn sensor_effects(cx: &LibraryContext) -> Vec<Effect> {
    let p = Param::free;
    let mut v = Vec::new();
    v.extend(offset(cx, "inlet_probe", INLET, "offset_cm", "cm", 1.0));
    v.push(
        Effect::new(
            EffectKind::SensorLag,
            INLET,
            "output",
            vec![p("lag_s", "s", 0.0, 0.0, 30.0)],
        )
        .at_site("inlet_probe")
        .with_starts(vec![vec![1.0], vec![5.0]]),
    );
    let ymax = cx.inlet_max_cm;
    v.push(
        Effect::new(
            EffectKind::SensorSaturation,
            INLET,
            "output",
            vec![p("probe_max_cm", "cm", 60.0, 20.0, 60.0)],
        )
        .at_site("inlet_probe")
        .with_starts(vec![vec![ymax - 0.05], vec![ymax - 0.2]]),
    );
    if cx.has_sea {
        v.extend(offset(cx, "sea_probe", SEA, "sea_offset_cm", "cm", 1.0));
        v.push(
            Effect::new(
                EffectKind::SensorLag,
                SEA,
                "output",
                vec![p("sea_lag_s", "s", 0.0, 0.0, 30.0)],
            )
            .at_site("sea_probe")
            .with_starts(vec![vec![1.0], vec![5.0]]),
        );
        let smax = cx.sea_max_cm;
        v.push(
            Effect::new(
                EffectKind::SensorSaturation,
                SEA,
                "output",
                vec![p("sea_probe_max_cm", "cm", 60.0, 20.0, 60.0)],
            )
            .at_site("sea_probe")
            .with_starts(vec![vec![smax - 0.05], vec![smax - 0.2]]),
        );
    }
    if cx.has_pot {
        v.extend(offset(cx, "pot", POT, "pot_offset_mm", "mm", 2.0));
    }
    v
}

/// Starting columns \[m\] of the inlet inertia: the lengths whose sea-lagoon oscillation has a
/// period of the Renard R10 series from 4 s to 50 s (`L = k (T / 2 pi)^2`, `k` the inlet's
/// stiffness [m/s^2]), at most `max_m`. The period, not the length, sets how a start's free run
/// lines up with the data (an oscillation a quarter period off costs more than none at all), so
/// the grid is even in the log of the period, finely enough (ratio 1.25) that one start is
/// within an eighth of any period in the range.
fn inertia_starts(k: f64, max_m: f64) -> Vec<Vec<f64>> {
    const R10: [f64; 12] = [
        4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0,
    ];
    R10.iter()
        .map(|t| k * (t / std::f64::consts::TAU).powi(2))
        .filter(|l| l.is_finite() && *l > 0.0 && *l <= max_m)
        .map(|l| vec![l])
        .collect()
}

fn seiche(place: &str, site: &'static str, periods: [f64; 3]) -> Effect {
    let p = Param::free;
    Effect::new(
        EffectKind::SeicheMode,
        place,
        "state",
        vec![
            p("seiche_kappa_per_m2", "1/m^2", 0.0, -100.0, 100.0),
            p("seiche_period_s", "s", periods[1], 0.5, 30.0),
            p("seiche_zeta", "-", 0.1, 0.005, 1.0),
        ],
    )
    .at_site(site)
    .with_starts(
        periods
            .iter()
            .flat_map(|&t| [vec![2.0, t, 0.1], vec![-2.0, t, 0.1]])
            .collect(),
    )
}

fn state_effects(cx: &LibraryContext) -> Vec<Effect> {
    let p = Param::free;
    let ymax = cx.inlet_max_cm * 0.01;
    let smax = if cx.sea_max_cm.is_finite() {
        cx.sea_max_cm * 0.01
    } else {
        ymax
    };
    let mut v = vec![
        Effect::new(
            EffectKind::Overflow,
            "sea basin spill (Vc1)",
            "state",
            vec![
                p("spill_level_m", "m", 0.6, 0.2, 0.6),
                p("spill_width_m", "m", 0.0, 0.0, 0.5),
            ],
        )
        .at_site("sea")
        .with_starts(vec![vec![smax - 0.002, 0.02], vec![smax - 0.006, 0.02]]),
        Effect::new(
            EffectKind::Overflow,
            "lagoon margins (Vc2)",
            "state",
            vec![
                p("lagoon_spill_level_m", "m", 0.6, 0.2, 0.6),
                p("lagoon_spill_width_m", "m", 0.0, 0.0, 0.5),
            ],
        )
        .at_site("lagoon")
        .with_starts(vec![vec![ymax - 0.002, 0.02], vec![ymax - 0.006, 0.02]]),
        Effect::new(
            EffectKind::Leakage,
            "lagoon (Vc2) to the reservoir",
            "state",
            vec![p("leak_1e4_m2_per_s", "1e-4 m^2/s", 0.0, 0.0, 200.0)],
        )
        .at_site("lagoon"),
        Effect::new(
            EffectKind::PumpCurve,
            "pump (flow falling with sea level), or a leak from the sea basin: the same term",
            "state",
            vec![p("pump_beta_per_m", "1/m", 0.0, -10.0, 10.0)],
        ),
        Effect::new(
            EffectKind::HeadDependentCd,
            "weir (discharge coefficient with head)",
            "state",
            vec![p("cd_gamma", "-", 0.0, -1.0, 1.0)],
        ),
        Effect::new(
            EffectKind::InletInertia,
            "inlet (exchange flow)",
            "state",
            vec![p("inlet_column_m", "m", 0.0, 0.0, 20.0)],
        )
        .with_starts(inertia_starts(cx.inlet_stiffness_m_per_s2, 20.0)),
        seiche(
            "lagoon (seen by the inlet probe, forced by the exchange flow)",
            "lagoon",
            [3.0, 7.6, 15.0],
        ),
    ];
    if cx.has_sea {
        v.push(seiche(
            "sea basin (seen by the sea probe, forced by the weir discharge)",
            "sea",
            [1.8, 4.4, 9.0],
        ));
    }
    v
}
