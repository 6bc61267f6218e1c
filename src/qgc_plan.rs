//! The QGroundControl `.plan` hand-off of a reach answer (`GET /v1/reach.plan`, `reachmap reach
//! --format qgc-plan`): a plan file (QGC's "Plan File Format": `fileType` "Plan", `version` 1,
//! `groundStation`) whose `mission` has no items and `geoFence` no shapes, and whose
//! `rallyPoints` (version 2) are the circuit join points of the best reachable landing options,
//! `[lat, lon, alt]` at their join altitude (1e-7°, 0.1 m, as the reach answer prints them). The altitudes are AMSL, which the file states in its
//! `reachmap` block (QGroundControl and Mission Planner read the keys they know and keep the
//! rest), with the options the points stand for.

use serde_json::{json, Value};

use crate::rounding::{coordinate, metres};

/// One rally point: a reachable option's circuit join point and what it stands for.
#[derive(Debug, Clone, PartialEq)]
pub struct RallyPoint {
    /// Join point latitude, degrees.
    pub lat_deg: f64,
    /// Join point longitude, degrees.
    pub lon_deg: f64,
    /// Join altitude, m AMSL.
    pub alt_m: f64,
    /// The landing option's site id.
    pub site_id: String,
    /// Its runway designator.
    pub runway: String,
    /// The joined leg (`final`, `base`, `downwind`).
    pub join: &'static str,
}

/// `MAV_TYPE_FIXED_WING`: the plan's vehicle type.
const FIXED_WING: u32 = 1;
/// `MAV_AUTOPILOT_GENERIC`: the plan is for no firmware in particular.
const GENERIC_FIRMWARE: u32 = 0;

/// The plan of an aircraft at `home` = (lat, lon, alt m AMSL) with the rally points `points`
/// (the caller's best reachable options, best first).
pub fn plan(home: (f64, f64, f64), points: &[RallyPoint]) -> Value {
    let rally: Vec<Value> = points
        .iter()
        .map(|p| {
            json!([
                coordinate(p.lat_deg),
                coordinate(p.lon_deg),
                metres(p.alt_m)
            ])
        })
        .collect();
    let options: Vec<Value> = points
        .iter()
        .map(|p| json!({"site_id": p.site_id, "runway": p.runway, "join": p.join}))
        .collect();
    json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "reachmap",
        "mission": {
            "version": 2,
            "firmwareType": GENERIC_FIRMWARE,
            "vehicleType": FIXED_WING,
            "cruiseSpeed": 0,
            "hoverSpeed": 0,
            "globalPlanAltitudeMode": 0,
            "plannedHomePosition": [coordinate(home.0), coordinate(home.1), metres(home.2)],
            "items": [],
        },
        "geoFence": {"version": 2, "circles": [], "polygons": []},
        "rallyPoints": {"version": 2, "points": rally},
        "reachmap": {
            "rally_altitude_frame": "AMSL",
            "rally_points": "circuit join points of the best reachable landing options, best first, at their join altitude",
            "options": options,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_has_qgc_s_top_level_structure_and_the_points_in_order() {
        let p = |lat, site: &str| RallyPoint {
            lat_deg: lat,
            lon_deg: -1.3,
            alt_m: 398.1,
            site_id: site.into(),
            runway: "27".into(),
            join: "base",
        };
        let v = plan((52.88, -1.33, 1088.0), &[p(52.84, "a"), p(52.85, "b")]);
        assert_eq!(v["fileType"], "Plan");
        assert_eq!(v["version"], 1);
        assert_eq!(v["mission"]["items"], json!([]));
        assert_eq!(
            v["mission"]["plannedHomePosition"],
            json!([52.88, -1.33, 1088.0])
        );
        assert_eq!(v["geoFence"]["version"], 2);
        assert_eq!(v["rallyPoints"]["version"], 2);
        assert_eq!(
            v["rallyPoints"]["points"],
            json!([[52.84, -1.3, 398.1], [52.85, -1.3, 398.1]])
        );
        assert_eq!(v["reachmap"]["rally_altitude_frame"], "AMSL");
        assert_eq!(v["reachmap"]["options"][1]["site_id"], "b");
    }
}
