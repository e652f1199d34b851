//! A counting global allocator for the no-allocation and allocation-budget tests.
//!
//! Install it in a test binary with
//! `#[global_allocator] static A: testkit::alloc::Counting = testkit::alloc::Counting;`
//! and measure with [`allocations_during`] or [`peak_bytes_during`]. The counts are per thread:
//! the tests of one binary run side by side on several threads, and each sees only its own.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static COUNT: Cell<u64> = const { Cell::new(0) };
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

fn account(allocs: u64, add: usize, sub: usize) {
    // try_with: during thread teardown the thread-locals may be gone; then nothing is counted.
    let _ = COUNT.try_with(|c| c.set(c.get() + allocs));
    let _ = LIVE.try_with(|l| {
        let v = l.get().saturating_add(add).saturating_sub(sub);
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

/// The system allocator, counting calls and live bytes of the calling thread.
pub struct Counting;

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping touches only
// const-initialised thread-locals, which never allocate.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        account(1, l.size(), 0);
        // SAFETY: the caller's contract for `alloc`, passed on.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        account(0, 0, l.size());
        // SAFETY: the caller's contract for `dealloc`, passed on.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        account(1, n, l.size());
        // SAFETY: the caller's contract for `realloc`, passed on.
        unsafe { System.realloc(p, l, n) }
    }
}

/// Allocations (alloc and realloc calls) this thread made so far; only meaningful when
/// [`Counting`] is the global allocator.
pub fn allocations() -> u64 {
    COUNT.with(|c| c.get())
}

/// Runs `f` and returns what it gave and how many allocations this thread made meanwhile.
pub fn allocations_during<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let before = allocations();
    let out = f();
    (out, allocations() - before)
}

/// Runs `f`, returning the peak of live bytes it allocated above those it started with.
pub fn peak_bytes_during(f: impl FnOnce()) -> usize {
    let start = LIVE.with(|l| l.get());
    PEAK.with(|p| p.set(start));
    f();
    PEAK.with(|p| p.get()).saturating_sub(start)
}
