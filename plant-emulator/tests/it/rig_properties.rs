//! Properties of rigs built from the component library (issue 15), over random rigs written as
//! model files: two volumes (one tapered, the second raised on a floor or not), an orifice
//! between them with random optional terms, a gate and a leak to a drain, a voltage pump with a
//! random curve, driven by random voltages. Whatever the draw, the water is conserved (what the
//! volumes hold changes by what the pump delivered less what left into the drain, each
//! integrated by the emulator along its element) and no level goes negative.

use crate::common::proptest_config;
use plant_emulator::{parse_model, Health, Seconds};
use proptest::prelude::*;

/// Stored volume of the tapered volume (`A(z) = a0 + (a1 - a0) z / 0.5` up to 0.5 m, then
/// `a1`) and of the prismatic one.
fn stored_m3(a0: f64, a1: f64, area2: f64, h: &[f64]) -> f64 {
    let tapered = |h: f64| {
        let z = h.min(0.5);
        let s = (a1 - a0) / 0.5;
        a0 * z + 0.5 * s * z * z + a1 * (h - z).max(0.0)
    };
    tapered(h[0]) + area2 * h[1]
}

#[allow(clippy::too_many_arguments)]
fn rig(
    a0: f64,
    a1: f64,
    area2: f64,
    floor2: f64,
    cd: f64,
    lam: f64,
    beta: f64,
    gate: f64,
    leak: f64,
    q10: f64,
) -> String {
    format!(
        "[model]\nname = \"r\"\n[solver]\nmax_substep_s = 0.1\n\
         [input]\nname = \"u\"\nunit = \"V\"\nmin = 0.0\nmax = 10.0\n\
         [[drain]]\nname = \"d\"\n\
         [[volume]]\nname = \"a\"\narea_by_level_m_m2 = [[0.0, {a0}], [0.5, {a1}]]\nmax_level_m = 50.0\ninitial_level_m = 0.3\n\
         [[volume]]\nname = \"b\"\narea_m2 = {area2}\nmax_level_m = 50.0\ninitial_level_m = 0.1\nfloor_m = {floor2}\n\
         [[orifice]]\nname = \"ab\"\nfrom = \"a\"\nto = \"b\"\narea_m2 = 2e-4\ndischarge_coefficient = {cd}\nlaminar_m2_s = {lam}\nhead_exponent = {beta}\n\
         [[gate]]\nname = \"g\"\nfrom = \"b\"\nto = \"d\"\nkind = \"undershot\"\nwidth_m = 0.05\ndischarge_coefficient = 0.6\nheight_m = {gate}\n\
         [[leak]]\nname = \"seep\"\nfrom = \"a\"\nto = \"d\"\nconductance_m2_s = {leak}\n\
         [[pump]]\nname = \"p\"\nfrom = \"d\"\nto = \"a\"\nflow_curve_v_m3_s = [[0.0, 0.0], [2.0, 0.0], [10.0, {q10}]]\n\
         [[level_sensor]]\nname = \"y\"\nvolume = \"b\"\nunit = \"V\"\ngain_per_m = 20.0\n"
    )
}

proptest! {
    #![proptest_config(proptest_config(64))]

    #[test]
    fn a_random_rig_conserves_its_water_and_keeps_every_level_non_negative(
        a0 in 0.01f64..0.2, a1 in 0.01f64..0.2, area2 in 0.01f64..0.2, floor2 in prop::sample::select(vec![0.0, 0.05, 1.0]),
        cd in 0.3f64..1.0, lam in 0.0f64..1e-3, beta in -0.3f64..0.5, gate in 0.001f64..0.05, leak in 0.0f64..1e-3,
        q10 in 0.0f64..2e-3, volts in prop::collection::vec(0.0f64..10.0, 1..30),
    ) {
        let p = parse_model(&rig(a0, a1, area2, floor2, cd, lam, beta, gate, leak, q10), "rig.toml").expect("a valid rig");
        let mut st = p.initial_state(1);
        let v0 = stored_m3(a0, a1, area2, st.level_m());
        for u in &volts {
            let r = p.step_input(&mut st, *u, Seconds(2.0));
            prop_assert_eq!(r.health, Health::Ok);
            prop_assert!(st.level_m().iter().all(|h| *h >= 0.0), "{:?}", st.level_m());
        }
        // elements in model order: orifice ab, pump p, gate g, leak seep
        let moved = st.transferred_m3();
        let (pumped, gated, seeped) = (moved[1], moved[2], moved[3]);
        let dv = stored_m3(a0, a1, area2, st.level_m()) - v0;
        let want = pumped - gated - seeped;
        // the instrument: leaving one element out of the sum is far beyond the tolerance
        if seeped > 1e-9 {
            prop_assert!((dv - (pumped - gated)).abs() > 1e3 * 1e-12 * (1.0 + want.abs()));
        }
        prop_assert!((dv - want).abs() < 1e-12 * (1.0 + want.abs()) + 1e-12, "stored changed by {dv}, the elements moved {want}");
    }
}
