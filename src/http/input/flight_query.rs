//! The aircraft situation shared by `/v1/reach`, `/v1/reach/batch` and `/v1/footprint`:
//! position, altitude, heading, aircraft, wind (`wind=FROM/SPEED{kt|mps}` or `wind_case=<id>`),
//! bank, roll rate, reaction delay and model, validated into a [`Descent`] and a start [`State`]
//! with the same ranges as the CLI's flags.

use super::params::QueryParams;
use crate::aircraft::Aircraft;
use crate::flight::aero::atmosphere::Atmosphere;
use crate::flight::aero::physics::Physics;
use crate::flight::aero::speed_to_fly::{SpeedPolicy, MAX_WIND_FRACTION};
use crate::flight::aero::wind::{from_met, Wind, WindKnot, WindProfile};
use crate::flight::manoeuvre::descent::{Descent, State};
use crate::flight::manoeuvre::turn::TurnModel;
use crate::flight::numeric::units::KT_MPS;
use crate::flight::reach::bounds::RangeBound;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};
use crate::http::glide_tables::TableKey;
use crate::http::state::AppState;
use crate::http::wind_cases::WindCase;
use serde::Serialize;
use std::sync::Arc;
use utoipa::ToSchema;

/// Lowest accepted aircraft altitude (m AMSL).
pub const MIN_ALT_M: f64 = -500.0;
/// Highest accepted aircraft altitude (m AMSL): the ISA troposphere (method §1).
pub const MAX_ALT_M: f64 = 11_000.0;
/// Fastest accepted start airspeed (m/s EAS); each aircraft's own speed range applies too.
pub const MAX_EAS_MPS: f64 = 200.0;
/// Longest accepted reaction delay (s).
pub const MAX_DELAY_S: f64 = 600.0;
/// Fastest accepted roll rate (deg/s).
pub const MAX_ROLL_RATE_DEG_S: f64 = 90.0;

/// The parameter names this parser reads.
pub const FLIGHT_PARAMS: &[&str] = &[
    "lat",
    "lon",
    "alt_m",
    "heading_deg",
    "aircraft",
    "wind",
    "wind_case",
    "bank_deg",
    "roll_rate_deg_s",
    "delay_s",
    "model",
    "eas_mps",
];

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
}

/// The aircraft situation as understood, echoed in every answer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FlightEcho {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude, m AMSL.
    pub alt_m: f64,
    /// Heading, degrees true.
    pub heading_deg: f64,
    /// Aircraft profile id.
    pub aircraft: String,
    /// Wind.
    pub wind: WindEcho,
    /// Turn bank, degrees.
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
    pub start_eas_mps: f64,
}

/// A validated situation, ready for the flight core.
#[derive(Debug, Clone)]
pub struct FlightQuery {
    /// The aircraft profile.
    pub aircraft: Arc<Aircraft>,
    /// How it descends.
    pub descent: Descent,
    /// Start state, at the origin of `frame`.
    pub start: State,
    /// Local east/north frame centred on the aircraft.
    pub frame: LocalFrame,
    /// Reaction delay (s).
    pub delay_s: f64,
    /// Strongest wind speed at any altitude (m/s), for range bounds.
    pub max_wind_mps: f64,
    /// Bounds on the ground distance it can glide, for pruning sites.
    pub range: RangeBound,
    /// The echo.
    pub echo: FlightEcho,
    /// The glide table this flight's straight glides can be read from: (aircraft, wind case,
    /// model) when the wind is a named wind case (`calm` when no wind was given); `None` for an
    /// ad-hoc `wind=`, which is solved exactly.
    pub table_key: Option<TableKey>,
}

/// Parse `FROM/SPEED{kt|mps}` into (from-degrees, m/s).
fn parse_wind(text: &str) -> Option<(f64, f64)> {
    let (from, speed) = text.split_once('/')?;
    let from_deg: f64 = from.trim().parse().ok()?;
    let speed = speed.trim();
    let (number, unit) = if let Some(n) = speed.strip_suffix("kt") {
        (n, KT_MPS)
    } else {
        (speed.strip_suffix("mps")?, 1.0)
    };
    let v: f64 = number.trim().parse().ok()?;
    (from_deg.is_finite() && (0.0..=360.0).contains(&from_deg) && v.is_finite() && v >= 0.0)
        .then_some((from_deg, v * unit))
}

/// The flight core's wind of a wind case and its strongest speed (m/s); `None` if its knots do
/// not make a valid profile.
pub(crate) fn profile_of(case: &WindCase) -> Option<(Wind, f64)> {
    if case.knots.is_empty() {
        return Some((Wind::Calm, 0.0));
    }
    let knots: Vec<WindKnot> = case
        .knots
        .iter()
        .map(|k| WindKnot {
            alt_m: k.alt_m,
            from_rad: k.from_deg.to_radians(),
            speed_mps: k.speed_mps,
        })
        .collect();
    let max = case.knots.iter().map(|k| k.speed_mps).fold(0.0, f64::max);
    WindProfile::new(&knots)
        .ok()
        .map(|p| (Wind::Profile(p), max))
}

impl FlightQuery {
    /// Read and check the flight parameters; failures are recorded in `q` (the caller calls
    /// [`QueryParams::finish`]) and `None` is returned.
    pub fn parse(q: &mut QueryParams, state: &AppState) -> Option<FlightQuery> {
        let lat = q.req_f64("lat", -90.0..=90.0);
        let lon = q.req_f64("lon", -180.0..=180.0);
        let alt_m = q.req_f64("alt_m", MIN_ALT_M..=MAX_ALT_M);
        let heading_deg = q.req_f64("heading_deg", 0.0..=360.0);
        let delay_s = q.opt_f64("delay_s", 0.0..=MAX_DELAY_S).unwrap_or(0.0);
        let bank_deg = q.opt_f64("bank_deg", 0.0..=90.0);
        let roll_rate = q.opt_f64("roll_rate_deg_s", 0.0..=MAX_ROLL_RATE_DEG_S);
        let eas_mps = q.opt_f64("eas_mps", 0.0..=MAX_EAS_MPS);
        let corrected = (
            Atmosphere::Isa,
            SpeedPolicy::Optimal,
            Physics::ENERGY,
            "corrected",
        );
        let (atmosphere, policy, physics, model) = match q.raw("model").unwrap_or("corrected") {
            "corrected" => corrected,
            "paper" => (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                Physics::SmallAngle,
                "paper",
            ),
            other => {
                let msg = format!("`{other}` is not one of corrected, paper");
                q.reject("model", msg);
                corrected
            }
        };
        let aircraft = match q.raw("aircraft").map(str::to_owned) {
            None => {
                let msg = format!("required: one of {}", state.aircraft_ids().join(", "));
                q.reject("aircraft", msg);
                None
            }
            Some(id) => {
                let found = state.aircraft(&id);
                if found.is_none() {
                    let msg = format!(
                        "unknown aircraft `{id}`; available: {}",
                        state.aircraft_ids().join(", ")
                    );
                    q.reject_range("aircraft", msg);
                }
                found
            }
        };
        let wind = match (
            q.raw("wind").map(str::to_owned),
            q.raw("wind_case").map(str::to_owned),
        ) {
            (Some(_), Some(_)) => {
                q.reject("wind", "give at most one of wind and wind_case");
                None
            }
            (Some(w), None) => match parse_wind(&w) {
                Some((from_deg, speed_mps)) => Some((
                    Wind::Constant(from_met(from_deg.to_radians(), speed_mps)),
                    speed_mps,
                    WindEcho {
                        wind_case: None,
                        from_deg: Some(from_deg),
                        speed_mps: Some(speed_mps),
                    },
                )),
                None => {
                    q.reject("wind", format!("`{w}` is not FROM/SPEED with FROM in 0 ..= 360 degrees and SPEED ≥ 0 followed by kt or mps, e.g. 270/10kt"));
                    None
                }
            },
            (None, case) => {
                let id = case.unwrap_or_else(|| "calm".to_string());
                match state.wind_cases().get(&id).and_then(profile_of) {
                    Some((wind, max)) => Some((
                        wind,
                        max,
                        WindEcho {
                            wind_case: Some(id),
                            from_deg: None,
                            speed_mps: None,
                        },
                    )),
                    None => {
                        q.reject_range(
                            "wind_case",
                            format!("unknown wind case `{id}`; see GET /v1/wind-cases"),
                        );
                        None
                    }
                }
            }
        };
        let aircraft = aircraft?;
        let max_bank_deg = aircraft.max_bank_rad.to_degrees();
        let bank_rad = match bank_deg {
            Some(b) if b <= 0.0 || b > max_bank_deg + 1e-9 => {
                q.reject_range(
                    "bank_deg",
                    format!(
                        "{b} is outside (0, {max_bank_deg:.0}] degrees for {}",
                        aircraft.id
                    ),
                );
                None
            }
            Some(b) => Some(b.to_radians()),
            None => Some(aircraft.default_bank_rad),
        };
        let roll_rate_rad_s = match roll_rate {
            Some(r) if r <= 0.0 => {
                q.reject_range(
                    "roll_rate_deg_s",
                    format!("{r} is outside (0, {MAX_ROLL_RATE_DEG_S}] deg/s"),
                );
                None
            }
            Some(r) => Some(Some(r.to_radians())),
            None => Some(aircraft.roll_rate_rad_s),
        };
        let (wind, max_wind_mps, wind_echo) = wind?;
        let limit_mps = MAX_WIND_FRACTION * aircraft.polar.best_glide().v_eas_mps;
        if max_wind_mps >= limit_mps {
            let name = if wind_echo.wind_case.is_some() {
                "wind_case"
            } else {
                "wind"
            };
            q.reject_range(name, format!(
                "wind speed {:.1} kt is at or above 0.9 × best-glide speed of {}: allowed 0 ..< {:.1} kt",
                max_wind_mps / KT_MPS, aircraft.id, limit_mps / KT_MPS));
            return None;
        }
        let physics = match (eas_mps, physics) {
            (None, p) => p,
            (Some(_), Physics::SmallAngle) => {
                q.reject_range(
                    "eas_mps",
                    "only with model=corrected (the paper model flies best glide)",
                );
                return None;
            }
            (Some(v), Physics::Energy { .. }) => {
                let (lo, hi) = aircraft.polar.speed_range_eas(1.0);
                if !(lo..=hi).contains(&v) {
                    q.reject_range(
                        "eas_mps",
                        format!(
                            "{v} is outside {lo:.1} ..= {hi:.1} m/s EAS for {}",
                            aircraft.id
                        ),
                    );
                    return None;
                }
                Physics::Energy {
                    start_eas_mps: Some(v),
                }
            }
        };
        let (lat, lon, alt_m, heading_deg) = (lat?, lon?, alt_m?, heading_deg?);
        let (bank_rad, roll_rate_rad_s) = (bank_rad?, roll_rate_rad_s?);
        let descent = Descent {
            polar: aircraft.polar.clone(),
            wind,
            turn_model: TurnModel {
                bank_rad,
                roll_rate_rad_s,
            },
            atmosphere,
            policy,
            physics,
        };
        let start = State {
            position: Vec2::ZERO,
            alt_m,
            heading_rad: heading_deg.to_radians().rem_euclid(std::f64::consts::TAU),
            time_s: 0.0,
        };
        let Ok(start_eas_mps) = descent.start_eas_mps(&start) else {
            q.reject_range(
                "heading_deg",
                "no speed to fly holds this heading in this wind",
            );
            return None;
        };
        let range = RangeBound::new(
            &descent,
            alt_m,
            delay_s,
            max_wind_mps,
            start_eas_mps,
            MIN_ALT_M,
        );
        let table_key = wind_echo.wind_case.clone().map(|wind_case| TableKey {
            aircraft: aircraft.id.clone(),
            wind_case,
            model,
        });
        Some(FlightQuery {
            table_key,
            range,
            echo: FlightEcho {
                lat,
                lon,
                alt_m,
                heading_deg,
                aircraft: aircraft.id.clone(),
                wind: wind_echo,
                bank_deg: bank_rad.to_degrees(),
                roll_rate_deg_s: roll_rate_rad_s.map(f64::to_degrees),
                delay_s,
                model,
                start_eas_mps,
            },
            aircraft,
            descent,
            start,
            frame: LocalFrame::new(LatLon::new(lat, lon)),
            delay_s,
            max_wind_mps,
        })
    }
}
