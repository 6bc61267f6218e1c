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
use crate::situation::wind::WindInput;
use crate::situation::{self, Field, Model, Notation, RawSituation, Situation, SituationError};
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
    /// Fly every straight leg at this EAS (m/s), e.g. an autopilot's glide airspeed. Default:
    /// the profile's [speeds] glide_eas_mps, else the speed to fly.
    #[arg(long, allow_hyphen_values = true)]
    pub glide_eas_mps: Option<f64>,
    /// Fly every turn at this EAS (m/s). Default: the glide speed × √(sec bank) (constant lift).
    #[arg(long, allow_hyphen_values = true)]
    pub turn_eas_mps: Option<f64>,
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

/// The flag of a situation field.
fn flag(field: Field) -> &'static str {
    match field {
        Field::Lat => "--lat",
        Field::Lon => "--lon",
        Field::Alt => "--alt",
        Field::Heading => "--heading",
        Field::Delay => "--delay-s",
        Field::Bank => "--bank",
        Field::RollRate => "--roll-rate",
        Field::Wind => "--wind",
        Field::WindProfile => "--wind-profile",
        Field::Eas => "--eas-mps",
        Field::GlideEas => "--glide-eas-mps",
        Field::TurnEas => "--turn-eas-mps",
    }
}

impl From<SituationError> for CliError {
    /// The first failed field, named by its flag (one line, as every usage error).
    fn from(e: SituationError) -> Self {
        match e.0.first() {
            Some(f) => CliError::usage(format!(
                "{} {}",
                flag(f.field),
                f.reason(Notation::Brackets)
            )),
            None => CliError::usage(e.to_string()),
        }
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
        let raw = RawSituation {
            lat_deg: self.lat,
            lon_deg: self.lon,
            alt_m: self.alt,
            heading_deg: self.heading,
            wind,
            bank_deg: self.bank,
            roll_rate_deg_s: self.roll_rate,
            delay_s: Some(self.delay_s),
            model: Some(self.aircraft.model),
            eas_mps: self.eas_mps,
            glide_eas_mps: self.glide_eas_mps,
            turn_eas_mps: self.turn_eas_mps,
        };
        Ok(situation::build(raw, aircraft)?)
    }
}

/// The speeds an answer was computed for, echoed in every flight answer: how straight legs are
/// flown (`speed_to_fly`, `best_glide` or `fixed` at `glide_eas_mps`) and the turns' EAS.
pub fn speeds_json(flight: &Situation) -> Value {
    let e = &flight.echo;
    let mut v = json!({
        "glide_policy": e.glide_policy,
        "turn_eas_mps": e.turn_eas_mps,
    });
    if let (Some(g), Some(map)) = (e.glide_eas_mps, v.as_object_mut()) {
        map.insert("glide_eas_mps".into(), json!(g));
    }
    v
}
