//! How the engine-out aircraft descends: the polar, the wind, the turn model, the atmosphere and
//! the speed policy together, and the two manoeuvres every plan starts with — a reaction delay
//! flown straight ahead, then a turn (method §5–§9).
//!
//! Turns are flown through altitude: with height-varying density or wind the turn is composed of
//! 1° pieces, each flown at the density and wind of its mid-height (the midpoint rule of the
//! method §9 integrator in heading; exact for σ ≡ 1 and a uniform wind, where one piece is used).
//! The pieces are computed once per start state and turn direction ([`TurnPath`]), then any turn
//! angle is read off them, so footprints and reachability of many sites share one turn.
//!
//! With [`Physics::Energy`] (see `physics.rs`) every airspeed change costs its kinetic energy as
//! height: the turn path starts at the present airspeed and charges the change to V_φ at the
//! turn's entry ([`TurnPath::at`] for a > 0); the caller charges V_φ → the leg's speed to fly at
//! the exit ([`Descent::roll_out`]). Turn pieces lose height at Vs/(1 + (V_T/g)·(dw/dh)·ĥ̄) with
//! ĥ̄ the piece's mean heading vector (air displacement / air path), and the reaction delay is
//! flown at the present airspeed.

use std::borrow::Cow;
use std::f64::consts::TAU;

use crate::aero::atmosphere::Atmosphere;
use crate::aero::physics::Physics;
use crate::aero::polar::Polar;
use crate::aero::speed_to_fly::{speed_to_fly_on_track, SpeedPolicy, SpeedToFly, SpeedToFlyError};
use crate::aero::wind::Wind;
use crate::manoeuvre::glide::{
    glide, height_for_track_distance, motion, track_glide_profile, GlideError, GlideSettings, Hold,
    LegMotion, StraightGlide, TrackGlideProfile,
};
use crate::manoeuvre::turn::{turn, Side, TurnError, TurnModel};
use crate::numeric::out_of_range::OutOfRange;
use crate::Vec2;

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

impl State {
    /// At the origin of the local frame at time 0, the start of every query.
    ///
    /// ```
    /// use reachmap_flight::manoeuvre::descent::State;
    /// let s = State::at_origin(1088.0, 0.0);
    /// assert_eq!((s.position.x, s.position.y, s.time_s), (0.0, 0.0, 0.0));
    /// ```
    pub const fn at_origin(alt_m: f64, heading_rad: f64) -> Self {
        Self {
            position: Vec2::ZERO,
            alt_m,
            heading_rad,
            time_s: 0.0,
        }
    }
}

/// The state at the end of a turn and what the turn cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnEnd {
    /// State after the turn.
    pub state: State,
    /// Height lost in the turn (m), the entry speed change included.
    pub height_loss_m: f64,
    /// Airspeed at the end of the turn (EAS, m/s): V_φ, or the start airspeed for a = 0.
    pub v_eas_mps: f64,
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
    /// Best-glide speed (method §6, eq 34) or speed to fly (method §4, §14.2) on straight legs.
    pub policy: SpeedPolicy,
    /// Small-angle point mass (the paper, method §12 rows 4–6) or the energy-consistent model.
    pub physics: Physics,
}

impl Descent {
    /// Whether one turn piece is exact: σ ≡ 1 and a height-independent wind.
    fn uniform(&self) -> bool {
        self.atmosphere == Atmosphere::SeaLevel && self.wind.is_uniform()
    }

    /// How straight legs are flown.
    pub fn settings(&self) -> GlideSettings {
        GlideSettings {
            policy: self.policy,
            atmosphere: self.atmosphere,
            physics: self.physics,
        }
    }

    /// The aircraft's airspeed at `s` (EAS, m/s): the physics' start airspeed (checked to lie in
    /// the polar's speed range) or the speed to fly on the present heading.
    pub fn start_eas_mps(&self, s: &State) -> Result<f64, DescentError> {
        match self.physics.validated()? {
            Physics::Energy {
                start_eas_mps: Some(v),
            } => {
                let (lo, hi) = self.polar.speed_range_eas(1.0);
                if (lo..=hi).contains(&v) {
                    Ok(v)
                } else {
                    Err(DescentError::OutOfRange(OutOfRange {
                        field: "start_eas_mps",
                        value: v,
                        allowed: "within the polar's speed range",
                    }))
                }
            }
            _ => Ok(self
                .motion(Hold::Heading(s.heading_rad), s.alt_m)?
                .v_eas_mps),
        }
    }

    /// The state after changing airspeed at `s` from `from_eas_mps` to `to_eas_mps`: lower by the
    /// kinetic energy (V_T,to² − V_T,from²)/(2g) at σ(h) with [`Physics::Energy`], unchanged
    /// otherwise.
    pub fn change_speed(&self, s: &State, from_eas_mps: f64, to_eas_mps: f64) -> State {
        let root_sigma = self.atmosphere.sigma(s.alt_m).sqrt();
        let dh = self
            .physics
            .speed_change_height_m(from_eas_mps / root_sigma, to_eas_mps / root_sigma);
        State {
            alt_m: s.alt_m - dh,
            ..*s
        }
    }

    /// The state after the turn `t`'s exit speed change to `to_eas_mps` (the straight leg's speed).
    pub fn roll_out(&self, t: &TurnEnd, to_eas_mps: f64) -> State {
        self.change_speed(&t.state, t.v_eas_mps, to_eas_mps)
    }

    /// Fly `delay_s` seconds straight on the current heading, drifting with the wind (the
    /// reaction delay before the turn): at the policy's still-air speed (best glide, or the
    /// fixed glide speed), or with [`Physics::Energy`] at the
    /// present airspeed ([`Descent::start_eas_mps`]) and its horizontal component. Fails if the
    /// delay would end below `floor_alt_m`.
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
        let v_eas = match self.physics {
            Physics::SmallAngle => self.policy.still_air_eas_mps(&self.polar),
            Physics::Energy { .. } => self.start_eas_mps(&start)?,
        };
        let sink_eas = self.polar.sink_eas_mps(v_eas, 1.0);
        let along = Vec2::heading(start.heading_rad);
        let dt = delay_s / f64::from(DELAY_STEPS);
        let sink_at = |h: f64| sink_eas / self.atmosphere.sigma(h).sqrt();
        let mut s = start;
        for _ in 0..DELAY_STEPS {
            let h_mid = s.alt_m - 0.5 * dt * sink_at(s.alt_m);
            let root_sigma = self.atmosphere.sigma(h_mid).sqrt();
            let v_h = self
                .physics
                .horizontal_tas_mps(v_eas / root_sigma, sink_at(h_mid));
            s.position += (along * v_h + self.wind.at(h_mid)) * dt;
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
    /// `h_mid` (an estimate refined by the caller), and its height loss; with [`Physics::Energy`] the shear along the
    /// piece's mean heading scales its height loss.
    fn piece(
        &self,
        s: State,
        angle_rad: f64,
        side: Side,
        h_mid: f64,
    ) -> Result<(State, f64), DescentError> {
        let t = turn(
            &self.polar,
            &self.turn_model,
            self.atmosphere.sigma(h_mid),
            angle_rad,
            side,
        )?;
        let air = Vec2::from_body(t.end_body.x, t.end_body.y, s.heading_rad);
        let factor = if t.time_s > 0.0 {
            let mean_heading = air * (1.0 / (t.v_tas_mps * t.time_s));
            self.physics
                .sink_factor(t.v_tas_mps, self.wind.shear_at(h_mid).dot(mean_heading))?
        } else {
            1.0
        };
        let height_loss_m = t.height_loss_m * factor;
        let end = State {
            position: s.position + air + self.wind.at(h_mid) * t.time_s,
            alt_m: s.alt_m - height_loss_m,
            heading_rad: s.heading_rad + side.sign() * angle_rad,
            time_s: s.time_s + t.time_s,
        };
        Ok((end, height_loss_m))
    }

    /// A piece flown at its own mid-height: fixed-point iteration on h_mid = h − Δh/2 (three
    /// passes; one when σ and wind do not vary).
    fn piece_mid(&self, s: State, angle_rad: f64, side: Side) -> Result<State, DescentError> {
        let passes = if self.uniform() { 1 } else { 3 };
        let mut h_mid = s.alt_m;
        let mut end = s;
        for _ in 0..passes {
            let (e, loss_m) = self.piece(s, angle_rad, side, h_mid)?;
            end = e;
            h_mid = s.alt_m - 0.5 * loss_m;
        }
        Ok(end)
    }

    /// The turn's entry from `start`: the state after the speed change from the start airspeed
    /// to V_φ, with both airspeeds (EAS, m/s).
    fn entry(&self, start: &State) -> Result<(State, f64, f64), DescentError> {
        let start_eas_mps = self.start_eas_mps(start)?;
        let turn_eas_mps = self.turn_model.speed_eas_mps(&self.polar)?;
        let entry = self.change_speed(start, start_eas_mps, turn_eas_mps);
        Ok((entry, start_eas_mps, turn_eas_mps))
    }

    /// The states after 0°, 1°, …, 360° of an instant-bank turn, composed of 1° pieces each at
    /// the σ and wind of its mid-height (as [`Self::piece_mid`]). At constant EAS the
    /// method §5 piece scales with density: V_T = V_E/√σ and Vs_T = Vs_E/√σ give R ∝ 1/σ, t ∝ 1/√σ,
    /// Δh ∝ 1/σ, so one sea-level piece serves every altitude (times the energy physics' shear
    /// factor along the piece's mean heading, see [`Self::piece`], which makes the sides' heights
    /// differ in a sheared wind).
    fn degree_nodes<const N: usize>(
        &self,
        start: State,
        sides: [Side; N],
    ) -> Result<[Vec<State>; N], DescentError> {
        let degrees = 360;
        let unit = turn(&self.polar, &self.turn_model, 1.0, PIECE_RAD, Side::Right)?;
        // The piece's mean heading vector in the body frame of its start (right piece).
        let mean_body = unit.end_body * (1.0 / (unit.v_tas_mps * unit.time_s));
        // Per side: the body axes of the current heading, turned by the piece's heading change
        // at every step, the sign (the piece mirrored for a left turn) and the last piece's loss.
        // σ marches down with each side's pieces: each from that side's last one (`sigma_near`).
        let start_sigma = self.atmosphere.sigma(start.alt_m);
        let mut axes = sides.map(|side| {
            (
                Vec2::heading(start.heading_rad),
                Vec2::right_of(start.heading_rad),
                (side.sign() * PIECE_RAD).sin_cos(),
                side.sign(),
                unit.height_loss_m / start_sigma,
                (start.alt_m, start_sigma),
            )
        });
        let mut nodes = sides.map(|_| {
            let mut v = Vec::with_capacity(degrees + 1);
            v.push(start);
            v
        });
        // Time is the same on both sides; heights too unless the shear factor differs. A uniform
        // wind has no shear and one value.
        let mut time_s = start.time_s;
        let uniform_wind = self.wind.is_uniform().then(|| self.wind.at(start.alt_m));
        // The piece of the wind profile the pieces are in, looked up again only on leaving it.
        let mut segment = self.wind.segment(start.alt_m);
        let sheared = uniform_wind.is_none() && self.physics != Physics::SmallAngle;
        for k in 1..=degrees {
            // The mid-height from the previous piece's loss: pieces differ in loss by parts in
            // 10⁵, so h_mid is off by ~10⁻⁵ m and σ by ~10⁻⁹ (the three-pass fixed point of
            // `piece_mid` agrees to 10⁻⁵ m over a full turn; see tests). σ is shared between
            // sides at the same height.
            let mut shared: Option<(f64, f64, f64)> = None;
            let mut dt = 0.0;
            for (side_nodes, (ahead, right, (step_sin, step_cos), sign, loss, last_sigma)) in
                nodes.iter_mut().zip(axes.iter_mut())
            {
                let prev = side_nodes[k - 1];
                let h_mid = prev.alt_m - 0.5 * *loss;
                let (sigma, root_sigma) = match shared {
                    Some((h, sg, root)) if h == h_mid => (sg, root),
                    _ => {
                        let (h_prev, sg_prev) = *last_sigma;
                        let sg = self.atmosphere.sigma_near(h_mid, h_prev, sg_prev);
                        (sg, sg.sqrt())
                    }
                };
                *last_sigma = (h_mid, sigma);
                if uniform_wind.is_none() && !segment.contains(h_mid) {
                    segment = self.wind.segment(h_mid);
                }
                shared = Some((h_mid, sigma, root_sigma));
                // One division a piece: the scalings by 1/√σ and 1/σ are multiplications.
                let inv_root = 1.0 / root_sigma;
                let inv_sigma = inv_root * inv_root;
                dt = unit.time_s * inv_root;
                let factor = if sheared {
                    let mean_heading = *right * (*sign * mean_body.x) + *ahead * mean_body.y;
                    self.physics
                        .sink_factor(unit.v_tas_mps * inv_root, segment.shear().dot(mean_heading))?
                } else {
                    1.0
                };
                *loss = unit.height_loss_m * inv_sigma * factor;
                let air =
                    (*right * (*sign * unit.end_body.x) + *ahead * unit.end_body.y) * inv_sigma;
                let wind = uniform_wind.unwrap_or_else(|| segment.at(h_mid));
                side_nodes.push(State {
                    position: prev.position + air + wind * dt,
                    alt_m: prev.alt_m - *loss,
                    heading_rad: start.heading_rad + *sign * PIECE_RAD * k as f64,
                    time_s: time_s + dt,
                });
                (*ahead, *right) = (
                    *ahead * *step_cos + *right * *step_sin,
                    *right * *step_cos - *ahead * *step_sin,
                );
            }
            time_s += dt;
        }
        Ok(nodes)
    }

    /// Precompute the turns from `start` to `side` (see [`TurnPath`]; method §5/§7 pieces at
    /// their mid-height σ and wind, method §9), flown from the entry state: `start` after the speed
    /// change from the start airspeed to V_φ.
    pub fn turn_path(&self, start: State, side: Side) -> Result<TurnPath<'_>, DescentError> {
        let [path] = self.paths(start, [side])?;
        Ok(path)
    }

    /// The [`TurnPath`]s of `sides` from `start`; instant-bank pieces are composed for all
    /// sides in one pass, sharing the density.
    fn paths<const N: usize>(
        &self,
        start: State,
        sides: [Side; N],
    ) -> Result<[TurnPath<'_>; N], DescentError> {
        let (entry, start_eas_mps, turn_eas_mps) = self.entry(&start)?;
        let composable = self.turn_model.roll_rate_rad_s.is_none() && !self.uniform();
        let mut nodes = if composable {
            self.degree_nodes(entry, sides)?
        } else {
            // Validate the turn model once so later lookups only fail on real infeasibility.
            for side in sides {
                self.piece_mid(entry, PIECE_RAD, side)?;
            }
            sides.map(|_| Vec::new())
        };
        Ok(std::array::from_fn(|i| TurnPath {
            descent: self,
            start,
            entry,
            start_eas_mps,
            turn_eas_mps,
            side: sides[i],
            nodes: std::mem::take(&mut nodes[i]),
        }))
    }

    /// Both turn directions' [`TurnPath`]s from `start`, right then left: the same as two
    /// [`Self::turn_path`] calls, with the instant-bank pieces' density shared between the sides.
    pub fn turn_paths(&self, start: State) -> Result<[TurnPath<'_>; 2], DescentError> {
        self.paths(start, [Side::Right, Side::Left])
    }

    /// The straight-leg motion holding `hold` at `alt_m` (method §4/§6 at a heading; method
    /// §14.2 on a track: crab, ground speed; the physics' effective sink).
    pub fn motion(&self, hold: Hold, alt_m: f64) -> Result<LegMotion, DescentError> {
        Ok(motion(
            &self.polar,
            &self.wind,
            hold.wrapped(),
            alt_m,
            &self.settings(),
        )?)
    }

    /// Height lost gliding `distance_m` along ground track `track_rad` from `alt_from_m`
    /// (method §14.2).
    pub fn height_for_track_distance(
        &self,
        track_rad: f64,
        alt_from_m: f64,
        distance_m: f64,
    ) -> Result<f64, DescentError> {
        Ok(height_for_track_distance(
            &self.polar,
            &self.wind,
            track_rad.rem_euclid(TAU),
            alt_from_m,
            distance_m,
            &self.settings(),
        )?)
    }

    /// The heights lost gliding along ground track `track_rad` from any start over any
    /// distance, from one quadrature (method §14.11, eq 99).
    pub fn track_glide_profile(
        &self,
        track_rad: f64,
    ) -> Result<TrackGlideProfile<'_>, DescentError> {
        Ok(track_glide_profile(
            &self.polar,
            &self.wind,
            track_rad.rem_euclid(TAU),
            &self.settings(),
        )?)
    }

    /// Straight glide holding `hold` from `alt_from_m` down to `alt_to_m`, drifting at a heading
    /// (method §6) or crabbing on a track (method §14.2).
    pub fn glide(
        &self,
        hold: Hold,
        alt_from_m: f64,
        alt_to_m: f64,
    ) -> Result<StraightGlide, DescentError> {
        Ok(glide(
            &self.polar,
            &self.wind,
            hold.wrapped(),
            alt_from_m,
            alt_to_m,
            &self.settings(),
        )?)
    }

    /// Speed to fly holding ground track `track_rad` at `alt_m` (method §14.2: crab into the
    /// crosswind).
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
    /// `start` after the entry speed change (the turn pieces start here).
    entry: State,
    /// Airspeed at `start` (EAS, m/s).
    start_eas_mps: f64,
    /// The turn's airspeed V_φ (EAS, m/s).
    turn_eas_mps: f64,
    side: Side,
    /// States after 0°, 1°, …, 360° when turns are composed of pieces; empty when one turn call is exact (σ ≡ 1, uniform wind) or the roll-rate model is
    /// used.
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

    /// The states after 0°, 1°, …, 360° of turn (what [`Self::at`] gives at whole degrees, but
    /// the first is the entry: the turn's limit as a → 0⁺, which interpolation in the first
    /// degree needs), composed of 1° pieces for an instant bank, one roll-rate turn per degree
    /// otherwise: the path's own nodes when it holds them, so a path shared by two solves is
    /// composed once.
    pub fn every_degree(&self) -> Result<Cow<'_, [State]>, DescentError> {
        if !self.nodes.is_empty() {
            return Ok(Cow::Borrowed(&self.nodes));
        }
        if self.descent.turn_model.roll_rate_rad_s.is_none() {
            let [nodes] = self.descent.degree_nodes(self.entry, [self.side])?;
            return Ok(Cow::Owned(nodes));
        }
        let mut all = (0..=360)
            .map(|k| Ok(self.at((f64::from(k) * PIECE_RAD).min(TAU))?.state))
            .collect::<Result<Vec<State>, DescentError>>()?;
        all[0] = self.entry;
        Ok(Cow::Owned(all))
    }

    /// The start airspeed (EAS, m/s).
    pub fn start_eas_mps(&self) -> f64 {
        self.start_eas_mps
    }

    /// The turn's airspeed V_φ (EAS, m/s).
    pub fn turn_eas_mps(&self) -> f64 {
        self.turn_eas_mps
    }

    /// The start after the entry speed change to V_φ: where every turn of a > 0 begins (the
    /// limit of [`Self::at`] as a → 0⁺).
    pub fn entry(&self) -> State {
        self.entry
    }

    /// The state after `degrees` ∈ [1, 360] whole degrees of a turn composed of 1° pieces: the
    /// node [`Self::at`] starts its last piece from, read without a piece solve; `None` when the
    /// turn is not composed or `degrees` is out of that range.
    pub fn at_whole_degrees(&self, degrees: usize) -> Option<State> {
        match degrees {
            0 => None,
            _ => self.nodes.get(degrees).copied(),
        }
    }

    /// The state after turning `angle_rad` ∈ [0, 2π] (method §5 instant bank, method §7 roll rate),
    /// with wind drift; a turn of 0 is the start state at the start airspeed.
    pub fn at(&self, angle_rad: f64) -> Result<TurnEnd, DescentError> {
        if !(angle_rad.is_finite() && (0.0..=TAU).contains(&angle_rad)) {
            return Err(DescentError::OutOfRange(OutOfRange {
                field: "turn angle",
                value: angle_rad,
                allowed: "in [0, 2π]",
            }));
        }
        if angle_rad == 0.0 {
            return Ok(TurnEnd {
                state: self.start,
                height_loss_m: 0.0,
                v_eas_mps: self.start_eas_mps,
            });
        }
        let state = if self.nodes.is_empty() {
            self.descent.piece_mid(self.entry, angle_rad, self.side)?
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
            v_eas_mps: self.turn_eas_mps,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::wind::from_met;
    use crate::test_support::{c182_descent, c182_small_angle};
    use std::f64::consts::PI;

    fn descent(atmosphere: Atmosphere, wind: Wind) -> Descent {
        c182_small_angle(atmosphere, SpeedPolicy::BestGlide, wind, 10.0)
    }

    fn start() -> State {
        State::at_origin(800.0, 0.0)
    }

    #[test]
    fn uniform_turn_is_one_exact_arc() {
        // method §5 table: R = 1248.8 m at 10°; 180° right ends at (2R, 0).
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
            crate::aero::wind::WindKnot {
                alt_m: 0.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 5.144,
            },
            crate::aero::wind::WindKnot {
                alt_m: 5000.0,
                from_rad: 270f64.to_radians(),
                speed_mps: 5.144,
            },
        ];
        let profile = crate::aero::wind::WindProfile::new(&knots).unwrap();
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
    fn energy_turn_charges_the_speed_changes_at_entry_and_exit() {
        // method §5, σ ≡ 1, 45°: V_φ = 46.1150·√(sec 45°) = 54.8403 m/s, 180° loses 101.9 m.
        // From 60 m/s the entry returns (60² − 54.8403²)/(2g) = 30.21 m; rolling out to best
        // glide returns (54.8403² − 46.1150²)/(2g) = 44.91 m.
        let d = Descent {
            turn_model: TurnModel::instant(45f64.to_radians()),
            physics: Physics::Energy {
                start_eas_mps: Some(60.0),
            },
            ..descent(Atmosphere::SeaLevel, Wind::Calm)
        };
        let p = d.turn_path(start(), Side::Right).unwrap();
        let e = p.at(PI).unwrap();
        let g = crate::numeric::units::G0;
        let v_phi = 46.1150 * (1.0 / 45f64.to_radians().cos()).sqrt();
        let entry = (v_phi * v_phi - 3600.0) / (2.0 * g);
        assert!((entry + 30.21).abs() < 0.01, "{entry}");
        assert!((e.height_loss_m - (101.9 + entry)).abs() < 0.1, "{e:?}");
        assert!((e.v_eas_mps - v_phi).abs() < 1e-3);
        let out = d.roll_out(&e, 46.1150);
        assert!((e.state.alt_m - out.alt_m + 44.91).abs() < 0.01, "{out:?}");
        // A turn of 0 is no speed change; the small-angle model charges nothing.
        assert_eq!(p.at(0.0).unwrap().state, start());
        let small = descent(Atmosphere::SeaLevel, Wind::Calm);
        assert_eq!(small.change_speed(&start(), 60.0, 40.0), start());
    }

    #[test]
    fn energy_turn_in_shear_loses_height_by_the_mean_heading_factor() {
        // A 1° piece heading north in a tailwind growing 0.005 /s with height at σ ≡ 1: the
        // piece's sink is divided by 1 + (V_φ/g)·0.005·cos(0.5°) (mean heading of the arc).
        let knot = |alt_m, speed_mps| crate::aero::wind::WindKnot {
            alt_m,
            from_rad: PI,
            speed_mps,
        };
        let wind = Wind::Profile(
            crate::aero::wind::WindProfile::new(&[knot(0.0, 2.0), knot(2000.0, 12.0)]).unwrap(),
        );
        let d = Descent {
            physics: Physics::ENERGY,
            ..descent(Atmosphere::SeaLevel, wind)
        };
        let plain = turn(&d.polar, &d.turn_model, 1.0, PIECE_RAD, Side::Right).unwrap();
        let (s, loss) = d.piece(start(), PIECE_RAD, Side::Right, 790.0).unwrap();
        let chord = 2.0 * (0.5 * PIECE_RAD).sin() / PIECE_RAD;
        let factor = 1.0
            + plain.v_tas_mps / crate::numeric::units::G0 * 0.005 * chord * (0.5 * PIECE_RAD).cos();
        assert!(
            (loss - plain.height_loss_m / factor).abs() < 1e-12,
            "{loss}"
        );
        assert!((s.alt_m - (800.0 - loss)).abs() < 1e-12);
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
            crate::aero::wind::WindProfile::rule_of_thumb(
                230f64.to_radians(),
                12.0,
                100.0,
                crate::aero::wind::Hemisphere::Northern,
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
                    v_eas_mps: None,
                },
            ),
        ];
        for (atmosphere, wind, turn_model) in cases {
            let d = Descent {
                turn_model,
                atmosphere,
                ..c182_descent(wind, Physics::ENERGY)
            };
            for (side, both) in [Side::Right, Side::Left]
                .into_iter()
                .zip(d.turn_paths(start).unwrap())
            {
                let path = d.turn_path(start, side).unwrap();
                let shared = both.every_degree().unwrap().into_owned();
                let all = path.every_degree().unwrap().into_owned();
                assert_eq!(all.len(), 361);
                assert_eq!(shared, all, "turn_paths is turn_path per side");
                // The first is the entry (a → 0⁺), not `at(0)`, which has no speed change.
                assert_eq!(all[0], path.entry());
                for (k, s) in all.iter().enumerate().skip(1) {
                    let want = path.at((k as f64).to_radians().min(TAU)).unwrap().state;
                    assert!((s.position - want.position).norm() < 1e-6, "{k}°");
                    assert!((s.alt_m - want.alt_m).abs() < 1e-6, "{k}°");
                    assert!((s.time_s - want.time_s).abs() < 1e-6, "{k}°");
                }
            }
        }
    }

    /// A whole number of degrees of a composed turn is its node: the state `at` reaches by a last
    /// piece from the node before (to 1e-6 m), without that piece; none outside [1°, 360°], none
    /// for a turn that is one exact arc.
    #[test]
    fn whole_degrees_of_a_composed_turn_are_its_nodes() {
        let d = Descent {
            turn_model: TurnModel::instant(0.7),
            ..c182_descent(Wind::Constant(from_met(1.3, 7.0)), Physics::ENERGY)
        };
        let paths = d.turn_paths(start()).unwrap();
        let every = paths[1].every_degree().unwrap();
        for (k, &state) in every.iter().enumerate().skip(1) {
            let node = paths[1].at_whole_degrees(k).unwrap();
            assert_eq!(node, state);
            let at = paths[1].at((k as f64 * PIECE_RAD).min(TAU)).unwrap().state;
            assert!(
                (node.position - at.position).norm() < 1e-6,
                "{k}: {node:?} {at:?}"
            );
            assert!((node.alt_m - at.alt_m).abs() < 1e-6, "{k}");
        }
        assert_eq!(paths[1].at_whole_degrees(0), None);
        assert_eq!(paths[1].at_whole_degrees(361), None);
        let arc = descent(Atmosphere::SeaLevel, Wind::Calm);
        let p = arc.turn_path(start(), Side::Right).unwrap();
        assert_eq!(p.at_whole_degrees(10), None);
    }

    #[test]
    fn degree_nodes_are_the_mid_height_pieces_composed() {
        // The σ-scaled sea-level piece against pieces flown at their own σ (piece_mid).
        let d = Descent {
            turn_model: TurnModel::instant(0.7),
            ..c182_descent(Wind::Constant(from_met(4.0, 9.0)), Physics::ENERGY)
        };
        let start = State::at_origin(6000.0, 2.0);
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
