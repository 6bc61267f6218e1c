//! The flags every flight subcommand shares (aircraft, position, wind, turn model, model choice)
//! and their validation into a [`Flight`]: a loaded aircraft, a [`Descent`], the start state and
//! the local frame around the aircraft. Every bad value is a [`CliError::Usage`] naming the flag
//! and the allowed range.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::wind_arg::{parse_wind, read_wind_profile};
use super::CliError;
use crate::aircraft::{self, Aircraft};
use crate::flight::aero::atmosphere::Atmosphere;
use crate::flight::aero::physics::Physics;
use crate::flight::aero::speed_to_fly::{SpeedPolicy, MAX_WIND_FRACTION};
use crate::flight::aero::wind::Wind;
use crate::flight::manoeuvre::descent::{Descent, State};
use crate::flight::manoeuvre::turn::TurnModel;
use crate::flight::numeric::units::KT_MPS;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};

/// Lowest accepted aircraft/floor altitude (m AMSL).
const MIN_ALT_M: f64 = -500.0;
/// Highest accepted aircraft altitude (m AMSL): the ISA troposphere of method §1.
const MAX_ALT_M: f64 = 11_000.0;
/// Longest accepted reaction delay (s).
const MAX_DELAY_S: f64 = 600.0;
/// Fastest accepted roll rate (deg/s).
const MAX_ROLL_RATE_DEG_S: f64 = 90.0;
/// Which formulation to fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// ISA density (TAS), speed to fly in wind and the energy-consistent glide (method §1, §4,
    /// §9a, §14).
    Corrected,
    /// The paper's EAS-only formulation: σ ≡ 1 and best-glide speed on straight legs (method §6,
    /// eq 34).
    Paper,
}

/// The aircraft and how it flies.
#[derive(Debug, Clone, Args)]
pub struct AircraftArgs {
    /// Aircraft profile: a shipped id (e.g. c182) or a path to a profile .toml.
    #[arg(long)]
    pub aircraft: String,
    /// corrected (ISA + speed to fly) or paper (σ ≡ 1, best glide).
    #[arg(long, value_enum, default_value_t = Model::Corrected)]
    pub model: Model,
}

/// Position, heading, wind and turn flags.
#[derive(Debug, Clone, Args)]
pub struct FlightArgs {
    /// The aircraft and model.
    #[command(flatten)]
    pub aircraft: AircraftArgs,
    /// Aircraft latitude (degrees north, −90 to 90).
    #[arg(long, allow_hyphen_values = true)]
    pub lat: f64,
    /// Aircraft longitude (degrees east, −180 to 180).
    #[arg(long, allow_hyphen_values = true)]
    pub lon: f64,
    /// Aircraft altitude (m AMSL).
    #[arg(long, allow_hyphen_values = true)]
    pub alt: f64,
    /// Aircraft heading (degrees true, 0 to 360).
    #[arg(long, allow_hyphen_values = true)]
    pub heading: f64,
    /// Constant wind: FROM/SPEED with kt or mps, e.g. 270/10kt.
    #[arg(long, conflicts_with = "wind_profile", allow_hyphen_values = true)]
    pub wind: Option<String>,
    /// Wind profile CSV with columns alt_m,from_deg,speed_mps.
    #[arg(long)]
    pub wind_profile: Option<PathBuf>,
    /// Bank of the turns (degrees; default: the profile's, 45 for most).
    #[arg(long, allow_hyphen_values = true)]
    pub bank: Option<f64>,
    /// Roll rate (deg/s); absent = instant bank.
    #[arg(long, allow_hyphen_values = true)]
    pub roll_rate: Option<f64>,
    /// Seconds flown straight ahead before the turn (reaction delay): at the present airspeed
    /// (corrected model), at best glide (paper model).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub delay_s: f64,
    /// Present airspeed (EAS, m/s; corrected model only): the speed changes to the turn and
    /// glide speeds cost or return height. Default: the speed to fly on the present heading.
    #[arg(long, allow_hyphen_values = true)]
    pub eas_mps: Option<f64>,
}

/// A validated flight situation.
#[derive(Debug, Clone)]
pub struct Flight {
    /// The aircraft profile.
    pub aircraft: Aircraft,
    /// How it descends.
    pub descent: Descent,
    /// The start state (at the origin of `frame`).
    pub start: State,
    /// Local east/north frame centred on the aircraft.
    pub frame: LocalFrame,
    /// Reaction delay (s).
    pub delay_s: f64,
}

/// Check that `value` is finite and within `[lo, hi]`, naming `flag` otherwise.
pub fn in_range(flag: &str, value: f64, lo: f64, hi: f64) -> Result<f64, CliError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(CliError::usage(format!(
            "{flag} {value} is outside the allowed range [{lo}, {hi}]"
        )))
    }
}

impl AircraftArgs {
    /// Load the aircraft (unknown name → usage error listing the available ones).
    pub fn load(&self) -> Result<Aircraft, CliError> {
        aircraft::resolve(&self.aircraft).map_err(|e| CliError::usage(format!("--aircraft: {e}")))
    }

    /// The atmosphere and speed policy of the chosen model.
    pub fn model(&self) -> (Atmosphere, SpeedPolicy) {
        match self.model {
            Model::Corrected => (Atmosphere::Isa, SpeedPolicy::Optimal),
            Model::Paper => (Atmosphere::SeaLevel, SpeedPolicy::BestGlide),
        }
    }
}

impl FlightArgs {
    /// Validate every flag and build the flight situation.
    pub fn validate(&self) -> Result<Flight, CliError> {
        let lat = in_range("--lat", self.lat, -90.0, 90.0)?;
        let lon = in_range("--lon", self.lon, -180.0, 180.0)?;
        let alt = in_range("--alt", self.alt, MIN_ALT_M, MAX_ALT_M)?;
        let heading = in_range("--heading", self.heading, 0.0, 360.0)?;
        let delay_s = in_range("--delay-s", self.delay_s, 0.0, MAX_DELAY_S)?;
        let aircraft = self.aircraft.load()?;
        let max_bank_deg = aircraft.max_bank_rad.to_degrees();
        let bank_rad = match self.bank {
            Some(b) => {
                if !(b.is_finite() && b > 0.0 && b <= max_bank_deg) {
                    return Err(CliError::usage(format!(
                        "--bank {b} is outside the allowed range (0, {max_bank_deg:.0}] degrees for {}",
                        aircraft.id
                    )));
                }
                b.to_radians()
            }
            None => aircraft.default_bank_rad,
        };
        let roll_rate_rad_s = match self.roll_rate {
            Some(r) => {
                if !(r.is_finite() && r > 0.0 && r <= MAX_ROLL_RATE_DEG_S) {
                    return Err(CliError::usage(format!(
                        "--roll-rate {r} is outside the allowed range (0, {MAX_ROLL_RATE_DEG_S}] deg/s"
                    )));
                }
                Some(r.to_radians())
            }
            None => aircraft.roll_rate_rad_s,
        };
        let wind = self.wind(&aircraft)?;
        let (atmosphere, policy) = self.aircraft.model();
        let physics = match (self.aircraft.model, self.eas_mps) {
            (Model::Paper, Some(_)) => {
                return Err(CliError::usage(
                    "--eas-mps needs --model corrected (the paper model has no energy ledger)",
                ))
            }
            (Model::Paper, None) => Physics::SmallAngle,
            (Model::Corrected, eas) => {
                let (lo, hi) = aircraft.polar.speed_range_eas(1.0);
                Physics::Energy {
                    start_eas_mps: eas.map(|v| in_range("--eas-mps", v, lo, hi)).transpose()?,
                }
            }
        };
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
        Ok(Flight {
            aircraft,
            descent,
            start: State {
                position: Vec2::ZERO,
                alt_m: alt,
                heading_rad: heading.to_radians().rem_euclid(std::f64::consts::TAU),
                time_s: 0.0,
            },
            frame: LocalFrame::new(LatLon::new(lat, lon)),
            delay_s,
        })
    }

    /// The wind, refused at or above 0.9 of the best-glide speed (method §4) at sea level,
    /// the slowest true airspeed anywhere above it.
    fn wind(&self, aircraft: &Aircraft) -> Result<Wind, CliError> {
        let limit_mps = MAX_WIND_FRACTION * aircraft.polar.best_glide().v_eas_mps;
        let check = |flag: &str, speed_mps: f64| -> Result<(), CliError> {
            if speed_mps >= limit_mps {
                return Err(CliError::usage(format!(
                    "{flag}: wind speed {:.1} kt is at or above 0.9 × best-glide speed of {}: allowed [0, {:.1}) kt",
                    speed_mps / KT_MPS,
                    aircraft.id,
                    limit_mps / KT_MPS
                )));
            }
            Ok(())
        };
        if let Some(w) = &self.wind {
            let (from_rad, speed_mps) = parse_wind(w)?;
            check("--wind", speed_mps)?;
            return Ok(Wind::Constant(crate::flight::aero::wind::from_met(
                from_rad, speed_mps,
            )));
        }
        if let Some(path) = &self.wind_profile {
            let (profile, max_mps) = read_wind_profile(path)?;
            check("--wind-profile", max_mps)?;
            return Ok(Wind::Profile(profile));
        }
        Ok(Wind::Calm)
    }
}
