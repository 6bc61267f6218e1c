//! `reachmap fleet simulate`: simulated aircraft flying closed routes between real airfields of
//! the shipped East Midlands area, each reporting its position to a server's
//! `PUT /v1/fleet/{vehicle_id}` every `--interval-ms`, until `--duration-s` has passed. The
//! write key is read from `REACHMAP_API_KEY` (never from the command line). Ends with one JSON
//! line: reports sent, answered, refused, failed, and the PUT latency.

use super::CliError;
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};
use clap::{Args, Subcommand};
use serde_json::json;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// Flags of `reachmap fleet`.
#[derive(Debug, Clone, Args)]
pub struct FleetArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: FleetCommand,
}

/// The `fleet` subcommands.
#[derive(Debug, Clone, Subcommand)]
pub enum FleetCommand {
    /// Fly simulated aircraft over the East Midlands and report them to a server.
    Simulate(SimulateArgs),
}

/// Flags of `reachmap fleet simulate`.
#[derive(Debug, Clone, Args)]
pub struct SimulateArgs {
    /// The server, e.g. http://127.0.0.1:8080.
    #[arg(long)]
    pub server: String,
    /// Simulated aircraft (1 ..= 10000).
    #[arg(long, default_value_t = 20)]
    pub vehicles: usize,
    /// Time between two reports of one aircraft, ms (100 ..= 600000).
    #[arg(long, default_value_t = 1000)]
    pub interval_ms: u64,
    /// Stop after this many seconds (1 ..= 86400).
    #[arg(long, default_value_t = 300)]
    pub duration_s: u64,
    /// Aircraft profile ids, comma-separated; aircraft i flies the (i mod n)-th.
    #[arg(long, default_value = "c182", value_delimiter = ',')]
    pub aircraft: Vec<String>,
    /// Vehicle ids are this prefix and a number.
    #[arg(long, default_value = "SIM-")]
    pub id_prefix: String,
    /// Threads sending the reports (1 ..= 64).
    #[arg(long, default_value_t = 4)]
    pub threads: usize,
}

/// Airfields of the shipped area (aiming points of their main runways, degrees).
const AIRFIELDS: &[(&str, f64, f64)] = &[
    ("EGNX", 52.8310, -1.3281),
    ("EGBN", 52.9200, -1.0792),
    ("Langar", 52.8903, -0.9053),
    ("EGBG", 52.6078, -1.0319),
    ("EGBD", 52.8597, -1.6175),
    ("EGNE", 53.2806, -0.9514),
];

/// Closed routes through those airfields (indices).
const ROUTES: &[&[usize]] = &[&[0, 1, 2, 3], &[4, 0, 3], &[1, 5, 2], &[4, 5, 1, 0]];

/// Centre of the area: positions are flown in its local east/north frame.
const CENTRE: LatLon = LatLon {
    lat_deg: 52.9,
    lon_deg: -1.25,
};

/// One simulated aircraft: its route (local metres), speed, altitude and where it starts.
#[derive(Debug, Clone)]
struct Flight {
    id: String,
    aircraft: String,
    route: Vec<Vec2>,
    length_m: f64,
    ground_mps: f64,
    base_alt_m: f64,
    start_m: f64,
}

/// A position report at `t_s` seconds into the simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Position {
    at: Vec2,
    heading_deg: f64,
    alt_m: f64,
}

impl Flight {
    /// Aircraft `i`'s flight: route `i mod 4` (every other lap of routes reversed), a start
    /// along it, speed and altitude spread evenly (deterministic, no randomness).
    fn new(i: usize, frame: &LocalFrame, args: &SimulateArgs) -> Flight {
        let mut route: Vec<Vec2> = ROUTES[i % ROUTES.len()]
            .iter()
            .map(|&k| {
                let (_, lat, lon) = AIRFIELDS[k];
                frame.to_local(LatLon::new(lat, lon))
            })
            .collect();
        if (i / ROUTES.len()) % 2 == 1 {
            route.reverse();
        }
        let length_m = (0..route.len())
            .map(|k| (route[(k + 1) % route.len()] - route[k]).norm())
            .sum();
        // The golden-ratio sequence spreads the starts evenly along the route.
        let phase = (i as f64 * 0.618_033_988_749_895).fract();
        Flight {
            id: format!("{}{:03}", args.id_prefix, i + 1),
            aircraft: args.aircraft[i % args.aircraft.len()].clone(),
            route,
            length_m,
            ground_mps: 45.0 + (i * 13 % 20) as f64,
            base_alt_m: 450.0 + (i * 7 % 12) as f64 * 120.0,
            start_m: phase * length_m,
        }
    }

    /// Where it is `t_s` seconds in: along the route at its speed, heading along the leg, the
    /// altitude swinging ±150 m about its base over 5 minutes.
    fn at(&self, t_s: f64) -> Position {
        let mut s = (self.start_m + self.ground_mps * t_s).rem_euclid(self.length_m);
        let n = self.route.len();
        for k in 0..n {
            let (a, b) = (self.route[k], self.route[(k + 1) % n]);
            let leg = b - a;
            let len = leg.norm();
            if s <= len || k == n - 1 {
                let f = (s / len).min(1.0);
                return Position {
                    at: a + leg * f,
                    heading_deg: leg.bearing().to_degrees().rem_euclid(360.0),
                    alt_m: self.base_alt_m
                        + 150.0 * (2.0 * std::f64::consts::PI * t_s / 300.0).sin(),
                };
            }
            s -= len;
        }
        Position {
            at: self.route[0],
            heading_deg: 0.0,
            alt_m: self.base_alt_m,
        }
    }
}

/// What one sender thread saw.
#[derive(Debug, Default)]
struct Tally {
    sent: u64,
    ok: u64,
    refused: u64,
    failed: u64,
    latencies_ms: Vec<f64>,
    first_problem: Option<String>,
}

/// Run `reachmap fleet ...`.
pub fn run(args: &FleetArgs) -> Result<(), CliError> {
    match &args.command {
        FleetCommand::Simulate(a) => simulate(a),
    }
}

fn check(flag: &str, value: u64, lo: u64, hi: u64) -> Result<(), CliError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(CliError::usage(format!(
            "--{flag} {value}: allowed {lo} ..= {hi}"
        )))
    }
}

fn simulate(args: &SimulateArgs) -> Result<(), CliError> {
    check("vehicles", args.vehicles as u64, 1, 10_000)?;
    check("interval-ms", args.interval_ms, 100, 600_000)?;
    check("duration-s", args.duration_s, 1, 86_400)?;
    check("threads", args.threads as u64, 1, 64)?;
    let server = args.server.trim_end_matches('/').to_string();
    if !(server.starts_with("http://") || server.starts_with("https://")) {
        return Err(CliError::usage(format!(
            "--server {server}: not an http:// or https:// URL"
        )));
    }
    let key = std::env::var("REACHMAP_API_KEY")
        .ok()
        .filter(|k| !k.is_empty())
        .ok_or_else(|| CliError::usage("REACHMAP_API_KEY: the server's write key is required"))?;
    let frame = LocalFrame::new(CENTRE);
    let flights: Vec<Flight> = (0..args.vehicles)
        .map(|i| Flight::new(i, &frame, args))
        .collect();
    let interval = Duration::from_millis(args.interval_ms);
    let started = Instant::now();
    let stop_at = started + Duration::from_secs(args.duration_s);
    let threads = args.threads.min(flights.len());
    let tallies: Vec<Tally> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let mine: Vec<&Flight> = flights.iter().skip(t).step_by(threads).collect();
                let (server, key, frame) = (&server, &key, &frame);
                scope.spawn(move || fly(&mine, server, key, frame, started, stop_at, interval))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_default())
            .collect()
    });
    let mut all = Tally::default();
    for t in tallies {
        all.sent += t.sent;
        all.ok += t.ok;
        all.refused += t.refused;
        all.failed += t.failed;
        all.latencies_ms.extend(t.latencies_ms);
        all.first_problem = all.first_problem.or(t.first_problem);
    }
    all.latencies_ms.sort_by(f64::total_cmp);
    let pct = |p: f64| {
        let v = &all.latencies_ms;
        (!v.is_empty()).then(|| v[((v.len() - 1) as f64 * p).round() as usize])
    };
    println!(
        "{}",
        json!({
            "vehicles": args.vehicles,
            "seconds": started.elapsed().as_secs_f64(),
            "sent": all.sent, "ok": all.ok, "refused": all.refused, "failed": all.failed,
            "latency_ms": {"p50": pct(0.5), "p99": pct(0.99), "max": pct(1.0)},
            "first_problem": all.first_problem,
        })
    );
    if all.ok == 0 {
        return Err(CliError::Other(anyhow::anyhow!(
            "no report was accepted by {server}: {}",
            all.first_problem.unwrap_or_default()
        )));
    }
    Ok(())
}

/// Report `flights` every `interval` until `stop_at` (one connection, kept alive).
fn fly(
    flights: &[&Flight],
    server: &str,
    key: &str,
    frame: &LocalFrame,
    started: Instant,
    stop_at: Instant,
    interval: Duration,
) -> Tally {
    let agent = ureq::AgentBuilder::new()
        .timeout(Duration::from_secs(30))
        .build();
    let auth = format!("Bearer {key}");
    let mut tally = Tally::default();
    let mut next = started;
    while next < stop_at {
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        }
        let t_s = next.duration_since(started).as_secs_f64();
        for f in flights {
            // Stamped as it is sent: the server measures every age from this.
            let unix_s = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            let p = f.at(t_s);
            let ll = frame.to_latlon(p.at);
            let report = json!({
                "lat": ll.lat_deg, "lon": ll.lon_deg, "alt_m": p.alt_m,
                "heading_deg": p.heading_deg, "aircraft": f.aircraft, "time": unix_s,
            });
            let sent = Instant::now();
            let answer = agent
                .put(&format!("{server}/v1/fleet/{}", f.id))
                .set("Authorization", &auth)
                .send_json(report);
            tally.sent += 1;
            match answer {
                Ok(_) => {
                    tally.ok += 1;
                    tally
                        .latencies_ms
                        .push(sent.elapsed().as_secs_f64() * 1000.0);
                }
                Err(ureq::Error::Status(code, r)) => {
                    tally.refused += 1;
                    let body = r.into_string().unwrap_or_default();
                    tally.first_problem.get_or_insert(format!("{code}: {body}"));
                }
                Err(e) => {
                    tally.failed += 1;
                    tally.first_problem.get_or_insert(e.to_string());
                }
            }
        }
        next += interval;
    }
    tally
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args() -> SimulateArgs {
        SimulateArgs {
            server: "http://127.0.0.1:1".into(),
            vehicles: 8,
            interval_ms: 1000,
            duration_s: 1,
            aircraft: vec!["c182".into(), "ask21".into()],
            id_prefix: "SIM-".into(),
            threads: 1,
        }
    }

    #[test]
    fn a_flight_goes_round_its_route_at_its_speed() {
        let frame = LocalFrame::new(CENTRE);
        let f = Flight::new(0, &frame, &args());
        assert_eq!((f.id.as_str(), f.aircraft.as_str()), ("SIM-001", "c182"));
        // Aircraft 0 starts at the first airfield, EGNX, heading for EGBN.
        let p = f.at(0.0);
        assert!(p.at.norm() > 0.0 && (p.at - f.route[0]).norm() < 1e-9);
        let to_egbn = frame.to_local(LatLon::new(52.9200, -1.0792)) - f.route[0];
        assert!((p.heading_deg - to_egbn.bearing().to_degrees().rem_euclid(360.0)).abs() < 1e-9);
        // 10 s later it is 10 s × its speed along the leg, and one lap later back at the start.
        let moved = (f.at(10.0).at - p.at).norm();
        assert!((moved - 10.0 * f.ground_mps).abs() < 1e-6, "{moved}");
        let lap = f.length_m / f.ground_mps;
        assert!((f.at(lap).at - p.at).norm() < 1e-6);
        // The altitude swings ±150 m about its base with a 300 s period.
        assert!((f.at(75.0).alt_m - (f.base_alt_m + 150.0)).abs() < 1e-9);
        assert!((f.at(300.0).alt_m - f.base_alt_m).abs() < 1e-9);
    }

    #[test]
    fn flights_stay_in_the_area_and_differ() {
        let frame = LocalFrame::new(CENTRE);
        let a = args();
        let flights: Vec<Flight> = (0..8).map(|i| Flight::new(i, &frame, &a)).collect();
        assert_eq!(flights[1].aircraft, "ask21");
        for f in &flights {
            for t in [0.0, 123.0, 4567.0] {
                let ll = frame.to_latlon(f.at(t).at);
                assert!((52.5..53.4).contains(&ll.lat_deg), "{}", ll.lat_deg);
                assert!((-1.7..-0.8).contains(&ll.lon_deg), "{}", ll.lon_deg);
            }
        }
        let starts: Vec<Vec2> = flights.iter().map(|f| f.at(0.0).at).collect();
        for i in 0..starts.len() {
            for j in 0..i {
                assert!((starts[i] - starts[j]).norm() > 100.0, "{i} {j}");
            }
        }
    }
}
