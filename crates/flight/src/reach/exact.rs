//! Which landing sites can be reached, and with how much to spare (method §10, §11, §14.12).
//!
//! For each landing direction of each site: the circuit (method §10, σ at z_site + 300 m), the join
//! point chosen by relative bearing, then the target-directed test (method §11): for each turn
//! direction and turn angle a ∈ [0, 2π] the heading after the turn must be the heading that
//! holds the ground track from the turn's end to the join point (crabbing into the crosswind,
//! method §14.2). Roots are found by a 1° scan and Brent refinement. The required height is the
//! turn's loss plus the straight glide's; the excess distance is the spare height times the ground
//! glide ratio along the final track at the join altitude. The best root over both turn
//! directions wins.

use std::f64::consts::{PI, TAU};

use super::query::{
    LandingOption, Margins, ReachError, ReachQuery, ReachResult, CIRCUIT_SIGMA_HEIGHT_M,
};
use super::rank::rank;
use crate::manoeuvre::circuit::{Circuit, CircuitError};
use crate::manoeuvre::descent::{Descent, DescentError, State, TurnPath};
use crate::manoeuvre::glide::Hold;
use crate::manoeuvre::integrate::StraightMode;
use crate::manoeuvre::speeds::SpeedSchedule;
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::root::brent_root;
use crate::numeric::stop::{NeverStop, Stop};
use crate::Vec2;

/// Scan step of the turn angle (rad): 1°.
const SCAN_RAD: f64 = TAU / 360.0;
/// Root tolerance on the turn angle (rad).
const ROOT_TOL_RAD: f64 = 1e-9;
/// The best way found to a target point: the answer of a [`PathSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Path {
    /// Height from the solver's start state down to the join point's arrival (m).
    pub(crate) required_height_m: f64,
    /// Signed turn (rad, positive = right).
    pub(crate) turn_rad: f64,
    /// Ground track of the straight glide to the target (rad).
    pub(crate) track_rad: f64,
    /// The turn's airspeed, EAS (m/s).
    pub(crate) turn_eas_mps: f64,
    /// The straight leg's airspeed where it starts, EAS (m/s).
    pub(crate) leg_start_eas_mps: f64,
}

/// The method §11 target-directed solve from one start state: exactly ([`ExactSolver`]) or with the
/// straight glide read off a lookup table (`reach_table`).
pub(crate) trait PathSolver {
    /// The lowest-height turn-then-straight path to `p` over both turn directions, if any.
    fn best_path(&self, p: Vec2) -> Result<Option<Path>, DescentError>;
    /// Ground distance per metre of height holding `track_rad` at `alt_m`.
    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError>;
    /// The airspeed flown holding `track_rad` at `alt_m` (EAS, m/s).
    fn leg_eas_mps(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError>;
}

/// Signed angle wrapped to (−π, π].
pub(crate) fn wrap_pi(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(TAU) - PI;
    if y == -PI {
        PI
    } else {
        y
    }
}

/// The exact solve: the speed to fly on the straight leg is solved at every scan point
/// (method §14.2).
struct ExactSolver<'a> {
    descent: &'a Descent,
    paths: [TurnPath<'a>; 2],
}

impl<'a> ExactSolver<'a> {
    fn new(descent: &'a Descent, s: State) -> Result<Self, DescentError> {
        Ok(ExactSolver {
            descent,
            paths: descent.turn_paths(s)?,
        })
    }

    /// The target-directed solve of method §11 for target `p` on one side's turns: the lowest
    /// required height over the roots of the heading mismatch, or `None` if no root exists.
    fn solve_side(&self, path: &TurnPath<'_>, p: Vec2) -> Result<Option<Path>, DescentError> {
        let descent = self.descent;
        let start_alt = path.start().alt_m;
        let heading0 = path.start().heading_rad;
        let sign = path.side().sign();
        // Heading mismatch after turning a: the turn's heading minus the heading that holds the
        // track from the turn's end to p.
        let mismatch = |a: f64| -> Result<(f64, f64, f64), DescentError> {
            let t = path.at(a)?;
            let v = p - t.state.position;
            let track = v.bearing();
            let m = descent.motion(Hold::Track(track), t.state.alt_m)?;
            let f = wrap_pi(heading0 + sign * a - (track + m.crab_rad));
            Ok((f, track, v.norm()))
        };
        let mut best: Option<Path> = None;
        let (mut a0, (mut f0, _, _)) = (0.0, mismatch(0.0)?);
        for k in 1..=360 {
            let a1 = (f64::from(k) * SCAN_RAD).min(TAU);
            let (f1, _, _) = mismatch(a1)?;
            // A sign change, not the ±π wrap of the mismatch (which is the target behind the track).
            if f0 * f1 <= 0.0 && (f1 - f0).abs() < PI {
                let a = brent_root(
                    |a| Ok::<f64, DescentError>(mismatch(a)?.0),
                    a0,
                    a1,
                    f0,
                    f1,
                    ROOT_TOL_RAD,
                )?;
                let t = path.at(a)?;
                let (_, track, dist) = mismatch(a)?;
                // The exit speed change (energy physics), then the straight glide.
                let leg_eas_mps = descent.motion(Hold::Track(track), t.state.alt_m)?.v_eas_mps;
                let s = descent.roll_out(&t, leg_eas_mps);
                let straight = descent.height_for_track_distance(track, s.alt_m, dist);
                // A glide that cannot be covered within the glide model's height range is no path.
                if let Ok(h) = straight {
                    let required = start_alt - s.alt_m + h;
                    if best.is_none_or(|b| required < b.required_height_m) {
                        best = Some(Path {
                            required_height_m: required,
                            turn_rad: sign * a,
                            track_rad: track,
                            turn_eas_mps: path.turn_eas_mps(),
                            leg_start_eas_mps: leg_eas_mps,
                        });
                    }
                }
            }
            a0 = a1;
            f0 = f1;
        }
        Ok(best)
    }
}

impl PathSolver for ExactSolver<'_> {
    fn best_path(&self, p: Vec2) -> Result<Option<Path>, DescentError> {
        let mut best = None;
        for path in &self.paths {
            if let Some(s) = self.solve_side(path, p)? {
                if best.is_none_or(|b: Path| s.required_height_m < b.required_height_m) {
                    best = Some(s);
                }
            }
        }
        Ok(best)
    }

    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError> {
        Ok(self
            .descent
            .motion(Hold::Track(track_rad), alt_m)?
            .ground_glide_ratio())
    }

    fn leg_eas_mps(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError> {
        Ok(self
            .descent
            .motion(Hold::Track(track_rad), alt_m)?
            .v_eas_mps)
    }
}

pub(crate) fn check_margins(m: &Margins) -> Result<(), ReachError> {
    let bad = |field, value, allowed| {
        Err(ReachError::OutOfRange(OutOfRange {
            field,
            value,
            allowed,
        }))
    };
    if !(m.arrival_height_m.is_finite() && m.arrival_height_m >= 0.0) {
        return bad("arrival_height_m", m.arrival_height_m, "finite and ≥ 0");
    }
    if !(m.distance_fraction.is_finite() && (0.0..=1.0).contains(&m.distance_fraction)) {
        return bad("distance_fraction", m.distance_fraction, "in [0, 1]");
    }
    if !(m.glide_ratio_factor.is_finite()
        && m.glide_ratio_factor > 0.0
        && m.glide_ratio_factor <= 1.0)
    {
        return bad("glide_ratio_factor", m.glide_ratio_factor, "in (0, 1]");
    }
    Ok(())
}

/// Evaluate every landing option (method §11) and rank them: largest excess first,
/// unreachable-by-any- path last; within [`TIE_M`](super::query::TIE_M) the into-wind landing first.
///
/// The circuit bank is checked once at sea-level density (the widest valid range, method §10):
/// outside it the query is an error. A site so high that no circuit can be flown at that bank in
/// its thin air (base leg < 0) offers no landing and is left out of the answer, so one high site
/// never fails the whole query.
pub fn reach(
    descent: &Descent,
    query: &ReachQuery,
    options: &[LandingOption],
) -> Result<Vec<ReachResult>, ReachError> {
    reach_until(descent, query, options, &NeverStop)
}

/// [`reach`], checking `stop` before each landing option: [`ReachError::Stopped`] once it says so.
pub fn reach_until(
    descent: &Descent,
    query: &ReachQuery,
    options: &[LandingOption],
    stop: &dyn Stop,
) -> Result<Vec<ReachResult>, ReachError> {
    check_margins(&query.margins)?;
    let s = descent.delay(query.start, query.delay_s, f64::NEG_INFINITY)?;
    let raw = ExactSolver::new(descent, s)?;
    if query.margins.glide_ratio_factor == 1.0 {
        return evaluate(descent, query, options, s, &raw, None, stop);
    }
    let degraded = Descent {
        polar: descent
            .polar
            .with_glide_ratio_factor(query.margins.glide_ratio_factor)?,
        ..descent.clone()
    };
    let s_deg = degraded.delay(query.start, query.delay_s, f64::NEG_INFINITY)?;
    let deg = ExactSolver::new(&degraded, s_deg)?;
    evaluate(descent, query, options, s, &raw, Some((&deg, s_deg)), stop)
}

/// Rank `options` with `raw` solving from `s` (the state after the reaction delay) and, when the
/// glide-ratio margin is not 1, `degraded` solving from its own delayed state for the margins.
/// With no degraded solver the margins are taken off the raw path (the polar is the same).
/// `stop` is checked before each option.
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate(
    descent: &Descent,
    query: &ReachQuery,
    options: &[LandingOption],
    s: State,
    raw: &dyn PathSolver,
    degraded: Option<(&dyn PathSolver, State)>,
    stop: &dyn Stop,
) -> Result<Vec<ReachResult>, ReachError> {
    Circuit::flown(
        &descent.polar,
        &query.circuit_speeds,
        descent.atmosphere.sigma(CIRCUIT_SIGMA_HEIGHT_M),
        query.circuit_bank_rad,
    )?;
    let mut out = Vec::with_capacity(options.len());
    for o in options {
        stop.check()?;
        let sigma = descent
            .atmosphere
            .sigma(o.elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
        let circuit = match Circuit::flown(
            &descent.polar,
            &query.circuit_speeds,
            sigma,
            query.circuit_bank_rad,
        ) {
            Ok(c) => c,
            Err(
                CircuitError::BankOutOfRange { .. }
                | CircuitError::NoValidBank
                | CircuitError::TurnTooCostly { .. }
                | CircuitError::Speed(_),
            ) => continue,
            Err(e) => return Err(e.into()),
        };
        let join = circuit.join(o.iap, o.landing_heading_rad, query.start.position);
        let join_alt_m = o.elevation_m + join.height_m;
        let distance_m = (join.point - query.start.position).norm();
        let headwind_mps = -descent
            .wind
            .at(o.elevation_m)
            .dot(Vec2::heading(o.landing_heading_rad));
        let excess = |solver: &dyn PathSolver,
                      p: &Path,
                      h_av: f64,
                      arrival: f64|
         -> Result<f64, DescentError> {
            let g = solver.ground_glide_ratio(p.track_rad, join_alt_m)?;
            Ok((h_av - p.required_height_m - arrival) * g)
        };
        let raw_path = raw.best_path(join.point)?;
        let excess_m = raw_path
            .map(|p| excess(raw, &p, s.alt_m - join_alt_m, 0.0))
            .transpose()?;
        let (margin_solver, margin_path, margin_alt) = match degraded {
            Some((solver, s_deg)) => (solver, solver.best_path(join.point)?, s_deg.alt_m),
            None => (raw, raw_path, s.alt_m),
        };
        let after = margin_path
            .map(|p| {
                let e = excess(
                    margin_solver,
                    &p,
                    margin_alt - join_alt_m,
                    query.margins.arrival_height_m,
                )?;
                Ok::<_, DescentError>(e - query.margins.distance_fraction * distance_m)
            })
            .transpose()?;
        let schedule = raw_path
            .map(|p| {
                Ok::<_, DescentError>(SpeedSchedule {
                    turn_eas_mps: p.turn_eas_mps,
                    bank_rad: descent.turn_model.bank_rad,
                    leg_start_eas_mps: p.leg_start_eas_mps,
                    leg_end_eas_mps: raw.leg_eas_mps(p.track_rad, join_alt_m)?,
                    straight: StraightMode::HoldTrack,
                })
            })
            .transpose()?;
        out.push(ReachResult {
            option: *o,
            join,
            join_alt_m,
            distance_m,
            required_height_m: raw_path.map(|p| query.start.alt_m - s.alt_m + p.required_height_m),
            excess_m,
            excess_after_margins_m: after,
            reachable: after.is_some_and(|e| e >= 0.0) && s.alt_m > join_alt_m,
            turn_rad: raw_path.map(|p| p.turn_rad),
            schedule,
            headwind_mps,
            terrain: None,
        });
    }
    out.sort_by(rank);
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::aero::atmosphere::Atmosphere;
    use crate::aero::speed_to_fly::SpeedPolicy;
    use crate::aero::wind::{from_met, Wind};
    use crate::manoeuvre::circuit::{CircuitDirection, KeyPoint, FINAL_JOIN_HEIGHT_M};
    use crate::manoeuvre::speeds::Speeds;
    use crate::manoeuvre::turn::{turn, Side};
    use crate::test_support::c182_small_angle;

    use crate::numeric::units::KT_MPS as KT;

    /// The paper's still-air model: σ ≡ 1, best-glide speed, no wind.
    pub(crate) fn paper_still_air(bank_deg: f64) -> Descent {
        c182_small_angle(
            Atmosphere::SeaLevel,
            SpeedPolicy::BestGlide,
            Wind::Calm,
            bank_deg,
        )
    }

    fn start(alt_m: f64) -> State {
        State {
            position: Vec2::ZERO,
            alt_m,
            heading_rad: 0.0,
            time_s: 0.0,
        }
    }

    /// The tests' query: from [`start`] at `alt_m`, no reaction delay, the circuit flown at
    /// `bank_deg` at the model's own speeds, no margins.
    fn query(alt_m: f64, bank_deg: f64) -> ReachQuery {
        ReachQuery {
            start: start(alt_m),
            delay_s: 0.0,
            circuit_bank_rad: bank_deg.to_radians(),
            circuit_speeds: Default::default(),
            margins: Margins::default(),
        }
    }

    /// method §11 still-air closed form: mirror P to P′ = (s x_b, y_b), C′ = (R, 0), d = |P′ − C′|,
    /// β = atan2(P′x − R, P′y), a = (β + asin(R/d)) mod 2π, L = √(d² − R²),
    /// h_req = a R γ sec φ + L γ — the minimum over s.
    /// Targets around, behind and inside the turning circle for the closed-form tests.
    pub(crate) const TANGENT_TARGETS: [Vec2; 6] = [
        Vec2::new(3000.0, 4000.0),
        Vec2::new(-2500.0, 100.0),
        Vec2::new(200.0, -3000.0),
        Vec2::new(-50.0, -6000.0),
        Vec2::new(1500.0, 300.0),
        Vec2::new(-420.0, 10.0),
    ];

    pub(crate) fn closed_form(d: &Descent, p: Vec2) -> f64 {
        let t = turn(&d.polar, &d.turn_model, 1.0, 1.0, Side::Right).unwrap();
        let r = t.radius_m;
        let dh_per_rad = t.height_loss_m;
        let gamma = 1.0 / d.polar.best_glide().glide_ratio;
        [1.0, -1.0]
            .iter()
            .map(|s| {
                let q = Vec2::new(s * p.x, p.y) - Vec2::new(r, 0.0);
                let dist = q.norm();
                let beta = q.x.atan2(q.y);
                let a = (beta + (r / dist).asin()).rem_euclid(TAU);
                a * dh_per_rad + (dist * dist - r * r).sqrt() * gamma
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn still_air_matches_the_tangent_closed_form() {
        let d = paper_still_air(30.0);
        let solver = ExactSolver::new(&d, start(2000.0)).unwrap();
        for p in TANGENT_TARGETS {
            let got = solver.best_path(p).unwrap().unwrap().required_height_m;
            let want = closed_form(&d, p);
            assert!((got - want).abs() < 1e-3, "{p:?}: {got} vs {want}");
        }
    }

    /// The EMA scenario of method §12 in the local frame (IAP at the origin, aircraft 6000 m
    /// north).
    fn ema(d: &Descent, bank_deg: f64) -> Vec<ReachResult> {
        ema_at(d, bank_deg, Speeds::default())
    }

    /// [`ema`] with the circuit flown at `circuit_speeds`.
    fn ema_at(d: &Descent, bank_deg: f64, circuit_speeds: Speeds) -> Vec<ReachResult> {
        let options = [270.0, 90.0].map(|h: f64| LandingOption {
            site_index: 0,
            iap: Vec2::ZERO,
            landing_heading_rad: h.to_radians(),
            elevation_m: 93.0,
        });
        let q = ReachQuery {
            start: State {
                position: Vec2::new(0.0, 6000.0),
                ..start(1088.0)
            },
            circuit_speeds,
            ..query(1088.0, bank_deg)
        };
        reach(d, &q, &options).unwrap()
    }

    #[test]
    fn the_circuit_is_flown_at_the_queried_speeds() {
        // EMA (method §12): joined at the clockwise base of runway 27, EB1 = (2R + L_b, Y2) in
        // the runway frame. At a fixed 52 m/s glide the final leg is Y2 = 152.4·V/Vs(V) with
        // the paper's Vs = A V³ + B/V (A = 1.758145e-5, B = 79.5104; method §14.16, eq 92).
        let d = paper_still_air(45.0);
        let speeds = Speeds {
            glide_eas_mps: Some(52.0),
            turn_eas_mps: None,
        };
        let fixed = speeds.applied(d.clone());
        let all = ema_at(&fixed, 45.0, speeds);
        let rwy27 = |r: &[ReachResult]| {
            *r.iter()
                .find(|o| (o.option.landing_heading_rad.to_degrees() - 270.0).abs() < 1e-9)
                .unwrap()
        };
        let r = rwy27(&all);
        let y2 = FINAL_JOIN_HEIGHT_M * 52.0 / (1.758145e-5 * 52f64.powi(3) + 79.5104 / 52.0);
        assert!((r.join.point.x - y2).abs() < 1e-3, "{:?} vs {y2}", r.join);
        let circuit = Circuit::flown(&d.polar, &speeds, 1.0, 45f64.to_radians()).unwrap();
        let eb1 = circuit
            .point(KeyPoint::BaseJoin, CircuitDirection::Clockwise)
            .0;
        assert!((r.join.point.y - eb1.x.abs()).abs() < 1e-6, "{eb1:?}");
        // The paper's circuit at best glide joins farther out (Y2 = 2038.1 m).
        let paper = rwy27(&ema(&d, 45.0));
        assert!(paper.join.point.x > y2 + 50.0, "{:?}", paper.join);
    }

    #[test]
    fn a_stopped_reach_gives_up_before_the_next_option() {
        let d = c182_small_angle(Atmosphere::Isa, SpeedPolicy::Optimal, Wind::Calm, 45.0);
        let options = [0.0, 90.0, 180.0].map(|h: f64| LandingOption {
            site_index: 0,
            iap: Vec2::new(0.0, 3000.0),
            landing_heading_rad: h.to_radians(),
            elevation_m: 0.0,
        });
        let q = query(1500.0, 45.0);
        let checks = std::cell::Cell::new(0);
        let after_two = || {
            checks.set(checks.get() + 1);
            checks.get() > 2
        };
        assert_eq!(
            reach_until(&d, &q, &options, &after_two),
            Err(ReachError::Stopped(crate::numeric::stop::Stopped))
        );
        assert_eq!(checks.get(), 3, "one check per option, none after the stop");
        assert_eq!(
            reach_until(&d, &q, &options, &NeverStop),
            reach(&d, &q, &options)
        );
    }

    /// Regression: one site too high for any circuit at the bank failed the whole query.
    /// C182, ISA: a 30° circuit is valid at sea level (range 21.0°–69.0° at σ = 1) but not at a
    /// 3000 m field, where σ(3300 m) = 0.7195 needs sin 2φ ≥ 0.6686/0.7195, i.e. φ ≥ 34.2°.
    #[test]
    fn a_site_too_high_for_the_circuit_is_left_out_not_an_error() {
        let d = c182_small_angle(Atmosphere::Isa, SpeedPolicy::Optimal, Wind::Calm, 45.0);
        let options = [0.0, 3000.0].map(|elevation_m| LandingOption {
            site_index: elevation_m as usize,
            iap: Vec2::new(0.0, 3000.0),
            landing_heading_rad: 0.0,
            elevation_m,
        });
        let got = reach(&d, &query(4000.0, 30.0), &options).unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].option.elevation_m, 0.0);
        assert_eq!(reach(&d, &query(4000.0, 40.0), &options).unwrap().len(), 2);
        assert!(matches!(
            reach(&d, &query(4000.0, 20.0), &options),
            Err(ReachError::Circuit(CircuitError::BankOutOfRange { .. }))
        ));
    }

    #[test]
    fn spec_row_9_and_10_ema_excess() {
        let w = || Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let cases = [
            (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                Wind::Calm,
                45.0,
                2984.0,
            ),
            (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                w(),
                45.0,
                3187.0,
            ),
            (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                Wind::Calm,
                30.0,
                2862.0,
            ),
            (
                Atmosphere::SeaLevel,
                SpeedPolicy::BestGlide,
                w(),
                30.0,
                3022.0,
            ),
        ];
        for (atm, pol, wind, bank, want) in cases {
            let d = c182_small_angle(atm, pol, wind, bank);
            let r = ema(&d, bank);
            let best = &r[0];
            assert!((best.option.landing_heading_rad.to_degrees() - 270.0).abs() < 1e-9);
            let e = best.excess_m.unwrap();
            assert!((e - want).abs() < 5.0, "{bank}°: {e} vs {want}");
            assert!(best.reachable);
        }
    }

    /// Row 11 flies the circuit at the turn bank φ even where method §10's base leg is negative
    /// (φ < 21°), which [`Circuit::at_bank`] refuses; the test builds that join point from the
    /// method §10 table directly: cEB1 of runway 27 is (Y2, 2R + L_b) from the IAP.
    fn row_11_excess(bank_deg: f64, wind: Wind) -> f64 {
        let d = c182_small_angle(Atmosphere::SeaLevel, SpeedPolicy::BestGlide, wind, bank_deg);
        let t = turn(&d.polar, &d.turn_model, 1.0, PI / 2.0, Side::Right).unwrap();
        let g = d.polar.best_glide().glide_ratio;
        let (r, dh90) = (t.radius_m, t.height_loss_m);
        let base_leg = g * (152.4 - 2.0 * dh90);
        let join = Vec2::new(152.4 * g, 2.0 * r + base_leg);
        let s = State {
            position: Vec2::new(0.0, 6000.0),
            ..start(1088.0)
        };
        let p = ExactSolver::new(&d, s)
            .unwrap()
            .best_path(join)
            .unwrap()
            .unwrap();
        let h_av = 1088.0 - (93.0 + 304.8);
        let g_ground = d
            .track_speed(p.track_rad, 93.0 + 304.8)
            .unwrap()
            .ground_glide_ratio();
        (h_av - p.required_height_m) * g_ground
    }

    #[test]
    fn spec_row_11_shallow_bank() {
        let w = || Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let cases = [
            (10.0, Wind::Calm, -223.0),
            (10.0, w(), -410.0),
            (20.0, Wind::Calm, 2242.0),
            (20.0, w(), 2312.0),
        ];
        for (bank, wind, want) in cases {
            let e = row_11_excess(bank, wind);
            assert!((e - want).abs() < 5.0, "{bank}°: {e} vs {want}");
        }
        // Through the public API a 10° circuit is refused (method §10 validity 21.0°–69.0°).
        let d = paper_still_air(10.0);
        let q = query(1088.0, 10.0);
        let o = LandingOption {
            site_index: 0,
            iap: Vec2::ZERO,
            landing_heading_rad: 1.0,
            elevation_m: 93.0,
        };
        assert!(matches!(reach(&d, &q, &[o]), Err(ReachError::Circuit(_))));
    }

    #[test]
    fn bad_margins_are_rejected() {
        let d = paper_still_air(45.0);
        let q = ReachQuery {
            margins: Margins {
                glide_ratio_factor: 1.5,
                ..Margins::default()
            },
            ..query(1000.0, 45.0)
        };
        assert!(matches!(
            reach(&d, &q, &[]),
            Err(ReachError::OutOfRange(OutOfRange {
                field: "glide_ratio_factor",
                ..
            }))
        ));
    }
}
