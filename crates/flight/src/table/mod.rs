//! Glide lookup tables per (aircraft, wind case, model), for straight-glide queries in O(1), and
//! their repeated inversion for the reachable-height field; one σ-normalised table per aircraft
//! serves every constant wind.

pub mod fingerprint;
pub mod glide_table;
pub mod inverse;
pub mod sigma_table;

use crate::manoeuvre::descent::Descent;
use fingerprint::TableMismatch;
use glide_table::GlideTable;

/// What the table-driven reach solver reads of the straight glides holding a ground track: a
/// [`GlideTable`] of the descent's own wind (method §14.13, eq 85), or the σ-normalised table
/// under its constant wind ([`sigma_table::ConstantWindGlides`], method §14.18, eq 91).
pub trait TrackGlides {
    /// `Ok` when the glides are `descent`'s (its turn model aside), else which input differs.
    fn check_glides(&self, descent: &Descent) -> Result<(), TableMismatch>;
    /// Crab angle holding `track_rad` at `alt_m` (rad; 0 where it cannot be held).
    fn crab_rad(&self, track_rad: f64, alt_m: f64) -> f64;
    /// Airspeed flown holding `track_rad` at `alt_m` (EAS, m/s; 0 where it cannot be held).
    fn v_eas_mps(&self, track_rad: f64, alt_m: f64) -> f64;
    /// Ground distance per metre of height holding `track_rad` at `alt_m` (0 where it cannot).
    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> f64;
    /// Ground distance from `alt_from_m` down to `alt_to_m` along `track_rad`; `None` where the
    /// track cannot be held on the way.
    fn distance_m(&self, track_rad: f64, alt_from_m: f64, alt_to_m: f64) -> Option<f64>;
    /// The altitude at which a glide along `track_rad` from `alt_from_m` has covered
    /// `distance_m`; `None` below the lowest altitude read or where the track cannot be held.
    fn end_alt_m(&self, track_rad: f64, alt_from_m: f64, distance_m: f64) -> Option<f64>;
    /// Largest |∂crab/∂χ|: how fast the heading holding a track turns as the track does.
    fn crab_slope_max(&self) -> f64;
    /// The lowest altitude read (m AMSL): below it a glide goes on at its ratio there.
    fn floor_alt_m(&self) -> f64;
    /// Height of one integration layer (m): within it of a wind knot the ratio is solved exactly.
    fn layer_m(&self) -> f64;
}

impl TrackGlides for GlideTable {
    fn check_glides(&self, descent: &Descent) -> Result<(), TableMismatch> {
        GlideTable::check_glides(self, descent)
    }
    fn crab_rad(&self, track_rad: f64, alt_m: f64) -> f64 {
        GlideTable::crab_rad(self, track_rad, alt_m)
    }
    fn v_eas_mps(&self, track_rad: f64, alt_m: f64) -> f64 {
        GlideTable::v_eas_mps(self, track_rad, alt_m)
    }
    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> f64 {
        GlideTable::ground_glide_ratio(self, track_rad, alt_m)
    }
    fn distance_m(&self, track_rad: f64, alt_from_m: f64, alt_to_m: f64) -> Option<f64> {
        GlideTable::distance_m(self, track_rad, alt_from_m, alt_to_m)
    }
    fn end_alt_m(&self, track_rad: f64, alt_from_m: f64, distance_m: f64) -> Option<f64> {
        GlideTable::end_alt_m(self, track_rad, alt_from_m, distance_m)
    }
    fn crab_slope_max(&self) -> f64 {
        GlideTable::crab_slope_max(self)
    }
    fn floor_alt_m(&self) -> f64 {
        self.grid().alt_min_m
    }
    fn layer_m(&self) -> f64 {
        self.grid().alt_step_m
    }
}
