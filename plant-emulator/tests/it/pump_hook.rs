//! The actuator-fault hook `PlantState::set_pump_flow_factor`: a tripped pump delivers nothing,
//! a factor of 1 is the untouched plant bit for bit, bad factors are stored as 0.

use crate::common::nominal;
use plant_emulator::{Plant, Seconds, Steps};

fn pump_flow_index(p: &Plant) -> usize {
    p.truth_channels()
        .iter()
        .position(|c| c.name == "pump.flow")
        .expect("pump.flow channel")
}

#[test]
fn a_pump_factor_of_one_is_the_untouched_plant_bit_for_bit() {
    let p = nominal();
    let (mut a, u0) = p.equilibrium(33.5, 1).unwrap();
    let mut b = a.clone();
    b.set_pump_flow_factor(1.0);
    let (mut ta, mut tb) = (
        vec![0.0; p.truth_channels().len()],
        vec![0.0; p.truth_channels().len()],
    );
    for k in 0..200 {
        let u = Steps(u0.0 + 50 * (k % 7));
        p.step(&mut a, u, Seconds(0.1));
        p.step(&mut b, u, Seconds(0.1));
    }
    p.truth(&a, &mut ta);
    p.truth(&b, &mut tb);
    assert!(ta.iter().zip(&tb).all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn a_tripped_pump_delivers_nothing_and_the_sea_falls() {
    let p = nominal();
    let (mut s, u0) = p.equilibrium(33.5, 1).unwrap();
    let q = pump_flow_index(&p);
    let mut t = vec![0.0; p.truth_channels().len()];
    p.truth(&s, &mut t);
    let rated = t[q];
    assert!(rated > 0.0);
    let sea0 = s.level_m()[0];
    s.set_pump_flow_factor(0.0);
    for _ in 0..50 {
        p.step(&mut s, u0, Seconds(0.1));
    }
    p.truth(&s, &mut t);
    assert_eq!(t[q], 0.0);
    assert!(s.level_m()[0] < sea0, "the sea should drain over the weir");
    s.set_pump_flow_factor(0.5);
    p.truth(&s, &mut t);
    assert_eq!(t[q], 0.5 * rated);
    for bad in [f64::NAN, -1.0, f64::NEG_INFINITY] {
        s.set_pump_flow_factor(bad);
        assert_eq!(s.pump_flow_factor(), 0.0, "{bad}");
    }
}
