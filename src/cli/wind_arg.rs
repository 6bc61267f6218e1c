//! The wind flags: `--wind FROM/SPEED{kt|mps}` (parsed by [`parse_wind`]) and
//! `--wind-profile file.csv` (columns `alt_m,from_deg,speed_mps`, method §8) or
//! `--wind-profile ALT:FROM/SPEED,...` (parsed by [`parse_wind_profile`], as HTTP's
//! `wind_profile=`). Errors name the flag or the file line.

use std::path::Path;

use super::{numeric_csv, CliError};
use crate::flight::WindKnot;
use crate::situation::wind::{parse_wind, parse_wind_profile, ConstantWind, WindInput};

/// The `--wind FROM/SPEED{kt|mps}` flag (see [`parse_wind`]).
pub fn constant_wind(text: &str) -> Result<ConstantWind, CliError> {
    parse_wind(text).map_err(|e| CliError::usage(format!("--wind {e}")))
}

/// Read a wind-profile CSV, or (no such file, and a `:` in it) the knots written out.
pub fn read_wind_profile(path: &Path) -> Result<WindInput, CliError> {
    if let Some(text) = path.to_str().filter(|t| t.contains(':') && !path.exists()) {
        return parse_wind_profile(text)
            .map(|(wind, _)| wind)
            .map_err(|e| CliError::usage(format!("--wind-profile {e}")));
    }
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
    WindInput::from_knots(&knots)
        .map_err(|e| CliError::usage(format!("--wind-profile {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wind_flag_names_itself() {
        assert_eq!(constant_wind("90/5mps").unwrap().speed_mps, 5.0);
        match constant_wind("270/ten") {
            Err(CliError::Usage(m)) => {
                assert!(m.starts_with("--wind `270/ten` is not FROM/SPEED"), "{m}")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_written_out_wind_profile_is_read_as_http_reads_it() {
        let w = read_wind_profile(Path::new("0:270/10kt,1500:290/25kt")).unwrap();
        assert!((w.max_speed_mps() - 25.0 * 1852.0 / 3600.0).abs() < 1e-9);
        match read_wind_profile(Path::new("0:270/10kt,0:290/25kt")) {
            Err(CliError::Usage(m)) => assert!(m.starts_with("--wind-profile `0:270"), "{m}"),
            other => panic!("{other:?}"),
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
        let WindInput::Profile {
            profile,
            max_speed_mps,
        } = read_wind_profile(&path).unwrap()
        else {
            panic!("not a profile")
        };
        assert_eq!(profile.knot_alts_m(), &[0.0, 1000.0]);
        assert_eq!(max_speed_mps, 12.5);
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
