//! The MAVLink mission-upload protocol for one vehicle's rally points, as the sending side:
//! MISSION_COUNT (mission_type RALLY), then one MISSION_ITEM_INT per MISSION_REQUEST_INT (or
//! the older MISSION_REQUEST) the vehicle sends, until its MISSION_ACK. The last message is sent
//! again when the vehicle says nothing for [`RESEND_AFTER`], at most [`MAX_RESENDS`] times
//! (the protocol's default timeout and retries). Pure: the caller passes the time and sends
//! what comes back.
//!
//! Each rally point is MAV_CMD_NAV_RALLY_POINT at a circuit join point, in MAV_FRAME_GLOBAL_INT:
//! latitude and longitude in degE7, altitude in metres AMSL (the join altitude).

use std::time::{Duration, Instant};

use mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MISSION_COUNT_DATA,
    MISSION_ITEM_INT_DATA,
};

/// Silence after which the last message is sent again (the mission protocol's 1500 ms).
pub const RESEND_AFTER: Duration = Duration::from_millis(1500);
/// Resends of one message before the upload fails (the mission protocol's 5 retries).
pub const MAX_RESENDS: u32 = 5;

/// The rally points' frame: MAV_FRAME_GLOBAL_INT, altitude AMSL. Superseded in 2024 by its
/// synonym MAV_FRAME_GLOBAL, it is the name every autopilot that takes absolute rally
/// altitudes understands.
#[allow(deprecated)]
pub const GLOBAL_INT: MavFrame = MavFrame::MAV_FRAME_GLOBAL_INT;

/// One rally point as it is sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RallyPoint {
    /// Latitude, degE7.
    pub lat_e7: i32,
    /// Longitude, degE7.
    pub lon_e7: i32,
    /// Altitude, m AMSL.
    pub alt_m: f32,
}

impl RallyPoint {
    /// The point at `lat_deg`, `lon_deg` (rounded to degE7) and `alt_m` AMSL.
    pub fn new(lat_deg: f64, lon_deg: f64, alt_m: f64) -> RallyPoint {
        RallyPoint {
            lat_e7: (lat_deg * 1e7).round() as i32,
            lon_e7: (lon_deg * 1e7).round() as i32,
            alt_m: alt_m as f32,
        }
    }
}

/// The system and component an upload is addressed to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    /// System id.
    pub system: u8,
    /// Component id (the autopilot's).
    pub component: u8,
}

/// How an upload ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// MISSION_ACK ACCEPTED after every item was sent.
    Accepted,
    /// MISSION_ACK with this error, or ACCEPTED before every item was asked for.
    Rejected(MavMissionResult),
    /// No answer after [`MAX_RESENDS`] resends.
    TimedOut,
}

/// What the upload needs next.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Send this message.
    Send(Box<MavMessage>),
    /// Nothing to do yet.
    Wait,
    /// The upload is over.
    Done(Outcome),
}

/// One upload in progress.
#[derive(Debug, Clone)]
pub struct Upload {
    target: Target,
    points: Vec<RallyPoint>,
    last: MavMessage,
    last_at: Instant,
    resends: u32,
    requested: Vec<bool>,
    total_resends: u32,
}

impl Upload {
    /// Start uploading `points` to `target` at `now`: the MISSION_COUNT to send first.
    pub fn start(target: Target, points: Vec<RallyPoint>, now: Instant) -> (Upload, MavMessage) {
        let count = MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: points.len() as u16,
            target_system: target.system,
            target_component: target.component,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
            opaque_id: 0,
        });
        let upload = Upload {
            target,
            requested: vec![false; points.len()],
            points,
            last: count.clone(),
            last_at: now,
            resends: 0,
            total_resends: 0,
        };
        (upload, count)
    }

    /// Who it goes to.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The points being uploaded.
    pub fn points(&self) -> &[RallyPoint] {
        &self.points
    }

    /// Messages sent again so far.
    pub fn total_resends(&self) -> u32 {
        self.total_resends
    }

    /// The vehicle asked for item `seq` at `now`: the item, or nothing for a sequence number
    /// outside the upload.
    pub fn on_request(&mut self, seq: u16, now: Instant) -> Option<MavMessage> {
        let point = *self.points.get(seq as usize)?;
        self.requested[seq as usize] = true;
        let item = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 0.0,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: point.lat_e7,
            y: point.lon_e7,
            z: point.alt_m,
            seq,
            command: MavCmd::MAV_CMD_NAV_RALLY_POINT,
            target_system: self.target.system,
            target_component: self.target.component,
            frame: GLOBAL_INT,
            current: 0,
            autocontinue: 0,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
        });
        self.last = item.clone();
        self.last_at = now;
        self.resends = 0;
        Some(item)
    }

    /// The vehicle's MISSION_ACK: how the upload ended.
    pub fn on_ack(&self, result: MavMissionResult) -> Outcome {
        match result {
            MavMissionResult::MAV_MISSION_ACCEPTED if self.requested.iter().all(|&r| r) => {
                Outcome::Accepted
            }
            MavMissionResult::MAV_MISSION_ACCEPTED => {
                Outcome::Rejected(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)
            }
            other => Outcome::Rejected(other),
        }
    }

    /// The time is `now`: resend the last message after [`RESEND_AFTER`] of silence, give up
    /// after [`MAX_RESENDS`].
    pub fn on_tick(&mut self, now: Instant) -> Step {
        if now.saturating_duration_since(self.last_at) < RESEND_AFTER {
            return Step::Wait;
        }
        if self.resends >= MAX_RESENDS {
            return Step::Done(Outcome::TimedOut);
        }
        self.resends += 1;
        self.total_resends += 1;
        self.last_at = now;
        Step::Send(Box::new(self.last.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Target = Target {
        system: 1,
        component: 1,
    };

    fn points() -> Vec<RallyPoint> {
        vec![
            RallyPoint::new(52.8311, -1.3281, 398.3),
            RallyPoint::new(52.92, -1.08, 194.0),
        ]
    }

    #[test]
    fn a_rally_point_is_rounded_to_dege7_in_metres_amsl() {
        let p = RallyPoint::new(52.883_104_96, -1.328_115_04, 398.25);
        assert_eq!((p.lat_e7, p.lon_e7), (528_831_050, -13_281_150));
        assert_eq!(p.alt_m, 398.25_f32);
    }

    #[test]
    fn count_then_each_requested_item_then_the_ack_completes_the_upload() {
        let t0 = Instant::now();
        let (mut up, count) = Upload::start(T, points(), t0);
        let MavMessage::MISSION_COUNT(c) = count else {
            panic!("{count:?}")
        };
        assert_eq!(c.count, 2);
        assert_eq!(c.mission_type, MavMissionType::MAV_MISSION_TYPE_RALLY);
        for seq in 0..2 {
            let Some(MavMessage::MISSION_ITEM_INT(item)) = up.on_request(seq, t0) else {
                panic!("no item {seq}")
            };
            assert_eq!(item.seq, seq);
            assert_eq!(item.command, MavCmd::MAV_CMD_NAV_RALLY_POINT);
            assert_eq!(item.frame as u8, 5, "MAV_FRAME_GLOBAL_INT");
            assert_eq!(item.mission_type, MavMissionType::MAV_MISSION_TYPE_RALLY);
            assert_eq!((item.x, item.y, item.z), {
                let p = points()[seq as usize];
                (p.lat_e7, p.lon_e7, p.alt_m)
            });
        }
        assert!(up.on_request(2, t0).is_none());
        assert_eq!(
            up.on_ack(MavMissionResult::MAV_MISSION_ACCEPTED),
            Outcome::Accepted
        );
    }

    #[test]
    fn an_early_accept_or_an_error_ack_is_a_rejection() {
        let t0 = Instant::now();
        let (mut up, _) = Upload::start(T, points(), t0);
        up.on_request(0, t0);
        assert_eq!(
            up.on_ack(MavMissionResult::MAV_MISSION_ACCEPTED),
            Outcome::Rejected(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)
        );
        assert_eq!(
            up.on_ack(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME),
            Outcome::Rejected(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME)
        );
    }

    #[test]
    fn silence_resends_the_last_message_five_times_then_times_out() {
        let t0 = Instant::now();
        let (mut up, count) = Upload::start(T, points(), t0);
        assert_eq!(up.on_tick(t0 + Duration::from_millis(1000)), Step::Wait);
        let mut t = t0;
        for _ in 0..MAX_RESENDS {
            t += RESEND_AFTER;
            assert_eq!(up.on_tick(t), Step::Send(Box::new(count.clone())));
        }
        t += RESEND_AFTER;
        assert_eq!(up.on_tick(t), Step::Done(Outcome::TimedOut));
        assert_eq!(up.total_resends(), MAX_RESENDS);
        // A request restarts the count and becomes the message resent.
        let (mut up, _) = Upload::start(T, points(), t0);
        let item = up.on_request(1, t0 + RESEND_AFTER).unwrap();
        assert_eq!(
            up.on_tick(t0 + RESEND_AFTER * 2),
            Step::Send(Box::new(item))
        );
    }
}
