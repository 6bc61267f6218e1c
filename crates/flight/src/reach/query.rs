//! What a reach question asks (the landing options, the aircraft's state, the margins) and what it
//! answers, shared by the exact solver, the table solver and the ranking (method §10, §11).

use crate::aero::polar_error::PolarError;
use crate::manoeuvre::circuit::{CircuitError, Join};
use crate::manoeuvre::descent::{Descent, DescentError, State, TurnPath};
use crate::manoeuvre::speeds::{SpeedSchedule, Speeds};
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::stop::Stopped;
use crate::table::fingerprint::TableMismatch;
use crate::terrain::clearance::CriticalPoint;
use crate::Vec2;

/// Excesses closer than this (m) are a tie, broken in favour of the into-wind landing.
pub const TIE_M: f64 = 1.0;
/// Height above the site at which the circuit's density is taken (m, method §10).
pub const CIRCUIT_SIGMA_HEIGHT_M: f64 = 300.0;

/// One landing direction of one site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingOption {
    /// Index of the site in the caller's list.
    pub site_index: usize,
    /// Initial aiming point, world metres.
    pub iap: Vec2,
    /// Landing heading Ψ_L (rad, clockwise from north).
    pub landing_heading_rad: f64,
    /// Site elevation (m AMSL).
    pub elevation_m: f64,
}

/// Safety margins, as glide computers offer them. A site is reachable when
/// `(h_av − h_req' − arrival_height_m)·G_g' − distance_fraction·distance ≥ 0`, where `h_req'`
/// and the ground glide ratio `G_g'` are computed with the polar's L/D scaled by
/// `glide_ratio_factor`. The defaults (0 m, 0, 1.0) make `reachable` the paper's
/// `excess ≥ 0` (method §11, eq 61).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Height to spare on arrival at the join point (m, ≥ 0).
    pub arrival_height_m: f64,
    /// Extra distance to spare as a fraction of the distance to the join point (≥ 0).
    pub distance_fraction: f64,
    /// Plan with this fraction of the polar's glide ratio (in (0, 1]).
    pub glide_ratio_factor: f64,
}

impl Default for Margins {
    fn default() -> Self {
        Margins {
            arrival_height_m: 0.0,
            distance_fraction: 0.0,
            glide_ratio_factor: 1.0,
        }
    }
}

/// A query's start after its delay and both turn paths from there (right, left), composed once
/// for the flat solve and the terrain check of that query (method §5/§7).
#[derive(Debug, Clone)]
pub struct StartTurns<'d> {
    delayed: State,
    paths: [TurnPath<'d>; 2],
}

impl<'d> StartTurns<'d> {
    /// The turns of `query` flown by `descent`: from its start after the delay, every angle.
    pub fn new(descent: &'d Descent, query: &ReachQuery) -> Result<Self, DescentError> {
        let delayed = descent.delay(query.start, query.delay_s, f64::NEG_INFINITY)?;
        Ok(StartTurns {
            delayed,
            paths: descent.turn_paths(delayed)?,
        })
    }

    /// The start after the delay, where the turns begin.
    pub fn delayed(&self) -> State {
        self.delayed
    }

    /// The turn paths from [`Self::delayed`], right then left.
    pub fn paths(&self) -> &[TurnPath<'d>; 2] {
        &self.paths
    }
}

/// What is asked: where the aircraft is, its reaction delay, the circuit bank and the margins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachQuery {
    /// Aircraft state now (world metres, altitude AMSL, heading).
    pub start: State,
    /// Seconds flown straight ahead at best glide before turning (≥ 0).
    pub delay_s: f64,
    /// Bank of the circuit's turns (rad); must lie in the aircraft's valid range (method §10).
    pub circuit_bank_rad: f64,
    /// The configured airspeeds the circuit is flown at, the same as the descent's (method
    /// §14.16, eq 92); none set: best glide, the paper's circuit.
    pub circuit_speeds: Speeds,
    /// Safety margins.
    pub margins: Margins,
}

/// The answer for one landing option.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachResult {
    /// The landing option.
    pub option: LandingOption,
    /// The circuit join chosen.
    pub join: Join,
    /// Join altitude AMSL (m).
    pub join_alt_m: f64,
    /// Straight-line distance from the aircraft to the join point (m).
    pub distance_m: f64,
    /// Height needed to get from the aircraft to the join point (m), the reaction delay's loss
    /// included, if any path exists.
    pub required_height_m: Option<f64>,
    /// Spare glide distance beyond the join point before margins (m), the paper's excess.
    pub excess_m: Option<f64>,
    /// Spare distance after the margins (m); `reachable` ⇔ ≥ 0.
    pub excess_after_margins_m: Option<f64>,
    /// Whether the join point is reached with the margins to spare.
    pub reachable: bool,
    /// Signed turn before the straight glide to the join (rad, positive = right).
    pub turn_rad: Option<f64>,
    /// The speeds and bank of that path (method §14.16): the turn, then the leg holding its
    /// track to the join point, if any path exists.
    pub schedule: Option<SpeedSchedule>,
    /// Headwind component on the landing heading at the site (m/s, positive = into wind).
    pub headwind_mps: f64,
    /// The terrain check of the flown path (method §14.11, eq 89), when one was made.
    pub terrain: Option<TerrainCheck>,
}

impl ReachResult {
    /// The excess the answer is ranked by (method §11): none for an option no path reaches or
    /// whose path the terrain blocks.
    pub fn ranked_excess_m(&self) -> Option<f64> {
        if self.terrain.is_some_and(|t| t.blocked) {
            return None;
        }
        self.excess_m
    }
}

/// The terrain verdict on one option's flown path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainCheck {
    /// The path comes closer to the terrain than the clearance that applies there.
    pub blocked: bool,
    /// Where the path comes closest to the clearance it must keep (the least of clearance minus
    /// required clearance), if any terrain under it was known.
    pub critical: Option<CriticalPoint>,
    /// The clearance that applies at the critical point (m): en route or circuit.
    pub required_clearance_m: f64,
    /// The first point of the path over unknown terrain (outside the DEM, nodata), if any.
    pub first_unknown: Option<Vec2>,
    /// The largest source cell under the path (m).
    pub cell_m: f64,
    /// The path crossed cells coarser than the quality threshold.
    pub coarse: bool,
}

impl TerrainCheck {
    /// Height of the path above the terrain at the critical point (m).
    pub fn min_clearance_m(&self) -> Option<f64> {
        self.critical.map(|c| c.clearance_m())
    }
}

/// Why reachability cannot be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReachError {
    /// A manoeuvre failed (bad turn model, wind too strong, delay too long, ...).
    #[error(transparent)]
    Descent(#[from] DescentError),
    /// The circuit cannot be flown at the requested bank.
    #[error(transparent)]
    Circuit(#[from] CircuitError),
    /// The glide-ratio margin is out of range.
    #[error(transparent)]
    Polar(#[from] PolarError),
    /// A margin is out of range.
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// The glide table handed in was built for another descent.
    #[error(transparent)]
    Table(#[from] TableMismatch),
    /// The caller stopped the computation (`reach_until`, `reach_with_table_until`).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}
