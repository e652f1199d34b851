//! An order-keeping parallel map on scoped threads, for the fits of a rung's candidates and the
//! columns of a Jacobian.

/// Map `f` over `items` on up to `threads` scoped threads, keeping order. Items are handed out
/// one at a time from a shared counter (fits differ in cost by an order of magnitude: an effect
/// with a grid of starting points against one without), so no thread idles while another
/// still holds a queue; each result lands in its item's slot, so the output does not depend on
/// the schedule.
pub fn par_map<T: Sync, R: Send, F: Fn(&T) -> R + Sync>(
    items: &[T],
    threads: usize,
    f: F,
) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let threads = threads.max(1).min(items.len().max(1));
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(it) = items.get(i) else { break };
                let r = f(it);
                // a poisoned lock means another worker panicked; the scope re-raises that
                if let Ok(mut o) = out.lock() {
                    o[i] = Some(r);
                }
            });
        }
    });
    out.into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every slot filled by a worker"))
        .collect()
}
