//! The independent suite's cases: 14 main hidden effects, 5 at other places, 3 nulls (drift
//! only), 2 nuisances. Each row: drift of (Cq, Af, Q0), the pulse generator's rate drift, ramp
//! and tick, the probe noise's correlation, the largest sampling lateness, the seed.
//! The main effects' sizes are the detectability table's (docs/diagnosis.md, "Detectability",
//! `cargo run --release -p bench-rig --example detectability`): each effect at the smallest
//! size named right in 9 of 10 noise seeds disjoint from the suite's, or at the largest size
//! tried where none was. The other places, nulls and nuisances keep the sizes first set from
//! their footprints (cases.rs).

use super::cases::{Acquisition, Basin, Case, DriveDrift, Hidden, ProbeAt, Ramp, Role};

/// One row of the table: name, role, hidden, drift (Cq, Af, Q0), rate drift, ramp, tick \[s\],
/// AR(1) phi, jitter \[s\].
type Row = (
    &'static str,
    Role,
    Hidden,
    [f64; 3],
    f64,
    Ramp,
    f64,
    f64,
    f64,
);

/// Every case of the suite at `duration_s`.
pub fn suite(duration_s: f64) -> Vec<Case> {
    use Hidden as H;
    use Ramp::{None as NoRamp, Times};
    use Role::{Effect, Nuisance, Null, OtherPlace, UnderTheFloor};
    #[rustfmt::skip]
    let rows: [Row; 25] = [
        ("backlash", Effect, H::Backlash { play_mm: 0.00625 }, [0.02, -0.03, 0.01], 0.02, Times(0.5), 5e-4, 0.6, 3e-3),
        ("transport-delay", Effect, H::TransportDelay { delay_s: 0.01875 }, [-0.03, 0.02, 0.02], -0.03, NoRamp, 1e-3, 0.7, 4e-3),
        ("dead-band", Effect, H::DeadBand { band_steps: 500.0 }, [0.01, 0.03, -0.02], 0.04, Times(1.5), 2e-3, 0.5, 2e-3),
        ("missed-steps", Effect, H::MissedSteps { above_mm_s: 0.8 }, [-0.02, -0.01, 0.03], -0.02, Times(0.7), 1e-3, 0.8, 5e-3),
        ("inlet-probe-offset", Effect, H::ProbeOffset { at: ProbeAt::Inlet, offset_cm: 0.06 }, [0.03, 0.01, -0.01], 0.01, NoRamp, 5e-4, 0.65, 3e-3),
        ("inlet-probe-lag", Effect, H::ProbeLag { at: ProbeAt::Inlet, tau_s: 0.5 }, [-0.01, -0.03, -0.02], -0.04, Times(2.0), 1e-3, 0.55, 6e-3),
        ("inlet-probe-saturation", Effect, H::InletSaturation { max_cm: 34.4 }, [0.02, 0.02, 0.03], 0.03, Times(0.6), 2e-3, 0.75, 2e-3),
        ("weir-pot-offset", Effect, H::PotOffset { offset_mm: 0.0625 }, [-0.03, 0.03, -0.03], -0.01, NoRamp, 1e-3, 0.6, 4e-3),
        ("sea-spill", Effect, H::Spill { at: Basin::Sea, rim_m: 0.33, slope_m_per_m: 0.02 }, [0.01, -0.02, 0.02], 0.02, Times(3.0), 5e-4, 0.7, 5e-3),
        ("lagoon-leakage", Effect, H::Leak { at: Basin::Lagoon, area_m2: 3.2e-4 }, [-0.02, 0.01, -0.01], -0.03, Times(0.5), 2e-3, 0.5, 3e-3),
        ("pump-curve", Effect, H::PumpCurve { margin_m: 1.5 }, [0.02, -0.01, -0.03], 0.04, NoRamp, 2e-3, 0.8, 2e-3),
        ("head-dependent-cq", Effect, H::HeadDependentCq { rehbock: 0.48 }, [-0.01, 0.02, 0.01], -0.02, Times(1.5), 1e-3, 0.65, 6e-3),
        ("inlet-inertia", Effect, H::InletInertia { column_m: 2.0 }, [0.03, -0.02, -0.02], 0.01, Times(0.7), 5e-4, 0.55, 4e-3),
        ("sea-seiche", Effect, H::Seiche { at: Basin::Sea, length_m: 4.0, zeta: 0.005, probe_x_m: 0.5 }, [-0.02, -0.03, 0.02], -0.04, NoRamp, 1e-3, 0.75, 3e-3),
        ("lagoon-spill", OtherPlace, H::Spill { at: Basin::Lagoon, rim_m: 0.340, slope_m_per_m: 0.025 }, [0.02, 0.03, -0.01], 0.03, Times(2.0), 1e-3, 0.6, 5e-3),
        ("sea-leak", OtherPlace, H::Leak { at: Basin::Sea, area_m2: 5e-6 }, [-0.03, -0.01, 0.03], -0.01, NoRamp, 5e-4, 0.7, 2e-3),
        ("inlet-seiche", OtherPlace, H::Seiche { at: Basin::Lagoon, length_m: 6.9, zeta: 0.03, probe_x_m: 0.3 }, [0.01, 0.02, -0.03], 0.02, Times(0.5), 2e-3, 0.5, 4e-3),
        ("sea-probe-offset", OtherPlace, H::ProbeOffset { at: ProbeAt::Sea, offset_cm: 0.05 }, [-0.01, -0.02, 0.01], -0.03, Times(3.0), 1e-3, 0.8, 3e-3),
        ("sea-probe-lag", OtherPlace, H::ProbeLag { at: ProbeAt::Sea, tau_s: 6.0 }, [0.03, 0.01, 0.02], 0.04, NoRamp, 2e-3, 0.65, 6e-3),
        ("null-1", Null, H::None, [0.02, -0.02, 0.03], 0.03, Times(0.5), 1e-3, 0.6, 4e-3),
        ("null-2", Null, H::None, [-0.03, 0.02, -0.02], -0.02, NoRamp, 5e-4, 0.75, 3e-3),
        ("null-3", Null, H::None, [0.01, 0.03, 0.02], 0.01, Times(2.0), 2e-3, 0.5, 5e-3),
        ("saint-venant", UnderTheFloor, H::SaintVenant, [-0.02, 0.01, -0.03], -0.01, Times(0.7), 1e-3, 0.7, 3e-3),
        ("compliant-coupling", Nuisance, H::CompliantCoupling { period_s: 1.0, zeta: 0.2 }, [0.02, -0.03, -0.01], 0.02, NoRamp, 1e-3, 0.6, 4e-3),
        ("pot-scale", Nuisance, H::PotScale { error: 0.005 }, [-0.01, 0.02, 0.02], -0.02, Times(2.0), 2e-3, 0.7, 5e-3),
    ];
    rows.iter()
        .enumerate()
        .map(
            |(i, &(name, role, hidden, drift, rate, ramp, tick_s, ar1_phi, jitter_max_s))| Case {
                name: name.to_string(),
                role,
                hidden,
                drift,
                drive: DriveDrift { rate, ramp, tick_s },
                acquisition: Acquisition {
                    ar1_phi,
                    jitter_max_s,
                },
                seed: 1101 + i as u64,
                duration_s,
            },
        )
        .collect()
}

/// The case called `name` at `duration_s`, or an error listing the names.
pub fn case_named(name: &str, duration_s: f64) -> Result<Case, String> {
    let all = suite(duration_s);
    let names: Vec<String> = all.iter().map(|c| c.name.clone()).collect();
    all.into_iter().find(|c| c.name == name).ok_or_else(|| {
        format!(
            "no case `{name}` in the independent suite (cases: {})",
            names.join(", ")
        )
    })
}
