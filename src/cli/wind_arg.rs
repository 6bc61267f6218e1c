//! The wind flags: `--wind FROM/SPEED{kt|mps}` and `--wind-profile file.csv` (columns
//! `alt_m,from_deg,speed_mps`, method §8). Errors name the flag or the file line.

use std::path::Path;

use super::{numeric_csv, CliError};
use crate::flight::aero::wind::{WindKnot, WindProfile};
use crate::flight::numeric::units::KT_MPS;

/// Parse `FROM/SPEEDkt` or `FROM/SPEEDmps` (FROM in degrees true, [0, 360]) into
/// (from-direction in radians, speed in m/s).
pub fn parse_wind(text: &str) -> Result<(f64, f64), CliError> {
    let bad = || {
        CliError::usage(format!(
            "--wind `{text}` must be FROM/SPEED with FROM in [0, 360] degrees and SPEED ≥ 0 followed by kt or mps, e.g. 270/10kt"
        ))
    };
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
    Ok((from_deg.to_radians(), value * per_unit))
}

/// Read a wind-profile CSV; returns the profile and its strongest wind (m/s).
pub fn read_wind_profile(path: &Path) -> Result<(WindProfile, f64), CliError> {
    let rows = numeric_csv::read("--wind-profile", path, &["alt_m", "from_deg", "speed_mps"])?;
    let mut knots = Vec::new();
    for row in &rows {
        let bad = |what: &str| {
            CliError::usage(format!(
                "--wind-profile {} line {}: {what}",
                path.display(),
                row.line
            ))
        };
        let (Some(alt_m), Some(from_deg), Some(speed_mps)) = (row.num(0), row.num(1), row.num(2))
        else {
            return Err(bad(
                "expected three finite numbers alt_m,from_deg,speed_mps",
            ));
        };
        if !(0.0..=360.0).contains(&from_deg) {
            return Err(bad(&format!("from_deg {from_deg} is outside [0, 360]")));
        }
        if speed_mps < 0.0 {
            return Err(bad(&format!("speed_mps {speed_mps} is outside [0, ∞)")));
        }
        if knots.last().is_some_and(|k: &WindKnot| alt_m <= k.alt_m) {
            return Err(bad(&format!(
                "alt_m {alt_m} must be above the previous line's"
            )));
        }
        knots.push(WindKnot {
            alt_m,
            from_rad: from_deg.to_radians(),
            speed_mps,
        });
    }
    let max = knots.iter().map(|k| k.speed_mps).fold(0.0, f64::max);
    let profile = WindProfile::new(&knots)
        .map_err(|e| CliError::usage(format!("--wind-profile {}: {e}", path.display())))?;
    Ok((profile, max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_knots_and_metres_per_second() {
        let (from, speed) = parse_wind("270/10kt").unwrap();
        assert!((from.to_degrees() - 270.0).abs() < 1e-12);
        assert!((speed - 5.144_444).abs() < 1e-6);
        assert_eq!(parse_wind("90/5mps").unwrap().1, 5.0);
        for bad in [
            "270",
            "270/10",
            "400/10kt",
            "270/-1kt",
            "NaN/3kt",
            "270/infkt",
        ] {
            assert!(parse_wind(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn wind_profile_csv_reads_knots_and_names_the_bad_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("wind.csv");
        std::fs::write(
            &path,
            "alt_m,from_deg,speed_mps
0,270,5
1000, 300, 12.5
",
        )
        .unwrap();
        let (profile, max_mps) = read_wind_profile(&path).unwrap();
        assert_eq!(profile.knot_alts_m(), &[0.0, 1000.0]);
        assert_eq!(max_mps, 12.5);
        for (text, want) in [
            (
                "alt_m,from_deg\n0,270\n",
                "line 1: header must be `alt_m,from_deg,speed_mps`",
            ),
            (
                "alt_m,from_deg,speed_mps\n0,270,5\n0,90,x\n",
                "line 3: expected three finite",
            ),
            (
                "alt_m,from_deg,speed_mps\n0,361,5\n",
                "line 2: from_deg 361 is outside [0, 360]",
            ),
            (
                "alt_m,from_deg,speed_mps\n9,0,5\n9,0,5\n",
                "line 3: alt_m 9 must be above",
            ),
        ] {
            std::fs::write(&path, text).unwrap();
            match read_wind_profile(&path) {
                Err(CliError::Usage(m)) => {
                    assert!(m.starts_with("--wind-profile ") && m.contains(want), "{m}")
                }
                other => panic!("{text:?}: {other:?}"),
            }
        }
    }
}
