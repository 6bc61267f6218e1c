//! The STATUSTEXT the bridge sends a vehicle (and every ground station listening): the best
//! reachable site, its runway and the spare glide distance, when the ranked set changes
//! (severity NOTICE) and at once when the engine fails (CRITICAL). A text is at most the
//! message's 50 bytes: the site name is shortened to fit, never the runway or the excess.

use mavlink::dialects::ardupilotmega::{MavMessage, MavSeverity, STATUSTEXT_DATA};
use mavlink::types::CharArray;

use super::answer::Choice;

/// STATUSTEXT's text field, bytes.
pub const TEXT_BYTES: usize = 50;

/// Why the text is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occasion {
    /// The ranked set of reachable sites changed.
    Changed,
    /// HIGH_LATENCY2 reported the engine failed.
    EngineFailed,
}

/// The text for `best` (the best reachable option, if any) on `occasion`, at most
/// [`TEXT_BYTES`] bytes: `Glide: East Midlands Airport rwy 27 +3062m`.
pub fn text(best: Option<&Choice>, occasion: Occasion) -> String {
    let prefix = match occasion {
        Occasion::Changed => "Glide: ",
        Occasion::EngineFailed => "ENGINE OUT glide ",
    };
    let Some(b) = best else {
        return format!("{prefix}no reachable site");
    };
    let tail = format!(" rwy {} +{:.0}m", b.runway, b.excess_m.max(0.0));
    let room = TEXT_BYTES.saturating_sub(prefix.len() + tail.len());
    format!("{prefix}{}{tail}", truncate(&b.name, room))
}

/// The STATUSTEXT message of `text` (cut at [`TEXT_BYTES`] bytes on a character boundary).
pub fn message(text: &str, occasion: Occasion) -> MavMessage {
    let mut data = [0u8; TEXT_BYTES];
    let t = truncate(text, TEXT_BYTES);
    data[..t.len()].copy_from_slice(t.as_bytes());
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: match occasion {
            Occasion::Changed => MavSeverity::MAV_SEVERITY_NOTICE,
            Occasion::EngineFailed => MavSeverity::MAV_SEVERITY_CRITICAL,
        },
        text: CharArray::new(data),
        id: 0,
        chunk_seq: 0,
    })
}

/// The longest prefix of `s` of at most `bytes` bytes that ends on a character boundary.
fn truncate(s: &str, bytes: usize) -> &str {
    if s.len() <= bytes {
        return s;
    }
    let mut end = bytes;
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    s[..end].trim_end()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::upload::RallyPoint;

    fn best(name: &str) -> Choice {
        Choice {
            site_id: "EGNX-09-27".into(),
            name: name.into(),
            runway: "27".into(),
            landing_heading_deg: 268.0,
            circuit: "clockwise",
            join: "base",
            point: RallyPoint::new(52.83, -1.33, 398.0),
            excess_m: 3061.6,
        }
    }

    #[test]
    fn the_text_names_site_runway_and_excess_within_fifty_bytes() {
        assert_eq!(
            text(
                Some(&best("East Midlands Airport 09/27")),
                Occasion::Changed
            ),
            "Glide: East Midlands Airport 09/27 rwy 27 +3062m"
        );
        let long = text(
            Some(&best("Nottingham City Airport, Tollerton, Nottinghamshire")),
            Occasion::EngineFailed,
        );
        assert!(long.len() <= TEXT_BYTES, "{long}");
        assert!(long.starts_with("ENGINE OUT glide Nottingham"), "{long}");
        assert!(long.ends_with(" rwy 27 +3062m"), "{long}");
        assert_eq!(
            text(None, Occasion::EngineFailed),
            "ENGINE OUT glide no reachable site"
        );
        // Multi-byte names are cut on a character boundary.
        let t = text(Some(&best(&"Zürich ".repeat(10))), Occasion::Changed);
        assert!(t.len() <= TEXT_BYTES && t.ends_with("+3062m"), "{t}");
    }

    #[test]
    fn the_message_carries_the_text_and_the_severity() {
        let MavMessage::STATUSTEXT(m) = message("Glide: X rwy 27 +1m", Occasion::EngineFailed)
        else {
            panic!()
        };
        assert_eq!(m.severity, MavSeverity::MAV_SEVERITY_CRITICAL);
        assert_eq!(m.text.to_str().unwrap(), "Glide: X rwy 27 +1m");
    }
}
