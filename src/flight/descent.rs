//! How the engine-out aircraft descends: the polar, the wind, the turn model, the atmosphere and
//! the speed policy together, and the two manoeuvres every plan starts with — a reaction delay
//! flown straight ahead, then a turn (SPEC_MATH §5–§9).
//!
//! Turns are flown through altitude: with height-varying density or wind the turn is composed of
//! 1° pieces, each flown at the density and wind of its mid-height (the midpoint rule of the §9
//! integrator in heading; exact for σ ≡ 1 and a uniform wind, where one piece is used). The
//! pieces are computed once per start state and turn direction ([`TurnPath`]), then any turn
//! angle is read off them, so footprints and reachability of many sites share one turn.

use std::f64::consts::TAU;

use super::atmosphere::Atmosphere;
use super::glide::{glide_heading, glide_track, GlideError, StraightGlide};
use super::out_of_range::OutOfRange;
use super::polar::Polar;
use super::speed_to_fly::{speed_to_fly_on_track, SpeedPolicy, SpeedToFly, SpeedToFlyError};
use super::turn::{turn, Side, Turn, TurnError, TurnModel};
use super::wind::Wind;
use super::Vec2;

/// Heading step of the stored turn pieces (rad): 1°.
const PIECE_RAD: f64 = TAU / 360.0;
/// Number of reaction-delay sub-steps (midpoint rule in time).
const DELAY_STEPS: u32 = 16;

/// Why a descent manoeuvre cannot be flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DescentError {
    /// The turn model rejected an input.
    #[error(transparent)]
    Turn(#[from] TurnError),
    /// A straight glide could not be computed.
    #[error(transparent)]
    Glide(#[from] GlideError),
    /// No speed to fly (wind too strong).
    #[error(transparent)]
    SpeedToFly(#[from] SpeedToFlyError),
    /// An input is out of range.
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
}

/// The aircraft state at a point of the descent (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Ground position, east/north metres.
    pub position: Vec2,
    /// Altitude AMSL (m).
    pub alt_m: f64,
    /// Heading (rad, clockwise from north, any real value; wrap with `rem_euclid(TAU)`).
    pub heading_rad: f64,
    /// Time since the start (s).
    pub time_s: f64,
}

/// The state at the end of a turn and what the turn cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnEnd {
    /// State after the turn.
    pub state: State,
    /// Height lost in the turn (m).
    pub height_loss_m: f64,
}

/// Everything that decides how the aircraft glides (see the module doc).
#[derive(Debug, Clone)]
pub struct Descent {
    /// The glide polar.
    pub polar: Polar,
    /// The wind.
    pub wind: Wind,
    /// Bank and roll rate of turns.
    pub turn_model: TurnModel,
    /// ISA (corrected model) or σ ≡ 1 (the paper's EAS formulation).
    pub atmosphere: Atmosphere,
    /// Best-glide speed (paper eq 34) or speed to fly (§4, §14.2) on straight legs.
    pub policy: SpeedPolicy,
}

impl Descent {
    /// Whether one turn piece is exact: σ ≡ 1 and a height-independent wind.
    fn uniform(&self) -> bool {
        self.atmosphere == Atmosphere::SeaLevel && self.wind.is_uniform()
    }

    /// Fly `delay_s` seconds straight on the current heading at best-glide speed, drifting with
    /// the wind (the reaction delay before the turn). Fails if the delay would end below
    /// `floor_alt_m`.
    pub fn delay(
        &self,
        start: State,
        delay_s: f64,
        floor_alt_m: f64,
    ) -> Result<State, DescentError> {
        if !(delay_s.is_finite() && delay_s >= 0.0) {
            return Err(DescentError::OutOfRange(OutOfRange {
                field: "delay_s",
                value: delay_s,
                allowed: "finite and ≥ 0",
            }));
        }
        let best = self.polar.best_glide();
        let along = Vec2::heading(start.heading_rad);
        let dt = delay_s / f64::from(DELAY_STEPS);
        let sink_at = |h: f64| best.sink_eas_mps / self.atmosphere.sigma(h).sqrt();
        let mut s = start;
        for _ in 0..DELAY_STEPS {
            let h_mid = s.alt_m - 0.5 * dt * sink_at(s.alt_m);
            let root_sigma = self.atmosphere.sigma(h_mid).sqrt();
            let v_tas = best.v_eas_mps / root_sigma;
            s.position += (along * v_tas + self.wind.at(h_mid)) * dt;
            s.alt_m -= sink_at(h_mid) * dt;
            s.time_s += dt;
        }
        if s.alt_m < floor_alt_m {
            return Err(DescentError::OutOfRange(OutOfRange {
                field: "delay_s",
                value: delay_s,
                allowed: "short enough to end above the floor",
            }));
        }
        Ok(s)
    }

    /// One turn piece of `angle_rad` from `s`, flown at the density and wind of the mid-height
    /// `h_mid` (an estimate refined by the caller).
    fn piece(
        &self,
        s: State,
        angle_rad: f64,
        side: Side,
        h_mid: f64,
    ) -> Result<(State, Turn), DescentError> {
        let t = turn(
            &self.polar,
            &self.turn_model,
            self.atmosphere.sigma(h_mid),
            angle_rad,
            side,
        )?;
        let air = Vec2::from_body(t.end_body.x, t.end_body.y, s.heading_rad);
        let end = State {
            position: s.position + air + self.wind.at(h_mid) * t.time_s,
            alt_m: s.alt_m - t.height_loss_m,
            heading_rad: s.heading_rad + side.sign() * angle_rad,
            time_s: s.time_s + t.time_s,
        };
        Ok((end, t))
    }

    /// A piece flown at its own mid-height: fixed-point iteration on h_mid = h − Δh/2 (three
    /// passes; one when σ and wind do not vary).
    fn piece_mid(&self, s: State, angle_rad: f64, side: Side) -> Result<State, DescentError> {
        let passes = if self.uniform() { 1 } else { 3 };
        let mut h_mid = s.alt_m;
        let mut end = s;
        for _ in 0..passes {
            let (e, t) = self.piece(s, angle_rad, side, h_mid)?;
            end = e;
            h_mid = s.alt_m - 0.5 * t.height_loss_m;
        }
        Ok(end)
    }

    /// The states after 0°, 1°, …, 360° of an instant-bank turn, composed of 1° pieces each at
    /// the σ and wind of its mid-height (as [`Self::piece_mid`]). At constant EAS the
    /// §5 piece scales with density: V_T = V_E/√σ and Vs_T = Vs_E/√σ give R ∝ 1/σ, t ∝ 1/√σ,
    /// Δh ∝ 1/σ, so one sea-level piece serves every altitude.
    fn degree_nodes<const N: usize>(
        &self,
        start: State,
        sides: [Side; N],
    ) -> Result<[Vec<State>; N], DescentError> {
        let unit = turn(&self.polar, &self.turn_model, 1.0, PIECE_RAD, Side::Right)?;
        // Per side: the body axes of the current heading, turned by the piece's heading change
        // at every step, and the piece's sideways displacement (mirrored for a left turn).
        let mut axes = sides.map(|side| {
            (
                Vec2::heading(start.heading_rad),
                Vec2::right_of(start.heading_rad),
                (side.sign() * PIECE_RAD).sin_cos(),
                side.sign(),
            )
        });
        let mut nodes = sides.map(|_| {
            let mut v = Vec::with_capacity(361);
            v.push(start);
            v
        });
        // Altitude and time are the same on both sides; only the positions differ.
        let (mut alt_m, mut time_s) = (start.alt_m, start.time_s);
        let mut loss = unit.height_loss_m / self.atmosphere.sigma(start.alt_m);
        for k in 1..=360 {
            // The mid-height from the previous piece's loss: pieces differ in loss by parts in
            // 10⁵, so h_mid is off by ~10⁻⁵ m and σ by ~10⁻⁹ (the three-pass fixed point of
            // `piece_mid` agrees to 10⁻⁵ m over a full turn; see tests).
            let h_mid = alt_m - 0.5 * loss;
            let sigma = self.atmosphere.sigma(h_mid);
            loss = unit.height_loss_m / sigma;
            let dt = unit.time_s / sigma.sqrt();
            let drift = self.wind.at(h_mid) * dt;
            alt_m -= loss;
            time_s += dt;
            for (side_nodes, (ahead, right, (step_sin, step_cos), sign)) in
                nodes.iter_mut().zip(axes.iter_mut())
            {
                let prev = side_nodes[k - 1].position;
                let air =
                    (*right * (*sign * unit.end_body.x) + *ahead * unit.end_body.y) * (1.0 / sigma);
                side_nodes.push(State {
                    position: prev + air + drift,
                    alt_m,
                    heading_rad: start.heading_rad + *sign * PIECE_RAD * k as f64,
                    time_s,
                });
                (*ahead, *right) = (
                    *ahead * *step_cos + *right * *step_sin,
                    *right * *step_cos - *ahead * *step_sin,
                );
            }
        }
        Ok(nodes)
    }

    /// Precompute the turns from `start` to `side` (see [`TurnPath`]; SPEC_MATH §5/§7 pieces at
    /// their mid-height σ and wind, §9).
    pub fn turn_path(&self, start: State, side: Side) -> Result<TurnPath<'_>, DescentError> {
        let composable = self.turn_model.roll_rate_rad_s.is_none() && !self.uniform();
        let mut nodes = Vec::new();
        if composable {
            [nodes] = self.degree_nodes(start, [side])?;
        } else {
            // Validate the turn model once so later lookups only fail on real infeasibility.
            self.piece_mid(start, PIECE_RAD, side)?;
        }
        Ok(TurnPath {
            descent: self,
            start,
            side,
            nodes,
        })
    }

    /// Both turn directions' [`TurnPath`]s from `start`, right then left: the same as two
    /// [`Self::turn_path`] calls, with the instant-bank pieces' density shared between the sides.
    pub fn turn_paths(&self, start: State) -> Result<[TurnPath<'_>; 2], DescentError> {
        let composable = self.turn_model.roll_rate_rad_s.is_none() && !self.uniform();
        if !composable {
            return Ok([
                self.turn_path(start, Side::Right)?,
                self.turn_path(start, Side::Left)?,
            ]);
        }
        let [right, left] = self.degree_nodes(start, [Side::Right, Side::Left])?;
        let path = |side, nodes| TurnPath {
            descent: self,
            start,
            side,
            nodes,
        };
        Ok([path(Side::Right, right), path(Side::Left, left)])
    }

    /// Straight glide at constant heading from `s` down to `floor_alt_m`, drifting (§6).
    pub fn glide_heading_from(
        &self,
        s: &State,
        floor_alt_m: f64,
    ) -> Result<StraightGlide, DescentError> {
        Ok(glide_heading(
            &self.polar,
            &self.wind,
            s.heading_rad.rem_euclid(TAU),
            s.alt_m,
            floor_alt_m,
            self.policy,
            self.atmosphere,
        )?)
    }

    /// Straight glide holding ground track `track_rad` from `s` down to `floor_alt_m` (§14.2).
    pub fn glide_track_from(
        &self,
        s: &State,
        track_rad: f64,
        floor_alt_m: f64,
    ) -> Result<StraightGlide, DescentError> {
        Ok(glide_track(
            &self.polar,
            &self.wind,
            track_rad.rem_euclid(TAU),
            s.alt_m,
            floor_alt_m,
            self.policy,
            self.atmosphere,
        )?)
    }

    /// Speed to fly holding ground track `track_rad` at `alt_m` (§14.2: crab into the crosswind).
    pub fn track_speed(&self, track_rad: f64, alt_m: f64) -> Result<SpeedToFly, DescentError> {
        Ok(speed_to_fly_on_track(
            &self.polar,
            self.atmosphere.sigma(alt_m),
            self.wind.at(alt_m),
            track_rad,
            self.policy,
        )?)
    }
}

/// The turns from one start state to one side, for any angle in [0, 2π].
#[derive(Debug, Clone)]
pub struct TurnPath<'a> {
    descent: &'a Descent,
    start: State,
    side: Side,
    /// States after 0°, 1°, …, 360° when turns are composed of pieces; empty when one turn call
    /// is exact (σ ≡ 1, uniform wind) or the roll-rate model is used.
    nodes: Vec<State>,
}

impl TurnPath<'_> {
    /// The turn direction.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The start state.
    pub fn start(&self) -> State {
        self.start
    }

    /// The states after 0°, 1°, …, 360° of turn (what [`Self::at`] gives at whole degrees),
    /// composed of 1° pieces for an instant bank, one roll-rate turn per degree otherwise.
    pub fn into_every_degree(self) -> Result<Vec<State>, DescentError> {
        if !self.nodes.is_empty() {
            return Ok(self.nodes);
        }
        if self.descent.turn_model.roll_rate_rad_s.is_none() {
            let [nodes] = self.descent.degree_nodes(self.start, [self.side])?;
            return Ok(nodes);
        }
        (0..=360)
            .map(|k| Ok(self.at((f64::from(k) * PIECE_RAD).min(TAU))?.state))
            .collect()
    }

    /// The state after turning `angle_rad` ∈ [0, 2π] (§5 instant bank, §7 roll rate), with
    /// wind drift.
    pub fn at(&self, angle_rad: f64) -> Result<TurnEnd, DescentError> {
        if !(angle_rad.is_finite() && (0.0..=TAU).contains(&angle_rad)) {
            return Err(DescentError::OutOfRange(OutOfRange {
                field: "turn angle",
                value: angle_rad,
                allowed: "in [0, 2π]",
            }));
        }
        let state = if self.nodes.is_empty() {
            self.descent.piece_mid(self.start, angle_rad, self.side)?
        } else {
            let k = ((angle_rad / PIECE_RAD).floor() as usize).min(self.nodes.len() - 1);
            let rest = angle_rad - k as f64 * PIECE_RAD;
            if rest > 0.0 {
                self.descent.piece_mid(self.nodes[k], rest, self.side)?
            } else {
                self.nodes[k]
            }
        };
        Ok(TurnEnd {
            state,
            height_loss_m: self.start.alt_m - state.alt_m,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::flight::polar::{PolarGeometry, SpeedLimits};
    use crate::flight::wind::from_met;
    use std::f64::consts::PI;

    pub(crate) fn c182() -> Polar {
        let g = PolarGeometry {
            cd0: 0.0245,
            wing_area_m2: 16.16,
            aspect_ratio: 7.48,
            k: 1.3408,
            weight_n: 13793.0,
        };
        let limits = SpeedLimits {
            stall_eas_mps: 28.81,
            never_exceed_eas_mps: 90.03,
        };
        Polar::from_geometry(&g, limits).unwrap()
    }

    fn descent(atmosphere: Atmosphere, wind: Wind) -> Descent {
        Descent {
            polar: c182(),
            wind,
            turn_model: TurnModel::instant(10f64.to_radians()),
            atmosphere,
            policy: SpeedPolicy::BestGlide,
        }
    }

    fn start() -> State {
        State {
            position: Vec2::ZERO,
            alt_m: 800.0,
            heading_rad: 0.0,
            time_s: 0.0,
        }
    }

    #[test]
    fn uniform_turn_is_one_exact_arc() {
        // SPEC_MATH §5 table: R = 1248.8 m at 10°; 180° right ends at (2R, 0).
        let d = descent(Atmosphere::SeaLevel, Wind::Calm);
        let p = d.turn_path(start(), Side::Right).unwrap();
        let e = p.at(PI).unwrap();
        assert!(
            (e.state.position - Vec2::new(2497.6, 0.0)).norm() < 0.1,
            "{e:?}"
        );
        assert!((e.height_loss_m - 297.9).abs() < 0.1);
    }

    #[test]
    fn pieces_reproduce_one_arc_when_composed() {
        // A composed path in a (weak) profile wind equals the exact arc plus drift once the
        // profile is constant: compare ISA pieces at σ ≈ const by a tiny altitude band.
        let w = from_met(270f64.to_radians(), 5.144);
        let exact = descent(Atmosphere::SeaLevel, Wind::Constant(w));
        let knots = [
            crate::flight::wind::WindKnot {
                alt_m: 0.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 5.144,
            },
            crate::flight::wind::WindKnot {
                alt_m: 5000.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 5.144,
            },
        ];
        let profile = crate::flight::wind::WindProfile::new(&knots).unwrap();
        let composed = descent(Atmosphere::SeaLevel, Wind::Profile(profile));
        for a in [0.3, PI / 2.0, PI, 5.9] {
            let e1 = exact.turn_path(start(), Side::Left).unwrap().at(a).unwrap();
            let e2 = composed
                .turn_path(start(), Side::Left)
                .unwrap()
                .at(a)
                .unwrap();
            assert!((e1.state.position - e2.state.position).norm() < 1e-6, "{a}");
            assert!((e1.state.alt_m - e2.state.alt_m).abs() < 1e-9);
        }
    }

    #[test]
    fn delay_flies_best_glide_with_drift() {
        // 30 s at V_io = 46.115 m/s north plus 5.144 m/s east wind, σ ≡ 1: loses 30 Vs_io.
        let w = from_met(270f64.to_radians(), 5.144);
        let d = descent(Atmosphere::SeaLevel, Wind::Constant(w));
        let s = d.delay(start(), 30.0, 0.0).unwrap();
        assert!((s.position.y - 30.0 * 46.1150).abs() < 0.01, "{s:?}");
        assert!((s.position.x - 30.0 * 5.144).abs() < 1e-9);
        assert!((800.0 - s.alt_m - 30.0 * 3.44835).abs() < 0.01);
        assert!(d.delay(start(), 1000.0, 0.0).is_err());
        assert!(d.delay(start(), f64::NAN, 0.0).is_err());
    }

    #[test]
    fn every_degree_is_the_turn_at_whole_degrees() {
        let profile = Wind::Profile(
            crate::flight::wind::WindProfile::rule_of_thumb(
                230f64.to_radians(),
                12.0,
                100.0,
                crate::flight::wind::Hemisphere::Northern,
            )
            .unwrap(),
        );
        let start = State {
            position: Vec2::new(10.0, -20.0),
            alt_m: 2500.0,
            heading_rad: 0.7,
            time_s: 0.0,
        };
        let cases = [
            (Atmosphere::Isa, profile, TurnModel::instant(0.6)),
            (
                Atmosphere::SeaLevel,
                Wind::Constant(from_met(1.0, 8.0)),
                TurnModel::instant(0.8),
            ),
            (
                Atmosphere::Isa,
                Wind::Calm,
                TurnModel {
                    bank_rad: 0.6,
                    roll_rate_rad_s: Some(0.2),
                },
            ),
        ];
        for (atmosphere, wind, turn_model) in cases {
            let d = Descent {
                polar: c182(),
                wind,
                turn_model,
                atmosphere,
                policy: SpeedPolicy::Optimal,
            };
            for (side, both) in [Side::Right, Side::Left]
                .into_iter()
                .zip(d.turn_paths(start).unwrap())
            {
                let path = d.turn_path(start, side).unwrap();
                let shared = both.into_every_degree().unwrap();
                let all = path.clone().into_every_degree().unwrap();
                assert_eq!(all.len(), 361);
                assert_eq!(shared, all, "turn_paths is turn_path per side");
                for (k, s) in all.iter().enumerate() {
                    let want = path.at((k as f64).to_radians().min(TAU)).unwrap().state;
                    assert!((s.position - want.position).norm() < 1e-6, "{k}°");
                    assert!((s.alt_m - want.alt_m).abs() < 1e-6, "{k}°");
                    assert!((s.time_s - want.time_s).abs() < 1e-6, "{k}°");
                }
            }
        }
    }

    #[test]
    fn degree_nodes_are_the_mid_height_pieces_composed() {
        // The σ-scaled sea-level piece against pieces flown at their own σ (piece_mid).
        let d = Descent {
            polar: c182(),
            wind: Wind::Constant(from_met(4.0, 9.0)),
            turn_model: TurnModel::instant(0.7),
            atmosphere: Atmosphere::Isa,
            policy: SpeedPolicy::Optimal,
        };
        let start = State {
            position: Vec2::ZERO,
            alt_m: 6000.0,
            heading_rad: 2.0,
            time_s: 0.0,
        };
        let [nodes] = d.degree_nodes(start, [Side::Left]).unwrap();
        let mut s = start;
        let (mut worst_position_m, mut worst_alt_m): (f64, f64) = (0.0, 0.0);
        for node in nodes.iter().skip(1) {
            s = d.piece_mid(s, PIECE_RAD, Side::Left).unwrap();
            worst_position_m = worst_position_m.max((node.position - s.position).norm());
            worst_alt_m = worst_alt_m.max((node.alt_m - s.alt_m).abs());
        }
        // One σ per piece at the predicted mid-height instead of three passes: σ off by ~10⁻⁹,
        // so micrometres over a 2.5 km full turn.
        assert!(worst_position_m < 1e-4, "{worst_position_m}");
        assert!(worst_alt_m < 1e-5, "{worst_alt_m}");
    }
}
