//! Issue 6, fault injection: each fault kind takes effect as documented, the invariants hold
//! when they should and are reported broken when they are not, the fault layer is the same over
//! Zenoh, and fault-free scenarios are untouched. One module per layer: the
//! link (`link`), the actuator (`actuator`), whole runs (`runs`), the shipped scenarios
//! (`shipped`).

use bench_rig::faults::{Direction, Fault, FaultKind, FaultyController, Target};
use bench_rig::scenario;
use bench_rig::summary::{self, Summary};
use bench_rig::transport::{CommandFrame, ControllerLink, LinkError, SensorFrame};
use controller::{ControlOutput, RefSample};
use reports::columns::Columns;
use std::path::PathBuf;
use wire::{Seconds, Steps};

/// Whether a count `x` of `n` Bernoulli(p) trials lies within 5 sigma of its mean.
fn near_binomial(x: u64, n: u64, p: f64) -> bool {
    let sd = (n as f64 * p * (1.0 - p)).sqrt();
    (x as f64 - n as f64 * p).abs() <= 5.0 * sd
}

mod actuator;
mod link;
mod runs;
