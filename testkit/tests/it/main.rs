//! The workspace's layout checks: no import circle in any crate, the architecture invariants
//! of ARCHITECTURE.md that a machine can check, and the declared minimum Rust version.

mod circles;
