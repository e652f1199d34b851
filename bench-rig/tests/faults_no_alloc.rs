//! The fault layer allocates nothing per period: a counting global allocator sees zero
//! allocations across whole runs of the shipped fault scenarios once the decorators are built.

use bench_rig::laws::build_controller;
use bench_rig::run::{prepare, run_loop, Lockstep, Row, RowSink};
use bench_rig::scenario;
use bench_rig::summary::plant_for;
use bench_rig::transport::{InProcessController, InProcessPlant};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Only the loop's own thread is counted (the test harness allocates on its threads).
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if WATCHED.with(|w| w.get()) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static A: Counting = Counting;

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
    // The counter sees an allocation on the watched thread.
    let before = ALLOCS.load(Ordering::SeqCst);
    WATCHED.with(|w| w.set(true));
    let v = std::hint::black_box(vec![1u8; 16]);
    WATCHED.with(|w| w.set(false));
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 1);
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
            let before = ALLOCS.load(Ordering::SeqCst);
            WATCHED.with(|w| w.set(true));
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
            WATCHED.with(|w| w.set(false));
            let n = ALLOCS.load(Ordering::SeqCst) - before;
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
