//! The workspace's layout checks: no import circle in any crate, the architecture invariants
//! of ARCHITECTURE.md that a machine can check, the declared minimum Rust version; and the
//! instruments the other crates' tests share (the counting allocator), proved here.

#[global_allocator]
static ALLOC: testkit::alloc::Counting = testkit::alloc::Counting;

mod alloc;
mod circles;
mod layers;
