//! intake's integration tests: real files, `/dev/zero`, the counting allocator.

#[global_allocator]
static A: testkit::alloc::Counting = testkit::alloc::Counting;

mod reads;
