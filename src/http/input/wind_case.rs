//! A wind case as the API reads and writes it: a named wind profile (method §8 knots: altitude
//! AMSL, meteorological from-direction, speed), its checks, and its stored record.

use crate::catalogue::wind_case_store::{KnotRecord, WindCaseRecord};
use crate::flight::WindKnot;
use crate::http::error::{ApiError, InvalidParam};
use crate::http::glide_tables::WindKey;
use crate::situation::wind::WindInput;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Most knots one wind case may have.
pub const MAX_KNOTS: usize = 64;
/// Longest description, bytes.
pub const MAX_DESCRIPTION_BYTES: usize = 1024;
/// Most wind cases stored (besides the built-in `calm`): each costs a glide table per aircraft.
pub const MAX_WIND_CASES: usize = 256;

/// One knot of a wind profile (method §8): the wind at one altitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindKnotDto {
    /// Altitude AMSL, metres (−500 ..= 15 000; strictly ascending within a case).
    pub alt_m: f64,
    /// Direction the wind blows FROM, degrees clockwise from true north (0 ..= 360).
    pub from_deg: f64,
    /// Wind speed, m/s (0 ..= 100).
    pub speed_mps: f64,
}

/// A named wind profile; between knots the wind components are interpolated linearly in
/// altitude, outside them the nearest knot holds (method §8). No knots = calm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct WindCase {
    /// Identifier: 1–64 of `a-z 0-9 _ -`, starting with a letter or digit.
    pub id: String,
    /// Free-text description (source of the forecast, time of validity, ...; at most 1024 bytes).
    #[serde(default)]
    pub description: String,
    /// Knots, ascending in altitude (at most 64).
    #[serde(default)]
    pub knots: Vec<WindKnotDto>,
}

impl From<&WindCase> for WindCaseRecord {
    fn from(c: &WindCase) -> Self {
        WindCaseRecord {
            id: c.id.clone(),
            description: c.description.clone(),
            knots: c
                .knots
                .iter()
                .map(|k| KnotRecord {
                    alt_m: k.alt_m,
                    from_deg: k.from_deg,
                    speed_mps: k.speed_mps,
                })
                .collect(),
        }
    }
}

impl From<WindCaseRecord> for WindCase {
    fn from(r: WindCaseRecord) -> Self {
        WindCase {
            id: r.id,
            description: r.description,
            knots: r
                .knots
                .into_iter()
                .map(|k| WindKnotDto {
                    alt_m: k.alt_m,
                    from_deg: k.from_deg,
                    speed_mps: k.speed_mps,
                })
                .collect(),
        }
    }
}

/// Id of the built-in still-air wind case.
pub const CALM: &str = "calm";

impl WindCase {
    /// The built-in still-air case.
    pub fn calm() -> Self {
        WindCase {
            id: CALM.to_string(),
            description: "still air at every altitude".to_string(),
            knots: Vec::new(),
        }
    }

    /// The wind of this case (calm without knots); `None` if its knots do not make a valid
    /// profile.
    pub fn wind(&self) -> Option<WindInput> {
        if self.knots.is_empty() {
            return Some(WindInput::Calm);
        }
        let knots: Vec<WindKnot> = self
            .knots
            .iter()
            .map(|k| WindKnot {
                alt_m: k.alt_m,
                from_rad: k.from_deg.to_radians(),
                speed_mps: k.speed_mps,
            })
            .collect();
        WindInput::from_knots(&knots).ok()
    }

    /// What this case's glide tables are keyed by: its knots.
    pub fn wind_key(&self) -> WindKey {
        WindKey::of_knots(
            self.knots
                .iter()
                .map(|k| (k.alt_m, k.from_deg, k.speed_mps)),
        )
    }

    /// Every field checked; the list names each offending field and its allowed range.
    pub fn validate(&self) -> Result<(), ApiError> {
        let mut bad = Vec::new();
        let id_ok = !self.id.is_empty()
            && self.id.len() <= 64
            && self
                .id
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-')
            && self
                .id
                .bytes()
                .next()
                .is_some_and(|b| b.is_ascii_alphanumeric());
        if !id_ok {
            bad.push(InvalidParam::new(
                "id",
                "1-64 characters of a-z, 0-9, _ and -, starting with a letter or digit",
            ));
        }
        if self.description.len() > MAX_DESCRIPTION_BYTES {
            bad.push(InvalidParam::new(
                "description",
                format!(
                    "{} bytes; allowed at most {MAX_DESCRIPTION_BYTES}",
                    self.description.len()
                ),
            ));
        }
        if self.knots.len() > MAX_KNOTS {
            bad.push(InvalidParam::new(
                "knots",
                format!("{} knots; allowed 0 ..= {MAX_KNOTS}", self.knots.len()),
            ));
        }
        let mut prev_alt = f64::NEG_INFINITY;
        for (i, k) in self.knots.iter().enumerate() {
            let mut check = |field: &str, v: f64, lo: f64, hi: f64| {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    bad.push(InvalidParam::new(
                        format!("knots/{i}/{field}"),
                        format!("{v} is not a finite number in {lo} ..= {hi}"),
                    ));
                }
            };
            check("alt_m", k.alt_m, -500.0, 15_000.0);
            check("from_deg", k.from_deg, 0.0, 360.0);
            check("speed_mps", k.speed_mps, 0.0, 100.0);
            if k.alt_m <= prev_alt {
                bad.push(InvalidParam::new(
                    format!("knots/{i}/alt_m"),
                    "knot altitudes must be strictly ascending",
                ));
            }
            prev_alt = k.alt_m;
        }
        if bad.is_empty() {
            Ok(())
        } else {
            Err(ApiError::Unprocessable(bad))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knot(alt_m: f64, from_deg: f64, speed_mps: f64) -> WindKnotDto {
        WindKnotDto {
            alt_m,
            from_deg,
            speed_mps,
        }
    }

    #[test]
    fn validation_names_each_bad_field() {
        let c = WindCase {
            id: "Bad Id".into(),
            description: String::new(),
            knots: vec![knot(0.0, 270.0, 5.0), knot(0.0, 400.0, f64::NAN)],
        };
        let ApiError::Unprocessable(p) = c.validate().unwrap_err() else {
            panic!()
        };
        let names: Vec<_> = p.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "id",
                "knots/1/from_deg",
                "knots/1/speed_mps",
                "knots/1/alt_m"
            ]
        );
    }

    #[test]
    fn calm_is_valid() {
        WindCase::calm().validate().unwrap();
    }
}
