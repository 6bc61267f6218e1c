//! Which formulation a flight is computed in, and the physics settings each one means: the one
//! place that spells out "corrected" and "paper" for the CLI, HTTP, the glide tables and tiles.

use std::fmt;
use std::str::FromStr;

use crate::aircraft::Aircraft;
use crate::flight::manoeuvre::descent::Descent;
use crate::flight::{Atmosphere, Physics, Polar, SpeedPolicy, Speeds, TurnModel, Wind};

/// The formulation to fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, clap::ValueEnum)]
pub enum Model {
    /// ISA density (TAS), speed to fly in wind and the energy-consistent glide (method §1, §4,
    /// §9a, §14).
    #[default]
    Corrected,
    /// The paper's EAS-only formulation: σ ≡ 1 and best-glide speed on straight legs (method §6,
    /// eq 34).
    Paper,
}

/// A model name that is neither `corrected` nor `paper`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not one of corrected, paper")]
pub struct UnknownModel(pub String);

impl Model {
    /// Every model's name, the default first.
    pub const NAMES: &'static [&'static str] = &[Model::Corrected.name(), Model::Paper.name()];

    /// The model's name as the CLI and HTTP spell it (`corrected`, `paper`).
    pub const fn name(self) -> &'static str {
        match self {
            Model::Corrected => "corrected",
            Model::Paper => "paper",
        }
    }

    /// ISA (corrected) or σ ≡ 1 (paper).
    pub fn atmosphere(self) -> Atmosphere {
        match self {
            Model::Corrected => Atmosphere::Isa,
            Model::Paper => Atmosphere::SeaLevel,
        }
    }

    /// Speed to fly (corrected) or best glide whatever the wind (paper).
    pub fn speed_policy(self) -> SpeedPolicy {
        match self {
            Model::Corrected => SpeedPolicy::Optimal,
            Model::Paper => SpeedPolicy::BestGlide,
        }
    }

    /// The energy-consistent physics starting at the speed to fly (corrected) or the small-angle
    /// point mass (paper).
    pub fn physics(self) -> Physics {
        match self {
            Model::Corrected => Physics::ENERGY,
            Model::Paper => Physics::SmallAngle,
        }
    }

    /// The descent of `polar` in `wind` with `turn_model` under this model's settings.
    pub fn descent(self, polar: Polar, wind: Wind, turn_model: TurnModel) -> Descent {
        Descent {
            polar,
            wind,
            turn_model,
            atmosphere: self.atmosphere(),
            policy: self.speed_policy(),
            physics: self.physics(),
        }
    }
}

impl Model {
    /// The descent of `aircraft`'s glide tables and maps in `wind` under this model, straight
    /// legs at `glide_eas_mps` when given (else the model's policy): the profile's own bank and
    /// roll rate, turning at the constant-lift speed of the glide speed (method §14.16). One
    /// function, so that a table key (aircraft, wind case, model, glide speed) always means the
    /// same descent.
    pub fn table_descent(
        self,
        aircraft: &Aircraft,
        wind: Wind,
        glide_eas_mps: Option<f64>,
    ) -> Descent {
        Speeds {
            glide_eas_mps,
            turn_eas_mps: None,
        }
        .applied(self.descent(aircraft.polar.clone(), wind, aircraft.turn_model()))
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Model {
    type Err = UnknownModel;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "corrected" => Ok(Model::Corrected),
            "paper" => Ok(Model::Paper),
            other => Err(UnknownModel(other.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn names_round_trip_and_match_clap() {
        for m in Model::value_variants() {
            assert_eq!(m.name().parse::<Model>(), Ok(*m));
            let clap_name = m.to_possible_value().unwrap();
            assert_eq!(clap_name.get_name(), m.name());
        }
        assert_eq!(
            "Paper".parse::<Model>().unwrap_err().to_string(),
            "`Paper` is not one of corrected, paper"
        );
    }

    #[test]
    fn settings_of_each_model() {
        assert_eq!(
            (
                Model::Corrected.atmosphere(),
                Model::Corrected.speed_policy(),
                Model::Corrected.physics()
            ),
            (Atmosphere::Isa, SpeedPolicy::Optimal, Physics::ENERGY)
        );
        assert_eq!(
            (
                Model::Paper.atmosphere(),
                Model::Paper.speed_policy(),
                Model::Paper.physics()
            ),
            (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                Physics::SmallAngle
            )
        );
        assert_eq!(Model::default(), Model::Corrected);
    }
}
