//! The configured airspeeds of the map routes (tiles, TileJSON, WMTS, the reachable height,
//! rasters and contours): `glide_eas_mps` / `turn_eas_mps` (or `_kt`), read as the reach routes
//! read them ([`FLIGHT_PARAMS`](super::flight_query::FLIGHT_PARAMS)) and checked by the same
//! [`situation::circuit_speeds`], the turn speed at the profile's default bank, which the maps'
//! turns and circuits fly (method §14.16, eq 92).

use super::params::QueryParams;
use super::spec::{number, Param, POSITIVE};
use super::units::{in_other_unit, one_unit, param};
use crate::aircraft::Aircraft;
use crate::flight::numeric::units::KT_MPS;
use crate::flight::Speeds;
use crate::situation::{self, Notation, SituationError};
use crate::tiles::serve::tile::SpeedsKey;

/// `glide_eas_mps=`: the straight legs' fixed EAS.
pub const GLIDE_EAS_MPS: Param = Param::query(
    "glide_eas_mps",
    number(POSITIVE, "m/s EAS", None),
    "fly every straight leg at this EAS (an autopilot's glide airspeed), within the profile's \
     polar speed range, 1.05 × stall to V_NE (default: the profile's [speeds] glide_eas_mps, \
     else the speed to fly)",
);
/// `turn_eas_mps=`: the turns' EAS.
pub const TURN_EAS_MPS: Param = Param::query(
    "turn_eas_mps",
    number(POSITIVE, "m/s EAS", None),
    "fly every turn at this EAS, within the polar speed range at the bank, 1.05 × stall × \
     √(sec bank) to V_NE (default: the glide speed × √(sec bank), constant lift)",
);
/// `glide_eas_kt=`: [`GLIDE_EAS_MPS`] in knots.
pub const GLIDE_EAS_KT: Param = Param::query(
    "glide_eas_kt",
    number(POSITIVE, "kt EAS", None),
    "glide_eas_mps in knots (at most one of the two)",
);
/// `turn_eas_kt=`: [`TURN_EAS_MPS`] in knots.
pub const TURN_EAS_KT: Param = Param::query(
    "turn_eas_kt",
    number(POSITIVE, "kt EAS", None),
    "turn_eas_mps in knots (at most one of the two)",
);

/// The speed parameters of the map routes.
pub const SPEED_PARAMS: &[Param] = &[GLIDE_EAS_MPS, TURN_EAS_MPS, GLIDE_EAS_KT, TURN_EAS_KT];

/// A map's configured airspeeds: as given in the query (m/s EAS) and as flown (checked, the
/// glide speed defaulting to the profile's `[speeds] glide_eas_mps`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MapSpeeds {
    /// `(glide, turn)` as given, m/s EAS (`None`: not given).
    pub given: (Option<f64>, Option<f64>),
    /// The speeds the map flies.
    pub speeds: Speeds,
}

impl MapSpeeds {
    /// Read the speed parameters and check them for `aircraft` (none: an unknown aircraft, a 404
    /// of the route; only their form is checked). Failures are recorded in `q`: malformed 400,
    /// outside the polar's range 422 naming the parameter and the range.
    pub fn parse(q: &mut QueryParams, aircraft: Option<&Aircraft>) -> MapSpeeds {
        let given = MapSpeeds::given(q);
        let Some(aircraft) = aircraft else {
            return MapSpeeds::default();
        };
        match MapSpeeds::checked(given, aircraft) {
            Ok(speeds) => speeds,
            Err(e) => {
                for f in &e.0 {
                    let name = param(f.field, in_other_unit(f.field, q));
                    q.reject_range(name, f.reason(Notation::Rust));
                }
                MapSpeeds::default()
            }
        }
    }

    /// The speeds given in `q`, `(glide, turn)` in m/s EAS; a malformed one, or one given in
    /// both units, is recorded in `q` (400).
    pub fn given(q: &mut QueryParams) -> (Option<f64>, Option<f64>) {
        (
            one_unit(q, "glide_eas_mps", "glide_eas_kt", KT_MPS),
            one_unit(q, "turn_eas_mps", "turn_eas_kt", KT_MPS),
        )
    }

    /// The speeds `given` as `aircraft` flies them, checked by [`situation::circuit_speeds`] at
    /// its default bank.
    pub fn checked(
        given: (Option<f64>, Option<f64>),
        aircraft: &Aircraft,
    ) -> Result<MapSpeeds, SituationError> {
        let speeds = situation::circuit_speeds(given, aircraft, aircraft.default_bank_rad)?;
        Ok(MapSpeeds { given, speeds })
    }

    /// What the map and its tiles are cached under.
    pub fn key(&self) -> SpeedsKey {
        SpeedsKey::of(&self.speeds)
    }

    /// The given speeds as the query of the map's tile URLs (`glide_eas_mps=…&turn_eas_mps=…`,
    /// SI, exactly as understood), empty when none is given.
    pub fn query_pairs(&self) -> Vec<String> {
        let (glide, turn) = self.given;
        [("glide_eas_mps", glide), ("turn_eas_mps", turn)]
            .into_iter()
            .filter_map(|(name, v)| Some(format!("{name}={}", v?)))
            .collect()
    }
}
