//! `--server URL`: every vehicle state the bridge answers is also pushed to a reachmap server's
//! fleet view, `PUT /v1/fleet/mavlink-<system id>` with the write key of `REACHMAP_API_KEY`, so a
//! dashboard shows MAVLink vehicles live. The pushes run on a thread of their own: a slow or
//! absent server never delays the link, and while one push is under way only each vehicle's
//! latest report waits (an older one is replaced).

use std::collections::BTreeMap;
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use super::metrics::Metrics;
use crate::http::fleet_hub::Report;

/// Longest wait for the server to answer one push.
const PUSH_TIMEOUT: Duration = Duration::from_secs(5);

/// The fleet id of the vehicle with MAVLink system id `system`.
pub fn vehicle_id(system: u8) -> String {
    format!("mavlink-{system}")
}

type Waiting = (Mutex<BTreeMap<u8, Report>>, Condvar);

/// The handle the bridge pushes through.
#[derive(Clone)]
pub struct FleetPush {
    waiting: Arc<Waiting>,
}

impl std::fmt::Debug for FleetPush {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FleetPush")
    }
}

impl FleetPush {
    /// Start pushing to `server` (e.g. `http://127.0.0.1:8080`) with `api_key` as the bearer
    /// token; outcomes are counted in `metrics` (`fleet_pushes{outcome}`).
    pub fn start(server: &str, api_key: Option<String>, metrics: Arc<Metrics>) -> FleetPush {
        let waiting: Arc<Waiting> = Arc::default();
        let (w, base) = (waiting.clone(), server.trim_end_matches('/').to_string());
        std::thread::spawn(move || {
            let mut failing = false;
            loop {
                let batch = {
                    let (lock, ready) = &*w;
                    let mut map = lock.lock().unwrap_or_else(|p| p.into_inner());
                    while map.is_empty() {
                        map = ready.wait(map).unwrap_or_else(|p| p.into_inner());
                    }
                    std::mem::take(&mut *map)
                };
                for (system, report) in batch {
                    let url = format!("{base}/v1/fleet/{}", vehicle_id(system));
                    let mut req = ureq::put(&url).timeout(PUSH_TIMEOUT);
                    if let Some(key) = &api_key {
                        req = req.set("authorization", &format!("Bearer {key}"));
                    }
                    match req.send_json(&report) {
                        Ok(_) => {
                            metrics.fleet_pushes.inc("ok");
                            if std::mem::take(&mut failing) {
                                tracing::info!(%url, "fleet pushes go through again");
                            }
                        }
                        Err(e) => {
                            metrics.fleet_pushes.inc("failed");
                            let why = match e {
                                ureq::Error::Status(code, r) => {
                                    format!("{code}: {}", r.into_string().unwrap_or_default())
                                }
                                other => other.to_string(),
                            };
                            if !std::mem::replace(&mut failing, true) {
                                tracing::warn!(%url, %why, "fleet push failed");
                            }
                        }
                    }
                }
            }
        });
        FleetPush { waiting }
    }

    /// Queue `report` of vehicle `system`, replacing one still waiting.
    pub fn push(&self, system: u8, report: Report) {
        let (lock, ready) = &*self.waiting;
        lock.lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(system, report);
        ready.notify_one();
    }
}
