//! One flight situation for every shell: the CLI's flags and HTTP's query parameters are mapped
//! onto one [`RawSituation`] (SI names, `Option` where a default applies), and [`build`] checks
//! every range once, against the aircraft where the range is the aircraft's, into a validated
//! [`Situation`]: the aircraft, its [`Descent`], the start [`State`], the local frame, the delay
//! and the echo data. A failure lists every offending [`Field`] with its allowed range; the shells
//! only map the field back to their own name (`--alt`, `alt_m`).
//!
//! Shell, not core: it holds loaded aircraft profiles and a [`LocalFrame`] of geodesy.

pub mod answer;
pub mod model;
pub mod schedule;
pub mod wind;

use std::borrow::Cow;
use std::fmt;
use std::sync::Arc;

pub use model::{Model, UnknownModel};
pub use schedule::{CircuitScheduleEcho, ScheduleEcho};
pub use wind::{parse_wind, BadWind, ConstantWind, WindInput};

use answer::SpeedsFlown;

use crate::aircraft::Aircraft;
use crate::flight::aero::speed_to_fly::MAX_WIND_FRACTION;
use crate::flight::manoeuvre::descent::{Descent, State};
use crate::flight::numeric::units::KT_MPS;
use crate::flight::{Physics, Polar, SpeedPolicy, Speeds, SpeedsError, TurnModel, Vec2};
use crate::geodesy::{LatLon, LocalFrame};

/// Lowest accepted aircraft altitude (m AMSL).
pub const MIN_ALT_M: f64 = -500.0;
/// Highest accepted aircraft altitude (m AMSL): the ISA troposphere (method §1).
pub const MAX_ALT_M: f64 = 11_000.0;
/// Longest accepted reaction delay (s).
pub const MAX_DELAY_S: f64 = 600.0;
/// Fastest accepted roll rate (deg/s).
pub const MAX_ROLL_RATE_DEG_S: f64 = 90.0;

/// Accepted latitudes (degrees).
pub const LAT_DEG: Interval = Interval::closed(-90.0, 90.0);
/// Accepted longitudes (degrees).
pub const LON_DEG: Interval = Interval::closed(-180.0, 180.0);
/// Accepted altitudes (m AMSL).
pub const ALT_M: Interval = Interval::closed(MIN_ALT_M, MAX_ALT_M);
/// Accepted headings (degrees true).
pub const HEADING_DEG: Interval = Interval::closed(0.0, 360.0);
/// Accepted reaction delays (s).
pub const DELAY_S: Interval = Interval::closed(0.0, MAX_DELAY_S);

/// One foot, in metres.
pub const FT_M: f64 = 0.3048;

/// Both spellings of one quantity were given (e.g. `alt_m` and `alt_ft`): the shell's two names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("give one of {0} and {1}, not both")]
pub struct BothUnits(pub &'static str, pub &'static str);

/// The SI value of one quantity that a caller may give in its SI unit, `si` = (name, value), or
/// in another, `other` = (name, value), of `si_per_other` SI units each (feet: [`FT_M`], knots:
/// [`KT_MPS`]): `None` when neither is given, [`BothUnits`] naming the two when both are. The
/// converted value is then range-checked by [`build`] like the SI one. CLI and HTTP alike.
pub fn one_unit(
    si: (&'static str, Option<f64>),
    other: (&'static str, Option<f64>),
    si_per_other: f64,
) -> Result<Option<f64>, BothUnits> {
    match (si.1, other.1) {
        (Some(_), Some(_)) => Err(BothUnits(si.0, other.0)),
        (v, None) => Ok(v),
        (None, Some(v)) => Ok(Some(v * si_per_other)),
    }
}

/// The flight as the caller gave it, in SI units (angles in degrees as named); `None` takes the
/// default named on each field.
#[derive(Debug, Clone)]
pub struct RawSituation {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Altitude, m AMSL.
    pub alt_m: f64,
    /// Heading, degrees true.
    pub heading_deg: f64,
    /// The wind.
    pub wind: WindInput,
    /// Turn bank, degrees (default: the aircraft's default bank).
    pub bank_deg: Option<f64>,
    /// Roll rate, deg/s (default: the aircraft's; its absence = instant bank).
    pub roll_rate_deg_s: Option<f64>,
    /// Seconds flown straight ahead before turning (default 0).
    pub delay_s: Option<f64>,
    /// The formulation (default [`Model::Corrected`]).
    pub model: Option<Model>,
    /// Present airspeed, m/s EAS, corrected model only (default: the speed to fly on the heading).
    pub eas_mps: Option<f64>,
    /// Straight legs at this EAS, m/s (default: the aircraft's `[speeds] glide_eas_mps`, else the
    /// model's speed to fly).
    pub glide_eas_mps: Option<f64>,
    /// Turns at this EAS, m/s (default: the constant-lift speed of the glide speed,
    /// V·√(sec φ)).
    pub turn_eas_mps: Option<f64>,
}

/// The fields of [`RawSituation`] a check can fail on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Field {
    /// [`RawSituation::lat_deg`].
    Lat,
    /// [`RawSituation::lon_deg`].
    Lon,
    /// [`RawSituation::alt_m`].
    Alt,
    /// [`RawSituation::heading_deg`].
    Heading,
    /// [`RawSituation::delay_s`].
    Delay,
    /// [`RawSituation::bank_deg`].
    Bank,
    /// [`RawSituation::roll_rate_deg_s`].
    RollRate,
    /// [`RawSituation::wind`] given as a constant wind.
    Wind,
    /// [`RawSituation::wind`] given as a profile.
    WindProfile,
    /// [`RawSituation::eas_mps`].
    Eas,
    /// [`RawSituation::glide_eas_mps`].
    GlideEas,
    /// [`RawSituation::turn_eas_mps`].
    TurnEas,
}

impl Field {
    /// The [`RawSituation`] field's name.
    pub fn name(self) -> &'static str {
        match self {
            Field::Lat => "lat_deg",
            Field::Lon => "lon_deg",
            Field::Alt => "alt_m",
            Field::Heading => "heading_deg",
            Field::Delay => "delay_s",
            Field::Bank => "bank_deg",
            Field::RollRate => "roll_rate_deg_s",
            Field::Wind => "wind",
            Field::WindProfile => "wind (profile)",
            Field::Eas => "eas_mps",
            Field::GlideEas => "glide_eas_mps",
            Field::TurnEas => "turn_eas_mps",
        }
    }
}

/// How a shell writes an interval: the CLI as `[lo, hi]`, HTTP as `lo ..= hi` like its other
/// parameters. A left-open interval is `(lo, hi]` in both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Notation {
    /// `[lo, hi]`, `[lo, hi)`.
    Brackets,
    /// `lo ..= hi`, `lo ..< hi`.
    Rust,
}

/// An allowed range of one field, with what to print after it (the unit, the aircraft).
#[derive(Debug, Clone, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// The lower end itself is excluded.
    pub lo_open: bool,
    /// The upper end itself is excluded.
    pub hi_open: bool,
    /// Decimals to print the ends with (`None`: as they are).
    pub decimals: Option<usize>,
    /// Printed after the range (e.g. `degrees for c182`); empty for none.
    pub suffix: Cow<'static, str>,
}

impl Interval {
    /// `[lo, hi]`, printed as is, no suffix.
    pub const fn closed(lo: f64, hi: f64) -> Interval {
        Interval {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
            decimals: None,
            suffix: Cow::Borrowed(""),
        }
    }

    /// `(lo, hi]`, printed as is, no suffix.
    pub const fn left_open(lo: f64, hi: f64) -> Interval {
        Interval {
            lo,
            hi,
            lo_open: true,
            hi_open: false,
            decimals: None,
            suffix: Cow::Borrowed(""),
        }
    }

    /// Whether `v` is finite and inside.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_open {
                v > self.lo
            } else {
                v >= self.lo
            })
            && (if self.hi_open {
                v < self.hi
            } else {
                v <= self.hi
            })
    }

    /// The range in `notation`, then the suffix.
    pub fn show(&self, notation: Notation) -> String {
        let end = |v: f64| match self.decimals {
            Some(d) => format!("{v:.d$}"),
            None => format!("{v}"),
        };
        let (lo, hi) = (end(self.lo), end(self.hi));
        let range = match (notation, self.lo_open, self.hi_open) {
            (_, true, false) => format!("({lo}, {hi}]"),
            (_, true, true) => format!("({lo}, {hi})"),
            (Notation::Brackets, false, false) => format!("[{lo}, {hi}]"),
            (Notation::Brackets, false, true) => format!("[{lo}, {hi})"),
            (Notation::Rust, false, false) => format!("{lo} ..= {hi}"),
            (Notation::Rust, false, true) => format!("{lo} ..< {hi}"),
        };
        if self.suffix.is_empty() {
            range
        } else {
            format!("{range} {}", self.suffix)
        }
    }

    fn with(mut self, decimals: Option<usize>, suffix: impl Into<Cow<'static, str>>) -> Interval {
        self.decimals = decimals;
        self.suffix = suffix.into();
        self
    }
}

/// What is wrong with one field.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The value (NaN and ±∞ included) is outside `allowed`.
    OutOfRange {
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: Interval,
    },
    /// The strongest wind is at or above 0.9 of the aircraft's best-glide speed (method §4).
    WindTooStrong {
        /// The strongest wind speed (m/s).
        speed_mps: f64,
        /// The aircraft.
        aircraft: String,
        /// The allowed speeds, in knots.
        allowed: Interval,
    },
    /// A start airspeed with the paper model, which has no energy ledger.
    EasNeedsCorrected {
        /// The airspeed given (m/s EAS).
        value: f64,
    },
    /// No speed to fly holds the heading in this wind.
    NoSpeedToFly {
        /// The heading (degrees).
        heading_deg: f64,
    },
}

/// One failed check: the field and why.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// The field.
    pub field: Field,
    /// Why.
    pub problem: Problem,
}

impl FieldError {
    /// Why, starting with the value given, ranges in `notation` (the shell puts its own name of
    /// the field in front).
    pub fn reason(&self, notation: Notation) -> String {
        match &self.problem {
            Problem::OutOfRange { value, allowed } => format!(
                "{value} is outside the allowed range {}",
                allowed.show(notation)
            ),
            Problem::WindTooStrong {
                speed_mps,
                aircraft,
                allowed,
            } => format!(
                "{:.1} kt is at or above 0.9 × best-glide speed of {aircraft}: allowed {}",
                speed_mps / KT_MPS,
                allowed.show(notation)
            ),
            Problem::EasNeedsCorrected { value } => format!(
                "{value}: a start airspeed needs the corrected model (the paper model flies best glide and has no energy ledger)"
            ),
            Problem::NoSpeedToFly { heading_deg } => {
                format!("{heading_deg}: no speed to fly holds this heading in this wind")
            }
        }
    }
}

/// Every field of a [`RawSituation`] that failed its check, in field order.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct SituationError(pub Vec<FieldError>);

impl fmt::Display for SituationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let all: Vec<String> = self
            .0
            .iter()
            .map(|e| format!("{}: {}", e.field.name(), e.reason(Notation::Brackets)))
            .collect();
        f.write_str(&all.join("; "))
    }
}

/// A validated flight situation, ready for the flight core.
#[derive(Debug, Clone)]
pub struct Situation {
    /// The aircraft profile.
    pub aircraft: Arc<Aircraft>,
    /// The formulation.
    pub model: Model,
    /// How it descends.
    pub descent: Descent,
    /// The configured airspeeds the descent flies (and its landing circuit, method §14.16).
    pub speeds: Speeds,
    /// The start state, at the origin of `frame`.
    pub start: State,
    /// Local east/north frame centred on the aircraft.
    pub frame: LocalFrame,
    /// Reaction delay (s).
    pub delay_s: f64,
    /// Strongest wind speed at any altitude (m/s), for range bounds.
    pub max_wind_mps: f64,
    /// The input as understood, for echoing back.
    pub echo: Echo,
}

/// The validated input in the caller's units, for echoing back.
#[derive(Debug, Clone, PartialEq)]
pub struct Echo {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude, m AMSL.
    pub alt_m: f64,
    /// Heading as given, degrees true.
    pub heading_deg: f64,
    /// The constant wind as given (`None` for calm and profiles).
    pub wind: Option<ConstantWind>,
    /// Turn bank flown, degrees.
    pub bank_deg: f64,
    /// Roll rate flown, deg/s (`None` = instant bank).
    pub roll_rate_deg_s: Option<f64>,
    /// Airspeed at the start, m/s EAS: as given, else the speed to fly on the heading (best
    /// glide in the paper model).
    pub start_eas_mps: f64,
    /// The airspeeds flown: the glide policy, the fixed glide speed (`None` unless the policy is
    /// `fixed`) and the turns' (as given, else V·√(sec φ) of the glide speed).
    pub speeds: SpeedsFlown,
}

/// Check every field of `raw` for `aircraft` (each once, every failure listed) and build the
/// situation. Ranges: latitude [−90, 90], longitude [−180, 180], altitude [−500, 11 000] m,
/// heading [0, 360], delay [0, 600] s, bank (0, the aircraft's maximum] degrees, roll rate
/// (0, 90] deg/s, the strongest wind below 0.9 × best-glide EAS (method §4), the start
/// airspeed within the polar's speed range and only in the corrected model.
pub fn build(raw: RawSituation, aircraft: Arc<Aircraft>) -> Result<Situation, SituationError> {
    let mut errors = Vec::new();
    let e = &mut errors;
    let lat = checked(e, Field::Lat, raw.lat_deg, LAT_DEG);
    let lon = checked(e, Field::Lon, raw.lon_deg, LON_DEG);
    let alt = checked(e, Field::Alt, raw.alt_m, ALT_M);
    let heading = checked(e, Field::Heading, raw.heading_deg, HEADING_DEG);
    let delay = checked(e, Field::Delay, raw.delay_s.unwrap_or(0.0), DELAY_S);
    let bank_rad = match raw.bank_deg {
        Some(b) => bank_rad(b, &aircraft).map_err(|f| e.push(f)).ok(),
        None => Some(aircraft.default_bank_rad),
    };
    let roll_rate_rad_s = match raw.roll_rate_deg_s {
        Some(r) => checked(e, Field::RollRate, r, ROLL_RATE_DEG_S).map(|r| Some(r.to_radians())),
        None => Some(aircraft.roll_rate_rad_s),
    };
    let model = raw.model.unwrap_or_default();
    let physics = match (model, raw.eas_mps) {
        (_, None) => Some(model.physics()),
        (Model::Paper, Some(value)) => {
            errors.push(FieldError {
                field: Field::Eas,
                problem: Problem::EasNeedsCorrected { value },
            });
            None
        }
        (Model::Corrected, Some(v)) => {
            let (lo, hi) = aircraft.polar.speed_range_eas(1.0);
            let allowed =
                Interval::closed(lo, hi).with(Some(1), format!("m/s EAS for {}", aircraft.id));
            checked(&mut errors, Field::Eas, v, allowed).map(|v| Physics::Energy {
                start_eas_mps: Some(v),
            })
        }
    };
    let speeds = checked_speeds(
        &mut errors,
        (raw.glide_eas_mps, raw.turn_eas_mps),
        &aircraft,
        bank_rad,
    );
    let max_wind_mps = raw.wind.max_speed_mps();
    let limit_mps = MAX_WIND_FRACTION * aircraft.polar.best_glide().v_eas_mps;
    if max_wind_mps >= limit_mps {
        let field = match raw.wind {
            WindInput::Profile { .. } => Field::WindProfile,
            WindInput::Calm | WindInput::Constant(_) => Field::Wind,
        };
        let allowed = Interval {
            hi_open: true,
            ..Interval::closed(0.0, limit_mps / KT_MPS).with(Some(1), "kt")
        };
        errors.push(FieldError {
            field,
            problem: Problem::WindTooStrong {
                speed_mps: max_wind_mps,
                aircraft: aircraft.id.clone(),
                allowed,
            },
        });
    }
    let (
        Some(lat),
        Some(lon),
        Some(alt_m),
        Some(heading_deg),
        Some(delay_s),
        Some(bank_rad),
        Some(roll_rate_rad_s),
        Some(physics),
        true,
    ) = (
        lat,
        lon,
        alt,
        heading,
        delay,
        bank_rad,
        roll_rate_rad_s,
        physics,
        errors.is_empty(),
    )
    else {
        return Err(SituationError(errors));
    };
    let descent = speeds.applied(Descent {
        physics,
        ..model.descent(
            aircraft.polar.clone(),
            raw.wind.wind(),
            TurnModel {
                bank_rad,
                roll_rate_rad_s,
                v_eas_mps: None,
            },
        )
    });
    let turn_eas_mps = descent
        .turn_model
        .speed_eas_mps(&descent.polar)
        .map_err(|_| {
            SituationError(vec![FieldError {
                field: Field::Bank,
                problem: Problem::OutOfRange {
                    value: bank_rad.to_degrees(),
                    allowed: Interval {
                        lo_open: true,
                        ..Interval::closed(0.0, aircraft.max_bank_rad.to_degrees()).with(
                            Some(0),
                            format!("degrees for {}, with a turn speed below V_NE", aircraft.id),
                        )
                    },
                },
            }])
        })?;
    let start = State {
        position: Vec2::ZERO,
        alt_m,
        heading_rad: heading_deg.to_radians().rem_euclid(std::f64::consts::TAU),
        time_s: 0.0,
    };
    let start_eas_mps = descent.start_eas_mps(&start).map_err(|_| {
        SituationError(vec![FieldError {
            field: Field::Heading,
            problem: Problem::NoSpeedToFly { heading_deg },
        }])
    })?;
    let echo = Echo {
        lat_deg: lat,
        lon_deg: lon,
        alt_m,
        heading_deg,
        wind: match raw.wind {
            WindInput::Constant(c) => Some(c),
            WindInput::Calm | WindInput::Profile { .. } => None,
        },
        bank_deg: bank_rad.to_degrees(),
        roll_rate_deg_s: roll_rate_rad_s.map(f64::to_degrees),
        start_eas_mps,
        speeds: SpeedsFlown {
            glide_policy: glide_policy_name(descent.policy),
            glide_eas_mps: speeds.glide_eas_mps,
            turn_eas_mps,
        },
    };
    Ok(Situation {
        aircraft,
        model,
        descent,
        speeds,
        start,
        frame: LocalFrame::new(LatLon::new(lat, lon)),
        delay_s,
        max_wind_mps,
        echo,
    })
}

/// The configured airspeeds `(glide, turn)` (m/s EAS) for `aircraft` — the glide speed
/// defaulting to its profile's `[speeds] glide_eas_mps` — each checked against the polar's
/// range (method §14.16), the turn speed at `bank_rad` (none: unchecked); a failure is pushed
/// onto `errors` naming the field and the range.
fn checked_speeds(
    errors: &mut Vec<FieldError>,
    (glide, turn): (Option<f64>, Option<f64>),
    aircraft: &Aircraft,
    bank_rad: Option<f64>,
) -> Speeds {
    let speeds = Speeds {
        glide_eas_mps: glide.or(aircraft.glide_eas_mps),
        turn_eas_mps: turn,
    };
    let glide = speeds.check_glide(&aircraft.polar);
    let turn = bank_rad.map_or(Ok(()), |bank| speeds.check_turn(&aircraft.polar, bank));
    for e in [glide, turn].into_iter().filter_map(Result::err) {
        errors.push(speed_error(e, &aircraft.id));
    }
    speeds
}

/// A configured airspeed outside the polar's range as the field's error, the range in m/s EAS
/// for `aircraft_id` (at the turn's bank for a turn speed).
pub fn speed_error(e: SpeedsError, aircraft_id: &str) -> FieldError {
    let units = format!("m/s EAS for {aircraft_id}");
    let (field, value, allowed) = match e {
        SpeedsError::Glide { value, lo, hi } => (
            Field::GlideEas,
            value,
            Interval::closed(lo, hi).with(Some(1), units),
        ),
        SpeedsError::Turn {
            value,
            bank_deg,
            lo,
            hi,
        } => (
            Field::TurnEas,
            value,
            Interval::closed(lo, hi).with(Some(1), format!("{units} at {bank_deg:.1}° bank")),
        ),
    };
    FieldError {
        field,
        problem: Problem::OutOfRange { value, allowed },
    }
}

/// The circuit's configured airspeeds `(glide, turn)` (m/s EAS; `reachmap circuit`), validated
/// as [`build`] validates a flight's, the turn speed at the circuit bank `bank_rad`.
pub fn circuit_speeds(
    speeds: (Option<f64>, Option<f64>),
    aircraft: &Aircraft,
    bank_rad: f64,
) -> Result<Speeds, SituationError> {
    let mut errors = Vec::new();
    let checked = checked_speeds(&mut errors, speeds, aircraft, Some(bank_rad));
    if errors.is_empty() {
        Ok(checked)
    } else {
        Err(SituationError(errors))
    }
}

/// The circuit's airspeeds at `bank_rad` for an error message, `" with legs at … and turns at
/// … m/s EAS"` (method §14.16, eq 92); empty when none is configured (the paper's circuit).
pub fn circuit_speeds_note(speeds: &Speeds, polar: &Polar, bank_rad: f64) -> String {
    if *speeds == Speeds::default() {
        return String::new();
    }
    let (glide, turn) = speeds.circuit_eas_mps(polar, bank_rad);
    format!(" with legs at {glide:.1} m/s EAS and turns at {turn:.1} m/s EAS")
}

/// The name a straight-leg policy is echoed by.
pub fn glide_policy_name(policy: SpeedPolicy) -> &'static str {
    match policy {
        SpeedPolicy::Optimal => "speed_to_fly",
        SpeedPolicy::BestGlide => "best_glide",
        SpeedPolicy::Fixed { .. } => "fixed",
    }
}

/// `value` if `allowed` contains it, else `None` with the failure recorded in `errors`.
fn checked(
    errors: &mut Vec<FieldError>,
    field: Field,
    value: f64,
    allowed: Interval,
) -> Option<f64> {
    if allowed.contains(value) {
        Some(value)
    } else {
        errors.push(FieldError {
            field,
            problem: Problem::OutOfRange { value, allowed },
        });
        None
    }
}

/// Accepted roll rates (deg/s).
pub const ROLL_RATE_DEG_S: Interval = Interval {
    lo: 0.0,
    hi: MAX_ROLL_RATE_DEG_S,
    lo_open: true,
    hi_open: false,
    decimals: None,
    suffix: Cow::Borrowed("deg/s"),
};

/// The bank `bank_deg` in radians if it is in (0, the aircraft's maximum]. Compared in radians,
/// the unit the profile's maximum is kept in: a bank typed as the profile's own `max_bank_deg`
/// converts to the very same radians and is accepted exactly, whereas the maximum converted back
/// is not always the number typed (60° → 59.99999999999999°), and a tolerance would accept
/// banks above it.
fn bank_rad(bank_deg: f64, aircraft: &Aircraft) -> Result<f64, FieldError> {
    let rad = bank_deg.to_radians();
    if bank_deg > 0.0 && rad <= aircraft.max_bank_rad {
        return Ok(rad);
    }
    let allowed = Interval {
        lo_open: true,
        ..Interval::closed(0.0, aircraft.max_bank_rad.to_degrees())
            .with(Some(0), format!("degrees for {}", aircraft.id))
    };
    Err(FieldError {
        field: Field::Bank,
        problem: Problem::OutOfRange {
            value: bank_deg,
            allowed,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c182() -> Arc<Aircraft> {
        Arc::new(crate::aircraft::resolve("c182").unwrap())
    }

    /// The paper's East Midlands start (method §12): 1088 m, heading 000, calm.
    fn raw() -> RawSituation {
        RawSituation {
            lat_deg: 52.884909,
            lon_deg: -1.328115,
            alt_m: 1088.0,
            heading_deg: 0.0,
            wind: WindInput::Calm,
            bank_deg: None,
            roll_rate_deg_s: None,
            delay_s: None,
            model: None,
            eas_mps: None,
            glide_eas_mps: None,
            turn_eas_mps: None,
        }
    }

    fn errors(raw: RawSituation) -> Vec<FieldError> {
        build(raw, c182()).unwrap_err().0
    }

    /// `e` is one error, of `field`, that states the allowed range `range`.
    fn assert_only_error(e: &[FieldError], field: Field, range: &str) {
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].field, field);
        let reason = e[0].reason(Notation::Brackets);
        assert!(
            reason.contains(&format!("allowed range {range}")),
            "{reason}"
        );
    }

    #[test]
    fn defaults_are_the_aircraft_s_and_the_corrected_model() {
        let s = build(raw(), c182()).unwrap();
        let a = c182();
        assert_eq!(s.model, Model::Corrected);
        assert_eq!(s.descent.physics, Physics::ENERGY);
        assert_eq!(s.descent.turn_model.bank_rad, a.default_bank_rad);
        assert_eq!(s.descent.turn_model.roll_rate_rad_s, a.roll_rate_rad_s);
        assert_eq!((s.delay_s, s.max_wind_mps), (0.0, 0.0));
        assert_eq!(s.start.alt_m, 1088.0);
        assert_eq!(s.start.position, Vec2::ZERO);
        let o = s.frame.origin();
        assert_eq!((o.lat_deg, o.lon_deg), (52.884909, -1.328115));
        // Still air, corrected model: the start speed is the speed to fly, best glide 46.115 m/s
        // EAS (method §12 row 2).
        assert!((s.echo.start_eas_mps / 46.1150 - 1.0).abs() < 1e-4, "{s:?}");
        assert_eq!(s.echo.bank_deg, a.default_bank_rad.to_degrees());
    }

    #[test]
    fn given_values_are_used() {
        let s = build(
            RawSituation {
                heading_deg: 360.0,
                wind: WindInput::Constant(parse_wind("270/10kt").unwrap()),
                bank_deg: Some(30.0),
                roll_rate_deg_s: Some(15.0),
                delay_s: Some(30.0),
                model: Some(Model::Paper),
                ..raw()
            },
            c182(),
        )
        .unwrap();
        assert_eq!(s.start.heading_rad, 0.0, "360° wraps to 0");
        assert_eq!(s.echo.heading_deg, 360.0, "echoed as given");
        assert_eq!(s.descent.turn_model.bank_rad, 30f64.to_radians());
        assert_eq!(
            s.descent.turn_model.roll_rate_rad_s,
            Some(15f64.to_radians())
        );
        assert_eq!(s.delay_s, 30.0);
        assert_eq!(s.descent.atmosphere, Model::Paper.atmosphere());
        assert_eq!(s.descent.physics, Physics::SmallAngle);
        assert_eq!(s.max_wind_mps, 10.0 * KT_MPS);
        assert_eq!(s.echo.wind.unwrap().from_deg, 270.0);
        let s = build(
            RawSituation {
                eas_mps: Some(50.0),
                ..raw()
            },
            c182(),
        )
        .unwrap();
        assert_eq!(
            s.descent.physics,
            Physics::Energy {
                start_eas_mps: Some(50.0)
            }
        );
        assert_eq!(s.echo.start_eas_mps, 50.0);
    }

    #[test]
    fn each_range_names_its_field_and_the_range() {
        let nan = f64::NAN;
        let cases: Vec<(RawSituation, Field, &str)> = vec![
            (
                RawSituation {
                    lat_deg: 90.5,
                    ..raw()
                },
                Field::Lat,
                "[-90, 90]",
            ),
            (
                RawSituation {
                    lat_deg: nan,
                    ..raw()
                },
                Field::Lat,
                "[-90, 90]",
            ),
            (
                RawSituation {
                    lon_deg: -180.5,
                    ..raw()
                },
                Field::Lon,
                "[-180, 180]",
            ),
            (
                RawSituation {
                    lon_deg: f64::INFINITY,
                    ..raw()
                },
                Field::Lon,
                "[-180, 180]",
            ),
            (
                RawSituation {
                    alt_m: -501.0,
                    ..raw()
                },
                Field::Alt,
                "[-500, 11000]",
            ),
            (
                RawSituation {
                    alt_m: 11_001.0,
                    ..raw()
                },
                Field::Alt,
                "[-500, 11000]",
            ),
            (
                RawSituation {
                    heading_deg: -0.5,
                    ..raw()
                },
                Field::Heading,
                "[0, 360]",
            ),
            (
                RawSituation {
                    heading_deg: 360.5,
                    ..raw()
                },
                Field::Heading,
                "[0, 360]",
            ),
            (
                RawSituation {
                    delay_s: Some(-1.0),
                    ..raw()
                },
                Field::Delay,
                "[0, 600]",
            ),
            (
                RawSituation {
                    delay_s: Some(601.0),
                    ..raw()
                },
                Field::Delay,
                "[0, 600]",
            ),
            (
                RawSituation {
                    bank_deg: Some(0.0),
                    ..raw()
                },
                Field::Bank,
                "(0, 60] degrees for c182",
            ),
            (
                RawSituation {
                    bank_deg: Some(-10.0),
                    ..raw()
                },
                Field::Bank,
                "(0, 60] degrees for c182",
            ),
            (
                RawSituation {
                    bank_deg: Some(60.5),
                    ..raw()
                },
                Field::Bank,
                "(0, 60] degrees for c182",
            ),
            (
                RawSituation {
                    roll_rate_deg_s: Some(0.0),
                    ..raw()
                },
                Field::RollRate,
                "(0, 90] deg/s",
            ),
            (
                RawSituation {
                    roll_rate_deg_s: Some(90.5),
                    ..raw()
                },
                Field::RollRate,
                "(0, 90] deg/s",
            ),
            // The C182's speed range: 1.05 × stall 28.81 = 30.25 to V_NE 90.03 m/s EAS.
            (
                RawSituation {
                    eas_mps: Some(30.0),
                    ..raw()
                },
                Field::Eas,
                "[30.3, 90.0] m/s EAS for c182",
            ),
            (
                RawSituation {
                    eas_mps: Some(91.0),
                    ..raw()
                },
                Field::Eas,
                "[30.3, 90.0] m/s EAS for c182",
            ),
        ];
        for (raw, field, range) in cases {
            assert_only_error(&errors(raw), field, range);
        }
    }

    #[test]
    fn the_wind_limit_is_0_9_of_best_glide_and_names_the_wind_source() {
        // C182 V_io = 46.115 m/s: 0.9 × = 41.50 m/s = 80.7 kt.
        let e = errors(RawSituation {
            wind: WindInput::Constant(parse_wind("270/81kt").unwrap()),
            ..raw()
        });
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].field, Field::Wind);
        assert_eq!(
            e[0].reason(Notation::Brackets),
            "81.0 kt is at or above 0.9 × best-glide speed of c182: allowed [0.0, 80.7) kt"
        );
        assert!(e[0]
            .reason(Notation::Rust)
            .ends_with("allowed 0.0 ..< 80.7 kt"));
        assert!(build(
            RawSituation {
                wind: WindInput::Constant(parse_wind("270/80kt").unwrap()),
                ..raw()
            },
            c182()
        )
        .is_ok());
        let knot = |alt_m, speed_mps| crate::flight::WindKnot {
            alt_m,
            from_rad: 0.0,
            speed_mps,
        };
        let e = errors(RawSituation {
            wind: WindInput::from_knots(&[knot(0.0, 5.0), knot(3000.0, 42.0)]).unwrap(),
            ..raw()
        });
        assert_eq!(e[0].field, Field::WindProfile);
    }

    #[test]
    fn the_bank_limit_accepts_the_profile_s_maximum_as_typed_and_nothing_above() {
        let a = c182();
        // The profile says max_bank_deg = 60; its radians converted back are 59.99999999999999.
        assert!(a.max_bank_rad.to_degrees() < 60.0);
        let bank = |b| {
            build(
                RawSituation {
                    bank_deg: Some(b),
                    ..raw()
                },
                c182(),
            )
        };
        assert_eq!(
            bank(60.0).unwrap().descent.turn_model.bank_rad,
            a.max_bank_rad
        );
        for above in [60.0 + 1e-12, 60.000_001, f64::INFINITY, f64::NAN] {
            assert_eq!(bank(above).unwrap_err().0[0].field, Field::Bank, "{above}");
        }
    }

    #[test]
    fn configured_speeds_are_flown_checked_and_echoed() {
        let s = build(raw(), c182()).unwrap();
        assert_eq!(s.echo.speeds.glide_policy, "speed_to_fly");
        assert_eq!(s.echo.speeds.glide_eas_mps, None);
        // The constant-lift speed at 45°: 46.1150·2^{1/4} = 54.84 m/s (method §5 table).
        assert!((s.echo.speeds.turn_eas_mps - 54.84).abs() < 0.01, "{s:?}");
        let fixed = |glide, turn| {
            build(
                RawSituation {
                    glide_eas_mps: glide,
                    turn_eas_mps: turn,
                    ..raw()
                },
                c182(),
            )
        };
        let s = fixed(Some(52.0), None).unwrap();
        assert_eq!(s.descent.policy, SpeedPolicy::Fixed { v_eas_mps: 52.0 });
        assert_eq!(
            (s.echo.speeds.glide_policy, s.echo.speeds.glide_eas_mps),
            ("fixed", Some(52.0))
        );
        assert!((s.echo.speeds.turn_eas_mps - 52.0 * 2f64.powf(0.25)).abs() < 1e-9);
        assert_eq!(s.echo.start_eas_mps, 52.0, "starts at the glide speed");
        let s = fixed(None, Some(60.0)).unwrap();
        assert_eq!(s.descent.policy, SpeedPolicy::Optimal);
        assert_eq!(s.echo.speeds.turn_eas_mps, 60.0);
        // Below 1.05 × stall, above V_NE; a turn speed below the stall speed grown by √n at 45°
        // (30.25·2^{1/4} = 35.97 m/s), although above the wings-level one.
        let cases = [
            (
                Some(30.0),
                None,
                Field::GlideEas,
                "[30.3, 90.0] m/s EAS for c182",
            ),
            (
                Some(91.0),
                None,
                Field::GlideEas,
                "[30.3, 90.0] m/s EAS for c182",
            ),
            (
                Some(f64::NAN),
                None,
                Field::GlideEas,
                "[30.3, 90.0] m/s EAS for c182",
            ),
            (
                None,
                Some(35.0),
                Field::TurnEas,
                "[36.0, 90.0] m/s EAS for c182 at 45.0° bank",
            ),
            (
                Some(50.0),
                Some(95.0),
                Field::TurnEas,
                "[36.0, 90.0] m/s EAS for c182 at 45.0° bank",
            ),
        ];
        for (glide, turn, field, range) in cases {
            assert_only_error(&fixed(glide, turn).unwrap_err().0, field, range);
        }
    }

    #[test]
    fn a_start_airspeed_needs_the_corrected_model() {
        let e = errors(RawSituation {
            eas_mps: Some(50.0),
            model: Some(Model::Paper),
            ..raw()
        });
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].field, Field::Eas);
        assert!(e[0].reason(Notation::Rust).contains("corrected model"));
    }

    #[test]
    fn every_bad_field_is_listed_in_field_order() {
        let e = errors(RawSituation {
            lat_deg: 91.0,
            alt_m: f64::NAN,
            bank_deg: Some(80.0),
            eas_mps: Some(5.0),
            ..raw()
        });
        let fields: Vec<Field> = e.iter().map(|e| e.field).collect();
        assert_eq!(fields, [Field::Lat, Field::Alt, Field::Bank, Field::Eas]);
        let all = SituationError(e).to_string();
        assert!(
            all.starts_with("lat_deg: 91 is outside the allowed range [-90, 90]; alt_m: NaN"),
            "{all}"
        );
    }

    #[test]
    fn a_quantity_is_given_in_one_unit_and_converted() {
        let (m, ft) = ("alt_m", "alt_ft");
        assert_eq!(
            one_unit((m, Some(1088.0)), (ft, None), FT_M),
            Ok(Some(1088.0))
        );
        // 3570 ft × 0.3048 m/ft = 1088.136 m.
        let v = one_unit((m, None), (ft, Some(3570.0)), FT_M)
            .unwrap()
            .unwrap();
        assert!((v - 1088.136).abs() < 1e-9, "{v}");
        // 100 kt × 1852/3600 = 51.444… m/s.
        let v = one_unit(
            ("glide_eas_mps", None),
            ("glide_eas_kt", Some(100.0)),
            KT_MPS,
        );
        assert!((v.unwrap().unwrap() - 51.444_444).abs() < 1e-6);
        assert_eq!(one_unit((m, None), (ft, None), FT_M), Ok(None));
        let both = one_unit((m, Some(1.0)), (ft, Some(3.0)), FT_M).unwrap_err();
        assert_eq!(both.to_string(), "give one of alt_m and alt_ft, not both");
    }

    #[test]
    fn intervals_in_both_notations() {
        let i = Interval::closed(-500.0, 11_000.0);
        assert_eq!(i.show(Notation::Brackets), "[-500, 11000]");
        assert_eq!(i.show(Notation::Rust), "-500 ..= 11000");
        assert_eq!(ROLL_RATE_DEG_S.show(Notation::Rust), "(0, 90] deg/s");
        assert!(i.contains(-500.0) && i.contains(11_000.0) && !i.contains(f64::NAN));
        assert!(!ROLL_RATE_DEG_S.contains(0.0) && ROLL_RATE_DEG_S.contains(90.0));
    }
}
