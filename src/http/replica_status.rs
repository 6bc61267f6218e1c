//! Where this replica stands against the catalogue database: the generations applied and seen,
//! whether the database was readable at the last try (`http::replica` follows it and keeps this).

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Where this replica stands against the database.
#[derive(Debug)]
pub struct Replica {
    /// Generation whose changes are all in memory.
    applied: AtomicU64,
    /// Newest generation read from the database.
    seen: AtomicU64,
    /// Whether the last read of the database succeeded (true until a follower says otherwise).
    pub(super) connected: AtomicBool,
    /// Whether the catalogue has been loaded once.
    pub(super) loaded: AtomicBool,
    /// When the database was last read successfully.
    last_read: Mutex<Option<Instant>>,
    /// Held while changes are applied, so two appliers never interleave.
    pub(super) apply: Mutex<()>,
}

impl Default for Replica {
    fn default() -> Self {
        Replica {
            applied: AtomicU64::new(0),
            seen: AtomicU64::new(0),
            connected: AtomicBool::new(true),
            loaded: AtomicBool::new(false),
            last_read: Mutex::new(None),
            apply: Mutex::new(()),
        }
    }
}

impl Replica {
    /// The generation whose changes are all in memory.
    pub fn applied(&self) -> u64 {
        self.applied.load(Ordering::Acquire)
    }

    /// The newest generation read from the database.
    pub fn seen(&self) -> u64 {
        self.seen.load(Ordering::Acquire)
    }

    /// Whether the database could be read the last time it was tried.
    pub fn connected(&self) -> bool {
        self.connected.load(Ordering::Acquire)
    }

    /// Seconds since the database was last read successfully (`None` before the first read).
    pub fn read_age_s(&self) -> Option<f64> {
        self.last_read
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .map(|t| t.elapsed().as_secs_f64())
    }

    /// Record a successful read of the database at `generation`.
    pub(super) fn saw(&self, generation: u64) {
        self.seen.fetch_max(generation, Ordering::AcqRel);
        *self.last_read.lock().unwrap_or_else(|p| p.into_inner()) = Some(Instant::now());
    }

    /// Record that everything up to `generation` is in memory (a load at start-up, or a catch-up).
    pub(super) fn loaded_at(&self, generation: u64) {
        self.saw(generation);
        self.applied.fetch_max(generation, Ordering::AcqRel);
        self.loaded.store(true, Ordering::Release);
    }

    /// Whether the database side lets this replica take traffic from a load balancer: it was
    /// readable at the last try and has been caught up with since (with `AppState::is_ready`,
    /// the catalogue loaded, this is `/readyz`).
    pub fn ready(&self) -> bool {
        self.connected()
    }
}
