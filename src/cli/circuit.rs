//! `reachmap circuit`: the descent circuits of one site — each allowed landing direction, both
//! circuit directions, the five key points each (method §10) — as JSON or GeoJSON.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use serde_json::{json, Value};

use super::flight_args::{AircraftArgs, SpeedArgs};
use super::reach::{circuit_bank_rad, sites_file};
use super::CliError;
use crate::catalogue::landing::landing_options;
use crate::flight::manoeuvre::circuit::{to_world, Circuit, CircuitDirection, KeyPoint};
use crate::flight::reach::CIRCUIT_SIGMA_HEIGHT_M;
use crate::flight::Speeds;
use crate::geodesy::{LatLon, LocalFrame};

/// Output format of `circuit`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CircuitFormat {
    /// `{"circuits": [...]}`.
    Json,
    /// A FeatureCollection of LineStrings through the key points.
    Geojson,
}

/// Flags of `reachmap circuit`.
#[derive(Debug, Clone, Args)]
pub struct CircuitArgs {
    /// The aircraft and model.
    #[command(flatten)]
    pub aircraft: AircraftArgs,
    /// Sites file (any file `reachmap import` reads: CSV, GeoJSON, .cup).
    #[arg(long)]
    pub sites: PathBuf,
    /// Site id in the sites file.
    #[arg(long)]
    pub site: String,
    /// Circuit bank (degrees; default: the profile's default bank).
    #[arg(long, allow_hyphen_values = true)]
    pub circuit_bank: Option<f64>,
    /// The circuit's airspeeds: legs at the glide speed (default: the profile's [speeds]
    /// glide_eas_mps, else best glide), turns at the turn speed (default: constant lift).
    #[command(flatten)]
    pub speeds: SpeedArgs,
    /// json or geojson.
    #[arg(long, value_enum, default_value_t = CircuitFormat::Json)]
    pub format: CircuitFormat,
}

/// Run `reachmap circuit`.
pub fn run(args: &CircuitArgs) -> Result<(), CliError> {
    let aircraft = args.aircraft.load()?;
    let atmosphere = args.aircraft.model.atmosphere();
    let sites = sites_file(&args.sites)?;
    let site = sites
        .iter()
        .find(|r| r.id == args.site)
        .cloned()
        .ok_or_else(|| {
            let ids: Vec<&str> = sites.iter().map(|s| s.id.as_str()).collect();
            CliError::usage(format!(
                "--site `{}` is not in the sites file; available: {}",
                args.site,
                ids.join(", ")
            ))
        })?;
    let sites = [site];
    let flag_bank_rad = args
        .circuit_bank
        .map_or(aircraft.default_bank_rad, f64::to_radians);
    let speeds = args.speeds.checked(&aircraft, flag_bank_rad)?;
    let bank = circuit_bank_rad(args.circuit_bank, &aircraft, atmosphere, &sites, &speeds)?;
    let site = &sites[0];
    let frame = LocalFrame::new(site.ends[0].position);
    let options = landing_options([(0, site)], &frame);
    let Some(elevation_m) = options.first().map(|o| o.elevation_m) else {
        return Err(CliError::usage(format!(
            "--site `{}` has no landing direction",
            site.id
        )));
    };
    let sigma = atmosphere.sigma(elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
    let circuit = Circuit::flown(&aircraft.polar, &speeds, sigma, bank)
        .map_err(|e| CliError::usage(format!("--circuit-bank: {e}")))?;
    // Echoed when any speed is configured; without, the paper's best-glide circuit as before.
    let speeds_echo =
        (speeds != Speeds::default()).then(|| speeds.circuit_eas_mps(&aircraft.polar, bank));
    let dir_name = |d| match d {
        CircuitDirection::Clockwise => "clockwise",
        CircuitDirection::Anticlockwise => "anticlockwise",
    };
    // (landing heading, direction, key points as (name, position, height above the site), IAP).
    let mut circuits = Vec::new();
    for o in &options {
        for dir in [CircuitDirection::Anticlockwise, CircuitDirection::Clockwise] {
            let points: Vec<(&str, LatLon, f64)> = KeyPoint::ALL
                .iter()
                .map(|&k| {
                    let (p, height_m) = circuit.point(k, dir);
                    let ll = frame.to_latlon(to_world(o.iap, o.landing_heading_rad, p));
                    (k.name(), ll, height_m)
                })
                .collect();
            circuits.push((
                o.landing_heading_rad.to_degrees(),
                dir,
                points,
                frame.to_latlon(o.iap),
            ));
        }
    }
    let doc = match args.format {
        CircuitFormat::Json => {
            let list: Vec<Value> = circuits
                .iter()
                .map(|(heading_deg, dir, points, iap)| {
                    let pts: Vec<Value> = points
                        .iter()
                        .map(|(name, ll, h)| {
                            json!({
                                "point": name,
                                "lat": ll.lat_deg,
                                "lon": ll.lon_deg,
                                "height_m": h,
                                "alt_m": elevation_m + h,
                            })
                        })
                        .collect();
                    json!({
                        "landing_heading_deg": heading_deg,
                        "circuit": dir_name(*dir),
                        "iap_lat": iap.lat_deg,
                        "iap_lon": iap.lon_deg,
                        "points": pts,
                    })
                })
                .collect();
            let mut doc = json!({
                "site_id": site.id,
                "radius_m": circuit.radius_m(),
                "turn_height_loss_90_m": circuit.dh90_m(),
                "base_leg_m": circuit.base_leg_m(),
                "final_leg_m": circuit.final_leg_m(),
                "circuits": list,
            });
            with_speeds(&mut doc, speeds_echo);
            doc
        }
        CircuitFormat::Geojson => {
            let features: Vec<Value> = circuits
                .iter()
                .map(|(heading_deg, dir, points, iap)| {
                    let coords: Vec<[f64; 2]> = points
                        .iter()
                        .map(|(_, ll, _)| ll)
                        .chain(std::iter::once(iap))
                        .map(|ll| [ll.lon_deg, ll.lat_deg])
                        .collect();
                    let mut properties = json!({
                        "site_id": site.id,
                        "landing_heading_deg": heading_deg,
                        "circuit": dir_name(*dir),
                    });
                    with_speeds(&mut properties, speeds_echo);
                    json!({
                        "type": "Feature",
                        "geometry": { "type": "LineString", "coordinates": coords },
                        "properties": properties,
                    })
                })
                .collect();
            json!({ "type": "FeatureCollection", "features": features })
        }
    };
    let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Other(e.into()))?;
    println!("{text}");
    Ok(())
}

/// Add the circuit's airspeeds `(glide, turn)` (m/s EAS), if configured, to the object `doc`.
fn with_speeds(doc: &mut Value, speeds: Option<(f64, f64)>) {
    if let (Some(map), Some((glide, turn))) = (doc.as_object_mut(), speeds) {
        map.insert("glide_eas_mps".into(), json!(glide));
        map.insert("turn_eas_mps".into(), json!(turn));
    }
}
