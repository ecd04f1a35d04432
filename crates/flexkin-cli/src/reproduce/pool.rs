//! A fixed pool of worker threads over a slice: the simulations, then the studies, run
//! `threads` at a time, results in input order.

use std::sync::Mutex;

/// `f` applied to every item on `threads` workers (at least one); results in input order. A
/// panicking item yields `None` instead of taking the run down.
pub fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<Option<R>> {
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, items.len().max(1)) {
            s.spawn(|| {
                loop {
                    let k = {
                        let mut n = next.lock().unwrap_or_else(|p| p.into_inner());
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(item) = items.get(k) else { break };
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(item)));
                    results.lock().unwrap_or_else(|p| p.into_inner())[k] = r.ok();
                }
            });
        }
    });
    results.into_inner().unwrap_or_else(|p| p.into_inner())
}
