//! Nothing allocates on the real-time path: a counting global allocator sees zero allocations
//! across controller updates and plant steps (both fidelities, both sea-basin models) once they
//! are built.

use bench_rig::laws::build_controller;
use bench_rig::run::limits_for;
use bench_rig::scenario;
use bench_rig::summary::plant_for;
use controller::reference::Reference;
use controller::Controller;
use plant_emulator::Fidelity;
use std::path::Path;
use wire::Seconds;

#[test]
fn the_control_loop_does_not_allocate() {
    // the instrument first: testkit's per-thread counter sees one allocation
    let (v, n) = testkit::alloc::allocations_during(|| std::hint::black_box(vec![1u8; 16]));
    assert_eq!(n, 1);
    drop(v);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    // delay-2s: the probe's transport-delay ring and the delay-aware i-PI; saint-venant-sinusoid:
    // the Saint-Venant sea basin in place of the two volumes.
    for name in ["paper-sinusoid", "delay-2s", "saint-venant-sinusoid"] {
        let sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
        let reference = bench_rig::laws::build_reference(&sc.file.reference).unwrap();
        for fidelity in [Fidelity::Reduced, Fidelity::Full] {
            let plant = plant_for(&sc, None).unwrap().with_fidelity(fidelity);
            let limits = limits_for(&sc, &plant);
            let h = Seconds(0.1);
            let (mut state, u0) = plant.equilibrium(33.5, 1).unwrap();
            let mut sensors = vec![0.0; plant.sensors().len()];
            let mut truth = vec![0.0; plant.truth_channels().len()];
            let y = plant
                .sensors()
                .iter()
                .position(|c| c.name == "probe_inlet")
                .unwrap();
            for spec in &sc.file.controllers {
                let mut c = build_controller(spec, limits).unwrap();
                c.reset(u0, 33.5);
                let before = testkit::alloc::allocations();
                for k in 0..200 {
                    let t = Seconds(k as f64 * h.s());
                    plant.sense(&mut state, &mut sensors);
                    plant.truth(&state, &mut truth);
                    let out = c.update(sensors[y], reference.sample(t), h);
                    plant.step(&mut state, out.u, h);
                }
                let after = testkit::alloc::allocations();
                assert_eq!(
                    after - before,
                    0,
                    "{name}: {} at {fidelity:?}: {} allocations in 200 periods",
                    spec.name,
                    after - before
                );
            }
        }
    }
}
