//! Glide footprints at a floor altitude (method §6, §11, §14.8).
//!
//! - [`heading_fan`]: the paper's fan — turn by dψ ∈ [−π, π], then glide straight at constant
//!   heading, drifting with the wind, down to the floor (method §6, eqs 34–36; with
//!   `Atmosphere::SeaLevel` and `SpeedPolicy::BestGlide` it is the paper's EAS formulation
//!   exactly).
//! - [`BearingEnvelope`]: for each ground bearing from the aircraft, the longest distance reached
//!   along it by any turn of up to 2π either way followed by a straight glide. It closes the gap
//!   the fan leaves behind the aircraft when 2R is large (method §6 [C]).
//!
//! Both apply the reaction delay first (straight ahead, [`Descent::delay`]); with the energy
//! physics the speed change at the turn's exit is charged before the straight glide
//! ([`Descent::roll_out`]).

use std::f64::consts::{PI, TAU};

use super::ReachError;
use crate::manoeuvre::descent::{Descent, DescentError, State, TurnPath};
use crate::manoeuvre::integrate::StraightMode;
use crate::manoeuvre::speeds::SpeedSchedule;
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::stop::Stop;
use crate::Vec2;

/// Turn-angle spacing of the envelope's curve samples (rad): 0.5°.
const ENVELOPE_SAMPLE_RAD: f64 = PI / 360.0;
/// Bisection passes refining a ray crossing of the envelope curve (0.5° / 2⁴⁰).
const BISECTIONS: u32 = 40;
/// A curve sample this close to a ray (relative to its distance) lies on it.
const ON_RAY_REL: f64 = 1e-12;

/// One end point of the heading fan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FanSample {
    /// Signed heading change (rad, positive = right turn).
    pub turn_rad: f64,
    /// Heading flown after the turn (rad, in [0, 2π)).
    pub final_heading_rad: f64,
    /// Where the turn ends (world metres).
    pub turn_end: Vec2,
    /// Where the glide reaches the floor (world metres).
    pub end: Vec2,
    /// Time from the start, including the delay (s).
    pub time_s: f64,
    /// Height lost in the turn (m).
    pub turn_height_loss_m: f64,
    /// The speeds and bank flown (method §14.16): the turn, then the constant-heading leg.
    pub schedule: SpeedSchedule,
    /// Altitude where the straight glide starts, after the exit speed change (m AMSL).
    pub leg_start_alt_m: f64,
}

/// One sample of the bearing envelope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvelopeSample {
    /// Ground bearing from the start position (rad, in [0, 2π)).
    pub bearing_rad: f64,
    /// Longest distance reached along that bearing (m).
    pub max_range_m: f64,
    /// The point reached (world metres).
    pub end: Vec2,
    /// Signed turn flown before the straight glide (rad, positive = right).
    pub turn_rad: f64,
    /// Time from the start, including the delay (s).
    pub time_s: f64,
    /// The speeds and bank flown (method §14.16), and whether the leg held its heading or track.
    pub schedule: SpeedSchedule,
    /// Where the turn ends and the straight glide to `end` begins (world metres).
    pub turn_end: Vec2,
    /// Altitude there, after the exit speed change (m AMSL).
    pub leg_start_alt_m: f64,
}

fn check_floor(start: &State, floor_alt_m: f64) -> Result<(), ReachError> {
    if !(floor_alt_m.is_finite() && floor_alt_m < start.alt_m) {
        return Err(ReachError::OutOfRange(OutOfRange {
            field: "floor_alt_m",
            value: floor_alt_m,
            allowed: "finite and below the aircraft",
        }));
    }
    Ok(())
}

fn check_step(step_rad: f64) -> Result<(), ReachError> {
    if !(step_rad.is_finite() && step_rad > 0.0 && step_rad <= PI) {
        return Err(ReachError::OutOfRange(OutOfRange {
            field: "step_rad",
            value: step_rad,
            allowed: "in (0, π]",
        }));
    }
    Ok(())
}

/// The right and left turns from `start` after the `delay_s` reaction delay ([`Descent::delay`]),
/// once `floor_alt_m` is checked to be below the start.
fn delayed_turns(
    descent: &Descent,
    start: State,
    delay_s: f64,
    floor_alt_m: f64,
) -> Result<[TurnPath<'_>; 2], ReachError> {
    check_floor(&start, floor_alt_m)?;
    let s = descent.delay(start, delay_s, floor_alt_m)?;
    Ok(descent.turn_paths(s)?)
}

/// Where "turn, change to the leg's speed, straight to the floor" ends, and what it flew (the
/// leg's end speed is found only for the samples returned, [`PathEnd::sample`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct PathEnd {
    turn_rad: f64,
    final_heading_rad: f64,
    turn_end: Vec2,
    end: Vec2,
    time_s: f64,
    turn_height_loss_m: f64,
    turn_eas_mps: f64,
    leg_start_eas_mps: f64,
    leg_start_alt_m: f64,
    leg: StraightMode,
}

impl PathEnd {
    /// The footprint sample, its speed schedule completed with the leg's speed at the floor.
    fn sample(&self, descent: &Descent, floor_alt_m: f64) -> Result<FanSample, DescentError> {
        let leg_end_eas_mps = descent
            .motion(self.leg.hold(self.final_heading_rad), floor_alt_m)?
            .v_eas_mps;
        Ok(FanSample {
            turn_rad: self.turn_rad,
            final_heading_rad: self.final_heading_rad,
            turn_end: self.turn_end,
            end: self.end,
            time_s: self.time_s,
            turn_height_loss_m: self.turn_height_loss_m,
            leg_start_alt_m: self.leg_start_alt_m,
            schedule: SpeedSchedule {
                turn_eas_mps: self.turn_eas_mps,
                bank_rad: descent.turn_model.bank_rad,
                leg_start_eas_mps: self.leg_start_eas_mps,
                leg_end_eas_mps,
                straight: self.leg,
            },
        })
    }
}

/// End of "turn `angle_rad` on `path`, change to the leg's speed, then straight to the floor"
/// (`leg` says how: constant heading, drifting, or holding the turn's final heading as ground
/// track at the crosswind-aware speed, method §14.2), or `None` when the turn and the speed change
/// alone reach the floor.
fn path_end(
    descent: &Descent,
    path: &TurnPath<'_>,
    angle_rad: f64,
    floor_alt_m: f64,
    leg: StraightMode,
) -> Result<Option<PathEnd>, DescentError> {
    let t = path.at(angle_rad)?;
    if t.state.alt_m <= floor_alt_m {
        return Ok(None);
    }
    let hold = leg.hold(t.state.heading_rad);
    let leg_eas_mps = descent.motion(hold, t.state.alt_m)?.v_eas_mps;
    let s = descent.roll_out(&t, leg_eas_mps);
    if s.alt_m <= floor_alt_m {
        return Ok(None);
    }
    let g = descent.glide(hold, s.alt_m, floor_alt_m)?;
    Ok(Some(PathEnd {
        turn_rad: path.side().sign() * angle_rad,
        final_heading_rad: t.state.heading_rad.rem_euclid(TAU),
        turn_end: t.state.position,
        end: t.state.position + g.ground,
        time_s: t.state.time_s + g.time_s,
        turn_height_loss_m: t.height_loss_m,
        turn_eas_mps: path.turn_eas_mps(),
        leg_start_eas_mps: leg_eas_mps,
        leg_start_alt_m: s.alt_m,
        leg,
    }))
}

/// The paper's heading fan E(dψ) (method §6): dψ from −π to π by `step_rad` (both ends
/// included), after a `delay_s` straight-ahead reaction delay. Turns that alone reach the floor
/// are left out. `stop` is asked before each sample ([`ReachError::Stopped`] once it says so;
/// [`NeverStop`](crate::numeric::stop::NeverStop) to run to the end).
pub fn heading_fan(
    descent: &Descent,
    start: State,
    delay_s: f64,
    floor_alt_m: f64,
    step_rad: f64,
    stop: &dyn Stop,
) -> Result<Vec<FanSample>, ReachError> {
    check_step(step_rad)?;
    let [right, left] = delayed_turns(descent, start, delay_s, floor_alt_m)?;
    let n = (PI / step_rad).ceil() as i64;
    let mut out = Vec::with_capacity(2 * n as usize + 1);
    for i in -n..=n {
        stop.check()?;
        let dpsi = (i as f64 * step_rad).clamp(-PI, PI);
        let path = if dpsi < 0.0 { &left } else { &right };
        let leg = StraightMode::ConstantHeading;
        if let Some(e) = path_end(descent, path, dpsi.abs(), floor_alt_m, leg)? {
            out.push(e.sample(descent, floor_alt_m)?);
        }
    }
    Ok(out)
}

/// The reachable set's outer boundary by ground bearing: the end points of every turn of
/// a ∈ [0, 2π] either way followed by a straight glide to the floor, flown two ways — at
/// constant heading, drifting (the fan's leg), and holding the ground track of the turn's final
/// heading by crabbing at the crosswind-aware speed to fly (method §14.2). Each (side, leg) gives a
/// curve sampled every 0.5° of turn; where a bearing's ray crosses a curve the crossing is
/// refined by bisection, and the farthest crossing wins. The fan's end points lie exactly on the
/// constant-heading curves, so the envelope contains them.
#[derive(Debug)]
pub struct BearingEnvelope<'a> {
    descent: &'a Descent,
    origin: Vec2,
    floor_alt_m: f64,
    paths: [TurnPath<'a>; 2],
    curves: Vec<Curve>,
}

/// End points of one (turn side, straight leg) family, by turn angle.
#[derive(Debug)]
struct Curve {
    /// Index into the envelope's turn paths.
    side: usize,
    /// How the straight leg is flown.
    leg: StraightMode,
    /// (turn angle, end point relative to the origin) for the feasible samples.
    points: Vec<(f64, Vec2)>,
}

impl<'a> BearingEnvelope<'a> {
    /// Build the envelope for an aircraft at `start`, after a `delay_s` reaction delay, down to
    /// `floor_alt_m` (turns up to 2π both ways, method §11, §14.8).
    /// `stop` is asked before each curve sample.
    pub fn new(
        descent: &'a Descent,
        start: State,
        delay_s: f64,
        floor_alt_m: f64,
        stop: &dyn Stop,
    ) -> Result<Self, ReachError> {
        let paths = delayed_turns(descent, start, delay_s, floor_alt_m)?;
        let n = (TAU / ENVELOPE_SAMPLE_RAD).round() as usize;
        let mut curves = Vec::with_capacity(4);
        for (side, path) in paths.iter().enumerate() {
            for leg in [StraightMode::ConstantHeading, StraightMode::HoldTrack] {
                let mut curve = Vec::with_capacity(n + 1);
                for k in 0..=n {
                    stop.check()?;
                    let a = (k as f64 * ENVELOPE_SAMPLE_RAD).min(TAU);
                    match path_end(descent, path, a, floor_alt_m, leg)? {
                        Some(e) => curve.push((a, e.end - start.position)),
                        None => break,
                    }
                }
                curves.push(Curve {
                    side,
                    leg,
                    points: curve,
                });
            }
        }
        Ok(BearingEnvelope {
            descent,
            origin: start.position,
            floor_alt_m,
            paths,
            curves,
        })
    }

    /// The envelope sampled every `step_rad` from bearing 0 (bearings no glide reaches are left
    /// out; method §11, §14.8). `stop` is asked before each bearing ([`ReachError::Stopped`]
    /// once it says so).
    pub fn every(&self, step_rad: f64, stop: &dyn Stop) -> Result<Vec<EnvelopeSample>, ReachError> {
        check_step(step_rad)?;
        let n = (TAU / step_rad).round().max(1.0) as usize;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            stop.check()?;
            if let Some(s) = self.along(k as f64 * TAU / n as f64)? {
                out.push(s);
            }
        }
        Ok(out)
    }

    /// The farthest point reached along ground bearing `bearing_rad`, or `None` if no glide
    /// ends on that bearing.
    pub fn along(&self, bearing_rad: f64) -> Result<Option<EnvelopeSample>, ReachError> {
        let u = Vec2::heading(bearing_rad);
        let off_ray = |p: Vec2| u.cross(p);
        let mut best: Option<(f64, PathEnd)> = None;
        for c in &self.curves {
            let (path, leg, curve) = (&self.paths[c.side], c.leg, &c.points);
            for pair in curve.windows(2) {
                let ((a0, p0), (a1, p1)) = (pair[0], pair[1]);
                let (f0, f1) = (off_ray(p0), off_ray(p1));
                if u.dot(p0) <= 0.0 || u.dot(p1) <= 0.0 || f0 * f1 > 0.0 {
                    continue;
                }
                // A sample on the ray (to rounding) is the crossing: a turn of 0 has no entry
                // and exit speed changes, so the curve may jump just after it. Else bisect.
                let crossing = if f0.abs() <= ON_RAY_REL * p0.norm() {
                    a0
                } else {
                    let (mut lo, mut hi, mut flo) = (a0, a1, f0);
                    for _ in 0..BISECTIONS {
                        let mid = 0.5 * (lo + hi);
                        let Some(e) = path_end(self.descent, path, mid, self.floor_alt_m, leg)?
                        else {
                            break;
                        };
                        let fm = off_ray(e.end - self.origin);
                        if fm * flo > 0.0 {
                            lo = mid;
                            flo = fm;
                        } else {
                            hi = mid;
                        }
                    }
                    0.5 * (lo + hi)
                };
                let Some(e) = path_end(self.descent, path, crossing, self.floor_alt_m, leg)? else {
                    continue;
                };
                let range = u.dot(e.end - self.origin);
                if best.is_none_or(|(b, _)| range > b) {
                    best = Some((range, e));
                }
            }
        }
        best.map(|(range, e)| {
            Ok(EnvelopeSample {
                bearing_rad: bearing_rad.rem_euclid(TAU),
                max_range_m: range,
                end: self.origin + u * range,
                turn_rad: e.turn_rad,
                time_s: e.time_s,
                schedule: e.sample(self.descent, self.floor_alt_m)?.schedule,
                turn_end: e.turn_end,
                leg_start_alt_m: e.leg_start_alt_m,
            })
        })
        .transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::atmosphere::Atmosphere;
    use crate::aero::physics::Physics;
    use crate::aero::speed_to_fly::SpeedPolicy;
    use crate::aero::wind::{from_met, Wind};
    use crate::manoeuvre::glide::Hold;
    use crate::manoeuvre::turn::{Side, TurnModel};
    use crate::test_support::{c182, c182_small_angle};

    use crate::numeric::stop::{NeverStop, Stopped};
    use crate::numeric::units::KT_MPS as KT;

    fn fig14(atmosphere: Atmosphere, policy: SpeedPolicy, wind: Wind) -> Descent {
        c182_small_angle(atmosphere, policy, wind, 10.0)
    }

    /// Fig 14 case: h0 = 800 m, heading 000, floor 152.4 m (h_av = 647.6 m).
    fn start() -> State {
        State::at_origin(800.0, 0.0)
    }

    fn fan_at(d: &Descent, turn_deg: f64) -> FanSample {
        let fan = heading_fan(d, start(), 0.0, 152.4, 90f64.to_radians(), &NeverStop).unwrap();
        *fan.iter()
            .find(|s| (s.turn_rad.to_degrees() - turn_deg).abs() < 1e-9)
            .unwrap()
    }

    /// A stop signal that says "stop" from its `after`-th check on, counting the checks made.
    struct StopAfter {
        after: usize,
        checks: std::cell::Cell<usize>,
    }

    impl Stop for StopAfter {
        fn should_stop(&self) -> bool {
            self.checks.set(self.checks.get() + 1);
            self.checks.get() > self.after
        }
    }

    #[test]
    fn a_stopped_footprint_gives_up_at_the_next_sample_and_never_stop_changes_nothing() {
        let d = fig14(Atmosphere::Isa, SpeedPolicy::Optimal, Wind::Calm);
        let step = 30f64.to_radians();
        let count = StopAfter {
            after: usize::MAX,
            checks: Default::default(),
        };
        let full = BearingEnvelope::new(&d, start(), 0.0, 152.4, &count)
            .and_then(|e| e.every(step, &count));
        assert_eq!(
            full,
            BearingEnvelope::new(&d, start(), 0.0, 152.4, &NeverStop)
                .and_then(|e| e.every(step, &NeverStop))
        );
        let total = count.checks.get();
        assert!(
            total > 12,
            "every curve sample and bearing is a check: {total}"
        );
        for after in [0, 5, total - 1] {
            let stop = StopAfter {
                after,
                checks: Default::default(),
            };
            let got = BearingEnvelope::new(&d, start(), 0.0, 152.4, &stop)
                .and_then(|e| e.every(step, &stop));
            assert_eq!(got, Err(ReachError::Stopped(Stopped)), "after {after}");
            assert_eq!(stop.checks.get(), after + 1, "no check after the stop");
            let stop = StopAfter {
                after,
                checks: Default::default(),
            };
            let got = heading_fan(&d, start(), 0.0, 152.4, step, &stop);
            if after < 13 {
                assert_eq!(got, Err(ReachError::Stopped(Stopped)), "after {after}");
            }
        }
        let count = StopAfter {
            after: usize::MAX,
            checks: Default::default(),
        };
        assert_eq!(
            heading_fan(&d, start(), 0.0, 152.4, step, &count),
            heading_fan(&d, start(), 0.0, 152.4, step, &NeverStop)
        );
    }

    fn assert_end(s: &FanSample, x: f64, y: f64, tol: f64) {
        assert!(
            (s.end.x - x).abs() <= tol && (s.end.y - y).abs() <= tol,
            "turn {:.0}: got ({:.1}, {:.1}), want ({x}, {y})",
            s.turn_rad.to_degrees(),
            s.end.x,
            s.end.y
        );
    }

    /// Method §12 rows 4–6 (the Fig 14 fan): the atmosphere, the wind from 270° (kt, `None`:
    /// calm), the fan's ends (turn °, x m, y m), the R180 end's distance (m) and the tolerance (m).
    /// Row 6 was computed with V_io,T on the straight (method §9 "or V_io,T"): ISA + best glide.
    type SpecFan = (
        Atmosphere,
        Option<f64>,
        &'static [(f64, f64, f64)],
        f64,
        f64,
    );
    #[rustfmt::skip]
    const SPEC_FANS: [SpecFan; 4] = [
        (Atmosphere::SeaLevel, None, &[(0.0, 0.0, 8660.4), (90.0, 7917.3, 1248.8), (-90.0, -7917.3, 1248.8), (180.0, 2497.6, -4676.6)], 5301.8, 0.5),
        (Atmosphere::SeaLevel, Some(10.0), &[(0.0, 966.1, 8660.4), (90.0, 8878.4, 1248.8), (-90.0, -6956.2, 1248.8), (180.0, 3453.6, -4676.6)], 5813.7, 0.5),
        (Atmosphere::Isa, None, &[(0.0, 0.0, 8660.0), (90.0, 7861.0, 1342.0), (180.0, 2657.0, -4396.0)], 5136.0, 3.0),
        (Atmosphere::Isa, Some(10.0), &[(0.0, 944.0, 8660.0), (90.0, 8800.0, 1342.0), (-90.0, -6922.0, 1342.0), (180.0, 3591.0, -4396.0)], 5676.0, 3.0),
    ];

    #[test]
    fn spec_rows_4_to_6_fan_ends() {
        for (atmosphere, kt, ends, r180_m, tol) in SPEC_FANS {
            let wind = kt.map_or(Wind::Calm, |kt| {
                Wind::Constant(from_met(270f64.to_radians(), kt * KT))
            });
            let d = fig14(atmosphere, SpeedPolicy::BestGlide, wind);
            for &(turn, x, y) in ends {
                assert_end(&fan_at(&d, turn), x, y, tol);
            }
            let r180 = fan_at(&d, 180.0).end.norm();
            assert!((r180 - r180_m).abs() < tol, "R180 {r180:.1}, want {r180_m}");
        }
    }

    #[test]
    fn spec_row_5_flight_times() {
        let w = Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let d = fig14(Atmosphere::SeaLevel, SpeedPolicy::BestGlide, w);
        for (turn, t) in [(0.0, 187.8), (90.0, 186.8), (-90.0, 186.8), (180.0, 185.8)] {
            let s = fan_at(&d, turn);
            assert!((s.time_s - t).abs() < 0.05, "{turn}: {}", s.time_s);
        }
    }

    #[test]
    fn speed_to_fly_only_adds_range_along_the_wind() {
        // The corrected default (ISA + speed to fly) differs from row 6 only where the wind has
        // a component along the heading: R90 (tailwind) and L90 (headwind) gain ground distance
        // per height (method §4: ≈ 0.1 % at 10 kt); 000 and R180 (pure crosswind) are unchanged.
        let w = || Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let fixed = fig14(Atmosphere::Isa, SpeedPolicy::BestGlide, w());
        let stf = fig14(Atmosphere::Isa, SpeedPolicy::Optimal, w());
        for turn in [0.0, 180.0] {
            assert!((fan_at(&fixed, turn).end - fan_at(&stf, turn).end).norm() < 1e-6);
        }
        let gain = fan_at(&stf, 90.0).end.x - fan_at(&fixed, 90.0).end.x;
        assert!(gain > 0.0 && gain < 0.002 * 8800.0, "{gain}");
        let gain = fan_at(&fixed, -90.0).end.x - fan_at(&stf, -90.0).end.x;
        assert!(gain > 0.0 && gain < 0.002 * 6922.0, "{gain}");
    }

    #[test]
    fn reaction_delay_moves_the_fan_by_the_closed_form() {
        // σ ≡ 1, still air, delay t at V_io: straight ahead V_io t + (h_av − Vs_io t) G = h_av G
        // (unchanged); after a 180° turn the end moves 2 V_io t toward the original heading.
        let d = fig14(Atmosphere::SeaLevel, SpeedPolicy::BestGlide, Wind::Calm);
        let t = 20.0;
        let fan = |delay| heading_fan(&d, start(), delay, 152.4, PI, &NeverStop).unwrap();
        let (now, late) = (fan(0.0), fan(t));
        let pick = |f: &[FanSample], turn: f64| *f.iter().find(|s| s.turn_rad == turn).unwrap();
        assert!((pick(&late, 0.0).end - pick(&now, 0.0).end).norm() < 1e-6);
        let shift = pick(&late, PI).end - pick(&now, PI).end;
        assert!(
            shift.x.abs() < 1e-6 && (shift.y - 2.0 * 46.1150 * t).abs() < 0.01,
            "{shift:?}"
        );
        assert!((pick(&late, PI).time_s - pick(&now, PI).time_s).abs() < 1e-6);
    }

    /// The energy model at 30° bank (instant roll) in a rule-of-thumb-like shear: 270/8 kt at the
    /// ground veering to 300/25 kt at 3000 m.
    fn sheared_30deg_bank() -> Descent {
        use crate::aero::wind::{WindKnot, WindProfile};
        let knots = [(0.0, 270.0, 8.0), (3000.0, 300.0, 25.0)].map(|(alt_m, from, kt)| WindKnot {
            alt_m,
            from_rad: f64::to_radians(from),
            speed_mps: kt * KT,
        });
        let wind = Wind::Profile(WindProfile::new(&knots).unwrap());
        Descent {
            turn_model: TurnModel::instant(30f64.to_radians()),
            physics: Physics::ENERGY,
            ..fig14(Atmosphere::Isa, SpeedPolicy::Optimal, wind)
        }
    }

    #[test]
    fn corrected_fan_matches_the_section_9_integrator_in_a_sheared_wind() {
        use crate::manoeuvre::integrate::{
            fly, FlightState, IntegratorOptions, Manoeuvre, StraightMode,
        };
        let d = sheared_30deg_bank();
        let s = State {
            alt_m: 2500.0,
            heading_rad: 0.4,
            ..start()
        };
        let fan = heading_fan(&d, s, 0.0, 200.0, 45f64.to_radians(), &NeverStop).unwrap();
        let options = IntegratorOptions {
            dt_s: 0.05,
            ..IntegratorOptions::default()
        };
        for f in &fan {
            let m = Manoeuvre {
                angle_rad: f.turn_rad.abs(),
                side: Side::of_turn(f.turn_rad),
                turn_model: d.turn_model,
                straight: StraightMode::ConstantHeading,
            };
            let start = FlightState {
                position: s.position,
                alt_m: s.alt_m,
                heading_rad: s.heading_rad,
            };
            let r = fly(&d.polar, &d.wind, start, &m, 200.0, &options).unwrap();
            let err = (r.end.position - f.end).norm();
            // 1° midpoint pieces vs RK4 at 0.05 s over ~25 km: agreement to a few metres.
            assert!(
                err < 3.0,
                "turn {:.0}°: {err:.2} m",
                f.turn_rad.to_degrees()
            );
            assert!(
                (r.time_s - f.time_s).abs() < 0.5,
                "turn {:.0}°",
                f.turn_rad.to_degrees()
            );
        }
    }

    #[test]
    fn envelope_includes_crabbing_along_the_track() {
        // Straight ahead in a 20 kt crosswind: holding track 000 (a = 0, crab into the wind) ends
        // exactly on bearing 000 at the method §14.2 ground distance; the envelope reaches at least
        // that.
        let w = Wind::Constant(from_met(270f64.to_radians(), 20.0 * KT));
        let d = fig14(Atmosphere::Isa, SpeedPolicy::Optimal, w);
        let s = start();
        let straight = d.glide(Hold::Track(0.0), s.alt_m, 152.4).unwrap().ground;
        assert!(straight.x.abs() < 1e-9);
        let env = BearingEnvelope::new(&d, s, 0.0, 152.4, &NeverStop).unwrap();
        let e = env.along(0.0).unwrap().unwrap();
        assert!(
            e.max_range_m >= straight.y - 1e-6,
            "{} < {}",
            e.max_range_m,
            straight.y
        );
    }

    #[test]
    fn envelope_has_no_gap_behind_at_10_degrees_bank() {
        // method §6 [C]: at 10° bank, h_av = 690 m, the fan never covers bearings 154.5°–205.5°.
        let d = fig14(Atmosphere::SeaLevel, SpeedPolicy::BestGlide, Wind::Calm);
        let s = State {
            alt_m: 690.0,
            ..start()
        };
        let fan = heading_fan(&d, s, 0.0, 0.0, 1f64.to_radians(), &NeverStop).unwrap();
        let fan_bearings: Vec<f64> = fan.iter().map(|f| f.end.bearing().to_degrees()).collect();
        assert!(!fan_bearings.iter().any(|b| (155.0..205.0).contains(b)));
        let env = BearingEnvelope::new(&d, s, 0.0, 0.0, &NeverStop).unwrap();
        for b in (154..=206).map(f64::from) {
            let e = env.along(b.to_radians()).unwrap();
            assert!(
                e.is_some_and(|e| e.max_range_m > 1000.0),
                "bearing {b}: {e:?}"
            );
        }
    }

    /// The corrected model (ISA, energy physics) in calm air for `policy`, 45° bank.
    fn corrected_calm(policy: SpeedPolicy) -> Descent {
        Descent {
            turn_model: TurnModel::instant(45f64.to_radians()),
            physics: Physics::ENERGY,
            ..fig14(Atmosphere::Isa, policy, Wind::Calm)
        }
    }

    #[test]
    fn a_fixed_glide_speed_at_the_still_air_speed_to_fly_changes_nothing() {
        let optimal = corrected_calm(SpeedPolicy::Optimal);
        let v = crate::aero::speed_to_fly::speed_to_fly(
            &optimal.polar,
            1.0,
            0.0,
            0.0,
            SpeedPolicy::Optimal,
        )
        .unwrap()
        .v_eas_mps;
        let fixed = crate::manoeuvre::speeds::Speeds {
            glide_eas_mps: Some(v),
            turn_eas_mps: None,
        }
        .apply(corrected_calm(SpeedPolicy::Optimal))
        .unwrap();
        assert_eq!(fixed.policy, SpeedPolicy::Fixed { v_eas_mps: v });
        let step = 30f64.to_radians();
        assert_eq!(
            heading_fan(&optimal, start(), 10.0, 152.4, step, &NeverStop).unwrap(),
            heading_fan(&fixed, start(), 10.0, 152.4, step, &NeverStop).unwrap()
        );
        assert_eq!(
            BearingEnvelope::new(&optimal, start(), 10.0, 152.4, &NeverStop)
                .and_then(|e| e.every(step, &NeverStop))
                .unwrap(),
            BearingEnvelope::new(&fixed, start(), 10.0, 152.4, &NeverStop)
                .and_then(|e| e.every(step, &NeverStop))
                .unwrap()
        );
    }

    #[test]
    fn a_faster_glide_speed_shortens_the_still_air_range_as_the_polar_says() {
        // Straight ahead from 800 m to 152.4 m (h = 647.6 m) at V = 1.15 V_io: the paper's
        // small-angle model covers h·V/Vs(V), the corrected one h·√(V² − Vs²)/Vs (method §9a,
        // eq 76), both independent of density; best glide covers h·13.3731 (method §12 row 4).
        let p = c182();
        let v = 1.15 * p.best_glide().v_eas_mps;
        let vs = p.sink_eas_mps(v, 1.0);
        let h = 800.0 - 152.4;
        let fixed = SpeedPolicy::Fixed { v_eas_mps: v };
        let ahead = |d: &Descent| fan_at(d, 0.0).end.norm();
        let paper = ahead(&fig14(Atmosphere::SeaLevel, fixed, Wind::Calm));
        assert!(
            (paper - h * v / vs).abs() < 1e-6,
            "{paper} vs {}",
            h * v / vs
        );
        let corrected = ahead(&Descent {
            turn_model: TurnModel::instant(10f64.to_radians()),
            ..corrected_calm(fixed)
        });
        let want = h * (v * v - vs * vs).sqrt() / vs;
        assert!((corrected - want).abs() < 1e-6, "{corrected} vs {want}");
        let best = ahead(&fig14(
            Atmosphere::SeaLevel,
            SpeedPolicy::BestGlide,
            Wind::Calm,
        ));
        assert!((best - 8660.4).abs() < 0.5);
        // L/D at 1.15 V_io: 13.3731 · 2/(1.15² + 1.15⁻²) = 12.8671 (method §3, eq 6: γ ∝ V̂² + V̂⁻²).
        assert!((paper / h - 12.8671).abs() < 1e-3, "{}", paper / h);
    }

    #[test]
    fn the_reported_schedule_flown_in_the_section_9_integrator_reproduces_the_footprint() {
        use crate::aero::speed_to_fly::speed_to_fly_on_track;
        use crate::manoeuvre::integrate::{fly, FlightState, IntegratorOptions, Manoeuvre};
        use crate::manoeuvre::speeds::Speeds;
        // The sheared wind of the fan test above, at 30° bank; the speed to fly and a fixed
        // glide speed 15 % above best glide with a turn speed of its own.
        let optimal = sheared_30deg_bank();
        let fixed = Speeds {
            glide_eas_mps: Some(1.15 * 46.1150),
            turn_eas_mps: Some(56.0),
        }
        .apply(optimal.clone())
        .unwrap();
        let s = State {
            alt_m: 2500.0,
            heading_rad: 0.4,
            ..start()
        };
        let floor = 200.0;
        for d in [&optimal, &fixed] {
            let fan = heading_fan(d, s, 0.0, floor, 60f64.to_radians(), &NeverStop).unwrap();
            let env = BearingEnvelope::new(d, s, 0.0, floor, &NeverStop)
                .and_then(|e| e.every(40f64.to_radians(), &NeverStop))
                .unwrap();
            let samples = fan
                .iter()
                .map(|f| (f.turn_rad, f.end, f.time_s, f.schedule))
                .chain(
                    env.iter()
                        .map(|e| (e.turn_rad, e.end, e.time_s, e.schedule)),
                );
            for (turn_rad, end, time_s, sched) in samples {
                // Fly exactly what the sample says: its bank and turn speed, its leg mode, and on
                // the leg its fixed speed (the speed to fly is the integrator's own).
                let m = Manoeuvre {
                    angle_rad: turn_rad.abs(),
                    side: Side::of_turn(turn_rad),
                    turn_model: TurnModel {
                        v_eas_mps: Some(sched.turn_eas_mps),
                        ..TurnModel::instant(sched.bank_rad)
                    },
                    straight: sched.straight,
                };
                let policy = match d.policy {
                    SpeedPolicy::Fixed { .. } => {
                        assert_eq!(sched.leg_start_eas_mps, sched.leg_end_eas_mps);
                        assert_eq!(sched.turn_eas_mps, 56.0);
                        SpeedPolicy::Fixed {
                            v_eas_mps: sched.leg_start_eas_mps,
                        }
                    }
                    other => other,
                };
                let options = IntegratorOptions {
                    dt_s: 0.05,
                    policy,
                    ..IntegratorOptions::default()
                };
                let start = FlightState {
                    position: s.position,
                    alt_m: s.alt_m,
                    heading_rad: s.heading_rad,
                };
                let r = fly(&d.polar, &d.wind, start, &m, floor, &options).unwrap();
                let deg = turn_rad.to_degrees();
                // The fan test's tolerance: 1° midpoint pieces vs RK4 at 0.05 s.
                let err = (r.end.position - end).norm();
                assert!(err < 3.0, "turn {deg:.1}°: {err:.2} m");
                assert!((r.time_s - time_s).abs() < 0.5, "turn {deg:.1}°");
                // The leg's reported speeds are the speed to fly where the integrated leg starts
                // and ends (to the turn end's height error, a few cm).
                let leg_eas = |alt_m: f64| {
                    let sigma = Atmosphere::Isa.sigma(alt_m);
                    let w = d.wind.at(alt_m);
                    let heading = r.turn_end.heading_rad;
                    match sched.straight {
                        StraightMode::HoldTrack => {
                            speed_to_fly_on_track(&d.polar, sigma, w, heading, policy)
                        }
                        StraightMode::ConstantHeading => crate::aero::speed_to_fly::speed_to_fly(
                            &d.polar,
                            sigma,
                            w.dot(Vec2::heading(heading)),
                            0.0,
                            policy,
                        ),
                    }
                    .unwrap()
                    .v_eas_mps
                };
                assert!(
                    (leg_eas(r.turn_end.alt_m) - sched.leg_start_eas_mps).abs() < 2e-3,
                    "turn {deg:.1}°: {sched:?}"
                );
                assert!(
                    (leg_eas(floor) - sched.leg_end_eas_mps).abs() < 1e-9,
                    "turn {deg:.1}°: {sched:?}"
                );
            }
        }
    }
}
