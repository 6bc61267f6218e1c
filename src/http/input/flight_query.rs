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
use crate::flight::numeric::units::{G0, KT_MPS};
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
/// Highest accepted aircraft altitude (m AMSL): the ISA troposphere (SPEC_MATH §1).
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
    /// Upper bound on ground distance per metre of height lost (see [`Self::range_bound_m`]).
    range_per_m: f64,
    /// Best glide ratio G_max (air distance per metre of height).
    glide_ratio: f64,
    /// 1 / smallest sink (s per metre of height): wind drift per metre is at most w / Vs_min.
    drift_s_per_m: f64,
    /// The wind when it is the same at every altitude (calm or constant), for direction-aware
    /// bounds; `None` for profiles.
    uniform_wind: Option<Vec2>,
    /// Upper bound on the ground distance flown during the reaction delay (m).
    delay_range_m: f64,
    /// Height the start airspeed's kinetic energy can buy back (m; energy physics).
    bonus_height_m: f64,
    /// How much a favourable shear can stretch the glide per metre (≥ 1; energy physics).
    shear_gain: f64,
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
        let bounds = range_bounds(&descent, alt_m, delay_s, max_wind_mps, start_eas_mps);
        let uniform_wind = match &descent.wind {
            Wind::Calm => Some(Vec2::ZERO),
            Wind::Constant(w) => Some(*w),
            Wind::Profile(_) => None,
        };
        let table_key = wind_echo
            .wind_case
            .clone()
            .map(|case| (aircraft.id.clone(), case, model));
        Some(FlightQuery {
            table_key,
            range_per_m: bounds.per_m,
            drift_s_per_m: bounds.drift_s_per_m,
            delay_range_m: bounds.delay_m,
            bonus_height_m: bounds.bonus_height_m,
            shear_gain: bounds.shear_gain,
            glide_ratio: aircraft.polar.best_glide().glide_ratio,
            uniform_wind,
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

    /// A conservative upper bound on the ground distance (m) covered while descending
    /// `height_m`: per metre of height no manoeuvre covers more than G_max in the air plus
    /// w_max / Vs_min of drift (Vs_min in EAS ≤ any true sink), plus the reaction delay flown at
    /// best-glide true airspeed with the wind.
    pub fn range_bound_m(&self, height_m: f64) -> f64 {
        (height_m + self.bonus_height_m).max(0.0) * self.range_per_m + self.delay_range_m
    }

    /// [`Self::range_bound_m`] for targets in a cone around the unit direction `toward`: the
    /// ground displacement projected on a direction û gains at most w·û / Vs_min per metre of
    /// height from the wind (nothing from a headwind), and every direction within the cone of
    /// half-angle θ differs from `toward` by a chord of at most 2 sin(θ/2).
    pub fn range_bound_toward_m(&self, height_m: f64, toward: Vec2, cone_chord: f64) -> f64 {
        let Some(w) = self.uniform_wind else {
            return self.range_bound_m(height_m);
        };
        let w_u = w.dot(toward) + w.norm() * cone_chord;
        (height_m + self.bonus_height_m).max(0.0)
            * self.shear_gain
            * (self.glide_ratio + w_u.max(0.0) * self.drift_s_per_m)
            + self.delay_range_m
    }
}

/// The per-query constants of the range bounds (see [`FlightQuery::range_bound_m`]).
struct RangeBounds {
    per_m: f64,
    drift_s_per_m: f64,
    delay_m: f64,
    bonus_height_m: f64,
    shear_gain: f64,
}

/// Range bounds of `descent` from `alt_m`: per metre of height at most G_max + w_max/Vs_min of
/// ground (EAS sink ≤ any true sink), times the energy physics' largest shear gain
/// 1 + (V_T,max/g)·q_max (q_max = 2·max |Δw|/Δh over the profile's segments: the wind change plus
/// the speed to fly's response to it, which is smaller — 0.25 of it for the C182); plus the height
/// the start airspeed's kinetic energy buys back by slowing to the slowest straight speed at the
/// lowest altitude, (V_T,start² − V_T,min²)/(2g); the reaction delay flown at the start or
/// best-glide speed with the wind.
fn range_bounds(
    descent: &Descent,
    alt_m: f64,
    delay_s: f64,
    max_wind_mps: f64,
    start_eas_mps: f64,
) -> RangeBounds {
    let polar = &descent.polar;
    let limits = polar.limits();
    let best = polar.best_glide();
    let min_sink = (0..=400)
        .map(|i| {
            let v = limits.stall_eas_mps
                + (limits.never_exceed_eas_mps - limits.stall_eas_mps) * f64::from(i) / 400.0;
            polar.sink_eas_mps(v, 1.0)
        })
        .filter(|s| s.is_finite() && *s > 0.0)
        .fold(f64::INFINITY, f64::min)
        * 0.98;
    let sigma = descent.atmosphere.sigma(alt_m).max(0.1);
    let (bonus_height_m, shear_gain) = match descent.physics {
        Physics::SmallAngle => (0.0, 1.0),
        Physics::Energy { .. } => {
            let (v_low, v_high) = polar.speed_range_eas(1.0);
            // The slowest TAS is at the lowest accepted altitude (largest σ).
            let sigma_low = descent.atmosphere.sigma(MIN_ALT_M);
            let bonus =
                (start_eas_mps.powi(2) / sigma - v_low.powi(2) / sigma_low).max(0.0) / (2.0 * G0);
            let knots = descent.wind.breakpoints_m();
            let shear_max = knots
                .windows(2)
                .map(|k| {
                    (descent.wind.at(k[1]) - descent.wind.at(k[0])).norm() / (k[1] - k[0]).max(1e-9)
                })
                .fold(0.0, f64::max);
            (bonus, 1.0 + v_high / sigma.sqrt() / G0 * 2.0 * shear_max)
        }
    };
    RangeBounds {
        per_m: (best.glide_ratio + max_wind_mps / min_sink) * shear_gain,
        drift_s_per_m: 1.0 / min_sink,
        delay_m: delay_s * (start_eas_mps.max(best.v_eas_mps) / sigma.sqrt() + max_wind_mps),
        bonus_height_m,
        shear_gain,
    }
}
