//! The bridge's loop, on one thread: link events and answers arrive on one channel, every
//! `1 / rate_hz` each mapped vehicle with fresh telemetry gets an answer from the solver thread
//! (so a slow answer never delays a message), and each answer that changes the ranked set
//! (past the hysteresis of [`same_ranking`]) starts an upload and a STATUSTEXT. The bridge
//! sends a HEARTBEAT every second as an onboard computer (MAV_TYPE_ONBOARD_CONTROLLER,
//! component 191), so `udpout` peers learn its address. With `--server` each answered state
//! is also pushed to that server's fleet view ([`super::fleet_push`]).

use std::collections::{BTreeMap, BTreeSet};
use std::io;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mavlink::dialects::ardupilotmega::{
    MavAutopilot, MavMessage, MavMissionResult, MavMissionType, MavModeFlag, MavState, MavType,
    HEARTBEAT_DATA,
};
use mavlink::{MavHeader, Message};

use super::answer::{self, best, same_ranking, Answer, AnswerError, Choice};
use super::fleet_push::FleetPush;
use super::frame::{self, Decoded};
use super::glide_speed::{self, GlideSpeed, Poll, Received};
use super::link::{Endpoint, Link, LinkEvent};
use super::metrics::{inc, Metrics};
use super::statustext::{self, Occasion};
use super::telemetry::{Snapshot, Telemetry, Unusable};
use super::upload::{Outcome, Step, Target, Upload};
use crate::http::state::AppState;

/// The bridge's component id: MAV_COMP_ID_ONBOARD_COMPUTER.
pub const COMPONENT_ID: u8 = 191;
/// How often the bridge sends its HEARTBEAT.
const HEARTBEAT_EVERY: Duration = Duration::from_secs(1);
/// Wait after a failed upload before the next one.
const RETRY_AFTER: Duration = Duration::from_secs(5);
/// Longest the loop sleeps before it looks at its timers.
const MAX_WAIT: Duration = Duration::from_millis(50);

/// What the bridge is told at start.
#[derive(Debug, Clone)]
pub struct Config {
    /// The link.
    pub endpoint: Endpoint,
    /// Aircraft profile of a vehicle whose system id `vehicles` does not map.
    pub default_aircraft: Option<String>,
    /// Aircraft profile by system id.
    pub vehicles: BTreeMap<u8, String>,
    /// Rally points uploaded (at most).
    pub rally: usize,
    /// Answers per second per vehicle (at most).
    pub rate_hz: f64,
    /// Inputs older than this are stale: no answer is computed from them.
    pub stale: Duration,
    /// The bridge's own system id.
    pub system_id: u8,
    /// A reachmap server whose fleet view each vehicle state is pushed to.
    pub server: Option<String>,
}

enum Event {
    Link(LinkEvent),
    Answered {
        system: u8,
        result: Result<Answer, AnswerError>,
    },
}

struct Job {
    system: u8,
    aircraft: String,
    snapshot: Snapshot,
    /// The vehicle's configured glide speed, m/s EAS (`None`: the profile's default).
    glide_eas_mps: Option<f64>,
}

/// One vehicle the bridge follows.
struct Vehicle {
    component: u8,
    aircraft: Option<String>,
    telemetry: Telemetry,
    computing: bool,
    latest: Option<(Answer, Instant)>,
    /// Why the last attempt gave no answer (logged when it changes).
    no_answer: Option<String>,
    /// What the vehicle has accepted.
    uploaded: Option<Vec<Choice>>,
    /// What the last STATUSTEXT of a change named.
    announced: Option<Vec<Choice>>,
    upload: Option<(Upload, Vec<Choice>)>,
    /// The newest set, to upload once the one in flight is done.
    pending: Option<Vec<Choice>>,
    retry_at: Option<Instant>,
    /// The engine-failure STATUSTEXT waits for the next answer.
    engine_text_due: bool,
    /// The autopilot's configured glide speed, asked for when the vehicle is found.
    glide: GlideSpeed,
}

/// Run the bridge until the link's reader stops (it does not on its own): `state` answers the
/// reach queries, `metrics` counts.
pub fn run(config: Config, state: Arc<AppState>, metrics: Arc<Metrics>) -> io::Result<()> {
    let (tx, rx) = mpsc::channel();
    let link_tx = tx.clone();
    let link = Link::open(
        &config.endpoint,
        Box::new(move |e| {
            let _ = link_tx.send(Event::Link(e));
        }),
    )?;
    let fleet = config
        .server
        .as_deref()
        .map(|url| FleetPush::start(url, state.config.api_key.clone(), metrics.clone()));
    let jobs = spawn_solver(state.clone(), config.rally, fleet, tx);
    tracing::info!(link = %config.endpoint, system_id = config.system_id, rally = config.rally,
        rate_hz = config.rate_hz, stale_s = config.stale.as_secs_f64(), "MAVLink bridge started");
    let mut bridge = Bridge {
        config,
        state: state.clone(),
        link,
        jobs,
        metrics,
        vehicles: BTreeMap::new(),
        others: BTreeSet::new(),
        unknown_logged: BTreeSet::new(),
        sequence: 0,
        malformed_logged: None,
    };
    bridge.run(rx)
}

/// The thread that answers: one job at a time, each answer sent back as an event; each job's
/// report is pushed to the fleet view first if `fleet` is given.
fn spawn_solver(
    state: Arc<AppState>,
    rally: usize,
    fleet: Option<FleetPush>,
    events: Sender<Event>,
) -> Sender<Job> {
    let (tx, rx) = mpsc::channel::<Job>();
    std::thread::spawn(move || {
        for job in rx {
            let time_s = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            let result = answer::report(
                &state,
                &job.aircraft,
                &job.snapshot,
                job.glide_eas_mps,
                time_s,
            )
            .and_then(|report| {
                if let Some(f) = &fleet {
                    f.push(job.system, report.clone());
                }
                answer::answer(&state, &report, rally)
            });
            if events
                .send(Event::Answered {
                    system: job.system,
                    result,
                })
                .is_err()
            {
                return;
            }
        }
    });
    tx
}

struct Bridge {
    config: Config,
    /// The service state (the aircraft profiles a vehicle's glide speed is checked against).
    state: Arc<AppState>,
    link: Arc<Link>,
    jobs: Sender<Job>,
    metrics: Arc<Metrics>,
    vehicles: BTreeMap<u8, Vehicle>,
    /// Systems that identified as something other than a vehicle (a ground station).
    others: BTreeSet<u8>,
    unknown_logged: BTreeSet<u8>,
    sequence: u8,
    malformed_logged: Option<Instant>,
}

/// Whether a HEARTBEAT's type and autopilot are a vehicle's flight controller.
fn is_vehicle(mavtype: MavType, autopilot: MavAutopilot) -> bool {
    autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID
        && !matches!(
            mavtype,
            MavType::MAV_TYPE_GCS | MavType::MAV_TYPE_ONBOARD_CONTROLLER
        )
}

fn describe(choices: &[Choice]) -> String {
    if choices.is_empty() {
        return "none reachable".to_string();
    }
    choices
        .iter()
        .map(|c| format!("{} rwy {} {:+.0} m", c.site_id, c.runway, c.excess_m))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Bridge {
    fn run(&mut self, rx: Receiver<Event>) -> io::Result<()> {
        let tick = Duration::from_secs_f64(1.0 / self.config.rate_hz);
        let mut next_tick = Instant::now();
        let mut next_heartbeat = Instant::now();
        loop {
            let wait = next_tick
                .min(next_heartbeat)
                .saturating_duration_since(Instant::now())
                .min(MAX_WAIT);
            match rx.recv_timeout(wait) {
                Ok(event) => self.on_event(event, Instant::now()),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(io::Error::other("the link reader stopped"))
                }
            }
            let now = Instant::now();
            self.drive_uploads(now);
            self.drive_glide_speed_requests(now);
            if now >= next_heartbeat {
                self.send(None, &heartbeat());
                next_heartbeat = now + HEARTBEAT_EVERY;
            }
            if now >= next_tick {
                let due: Vec<u8> = self.vehicles.keys().copied().collect();
                for system in due {
                    self.request_answer(system, now);
                }
                next_tick += tick;
                if next_tick < now {
                    next_tick = now + tick;
                }
            }
        }
    }

    fn send(&mut self, to: Option<u8>, message: &MavMessage) {
        let header = MavHeader {
            system_id: u32::from(self.config.system_id),
            component_id: COMPONENT_ID,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        if let Err(e) = self.link.send(to, &frame::encode(header, message)) {
            tracing::debug!(error = %e, message = message.message_name(), "send failed");
        }
    }

    fn on_event(&mut self, event: Event, now: Instant) {
        match event {
            Event::Link(LinkEvent::Up(peer)) => {
                inc(&self.metrics.link_up);
                tracing::info!(%peer, "link up");
            }
            Event::Link(LinkEvent::Down(why)) => {
                inc(&self.metrics.link_down);
                tracing::warn!(%why, "link down");
            }
            Event::Link(LinkEvent::Decoded(d)) => self.on_decoded(d, now),
            Event::Answered { system, result } => self.on_answer(system, result, now),
        }
    }

    fn on_decoded(&mut self, decoded: Decoded, now: Instant) {
        match decoded {
            Decoded::Malformed(why) => {
                self.metrics.malformed.inc(why.name());
                // At most one line a second: a noisy link must not flood the log.
                if self
                    .malformed_logged
                    .is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1))
                {
                    self.malformed_logged = Some(now);
                    tracing::warn!(
                        reason = why.name(),
                        count = self.metrics.malformed.get(why.name()),
                        "malformed MAVLink input dropped"
                    );
                }
            }
            Decoded::UnknownMessage(id) => {
                inc(&self.metrics.unknown_messages);
                tracing::debug!(id, "message id outside the dialect skipped");
            }
            Decoded::Message(header, message) => {
                inc(&self.metrics.frames);
                self.on_message(header, *message, now);
            }
        }
    }

    fn on_message(&mut self, header: MavHeader, message: MavMessage, now: Instant) {
        let Ok(system) = u8::try_from(header.system_id) else {
            inc(&self.metrics.unknown_system);
            return;
        };
        if system == self.config.system_id {
            return;
        }
        match &message {
            MavMessage::HEARTBEAT(hb) if is_vehicle(hb.mavtype, hb.autopilot) => {
                self.vehicle_seen(system, header.component_id)
            }
            MavMessage::HEARTBEAT(_) if !self.vehicles.contains_key(&system) => {
                self.others.insert(system);
            }
            MavMessage::HIGH_LATENCY2(_) => self.vehicle_seen(system, header.component_id),
            _ => {}
        }
        let Some(v) = self.vehicles.get_mut(&system) else {
            if !self.others.contains(&system) {
                inc(&self.metrics.unknown_system);
                if self.unknown_logged.insert(system) {
                    tracing::warn!(
                        system,
                        message = message.message_name(),
                        "messages from a system that has sent no vehicle HEARTBEAT (yet) are ignored"
                    );
                }
            }
            return;
        };
        if v.aircraft.is_none() {
            inc(&self.metrics.unmapped_vehicle);
            return;
        }
        let changed = v.telemetry.on_message(&message, now);
        let ours = self.config.system_id;
        match message {
            MavMessage::MISSION_REQUEST_INT(m)
                if m.target_system == ours
                    && m.mission_type == MavMissionType::MAV_MISSION_TYPE_RALLY =>
            {
                self.on_request(system, m.seq, now)
            }
            // Deprecated since 2020, still sent by older autopilots: answered the same way.
            #[allow(deprecated)]
            MavMessage::MISSION_REQUEST(m)
                if m.target_system == ours
                    && m.mission_type == MavMissionType::MAV_MISSION_TYPE_RALLY =>
            {
                self.on_request(system, m.seq, now)
            }
            MavMessage::MISSION_ACK(m)
                if m.target_system == ours
                    && m.mission_type == MavMissionType::MAV_MISSION_TYPE_RALLY =>
            {
                self.on_ack(system, m.mavtype, now)
            }
            MavMessage::PARAM_VALUE(m) if glide_speed::is_glide_speed(&m) => {
                self.on_glide_speed(system, m.param_value)
            }
            _ => {}
        }
        if changed.engine_failed {
            self.on_engine_failure(system, now);
        }
    }

    fn vehicle_seen(&mut self, system: u8, component: u8) {
        if self.vehicles.contains_key(&system) {
            return;
        }
        self.others.remove(&system);
        let aircraft = self
            .config
            .vehicles
            .get(&system)
            .or(self.config.default_aircraft.as_ref())
            .cloned();
        match &aircraft {
            Some(a) => tracing::info!(system, component, aircraft = %a, "vehicle found"),
            None => tracing::warn!(
                system,
                "vehicle found with no aircraft profile: give --aircraft, or `{system} = \"ID\"` \
                 under [vehicles] in --config; its telemetry is ignored"
            ),
        }
        self.vehicles.insert(
            system,
            Vehicle {
                component,
                aircraft,
                telemetry: Telemetry::default(),
                computing: false,
                latest: None,
                no_answer: None,
                uploaded: None,
                announced: None,
                upload: None,
                pending: None,
                retry_at: None,
                engine_text_due: false,
                glide: GlideSpeed::new(Instant::now()),
            },
        );
    }

    /// Ask each vehicle still unanswered for its configured glide speed when a request is due;
    /// once the tries are over, log that the profile's default is flown.
    fn drive_glide_speed_requests(&mut self, now: Instant) {
        let mut asks = Vec::new();
        for (&system, v) in &mut self.vehicles {
            if v.aircraft.is_none() {
                continue;
            }
            match v.glide.poll(now) {
                Poll::Wait => {}
                Poll::Ask => asks.push((system, v.component)),
                Poll::GaveUp => tracing::warn!(
                    system,
                    param = glide_speed::PARAM_ID,
                    tries = glide_speed::TRIES,
                    "no PARAM_VALUE for the glide speed: the profile's default glide policy is flown"
                ),
            }
        }
        for (system, component) in asks {
            self.send(Some(system), &glide_speed::request(system, component));
        }
    }

    /// The vehicle's PARAM_VALUE of its glide speed: flown if the aircraft's polar can fly it.
    fn on_glide_speed(&mut self, system: u8, value: f32) {
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        let Some(profile) = v.aircraft.as_deref().and_then(|a| self.state.aircraft(a)) else {
            return;
        };
        let param = glide_speed::PARAM_ID;
        match v.glide.on_value(value, profile.polar.speed_range_eas(1.0)) {
            Received::Configured(eas) => tracing::info!(
                system,
                param,
                glide_eas_mps = eas,
                "the vehicle's configured glide speed is flown"
            ),
            Received::Unset => tracing::warn!(
                system,
                param,
                "the vehicle's glide speed is 0 (not configured): the profile's default glide policy is flown"
            ),
            Received::OutOfRange { value, lo, hi } => tracing::warn!(
                system,
                param,
                value,
                "the vehicle's glide speed is outside the polar's range [{lo:.1}, {hi:.1}] m/s EAS: the profile's default glide policy is flown"
            ),
        }
    }

    /// Ask the solver for `system`'s answer if its inputs are fresh and none is being computed;
    /// otherwise count and (when the reason changes) log why not.
    fn request_answer(&mut self, system: u8, now: Instant) {
        let stale = self.config.stale;
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        let Some(aircraft) = v.aircraft.clone() else {
            return;
        };
        // No answer before the glide speed is known (or given up on, at most
        // TRIES × ASK_EVERY): an answer at another speed would be uploaded.
        if v.computing || matches!(v.glide, GlideSpeed::Asking { .. }) {
            return;
        }
        let (snapshot, airspeed) = v.telemetry.snapshot(now, stale);
        if let Some(Unusable::Stale(input, _)) = airspeed {
            self.metrics.stale_inputs.inc(input.name());
        }
        match snapshot {
            Err(unusable) => {
                for u in &unusable {
                    let (Unusable::Missing(input) | Unusable::Stale(input, _)) = u;
                    self.metrics.stale_inputs.inc(input.name());
                }
                let kind: Vec<String> = unusable
                    .iter()
                    .map(|u| match u {
                        Unusable::Missing(i) => format!("{} missing", i.name()),
                        Unusable::Stale(i, _) => format!("{} stale", i.name()),
                    })
                    .collect();
                let kind = kind.join(", ");
                if v.no_answer.as_deref() != Some(kind.as_str()) {
                    let detail: Vec<String> = unusable.iter().map(|u| u.to_string()).collect();
                    tracing::warn!(system, inputs = %detail.join(", "),
                        "no answer from missing or stale telemetry: no rally upload");
                    v.no_answer = Some(kind);
                }
            }
            Ok(snapshot) => {
                v.computing = true;
                let job = Job {
                    system,
                    aircraft,
                    snapshot,
                    glide_eas_mps: v.glide.eas_mps(),
                };
                if self.jobs.send(job).is_err() {
                    tracing::error!("the solver thread stopped");
                }
            }
        }
    }

    fn on_answer(&mut self, system: u8, result: Result<Answer, AnswerError>, now: Instant) {
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        v.computing = false;
        match result {
            Err(e) => {
                inc(&self.metrics.answer_refused);
                let why = e.to_string();
                if v.no_answer.as_deref() != Some(why.as_str()) {
                    tracing::warn!(system, reason = %why, "no answer for this state");
                    v.no_answer = Some(why);
                }
            }
            Ok(a) => {
                inc(&self.metrics.answers);
                if v.no_answer.take().is_some() {
                    tracing::info!(system, "answers again");
                }
                let due = std::mem::take(&mut v.engine_text_due);
                v.latest = Some((a, now));
                if due {
                    self.engine_text(system);
                }
                self.consider_upload(system, now);
            }
        }
    }

    /// Start an upload (or queue one) if the latest answer changed the ranked set.
    fn consider_upload(&mut self, system: u8, now: Instant) {
        let rally = self.config.rally;
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        if v.retry_at.is_some_and(|t| now < t) {
            return;
        }
        v.retry_at = None;
        let Some((latest, _)) = &v.latest else {
            return;
        };
        let reference = v
            .pending
            .as_ref()
            .or(v.upload.as_ref().map(|(_, c)| c))
            .or(v.uploaded.as_ref());
        if reference.is_some_and(|r| same_ranking(r, &latest.choices, rally)) {
            return;
        }
        let next = best(latest, rally);
        if v.announced.as_ref() != Some(&next) {
            v.announced = Some(next.clone());
            let text = statustext::text(next.first(), Occasion::Changed);
            tracing::info!(system, solver = latest.solver, airspeed = latest.used_airspeed,
                ranked = %describe(&next), "reachable set changed");
            self.metrics.statustexts.inc("changed");
            self.send(Some(system), &statustext::message(&text, Occasion::Changed));
        }
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        if v.upload.is_some() {
            v.pending = Some(next);
        } else {
            self.start_upload(system, next, now);
        }
    }

    fn start_upload(&mut self, system: u8, choices: Vec<Choice>, now: Instant) {
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        let target = Target {
            system,
            component: v.component,
        };
        let points = choices.iter().map(|c| c.point).collect();
        let (upload, count) = Upload::start(target, points, now);
        tracing::info!(system, points = choices.len(), "uploading rally points");
        v.upload = Some((upload, choices));
        self.send(Some(system), &count);
    }

    fn on_request(&mut self, system: u8, seq: u16, now: Instant) {
        let Some((upload, _)) = self
            .vehicles
            .get_mut(&system)
            .and_then(|v| v.upload.as_mut())
        else {
            tracing::debug!(system, seq, "rally item asked for outside an upload");
            return;
        };
        match upload.on_request(seq, now) {
            Some(item) => self.send(Some(system), &item),
            None => tracing::warn!(
                system,
                seq,
                count = upload.points().len(),
                "vehicle asked for a rally item the upload does not have"
            ),
        }
    }

    fn on_ack(&mut self, system: u8, result: MavMissionResult, now: Instant) {
        let Some((upload, choices)) = self.vehicles.get_mut(&system).and_then(|v| v.upload.take())
        else {
            tracing::debug!(system, ?result, "rally MISSION_ACK outside an upload");
            return;
        };
        let outcome = upload.on_ack(result);
        self.finish(system, outcome, choices, now);
    }

    fn drive_uploads(&mut self, now: Instant) {
        let systems: Vec<u8> = self
            .vehicles
            .iter()
            .filter(|(_, v)| v.upload.is_some())
            .map(|(s, _)| *s)
            .collect();
        for system in systems {
            let Some(v) = self.vehicles.get_mut(&system) else {
                continue;
            };
            let Some((upload, _)) = v.upload.as_mut() else {
                continue;
            };
            match upload.on_tick(now) {
                Step::Wait => {}
                Step::Send(m) => {
                    inc(&self.metrics.upload_resends);
                    tracing::debug!(system, message = m.message_name(), "resent after silence");
                    self.send(Some(system), &m);
                }
                Step::Done(outcome) => {
                    if let Some((_, choices)) = v.upload.take() {
                        self.finish(system, outcome, choices, now);
                    }
                }
            }
        }
    }

    fn finish(&mut self, system: u8, outcome: Outcome, choices: Vec<Choice>, now: Instant) {
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        match outcome {
            Outcome::Accepted => {
                self.metrics.uploads.inc("accepted");
                tracing::info!(system, ranked = %describe(&choices), "rally points accepted");
                v.uploaded = Some(choices);
                if let Some(next) = v.pending.take() {
                    self.start_upload(system, next, now);
                }
            }
            Outcome::Rejected(result) => {
                self.metrics.uploads.inc("rejected");
                tracing::warn!(system, ?result, "rally upload rejected by the vehicle");
                v.pending = None;
                v.retry_at = Some(now + RETRY_AFTER);
            }
            Outcome::TimedOut => {
                self.metrics.uploads.inc("timed_out");
                tracing::warn!(
                    system,
                    "rally upload timed out: the vehicle stopped answering"
                );
                v.pending = None;
                v.retry_at = Some(now + RETRY_AFTER);
            }
        }
    }

    /// HIGH_LATENCY2 reports the engine failed: the STATUSTEXT at once from the latest answer
    /// if it is younger than the stale age, else with the next answer (asked for now).
    fn on_engine_failure(&mut self, system: u8, now: Instant) {
        tracing::warn!(system, "HIGH_LATENCY2 reports the engine failed");
        let stale = self.config.stale;
        let Some(v) = self.vehicles.get_mut(&system) else {
            return;
        };
        let recent = v
            .latest
            .as_ref()
            .is_some_and(|(_, at)| now.saturating_duration_since(*at) <= stale);
        if recent {
            self.engine_text(system);
        } else {
            v.engine_text_due = true;
        }
        self.request_answer(system, now);
    }

    fn engine_text(&mut self, system: u8) {
        let Some((latest, _)) = self.vehicles.get(&system).and_then(|v| v.latest.as_ref()) else {
            return;
        };
        let text = statustext::text(latest.choices.first(), Occasion::EngineFailed);
        tracing::warn!(system, %text, "engine failure STATUSTEXT");
        self.metrics.statustexts.inc("engine_failed");
        self.send(
            Some(system),
            &statustext::message(&text, Occasion::EngineFailed),
        );
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}
