//! Conservative bounds that prune landing sites before they are solved (method §11): how far
//! the aircraft can glide over the ground while losing a height, and how far a circuit's join
//! point lies from its aiming point (method §10).
//!
//! No site outside these bounds can be reached by any manoeuvre: per metre of height lost no
//! flight path moves the aircraft farther toward a point than G_max + max(w·û, 0)/Vs_min (EAS sink
//! ≤ any true sink), stretched by the energy physics' largest favourable-shear gain, plus the
//! height the start airspeed's kinetic energy can buy back.

use crate::aero::physics::Physics;
use crate::aero::polar::Polar;
use crate::aero::wind::Wind;
use crate::manoeuvre::circuit::Circuit;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::speeds::Speeds;
use crate::numeric::units::G0;
use crate::Vec2;

/// Join offset assumed when no circuit can be flown at the bank in the air of the highest
/// circuit (m): 10 km covers the circuits of gliders with L/D 40.
pub const FALLBACK_JOIN_OFFSET_M: f64 = 10_000.0;

/// Upper bounds on the ground distance a descent covers, per query (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBound {
    /// Ground distance per metre of height in any direction: (G_max + w_max/Vs_min)·shear gain.
    per_m: f64,
    /// Best glide ratio G_max (air distance per metre of height).
    glide_ratio: f64,
    /// 1 / smallest sink (s per metre of height): wind drift per metre is at most w / Vs_min.
    drift_s_per_m: f64,
    /// The wind when it is the same at every altitude (calm or constant), for direction-aware
    /// bounds; `None` for profiles.
    uniform_wind: Option<Vec2>,
    /// Upper bound on the ground distance flown during the reaction delay (m).
    delay_m: f64,
    /// Height the start airspeed's kinetic energy can buy back (m; energy physics).
    bonus_height_m: f64,
    /// How much a favourable shear can stretch the glide per metre (≥ 1; energy physics).
    shear_gain: f64,
}

impl RangeBound {
    /// The bounds of `descent` from `alt_m` at `start_eas_mps` after a reaction delay of
    /// `delay_s`, with `max_wind_mps` the strongest wind at any altitude and `lowest_alt_m` the
    /// lowest altitude the glide can end at.
    ///
    /// Per metre of height at most G_max + w_max/Vs_min of ground (Vs_min the smallest 1-g EAS
    /// sink over the speed limits, less 2 % for the 1/400 scan), times the energy physics' largest
    /// shear gain 1 + (V_T,max/g)·q_max (q_max = 2·max |Δw|/Δh over the profile's segments: the
    /// wind change plus the speed to fly's response to it, which is smaller); plus the height the
    /// start airspeed's kinetic energy buys back by slowing to the slowest straight speed at the
    /// lowest altitude, (V_T,start² − V_T,min²)/(2g); the reaction delay flown at the start or
    /// best-glide speed with the wind.
    pub fn new(
        descent: &Descent,
        alt_m: f64,
        delay_s: f64,
        max_wind_mps: f64,
        start_eas_mps: f64,
        lowest_alt_m: f64,
    ) -> Self {
        let polar = &descent.polar;
        let limits = polar.limits();
        let best = polar.best_glide();
        let min_sink = (0..=400)
            .map(|i| {
                let v = limits.stall_eas_mps
                    + (limits.never_exceed_eas_mps - limits.stall_eas_mps) * f64::from(i) / 400.0;
                polar.sink_eas_mps(v, 1.0)
            })
            .filter(|s| s.is_finite() && *s > 0.0)
            .fold(f64::INFINITY, f64::min)
            * 0.98;
        let sigma = descent.atmosphere.sigma(alt_m).max(0.1);
        let (bonus_height_m, shear_gain) = match descent.physics {
            Physics::SmallAngle => (0.0, 1.0),
            Physics::Energy { .. } => {
                let (v_low, v_high) = polar.speed_range_eas(1.0);
                // The slowest TAS is at the lowest altitude (largest σ).
                let sigma_low = descent.atmosphere.sigma(lowest_alt_m);
                let bonus = (start_eas_mps.powi(2) / sigma - v_low.powi(2) / sigma_low).max(0.0)
                    / (2.0 * G0);
                let knots = descent.wind.breakpoints_m();
                let shear_max = knots
                    .windows(2)
                    .map(|k| {
                        (descent.wind.at(k[1]) - descent.wind.at(k[0])).norm()
                            / (k[1] - k[0]).max(1e-9)
                    })
                    .fold(0.0, f64::max);
                (bonus, 1.0 + v_high / sigma.sqrt() / G0 * 2.0 * shear_max)
            }
        };
        RangeBound {
            per_m: (best.glide_ratio + max_wind_mps / min_sink) * shear_gain,
            glide_ratio: best.glide_ratio,
            drift_s_per_m: 1.0 / min_sink,
            uniform_wind: match &descent.wind {
                Wind::Calm => Some(Vec2::ZERO),
                Wind::Constant(w) => Some(*w),
                Wind::Profile(_) => None,
            },
            delay_m: delay_s * (start_eas_mps.max(best.v_eas_mps) / sigma.sqrt() + max_wind_mps),
            bonus_height_m,
            shear_gain,
        }
    }

    /// A conservative upper bound on the ground distance (m) covered in any direction while
    /// descending `height_m`, the reaction delay included.
    pub fn range_m(&self, height_m: f64) -> f64 {
        (height_m + self.bonus_height_m).max(0.0) * self.per_m + self.delay_m
    }

    /// The least height (m) any descent loses to cover `distance_m` of ground: the inverse of
    /// [`Self::range_m`] (none within the delay's distance and the kinetic energy's bonus).
    pub fn least_height_m(&self, distance_m: f64) -> f64 {
        ((distance_m - self.delay_m) / self.per_m - self.bonus_height_m).max(0.0)
    }

    /// The least height (m) a steady glide loses over `distance_m` of ground: the per-metre bound
    /// alone, without the delay's distance and the kinetic energy's bonus, which a descent spends
    /// once and a straight glide between two of its points does not (method §14.11, eq 97).
    pub fn least_glide_height_m(&self, distance_m: f64) -> f64 {
        (distance_m / self.per_m).max(0.0)
    }

    /// [`Self::range_m`] for targets in a cone around the unit direction `toward`: the ground
    /// displacement projected on a direction û gains at most w·û / Vs_min per metre of height
    /// from the wind (nothing from a headwind), and every direction within the cone of
    /// half-angle θ differs from `toward` by a chord of at most `cone_chord` = 2 sin(θ/2).
    /// A wind profile falls back to [`Self::range_m`].
    pub fn toward_m(&self, height_m: f64, toward: Vec2, cone_chord: f64) -> f64 {
        let Some(w) = self.uniform_wind else {
            return self.range_m(height_m);
        };
        let w_u = w.dot(toward) + w.norm() * cone_chord;
        (height_m + self.bonus_height_m).max(0.0)
            * self.shear_gain
            * (self.glide_ratio + w_u.max(0.0) * self.drift_s_per_m)
            + self.delay_m
    }
}

/// Farthest a circuit join point lies from its aiming point (m), 1 % over, for circuits flown at
/// `bank_rad` and the configured `speeds` ([`Circuit::flown`]) by an aircraft with `polar` in air
/// of density ratio `sigma` (circuits grow as 1/σ: pass the thinnest air a reachable circuit can
/// be in). Scans the join chosen from 72 bearings 100 km out (every Table 1 sector is wider than
/// 5°, method §10); [`FALLBACK_JOIN_OFFSET_M`] when no circuit can be flown there at that bank.
pub fn join_offset_bound_m(polar: &Polar, speeds: &Speeds, sigma: f64, bank_rad: f64) -> f64 {
    match Circuit::flown(polar, speeds, sigma, bank_rad) {
        Ok(c) => {
            (0..72)
                .map(|k| {
                    let b = f64::from(k) * std::f64::consts::TAU / 72.0;
                    c.join(Vec2::ZERO, 0.0, Vec2::heading(b) * 100_000.0)
                        .point
                        .norm()
                })
                .fold(0.0, f64::max)
                * 1.01
        }
        Err(_) => FALLBACK_JOIN_OFFSET_M,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::atmosphere::Atmosphere;
    use crate::aero::polar::{Polar, SpeedLimits};
    use crate::aero::speed_to_fly::SpeedPolicy;
    use crate::aero::wind::{WindKnot, WindProfile};
    use crate::manoeuvre::turn::TurnModel;

    /// Vs = a V³ + b / V with a = 1e-5, b = 30, limits 20–80 m/s. By hand: best glide where
    /// a V² + b / V² is least, V⁴ = b/a = 3e6, V = 41.6179 m/s, G = 1/(2√(ab)) = 28.8675; least
    /// sink where 3aV² = b/V², V⁴ = b/(3a) = 1e6, V = 31.6228, Vs = 0.316228 + 0.948683 =
    /// 1.264911 m/s (the 1/400 scan's nearest speed, 31.55, sinks 1e-5 m/s more).
    fn descent(wind: Wind, physics: Physics) -> Descent {
        let limits = SpeedLimits {
            stall_eas_mps: 20.0,
            never_exceed_eas_mps: 80.0,
        };
        Descent {
            polar: Polar::parabolic(1e-5, 30.0, limits).unwrap(),
            wind,
            turn_model: TurnModel::instant(45f64.to_radians()),
            atmosphere: Atmosphere::SeaLevel,
            policy: SpeedPolicy::Optimal,
            physics,
        }
    }

    const G: f64 = 28.867_513;
    const V_BG: f64 = 41.617_915;
    const VS_MIN: f64 = 1.264_911;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn still_air_range_is_the_best_glide_ratio_times_the_height() {
        let d = descent(Wind::Calm, Physics::SmallAngle);
        let b = RangeBound::new(&d, 1000.0, 0.0, 0.0, V_BG, -500.0);
        assert!(
            close(b.range_m(1000.0), G * 1000.0, 1e-6),
            "{}",
            b.range_m(1000.0)
        );
        assert_eq!(b.range_m(-10.0), 0.0);
        // Its inverse: 28.8675 km of ground cost at least 1000 m; none is free.
        assert!(close(b.least_height_m(G * 1000.0), 1000.0, 1e-6));
        assert_eq!(b.least_height_m(0.0), 0.0);
        // Calm: no direction gains anything from the wind.
        assert!(close(
            b.toward_m(1000.0, Vec2::new(1.0, 0.0), 0.5),
            G * 1000.0,
            1e-6
        ));
    }

    #[test]
    fn wind_adds_its_drift_per_metre_of_least_sink_and_only_downwind() {
        // Wind 10 m/s toward the east: drift ≤ 10 / (0.98·1.264911) = 8.0670 m per metre.
        let d = descent(Wind::Constant(Vec2::new(10.0, 0.0)), Physics::SmallAngle);
        let b = RangeBound::new(&d, 1000.0, 30.0, 10.0, V_BG, -500.0);
        let drift = 10.0 / (0.98 * VS_MIN);
        // Delay: 30 s at best glide (σ ≡ 1) plus the wind, 30·(41.6179 + 10) = 1548.54 m.
        let delay = 30.0 * (V_BG + 10.0);
        assert!(close(b.range_m(1000.0), (G + drift) * 1000.0 + delay, 1e-5));
        let east = b.toward_m(1000.0, Vec2::new(1.0, 0.0), 0.0);
        assert!(close(east, (G + drift) * 1000.0 + delay, 1e-5), "{east}");
        let west = b.toward_m(1000.0, Vec2::new(-1.0, 0.0), 0.0);
        assert!(close(west, G * 1000.0 + delay, 1e-6), "{west}");
        // North, in a cone of chord 0.2: the wind component can reach 0 + 10·0.2 = 2 m/s.
        let north = b.toward_m(1000.0, Vec2::new(0.0, 1.0), 0.2);
        let expected = (G + 2.0 / (0.98 * VS_MIN)) * 1000.0 + delay;
        assert!(close(north, expected, 1e-5), "{north} vs {expected}");
    }

    #[test]
    fn energy_physics_buys_back_kinetic_energy_and_stretches_with_shear() {
        // Calm: starting at 60 m/s EAS, slowing to 1.05·20 = 21 m/s gives back
        // (60² − 21²)/(2·9.80665) = 161.06 m of height.
        let calm = descent(Wind::Calm, Physics::ENERGY);
        let b = RangeBound::new(&calm, 1000.0, 0.0, 0.0, 60.0, -500.0);
        let bonus = (3600.0 - 441.0) / (2.0 * 9.806_65);
        assert!(close(b.range_m(1000.0), G * (1000.0 + bonus), 1e-6));
        // A profile from calm at 0 m to 10 m/s at 1000 m: shear 0.01 /s, gain
        // 1 + (80/9.80665)·2·0.01 = 1.163155; a profile has no direction-aware bound.
        let knots = [
            WindKnot {
                alt_m: 0.0,
                from_rad: 0.0,
                speed_mps: 0.0,
            },
            WindKnot {
                alt_m: 1000.0,
                from_rad: 0.0,
                speed_mps: 10.0,
            },
        ];
        let profile = descent(
            Wind::Profile(WindProfile::new(&knots).unwrap()),
            Physics::ENERGY,
        );
        let b = RangeBound::new(&profile, 1000.0, 0.0, 10.0, 60.0, -500.0);
        let gain = 1.0 + 80.0 / 9.806_65 * 0.02;
        let expected = (1000.0 + bonus) * (G + 10.0 / (0.98 * VS_MIN)) * gain;
        assert!(
            close(b.range_m(1000.0), expected, 1e-5),
            "{}",
            b.range_m(1000.0)
        );
        assert_eq!(
            b.toward_m(1000.0, Vec2::new(1.0, 0.0), 0.0),
            b.range_m(1000.0)
        );
        // Within a straight glide neither the bonus nor the delay is spent again: 1000 m of
        // height per (G + 10/(0.98·Vs_min))·gain metres of ground.
        let per_m = (G + 10.0 / (0.98 * VS_MIN)) * gain;
        assert!(close(b.least_glide_height_m(per_m * 1000.0), 1000.0, 1e-5));
        let delayed = RangeBound::new(&calm, 1000.0, 30.0, 0.0, 60.0, -500.0);
        // 100 m of glide: the descent's bound spends the 30 s delay's 1800 m and the 161 m bonus.
        assert!(close(delayed.least_glide_height_m(G * 100.0), 100.0, 1e-6));
        assert_eq!(delayed.least_height_m(G * 100.0), 0.0);
        assert_eq!(delayed.least_glide_height_m(-1.0), 0.0);
    }

    /// The glide-piece bound (method §14.11, eq 97) against the integrated glide itself: between
    /// any two points of a straight glide along a held track, in calm, a constant wind and a
    /// sheared profile, with the energy physics, the height lost is at least the bound, and in
    /// calm within 0.5 % of it.
    #[test]
    fn a_straight_glide_loses_at_least_the_glide_bound() {
        let c182 = crate::test_support::c182();
        let profile = Wind::Profile(
            WindProfile::rule_of_thumb(
                250f64.to_radians(),
                12.0,
                60.0,
                crate::aero::wind::Hemisphere::Northern,
            )
            .unwrap(),
        );
        let winds = [
            Wind::Calm,
            Wind::Constant(crate::aero::wind::from_met(1.0, 9.0)),
            profile,
        ];
        for wind in winds {
            let calm = wind == Wind::Calm;
            let d = Descent {
                polar: c182.clone(),
                wind,
                turn_model: TurnModel::instant(45f64.to_radians()),
                atmosphere: Atmosphere::Isa,
                policy: SpeedPolicy::Optimal,
                physics: Physics::ENERGY,
            };
            let max_wind = [0.0, 500.0, 1000.0, 1500.0, 2500.0, 4000.0]
                .iter()
                .map(|&h| d.wind.at(h).norm())
                .fold(0.0, f64::max);
            let from = 2500.0;
            let b = RangeBound::new(&d, from, 0.0, max_wind, 90.0, -1000.0);
            for track_deg in [0.0, 70.0, 160.0, 250.0, 330.0] {
                let track = f64::to_radians(track_deg);
                let alt =
                    |km: f64| from - d.height_for_track_distance(track, from, km * 1e3).unwrap();
                for (i, j) in [
                    (0.0, 1.0),
                    (3.0, 4.0),
                    (2.0, 9.0),
                    (10.0, 11.0),
                    (0.0, 20.0),
                ] {
                    let lost = alt(i) - alt(j);
                    let bound = b.least_glide_height_m((j - i) * 1e3);
                    assert!(lost >= bound, "{:?} {track_deg}°: {lost} < {bound}", d.wind);
                    if calm {
                        assert!(
                            lost <= bound * 1.005,
                            "calm {track_deg}°: {lost} vs {bound}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn c182_join_offset_is_its_base_join_point() {
        // method §10 table at 45°, σ = 1: the base join and downwind points lie at
        // (±1288.9, ±2038.1) m from the aiming point, √(1288.9² + 2038.1²) = 2411.45 m, the
        // farthest of the join points; 1 % over is 2435.6 m.
        let polar = crate::test_support::c182();
        let none = Speeds::default();
        let r = join_offset_bound_m(&polar, &none, 1.0, 45f64.to_radians());
        assert!((r - 2435.6).abs() < 0.5, "{r}");
        // No circuit at 10° (below the 21° minimum): the fallback.
        assert_eq!(
            join_offset_bound_m(&polar, &none, 1.0, 10f64.to_radians()),
            FALLBACK_JOIN_OFFSET_M
        );
        // A faster glide flies a shorter final, so its join points lie nearer the aiming point.
        let fast = Speeds {
            glide_eas_mps: Some(52.0),
            turn_eas_mps: None,
        };
        assert!(join_offset_bound_m(&polar, &fast, 1.0, 45f64.to_radians()) < r);
    }
}
