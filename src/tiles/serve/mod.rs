//! The tile service's state: the byte-bounded LRU cache, the cached maps and tiles, and ETags.

pub mod cache;
pub mod etag;
pub mod polish;
pub mod service;
pub mod tile;
