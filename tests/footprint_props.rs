//! Properties of the footprints (proptest, fixed seed): still-air symmetry, monotonicity in
//! altitude and headwind, and the bearing envelope containing every heading-fan end point.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

use reachmap::flight::aero::atmosphere::Atmosphere;
use reachmap::flight::aero::speed_to_fly::SpeedPolicy;
use reachmap::flight::aero::wind::{from_met, Wind};
use reachmap::flight::manoeuvre::descent::{Descent, State};
use reachmap::flight::manoeuvre::turn::TurnModel;
use reachmap::flight::numeric::stop::NeverStop;
use reachmap::flight::numeric::units::KT_MPS;
use reachmap::flight::reach::footprint::{heading_fan, BearingEnvelope};
use reachmap::flight::Physics;
use reachmap::flight::Vec2;

fn config() -> Config {
    Config {
        cases: 24,
        rng_seed: RngSeed::Fixed(0x5eed_2014),
        failure_persistence: None,
        ..Config::default()
    }
}

/// A uniform wind blowing from `from_deg` at `kt` knots.
fn wind_from_kt(from_deg: f64, kt: f64) -> Wind {
    Wind::Constant(from_met(from_deg.to_radians(), kt * KT_MPS))
}

fn descent(bank_deg: f64, wind: Wind, model: bool) -> Descent {
    let (atmosphere, policy, physics) = if model {
        (Atmosphere::Isa, SpeedPolicy::Optimal, Physics::ENERGY)
    } else {
        (
            Atmosphere::SeaLevel,
            SpeedPolicy::BestGlide,
            Physics::SmallAngle,
        )
    };
    Descent {
        polar: reachmap::aircraft::resolve("c182").unwrap().polar,
        wind,
        turn_model: TurnModel::instant(bank_deg.to_radians()),
        atmosphere,
        policy,
        physics,
    }
}

fn start(alt_m: f64, heading_deg: f64) -> State {
    State {
        position: Vec2::ZERO,
        alt_m,
        heading_rad: heading_deg.to_radians(),
        time_s: 0.0,
    }
}

proptest! {
    #![proptest_config(config())]

    /// In still air a left turn by a mirrors a right turn by a about the initial heading.
    #[test]
    fn still_air_footprint_is_symmetric(
        alt in 400.0f64..3000.0, heading in 0.0f64..360.0, bank in 10.0f64..60.0, corrected: bool,
    ) {
        let d = descent(bank, Wind::Calm, corrected);
        let s = start(alt, heading);
        let fan = heading_fan(&d, s, 0.0, 0.0, 15f64.to_radians(), &NeverStop).unwrap();
        for f in &fan {
            let mirror = fan.iter().find(|g| (g.turn_rad + f.turn_rad).abs() < 1e-9).unwrap();
            let (a, b) = (f.end.to_body(s.heading_rad), mirror.end.to_body(s.heading_rad));
            prop_assert!((a.x + b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6, "{a:?} vs {b:?}");
        }
    }

    /// More height never shrinks the footprint, along any turn of the fan.
    #[test]
    fn range_grows_with_altitude(
        alt in 400.0f64..3000.0, extra in 1.0f64..1000.0, bank in 10.0f64..60.0,
        wind_from in 0.0f64..360.0, wind_kt in 0.0f64..25.0, corrected: bool,
    ) {
        let w = wind_from_kt(wind_from, wind_kt);
        let d = descent(bank, w, corrected);
        let step = 30f64.to_radians();
        let low = heading_fan(&d, start(alt, 0.0), 0.0, 0.0, step, &NeverStop).unwrap();
        let high = heading_fan(&d, start(alt + extra, 0.0), 0.0, 0.0, step, &NeverStop).unwrap();
        for l in &low {
            let h = high.iter().find(|h| (h.turn_rad - l.turn_rad).abs() < 1e-9).unwrap();
            prop_assert!(h.end.norm() > l.end.norm(), "turn {}", l.turn_rad);
        }
    }

    /// A stronger headwind never lengthens the straight-ahead (upwind) range.
    #[test]
    fn more_headwind_never_lengthens_the_upwind_range(
        alt in 400.0f64..3000.0, heading in 0.0f64..360.0, kt in 0.0f64..40.0, more in 0.5f64..30.0,
        corrected: bool,
    ) {
        let range = |kt: f64| {
            // Wind from straight ahead.
            let w = wind_from_kt(heading, kt);
            let d = descent(45.0, w, corrected);
            let fan = heading_fan(&d, start(alt, heading), 0.0, 0.0, std::f64::consts::PI, &NeverStop).unwrap();
            fan.iter().find(|f| f.turn_rad == 0.0).unwrap().end.norm()
        };
        prop_assert!(range(kt + more) <= range(kt) + 1e-9);
    }

    /// Every heading-fan end point lies within the bearing envelope along its bearing.
    #[test]
    fn envelope_contains_every_fan_end_point(
        alt in 400.0f64..2500.0, heading in 0.0f64..360.0, bank in 10.0f64..60.0,
        wind_from in 0.0f64..360.0, wind_kt in 0.0f64..25.0, corrected: bool,
    ) {
        let w = wind_from_kt(wind_from, wind_kt);
        let d = descent(bank, w, corrected);
        let s = start(alt, heading);
        let env = BearingEnvelope::new(&d, s, 0.0, 0.0, &NeverStop).unwrap();
        for f in heading_fan(&d, s, 0.0, 0.0, 20f64.to_radians(), &NeverStop).unwrap() {
            let e = env.along(f.end.bearing()).unwrap();
            let reach = e.map_or(0.0, |e| e.max_range_m);
            // Bisection refines crossings to 0.5°/2⁴⁰ of turn: the end point is on the curve.
            prop_assert!(reach >= f.end.norm() - 1e-6, "turn {:.1}°: fan {} > envelope {}",
                f.turn_rad.to_degrees(), f.end.norm(), reach);
        }
    }
}
