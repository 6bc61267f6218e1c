//! Re-encoding rendered tiles small, off the request path: a tile's first request is answered
//! with the fast encoding ([`Effort::Fast`]), and one background thread at the lowest priority
//! re-encodes it ([`Effort::Small`], about a third of the bytes) and swaps it into the tile cache
//! under the same ETag (the pixels are the same). The queue is bounded; under load the thread
//! gets little CPU, the queue fills and further tiles stay fast-encoded (never an error).

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};

use super::cache::ByteLru;
use super::tile::{Tile, TileKey};
use crate::tiles::encode::png_encode::{encode, Effort, Pixels};

/// Linux nice of the polishing thread: the lowest priority, below the solver threads.
const POLISH_NICE: i32 = 19;

/// One tile to re-encode: its key, its pixels and the ETag it was first served with.
type Job = (TileKey, Pixels, String);

/// The sending end of the polishing queue; the thread ends when this is dropped.
#[derive(Debug)]
pub struct Polisher {
    jobs: SyncSender<Job>,
}

impl Polisher {
    /// Start the thread, which swaps re-encoded tiles into `tiles`; at most `queue` tiles wait.
    pub fn start(tiles: Arc<Mutex<ByteLru<TileKey, Tile>>>, queue: usize) -> Self {
        let (jobs, inbox) = sync_channel(queue);
        let spawned = std::thread::Builder::new()
            .name("tile-polish".into())
            .spawn(move || polish_thread(&inbox, &tiles));
        if let Err(e) = spawned {
            tracing::error!(error = %e, "tile polishing thread not started: tiles stay fast-encoded");
        }
        Polisher { jobs }
    }

    /// Queue the tile cached under `key` (served with `etag`) for re-encoding; dropped if the
    /// queue is full.
    pub fn offer(&self, key: TileKey, pixels: Pixels, etag: String) {
        let _ = self.jobs.try_send((key, pixels, etag));
    }
}

fn polish_thread(inbox: &Receiver<Job>, tiles: &Mutex<ByteLru<TileKey, Tile>>) {
    crate::priority::lower_this_thread(POLISH_NICE);
    while let Ok((key, pixels, etag)) = inbox.recv() {
        let small = match encode(&pixels, Effort::Small) {
            Ok(png) => png,
            Err(e) => {
                tracing::warn!(error = %e, "tile not re-encoded");
                continue;
            }
        };
        let mut cache = tiles.lock().unwrap_or_else(|p| p.into_inner());
        // Only the tile it was made from: not one evicted, dropped by a newer generation or
        // rendered again since.
        let current = cache.peek(&key);
        if current.is_some_and(|t| t.etag == etag && t.png.len() > small.len()) {
            cache.replace(key, Arc::new(Tile { etag, png: small }));
        }
    }
}
