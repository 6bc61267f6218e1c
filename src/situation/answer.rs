//! The answers' rows as the CLI and HTTP print them, rounded to what they mean
//! ([`crate::rounding`]): one landing option of a reach answer (the solver's numbers, the facts a
//! pilot acts on, the terrain check), one sample of a footprint, and a bearing envelope's samples
//! with their terrain cuts.

use serde::Serialize;
use serde_json::{json, Value};
use utoipa::ToSchema;

use super::{CircuitScheduleEcho, ScheduleEcho};
use crate::catalogue::landing::LandingFacts;
use crate::catalogue::Site;
use crate::flight::manoeuvre::descent::State;
use crate::flight::reach::footprint::{EnvelopeSample, FanSample};
use crate::flight::reach::terrain::{cut_footprint, TerrainSettings};
use crate::flight::reach::ReachResult;
use crate::flight::terrain::clearance::ClearanceError;
use crate::flight::Vec2;
use crate::geodesy::LocalFrame;
use crate::rounding::{self, coordinate, degrees, metres};
use crate::terrain::statement::{cut_fields, OptionTerrain};
use crate::terrain::{DemCache, DemGrid, TerrainError};

/// The airspeeds an answer is flown at (method §14.16), as every answer states them: the reach
/// and footprint echoes, the fleet's summaries, and the map layers that fly configured speeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct SpeedsFlown {
    /// How straight legs are flown: `speed_to_fly`, `best_glide` (paper model) or `fixed` (at
    /// `glide_eas_mps`).
    pub glide_policy: &'static str,
    /// The fixed straight-leg airspeed, m/s EAS: `glide_eas_mps` as given, else the aircraft's
    /// configured one (absent: the glide policy chooses, stated per option in its `schedule`).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[serde(serialize_with = "rounding::ser::speed_opt")]
    pub glide_eas_mps: Option<f64>,
    /// The turns' airspeed, m/s EAS: `turn_eas_mps` as given, else the glide speed × √(sec bank)
    /// (at the profile's default bank for a map layer: the circuits' turns too).
    #[serde(serialize_with = "rounding::ser::speed")]
    pub turn_eas_mps: f64,
}

impl SpeedsFlown {
    /// The metadata items a raster flown at these speeds carries with its terrain items
    /// (`gdalinfo` lists them): `GLIDE_POLICY`, `GLIDE_EAS_MPS` when fixed, `TURN_EAS_MPS`,
    /// rounded as the JSON answers round them.
    pub fn raster_metadata(&self) -> Vec<(&'static str, String)> {
        let speed = |v: f64| rounding::speed(v).to_string();
        let mut items = vec![("GLIDE_POLICY", self.glide_policy.to_string())];
        items.extend(self.glide_eas_mps.map(|v| ("GLIDE_EAS_MPS", speed(v))));
        items.push(("TURN_EAS_MPS", speed(self.turn_eas_mps)));
        items
    }
}

/// One landing direction of one site as every reach answer prints it (HTTP reach and batch, the
/// fleet's best options, the CLI's `reach --format json`), numbers rounded to what they mean.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ReachSite {
    /// Catalogue id.
    pub site_id: String,
    /// Site name.
    pub name: String,
    /// Landing heading, degrees true.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub landing_heading_deg: f64,
    /// `clockwise` or `anticlockwise` circuit.
    pub circuit: &'static str,
    /// Joined leg: `final`, `base` or `downwind`.
    pub join: &'static str,
    /// Join point latitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub join_lat: f64,
    /// Join point longitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub join_lon: f64,
    /// Join altitude, m AMSL.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub join_alt_m: f64,
    /// Straight-line distance from the aircraft to the join point, m.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub distance_m: f64,
    /// Height needed to get to the join point, m (null if no path exists).
    #[serde(serialize_with = "rounding::ser::needed_metres_opt")]
    pub required_height_m: Option<f64>,
    /// Spare glide distance beyond the join point, m (the paper's excess).
    #[serde(serialize_with = "rounding::ser::spare_metres_opt")]
    pub excess_m: Option<f64>,
    /// Spare distance after the margins, m; reachable ⇔ ≥ 0.
    #[serde(serialize_with = "rounding::ser::spare_metres_opt")]
    pub excess_after_margins_m: Option<f64>,
    /// Reached with the margins to spare.
    pub reachable: bool,
    /// Signed turn before the straight glide, degrees (positive = right).
    #[serde(serialize_with = "rounding::ser::degrees_opt")]
    pub turn_deg: Option<f64>,
    /// The speeds and bank of that path: the turn, then the leg holding its track to the join
    /// point (null if no path exists).
    pub schedule: Option<ScheduleEcho>,
    /// The landing circuit's bank and airspeeds, when it is flown at another bank than the
    /// path's turn (its legs at the glide speed, its turns at the turn speed at its bank).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub circuit_schedule: Option<CircuitScheduleEcho>,
    /// Headwind on the landing heading at the site, m/s (positive = into wind).
    #[serde(serialize_with = "rounding::ser::speed")]
    pub headwind_mps: f64,
    /// Runway, aerodrome, threshold, field elevation, circuit hand and deficit.
    #[serde(flatten)]
    pub facts: LandingFacts,
    /// The terrain check of the flown path (on a server with a DEM, unless `terrain=false`).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<OptionTerrain>,
}

impl ReachSite {
    /// The row of answer `r` for a landing on `site`, its join point placed through `frame`,
    /// its circuit flown at `circuit` (see [`CircuitScheduleEcho::of`]); with the terrain fields
    /// when its path was checked against `dem`.
    pub fn new(
        r: &ReachResult,
        site: &Site,
        frame: &LocalFrame,
        circuit: Option<CircuitScheduleEcho>,
        dem: Option<&DemCache>,
    ) -> Self {
        let join = frame.to_latlon(r.join.point);
        ReachSite {
            site_id: site.id.clone(),
            name: site.name.clone(),
            landing_heading_deg: r.option.landing_heading_rad.to_degrees(),
            circuit: r.join.direction.name(),
            join: r.join.leg.name(),
            join_lat: join.lat_deg,
            join_lon: join.lon_deg,
            join_alt_m: r.join_alt_m,
            distance_m: r.distance_m,
            required_height_m: r.required_height_m,
            excess_m: r.excess_m,
            excess_after_margins_m: r.excess_after_margins_m,
            reachable: r.reachable,
            turn_deg: r.turn_rad.map(f64::to_degrees),
            schedule: r.schedule.map(ScheduleEcho::from),
            circuit_schedule: circuit,
            headwind_mps: r.headwind_mps,
            facts: LandingFacts::of(site, r),
            terrain: dem
                .zip(r.terrain.as_ref())
                .map(|(dem, t)| OptionTerrain::new(t, frame, dem)),
        }
    }
}

/// One sample of the paper's heading fan (a turn, then a straight glide on the final heading).
pub fn fan_sample(frame: &LocalFrame, s: &FanSample) -> Value {
    let ll = frame.to_latlon(s.end);
    json!({
        "turn_deg": degrees(s.turn_rad.to_degrees()),
        "final_heading_deg": degrees(s.final_heading_rad.to_degrees()),
        "end_east_m": metres(s.end.x),
        "end_north_m": metres(s.end.y),
        "end_lat": coordinate(ll.lat_deg),
        "end_lon": coordinate(ll.lon_deg),
        "ground_range_m": metres(s.end.norm()),
        "time_s": rounding::to_places(s.time_s, 1),
        "turn_height_loss_m": metres(s.turn_height_loss_m),
        "schedule": ScheduleEcho::from(s.schedule),
    })
}

/// One sample of the bearing envelope (the longest range along one ground bearing).
pub fn envelope_sample(frame: &LocalFrame, s: &EnvelopeSample) -> Value {
    let ll = frame.to_latlon(s.end);
    json!({
        "bearing_deg": degrees(s.bearing_rad.to_degrees()),
        "max_range_m": metres(s.max_range_m),
        "end_lat": coordinate(ll.lat_deg),
        "end_lon": coordinate(ll.lon_deg),
        "turn_deg": degrees(s.turn_rad.to_degrees()),
        "time_s": rounding::to_places(s.time_s, 1),
        "schedule": ScheduleEcho::from(s.schedule),
    })
}

/// A bearing envelope's samples and ring as the footprint answers print them: with `terrain`
/// (the DEM and the clearances) each sample carries its terrain cut ([`cut_fields`], method
/// §14.11) and the ring ends where the terrain cut each bearing; without, the flat envelope.
pub fn envelope_answer(
    frame: &LocalFrame,
    start: &State,
    env: &[EnvelopeSample],
    floor_alt_m: f64,
    terrain: Option<(&DemCache, &TerrainSettings)>,
) -> Result<(Vec<serde_json::Value>, Vec<Vec2>), ClearanceError<TerrainError>> {
    let cuts = terrain
        .map(|(dem, settings)| {
            let grid = DemGrid::new(dem, frame).map_err(ClearanceError::Grid)?;
            cut_footprint(&grid, start, env, floor_alt_m, settings)
        })
        .transpose()?;
    let samples = env
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let mut sample = envelope_sample(frame, s);
            if let (Some(c), Some(obj)) =
                (cuts.as_ref().and_then(|c| c.get(i)), sample.as_object_mut())
            {
                obj.extend(cut_fields(c, frame));
            }
            sample
        })
        .collect();
    let ring = match cuts {
        Some(cuts) => cuts.iter().map(|c| c.end).collect(),
        None => env.iter().map(|s| s.end).collect(),
    };
    Ok((samples, ring))
}
