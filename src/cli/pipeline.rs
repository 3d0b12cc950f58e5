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
//! - **Real time** ([`run_ordered_latest`], `--realtime`): a live camera does not wait. A
//!   reader thread pulls items as fast as the source delivers them into a one-item mailbox;
//!   the producer takes the mailbox's item whenever a token is free. An item still in the
//!   mailbox when a newer one arrives is *dropped* if both are droppable (video frames), so the
//!   workers always get the newest frame and nothing queues up: at most `max_in_flight + 2`
//!   items exist (in flight, in the mailbox, being read). Items that must not be lost (error
//!   records, stills) wait in the mailbox instead.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Condvar, Mutex, mpsc};
use std::time::Duration;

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
    emit: E,
) -> Result<u64, String>
where
    I: Iterator<Item = T> + Send,
    T: Send,
    R: Send,
    W: Fn(T) -> R + Sync,
    E: FnMut(R) -> ControlFlow<()>,
{
    run(config, items, None::<fn(&T) -> bool>, work, emit).map(|r| r.emitted)
}

/// What a [`run_ordered_latest`] run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct LatestRun {
    /// Results emitted.
    pub emitted: u64,
    /// Droppable items that were replaced by a newer one before a worker was free.
    pub dropped: u64,
}

/// [`run_ordered`] for a live source: `items` is read as fast as it delivers, and when every
/// worker is busy the newest item waits while an older waiting one is dropped if
/// both are `droppable` (see "Real time" in the module documentation). Items that are not
/// droppable are never dropped: the reader waits for them to be taken.
pub fn run_ordered_latest<T, R, I, D, W, E>(
    config: PipelineConfig,
    items: I,
    droppable: D,
    work: W,
    emit: E,
) -> Result<LatestRun, String>
where
    I: Iterator<Item = T> + Send,
    T: Send,
    R: Send,
    D: Fn(&T) -> bool + Send + Sync,
    W: Fn(T) -> R + Sync,
    E: FnMut(R) -> ControlFlow<()>,
{
    run(config, items, Some(droppable), work, emit)
}

/// The one-item hand-over between the reader and the producer of [`run_ordered_latest`].
struct Mailbox<T> {
    slot: Mutex<MailboxState<T>>,
    changed: Condvar,
}

struct MailboxState<T> {
    item: Option<T>,
    /// The reader has finished (end of the items, or stopped).
    done: bool,
}

/// How long a wait on the mailbox lasts before the stop flag is looked at again.
const STOP_POLL: Duration = Duration::from_millis(20);

fn run<T, R, I, D, W, E>(
    config: PipelineConfig,
    items: I,
    droppable: Option<D>,
    work: W,
    mut emit: E,
) -> Result<LatestRun, String>
where
    I: Iterator<Item = T> + Send,
    T: Send,
    R: Send,
    D: Fn(&T) -> bool + Send + Sync,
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
    let dropped = AtomicU64::new(0);
    let dropped_ref = &dropped;
    let mailbox = Mailbox {
        slot: Mutex::new(MailboxState {
            item: None,
            done: false,
        }),
        changed: Condvar::new(),
    };
    let mailbox = &mailbox;
    let mut panic_payload = None;
    std::thread::scope(|s| {
        let producer = s.spawn(move || {
            // Direct: the producer pulls each item itself, after taking its token. Latest: a
            // reader thread pulls them into the mailbox and the producer takes from it.
            let (mut direct, reader) = match droppable {
                None => (Some(items), None),
                Some(droppable) => {
                    let reader = s.spawn(move || {
                        read_into(items, &droppable, mailbox, stop_ref, dropped_ref)
                    });
                    (None, Some(reader))
                }
            };
            let mut next_item = || match &mut direct {
                Some(items) => items.next(),
                None => take_from(mailbox, stop_ref),
            };
            pool_ref.in_place_scope(|scope| {
                let mut seq = 0u64;
                loop {
                    if stop_ref.load(Ordering::Relaxed) || token_tx.send(()).is_err() {
                        break;
                    }
                    let Some(item) = next_item() else { break };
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
            // Stopped early: the reader must not wait for a taker that is gone.
            stop_ref.store(true, Ordering::Relaxed);
            mailbox.changed.notify_all();
            if let Some(Err(p)) = reader.map(|r| r.join()) {
                panic::resume_unwind(p);
            }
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
    Ok(LatestRun {
        emitted,
        dropped: dropped.load(Ordering::Relaxed),
    })
}

/// The reader of [`run_ordered_latest`]: pulls every item into the mailbox. A droppable item
/// replaces a droppable one still waiting there (counted in `dropped`); otherwise it waits for
/// the waiting one to be taken.
fn read_into<T, I, D>(
    items: I,
    droppable: &D,
    mailbox: &Mailbox<T>,
    stop: &AtomicBool,
    dropped: &AtomicU64,
) where
    I: Iterator<Item = T>,
    D: Fn(&T) -> bool,
{
    let finish = || {
        mailbox.slot.lock().unwrap_or_else(|e| e.into_inner()).done = true;
        mailbox.changed.notify_all();
    };
    for item in items {
        // Only a newer droppable item replaces a waiting droppable one; anything else waits
        // for the slot to be taken (an error record after a frame keeps the frame).
        let replaces = droppable(&item);
        let mut state = mailbox.slot.lock().unwrap_or_else(|e| e.into_inner());
        while state
            .item
            .as_ref()
            .is_some_and(|waiting| !(replaces && droppable(waiting)))
        {
            if stop.load(Ordering::Relaxed) {
                drop(state);
                return finish();
            }
            state = match mailbox.changed.wait_timeout(state, STOP_POLL) {
                Ok((g, _)) => g,
                Err(e) => e.into_inner().0,
            };
        }
        if state.item.replace(item).is_some() {
            dropped.fetch_add(1, Ordering::Relaxed);
        }
        drop(state);
        mailbox.changed.notify_all();
        if stop.load(Ordering::Relaxed) {
            return finish();
        }
    }
    finish();
}

/// The producer's side of the mailbox: the next item, or `None` once the reader is done and
/// the mailbox empty, or when the run stops.
fn take_from<T>(mailbox: &Mailbox<T>, stop: &AtomicBool) -> Option<T> {
    let mut state = mailbox.slot.lock().unwrap_or_else(|e| e.into_inner());
    loop {
        if let Some(item) = state.item.take() {
            drop(state);
            mailbox.changed.notify_all();
            return Some(item);
        }
        if state.done || stop.load(Ordering::Relaxed) {
            return None;
        }
        state = match mailbox.changed.wait_timeout(state, STOP_POLL) {
            Ok((g, _)) => g,
            Err(e) => e.into_inner().0,
        };
    }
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

    /// An item that counts itself live from creation to drop.
    struct Tracked<'a> {
        i: u64,
        live: &'a AtomicUsize,
    }

    impl Drop for Tracked<'_> {
        fn drop(&mut self) {
            self.live.fetch_sub(1, Ordering::SeqCst);
        }
    }

    #[test]
    fn latest_drops_waiting_frames_but_never_the_others_or_the_last() {
        let (n, max) = (300u64, 3usize);
        let live = AtomicUsize::new(0);
        let peak = AtomicUsize::new(0);
        // A fast source (an item every 0.2 ms) and slow work (3 ms): most must be dropped.
        let items = (0..n).map(|i| {
            std::thread::sleep(Duration::from_micros(200));
            let now = live.fetch_add(1, Ordering::SeqCst) + 1;
            peak.fetch_max(now, Ordering::SeqCst);
            Tracked { i, live: &live }
        });
        let mut out = Vec::new();
        let run = run_ordered_latest(
            PipelineConfig {
                jobs: 2,
                max_in_flight: max,
            },
            items,
            // Every 50th item stands for a still or an error record: never dropped.
            |t: &Tracked| !t.i.is_multiple_of(50),
            |t| {
                std::thread::sleep(Duration::from_millis(3));
                t.i
            },
            |i| {
                out.push(i);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        assert_eq!(run.emitted, out.len() as u64);
        assert_eq!(run.emitted + run.dropped, n, "{run:?}");
        assert!(run.dropped > n / 2, "{run:?}");
        assert!(out.windows(2).all(|w| w[0] < w[1]), "input order: {out:?}");
        for k in (0..n).step_by(50) {
            assert!(out.contains(&k), "item {k} must not be dropped: {out:?}");
        }
        assert_eq!(out.last(), Some(&(n - 1)), "the newest item is processed");
        let p = peak.load(Ordering::SeqCst);
        assert!(p <= max + 2, "{p} items alive, limit {}", max + 2);
        assert_eq!(live.load(Ordering::SeqCst), 0);
    }

    #[test]
    fn latest_keeps_every_item_of_a_source_slower_than_the_work() {
        let items = (0..40u64).inspect(|_| std::thread::sleep(Duration::from_millis(4)));
        let mut out = Vec::new();
        let run = run_ordered_latest(
            PipelineConfig::with_jobs(2),
            items,
            |_| true,
            |i| i * 3,
            |r| {
                out.push(r);
                ControlFlow::Continue(())
            },
        )
        .unwrap();
        assert_eq!(run.dropped, 0);
        assert_eq!(out, (0..40).map(|i| i * 3).collect::<Vec<_>>());
    }

    #[test]
    fn latest_stops_when_emit_breaks_and_reraises_panics() {
        let pulled = AtomicUsize::new(0);
        let items = (0..100_000u64).inspect(|_| {
            pulled.fetch_add(1, Ordering::SeqCst);
            std::thread::sleep(Duration::from_micros(50));
        });
        let mut got = 0;
        let run = run_ordered_latest(
            PipelineConfig::with_jobs(2),
            items,
            |_| true,
            |i| i,
            |_| {
                got += 1;
                if got == 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
        .unwrap();
        assert_eq!(run.emitted, 3);
        assert!(pulled.load(Ordering::SeqCst) < 100_000);
        let r = panic::catch_unwind(|| {
            run_ordered_latest(
                PipelineConfig::with_jobs(2),
                0..20u64,
                |_| false,
                |i| {
                    if i == 7 {
                        panic!("boom at 7");
                    }
                    i
                },
                |_| ControlFlow::Continue(()),
            )
        });
        assert_eq!(
            r.unwrap_err().downcast_ref::<&str>().copied(),
            Some("boom at 7")
        );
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
