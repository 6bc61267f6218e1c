//! Test fixtures: the shipped Cessna 182 (`data/aircraft/c182.toml`: the paper's Table 2 geometry,
//! method §2, and the POH speed limits), one definition for the core's unit tests and, through
//! the `test-support` feature, the main crate's tests and benches (which check that the profile
//! it loads is exactly this polar), with the descents, wind profiles and exact-glide oracle the
//! tests share. Not compiled into normal builds.

use crate::aero::atmosphere::Atmosphere;
use crate::aero::physics::Physics;
use crate::aero::polar::{Polar, PolarGeometry, SpeedLimits};
use crate::aero::speed_to_fly::SpeedPolicy;
use crate::aero::wind::{Wind, WindKnot, WindProfile};
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::glide::{glide_track, GlideSettings};
use crate::manoeuvre::turn::TurnModel;

/// Paper Table 2 (method §2): A = 1.758145e-5 s²/m², B = 79.5104 m²/s²; V_io = 46.115 m/s
/// EAS, L/D 13.373.
pub const C182_GEOMETRY: PolarGeometry = PolarGeometry {
    cd0: 0.0245,
    wing_area_m2: 16.16,
    aspect_ratio: 7.48,
    k: 1.3408,
    weight_n: 13793.0,
};

/// POH limits: clean stall 56 KCAS, V_NE 175 KIAS.
pub const C182_LIMITS: SpeedLimits = SpeedLimits {
    stall_eas_mps: 28.81,
    never_exceed_eas_mps: 90.03,
};

/// The profile's default bank, degrees (no roll rate: instant bank).
pub const C182_DEFAULT_BANK_DEG: f64 = 45.0;

/// The C182 polar of the shipped profile.
pub fn c182() -> Polar {
    Polar::from_geometry(&C182_GEOMETRY, C182_LIMITS).expect("the C182 fixture is a valid polar")
}

/// The C182 descent the table tests build their tables for: default turn model, ISA, the
/// optimal speed policy, in `wind` with `physics`.
pub fn c182_descent(wind: Wind, physics: Physics) -> Descent {
    Descent {
        polar: c182(),
        wind,
        turn_model: TurnModel::default(),
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::Optimal,
        physics,
    }
}

/// A wind profile from its knots: (altitude AMSL m, direction the wind blows from in degrees,
/// speed m/s).
pub fn profile(knots: &[(f64, f64, f64)]) -> WindProfile {
    let knots: Vec<WindKnot> = knots
        .iter()
        .map(|&(alt_m, from_deg, speed_mps)| WindKnot {
            alt_m,
            from_rad: from_deg.to_radians(),
            speed_mps,
        })
        .collect();
    WindProfile::new(&knots).expect("the profile fixture is valid")
}

/// The exact start altitude (m) of the flat glide that covers `distance_m` along `track_rad` and
/// arrives at `alt_to_m` (ISA, optimal speeds, `physics`): bisection on altitude with the exact
/// straight glide [`glide_track`] (method §14.2), the oracle the tables are tested against.
pub fn exact_start_alt_m(
    polar: &Polar,
    wind: &Wind,
    physics: Physics,
    track_rad: f64,
    alt_to_m: f64,
    distance_m: f64,
) -> f64 {
    let settings = GlideSettings {
        policy: SpeedPolicy::Optimal,
        atmosphere: Atmosphere::Isa,
        physics,
    };
    let covered = |h: f64| {
        glide_track(polar, wind, track_rad, h, alt_to_m, &settings).map_or(0.0, |g| g.ground.norm())
    };
    let (mut lo, mut hi) = (alt_to_m, alt_to_m + 1.0);
    while covered(hi) < distance_m {
        hi = alt_to_m + 2.0 * (hi - alt_to_m);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) < distance_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
