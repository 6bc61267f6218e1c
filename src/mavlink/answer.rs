//! From a vehicle's fresh telemetry to its ranked rally points: the state is asked as a
//! `GET /v1/reach` query of the service's own code ([`crate::http::reach::answer`]: a constant
//! wind is read off the aircraft's σ-normalised table, calm from the `calm` wind case's tables),
//! made of the same fleet
//! [`Report`] `--server` is sent, and the reachable options,
//! best first, become rally points at their circuit join points. [`same_ranking`] is the
//! hysteresis that keeps a set from being uploaded again for changes that do not matter.

use crate::flight::numeric::stop::NeverStop;
use crate::geodesy::{distance_m, LatLon};
use crate::http::fleet_hub::Report;
use crate::http::reach::MAX_LIMIT;
use crate::http::state::AppState;
use crate::situation::answer::ReachSite;

use super::telemetry::Snapshot;
use super::upload::RallyPoint;

/// Excess glide distance by which a reordering or a newcomer must win before the set is
/// uploaded again, m.
pub const HYSTERESIS_M: f64 = 150.0;
/// Horizontal distance a join point may move before its rally point is uploaded again, m.
pub const MOVE_TOLERANCE_M: f64 = 100.0;
/// Join altitude change before its rally point is uploaded again, m.
pub const ALT_TOLERANCE_M: f64 = 10.0;
/// Options asked for beyond the rally count, so the hysteresis sees the runners-up.
const RUNNERS_UP: usize = 5;

/// One reachable landing option as a rally point, with what the status text names.
#[derive(Debug, Clone, PartialEq)]
pub struct Choice {
    /// Catalogue site id.
    pub site_id: String,
    /// Site name.
    pub name: String,
    /// Runway designator of the landing direction (the threshold's ident), else the landing
    /// heading as `hdg 268`.
    pub runway: String,
    /// Landing heading, degrees true.
    pub landing_heading_deg: f64,
    /// `clockwise` or `anticlockwise`.
    pub circuit: &'static str,
    /// The leg joined: `final`, `base` or `downwind`.
    pub join: &'static str,
    /// The rally point: the join point at the join altitude (m AMSL).
    pub point: RallyPoint,
    /// Spare glide distance after the margins, m (≥ 0).
    pub excess_m: f64,
}

/// The answer for one state: its reachable options, best first, and how it was solved.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// Reachable options, best first (at most the rally count plus a few runners-up).
    pub choices: Vec<Choice>,
    /// `table` or `exact`.
    pub solver: &'static str,
    /// Whether the airspeed was given to the solver (fresh and inside the polar's range).
    pub used_airspeed: bool,
}

/// Why a state got no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnswerError {
    /// The query was refused (a wind at or above 0.9 of best glide, an altitude out of range):
    /// the service's own reason.
    #[error("refused: {0}")]
    Refused(String),
    /// The aircraft profile is not loaded.
    #[error("unknown aircraft `{0}`")]
    UnknownAircraft(String),
}

/// The fleet report of `snap` for `aircraft` at `time_s` (Unix seconds), flown at the vehicle's
/// configured glide speed `glide_eas_mps` if it has one (else the profile's default): what
/// `--server` is sent and, as its `GET /v1/reach` parameters, what is asked, so the server's
/// fleet view answers at the speed the rally points were chosen at. An airspeed outside the
/// polar's speed range is left out (the answer then starts at the speed to fly); calm is the
/// `calm` wind case.
pub fn report(
    state: &AppState,
    aircraft: &str,
    snap: &Snapshot,
    glide_eas_mps: Option<f64>,
    time_s: f64,
) -> Result<Report, AnswerError> {
    let profile = state
        .aircraft(aircraft)
        .ok_or_else(|| AnswerError::UnknownAircraft(aircraft.to_string()))?;
    let (lo, hi) = profile.polar.speed_range_eas(1.0);
    let p = &snap.position;
    Ok(Report {
        lat: p.lat_deg,
        lon: p.lon_deg,
        alt_m: p.alt_m,
        heading_deg: p.heading_deg,
        aircraft: aircraft.to_string(),
        eas_mps: snap.eas_mps.filter(|v| (lo..=hi).contains(v)),
        glide_eas_mps,
        turn_eas_mps: None,
        wind: (snap.wind.speed_mps > 0.0)
            .then(|| format!("{}/{}mps", snap.wind.from_deg, snap.wind.speed_mps)),
        wind_case: None,
        time: time_s.into(),
    })
}

/// The ranked reachable options of `report` (at its glide speed), `rally` of them and a few
/// runners-up. Blocking: microseconds per option read off a table (the first query of an
/// aircraft or glide speed may build its σ-normalised table).
pub fn answer(state: &AppState, report: &Report, rally: usize) -> Result<Answer, AnswerError> {
    let mut pairs = report.pairs();
    pairs.push((
        "limit".to_string(),
        (rally + RUNNERS_UP).min(MAX_LIMIT).to_string(),
    ));
    let response = crate::http::reach::answer(pairs, state, &NeverStop).map_err(|e| {
        let p = e.to_problem();
        let params: Vec<String> = p
            .invalid_params
            .iter()
            .map(|i| format!("{}: {}", i.name, i.reason))
            .collect();
        AnswerError::Refused(if params.is_empty() {
            p.detail.unwrap_or(p.title)
        } else {
            params.join("; ")
        })
    })?;
    let catalogue = state.catalogue();
    let choices = response
        .sites
        .iter()
        .filter(|s| s.reachable)
        .map(|s| choice(s, catalogue.get(&s.site_id)))
        .collect();
    Ok(Answer {
        choices,
        solver: response.solver,
        used_airspeed: report.eas_mps.is_some(),
    })
}

fn choice(s: &ReachSite, site: Option<&crate::catalogue::Site>) -> Choice {
    let heading_rad = s.landing_heading_deg.to_radians();
    let ident = site.and_then(|site| {
        site.landing_ends()
            .iter()
            .find(|&&end| {
                site.landing_heading_rad(end)
                    .is_some_and(|h| (h - heading_rad).abs() < 1e-9)
            })
            .map(|&end| site.ends[end].ident.clone())
            .filter(|ident| !ident.is_empty())
    });
    Choice {
        site_id: s.site_id.clone(),
        name: s.name.clone(),
        runway: ident.unwrap_or_else(|| format!("hdg {:03.0}", s.landing_heading_deg)),
        landing_heading_deg: s.landing_heading_deg,
        circuit: s.circuit,
        join: s.join,
        point: RallyPoint::new(s.join_lat, s.join_lon, s.join_alt_m),
        excess_m: s.excess_after_margins_m.unwrap_or(0.0),
    }
}

/// Whether `a` and `b` are the same landing option at (nearly) the same rally point: same site,
/// landing direction, circuit and leg, join point within [`MOVE_TOLERANCE_M`] and
/// [`ALT_TOLERANCE_M`].
fn same_option(a: &Choice, b: &Choice) -> bool {
    let at = |p: &RallyPoint| LatLon::new(f64::from(p.lat_e7) * 1e-7, f64::from(p.lon_e7) * 1e-7);
    a.site_id == b.site_id
        && (a.landing_heading_deg - b.landing_heading_deg).abs() < 1.0
        && a.circuit == b.circuit
        && a.join == b.join
        && distance_m(at(&a.point), at(&b.point)) <= MOVE_TOLERANCE_M
        && (f64::from(a.point.alt_m) - f64::from(b.point.alt_m)).abs() <= ALT_TOLERANCE_M
}

/// Whether `uploaded` (the rally points the vehicle has) still stands for `fresh` (a new answer's
/// reachable options, best first) with `rally` points: every uploaded option is still reachable
/// at nearly the same point, none has fallen behind one ranked after it by more than
/// [`HYSTERESIS_M`], no free slot could be filled, and no newcomer among the best `rally`
/// beats the worst uploaded option by more than [`HYSTERESIS_M`].
pub fn same_ranking(uploaded: &[Choice], fresh: &[Choice], rally: usize) -> bool {
    let mut now_excess = Vec::with_capacity(uploaded.len());
    for u in uploaded {
        match fresh.iter().find(|f| same_option(u, f)) {
            Some(f) => now_excess.push(f.excess_m),
            None => return false,
        }
    }
    let order_kept = now_excess.iter().enumerate().all(|(i, &e)| {
        now_excess[i + 1..]
            .iter()
            .all(|&later| later - e <= HYSTERESIS_M)
    });
    if !order_kept {
        return false;
    }
    if uploaded.len() < rally.min(fresh.len()) {
        return false;
    }
    let worst = now_excess.iter().copied().fold(f64::INFINITY, f64::min);
    fresh
        .iter()
        .take(rally)
        .all(|f| uploaded.iter().any(|u| same_option(u, f)) || f.excess_m - worst <= HYSTERESIS_M)
}

/// The `rally` best of `answer`, as they are uploaded.
pub fn best(answer: &Answer, rally: usize) -> Vec<Choice> {
    answer.choices.iter().take(rally).cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn option(site: &str, heading: f64, lat: f64, excess_m: f64) -> Choice {
        Choice {
            site_id: site.to_string(),
            name: site.to_string(),
            runway: "27".to_string(),
            landing_heading_deg: heading,
            circuit: "clockwise",
            join: "base",
            point: RallyPoint::new(lat, -1.33, 398.0),
            excess_m,
        }
    }

    #[test]
    fn small_changes_keep_the_ranking_and_real_ones_do_not() {
        let up = vec![
            option("A", 268.0, 52.83, 3000.0),
            option("A", 88.0, 52.84, 2400.0),
        ];
        // The same options, excess a little lower, points moved 11 m (0.0001° of latitude).
        let fresh = vec![
            option("A", 268.0, 52.8301, 2900.0),
            option("A", 88.0, 52.8401, 2300.0),
        ];
        assert!(same_ranking(&up, &fresh, 5));
        // A swap by less than the hysteresis is not a change; by more it is.
        let swapped = |d: f64| {
            vec![
                option("A", 88.0, 52.84, 2400.0 + d),
                option("A", 268.0, 52.83, 2400.0),
            ]
        };
        assert!(same_ranking(&up, &swapped(HYSTERESIS_M - 1.0), 5));
        assert!(!same_ranking(&up, &swapped(HYSTERESIS_M + 1.0), 5));
        // An uploaded option no longer reachable (absent from the fresh list) is a change.
        assert!(!same_ranking(&up, &fresh[..1], 5));
        // A join point that moved 111 m (0.001° of latitude) is a change.
        let moved = vec![
            option("A", 268.0, 52.831, 3000.0),
            option("A", 88.0, 52.84, 2400.0),
        ];
        assert!(!same_ranking(&up, &moved, 5));
        // A newcomer fills a free slot at once.
        let mut more = fresh.clone();
        more.push(option("B", 90.0, 52.92, 100.0));
        assert!(!same_ranking(&up, &more, 5));
        // With no free slot a newcomer must beat the worst uploaded option by the hysteresis.
        assert!(same_ranking(&up, &more, 2));
        more.insert(0, option("C", 90.0, 52.95, 2300.0 + HYSTERESIS_M + 1.0));
        assert!(!same_ranking(&up, &more, 2));
        // Nothing uploaded and nothing reachable is the same.
        assert!(same_ranking(&[], &[], 5));
    }
}
