//! The answer of `GET /v1/reach` (and of each `POST /v1/reach/batch` item): the query as
//! understood, the ranked landing options, the margins and how they were solved; the fleet keeps
//! each vehicle's latest.

use super::input::flight_query::FlightEcho;
use super::input::terrain_query::TerrainEcho;
use crate::rounding;
use crate::situation::answer::ReachSite;
use serde::Serialize;
use utoipa::ToSchema;

/// The margins applied, echoed.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct MarginsEcho {
    /// Height to spare on arrival at the join point, m.
    pub arrival_height_m: f64,
    /// Extra distance to spare as a fraction of the distance to the join point.
    pub distance_fraction: f64,
    /// Fraction of the polar's L/D planned with.
    pub glide_ratio_factor: f64,
}

/// The query as understood.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReachEcho {
    /// The aircraft situation.
    #[serde(flatten)]
    pub flight: FlightEcho,
    /// Circuit bank, degrees.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub circuit_bank_deg: f64,
    /// Results asked for.
    pub limit: usize,
    /// Search radius used (the glide bound, capped by `radius_km`), km.
    #[serde(serialize_with = "rounding::ser::kilometres")]
    pub radius_km: f64,
    /// The terrain settings (on a server with a DEM).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<TerrainEcho>,
}

/// The answer to a reach query.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReachResponse {
    /// The query as understood.
    pub query: ReachEcho,
    /// Landing options ranked by excess (largest first, unreachable last), at most `limit`.
    pub sites: Vec<ReachSite>,
    /// With `include_unreachable=N`: the N best options that are not reachable (the closest
    /// misses first), whether or not they are among `sites`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unreachable: Option<Vec<ReachSite>>,
    /// The margins.
    pub margins: MarginsEcho,
    /// Landing options inside the glide bound.
    pub candidates: usize,
    /// Of those, the ones solved exactly before the rest provably could not enter the top
    /// `limit` (branch and bound on the excess bound).
    pub solved: usize,
    /// How the landing options were solved: `table` (the straight glides read off the wind
    /// case's glide-envelope table, or the `wind_profile=`'s own), `sigma_table` (an ad-hoc constant `wind=`: read off the
    /// aircraft's σ-normalised table, method §14.18), both within max(5 m, 0.5 %) of the exact
    /// required height, or `exact` (a `glide_factor` below 1, or `exact=true`).
    pub solver: &'static str,
    /// Server-side computation time, ms.
    #[serde(serialize_with = "rounding::ser::millis")]
    pub computation_ms: f64,
}
