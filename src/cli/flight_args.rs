//! The flags every flight subcommand shares (aircraft, position, wind, turn model, model choice,
//! configured speeds),
//! mapped onto a [`RawSituation`] and validated by [`situation::build`] into a [`Situation`].
//! Every bad value is a [`CliError::Usage`] naming the flag and the allowed range.

use std::path::PathBuf;
use std::sync::Arc;

use clap::Args;

use super::wind_arg::{constant_wind, read_wind_profile};
use super::CliError;
use crate::aircraft::{self, Aircraft};
use crate::flight::numeric::units::KT_MPS;
use crate::flight::Speeds;
use crate::situation::wind::WindInput;
use crate::situation::{
    self, BothUnits, Field, FieldError, Model, Notation, RawSituation, Situation, FT_M,
};
use serde_json::{json, Value};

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
    /// Aircraft altitude (m AMSL; or --alt-ft).
    #[arg(long, allow_hyphen_values = true, required_unless_present = "alt_ft")]
    pub alt: Option<f64>,
    /// Aircraft altitude in feet AMSL (instead of --alt).
    #[arg(long, allow_hyphen_values = true)]
    pub alt_ft: Option<f64>,
    /// Aircraft heading (degrees true, 0 to 360).
    #[arg(long, allow_hyphen_values = true)]
    pub heading: f64,
    /// Constant wind: FROM/SPEED with kt or mps, e.g. 270/10kt.
    #[arg(long, conflicts_with = "wind_profile", allow_hyphen_values = true)]
    pub wind: Option<String>,
    /// Wind profile: a CSV file with columns alt_m,from_deg,speed_mps, or the knots written out
    /// ALT:FROM/SPEED,... (ALT m AMSL), e.g. 0:270/10kt,1500:290/25kt.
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
    /// The configured glide and turn speeds.
    #[command(flatten)]
    pub speeds: SpeedArgs,
    /// --eas-mps in knots.
    #[arg(long, allow_hyphen_values = true)]
    pub eas_kt: Option<f64>,
}

/// The configured airspeeds, for the flight subcommands and `circuit` alike.
#[derive(Debug, Clone, Args)]
pub struct SpeedArgs {
    /// Fly every straight leg at this EAS (m/s), e.g. an autopilot's glide airspeed. Default:
    /// the profile's [speeds] glide_eas_mps, else the speed to fly.
    #[arg(long, allow_hyphen_values = true)]
    pub glide_eas_mps: Option<f64>,
    /// Fly every turn at this EAS (m/s). Default: the glide speed × √(sec bank) (constant lift).
    #[arg(long, allow_hyphen_values = true)]
    pub turn_eas_mps: Option<f64>,
    /// --glide-eas-mps in knots.
    #[arg(long, allow_hyphen_values = true)]
    pub glide_eas_kt: Option<f64>,
    /// --turn-eas-mps in knots.
    #[arg(long, allow_hyphen_values = true)]
    pub turn_eas_kt: Option<f64>,
}

impl SpeedArgs {
    /// The glide and turn speeds in m/s EAS (each given in at most one unit).
    pub fn mps(&self) -> Result<(Option<f64>, Option<f64>), CliError> {
        let mps = |si, si_v, kt, kt_v| situation::one_unit((si, si_v), (kt, kt_v), KT_MPS);
        Ok((
            mps(
                "--glide-eas-mps",
                self.glide_eas_mps,
                "--glide-eas-kt",
                self.glide_eas_kt,
            )?,
            mps(
                "--turn-eas-mps",
                self.turn_eas_mps,
                "--turn-eas-kt",
                self.turn_eas_kt,
            )?,
        ))
    }

    /// The speeds as `aircraft` flies them, checked by [`situation::circuit_speeds`] with the
    /// turn speed at `bank_rad`: a usage error naming the flag and the range.
    pub fn checked(&self, aircraft: &Aircraft, bank_rad: f64) -> Result<Speeds, CliError> {
        situation::circuit_speeds(self.mps()?, aircraft, bank_rad).map_err(|e| match e.0.first() {
            Some(f) => field_error(f, self.in_knots(f.field)),
            None => CliError::usage(e.to_string()),
        })
    }

    /// Whether `field`, a speed, was given in knots (for naming the flag of its error).
    pub fn in_knots(&self, field: Field) -> bool {
        match field {
            Field::GlideEas => self.glide_eas_kt.is_some(),
            Field::TurnEas => self.turn_eas_kt.is_some(),
            _ => false,
        }
    }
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
}

/// The flag of a situation field: the SI one, or (`other_unit`) the one in feet or knots the
/// caller gave instead.
fn flag(field: Field, other_unit: bool) -> &'static str {
    match (field, other_unit) {
        (Field::Lat, _) => "--lat",
        (Field::Lon, _) => "--lon",
        (Field::Alt, false) => "--alt",
        (Field::Alt, true) => "--alt-ft",
        (Field::Heading, _) => "--heading",
        (Field::Delay, _) => "--delay-s",
        (Field::Bank, _) => "--bank",
        (Field::RollRate, _) => "--roll-rate",
        (Field::Wind, _) => "--wind",
        (Field::WindProfile, _) => "--wind-profile",
        (Field::Eas, false) => "--eas-mps",
        (Field::Eas, true) => "--eas-kt",
        (Field::GlideEas, false) => "--glide-eas-mps",
        (Field::GlideEas, true) => "--glide-eas-kt",
        (Field::TurnEas, false) => "--turn-eas-mps",
        (Field::TurnEas, true) => "--turn-eas-kt",
    }
}

/// A field's error as the one-line usage error naming its flag (`other_unit`: the flag in feet
/// or knots).
pub fn field_error(f: &FieldError, other_unit: bool) -> CliError {
    CliError::usage(format!(
        "{} {}",
        flag(f.field, other_unit),
        f.reason(Notation::Brackets)
    ))
}

impl From<BothUnits> for CliError {
    fn from(e: BothUnits) -> Self {
        CliError::usage(e.to_string())
    }
}

impl FlightArgs {
    /// Validate every flag and build the flight situation.
    pub fn validate(&self) -> Result<Situation, CliError> {
        let aircraft = Arc::new(self.aircraft.load()?);
        let wind = match (&self.wind, &self.wind_profile) {
            (Some(text), _) => WindInput::Constant(constant_wind(text)?),
            (None, Some(path)) => read_wind_profile(path)?,
            (None, None) => WindInput::Calm,
        };
        let (glide_eas_mps, turn_eas_mps) = self.speeds.mps()?;
        let alt_m = situation::one_unit(("--alt", self.alt), ("--alt-ft", self.alt_ft), FT_M)?
            .ok_or_else(|| CliError::usage("--alt (m AMSL) or --alt-ft is required"))?;
        let raw = RawSituation {
            lat_deg: self.lat,
            lon_deg: self.lon,
            alt_m,
            heading_deg: self.heading,
            wind,
            bank_deg: self.bank,
            roll_rate_deg_s: self.roll_rate,
            delay_s: Some(self.delay_s),
            model: Some(self.aircraft.model),
            eas_mps: situation::one_unit(
                ("--eas-mps", self.eas_mps),
                ("--eas-kt", self.eas_kt),
                KT_MPS,
            )?,
            glide_eas_mps,
            turn_eas_mps,
        };
        // The first failed field, named by the flag given (one line, as every usage error).
        situation::build(raw, aircraft).map_err(|e| match e.0.first() {
            Some(f) => {
                let other_unit = match f.field {
                    Field::Alt => self.alt_ft.is_some(),
                    Field::Eas => self.eas_kt.is_some(),
                    field => self.speeds.in_knots(field),
                };
                field_error(f, other_unit)
            }
            None => CliError::usage(e.to_string()),
        })
    }
}

/// The speeds an answer was computed for, echoed in every flight answer: how straight legs are
/// flown (`speed_to_fly`, `best_glide` or `fixed` at `glide_eas_mps`) and the turns' EAS.
pub fn speeds_json(flight: &Situation) -> Value {
    json!(flight.echo.speeds)
}
