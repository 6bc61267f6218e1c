//! What the field is sampled from: the landing targets, with their join points in
//! latitude/longitude (computed once per site in the site's own tangent plane, so runway headings
//! keep their meaning), the descent and its glide table, the margins and the altitude cap.

use crate::flight::manoeuvre::circuit::Circuit;
use crate::flight::manoeuvre::descent::Descent;
use crate::flight::reach::height::{CircuitTarget, ReachHeightOptions};
use crate::flight::table::fingerprint::TableMismatch;
use crate::flight::table::glide_table::GlideTable;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};

/// One landing direction of one site, with its join points in latitude/longitude.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoTarget {
    /// Index of the site in the caller's list.
    pub site_index: usize,
    /// Initial aiming point.
    pub iap: LatLon,
    /// Landing heading, radians clockwise from true north.
    pub landing_heading_rad: f64,
    /// Site elevation, metres AMSL.
    pub elevation_m: f64,
    /// Join points and altitudes AMSL in `CircuitTarget::from_joins` order.
    pub joins: [(LatLon, f64); 5],
}

impl GeoTarget {
    /// The target of landing on `landing_heading_rad` at `iap` with `circuit`.
    pub fn new(
        site_index: usize,
        iap: LatLon,
        landing_heading_rad: f64,
        elevation_m: f64,
        circuit: &Circuit,
    ) -> Self {
        let frame = LocalFrame::new(iap);
        let local = CircuitTarget::new(
            site_index,
            Vec2::ZERO,
            landing_heading_rad,
            elevation_m,
            circuit,
        );
        GeoTarget {
            site_index,
            iap,
            landing_heading_rad,
            elevation_m,
            joins: local.joins().map(|(p, h)| (frame.to_latlon(p), h)),
        }
    }

    /// The same target in the tangent plane `frame`.
    pub fn in_frame(&self, frame: &LocalFrame) -> CircuitTarget {
        CircuitTarget::from_joins(
            self.site_index,
            frame.to_local(self.iap),
            self.landing_heading_rad,
            self.elevation_m,
            self.joins.map(|(p, h)| (frame.to_local(p), h)),
        )
    }
}

/// Everything the field needs besides the pixel positions.
#[derive(Debug, Clone, Copy)]
pub struct FieldInputs<'a> {
    /// Candidate landing targets (the caller's spatial query around the area).
    pub targets: &'a [GeoTarget],
    /// How the aircraft descends: the table must be its ([`FieldInputs::check_table`]).
    pub descent: &'a Descent,
    /// The (aircraft, wind case) glide table.
    pub table: &'a GlideTable,
    /// Margins and turn allowance.
    pub options: ReachHeightOptions,
    /// Altitude cap, metres AMSL: above it a pixel is unreachable.
    pub cap_alt_m: f64,
}

impl FieldInputs<'_> {
    /// `Ok` when the table is the descent's: its straight glides, and its turn table as well
    /// when a turn allowance reads it; else which input differs.
    pub fn check_table(&self) -> Result<(), TableMismatch> {
        if self.options.turn_allowance_rad > 0.0 {
            self.table.check(self.descent)
        } else {
            self.table.check_glides(self.descent)
        }
    }
}
