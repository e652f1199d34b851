//! Sizes of each hidden effect for the detectability table ([`super::detect`]): one ladder per
//! main effect, from small to large, in the effect's own physical unit, and the one number
//! that says how large an effect is ([`size`]).
//!
//! The ladders are doublings around the size each case was first given (cases.rs), reaching
//! down to a sixteenth of it for backlash and transport delay (both were named at every seed
//! at a quarter) and up to 64 and 16 times it for the lagoon leak and the head-dependent Cq
//! (neither was named at four times), except where the physics sets the scale:
//! - offsets at a sensor whose offset the model file marks uncertain start just beyond that
//!   bound (models/padova-flume.toml: inlet probe +-0.02 cm, potentiometer +-0.05 mm): an
//!   offset inside it is a calibration, recalibrated and not named (docs/diagnosis.md);
//! - clipping, spills and the slip speed are measured as a depth below the peak the run
//!   reaches (the inlet level peaks near 34.45 cm, the crest's top speed is 0.98 mm/s);
//! - the pump curve's size is its head margin's inverse and a seiche's its damping's inverse
//!   (a smaller margin or damping is a larger effect).

use super::cases::Hidden;

/// The ladder of sizes for a main effect or the compliant-coupling nuisance (a lighter damping
/// rings longer, a longer period reaches the 10 Hz samples; 1 s at 0.2 is the suite's size),
/// small to large; None for the nulls
/// and the Saint-Venant plant, which have no size. Other places share their effect's ladder.
pub fn ladder(h: &Hidden) -> Option<Vec<Hidden>> {
    use Hidden as H;
    let v: Vec<Hidden> = match *h {
        H::Backlash { .. } => doublings(0.00625, 5)
            .map(|play_mm| H::Backlash { play_mm })
            .collect(),
        H::TransportDelay { .. } => doublings(0.009375, 5)
            .map(|delay_s| H::TransportDelay { delay_s })
            .collect(),
        H::DeadBand { .. } => doublings(500.0, 5)
            .map(|band_steps| H::DeadBand { band_steps })
            .collect(),
        H::MissedSteps { .. } => [0.95, 0.9, 0.8, 0.6, 0.4]
            .map(|above_mm_s| H::MissedSteps { above_mm_s })
            .to_vec(),
        H::ProbeOffset { at, .. } => [0.025, 0.03, 0.04, 0.06, 0.1]
            .map(|offset_cm| H::ProbeOffset { at, offset_cm })
            .to_vec(),
        H::ProbeLag { at, .. } => doublings(0.0625, 5)
            .map(|tau_s| H::ProbeLag { at, tau_s })
            .collect(),
        H::InletSaturation { .. } => [34.45, 34.4, 34.3, 34.1, 33.7]
            .map(|max_cm| H::InletSaturation { max_cm })
            .to_vec(),
        H::PotOffset { .. } => [0.0625, 0.075, 0.1, 0.15, 0.25]
            .map(|offset_mm| H::PotOffset { offset_mm })
            .to_vec(),
        H::Spill {
            at, slope_m_per_m, ..
        } => [0.344, 0.342, 0.340, 0.336, 0.330]
            .map(|rim_m| H::Spill {
                at,
                rim_m,
                slope_m_per_m,
            })
            .to_vec(),
        H::Leak { at, .. } => doublings(1.25e-6, 9)
            .map(|area_m2| H::Leak { at, area_m2 })
            .collect(),
        H::PumpCurve { .. } => [6.0, 3.0, 1.5, 0.75, 0.375]
            .map(|margin_m| H::PumpCurve { margin_m })
            .to_vec(),
        H::HeadDependentCq { .. } => doublings(0.015, 7)
            .map(|rehbock| H::HeadDependentCq { rehbock })
            .collect(),
        H::InletInertia { .. } => doublings(0.125, 5)
            .map(|column_m| H::InletInertia { column_m })
            .collect(),
        H::Seiche {
            at,
            length_m,
            probe_x_m,
            ..
        } => [0.08, 0.04, 0.02, 0.01, 0.005]
            .map(|zeta| H::Seiche {
                at,
                length_m,
                zeta,
                probe_x_m,
            })
            .to_vec(),
        H::CompliantCoupling { .. } => [
            (1.0, 0.2),
            (1.0, 0.05),
            (2.0, 0.05),
            (4.0, 0.05),
            (8.0, 0.05),
        ]
        .map(|(period_s, zeta)| H::CompliantCoupling { period_s, zeta })
        .to_vec(),
        H::PotScale { .. } => [0.00125, 0.0025, 0.005, 0.01]
            .map(|error| H::PotScale { error })
            .to_vec(),
        H::None | H::SaintVenant => return None,
    };
    Some(v)
}

fn doublings(first: f64, n: i32) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| first * 2f64.powi(k))
}

/// The hidden entry's size as it is written in the tables: the physical parameter with its
/// unit (e.g. `0.1 mm`, `above 0.9 mm/s`, `at 34.45 cm`).
pub fn size(h: &Hidden) -> String {
    use Hidden as H;
    match *h {
        H::None => "-".into(),
        H::Backlash { play_mm } => format!("{play_mm} mm"),
        H::TransportDelay { delay_s } => format!("{delay_s} s"),
        H::DeadBand { band_steps } => format!("{band_steps} steps"),
        H::MissedSteps { above_mm_s } => format!("above {above_mm_s} mm/s"),
        H::ProbeOffset { offset_cm, .. } => format!("{offset_cm} cm"),
        H::ProbeLag { tau_s, .. } => format!("{tau_s} s"),
        H::InletSaturation { max_cm } => format!("at {max_cm} cm"),
        H::PotOffset { offset_mm } => format!("{offset_mm} mm"),
        H::Spill {
            rim_m,
            slope_m_per_m,
            ..
        } => format!("rim {rim_m} m, slope {slope_m_per_m}"),
        H::Leak { area_m2, .. } => format!("{area_m2:e} m²"),
        H::PumpCurve { margin_m } => format!("margin {margin_m} m"),
        H::HeadDependentCq { rehbock } => format!("r = {rehbock}"),
        H::InletInertia { column_m } => format!("column {column_m} m"),
        H::Seiche { length_m, zeta, .. } => format!("{length_m} m, damping {zeta}"),
        H::SaintVenant => "the channel plant".into(),
        H::CompliantCoupling { period_s, zeta } => format!("{period_s} s, damping {zeta}"),
        H::PotScale { error } => format!("scale {:+} %", 100.0 * error),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conceal::cases::Role;
    use crate::conceal::suite::suite;

    #[test]
    fn every_main_effect_has_a_ladder_of_at_least_five_distinct_sizes_of_its_own_kind() {
        for c in suite(1.0).iter().filter(|c| c.role == Role::Effect) {
            let l = ladder(&c.hidden).unwrap_or_else(|| panic!("{}: no ladder", c.name));
            assert!(l.len() >= 5, "{}", c.name);
            for (i, h) in l.iter().enumerate() {
                assert_eq!(
                    std::mem::discriminant(h),
                    std::mem::discriminant(&c.hidden),
                    "{}",
                    c.name
                );
                assert!(
                    l[..i].iter().all(|o| size(o) != size(h)),
                    "{}: {}",
                    c.name,
                    size(h)
                );
            }
        }
        assert!(suite(1.0)
            .iter()
            .filter(|c| c.role == Role::Null)
            .all(|c| ladder(&c.hidden).is_none()));
    }

    /// The suite's rule (suite.rs): every main effect sits at a size of its own ladder, the one
    /// the detectability table found (or the largest, where it found none).
    #[test]
    fn every_main_effect_of_the_suite_sits_on_its_ladder() {
        for c in suite(1.0).iter().filter(|c| c.role == Role::Effect) {
            let l = ladder(&c.hidden).unwrap();
            assert!(
                l.iter().any(|h| size(h) == size(&c.hidden)),
                "{}: {} is not on its ladder",
                c.name,
                size(&c.hidden)
            );
        }
    }
}
