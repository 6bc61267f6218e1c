//! The one wind parser: a constant wind `FROM/SPEED{kt|mps}` (the CLI's `--wind`, HTTP's `wind=`),
//! a wind profile written out `ALT:FROM/SPEED,...` (the CLI's `--wind-profile`, HTTP's
//! `wind_profile=`) and a wind profile from its knots (the CLI's `--wind-profile` file, HTTP's wind
//! cases; method §8), each with its strongest speed for the wind limit of [`super::build`].

use crate::flight::numeric::units::KT_MPS;
use crate::flight::{from_met, Wind, WindError, WindKnot, WindProfile};

/// A constant wind as given: meteorological from-direction and speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantWind {
    /// Direction the wind blows from, degrees true, in [0, 360].
    pub from_deg: f64,
    /// Speed, m/s, ≥ 0.
    pub speed_mps: f64,
}

impl ConstantWind {
    /// The flight core's wind vector.
    pub fn wind(self) -> Wind {
        Wind::Constant(from_met(self.from_deg.to_radians(), self.speed_mps))
    }
}

/// A wind text that is not `FROM/SPEED{kt|mps}`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not FROM/SPEED with FROM in [0, 360] degrees and SPEED ≥ 0 followed by kt or mps, e.g. 270/10kt")]
pub struct BadWind(pub String);

/// Parse `FROM/SPEEDkt` or `FROM/SPEEDmps` (FROM in degrees true, [0, 360]; SPEED finite, ≥ 0).
pub fn parse_wind(text: &str) -> Result<ConstantWind, BadWind> {
    let bad = || BadWind(text.to_string());
    let (from, speed) = text.split_once('/').ok_or_else(bad)?;
    let from_deg: f64 = from.trim().parse().map_err(|_| bad())?;
    let speed = speed.trim();
    let (number, per_unit) = if let Some(n) = speed.strip_suffix("kt") {
        (n, KT_MPS)
    } else if let Some(n) = speed.strip_suffix("mps") {
        (n, 1.0)
    } else {
        return Err(bad());
    };
    let value: f64 = number.trim().parse().map_err(|_| bad())?;
    if !(from_deg.is_finite()
        && (0.0..=360.0).contains(&from_deg)
        && value.is_finite()
        && value >= 0.0)
    {
        return Err(bad());
    }
    Ok(ConstantWind {
        from_deg,
        speed_mps: value * per_unit,
    })
}

/// Most knots of a profile written out (as of a wind case).
pub const MAX_PROFILE_KNOTS: usize = 64;

/// A wind-profile text that is not `ALT:FROM/SPEED,...`, or whose knots are not a profile.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not ALT:FROM/SPEED,... (1 to 64 knots, ALT in m AMSL strictly ascending, FROM/SPEED as in wind=, e.g. 0:270/10kt,1500:290/25kt): {why}")]
pub struct BadWindProfile {
    /// The text as given.
    pub text: String,
    /// What is wrong with it.
    pub why: String,
}

/// Parse `ALT:FROM/SPEED,...`: knots at ALT metres AMSL (finite, strictly ascending), each wind
/// as [`parse_wind`] reads it, 1 to [`MAX_PROFILE_KNOTS`] of them; the profile (the wind between
/// them as method §8 interpolates it) and the knots as given.
pub fn parse_wind_profile(
    text: &str,
) -> Result<(WindInput, Vec<(f64, ConstantWind)>), BadWindProfile> {
    let bad = |why: String| BadWindProfile {
        text: text.to_string(),
        why,
    };
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() > MAX_PROFILE_KNOTS {
        return Err(bad(format!("{} knots", parts.len())));
    }
    let mut knots: Vec<WindKnot> = Vec::with_capacity(parts.len());
    let mut given = Vec::with_capacity(parts.len());
    for part in parts {
        let (alt, wind) = part
            .split_once(':')
            .ok_or_else(|| bad(format!("knot `{part}` has no ALT:")))?;
        let alt_m: f64 = alt
            .trim()
            .parse()
            .ok()
            .filter(|a: &f64| a.is_finite())
            .ok_or_else(|| bad(format!("ALT `{alt}` is not a finite number")))?;
        if knots.last().is_some_and(|k| alt_m <= k.alt_m) {
            return Err(bad(format!("ALT {alt_m} is not above the knot before")));
        }
        let w = parse_wind(wind).map_err(|e| bad(e.to_string()))?;
        given.push((alt_m, w));
        knots.push(WindKnot {
            alt_m,
            from_rad: w.from_deg.to_radians(),
            speed_mps: w.speed_mps,
        });
    }
    let input = WindInput::from_knots(&knots).map_err(|e| bad(e.to_string()))?;
    Ok((input, given))
}

/// The wind profile through `knots` (ascending altitudes) and its strongest speed (m/s).
pub fn profile(knots: &[WindKnot]) -> Result<(WindProfile, f64), WindError> {
    let max_mps = knots.iter().map(|k| k.speed_mps).fold(0.0, f64::max);
    Ok((WindProfile::new(knots)?, max_mps))
}

/// The wind a flight is given, before the limit check of [`super::build`].
#[derive(Debug, Clone)]
pub enum WindInput {
    /// Still air.
    Calm,
    /// One wind at every altitude.
    Constant(ConstantWind),
    /// A wind profile (a file or a named wind case) with its strongest speed (m/s).
    Profile {
        /// The profile.
        profile: WindProfile,
        /// Its strongest speed at any knot (m/s).
        max_speed_mps: f64,
    },
}

impl WindInput {
    /// The profile through `knots` (see [`profile`]).
    pub fn from_knots(knots: &[WindKnot]) -> Result<WindInput, WindError> {
        let (profile, max_speed_mps) = profile(knots)?;
        Ok(WindInput::Profile {
            profile,
            max_speed_mps,
        })
    }

    /// The strongest wind speed at any altitude (m/s).
    pub fn max_speed_mps(&self) -> f64 {
        match self {
            WindInput::Calm => 0.0,
            WindInput::Constant(c) => c.speed_mps,
            WindInput::Profile { max_speed_mps, .. } => *max_speed_mps,
        }
    }

    /// The flight core's wind.
    pub fn wind(&self) -> Wind {
        match self {
            WindInput::Calm => Wind::Calm,
            WindInput::Constant(c) => c.wind(),
            WindInput::Profile { profile, .. } => Wind::Profile(profile.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_knots_and_metres_per_second() {
        let w = parse_wind("270/10kt").unwrap();
        assert_eq!(w.from_deg, 270.0);
        // 10 kt = 10 × 1852/3600 m/s.
        assert!((w.speed_mps - 5.144_444).abs() < 1e-6);
        assert_eq!(parse_wind(" 90 / 5mps").unwrap().speed_mps, 5.0);
        for bad in [
            "270",
            "270/10",
            "400/10kt",
            "270/-1kt",
            "NaN/3kt",
            "270/infkt",
            "west",
        ] {
            let e = parse_wind(bad).unwrap_err();
            assert!(e.to_string().contains("e.g. 270/10kt"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_written_out_profile_reads_its_knots_in_si() {
        let (w, given) = parse_wind_profile("0:270/10kt, 1500:290/25kt,3000 : 300/12mps").unwrap();
        assert_eq!(given[2].0, 3000.0);
        assert_eq!(given[2].1, parse_wind("300/12mps").unwrap());
        let WindInput::Profile {
            profile,
            max_speed_mps,
        } = &w
        else {
            panic!("{w:?}")
        };
        assert!((max_speed_mps - 25.0 * KT_MPS).abs() < 1e-12);
        // 25 kt = 12.8611 m/s from 290 at 1500 m: blowing toward 110 degrees.
        let v = Wind::Profile(profile.clone()).at(1500.0);
        let want = from_met(290f64.to_radians(), 25.0 * KT_MPS);
        assert!((v - want).norm() < 1e-9, "{v:?} vs {want:?}");
        for bad in [
            "",
            "270/10kt",
            "0:270/10kt,0:280/10kt",
            "100:270/10kt,50:280/10kt",
            "x:270/10kt",
            "0:270/10",
            "0:270/10kt,",
        ] {
            let e = parse_wind_profile(bad).unwrap_err().to_string();
            assert!(e.contains("e.g. 0:270/10kt,1500:290/25kt"), "{bad}: {e}");
        }
        let many = vec!["0:270/1kt"; 65].join(",");
        assert!(parse_wind_profile(&many).is_err());
    }

    #[test]
    fn a_constant_wind_from_the_west_blows_east() {
        let w = parse_wind("270/10mps").unwrap().wind();
        let v = w.at(0.0);
        assert!((v.x - 10.0).abs() < 1e-12 && v.y.abs() < 1e-12, "{v:?}");
    }

    #[test]
    fn a_profile_reports_its_strongest_knot() {
        let knot = |alt_m, speed_mps| WindKnot {
            alt_m,
            from_rad: 0.0,
            speed_mps,
        };
        let w = WindInput::from_knots(&[knot(0.0, 5.0), knot(1000.0, 12.5), knot(2000.0, 3.0)])
            .unwrap();
        assert_eq!(w.max_speed_mps(), 12.5);
        assert!(WindInput::from_knots(&[knot(9.0, 1.0), knot(9.0, 1.0)]).is_err());
        assert_eq!(WindInput::Calm.max_speed_mps(), 0.0);
    }
}
