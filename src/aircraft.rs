//! Aircraft profiles: the TOML files of `data/aircraft/` (schema in docs/architecture.md) turned
//! into a [`Polar`], speed limits and turn settings.
//!
//! `--aircraft c182` resolves to `<data dir>/aircraft/c182.toml`; anything ending in `.toml` or
//! containing a path separator is read as a file. The data dir is `REACHMAP_DATA_DIR`, else the
//! first `data/` holding an `aircraft/` folder beside the executable or one of its ancestors, the
//! current directory, or the crate's own `data/`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::flight::aero::polar::{Polar, PolarGeometry, SpeedLimits};
use crate::flight::aero::polar_error::PolarError;
use crate::flight::aero::turn_sink::TurnSinkCorrection;
use crate::flight::aero::turn_sink::MAX_BANK_RAD;
use crate::flight::manoeuvre::speeds::{Speeds, SpeedsError};
use crate::flight::manoeuvre::turn::TurnModel;

/// Environment variable naming the data directory (holding `aircraft/`).
pub const DATA_DIR_ENV: &str = "REACHMAP_DATA_DIR";

/// A loaded aircraft profile.
#[derive(Debug, Clone)]
pub struct Aircraft {
    /// Identifier (the file stem).
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// Where the numbers come from.
    pub source: String,
    /// The glide polar, bounded by the profile's speed limits.
    pub polar: Polar,
    /// Default bank for turns (rad).
    pub default_bank_rad: f64,
    /// Steepest bank the profile allows (rad).
    pub max_bank_rad: f64,
    /// Roll rate (rad/s); `None` = instant bank (method §5 vs method §7).
    pub roll_rate_rad_s: Option<f64>,
    /// The glide speed the aircraft is set to fly on straight legs (EAS, m/s; e.g. an
    /// autopilot's configured glide airspeed, method §14.16); `None`: the model's speed to fly.
    pub glide_eas_mps: Option<f64>,
    /// One citation per number.
    pub citations: BTreeMap<String, String>,
}

impl Aircraft {
    /// The profile's own turns: its default bank and roll rate (the turn model of its glide
    /// tables and maps).
    pub fn turn_model(&self) -> TurnModel {
        TurnModel {
            bank_rad: self.default_bank_rad,
            roll_rate_rad_s: self.roll_rate_rad_s,
            v_eas_mps: None,
        }
    }
}

/// Why a profile cannot be loaded.
#[derive(Debug, thiserror::Error)]
pub enum AircraftError {
    /// No profile of that name in the data dir.
    #[error("unknown aircraft `{name}`; available: {available}")]
    Unknown {
        /// The requested name.
        name: String,
        /// Comma-separated list of shipped profiles.
        available: String,
    },
    /// The file could not be read.
    #[error("cannot read aircraft profile {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The TOML does not match the schema.
    #[error("aircraft profile {path}: {message}")]
    Schema {
        /// The path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The polar numbers are out of range.
    #[error("aircraft profile {path}: {source}")]
    Polar {
        /// The path.
        path: String,
        /// The polar's complaint (names the field and the allowed range).
        source: PolarError,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileToml {
    id: String,
    name: String,
    source: String,
    polar: PolarToml,
    limits: LimitsToml,
    turn: TurnToml,
    #[serde(default)]
    speeds: SpeedsToml,
    turn_sink: Option<TurnSinkToml>,
    #[serde(default)]
    citations: BTreeMap<String, String>,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SpeedsToml {
    glide_eas_mps: Option<f64>,
}

/// A turn-sink correction (method §14.17) and where its samples came from: a factor per entry of
/// `banks_deg`; with `speeds_eas_mps` the entries of one bank are its factors at those speeds,
/// linear in EAS between them (method §14.17, eq 102).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TurnSinkToml {
    banks_deg: Vec<f64>,
    speeds_eas_mps: Option<Vec<f64>>,
    factors: Vec<f64>,
    source: String,
}

#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct PolarToml {
    cd0: Option<f64>,
    wing_area_m2: Option<f64>,
    aspect_ratio: Option<f64>,
    k: Option<f64>,
    weight_n: Option<f64>,
    a: Option<f64>,
    b: Option<f64>,
    points: Option<Vec<[f64; 2]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsToml {
    stall_eas_mps: f64,
    never_exceed_eas_mps: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TurnToml {
    default_bank_deg: f64,
    max_bank_deg: f64,
    roll_rate_deg_s: Option<f64>,
}

/// The data directory: `REACHMAP_DATA_DIR`, else a `data/` with an `aircraft/` folder found
/// beside the executable (or an ancestor), in the current directory, or in the crate source.
pub fn data_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os(DATA_DIR_ENV) {
        return PathBuf::from(dir);
    }
    let has_profiles = |d: &Path| d.join("aircraft").is_dir();
    if let Ok(exe) = std::env::current_exe() {
        if let Some(found) = exe
            .ancestors()
            .skip(1)
            .map(|a| a.join("data"))
            .find(|d| has_profiles(d))
        {
            return found;
        }
    }
    let cwd = PathBuf::from("data");
    if has_profiles(&cwd) {
        return cwd;
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data")
}

/// Ids of the profiles in `<data_dir>/aircraft/`, sorted.
pub fn available(data_dir: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(data_dir.join("aircraft"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    ids.sort();
    ids
}

/// Load `--aircraft <name|file.toml>`: a shipped id from [`data_dir`] or a file path.
pub fn resolve(arg: &str) -> Result<Aircraft, AircraftError> {
    resolve_in(arg, &data_dir())
}

/// [`resolve`] against an explicit data directory.
pub fn resolve_in(arg: &str, data_dir: &Path) -> Result<Aircraft, AircraftError> {
    if arg.ends_with(".toml") || arg.contains(std::path::MAIN_SEPARATOR) || arg.contains('/') {
        return load(Path::new(arg));
    }
    let ids = available(data_dir);
    if !ids.iter().any(|id| id == arg) {
        return Err(AircraftError::Unknown {
            name: arg.to_string(),
            available: ids.join(", "),
        });
    }
    load(&data_dir.join("aircraft").join(format!("{arg}.toml")))
}

/// Load a profile file.
pub fn load(path: &Path) -> Result<Aircraft, AircraftError> {
    let text = std::fs::read_to_string(path).map_err(|source| AircraftError::Io {
        path: path.display().to_string(),
        source,
    })?;
    parse(&text, &path.display().to_string())
}

/// Parse profile TOML text; `origin` names it in errors.
pub fn parse(text: &str, origin: &str) -> Result<Aircraft, AircraftError> {
    let schema = |message: String| AircraftError::Schema {
        path: origin.to_string(),
        message,
    };
    let p: ProfileToml = toml::from_str(text).map_err(|e| schema(e.message().to_string()))?;
    let limits = SpeedLimits {
        stall_eas_mps: p.limits.stall_eas_mps,
        never_exceed_eas_mps: p.limits.never_exceed_eas_mps,
    };
    let polar = build_polar(&p.polar, limits).map_err(|e| match e {
        BuildError::Schema(m) => schema(m),
        BuildError::Polar(source) => AircraftError::Polar {
            path: origin.to_string(),
            source,
        },
    })?;
    let polar = match &p.turn_sink {
        None => polar,
        Some(t) => {
            let speeds = t.speeds_eas_mps.as_ref();
            if t.banks_deg.len() != t.factors.len()
                || speeds.is_some_and(|v| v.len() != t.banks_deg.len())
                || t.source.trim().is_empty()
            {
                return Err(schema(format!(
                    "[turn_sink] needs as many factors (and speeds_eas_mps, if given) as banks_deg ({} and {}) and a source",
                    t.banks_deg.len(),
                    t.factors.len()
                )));
            }
            let points: Vec<(f64, Option<f64>, f64)> = t
                .banks_deg
                .iter()
                .zip(&t.factors)
                .enumerate()
                .map(|(i, (b, k))| (b.to_radians(), speeds.map(|v| v[i]), *k))
                .collect();
            let correction = TurnSinkCorrection::with_speeds(&points)
                .map_err(|e| schema(format!("[turn_sink]: {e}")))?;
            polar.with_turn_correction(correction)
        }
    };
    let max_bank_deg = MAX_BANK_RAD.to_degrees();
    let t = &p.turn;
    if !(t.max_bank_deg > 0.0 && t.max_bank_deg <= max_bank_deg) {
        return Err(schema(format!(
            "turn.max_bank_deg = {} must be in (0, {max_bank_deg:.0}]",
            t.max_bank_deg
        )));
    }
    if !(t.default_bank_deg > 0.0 && t.default_bank_deg <= t.max_bank_deg) {
        return Err(schema(format!(
            "turn.default_bank_deg = {} must be in (0, max_bank_deg = {}]",
            t.default_bank_deg, t.max_bank_deg
        )));
    }
    if let Some(r) = t.roll_rate_deg_s {
        if !(r.is_finite() && r > 0.0) {
            return Err(schema(format!(
                "turn.roll_rate_deg_s = {r} must be finite and > 0"
            )));
        }
    }
    let glide = Speeds {
        glide_eas_mps: p.speeds.glide_eas_mps,
        turn_eas_mps: None,
    };
    if let Err(SpeedsError::Glide { value, lo, hi }) = glide.check_glide(&polar) {
        return Err(schema(format!(
            "speeds.glide_eas_mps = {value} must be in the polar's speed range [{lo:.1}, {hi:.1}] m/s EAS (1.05 × stall to never-exceed)"
        )));
    }
    Ok(Aircraft {
        id: p.id,
        name: p.name,
        source: p.source,
        polar,
        default_bank_rad: t.default_bank_deg.to_radians(),
        max_bank_rad: t.max_bank_deg.to_radians(),
        roll_rate_rad_s: t.roll_rate_deg_s.map(f64::to_radians),
        glide_eas_mps: p.speeds.glide_eas_mps,
        citations: p.citations,
    })
}

enum BuildError {
    Schema(String),
    Polar(PolarError),
}

fn build_polar(p: &PolarToml, limits: SpeedLimits) -> Result<Polar, BuildError> {
    let geometry = [p.cd0, p.wing_area_m2, p.aspect_ratio, p.k, p.weight_n];
    let n_geometry = geometry.iter().flatten().count();
    let n_coeff = [p.a, p.b].iter().flatten().count();
    let forms =
        usize::from(n_geometry > 0) + usize::from(n_coeff > 0) + usize::from(p.points.is_some());
    if forms != 1 {
        return Err(BuildError::Schema(
            "[polar] needs exactly one form: geometry (cd0, wing_area_m2, aspect_ratio, k, weight_n), coefficients (a, b) or points".into(),
        ));
    }
    match (geometry, p.a, p.b, &p.points) {
        ([Some(cd0), Some(wing_area_m2), Some(aspect_ratio), Some(k), Some(weight_n)], ..) => {
            let g = PolarGeometry {
                cd0,
                wing_area_m2,
                aspect_ratio,
                k,
                weight_n,
            };
            Polar::from_geometry(&g, limits).map_err(BuildError::Polar)
        }
        (_, Some(a), Some(b), _) => Polar::parabolic(a, b, limits).map_err(BuildError::Polar),
        (_, _, _, Some(points)) => {
            let pts: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
            Polar::measured(&pts, limits).map_err(BuildError::Polar)
        }
        _ if n_geometry > 0 => Err(BuildError::Schema(
            "[polar] geometry form needs all of cd0, wing_area_m2, aspect_ratio, k, weight_n"
                .into(),
        )),
        _ => Err(BuildError::Schema(
            "[polar] coefficient form needs both a and b".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data")
    }

    #[test]
    fn the_shipped_c182_is_the_test_fixture() {
        use crate::flight::test_support::{c182, C182_DEFAULT_BANK_DEG};
        let ac = resolve_in("c182", &shipped()).unwrap();
        assert_eq!(
            ac.polar,
            c182(),
            "data/aircraft/c182.toml against test_support"
        );
        assert_eq!(ac.default_bank_rad, C182_DEFAULT_BANK_DEG.to_radians());
        assert_eq!(ac.roll_rate_rad_s, None);
    }

    #[test]
    fn c182_reproduces_spec_best_glide() {
        // method §12 rows 1–2: A = 1.758145e-5, B = 79.5104; V_io 46.1150, L/D 13.3731.
        let ac = resolve_in("c182", &shipped()).unwrap();
        let (a, b) = ac.polar.coefficients().unwrap();
        assert!((a / 1.758145e-5 - 1.0).abs() < 1e-4, "{a}");
        assert!((b / 79.5104 - 1.0).abs() < 1e-4, "{b}");
        let best = ac.polar.best_glide();
        assert!((best.v_eas_mps / 46.1150 - 1.0).abs() < 1e-4);
        assert!((best.glide_ratio / 13.3731 - 1.0).abs() < 1e-4);
        assert!((ac.default_bank_rad.to_degrees() - 45.0).abs() < 1e-12);
    }

    #[test]
    fn every_shipped_profile_loads() {
        let ids = available(&shipped());
        assert!(
            ids.len() >= 4 && ids.contains(&"c182".to_string()),
            "{ids:?}"
        );
        for id in &ids {
            let ac = resolve_in(id, &shipped()).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(&ac.id, id);
        }
    }

    #[test]
    fn unknown_aircraft_lists_the_available_ones() {
        let e = resolve_in("concorde", &shipped()).unwrap_err().to_string();
        assert!(
            e.starts_with("unknown aircraft `concorde`; available: "),
            "{e}"
        );
        assert!(e.contains("c182"), "{e}");
    }

    #[test]
    fn schema_errors_name_the_field() {
        let base = |polar: &str| {
            format!(
                "id = \"x\"\nname = \"x\"\nsource = \"x\"\n[polar]\n{polar}\n[limits]\nstall_eas_mps = 28.0\nnever_exceed_eas_mps = 90.0\n[turn]\ndefault_bank_deg = 45.0\nmax_bank_deg = 60.0\n"
            )
        };
        let error = |r: Result<Aircraft, AircraftError>| r.unwrap_err().to_string();
        assert!(parse(&base("a = 1.758145e-5\nb = 79.5104"), "t").is_ok());
        let e = error(parse(&base("a = 1.758145e-5"), "t"));
        assert!(
            e.contains("needs exactly one form") || e.contains("needs both a and b"),
            "{e}"
        );
        let e = error(parse(&base("a = 1.0\nb = 2.0\ncd0 = 0.02"), "t"));
        assert!(e.contains("exactly one form"), "{e}");
        let e = error(parse(&base("a = -1.0\nb = 79.5"), "t"));
        assert!(e.contains("a = -1"), "{e}");
        let with_section = |name: &str, body: &str| {
            parse(
                &format!("{}[{name}]\n{body}\n", base("a = 1.758145e-5\nb = 79.5104")),
                "t",
            )
        };
        let speeds = |v: &str| with_section("speeds", &format!("glide_eas_mps = {v}"));
        assert_eq!(speeds("52.0").unwrap().glide_eas_mps, Some(52.0));
        // 1.05 × 28 = 29.4 to 90 m/s EAS.
        let e = error(speeds("29.0"));
        assert!(
            e.contains(
                "speeds.glide_eas_mps = 29 must be in the polar's speed range [29.4, 90.0] m/s EAS"
            ),
            "{e}"
        );
        assert!(speeds("95.0").is_err());
        let turn_sink = |body: &str| with_section("turn_sink", body);
        let refuses = |body: &str, why: &str| {
            let e = error(turn_sink(body));
            assert!(e.contains(why), "{body}: {e}");
        };
        let ac =
            turn_sink("banks_deg = [30.0, 60.0]\nfactors = [1.01, 1.03]\nsource = \"sweep.csv\"")
                .unwrap();
        let n60 = 2.0;
        let plain = ac.polar.without_turn_correction();
        assert!(
            (ac.polar.sink_eas_mps(66.0, n60) / plain.sink_eas_mps(66.0, n60) - 1.03).abs() < 1e-9
        );
        refuses(
            "banks_deg = [30.0]\nfactors = [1.01, 1.03]\nsource = \"x\"",
            "as many factors",
        );
        refuses(
            "banks_deg = [30.0, 80.0]\nfactors = [1.01, 1.03]\nsource = \"x\"",
            "turn_sink bank",
        );
        // With speeds: 45° from 0.98 at 50 m/s to 1.02 at 60 m/s, linear in EAS (method §14.17, eq 102).
        let ac = turn_sink(
            "banks_deg = [45.0, 45.0, 60.0]\nspeeds_eas_mps = [50.0, 60.0, 66.0]\nfactors = [0.98, 1.02, 1.03]\nsource = \"x\"",
        )
        .unwrap();
        let plain = ac.polar.without_turn_correction();
        let n45 = std::f64::consts::SQRT_2;
        for (v, k) in [(45.0, 0.98), (55.0, 1.0), (60.0, 1.02), (70.0, 1.02)] {
            let ratio = ac.polar.sink_eas_mps(v, n45) / plain.sink_eas_mps(v, n45);
            assert!((ratio - k).abs() < 1e-9, "{v}: {ratio}");
        }
        refuses(
            "banks_deg = [45.0, 60.0]\nspeeds_eas_mps = [50.0]\nfactors = [1.0, 1.03]\nsource = \"x\"",
            "speeds_eas_mps",
        );
        refuses(
            "banks_deg = [45.0, 45.0]\nspeeds_eas_mps = [50.0, 50.0]\nfactors = [1.0, 1.03]\nsource = \"x\"",
            "once per distinct speed",
        );
        let e = error(parse(&base("a = 1.758145e-5\nb = 79.5104\nzzz = 1"), "t"));
        assert!(e.contains("zzz"), "{e}");
    }
}
