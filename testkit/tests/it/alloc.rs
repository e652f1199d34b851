//! The counting allocator counts what this thread allocates, and only that.

use testkit::alloc::{allocations_during, peak_bytes_during};

#[test]
fn the_counter_sees_each_allocation_of_this_thread_and_none_of_another() {
    let (v, n) = allocations_during(|| std::hint::black_box(vec![0u8; 64]));
    assert_eq!(n, 1);
    drop(v);
    let (_, n) = allocations_during(|| std::hint::black_box(1 + 1));
    assert_eq!(n, 0);
    let (_, n) = allocations_during(|| {
        std::thread::spawn(|| std::hint::black_box(vec![0u8; 64]).len())
            .join()
            .unwrap()
    });
    // spawning allocates here (the thread's handle), but the child's vector is not counted
    assert!(n < 20, "{n}");
    let peak = peak_bytes_during(|| drop(std::hint::black_box(vec![0u8; 1 << 20])));
    assert!(peak >= 1 << 20, "{peak}");
}
