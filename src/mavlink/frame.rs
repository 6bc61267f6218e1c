//! MAVLink 1 and 2 framing of a byte stream or datagram: every frame is checked (length,
//! incompatibility flags, CRC with the message's CRC_EXTRA) and decoded in the ardupilotmega
//! dialect (a superset of common), and every byte that is not part of a good frame is reported,
//! so malformed input is counted instead of silently skipped. Encoding is the crate's.

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{calculate_crc, MavHeader, MavlinkVersion, Message};

/// MAVLink 1 start byte.
const STX_V1: u8 = 0xFE;
/// MAVLink 2 start byte.
const STX_V2: u8 = 0xFD;
/// MAVLink 2 incompatibility flag: the frame carries a 13-byte signature.
const IFLAG_SIGNED: u8 = 0x01;
/// MAVLink 2 signature length.
const SIGNATURE_LEN: usize = 13;

/// Why bytes were not a good frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Malformed {
    /// Bytes before a start byte (line noise, another protocol).
    Garbage,
    /// A frame whose checksum does not match its bytes.
    Crc,
    /// A MAVLink 2 frame with incompatibility flags this bridge does not implement.
    Flags,
    /// A frame whose payload does not decode as its message.
    Payload,
    /// A datagram that ended inside a frame.
    Truncated,
}

impl Malformed {
    /// The name in logs and metrics.
    pub fn name(self) -> &'static str {
        match self {
            Malformed::Garbage => "garbage",
            Malformed::Crc => "crc",
            Malformed::Flags => "flags",
            Malformed::Payload => "payload",
            Malformed::Truncated => "truncated",
        }
    }
}

/// One thing found in the bytes.
#[derive(Debug, Clone)]
pub enum Decoded {
    /// A good frame and its message.
    Message(MavHeader, Box<MavMessage>),
    /// A well-framed message id the dialect does not know (skipped: its CRC cannot be checked).
    UnknownMessage(u32),
    /// Bytes that were not a good frame.
    Malformed(Malformed),
}

/// Frames out of bytes pushed in pieces (a stream) or whole (a datagram).
#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8>,
}

impl Decoder {
    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Drop buffered bytes (the link was reconnected).
    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Everything decodable now. With `datagram_end` the buffer is the end of a datagram: a
    /// partial frame left over is [`Malformed::Truncated`]; otherwise it waits for more bytes.
    pub fn drain(&mut self, datagram_end: bool) -> Vec<Decoded> {
        let mut out = Vec::new();
        let mut at = 0;
        while at < self.buf.len() {
            let rest = &self.buf[at..];
            let Some(stx) = rest.iter().position(|&b| b == STX_V1 || b == STX_V2) else {
                out.push(Decoded::Malformed(Malformed::Garbage));
                at = self.buf.len();
                break;
            };
            if stx > 0 {
                out.push(Decoded::Malformed(Malformed::Garbage));
                at += stx;
                continue;
            }
            match frame(rest) {
                Frame::Incomplete => break,
                Frame::Bad(why) => {
                    // Resynchronise on the next start byte: this one may have been noise.
                    out.push(Decoded::Malformed(why));
                    at += 1;
                }
                Frame::Unknown { id, len } => {
                    out.push(Decoded::UnknownMessage(id));
                    at += len;
                }
                Frame::Good {
                    header,
                    message,
                    len,
                } => {
                    out.push(Decoded::Message(header, message));
                    at += len;
                }
            }
        }
        self.buf.drain(..at);
        if datagram_end && !self.buf.is_empty() {
            out.push(Decoded::Malformed(Malformed::Truncated));
            self.buf.clear();
        }
        out
    }
}

enum Frame {
    Incomplete,
    Bad(Malformed),
    Unknown {
        id: u32,
        len: usize,
    },
    Good {
        header: MavHeader,
        message: Box<MavMessage>,
        len: usize,
    },
}

/// The frame at the start of `b` (whose first byte is a start byte).
fn frame(b: &[u8]) -> Frame {
    if b.len() < 2 {
        return Frame::Incomplete;
    }
    let payload_len = b[1] as usize;
    let (version, header_len, signature_len) = if b[0] == STX_V2 {
        if b.len() < 3 {
            return Frame::Incomplete;
        }
        let flags = b[2];
        if flags & !IFLAG_SIGNED != 0 {
            return Frame::Bad(Malformed::Flags);
        }
        let signature = if flags & IFLAG_SIGNED != 0 {
            SIGNATURE_LEN
        } else {
            0
        };
        (MavlinkVersion::V2, 10, signature)
    } else {
        (MavlinkVersion::V1, 6, 0)
    };
    let len = header_len + payload_len + 2 + signature_len;
    if b.len() < len {
        return Frame::Incomplete;
    }
    let (sequence, system_id, component_id, id) = match version {
        MavlinkVersion::V2 => (b[4], b[5], b[6], u32::from_le_bytes([b[7], b[8], b[9], 0])),
        MavlinkVersion::V1 => (b[2], b[3], b[4], u32::from(b[5])),
    };
    if MavMessage::default_message_from_id(id).is_none() {
        return Frame::Unknown { id, len };
    }
    let crc_at = header_len + payload_len;
    let crc = u16::from_le_bytes([b[crc_at], b[crc_at + 1]]);
    if crc != calculate_crc(&b[1..crc_at], MavMessage::extra_crc(id)) {
        return Frame::Bad(Malformed::Crc);
    }
    match MavMessage::parse(version, id, &b[header_len..crc_at]) {
        Ok(message) => Frame::Good {
            header: MavHeader {
                system_id: u32::from(system_id),
                component_id,
                sequence,
            },
            message: Box::new(message),
            len,
        },
        Err(_) => Frame::Bad(Malformed::Payload),
    }
}

/// `message` as one MAVLink 2 frame from `header`.
pub fn encode(header: MavHeader, message: &MavMessage) -> Vec<u8> {
    let mut out = Vec::with_capacity(280);
    // Writing to a Vec cannot fail, and every message of the dialect fits a frame.
    let _ = mavlink::write_v2_msg(&mut out, header, message);
    out
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{
        MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
    };

    /// A fixed-wing ArduPilot heartbeat, the message the tests frame.
    pub(in crate::mavlink) fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_FIXED_WING,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        })
    }

    fn header() -> MavHeader {
        MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: 7,
        }
    }

    fn kinds(out: &[Decoded]) -> Vec<String> {
        out.iter()
            .map(|d| match d {
                Decoded::Message(h, m) => format!("{}@{}", m.message_name(), h.system_id),
                Decoded::UnknownMessage(id) => format!("unknown {id}"),
                Decoded::Malformed(m) => m.name().to_string(),
            })
            .collect()
    }

    #[test]
    fn a_frame_round_trips_and_the_heartbeat_crc_is_the_specs() {
        let bytes = encode(header(), &heartbeat());
        // A MAVLink 2 HEARTBEAT: 10 header bytes, 9 payload bytes (trailing zeros kept, the
        // last byte is mavlink_version), 2 CRC bytes; CRC_EXTRA of HEARTBEAT is 50 (common.xml).
        assert_eq!(bytes[0], STX_V2);
        assert_eq!(MavMessage::extra_crc(0), 50);
        let mut d = Decoder::default();
        d.push(&bytes);
        assert_eq!(kinds(&d.drain(true)), ["HEARTBEAT@1"]);
    }

    #[test]
    fn noise_a_bad_crc_a_truncated_frame_and_an_unknown_id_are_each_reported() {
        let good = encode(header(), &heartbeat());
        let mut bad_crc = good.clone();
        let last = bad_crc.len() - 1;
        bad_crc[last] ^= 0xFF;
        // Message id 0x00ABCD is in no dialect; the frame is otherwise well formed.
        let unknown = [STX_V2, 0, 0, 0, 0, 1, 1, 0xCD, 0xAB, 0x00, 0x12, 0x34];
        let mut d = Decoder::default();
        d.push(b"hello");
        d.push(&bad_crc);
        d.push(&unknown);
        d.push(&good);
        d.push(&good[..good.len() - 3]);
        let out = kinds(&d.drain(true));
        assert_eq!(out[0], "garbage");
        assert_eq!(out[1], "crc");
        assert!(out.contains(&"unknown 43981".to_string()), "{out:?}");
        assert!(out.contains(&"HEARTBEAT@1".to_string()), "{out:?}");
        assert_eq!(out.last().map(String::as_str), Some("truncated"));
    }

    #[test]
    fn a_stream_waits_for_the_rest_of_a_frame() {
        let good = encode(header(), &heartbeat());
        let mut d = Decoder::default();
        d.push(&good[..5]);
        assert!(d.drain(false).is_empty());
        d.push(&good[5..]);
        assert_eq!(kinds(&d.drain(false)), ["HEARTBEAT@1"]);
    }
}
