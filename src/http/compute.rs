//! The solver pool: the CPU work of the compute routes (reach, batch, footprint, maps, tiles,
//! raster) runs on `compute_threads` threads of its own, never on the async worker threads, so
//! `/healthz` and cheap queries keep being answered while a slow query computes.
//!
//! - Work whose estimated cost is at most [`INLINE_COST_US`] (a reach query answered from a glide
//!   table, a cached map's point lookup) runs where it is asked: handing it to a thread would
//!   cost more than the work, and it cannot hold an async thread for long.
//! - Everything else queues for a solver thread: up to `compute_queue` computations wait, beyond
//!   that one is refused at once (503 with `Retry-After`). Solver threads run at a lower OS
//!   priority (nice +[`SOLVER_NICE`]), so under full load the async threads and the cheap
//!   queries they answer come first and slow queries take what CPU is left.
//! - Each computation gets a [`Deadline`]: the request's time budget (`request_timeout_ms`,
//!   counted from when it was asked for), or the moment its request is abandoned (the timeout
//!   layer answered 503, or the client went away). The solvers check it in their loops
//!   ([`crate::flight::numeric::stop::Stop`]) and give up, so a timed-out request stops using
//!   CPU; a computation still queued at its deadline is never started.
//! - The same kind of pool, one thread at the async threads' priority, builds the glide tables
//!   `GET /v1/reach` waits for (`AppState::table_builds`, `http::glide_tables::ensure`).

use super::error::ApiError;
use crate::flight::numeric::stop::Stop;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Work estimated at or below this (µs of one core) runs inline on the asking thread.
pub const INLINE_COST_US: u64 = 1_000;
/// How much lower the solver threads' OS priority is than the async threads' (Linux nice).
pub const SOLVER_NICE: i32 = 10;

/// When a computation should give up: a deadline, or its request being abandoned.
#[derive(Debug, Clone)]
pub struct Deadline {
    at: Instant,
    abandoned: Arc<AtomicBool>,
}

impl Deadline {
    /// A deadline `budget` from now.
    pub fn after(budget: Duration) -> Self {
        Deadline {
            at: Instant::now() + budget,
            abandoned: Arc::new(AtomicBool::new(false)),
        }
    }
}

impl Stop for Deadline {
    fn should_stop(&self) -> bool {
        self.abandoned.load(Ordering::Relaxed) || Instant::now() >= self.at
    }
}

/// Marks its deadline abandoned when dropped: held by the request's future, so a request that
/// is answered or dropped stops its computation.
struct AbandonOnDrop(Arc<AtomicBool>);

impl Drop for AbandonOnDrop {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Counts one task in flight until dropped: a computation queued or running, or a request of a
/// connection computing its response (the connection is not idle meanwhile).
pub(super) struct InFlight(Arc<AtomicUsize>);

impl InFlight {
    /// Count one more in `counter`, until the guard is dropped.
    pub(super) fn enter(counter: &Arc<AtomicUsize>) -> Self {
        counter.fetch_add(1, Ordering::Relaxed);
        InFlight(counter.clone())
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

type Job = Box<dyn FnOnce() + Send>;

/// The pool; see the module docs.
#[derive(Debug)]
pub struct ComputePool {
    jobs: SyncSender<Job>,
    budget: Duration,
    in_flight: Arc<AtomicUsize>,
}

impl ComputePool {
    /// A pool of `threads` solver threads with `queue` waiting places; each computation may take
    /// `budget`. The threads end when the pool is dropped. A thread the OS refuses is logged and
    /// left out (with none, every computation waits out its deadline: 503s, not a hang).
    pub fn new(threads: usize, queue: usize, budget: Duration) -> Self {
        Self::with_priority("solver", threads, queue, budget, SOLVER_NICE)
    }

    /// A pool as [`Self::new`] whose threads are named `name-<i>` and run at OS priority
    /// `nice` (Linux nice, 0: that of the async threads).
    pub fn with_priority(
        name: &str,
        threads: usize,
        queue: usize,
        budget: Duration,
        nice: i32,
    ) -> Self {
        let (jobs, inbox) = sync_channel::<Job>(queue);
        let inbox = Arc::new(Mutex::new(inbox));
        for i in 0..threads.max(1) {
            let inbox = inbox.clone();
            let spawned = std::thread::Builder::new()
                .name(format!("{name}-{i}"))
                .spawn(move || solver_thread(&inbox, nice));
            if let Err(e) = spawned {
                tracing::error!(error = %e, "solver thread not started");
            }
        }
        ComputePool {
            jobs,
            budget,
            in_flight: Default::default(),
        }
    }

    /// Computations queued or running on the solver threads (a `/metrics` gauge).
    pub fn in_flight(&self) -> usize {
        self.in_flight.load(Ordering::Relaxed)
    }

    /// Run `work`, estimated at `cost_us` µs, with its [`Deadline`]: inline if it is cheap,
    /// else on a solver thread. A full queue is a 503 with `Retry-After` at once.
    pub async fn run<T, F>(&self, cost_us: u64, work: F) -> Result<T, ApiError>
    where
        T: Send + 'static,
        F: FnOnce(&Deadline) -> Result<T, ApiError> + Send + 'static,
    {
        let deadline = Deadline::after(self.budget);
        if cost_us <= INLINE_COST_US {
            return work(&deadline);
        }
        let _abandon = AbandonOnDrop(deadline.abandoned.clone());
        let (answer, answered) = tokio::sync::oneshot::channel();
        let in_flight = InFlight::enter(&self.in_flight);
        let job: Job = Box::new(move || {
            let result = deadline
                .check()
                .map_err(ApiError::from)
                .and_then(|()| work(&deadline));
            // Counted out before the answer, so whoever gets it sees the computation done.
            drop(in_flight);
            let _ = answer.send(result);
        });
        self.jobs.try_send(job).map_err(|e| match e {
            TrySendError::Full(_) => ApiError::Unavailable(
                "every solver thread is busy and the queue is full; retry shortly".to_string(),
            ),
            TrySendError::Disconnected(_) => ApiError::internal("the solver threads have ended"),
        })?;
        answered
            .await
            .map_err(|_| ApiError::internal("a solver thread dropped its computation"))?
    }
}

/// A pool thread: lower its priority by `nice`, then run jobs until the pool is dropped.
fn solver_thread(inbox: &Mutex<Receiver<Job>>, nice: i32) {
    if nice != 0 {
        crate::priority::lower_this_thread(nice);
    }
    loop {
        let job = match inbox.lock() {
            Ok(rx) => rx.recv(),
            Err(_) => return,
        };
        match job {
            Ok(job) => job(),
            Err(_) => return,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spin_until_stopped(d: &Deadline) -> Result<u32, ApiError> {
        while d.check().is_ok() {
            std::thread::sleep(Duration::from_millis(1));
        }
        Err(ApiError::from(crate::flight::numeric::stop::Stopped))
    }

    const SLOW: u64 = INLINE_COST_US + 1;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_full_queue_is_refused_at_once_and_the_deadline_stops_the_work() {
        let pool = Arc::new(ComputePool::new(1, 1, Duration::from_millis(300)));
        let (p1, p2) = (pool.clone(), pool.clone());
        let first = tokio::spawn(async move { p1.run(SLOW, spin_until_stopped).await });
        tokio::time::sleep(Duration::from_millis(50)).await;
        let second = tokio::spawn(async move { p2.run(SLOW, |_| Ok(7)).await });
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(pool.in_flight(), 2, "one running, one waiting");
        let started = Instant::now();
        let third = pool.run(SLOW, |_| Ok(1)).await;
        assert!(matches!(third, Err(ApiError::Unavailable(_))), "{third:?}");
        assert!(
            started.elapsed() < Duration::from_millis(100),
            "refused at once"
        );
        assert_eq!(
            pool.run(INLINE_COST_US, |_| Ok(2)).await.unwrap(),
            2,
            "cheap work is not queued"
        );
        // The first stops at its deadline (a 503), then the second runs.
        assert!(matches!(
            first.await.unwrap(),
            Err(ApiError::Unavailable(_))
        ));
        assert_eq!(second.await.unwrap().unwrap(), 7);
        assert_eq!(pool.in_flight(), 0);
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn an_abandoned_request_stops_its_computation() {
        let pool = Arc::new(ComputePool::new(1, 1, Duration::from_secs(60)));
        let stopped = Arc::new(AtomicBool::new(false));
        let s = stopped.clone();
        let p = pool.clone();
        let request = tokio::spawn(async move {
            p.run(SLOW, move |d| {
                let r = spin_until_stopped(d);
                s.store(true, Ordering::Relaxed);
                r
            })
            .await
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        request.abort();
        let started = Instant::now();
        while !stopped.load(Ordering::Relaxed) {
            assert!(
                started.elapsed() < Duration::from_secs(5),
                "still computing"
            );
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        // The thread takes work again once the computation has stopped.
        tokio::time::sleep(Duration::from_millis(20)).await;
        assert_eq!(pool.run(SLOW, |_| Ok(3)).await.unwrap(), 3);
    }
}
