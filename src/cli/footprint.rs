//! `reachmap footprint`: the glide footprint at a floor altitude, as the heading fan of the paper
//! or the bearing envelope (method §6, §11), printed as JSON or GeoJSON or drawn as a PNG.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use geojson::{Feature, Geometry};
use serde_json::{json, Value};

use super::dem_arg::DemArg;
use super::flight_args::{in_range, speeds_json, FlightArgs};
use super::footprint_png;
use super::CliError;
use crate::flight::numeric::stop::NeverStop;
use crate::flight::reach::footprint::{heading_fan, BearingEnvelope};
use crate::flight::Vec2;
use crate::situation::answer::{envelope_answer, fan_sample};
use crate::situation::Situation;

/// Which footprint to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Fan {
    /// Longest reach along each ground bearing (turns up to 360° either way).
    Bearing,
    /// The paper's fan: turn by dψ ∈ [−180°, 180°], then straight.
    Heading,
}

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FootprintFormat {
    /// `{"samples": [...]}`.
    Json,
    /// An RFC 7946 Feature with the footprint polygon.
    Geojson,
    /// A picture of the footprint and the 000/R90/L90/R180 paths, paper vs corrected (`--out`).
    Png,
}

/// Flags of `reachmap footprint`.
#[derive(Debug, Clone, Args)]
pub struct FootprintArgs {
    /// Aircraft, position, wind and turn flags.
    #[command(flatten)]
    pub flight: FlightArgs,
    /// Altitude the footprint is drawn at (m AMSL, below --alt).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub floor: f64,
    /// bearing (default) or heading.
    #[arg(long, value_enum, default_value_t = Fan::Bearing)]
    pub fan: Fan,
    /// Sample spacing (degrees, (0, 90]).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    pub step: f64,
    /// json, geojson or png.
    #[arg(long, value_enum, default_value_t = FootprintFormat::Json)]
    pub format: FootprintFormat,
    /// Output file (required for png; default stdout for json/geojson).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The DEM paths are checked against.
    #[command(flatten)]
    pub terrain: DemArg,
}

/// Run `reachmap footprint`.
pub fn run(args: &FootprintArgs) -> Result<(), CliError> {
    let flight = args.flight.validate()?;
    let terrain = args.terrain.open()?;
    if let Some(t) = &terrain {
        t.check_ground(&flight.frame, flight.start.alt_m)?;
    }
    let step_deg = in_range("--step", args.step, 0.0, 90.0)?;
    if step_deg == 0.0 {
        return Err(CliError::usage(
            "--step 0 is outside the allowed range (0, 90]",
        ));
    }
    if !(args.floor.is_finite() && args.floor < flight.start.alt_m) {
        return Err(CliError::usage(format!(
            "--floor {} must be finite and below --alt {}",
            args.floor, flight.start.alt_m
        )));
    }
    if args.format == FootprintFormat::Png {
        let out = args
            .out
            .as_ref()
            .ok_or_else(|| CliError::usage("--format png needs --out <file.png>"))?;
        return footprint_png::draw(&args.flight, &flight, args.floor, out);
    }
    let (descent, start, delay_s) = (&flight.descent, flight.start, flight.delay_s);
    let step_rad = step_deg.to_radians();
    let (samples, ring) = match args.fan {
        Fan::Heading => {
            let fan = heading_fan(descent, start, delay_s, args.floor, step_rad, &NeverStop)
                .map_err(|e| CliError::Other(e.into()))?;
            (
                fan.iter()
                    .map(|s| fan_sample(&flight.frame, s))
                    .collect::<Vec<_>>(),
                fan.iter().map(|s| s.end).collect::<Vec<Vec2>>(),
            )
        }
        Fan::Bearing => {
            let env = BearingEnvelope::new(descent, start, delay_s, args.floor, &NeverStop)
                .and_then(|e| e.every(step_rad, &NeverStop))
                .map_err(|e| CliError::Other(e.into()))?;
            let (samples, ring) = envelope_answer(
                &flight.frame,
                &flight.start,
                &env,
                args.floor,
                terrain.as_ref().map(|t| (&t.dem, &t.settings)),
            )
            .map_err(|e| CliError::Other(anyhow::anyhow!("footprint terrain cut: {e}")))?;
            (samples, ring)
        }
    };
    write(args, &flight, &samples, &ring)
}

/// Print or write the footprint in `args.format`.
fn write(
    args: &FootprintArgs,
    flight: &Situation,
    samples: &[Value],
    ring: &[Vec2],
) -> Result<(), CliError> {
    let doc = match args.format {
        FootprintFormat::Geojson => geojson(flight, args, ring)?,
        _ => json!({ "samples": samples, "speeds": speeds_json(flight) }),
    };
    let text = serde_json::to_string_pretty(&doc).map_err(|e| CliError::Other(e.into()))?;
    match &args.out {
        Some(path) => std::fs::write(path, text + "\n")
            .map_err(|e| CliError::Other(anyhow::anyhow!("cannot write {}: {e}", path.display()))),
        None => {
            println!("{text}");
            Ok(())
        }
    }
}

/// The footprint as an RFC 7946 Feature: a closed polygon ring, [lon, lat] order.
fn geojson(flight: &Situation, args: &FootprintArgs, ring: &[Vec2]) -> Result<Value, CliError> {
    let origin = flight.frame.origin();
    let properties = json!({
        "aircraft": flight.aircraft.id,
        "fan": format!("{:?}", args.fan).to_lowercase(),
        "model": flight.model.name(),
        "lat": origin.lat_deg,
        "lon": origin.lon_deg,
        "alt_m": flight.start.alt_m,
        "heading_deg": flight.start.heading_rad.to_degrees(),
        "floor_m": args.floor,
        "delay_s": flight.delay_s,
        "speeds": speeds_json(flight),
    });
    let feature = Feature {
        geometry: Some(Geometry::from(&flight.frame.polygon(ring))),
        properties: properties.as_object().cloned(),
        ..Feature::default()
    };
    // Through a serde_json value, whose maps sort their keys: the order reachmap has always written.
    serde_json::to_value(&feature).map_err(|e| CliError::Other(e.into()))
}
