//! Ordered parallel processing of a stream of work items with bounded memory.
//!
//! ```text
//!  producer thread            rayon pool (`jobs` threads)         calling thread
//!  ───────────────            ───────────────────────────         ──────────────
//!  take a token ──┐           work(item) ─┐                       reorder buffer
//!  items.next()   ├─ spawn ─► work(item) ─┼─ (seq, result) ─────► emit in seq order
//!  (reads y4m)    │           work(item) ─┘                       give the token back
//! ```
//!
//! - **Order**: results carry their sequence number and are emitted strictly in input order,
//!   so the output is identical to a one-thread run whatever the timing.
//! - **Bounded memory**: a token is taken *before* the next item is pulled from the iterator
//!   (which is where a video frame is decoded) and given back only when that item's result has
//!   been emitted. So at most `max_in_flight` items exist at once — pulled, queued, being
//!   worked on, or finished and waiting for an earlier one — however long the stream.
//! - **Threads**: the work runs in a rayon `ThreadPool` of `jobs` threads rather than on plain
//!   `std::thread`s so that rayon parallelism *inside* the work (the detector's own `par_iter`s
//!   under the `parallel` feature) runs on the same threads: `--jobs N` bounds the whole
//!   process to N busy threads, with no oversubscription. The producer is a separate thread
//!   because it blocks on I/O (a pipe from ffmpeg) and on tokens.
//! - **Stopping**: when `emit` returns `ControlFlow::Break` (stdout closed), no new item is
//!   pulled; items already in flight finish and are dropped.
//! - **Panics** in the work are caught and re-raised on the calling thread after the pool has
//!   drained (the batch layer catches them earlier, per item, and turns them into error
//!   records).

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

/// How many threads, and how many items may be in flight at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PipelineConfig {
    /// Worker threads (≥ 1).
    pub jobs: usize,
    /// Items pulled but not yet emitted, at most (≥ 1).
    pub max_in_flight: usize,
}

impl PipelineConfig {
    /// `jobs` threads (0 = all cores) and `2·jobs` items in flight.
    pub fn with_jobs(jobs: usize) -> Self {
        let jobs = if jobs == 0 { default_jobs() } else { jobs };
        PipelineConfig {
            jobs,
            max_in_flight: 2 * jobs,
        }
    }
}

/// The number of cores (1 if unknown).
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `work` on every item of `items` on `config.jobs` threads and calls `emit` with the
/// results in input order, on the calling thread. Returns the number of results emitted.
///
/// `items` is advanced on a separate producer thread, one item at a time and only while fewer
/// than `config.max_in_flight` items are in flight (see the module documentation).
pub fn run_ordered<T, R, I, W, E>(
    config: PipelineConfig,
    items: I,
    work: W,
    mut emit: E,
) -> Result<u64, String>
where
    I: Iterator<Item = T> + Send,
    T: Send,
    R: Send,
    W: Fn(T) -> R + Sync,
    E: FnMut(R) -> ControlFlow<()>,
{
    let jobs = config.jobs.max(1);
    let max_in_flight = config.max_in_flight.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("seamark-worker-{i}"))
        .stack_size(8 << 20)
        .build()
        .map_err(|e| format!("cannot start {jobs} worker threads: {e}"))?;

    type Outcome<R> = std::thread::Result<R>;
    let (result_tx, result_rx) = mpsc::channel::<(u64, Outcome<R>)>();
    // A bounded channel as a counting semaphore: the producer sends a token before pulling an
    // item (blocking while `max_in_flight` are outstanding); the consumer takes one back per
    // emitted result.
    let (token_tx, token_rx) = mpsc::sync_channel::<()>(max_in_flight);
    let stop = AtomicBool::new(false);
    let work = &work;
    let stop_ref = &stop;
    let pool_ref = &pool;

    let mut emitted = 0u64;
    let mut panic_payload = None;
    std::thread::scope(|s| {
        let producer = s.spawn(move || {
            let mut items = items;
            pool_ref.in_place_scope(|scope| {
                let mut seq = 0u64;
                loop {
                    if stop_ref.load(Ordering::Relaxed) || token_tx.send(()).is_err() {
                        break;
                    }
                    let Some(item) = items.next() else { break };
                    let tx = result_tx.clone();
                    let n = seq;
                    scope.spawn(move |_| {
                        let r = panic::catch_unwind(AssertUnwindSafe(|| work(item)));
                        // The receiver is gone only when emission stopped early.
                        let _ = tx.send((n, r));
                    });
                    seq += 1;
                }
                // `result_tx` is dropped here; the channel closes when the last task is done.
                drop(result_tx);
            });
        });

        let mut pending: BTreeMap<u64, Outcome<R>> = BTreeMap::new();
        let mut next = 0u64;
        'receive: for (seq, outcome) in result_rx.iter() {
            pending.insert(seq, outcome);
            while let Some(outcome) = pending.remove(&next) {
                next += 1;
                match outcome {
                    Ok(r) => {
                        emitted += 1;
                        if emit(r).is_break() {
                            break 'receive;
                        }
                    }
                    Err(p) => {
                        panic_payload = Some(p);
                        break 'receive;
                    }
                }
                // Only now is the item out of flight. The producer sent its token before
                // pulling it, so one is there to take.
                let _ = token_rx.recv();
            }
        }
        // Stop the producer (it may be blocked on a token) and let in-flight tasks finish.
        stop.store(true, Ordering::Relaxed);
        drop(token_rx);
        drop(result_rx);
        if let Err(p) = producer.join() {
            panic_payload.get_or_insert(p);
        }
    });
    if let Some(p) = panic_payload {
        panic::resume_unwind(p);
    }
    Ok(emitted)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::testutil::splitmix64;
    use std::sync::atomic::AtomicUsize;
    use std::time::Duration;

    /// A synthetic workload: item i sleeps a pseudo-random 0–2 ms and returns a value derived
    /// from i, so completion order is scrambled.
    fn run(jobs: usize, n: u64, seed: u64) -> Vec<u64> {
        let mut out = Vec::new();
        let count = run_ordered(
            PipelineConfig::with_jobs(jobs),
            0..n,
            |i| {
                std::thread::sleep(Duration::from_micros(splitmix64(seed, i) % 2000));
                splitmix64(7, i)
            },
            |r| {
                out.push(r);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        assert_eq!(count, n);
        out
    }

    #[test]
    fn order_is_input_order_for_any_thread_count() {
        let expected: Vec<u64> = (0..200).map(|i| splitmix64(7, i)).collect();
        for jobs in [1, 2, 8] {
            assert_eq!(run(jobs, 200, jobs as u64), expected, "jobs {jobs}");
        }
        assert!(run(4, 0, 1).is_empty());
    }

    #[test]
    fn in_flight_items_stay_bounded() {
        for (jobs, max) in [(1, 2), (2, 4), (8, 16), (4, 1)] {
            let live = AtomicUsize::new(0);
            let peak = AtomicUsize::new(0);
            let pulled = AtomicUsize::new(0);
            // The iterator counts an item as live when it is pulled ("decoded"); emission ends
            // its life.
            let items = (0..300u64).inspect(|_| {
                let now = live.fetch_add(1, Ordering::SeqCst) + 1;
                peak.fetch_max(now, Ordering::SeqCst);
                pulled.fetch_add(1, Ordering::SeqCst);
            });
            let mut seen = 0u64;
            run_ordered(
                PipelineConfig {
                    jobs,
                    max_in_flight: max,
                },
                items,
                |i| {
                    // Early items are slow, so later ones would pile up without the bound.
                    let us = if i % 50 == 0 {
                        3000
                    } else {
                        splitmix64(3, i) % 300
                    };
                    std::thread::sleep(Duration::from_micros(us));
                    i
                },
                |i| {
                    assert_eq!(i, seen);
                    seen += 1;
                    live.fetch_sub(1, Ordering::SeqCst);
                    ControlFlow::Continue(())
                },
            )
            .unwrap();
            assert_eq!(seen, 300);
            assert_eq!(pulled.load(Ordering::SeqCst), 300);
            let p = peak.load(Ordering::SeqCst);
            assert!(p <= max, "jobs {jobs}: {p} items in flight, limit {max}");
            if max > 1 {
                assert!(p >= 2, "jobs {jobs}: no overlap at all ({p})");
            }
        }
    }

    #[test]
    fn break_stops_pulling_items() {
        let pulled = AtomicUsize::new(0);
        let items = (0..10_000u64).inspect(|_| {
            pulled.fetch_add(1, Ordering::SeqCst);
        });
        let mut got = Vec::new();
        let n = run_ordered(
            PipelineConfig {
                jobs: 2,
                max_in_flight: 4,
            },
            items,
            |i| i * 10,
            |r| {
                got.push(r);
                if got.len() == 5 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert_eq!(n, 5);
        assert_eq!(got, vec![0, 10, 20, 30, 40]);
        assert!(
            pulled.load(Ordering::SeqCst) <= 5 + 4,
            "{}",
            pulled.load(Ordering::SeqCst)
        );
    }

    #[test]
    fn a_panic_is_raised_on_the_caller() {
        let r = panic::catch_unwind(|| {
            run_ordered(
                PipelineConfig {
                    jobs: 2,
                    max_in_flight: 4,
                },
                0..20u64,
                |i| {
                    if i == 7 {
                        panic!("boom at 7");
                    }
                    i
                },
                |_| ControlFlow::Continue(()),
            )
        });
        let p = r.unwrap_err();
        assert_eq!(p.downcast_ref::<&str>().copied(), Some("boom at 7"));
    }

    #[test]
    fn nested_rayon_work_stays_in_the_pool() {
        use rayon::prelude::*;
        let mut threads = Vec::new();
        run_ordered(
            PipelineConfig {
                jobs: 2,
                max_in_flight: 4,
            },
            0..16u64,
            |i| {
                // Inner parallelism (as the detector's) runs on this pool's threads.
                let names: Vec<String> = (0..64)
                    .into_par_iter()
                    .map(|_| std::thread::current().name().unwrap_or("").to_string())
                    .collect();
                (i, names, rayon::current_num_threads())
            },
            |(i, names, n)| {
                assert_eq!(n, 2, "item {i}");
                threads.extend(names);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        assert!(
            threads.iter().all(|t| t.starts_with("seamark-worker-")),
            "{threads:?}"
        );
    }
}
