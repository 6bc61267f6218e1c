//! The live fleet: a bounded in-memory registry of vehicles, each with its latest position
//! report and whatever the HTTP layer derives from it (its reach), plus the bookkeeping of when
//! that derived value may be recomputed (at most once per vehicle per `min_interval_s`) and when
//! a vehicle not heard from turns stale and is then dropped.
//!
//! Times are seconds on one clock chosen by the caller (the HTTP layer passes Unix time), given
//! to every call, so the rules are tested without sleeping.

use std::collections::BTreeMap;

/// Longest vehicle id.
pub const MAX_ID_LEN: usize = 64;

/// Whether `id` is a vehicle id: 1 ..= [`MAX_ID_LEN`] characters of `A-Z a-z 0-9 . _ -` (safe
/// in a URL path, a log line and an HTML attribute without escaping). The error says why not.
pub fn check_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > MAX_ID_LEN {
        return Err(format!(
            "{} characters; allowed 1 ..= {MAX_ID_LEN} of A-Z a-z 0-9 . _ -",
            id.chars().count()
        ));
    }
    match id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-')))
    {
        Some(c) => Err(format!(
            "character {c:?} is not allowed; allowed 1 ..= {MAX_ID_LEN} of A-Z a-z 0-9 . _ -"
        )),
        None => Ok(()),
    }
}

/// The registry's limits and timings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Most vehicles held at once; a report from a new vehicle beyond it is refused.
    pub max_vehicles: usize,
    /// A vehicle whose latest report is older than this (s) is stale.
    pub stale_after_s: f64,
    /// A vehicle whose latest report is older than this (s) is dropped; reports already that
    /// old are refused.
    pub drop_after_s: f64,
    /// Least time between two recomputations of one vehicle's derived value (s).
    pub min_interval_s: f64,
    /// How far ahead of the registry's clock a report's time may be (s): clock skew.
    pub max_future_s: f64,
}

/// Why a report was not taken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refused {
    /// The registry holds `max` vehicles and this one is new.
    #[error("the fleet holds {max} vehicles, the most allowed: DELETE one or wait for one to be dropped")]
    Full {
        /// The limit.
        max: usize,
    },
    /// The report is older than the vehicle's latest one.
    #[error("{time_s} is before the vehicle's latest report ({latest_s}); reports must not go back in time")]
    OutOfOrder {
        /// The report's time.
        time_s: f64,
        /// The latest report's time.
        latest_s: f64,
    },
    /// The report's time is outside the window the registry accepts.
    #[error("{age_s:.1} s old; allowed from {max_future_s} s ahead of the server's clock to {drop_after_s} s old")]
    OutOfWindow {
        /// Its age (negative: in the future).
        age_s: f64,
        /// The allowed lead.
        max_future_s: f64,
        /// The allowed age.
        drop_after_s: f64,
    },
}

/// Where a vehicle's recomputation stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Job {
    /// Nothing scheduled or running.
    Idle,
    /// Scheduled or running; `again` once a report arrived after it took its snapshot.
    Busy {
        /// Run once more when this one finishes.
        again: bool,
    },
}

/// One vehicle: its latest report's time, the caller's value, and the recomputation state.
#[derive(Debug, Clone)]
pub struct Entry<T> {
    /// Time of the latest report.
    pub time_s: f64,
    /// The caller's value (the report and what is derived from it).
    pub value: T,
    /// Whether the vehicle has been announced stale since its latest report.
    pub stale: bool,
    job: Job,
    last_start_s: Option<f64>,
}

/// What taking a report did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Taken {
    /// The vehicle is new.
    pub created: bool,
    /// Recompute after this many seconds (`None`: one is already scheduled or running and will
    /// run again for this report).
    pub compute_in_s: Option<f64>,
}

/// What a sweep found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Swept {
    /// Vehicles that turned stale in this sweep.
    pub stale: Vec<String>,
    /// Vehicles dropped in this sweep.
    pub dropped: Vec<String>,
}

/// The registry: vehicles by id, bounded by [`Settings::max_vehicles`].
#[derive(Debug, Clone)]
pub struct Registry<T> {
    settings: Settings,
    vehicles: BTreeMap<String, Entry<T>>,
}

impl<T> Registry<T> {
    /// An empty registry.
    pub fn new(settings: Settings) -> Self {
        Registry {
            settings,
            vehicles: BTreeMap::new(),
        }
    }

    /// The limits and timings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Check that a report of `id` at `time_s` would be taken at `now_s`, without taking it.
    pub fn admits(&self, id: &str, time_s: f64, now_s: f64) -> Result<(), Refused> {
        let age_s = now_s - time_s;
        let s = &self.settings;
        if !(-s.max_future_s..=s.drop_after_s).contains(&age_s) {
            return Err(Refused::OutOfWindow {
                age_s,
                max_future_s: s.max_future_s,
                drop_after_s: s.drop_after_s,
            });
        }
        match self.vehicles.get(id) {
            Some(e) if time_s < e.time_s => Err(Refused::OutOfOrder {
                time_s,
                latest_s: e.time_s,
            }),
            Some(_) => Ok(()),
            None if self.vehicles.len() >= s.max_vehicles => Err(Refused::Full {
                max: s.max_vehicles,
            }),
            None => Ok(()),
        }
    }

    /// Take a report of `id` at `time_s` at `now_s`: its value is made by `make` if the
    /// vehicle is new, and returned for the caller to put the report in. Says when the derived
    /// value is to be recomputed: at once, or once `min_interval_s` has passed since the last
    /// recomputation began; never while one is scheduled or running (that one runs again).
    pub fn report(
        &mut self,
        id: &str,
        time_s: f64,
        now_s: f64,
        make: impl FnOnce() -> T,
    ) -> Result<(Taken, &mut T), Refused> {
        self.admits(id, time_s, now_s)?;
        let interval_s = self.settings.min_interval_s;
        let created = !self.vehicles.contains_key(id);
        let e = self
            .vehicles
            .entry(id.to_string())
            .or_insert_with(|| Entry {
                time_s,
                value: make(),
                stale: false,
                job: Job::Idle,
                last_start_s: None,
            });
        e.time_s = time_s;
        e.stale = false;
        let compute_in_s = match e.job {
            Job::Idle => {
                e.job = Job::Busy { again: false };
                Some(wait_s(e.last_start_s, interval_s, now_s))
            }
            Job::Busy { .. } => {
                e.job = Job::Busy { again: true };
                None
            }
        };
        Ok((
            Taken {
                created,
                compute_in_s,
            },
            &mut e.value,
        ))
    }

    /// A scheduled recomputation of `id` begins at `now_s`: the value to take its snapshot of
    /// (`None`: the vehicle is gone).
    pub fn start(&mut self, id: &str, now_s: f64) -> Option<&T> {
        let e = self.vehicles.get_mut(id)?;
        e.last_start_s = Some(now_s);
        e.job = Job::Busy { again: false };
        Some(&e.value)
    }

    /// The recomputation of `id` ended at `now_s`: `Some(wait)` if a report arrived meanwhile
    /// (run again after `wait` s), else the vehicle is idle. The value is handed to `store`
    /// (not at all if the vehicle is gone).
    pub fn finish(&mut self, id: &str, now_s: f64, store: impl FnOnce(&mut T)) -> Option<f64> {
        let interval_s = self.settings.min_interval_s;
        let e = self.vehicles.get_mut(id)?;
        store(&mut e.value);
        match e.job {
            Job::Busy { again: true } => Some(wait_s(e.last_start_s, interval_s, now_s)),
            _ => {
                e.job = Job::Idle;
                None
            }
        }
    }

    /// One vehicle.
    pub fn get(&self, id: &str) -> Option<&Entry<T>> {
        self.vehicles.get(id)
    }

    /// Every vehicle, by id.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &Entry<T>)> {
        self.vehicles.iter()
    }

    /// How many vehicles are held.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// Whether no vehicle is held.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Remove `id`; its entry if it was there.
    pub fn remove(&mut self, id: &str) -> Option<Entry<T>> {
        self.vehicles.remove(id)
    }

    /// Whether a report at `time_s` is stale at `now_s`.
    pub fn is_stale(&self, time_s: f64, now_s: f64) -> bool {
        now_s - time_s > self.settings.stale_after_s
    }

    /// At `now_s`: mark the vehicles whose latest report is older than `stale_after_s` stale
    /// (each once per report) and drop those older than `drop_after_s`.
    pub fn sweep(&mut self, now_s: f64) -> Swept {
        let mut swept = Swept::default();
        let s = self.settings;
        self.vehicles.retain(|id, e| {
            let age_s = now_s - e.time_s;
            if age_s > s.drop_after_s {
                swept.dropped.push(id.clone());
                return false;
            }
            if age_s > s.stale_after_s && !e.stale {
                e.stale = true;
                swept.stale.push(id.clone());
            }
            true
        });
        swept
    }
}

/// Seconds until `min_interval_s` has passed since `last_start_s` (0 if it has, or never ran).
fn wait_s(last_start_s: Option<f64>, min_interval_s: f64, now_s: f64) -> f64 {
    last_start_s.map_or(0.0, |t| (t + min_interval_s - now_s).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> Settings {
        Settings {
            max_vehicles: 2,
            stale_after_s: 10.0,
            drop_after_s: 60.0,
            min_interval_s: 1.0,
            max_future_s: 5.0,
        }
    }

    #[test]
    fn ids_are_short_and_of_a_safe_alphabet() {
        assert!(check_id("G-ABCD_1.x").is_ok());
        assert!(check_id(&"a".repeat(64)).is_ok());
        assert!(check_id(&"a".repeat(65))
            .unwrap_err()
            .contains("65 characters"));
        assert!(check_id("").is_err());
        assert!(check_id("a/b").unwrap_err().contains("'/'"));
        assert!(check_id("a b").is_err());
        assert!(check_id("é").is_err());
    }

    #[test]
    fn the_registry_is_bounded_and_reports_only_go_forward() {
        let mut r = Registry::new(settings());
        r.report("a", 100.0, 100.0, || 1).unwrap();
        r.report("b", 100.0, 100.0, || 2).unwrap();
        assert_eq!(
            r.report("c", 100.0, 100.0, || 3).unwrap_err(),
            Refused::Full { max: 2 }
        );
        // A known vehicle may report again at the same or a later time, not an earlier one.
        assert!(r.report("a", 100.0, 100.5, || 9).is_ok());
        assert!(matches!(
            r.report("a", 99.0, 100.5, || 9),
            Err(Refused::OutOfOrder { .. })
        ));
        // Reports already past the drop age, or too far ahead of the clock, are refused.
        assert!(matches!(
            r.admits("a", 100.0 - 61.0, 100.0),
            Err(Refused::OutOfWindow { .. })
        ));
        assert!(matches!(
            r.admits("a", 106.0, 100.0),
            Err(Refused::OutOfWindow { .. })
        ));
        assert!(r.admits("a", 104.0, 100.0).is_ok());
        // The value of a known vehicle is kept (the caller updates it).
        assert_eq!(r.get("a").unwrap().value, 1);
    }

    #[test]
    fn recomputation_is_at_most_once_per_interval_and_catches_up() {
        let mut r = Registry::new(settings());
        let (t, _) = r.report("a", 100.0, 100.0, || 0).unwrap();
        assert_eq!(
            t.compute_in_s,
            Some(0.0),
            "the first report computes at once"
        );
        r.start("a", 100.0).unwrap();
        // Reports while it runs are folded into one more run.
        let (t, _) = r.report("a", 100.2, 100.2, || 0).unwrap();
        assert_eq!(t.compute_in_s, None);
        let (t, _) = r.report("a", 100.3, 100.3, || 0).unwrap();
        assert_eq!(t.compute_in_s, None);
        let again = r.finish("a", 100.4, |v| *v += 1).unwrap();
        assert!((again - 0.6).abs() < 1e-12, "{again}: 1 s after the start");
        r.start("a", 101.0).unwrap();
        assert_eq!(r.finish("a", 101.1, |v| *v += 1), None, "idle");
        // The next report, 0.5 s after the last start, waits out the interval.
        let (t, _) = r.report("a", 101.5, 101.5, || 0).unwrap();
        assert!((t.compute_in_s.unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(r.get("a").unwrap().value, 2);
        // A vehicle removed meanwhile is not recomputed.
        r.remove("a");
        assert!(r.start("a", 102.0).is_none());
        assert_eq!(r.finish("a", 102.0, |v| *v += 1), None);
    }

    #[test]
    fn silent_vehicles_turn_stale_once_then_are_dropped() {
        let mut r = Registry::new(settings());
        r.report("a", 100.0, 100.0, || 0).unwrap();
        r.report("b", 105.0, 105.0, || 0).unwrap();
        assert_eq!(r.sweep(110.0), Swept::default());
        assert_eq!(r.sweep(110.5).stale, ["a"]);
        assert_eq!(r.sweep(111.0), Swept::default(), "announced once");
        assert!(r.is_stale(100.0, 110.5) && !r.is_stale(100.0, 110.0));
        // A new report makes it current again.
        r.report("a", 111.0, 111.0, || 0).unwrap();
        assert!(!r.get("a").unwrap().stale);
        let swept = r.sweep(165.5);
        assert_eq!(swept.dropped, ["b"]);
        assert_eq!(swept.stale, ["a"]);
        assert_eq!(r.len(), 1);
    }
}
