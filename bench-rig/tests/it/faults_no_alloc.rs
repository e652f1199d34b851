//! The fault layer allocates nothing per period: a counting global allocator sees zero
//! allocations across whole runs of the shipped fault scenarios once the decorators are built.

use bench_rig::laws::build_controller;
use bench_rig::run::{prepare, run_loop, Lockstep, Row, RowSink};
use bench_rig::scenario;
use bench_rig::summary::plant_for;
use bench_rig::transport::{InProcessController, InProcessPlant};
use std::path::Path;

/// Counts rows and the periods some fault acted in.
struct Tally {
    rows: u64,
    acted: u64,
}

impl RowSink for Tally {
    type Error = String;
    fn row(&mut self, row: &Row<'_>) -> Result<(), String> {
        self.rows += 1;
        self.acted += (row.fault_effect != 0) as u64;
        Ok(())
    }
}

#[test]
fn the_fault_layer_does_not_allocate_per_period() {
    // The counter (testkit's, per thread) sees an allocation.
    let before = testkit::alloc::allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert_eq!(testkit::alloc::allocations() - before, 1);
    drop(v);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    for name in ["faults-link", "faults-sensor", "faults-actuator"] {
        let sc = scenario::load(&repo.join(format!("scenarios/{name}.toml"))).unwrap();
        let plant = plant_for(&sc, None).unwrap();
        for spec in &sc.file.controllers {
            let p = prepare(&sc, &plant).unwrap();
            let ctrl = build_controller(spec, p.limits).unwrap();
            let (mut fp, mut fc) = bench_rig::faults::wrap(
                &sc,
                &plant,
                InProcessPlant {
                    plant: &plant,
                    state: p.state,
                },
                InProcessController { controller: ctrl },
            )
            .unwrap();
            let mut sensors = vec![0.0; plant.sensors().len()];
            let mut truth = vec![0.0; plant.truth_channels().len()];
            let mut sink = Tally { rows: 0, acted: 0 };
            let before = testkit::alloc::allocations();
            let end = run_loop(
                &p.spec,
                &p.reference,
                &mut fp,
                &mut fc,
                &mut sink,
                &mut Lockstep,
                &mut sensors,
                &mut truth,
            )
            .unwrap();
            let n = testkit::alloc::allocations() - before;
            assert_eq!(end.periods_run, p.spec.periods, "{name} / {}", spec.name);
            assert_eq!(n, 0, "{name} / {}: {n} allocations in the loop", spec.name);
            assert!(
                sink.acted > 100,
                "{name} / {}: faults acted in {} periods",
                spec.name,
                sink.acted
            );
        }
    }
}
