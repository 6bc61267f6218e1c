//! The `reachmap` command line: argument definitions and dispatch. One file per subcommand.
//!
//! Bad input is a [`CliError::Usage`]: a one-line message naming the flag (or file line) and the
//! allowed range, exit code 2. Anything else that fails is exit code 1.

use clap::{Parser, Subcommand};

pub mod circuit;
pub mod db;
pub mod dem_arg;
pub mod fleet;
pub mod flight_args;
pub mod footprint;
pub mod footprint_png;
pub mod import;
pub mod mavlink;
pub mod numeric_csv;
pub mod polar;
pub mod raster;
pub mod reach;
pub mod serve;
pub mod sites;
pub mod wind_arg;

/// Engine-out glide reachability: footprints, reachable landing sites, map tiles.
#[derive(Debug, Parser)]
#[command(name = "reachmap", version, about)]
pub struct Cli {
    /// The subcommand to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Import landing sites into the catalogue database.
    Import(import::ImportArgs),
    /// Query the catalogue: sites near a position, one site, DEM cross-check.
    Sites(sites::SitesArgs),
    /// Run the HTTP service.
    Serve(serve::ServeArgs),
    /// Glide footprint at a floor altitude (heading fan or bearing envelope).
    Footprint(footprint::FootprintArgs),
    /// Reachable landing sites of a sites file, ranked by excess glide distance.
    Reach(reach::ReachArgs),
    /// Descent circuits (high key / low key) of one site.
    Circuit(circuit::CircuitArgs),
    /// Glide polars: identify one from flight-log samples.
    Polar(polar::PolarArgs),
    /// Reachable-height raster of a bounding box as a GeoTIFF.
    Raster(raster::RasterArgs),
    /// MAVLink bridge: vehicles' telemetry in, reachable landing sites out as rally points.
    Mavlink(mavlink::MavlinkArgs),
    /// The live fleet: simulated aircraft reporting to a server.
    Fleet(fleet::FleetArgs),
}

/// A CLI failure, mapped to the process exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: names the flag or the file and line, and the allowed range. Exit code 2.
    #[error("{0}")]
    Usage(String),
    /// A failure that is not the caller's input (I/O, database, ...). Exit code 1.
    #[error(transparent)]
    Other(#[from] anyhow::Error),
}

impl CliError {
    /// A usage error from anything printable.
    pub fn usage(msg: impl Into<String>) -> Self {
        CliError::Usage(msg.into())
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Other(_) => 1,
        }
    }
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Import(args) => import::run(args),
        Command::Sites(args) => sites::run(args),
        Command::Serve(args) => serve::run(args),
        Command::Footprint(a) => footprint::run(&a),
        Command::Reach(a) => reach::run(&a),
        Command::Circuit(a) => circuit::run(&a),
        Command::Polar(a) => polar::run(&a),
        Command::Raster(a) => raster::run(&a),
        Command::Mavlink(args) => mavlink::run(args),
        Command::Fleet(a) => fleet::run(&a),
    }
}
