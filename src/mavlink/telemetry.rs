//! One vehicle's telemetry as the bridge last heard it, each input with the time it arrived:
//! position, AMSL altitude and heading (GLOBAL_POSITION_INT or HIGH_LATENCY2), airspeed
//! (VFR_HUD or HIGH_LATENCY2, taken as EAS), the vehicle's wind estimate (WIND, WIND_COV or
//! HIGH_LATENCY2) and HIGH_LATENCY2's failure flags. A [`Snapshot`] is only made of inputs
//! younger than the stale age; otherwise the missing and stale ones are named.

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{HlFailureFlag, MavMessage};

/// GLOBAL_POSITION_INT's `hdg` when the heading is unknown.
const HEADING_UNKNOWN: u16 = u16::MAX;
/// Slowest ground speed whose track stands in for an unknown heading, m/s.
const MIN_TRACK_SPEED_MPS: f64 = 1.0;

/// Where the aircraft is and where it points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// Latitude, degrees.
    pub lat_deg: f64,
    /// Longitude, degrees.
    pub lon_deg: f64,
    /// Altitude, m AMSL.
    pub alt_m: f64,
    /// Heading, degrees true in [0, 360).
    pub heading_deg: f64,
}

/// The vehicle's wind estimate in the meteorological form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindEstimate {
    /// Direction the wind comes from, degrees true in [0, 360).
    pub from_deg: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// A value and when it arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Timed<T> {
    value: T,
    at: Instant,
    source: &'static str,
}

/// The inputs an answer needs, by name (logs and metric labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Input {
    /// Position, altitude and heading.
    Position,
    /// The wind estimate.
    Wind,
    /// The airspeed (optional: without it the answer starts at the speed to fly).
    Airspeed,
}

impl Input {
    /// The name in logs and metrics.
    pub fn name(self) -> &'static str {
        match self {
            Input::Position => "position",
            Input::Wind => "wind",
            Input::Airspeed => "airspeed",
        }
    }
}

/// Why an input cannot be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unusable {
    /// Never received (or never with a valid value).
    Missing(Input),
    /// Last received this long ago, older than the stale age.
    Stale(Input, Duration),
}

impl std::fmt::Display for Unusable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unusable::Missing(i) => write!(f, "{} missing", i.name()),
            Unusable::Stale(i, age) => {
                write!(f, "{} stale ({:.1} s old)", i.name(), age.as_secs_f64())
            }
        }
    }
}

/// Fresh inputs for one answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    /// Position, altitude and heading.
    pub position: Position,
    /// The wind estimate.
    pub wind: WindEstimate,
    /// The airspeed, m/s EAS, if fresh.
    pub eas_mps: Option<f64>,
}

/// What a message changed, for the bridge to act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Changed {
    /// HIGH_LATENCY2 now reports the engine failed and the last one did not.
    pub engine_failed: bool,
}

/// One vehicle's telemetry.
#[derive(Debug, Clone, Default)]
pub struct Telemetry {
    position: Option<Timed<Position>>,
    wind: Option<Timed<WindEstimate>>,
    airspeed: Option<Timed<f64>>,
    engine_failed: bool,
}

impl Telemetry {
    /// Take in `message` received at `now`; other messages are ignored.
    pub fn on_message(&mut self, message: &MavMessage, now: Instant) -> Changed {
        let mut changed = Changed::default();
        match message {
            MavMessage::GLOBAL_POSITION_INT(m) => {
                let heading = if m.hdg != HEADING_UNKNOWN {
                    Some(f64::from(m.hdg) / 100.0)
                } else {
                    track_deg(f64::from(m.vx) / 100.0, f64::from(m.vy) / 100.0)
                };
                if let Some(heading_deg) = heading {
                    self.position = timed(
                        Position {
                            lat_deg: f64::from(m.lat) * 1e-7,
                            lon_deg: f64::from(m.lon) * 1e-7,
                            alt_m: f64::from(m.alt) / 1000.0,
                            heading_deg: wrap_deg(heading_deg),
                        },
                        now,
                        "GLOBAL_POSITION_INT",
                    );
                }
            }
            MavMessage::VFR_HUD(m) if m.airspeed.is_finite() && m.airspeed >= 0.0 => {
                self.airspeed = timed(f64::from(m.airspeed), now, "VFR_HUD");
            }
            MavMessage::WIND(m) => {
                if let Some(w) = wind(f64::from(m.direction), f64::from(m.speed)) {
                    self.wind = timed(w, now, "WIND");
                }
            }
            MavMessage::WIND_COV(m) => {
                if let Some(w) = wind_from_velocity(f64::from(m.wind_x), f64::from(m.wind_y)) {
                    self.wind = timed(w, now, "WIND_COV");
                }
            }
            MavMessage::HIGH_LATENCY2(m) => {
                self.position = timed(
                    Position {
                        lat_deg: f64::from(m.latitude) * 1e-7,
                        lon_deg: f64::from(m.longitude) * 1e-7,
                        alt_m: f64::from(m.altitude),
                        heading_deg: wrap_deg(f64::from(m.heading) * 2.0),
                    },
                    now,
                    "HIGH_LATENCY2",
                );
                self.airspeed = timed(f64::from(m.airspeed) / 5.0, now, "HIGH_LATENCY2");
                if let Some(w) = wind(
                    f64::from(m.wind_heading) * 2.0,
                    f64::from(m.windspeed) / 5.0,
                ) {
                    self.wind = timed(w, now, "HIGH_LATENCY2");
                }
                let failed = m
                    .failure_flags
                    .contains(HlFailureFlag::HL_FAILURE_FLAG_ENGINE);
                changed.engine_failed = failed && !self.engine_failed;
                self.engine_failed = failed;
            }
            _ => {}
        }
        changed
    }

    /// Whether the last HIGH_LATENCY2 reported the engine failed.
    pub fn engine_failed(&self) -> bool {
        self.engine_failed
    }

    /// The inputs at `now` if position and wind are younger than `stale` (the airspeed is used
    /// only if it is too), else every required input that is missing or stale; the optional
    /// airspeed's state comes with either.
    pub fn snapshot(
        &self,
        now: Instant,
        stale: Duration,
    ) -> (Result<Snapshot, Vec<Unusable>>, Option<Unusable>) {
        let position = fresh(&self.position, Input::Position, now, stale);
        let wind = fresh(&self.wind, Input::Wind, now, stale);
        let airspeed = fresh(&self.airspeed, Input::Airspeed, now, stale);
        let airspeed_problem = airspeed.as_ref().err().copied();
        let snapshot = match (position, wind) {
            (Ok(position), Ok(wind)) => Ok(Snapshot {
                position,
                wind,
                eas_mps: airspeed.ok(),
            }),
            (p, w) => Err([p.err(), w.err()].into_iter().flatten().collect()),
        };
        (snapshot, airspeed_problem)
    }

    /// Which message each input last came from (for the log).
    pub fn sources(&self) -> [(Input, Option<&'static str>); 3] {
        [
            (Input::Position, self.position.map(|t| t.source)),
            (Input::Wind, self.wind.map(|t| t.source)),
            (Input::Airspeed, self.airspeed.map(|t| t.source)),
        ]
    }
}

fn timed<T>(value: T, at: Instant, source: &'static str) -> Option<Timed<T>> {
    Some(Timed { value, at, source })
}

fn fresh<T: Copy>(
    t: &Option<Timed<T>>,
    input: Input,
    now: Instant,
    stale: Duration,
) -> Result<T, Unusable> {
    let t = t.ok_or(Unusable::Missing(input))?;
    let age = now.saturating_duration_since(t.at);
    if age > stale {
        Err(Unusable::Stale(input, age))
    } else {
        Ok(t.value)
    }
}

/// `deg` in [0, 360).
fn wrap_deg(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// The ground track of a north/east velocity, degrees true; none below
/// [`MIN_TRACK_SPEED_MPS`].
fn track_deg(north_mps: f64, east_mps: f64) -> Option<f64> {
    (north_mps.hypot(east_mps) >= MIN_TRACK_SPEED_MPS)
        .then(|| wrap_deg(east_mps.atan2(north_mps).to_degrees()))
}

/// A wind given as from-direction and speed, if both are finite (speed ≥ 0).
fn wind(from_deg: f64, speed_mps: f64) -> Option<WindEstimate> {
    (from_deg.is_finite() && speed_mps.is_finite() && speed_mps >= 0.0).then(|| WindEstimate {
        from_deg: wrap_deg(from_deg),
        speed_mps,
    })
}

/// A wind given as the air's velocity north and east (WIND_COV's NED `wind_x`, `wind_y`): it
/// comes from the opposite direction.
fn wind_from_velocity(north_mps: f64, east_mps: f64) -> Option<WindEstimate> {
    if !(north_mps.is_finite() && east_mps.is_finite()) {
        return None;
    }
    let speed_mps = north_mps.hypot(east_mps);
    let from_deg = if speed_mps > 0.0 {
        (-east_mps).atan2(-north_mps).to_degrees()
    } else {
        0.0
    };
    wind(from_deg, speed_mps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{
        MavAutopilot, MavType, GLOBAL_POSITION_INT_DATA, HIGH_LATENCY2_DATA, VFR_HUD_DATA,
        WIND_COV_DATA, WIND_DATA,
    };

    fn gpi(hdg: u16, vx: i16, vy: i16) -> MavMessage {
        MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: 0,
            lat: 528_849_090,
            lon: -13_281_150,
            alt: 1_088_000,
            relative_alt: 995_000,
            vx,
            vy,
            vz: 0,
            hdg,
        })
    }

    #[test]
    fn global_position_int_gives_degrees_metres_amsl_and_the_heading_or_the_track() {
        let now = Instant::now();
        let mut t = Telemetry::default();
        t.on_message(&gpi(27_050, 0, 0), now);
        let p = t.position.unwrap().value;
        assert_eq!(p.lat_deg, 528_849_090.0 * 1e-7);
        assert_eq!(p.lon_deg, -13_281_150.0 * 1e-7);
        assert_eq!(p.alt_m, 1088.0);
        assert_eq!(p.heading_deg, 270.5);
        // Unknown heading: the track of 30 m/s north, 30 m/s east is 045°.
        t.on_message(&gpi(HEADING_UNKNOWN, 3000, 3000), now);
        assert!((t.position.unwrap().value.heading_deg - 45.0).abs() < 1e-12);
        // Unknown heading and too slow for a track: the position is not updated.
        let before = t.position;
        t.on_message(&gpi(HEADING_UNKNOWN, 50, 0), now);
        assert_eq!(t.position, before);
    }

    #[test]
    fn the_winds_are_converted_to_the_direction_they_come_from() {
        let now = Instant::now();
        let mut t = Telemetry::default();
        t.on_message(
            &MavMessage::WIND(WIND_DATA {
                direction: -90.0,
                speed: 5.0,
                speed_z: 0.0,
            }),
            now,
        );
        assert_eq!(
            t.wind.unwrap().value,
            WindEstimate {
                from_deg: 270.0,
                speed_mps: 5.0
            }
        );
        // Air moving 3 m/s south and 4 m/s west comes from the north-east: atan(4/3) = 53.13°.
        t.on_message(
            &MavMessage::WIND_COV(WIND_COV_DATA {
                wind_x: -3.0,
                wind_y: -4.0,
                ..Default::default()
            }),
            now,
        );
        let w = t.wind.unwrap().value;
        assert!((w.from_deg - 53.130_102_354_155_98).abs() < 1e-9, "{w:?}");
        assert!((w.speed_mps - 5.0).abs() < 1e-12);
        // NaN (unknown) leaves the last estimate.
        t.on_message(
            &MavMessage::WIND_COV(WIND_COV_DATA {
                wind_x: f32::NAN,
                wind_y: 1.0,
                ..Default::default()
            }),
            now,
        );
        assert_eq!(t.wind.unwrap().value, w);
    }

    fn hl2(flags: HlFailureFlag) -> MavMessage {
        MavMessage::HIGH_LATENCY2(HIGH_LATENCY2_DATA {
            latitude: 528_849_090,
            longitude: -13_281_150,
            altitude: 1088,
            heading: 45,
            airspeed: 225,
            windspeed: 26,
            wind_heading: 135,
            failure_flags: flags,
            mavtype: MavType::MAV_TYPE_FIXED_WING,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            ..Default::default()
        })
    }

    #[test]
    fn high_latency2_scales_its_fields_and_reports_the_engine_failure_once() {
        let now = Instant::now();
        let mut t = Telemetry::default();
        assert!(
            !t.on_message(&hl2(HlFailureFlag::empty()), now)
                .engine_failed
        );
        let (snap, airspeed) = t.snapshot(now, Duration::from_secs(5));
        let snap = snap.unwrap();
        assert_eq!(airspeed, None);
        // heading 45 × 2°, airspeed 225 / 5 m/s, wind 26 / 5 m/s from 135 × 2°.
        assert_eq!(snap.position.heading_deg, 90.0);
        assert_eq!(snap.position.alt_m, 1088.0);
        assert_eq!(snap.eas_mps, Some(45.0));
        assert_eq!(snap.wind.from_deg, 270.0);
        assert!((snap.wind.speed_mps - 5.2).abs() < 1e-12);
        assert!(
            t.on_message(&hl2(HlFailureFlag::HL_FAILURE_FLAG_ENGINE), now)
                .engine_failed
        );
        assert!(
            !t.on_message(&hl2(HlFailureFlag::HL_FAILURE_FLAG_ENGINE), now)
                .engine_failed
        );
        assert!(t.engine_failed());
    }

    #[test]
    fn stale_and_missing_inputs_are_named_and_give_no_snapshot() {
        let t0 = Instant::now();
        let stale = Duration::from_secs(2);
        let mut t = Telemetry::default();
        let (snap, airspeed) = t.snapshot(t0, stale);
        assert_eq!(
            snap.unwrap_err(),
            [
                Unusable::Missing(Input::Position),
                Unusable::Missing(Input::Wind)
            ]
        );
        assert_eq!(airspeed, Some(Unusable::Missing(Input::Airspeed)));
        t.on_message(&gpi(0, 0, 0), t0);
        t.on_message(
            &MavMessage::WIND(WIND_DATA {
                direction: 270.0,
                speed: 5.0,
                speed_z: 0.0,
            }),
            t0,
        );
        t.on_message(
            &MavMessage::VFR_HUD(VFR_HUD_DATA {
                airspeed: 45.0,
                ..Default::default()
            }),
            t0,
        );
        let later = t0 + Duration::from_secs(3);
        t.on_message(&gpi(0, 0, 0), later);
        let (snap, airspeed) = t.snapshot(later, stale);
        let err = snap.unwrap_err();
        assert!(
            matches!(err[..], [Unusable::Stale(Input::Wind, age)] if age == Duration::from_secs(3)),
            "{err:?}"
        );
        assert!(matches!(
            airspeed,
            Some(Unusable::Stale(Input::Airspeed, _))
        ));
        assert_eq!(err[0].to_string(), "wind stale (3.0 s old)");
    }
}
