//! A pool of threads that runs a matrix's cases (`verify`, `campaign`):
//! each thread takes the next case until none is left.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs `f` on every case in `jobs` threads (default: the machine's
/// cores), calling `done` after each case (a progress bar's tick); the
/// results come back in the cases' order.
pub fn run_parallel<C: Sync, R: Send>(
    cases: &[C],
    jobs: Option<usize>,
    f: impl Fn(&C) -> R + Sync,
    done: impl Fn() + Sync,
) -> Vec<R> {
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, cases.len().max(1));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..cases.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                let r = f(case);
                if let Ok(mut all) = results.lock() {
                    all[i] = Some(r);
                }
                done();
            });
        }
    });
    // A panicking case thread re-raises its panic when the scope ends, so
    // every slot is filled here.
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .flatten()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every case runs once, on as many threads as asked, and the results
    /// keep the cases' order whichever thread ran them.
    #[test]
    fn results_come_back_in_the_cases_order() {
        let cases: Vec<u64> = (0..100).collect();
        let ticks = AtomicUsize::new(0);
        let out = run_parallel(
            &cases,
            Some(4),
            |&c| c * c,
            || {
                ticks.fetch_add(1, Ordering::Relaxed);
            },
        );
        assert_eq!(out, cases.iter().map(|c| c * c).collect::<Vec<_>>());
        assert_eq!(ticks.load(Ordering::Relaxed), 100);
    }
}
