//! The aircraft situation shared by `/v1/reach`, `/v1/reach/batch` and `/v1/footprint`:
//! position, altitude, heading, aircraft, wind (`wind=FROM/SPEED{kt|mps}`,
//! `wind_profile=ALT:FROM/SPEED,...` or `wind_case=<id>`),
//! bank, roll rate, reaction delay and model, validated into a [`Situation`] (its
//! [`Descent`](crate::flight::manoeuvre::descent::Descent) and start
//! [`State`](crate::flight::manoeuvre::descent::State)) with the same ranges as the CLI's flags.

use super::map_speeds::{GLIDE_EAS_KT, GLIDE_EAS_MPS, TURN_EAS_KT, TURN_EAS_MPS};
use super::params::QueryParams;
use super::spec::{number, Kind, Param, POSITIVE};
use super::units::{in_other_unit, one_unit, param};
use crate::aircraft::Aircraft;
use crate::flight::numeric::units::KT_MPS;
use crate::flight::reach::bounds::RangeBound;
use crate::http::glide_tables::{SigmaKey, TableKey, WindKey};
use crate::http::input::wind_case::{WindCase, WindKnotDto};
use crate::rounding;
use crate::situation::answer::SpeedsFlown;
use crate::situation::wind::{parse_wind, parse_wind_profile, WindInput};
use crate::situation::{
    self, Interval, Model, Notation, RawSituation, Situation, ALT_M, DELAY_S, FT_M, HEADING_DEG,
    LAT_DEG, LON_DEG, MAX_ALT_M, MIN_ALT_M, ROLL_RATE_DEG_S,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use utoipa::ToSchema;

/// The parameters this parser reads, with the ranges [`situation::build`] checks (those that
/// depend on the aircraft are described, not bounded).
pub const FLIGHT_PARAMS: &[Param] = &[
    Param::required("lat", number(LAT_DEG, "degrees", None), "aircraft latitude"),
    Param::required(
        "lon",
        number(LON_DEG, "degrees", None),
        "aircraft longitude",
    ),
    Param::query(
        "alt_m",
        number(ALT_M, "m AMSL", None),
        "aircraft altitude (exactly one of alt_m, alt_ft)",
    ),
    Param::query(
        "alt_ft",
        number(ALT_FT, "ft AMSL", None),
        "aircraft altitude in feet (exactly one of alt_m, alt_ft)",
    ),
    Param::required(
        "heading_deg",
        number(HEADING_DEG, "degrees true", None),
        "aircraft heading",
    ),
    Param::required(
        "aircraft",
        Kind::Text { default: None },
        "aircraft profile id (GET /v1/aircraft)",
    ),
    Param::query(
        "wind",
        Kind::Text { default: None },
        "constant wind FROM/SPEED with kt or mps, e.g. 270/10kt (at most one of wind, \
         wind_profile, wind_case; \
         the strongest wind below 0.9 × the aircraft's best-glide speed); reach answers read it off \
         the aircraft's σ-normalised glide table (solver sigma_table)",
    ),
    Param::query(
        "wind_profile",
        Kind::Text { default: None },
        "wind profile ALT:FROM/SPEED,... with ALT in m AMSL, strictly ascending, and FROM/SPEED \
         as in wind, 1 to 64 knots, e.g. 0:270/10kt,1500:290/25kt (linear between knots, the \
         nearest knot outside them; at most one of wind, wind_profile, wind_case; the strongest \
         knot below 0.9 × the aircraft's best-glide speed); reach answers read it off its own \
         glide table, built by the first query of that profile (tens of ms) and kept for the \
         next ones (solver table)",
    ),
    Param::query(
        "wind_case",
        Kind::Text {
            default: Some("calm"),
        },
        "named wind profile (GET /v1/wind-cases)",
    ),
    Param::query(
        "bank_deg",
        number(POSITIVE, "degrees", None),
        "turn bank (default and maximum: the profile's default_bank_deg and max_bank_deg)",
    ),
    Param::query(
        "roll_rate_deg_s",
        number(ROLL_RATE_DEG_S, "deg/s", None),
        "roll rate (default: the profile's; absent there = instant bank)",
    ),
    Param::query(
        "delay_s",
        number(DELAY_S, "s", Some(0.0)),
        "reaction delay flown straight ahead before turning",
    ),
    Param::query(
        "model",
        Kind::OneOf {
            values: Model::NAMES,
            default: Some(Model::NAMES[0]),
        },
        "corrected (ISA TAS, speed to fly, energy ledger) or paper (σ ≡ 1, best glide)",
    ),
    Param::query(
        "eas_mps",
        number(POSITIVE, "m/s EAS", None),
        "present airspeed, corrected model only, within the profile's polar speed range \
         (default the speed to fly on the heading): every change from it is charged as height",
    ),
    GLIDE_EAS_MPS,
    TURN_EAS_MPS,
    Param::query(
        "eas_kt",
        number(POSITIVE, "kt EAS", None),
        "eas_mps in knots (at most one of the two)",
    ),
    GLIDE_EAS_KT,
    TURN_EAS_KT,
];

/// Accepted altitudes in feet: [`ALT_M`] converted (−1640.4 ..= 36089.2 ft AMSL).
const ALT_FT: Interval = Interval {
    lo: MIN_ALT_M / FT_M,
    hi: MAX_ALT_M / FT_M,
    lo_open: false,
    hi_open: false,
    decimals: Some(1),
    suffix: std::borrow::Cow::Borrowed(""),
};

/// The wind as understood, echoed back.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct WindEcho {
    /// Wind case id (`calm` when no wind was given).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wind_case: Option<String>,
    /// Constant wind: from-direction, degrees true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from_deg: Option<f64>,
    /// Constant wind: speed, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
    /// `wind_profile=`: its knots, in SI.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Vec<WindKnotDto>>,
}

/// The aircraft situation as understood, echoed in every answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FlightEcho {
    /// Latitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub lat: f64,
    /// Longitude, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub lon: f64,
    /// Altitude, m AMSL.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub alt_m: f64,
    /// Heading, degrees true.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub heading_deg: f64,
    /// Aircraft profile id.
    pub aircraft: String,
    /// Wind.
    pub wind: WindEcho,
    /// Turn bank, degrees.
    #[serde(serialize_with = "rounding::ser::degrees")]
    pub bank_deg: f64,
    /// Roll rate, deg/s (absent = instant bank).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll_rate_deg_s: Option<f64>,
    /// Reaction delay flown straight ahead before turning, s.
    pub delay_s: f64,
    /// `corrected` (ISA TAS + speed to fly) or `paper` (σ ≡ 1, best glide).
    pub model: &'static str,
    /// Airspeed at the start, m/s EAS: `eas_mps` as given, else the speed to fly on the heading
    /// (best glide in the paper model). The corrected model charges every change of it as height.
    #[serde(serialize_with = "rounding::ser::speed")]
    pub start_eas_mps: f64,
    /// The airspeeds flown.
    #[serde(flatten)]
    pub speeds: SpeedsFlown,
}

/// A validated situation, ready for the flight core, with what HTTP adds to it.
#[derive(Debug, Clone)]
pub struct FlightQuery {
    /// The situation [`situation::build`] validated.
    pub situation: Situation,
    /// Bounds on the ground distance it can glide, for pruning sites.
    pub range: RangeBound,
    /// The echo.
    pub echo: FlightEcho,
    /// The table this flight's straight glides are read from (see [`GlidesKey`]).
    pub glides: GlidesKey,
}

/// Where a flight's straight glides are read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GlidesKey {
    /// The wind's own glide table (aircraft, wind, model, glide speed): a named wind case
    /// (`calm` when no wind was given).
    Table(TableKey),
    /// The aircraft's σ-normalised table under the ad-hoc constant `wind=` (method §14.18).
    Sigma(SigmaKey),
    /// The glide table of an ad-hoc `wind_profile=` (kept apart from the wind cases' so that
    /// profiles never evict a case's tables).
    Profile(TableKey),
}

/// Where a flight's wind came from.
enum WindSource {
    /// `wind=` (or nothing but `wind_case=calm`'s default: see [`FlightQuery::parse`]).
    Constant,
    /// `wind_profile=`: its knots.
    Profile(Vec<WindKnotDto>),
    /// A wind case: its id and table key.
    Case(String, WindKey),
}

/// "a finite number in {range}", what a malformed or missing parameter should have been.
fn number_in(range: &Interval) -> String {
    format!("a finite number in {}", range.show(Notation::Rust))
}

impl FlightQuery {
    /// Read the flight parameters and check them with [`situation::build`]; failures are
    /// recorded in `q` (malformed 400, out of range 422; the caller calls
    /// [`QueryParams::finish`]) and `None` is returned. The ranges are checked once the
    /// parameters are well-formed. `aircraft` and `wind_cases` are the loaded profiles and the
    /// visible wind cases, by id.
    pub fn parse(
        q: &mut QueryParams,
        aircraft: &BTreeMap<String, Arc<Aircraft>>,
        wind_cases: &BTreeMap<String, WindCase>,
    ) -> Option<FlightQuery> {
        let aircraft_ids = || aircraft.keys().cloned().collect::<Vec<_>>().join(", ");
        let lat = q.req_number("lat", &number_in(&LAT_DEG));
        let lon = q.req_number("lon", &number_in(&LON_DEG));
        let given = |q: &QueryParams, name| q.raw(name).is_some();
        let alt_m = one_unit(q, "alt_m", "alt_ft", FT_M);
        if !given(q, "alt_m") && !given(q, "alt_ft") {
            q.reject(
                "alt_m",
                format!(
                    "required (or alt_ft): {} m, {} ft",
                    number_in(&ALT_M),
                    ALT_FT.show(Notation::Rust)
                ),
            );
        }
        let heading_deg = q.req_number("heading_deg", &number_in(&HEADING_DEG));
        let delay_s = q.opt_number("delay_s", &number_in(&DELAY_S));
        let bank_deg = q.opt_number("bank_deg", "a finite number of degrees");
        let roll_rate_deg_s = q.opt_number("roll_rate_deg_s", "a finite number of deg/s");
        let eas_mps = one_unit(q, "eas_mps", "eas_kt", KT_MPS);
        let glide_eas_mps = one_unit(q, "glide_eas_mps", "glide_eas_kt", KT_MPS);
        let turn_eas_mps = one_unit(q, "turn_eas_mps", "turn_eas_kt", KT_MPS);
        let model = match q.raw("model").map(str::parse::<Model>).transpose() {
            Ok(m) => m,
            Err(e) => {
                q.reject("model", e.to_string());
                None
            }
        };
        let aircraft = match q.raw("aircraft").map(str::to_owned) {
            None => {
                let msg = format!("required: one of {}", aircraft_ids());
                q.reject("aircraft", msg);
                None
            }
            Some(id) => {
                let found = aircraft.get(&id).cloned();
                if found.is_none() {
                    let msg = format!("unknown aircraft `{id}`; available: {}", aircraft_ids());
                    q.reject_range("aircraft", msg);
                }
                found
            }
        };
        let sources = ["wind", "wind_profile", "wind_case"];
        let given_sources: Vec<&str> = sources.into_iter().filter(|n| given(q, n)).collect();
        let wind = match given_sources[..] {
            [] | ["wind_case"] => {
                let id = q.raw("wind_case").unwrap_or("calm").to_string();
                let case = wind_cases.get(&id).cloned();
                match case.and_then(|c| Some((c.wind()?, c.wind_key()))) {
                    Some((input, key)) => Some((input, WindSource::Case(id, key))),
                    None => {
                        q.reject_range(
                            "wind_case",
                            format!("unknown wind case `{id}`; see GET /v1/wind-cases"),
                        );
                        None
                    }
                }
            }
            ["wind"] => match parse_wind(q.raw("wind").unwrap_or_default()) {
                Ok(c) => Some((WindInput::Constant(c), WindSource::Constant)),
                Err(e) => {
                    q.reject("wind", e.to_string());
                    None
                }
            },
            ["wind_profile"] => {
                match parse_wind_profile(q.raw("wind_profile").unwrap_or_default()) {
                    Ok((input, given)) => {
                        let knots = given
                            .into_iter()
                            .map(|(alt_m, w)| WindKnotDto {
                                alt_m,
                                from_deg: w.from_deg,
                                speed_mps: w.speed_mps,
                            })
                            .collect();
                        Some((input, WindSource::Profile(knots)))
                    }
                    Err(e) => {
                        q.reject("wind_profile", e.to_string());
                        None
                    }
                }
            }
            _ => {
                let msg = format!(
                    "give at most one of wind, wind_profile and wind_case ({} given)",
                    given_sources.join(", ")
                );
                q.reject(given_sources[0], msg);
                None
            }
        };
        let (aircraft, (wind, source)) = (aircraft?, wind?);
        let raw = RawSituation {
            lat_deg: lat?,
            lon_deg: lon?,
            alt_m: alt_m?,
            heading_deg: heading_deg?,
            wind,
            bank_deg,
            roll_rate_deg_s,
            delay_s,
            model,
            eas_mps,
            glide_eas_mps,
            turn_eas_mps,
        };
        match situation::build(raw, aircraft) {
            Ok(s) => Some(FlightQuery::new(s, source)),
            Err(e) => {
                for f in &e.0 {
                    let name = param(f.field, in_other_unit(f.field, q));
                    q.reject_range(name, f.reason(Notation::Rust));
                }
                None
            }
        }
    }

    /// The query of a validated situation whose wind came from `source`.
    fn new(s: Situation, source: WindSource) -> FlightQuery {
        let start_eas_mps = s.echo.start_eas_mps;
        let range = RangeBound::new(
            &s.descent,
            s.start.alt_m,
            s.delay_s,
            s.max_wind_mps,
            start_eas_mps,
            MIN_ALT_M,
        );
        let model = s.model.name();
        let (aircraft, glide_eas_bits) = (
            s.aircraft.id.clone(),
            s.echo.speeds.glide_eas_mps.map(f64::to_bits),
        );
        let table_key = |wind| TableKey {
            aircraft: aircraft.clone(),
            wind,
            model,
            glide_eas_bits,
        };
        let (glides, wind_case, profile) = match source {
            WindSource::Constant => (
                GlidesKey::Sigma(SigmaKey {
                    aircraft: aircraft.clone(),
                    model,
                    glide_eas_bits,
                }),
                None,
                None,
            ),
            WindSource::Profile(knots) => {
                let key =
                    WindKey::of_knots(knots.iter().map(|k| (k.alt_m, k.from_deg, k.speed_mps)));
                (GlidesKey::Profile(table_key(key)), None, Some(knots))
            }
            WindSource::Case(id, key) => (GlidesKey::Table(table_key(key)), Some(id), None),
        };
        FlightQuery {
            glides,
            range,
            echo: FlightEcho {
                lat: s.echo.lat_deg,
                lon: s.echo.lon_deg,
                alt_m: s.echo.alt_m,
                heading_deg: s.echo.heading_deg,
                aircraft: s.aircraft.id.clone(),
                wind: WindEcho {
                    wind_case,
                    from_deg: s.echo.wind.map(|w| w.from_deg),
                    speed_mps: s.echo.wind.map(|w| w.speed_mps),
                    profile,
                },
                bank_deg: s.echo.bank_deg,
                roll_rate_deg_s: s.echo.roll_rate_deg_s,
                delay_s: s.delay_s,
                model,
                start_eas_mps,
                speeds: s.echo.speeds,
            },
            situation: s,
        }
    }
}
