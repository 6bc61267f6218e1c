//! The bridge's counters, in the Prometheus text format on `GET /metrics` of `--metrics-bind`
//! (a minimal HTTP/1.1 responder on its own thread: one short request per connection).

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Every counter of the bridge, and the labelled ones by label.
#[derive(Debug, Default)]
pub struct Metrics {
    /// Good frames received.
    pub frames: AtomicU64,
    /// Bytes received that were not a good frame, by reason (`crc`, `garbage`, ...).
    pub malformed: Labelled,
    /// Well-framed messages of ids the dialect does not know.
    pub unknown_messages: AtomicU64,
    /// Messages from a system id that has not identified itself as a vehicle.
    pub unknown_system: AtomicU64,
    /// Messages from vehicles with no aircraft profile mapped to their system id.
    pub unmapped_vehicle: AtomicU64,
    /// Answer attempts skipped for a missing or stale input, by input.
    pub stale_inputs: Labelled,
    /// Answers computed.
    pub answers: AtomicU64,
    /// States the reach query refused (e.g. a wind too strong for the aircraft).
    pub answer_refused: AtomicU64,
    /// Rally uploads by outcome (`accepted`, `rejected`, `timed_out`).
    pub uploads: Labelled,
    /// Mission-protocol messages sent again after silence.
    pub upload_resends: AtomicU64,
    /// STATUSTEXTs sent, by occasion (`changed`, `engine_failed`).
    pub statustexts: Labelled,
    /// Times the link went down (closed, failed or silent).
    pub link_down: AtomicU64,
    /// Times the link was (re)established.
    pub link_up: AtomicU64,
    /// Pushes to the fleet view (`--server`) by outcome (`ok`, `failed`).
    pub fleet_pushes: Labelled,
}

/// A counter per label value.
#[derive(Debug, Default)]
pub struct Labelled(Mutex<BTreeMap<&'static str, u64>>);

impl Labelled {
    /// Count one for `label`.
    pub fn inc(&self, label: &'static str) {
        *self
            .0
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .entry(label)
            .or_default() += 1;
    }

    /// The count of `label`.
    pub fn get(&self, label: &str) -> u64 {
        self.0
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .get(label)
            .copied()
            .unwrap_or(0)
    }

    fn snapshot(&self) -> Vec<(&'static str, u64)> {
        let map = self.0.lock().unwrap_or_else(|p| p.into_inner());
        map.iter().map(|(k, v)| (*k, *v)).collect()
    }
}

/// Count one.
pub fn inc(c: &AtomicU64) {
    c.fetch_add(1, Ordering::Relaxed);
}

impl Metrics {
    /// The Prometheus text exposition of every counter.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let plain: [(&str, &str, &AtomicU64); 9] = [
            ("frames", "good MAVLink frames received", &self.frames),
            (
                "unknown_messages",
                "frames of message ids outside the ardupilotmega dialect",
                &self.unknown_messages,
            ),
            (
                "unknown_system",
                "messages from system ids that have not identified as a vehicle",
                &self.unknown_system,
            ),
            (
                "unmapped_vehicle",
                "messages from vehicles with no aircraft profile",
                &self.unmapped_vehicle,
            ),
            ("answers", "reach answers computed", &self.answers),
            (
                "answer_refused",
                "vehicle states the reach query refused",
                &self.answer_refused,
            ),
            (
                "upload_resends",
                "mission-protocol messages sent again",
                &self.upload_resends,
            ),
            ("link_down", "times the link went down", &self.link_down),
            ("link_up", "times the link came up", &self.link_up),
        ];
        for (name, help, c) in plain {
            counter(&mut out, name, help, &[("", c.load(Ordering::Relaxed))], "");
        }
        let labelled: [(&str, &str, &str, &Labelled); 5] = [
            (
                "malformed_frames",
                "received bytes that were not a good frame",
                "reason",
                &self.malformed,
            ),
            (
                "stale_inputs",
                "answers skipped for a missing or stale input",
                "input",
                &self.stale_inputs,
            ),
            (
                "rally_uploads",
                "rally uploads by outcome",
                "outcome",
                &self.uploads,
            ),
            (
                "statustexts",
                "STATUSTEXTs sent",
                "occasion",
                &self.statustexts,
            ),
            (
                "fleet_pushes",
                "pushes to the fleet view by outcome",
                "outcome",
                &self.fleet_pushes,
            ),
        ];
        for (name, help, label, c) in labelled {
            counter(&mut out, name, help, &c.snapshot(), label);
        }
        out
    }
}

fn counter(out: &mut String, name: &str, help: &str, values: &[(&str, u64)], label: &str) {
    use std::fmt::Write as _;
    let _ = writeln!(out, "# HELP reachmap_mavlink_{name}_total {help}");
    let _ = writeln!(out, "# TYPE reachmap_mavlink_{name}_total counter");
    for (value_label, v) in values {
        if label.is_empty() {
            let _ = writeln!(out, "reachmap_mavlink_{name}_total {v}");
        } else {
            let _ = writeln!(
                out,
                "reachmap_mavlink_{name}_total{{{label}=\"{value_label}\"}} {v}"
            );
        }
    }
}

/// Serve `GET /metrics` on `listener` from a thread of its own, for the life of the process.
pub fn serve(listener: TcpListener, metrics: Arc<Metrics>) {
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            if let Err(e) = respond(stream, &metrics) {
                tracing::debug!(error = %e, "metrics request failed");
            }
        }
    });
}

fn respond(mut stream: TcpStream, metrics: &Metrics) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(2)))?;
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") && head.len() < 8192 {
        let n = stream.read(&mut buf)?;
        if n == 0 {
            break;
        }
        head.extend_from_slice(&buf[..n]);
    }
    let line = String::from_utf8_lossy(&head);
    let (status, body) = if line.starts_with("GET /metrics ") {
        ("200 OK", metrics.render())
    } else {
        ("404 Not Found", "only GET /metrics\n".to_string())
    };
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: text/plain; version=0.0.4\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )?;
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_render_in_the_prometheus_text_format() {
        let m = Metrics::default();
        inc(&m.frames);
        inc(&m.frames);
        m.malformed.inc("crc");
        m.uploads.inc("accepted");
        let text = m.render();
        assert!(text.contains("reachmap_mavlink_frames_total 2\n"), "{text}");
        assert!(
            text.contains("reachmap_mavlink_malformed_frames_total{reason=\"crc\"} 1\n"),
            "{text}"
        );
        assert!(text.contains("# TYPE reachmap_mavlink_rally_uploads_total counter\n"));
        assert_eq!(m.uploads.get("accepted"), 1);
        assert_eq!(m.uploads.get("rejected"), 0);
    }
}
