//! The landing-site catalogue: the site model ([`site`]), importers ([`import`]), persistent
//! storage ([`store`]: SQLite by default, or PostgreSQL ([`pg_store`]), on one SQL layer
//! ([`sql`]) with embedded migrations) and the in-memory R-tree ([`index`]).
//!
//! Typical start-up: open the store ([`store::Database::open`]), load [`store::Store::all_sites`], build a
//! [`index::SiteIndex`] and share it as `Arc<SiteIndex>`; after an import, rebuild and swap it.

pub mod cross_check;
pub mod feature;
pub mod import;
pub mod index;
pub mod landing;
pub mod pg_store;
pub mod site;
pub mod sql;
pub mod store;
pub mod wind_case_store;

pub use index::{Hit, SiteFilter, SiteIndex};
pub use site::{Elevation, ElevationSource, Site, SiteEnd, SiteKind, SurfaceClass};
pub use sql::StoreError;
pub use store::{Database, SqliteStore, Store};
