//! The component-model family's effect library, built from the rig's topology: at the input
//! (a transport delay, a dead band), at every volume (a rim it overflows, a leak), at every
//! orifice (a laminar part, a head-dependent discharge coefficient) and at every measured
//! sensor (saturation, offset, offset with hysteresis, lag, the reading instant). The state-side
//! ones are plant-emulator components inserted into the loaded model (`insert`); the port ones
//! are the sequence transforms of [`crate::effects`]. Every box and starting point comes from the
//! model (a volume's bound, an orifice's upstream area) or the recording (its levels' range, its
//! sample time), never from one rig's numbers.

use plant_emulator::topology::ElementClass;
use plant_emulator::{InputUnit, ModelError, Plant};

use super::Network;
use crate::effects::{Effect, EffectKind};
use crate::model::Experiment;
use crate::param::Param;

/// The measured range of channel `c` over every experiment: (min, median, max).
fn range(exps: &[Experiment], c: usize) -> (f64, f64, f64) {
    let mut v: Vec<f64> = exps
        .iter()
        .flat_map(|e| e.y.get(c).into_iter().flatten().copied())
        .filter(|x| x.is_finite())
        .collect();
    if v.is_empty() {
        return (0.0, 0.5, 1.0);
    }
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2], v[v.len() - 1])
}

/// Width of the hysteretic offset's smooth latch on channel `c`: 0.6 % of its range (about the
/// change of a draining level in one sample, so the latch switches within a sample or two).
pub(crate) fn hysteresis_width(exps: &[Experiment], c: usize) -> f64 {
    let (lo, _, hi) = range(exps, c);
    (0.006 * (hi - lo)).max(1e-9)
}

/// The range of the measured levels (m) over every measured channel: (min, median, max).
fn level_range_m(rig: &Network) -> (f64, f64, f64) {
    let (p, _, _, sensors) = rig.parts();
    let mut lo = f64::INFINITY;
    let (mut med, mut hi) = (0.0f64, f64::NEG_INFINITY);
    for (c, &s) in sensors.iter().enumerate() {
        let (a, m, b) = range(&rig.exps, c);
        let (Some(a), Some(m), Some(b)) = (
            p.level_of_reading(s, a),
            p.level_of_reading(s, m),
            p.level_of_reading(s, b),
        ) else {
            continue;
        };
        let (a, b) = (a.min(b), a.max(b));
        lo = lo.min(a);
        hi = hi.max(b);
        med = med.max(m);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 0.0, 0.0);
    }
    (lo.max(0.0), med.max(0.0), hi.max(0.0))
}

/// `plant` with every orifice's reference head (where a head-dependent coefficient has its
/// nominal value) at the middle of the measured levels' range, so the fitted coefficient keeps
/// its meaning at mid level (a median would sit at the floor of a record that empties).
/// Changes nothing while the exponent is at its null value 0.
pub(crate) fn with_reference_heads(
    plant: &Plant,
    exps: &[Experiment],
    sensors: &[usize],
) -> (Plant, Option<f64>) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (c, &s) in sensors.iter().enumerate() {
        let (a, _, b) = range(exps, c);
        for h in [plant.level_of_reading(s, a), plant.level_of_reading(s, b)]
            .into_iter()
            .flatten()
        {
            lo = lo.min(h);
            hi = hi.max(h);
        }
    }
    let mid = 0.5 * (lo.max(0.0) + hi);
    let mut p = plant.clone();
    if !(mid.is_finite() && mid > 0.0) {
        return (p, None);
    }
    // only where the exponent is 0: there the reference head changes nothing; an exponent
    // the file gives keeps the file's reference head
    for e in plant
        .elements()
        .iter()
        .filter(|e| e.class == ElementClass::Orifice && e.head_exponent == 0.0)
    {
        if let Ok(q) = p.with_parameter(&e.name, "reference_head_m", mid) {
            p = q;
        }
    }
    (p, Some(mid))
}

/// The downstream volume of volume `v`: the `to` of its first orifice into a volume.
pub(crate) fn downstream(p: &Plant, v: usize) -> Option<usize> {
    p.elements()
        .iter()
        .find(|e| e.class == ElementClass::Orifice && e.from == Some(v))
        .and_then(|e| e.to)
}

/// The state-side effect `eff` with parameters `th` inserted into `p`.
pub(crate) fn insert(p: &Plant, eff: &Effect, th: &[f64]) -> Result<Plant, ModelError> {
    let name = |i: usize| {
        p.elements()
            .get(i)
            .map(|e| e.name.clone())
            .unwrap_or_default()
    };
    match (eff.kind, eff.site) {
        (EffectKind::Overflow, _) => {
            let frac = th.get(1).copied().unwrap_or(0.0);
            let to = if th.len() > 1 {
                downstream(p, eff.at)
            } else {
                None
            };
            p.with_rim(eff.at, th[0], to, frac)
        }
        (EffectKind::Leakage, "volume") if th[0] > 0.0 => p.with_leak(eff.at, th[0]),
        (EffectKind::Leakage, "orifice") => p.with_parameter(&name(eff.at), "laminar_m2_s", th[0]),
        (EffectKind::HeadDependentCd, _) => p.with_parameter(&name(eff.at), "head_exponent", th[0]),
        _ => Ok(p.clone()),
    }
}

/// Every effect the rig's topology has a port for.
pub(crate) fn effects(rig: &Network) -> Vec<Effect> {
    let mut out = input_effects(rig);
    out.extend(volume_effects(rig));
    out.extend(orifice_effects(rig));
    out.extend(sensor_effects(rig));
    out
}

fn sample_time_s(rig: &Network) -> f64 {
    rig.exps.first().map_or(1.0, |e| e.dt_s(0))
}

fn input_effects(rig: &Network) -> Vec<Effect> {
    let Some(i) = rig.input.as_ref().filter(|i| i.unit != InputUnit::Steps) else {
        return Vec::new();
    };
    let dt = sample_time_s(rig);
    let observed = rig
        .exps
        .iter()
        .flat_map(|e| e.u.iter().copied())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), u| {
            (a.min(u), b.max(u))
        });
    let span = if (i.max - i.min).is_finite() && i.max - i.min < 1e12 {
        i.max - i.min
    } else {
        (observed.1 - observed.0).max(1e-9)
    };
    let place = format!("input {} ({})", i.name, i.unit.symbol());
    vec![
        Effect::new(
            EffectKind::TransportDelay,
            &place,
            "input",
            vec![Param::free("delay_s", "s", 0.0, 0.0, 10.0 * dt)],
        )
        .with_starts(vec![vec![dt], vec![3.0 * dt]]),
        Effect::new(
            EffectKind::DeadZone,
            &place,
            "input",
            vec![Param::free(
                "dead_band",
                i.unit.symbol(),
                0.0,
                0.0,
                0.3 * span,
            )],
        )
        .with_starts(vec![vec![0.05 * span]]),
    ]
}

fn volume_effects(rig: &Network) -> Vec<Effect> {
    let (p, volumes, _, _) = rig.parts();
    let (lo, _, hi) = level_range_m(rig);
    let span = (hi - lo).max(1e-6);
    let mut out = Vec::new();
    for (v, info) in volumes.iter().enumerate() {
        let max = info.max_level_m;
        let rim = Param::free("overflow_level_m", "m", max, 0.05 * max, max);
        let clamp = |h: f64| h.clamp(0.05 * max, max);
        let measured = rig.reads[v].is_some();
        let levels: Vec<f64> = if measured {
            vec![clamp(hi - 0.05 * span), clamp(hi)]
        } else {
            [0.5, 0.7, 0.9, 1.0]
                .iter()
                .map(|f| clamp(lo + f * span))
                .chain([clamp(1.4 * hi)])
                .collect()
        };
        let eff = match downstream(p, v).filter(|_| !measured) {
            Some(to) => Effect::new(
                EffectKind::Overflow,
                &format!(
                    "{} over its rim, part of the excess into {}",
                    info.name, volumes[to].name
                ),
                "state",
                vec![rim, Param::free("fraction_caught", "-", 0.0, 0.0, 1.0)],
            )
            .with_starts(
                levels
                    .iter()
                    .flat_map(|&h| [0.2, 0.5, 0.8].map(|f| vec![h, f]))
                    .collect(),
            ),
            None => Effect::new(
                EffectKind::Overflow,
                &format!("{} over its rim", info.name),
                "state",
                vec![rim],
            )
            .with_starts(levels.iter().map(|&h| vec![h]).collect()),
        };
        // a rim the file already gives is the file's: inserting one would replace it
        if info.overflow_level_m.is_none() {
            out.push(eff.on(v));
        }
        out.push(
            Effect::new(
                EffectKind::Leakage,
                &format!("{} (a leak to the floor)", info.name),
                "state",
                vec![Param::free(
                    "conductance_m2_s",
                    "m^2/s",
                    0.0,
                    0.0,
                    0.1 * info.area_m2,
                )],
            )
            .at_site("volume")
            .on(v),
        );
    }
    out
}

fn orifice_effects(rig: &Network) -> Vec<Effect> {
    let (p, volumes, _, _) = rig.parts();
    let mut out = Vec::new();
    for (i, e) in p
        .elements()
        .iter()
        .enumerate()
        .filter(|(_, e)| e.class == ElementClass::Orifice)
    {
        let area = e.from.map_or(1.0, |v| volumes[v].area_m2);
        // into a drain or reservoir, an orifice's laminar part is the same flow as its
        // volume's leak to the floor (both `k h`): offered once, as the leak. A term the file
        // already gives is the file's (mark it [uncertain] to recalibrate it): an effect whose
        // null value is 0 would replace it, so it is not offered there.
        if e.to.is_some() && e.laminar_m2_s == 0.0 {
            out.push(
                Effect::new(
                    EffectKind::Leakage,
                    &format!("{} (linear, laminar part of its outflow)", e.name),
                    "state",
                    vec![Param::free("laminar_m2_s", "m^2/s", 0.0, 0.0, 0.1 * area)],
                )
                .at_site("orifice")
                .on(i),
            );
        }
        if e.head_exponent == 0.0 {
            out.push(
                Effect::new(
                    EffectKind::HeadDependentCd,
                    &format!("{} (discharge coefficient varying with head)", e.name),
                    "state",
                    vec![Param::free("head_exponent", "-", 0.0, -0.45, 1.0)],
                )
                .on(i),
            );
        }
    }
    out
}

fn sensor_effects(rig: &Network) -> Vec<Effect> {
    let dt = sample_time_s(rig);
    let mut out = Vec::new();
    for (c, ch) in rig.channels.iter().enumerate() {
        let (lo, _, hi) = range(&rig.exps, c);
        let span = (hi - lo).max(1e-9);
        let u = ch.unit;
        let place = |what: &str| format!("sensor {}{what}", ch.name);
        let at = |f: f64| lo + f * span;
        out.push(
            Effect::new(
                EffectKind::SensorSaturation,
                &place(""),
                "output",
                vec![Param::free(
                    "y_max",
                    u,
                    hi + 2.0 * span,
                    at(0.5),
                    hi + 2.0 * span,
                )],
            )
            .with_starts(vec![vec![hi - 0.05 * span], vec![hi]])
            .on(c),
        );
        out.push(
            Effect::new(
                EffectKind::SensorOffset,
                &place(""),
                "output",
                vec![Param::free("offset", u, 0.0, -0.3 * span, 0.3 * span)],
            )
            .on(c),
        );
        let o = 0.03 * span;
        out.push(
            Effect::new(
                EffectKind::SensorHysteresis,
                &place(", reads high after a high level"),
                "output",
                vec![
                    Param::free("offset", u, 0.0, -0.2 * span, 0.2 * span),
                    Param::free("set_level", u, at(0.625), at(0.1), hi),
                    Param::free("reset_level", u, at(0.375), lo, hi),
                ],
            )
            .with_starts(vec![
                vec![o, at(0.5), at(0.25)],
                vec![o, at(0.625), at(0.375)],
                vec![o, at(0.75), at(0.5)],
                vec![-o, at(0.5), at(0.25)],
                vec![-o, at(0.75), at(0.5)],
            ])
            .on(c),
        );
        out.push(
            Effect::new(
                EffectKind::SensorLag,
                &place(""),
                "output",
                vec![Param::free("tau_s", "s", 0.0, 0.0, 15.0 * dt)],
            )
            .with_starts(vec![vec![dt], vec![5.0 * dt]])
            .on(c),
        );
        out.push(
            Effect::new(
                EffectKind::SampleTiming,
                &place(", instant of reading within the sample interval"),
                "output",
                vec![Param::free("reading_delay_fraction", "-", 0.0, 0.0, 1.0)],
            )
            .with_starts(vec![vec![0.5], vec![0.9]])
            .on(c),
        );
    }
    out
}

/// The library after recalibration to `baseline` (the flume family's rule for a sensor whose
/// offset the file marks uncertain): its offset effect is absent when the recalibrated offset
/// lies inside its bounds (the recalibration already is that effect), one-sided beyond the
/// bound it sits on when it sits on one (continuing it, [`Effect::extends`]); a sensor whose
/// offset is not marked keeps the two-sided effect.
pub(crate) fn at_baseline(rig: &Network, baseline: &[f64]) -> Vec<Effect> {
    let side = |c: usize| -> Option<(usize, i8)> {
        let name = &rig.channels.get(c)?.name;
        let i = rig.marks.iter().position(|m| {
            &m.component == name && matches!(m.field.as_str(), "offset" | "offset_cm" | "offset_mm")
        })?;
        let (v, p) = (baseline.get(i).copied().unwrap_or(f64::NAN), &rig.base[i]);
        let tol = 1e-6 * (p.hi - p.lo);
        Some((
            i,
            if v >= p.hi - tol {
                1
            } else if v <= p.lo + tol {
                -1
            } else {
                0
            },
        ))
    };
    rig.library
        .iter()
        .filter_map(|e| {
            if e.kind != EffectKind::SensorOffset {
                return Some(e.clone());
            }
            let Some((i, s)) = side(e.at) else {
                return Some(e.clone());
            };
            if s == 0 {
                return None;
            }
            let mut e = e.clone().extending(i);
            let span = e.params[0].hi;
            let (lo, hi, beyond) = if s > 0 {
                (0.0, span, "upper")
            } else {
                (-span, 0.0, "lower")
            };
            e.params[0].lo = lo;
            e.params[0].hi = hi;
            e.place = format!("{}, beyond the model file's {beyond} bound", e.place);
            Some(e)
        })
        .collect()
}
