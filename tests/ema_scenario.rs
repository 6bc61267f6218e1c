//! The paper's East Midlands scenario (Coombes et al. 2014 Sec 7; method §12 rows 9–11) on
//! real runways: EGNX 09/27 (OurAirports thresholds) and its neighbours Nottingham City (EGBN)
//! and Langar, from the shipped `data/sites/ema.csv`. Aircraft 6000 m due north of the EGNX aiming
//! point, heading 000, 1088 m AMSL, wind 270/10 kt. Runway 27 must be chosen with an excess within
//! ±0.4 km of the paper's 2.9 km at 30° and 45° bank.

use std::path::PathBuf;

use reachmap::catalogue::import::sites_file;
use reachmap::catalogue::landing::landing_options;
use reachmap::catalogue::Site;
use reachmap::flight::aero::atmosphere::Atmosphere;
use reachmap::flight::aero::speed_to_fly::SpeedPolicy;
use reachmap::flight::aero::wind::{from_met, Wind};
use reachmap::flight::manoeuvre::circuit::{CircuitDirection, JoinLeg};
use reachmap::flight::manoeuvre::descent::{Descent, State};
use reachmap::flight::manoeuvre::turn::TurnModel;
use reachmap::flight::reach::{reach, Margins, ReachQuery, ReachResult};
use reachmap::flight::Physics;
use reachmap::flight::Vec2;
use reachmap::geodesy::{LatLon, LocalFrame};

use reachmap::flight::numeric::units::KT_MPS as KT;

fn runways() -> Vec<Site> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/sites/ema.csv");
    sites_file::load(&path).unwrap()
}

fn scenario(
    atmosphere: Atmosphere,
    policy: SpeedPolicy,
    bank_deg: f64,
    wind: Wind,
) -> Vec<ReachResult> {
    scenario_delayed(atmosphere, policy, bank_deg, wind, 0.0)
}

fn scenario_delayed(
    atmosphere: Atmosphere,
    policy: SpeedPolicy,
    bank_deg: f64,
    wind: Wind,
    delay_s: f64,
) -> Vec<ReachResult> {
    let runways = runways();
    let egnx = runways.iter().find(|r| r.id == "EGNX-09-27").unwrap();
    // The real thresholds (OurAirports).
    let (end1, end2) = (egnx.ends[0].position, egnx.ends[1].position);
    assert_eq!(end1, LatLon::new(52.830601, -1.34957));
    assert_eq!(end2, LatLon::new(52.831402, -1.30667));
    let iap_frame = LocalFrame::new(end1);
    let iap = (iap_frame.to_local(end1) + iap_frame.to_local(end2)) * 0.5;
    let aircraft = iap_frame.to_latlon(iap + Vec2::new(0.0, 6000.0));
    let frame = LocalFrame::new(aircraft);
    let descent = Descent {
        polar: reachmap::aircraft::resolve("c182").unwrap().polar,
        wind,
        turn_model: TurnModel::instant(bank_deg.to_radians()),
        atmosphere,
        policy,
        physics: match atmosphere {
            Atmosphere::Isa => Physics::ENERGY,
            Atmosphere::SeaLevel => Physics::SmallAngle,
        },
    };
    let query = ReachQuery {
        start: State::at_origin(1088.0, 0.0),
        delay_s,
        circuit_bank_rad: bank_deg.to_radians(),
        circuit_speeds: Default::default(),
        margins: Margins::default(),
    };
    let options = landing_options(runways.iter().enumerate(), &frame);
    assert_eq!(options.len(), 10);
    reach(&descent, &query, &options).unwrap()
}

fn wind() -> Wind {
    Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT))
}

fn assert_runway_27_first(r: &[ReachResult], label: &str) {
    let best = &r[0];
    let heading = best.option.landing_heading_rad.to_degrees();
    assert!(
        (heading - 270.0).abs() < 2.0,
        "{label}: first is heading {heading}"
    );
    assert_eq!(
        (best.join.direction, best.join.leg),
        (CircuitDirection::Clockwise, JoinLeg::Base),
        "{label}"
    );
    let e = best.excess_m.unwrap();
    assert!((e - 2900.0).abs() <= 400.0, "{label}: excess {e}");
    assert!(best.reachable, "{label}");
    // Runway 09 of EGNX is reachable too, with less to spare (row 10).
    let r09 = r
        .iter()
        .find(|x| {
            x.option.site_index == best.option.site_index
                && x.option.landing_heading_rad.to_degrees() < 180.0
        })
        .unwrap();
    assert!(
        r09.reachable && r09.excess_m.unwrap() < e,
        "{label}: 09 {:?}",
        r09.excess_m
    );
    // The neighbours (15 km and 27 km away) are out of reach from 1088 m.
    assert!(r
        .iter()
        .filter(|x| x.reachable)
        .all(|x| x.option.site_index == best.option.site_index));
}

/// Runway 27 comes first at `bank_deg`, in the paper model and in the corrected one.
fn assert_runway_27_first_in_both_models(bank_deg: f64) {
    for (atm, pol, label) in [
        (Atmosphere::SeaLevel, SpeedPolicy::BestGlide, "paper"),
        (Atmosphere::Isa, SpeedPolicy::Optimal, "corrected"),
    ] {
        assert_runway_27_first(&scenario(atm, pol, bank_deg, wind()), label);
    }
}

#[test]
fn runway_27_at_45_degrees_paper_and_corrected() {
    assert_runway_27_first_in_both_models(45.0);
}

#[test]
fn runway_27_at_30_degrees_paper_and_corrected() {
    assert_runway_27_first_in_both_models(30.0);
}

#[test]
fn paper_model_numbers_match_spec_row_9_on_the_real_runway() {
    // Row 9 is for an idealised 09/27 (exactly east–west); the real runway is 088.7°/268.7°, so
    // the join point moves a few tens of metres: compare to ±100 m, still far inside ±0.4 km.
    let still = scenario(
        Atmosphere::SeaLevel,
        SpeedPolicy::BestGlide,
        45.0,
        Wind::Calm,
    );
    assert!(
        (still[0].excess_m.unwrap() - 2984.0).abs() < 100.0,
        "{:?}",
        still[0].excess_m
    );
    let windy = scenario(Atmosphere::SeaLevel, SpeedPolicy::BestGlide, 45.0, wind());
    assert!(
        (windy[0].excess_m.unwrap() - 3187.0).abs() < 100.0,
        "{:?}",
        windy[0].excess_m
    );
}

#[test]
fn the_binary_chooses_runway_27() {
    let runways = runways();
    let egnx = &runways[0];
    let (end1, end2) = (egnx.ends[0].position, egnx.ends[1].position);
    let f = LocalFrame::new(end1);
    let iap = (f.to_local(end1) + f.to_local(end2)) * 0.5;
    let ac = f.to_latlon(iap + Vec2::new(0.0, 6000.0));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_reachmap"))
        .args([
            "reach",
            "--aircraft",
            "c182",
            "--sites",
            &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("data/sites/ema.csv")
                .display()
                .to_string(),
            "--lat",
            &ac.lat_deg.to_string(),
            "--lon",
            &ac.lon_deg.to_string(),
            "--alt",
            "1088",
            "--heading",
            "0",
            "--wind",
            "270/10kt",
            "--bank",
            "45",
            "--circuit-bank",
            "45",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let first = &doc["sites"][0];
    assert_eq!(first["site_id"], "EGNX-09-27");
    assert!((first["landing_heading_deg"].as_f64().unwrap() - 270.0).abs() < 2.0);
    assert_eq!(first["circuit"], "clockwise");
    assert_eq!(first["join"], "base");
    assert!((first["excess_m"].as_f64().unwrap() - 2900.0).abs() <= 400.0);
    assert_eq!(doc["margins"]["glide_ratio_factor"], 1.0);
}

#[test]
fn a_30_second_reaction_delay_eats_the_margin() {
    // Paper model, still air: 30 s straight north at V_io = 46.115 m/s first moves the aircraft
    // 1383 m farther away and costs 30 Vs_io = 103.5 m, i.e. about 1383 + 103.5 × 13.37 = 2767 m of
    // the 2984 m excess (the turn back then changes slightly).
    let now = scenario(
        Atmosphere::SeaLevel,
        SpeedPolicy::BestGlide,
        45.0,
        Wind::Calm,
    );
    let late = scenario_delayed(
        Atmosphere::SeaLevel,
        SpeedPolicy::BestGlide,
        45.0,
        Wind::Calm,
        30.0,
    );
    let (e0, e30) = (now[0].excess_m.unwrap(), late[0].excess_m.unwrap());
    assert!((e0 - e30 - 2767.0).abs() < 60.0, "{e0} → {e30}");
    // The required height counts the delay's loss too.
    let dh = late[0].required_height_m.unwrap() - now[0].required_height_m.unwrap();
    assert!(dh > 103.5 + 1383.0 / 13.3731 - 10.0, "{dh}");
}
