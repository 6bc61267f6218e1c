//! Coordinated gliding turns: instant bank (method §5) and finite roll rate (method §7), with the
//! constant-C_L turn speed, TAS geometry, exact height loss and end point in the start frame, for
//! heading changes up to 2π either way.

use crate::aero::polar::Polar;
use crate::numeric::gauss_legendre::{nodes, GL16};
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::units::G0;
use crate::Vec2;
use std::f64::consts::{PI, TAU};
use thiserror::Error;

use crate::aero::turn_sink::MAX_BANK_RAD;

/// Which way the aircraft turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Anticlockwise (heading decreasing), s = −1.
    Left,
    /// Clockwise (heading increasing), s = +1.
    Right,
}

impl Side {
    /// The turn sign s: +1 right, −1 left (method §0).
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    /// The side of a signed heading change dψ = s·a (method §0): left if negative, else right.
    pub fn of_turn(signed_rad: f64) -> Side {
        if signed_rad < 0.0 {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// How turns are flown: bank angle, optionally a finite roll rate (method §5, §7), and
/// optionally a configured airspeed (method §14.16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnModel {
    /// Steady bank angle φ (radians, in (0, 75°]).
    pub bank_rad: f64,
    /// Roll rate φ̇ (rad/s); `None` is the instant-bank model of method §5.
    pub roll_rate_rad_s: Option<f64>,
    /// Airspeed of the turn, EAS (m/s), within [`Polar::speed_range_eas`] at n = sec φ; `None`
    /// is the constant-C_L speed V_io √(sec φ) (method §5, eq 25).
    pub v_eas_mps: Option<f64>,
}

impl TurnModel {
    /// The instant-bank model of method §5 at `bank_rad`: the bank is taken at once, no roll
    /// phases, at the constant-C_L speed.
    pub const fn instant(bank_rad: f64) -> Self {
        TurnModel {
            bank_rad,
            roll_rate_rad_s: None,
            v_eas_mps: None,
        }
    }

    /// The EAS the turn is flown at (m/s): the configured speed, checked against the polar's
    /// speed range at n = sec φ (method §2, eq 66), else the constant-C_L V_φ of
    /// [`turn_speed_eas_mps`] (method §5, eq 25).
    pub fn speed_eas_mps(&self, polar: &Polar) -> Result<f64, TurnError> {
        let constant_lift = turn_speed_eas_mps(polar, self.bank_rad)?;
        let Some(v) = self.v_eas_mps else {
            return Ok(constant_lift);
        };
        let (lo, hi) = polar.speed_range_eas(1.0 / self.bank_rad.cos());
        if !(lo..=hi).contains(&v) {
            return Err(TurnError::OutOfRange(OutOfRange {
                field: "turn_eas_mps",
                value: v,
                allowed:
                    "within the polar's speed range at this bank, [1.05·V_stall·√(sec φ), V_NE]",
            }));
        }
        Ok(v)
    }
}

impl Default for TurnModel {
    /// 45° bank (minimum height loss per heading change at constant C_L, method §14.4), instant
    /// bank.
    fn default() -> Self {
        TurnModel::instant(PI / 4.0)
    }
}

/// A bad turn input: names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TurnError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
}

/// A computed turn in the start ("body") frame, still air: +y along the initial heading, +x to its right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    /// End point in the start frame, still air (m): (sR(1 − cos a), R sin a) for instant bank
    /// (method §5), the three-phase sum of method §7 with a roll rate.
    pub end_body: Vec2,
    /// Duration (s).
    pub time_s: f64,
    /// Height lost (m).
    pub height_loss_m: f64,
    /// Length of the air path (m).
    pub air_path_m: f64,
    /// True airspeed through the turn (m/s).
    pub v_tas_mps: f64,
    /// Steady-bank turn radius R = V_T²/(g tan φ) (m) (radius of the steady phase with a roll rate).
    pub radius_m: f64,
    /// Unsigned heading change a (radians, in [0, 2π]).
    pub angle_rad: f64,
    /// Turn direction.
    pub side: Side,
    /// Roll-in / steady / roll-out schedule when the model has a roll rate (method §7).
    roll: Option<RollSchedule>,
}

/// The method §7 three-phase schedule of a roll-rate turn at constant true speed V (right turn,
/// still air).
#[derive(Debug, Clone, Copy, PartialEq)]
struct RollSchedule {
    /// Roll rate φ̇ (rad/s).
    rate_rad_s: f64,
    /// K = g/(V φ̇).
    k: f64,
    /// Roll-in (and roll-out) duration τ1 (s).
    tau1_s: f64,
    /// Steady-bank duration τ2 (s).
    tau2_s: f64,
    /// Peak bank φ_pk = φ̇ τ1 (radians; φ_ss unless the turn is short).
    phi_pk_rad: f64,
    /// Steady turn rate ψ̇_ss = g tan φ_ss / V (rad/s).
    psi_dot_ss: f64,
    /// Heading change during roll-in f1 (radians).
    f1_rad: f64,
    /// True airspeed V (m/s).
    v_tas_mps: f64,
}

impl RollSchedule {
    /// Heading change ψ(t) of the right turn (method §7, eqs 39, 42, 43 corrected), t ∈ [0, T].
    fn heading(&self, t: f64) -> f64 {
        let (t1, t2) = (self.tau1_s, self.tau2_s);
        if t <= t1 {
            -self.k * (self.rate_rad_s * t).cos().ln()
        } else if t <= t1 + t2 {
            self.f1_rad + self.psi_dot_ss * (t - t1)
        } else {
            let phi = self.phi_pk_rad - self.rate_rad_s * (t - t1 - t2);
            self.f1_rad + self.psi_dot_ss * t2 + self.k * (phi.cos() / self.phi_pk_rad.cos()).ln()
        }
    }

    /// Roll-in displacement after rolling to bank `phi` (right turn):
    /// (V/φ̇)∫₀^φ (sin, cos)(K ln sec φ′) dφ′ by 16-point Gauss–Legendre (method §7).
    fn roll_in(&self, phi: f64) -> Vec2 {
        let scale = self.v_tas_mps / self.rate_rad_s;
        nodes(&GL16, 0.0, phi).fold(Vec2::ZERO, |acc, (x, w)| {
            acc + Vec2::heading(-self.k * x.cos().ln()) * (w * scale)
        })
    }

    /// Position at time t of the right turn whose end point is `end` and total heading change `delta`.
    fn position(&self, t: f64, end: Vec2, delta: f64) -> Vec2 {
        let (t1, t2) = (self.tau1_s, self.tau2_s);
        if t <= t1 {
            self.roll_in(self.rate_rad_s * t)
        } else if t <= t1 + t2 {
            let r = self.v_tas_mps / self.psi_dot_ss;
            let (a1, a2) = (self.f1_rad, self.f1_rad + self.psi_dot_ss * (t - t1));
            self.roll_in(self.phi_pk_rad)
                + Vec2::new(r * (a1.cos() - a2.cos()), r * (a2.sin() - a1.sin()))
        } else {
            // Phase 3 is phase 1 mirrored and flown backwards from the end (method §7).
            let back = self.roll_in(self.rate_rad_s * (2.0 * t1 + t2 - t));
            end - Vec2::new(-back.x, back.y).rotate_cw(delta)
        }
    }
}

impl Turn {
    /// Mean true sink rate over the turn (m/s): height loss / time (0 for a zero-angle turn).
    pub fn mean_sink_tas_mps(&self) -> f64 {
        if self.time_s > 0.0 {
            self.height_loss_m / self.time_s
        } else {
            0.0
        }
    }

    /// Signed heading change from the start at time `t_s` (radians, positive right), clamped to the
    /// turn (method §5 ψ̇ t; the method §7 roll schedule with a roll rate).
    pub fn heading_at(&self, t_s: f64) -> f64 {
        let t = t_s.clamp(0.0, self.time_s);
        let unsigned = match &self.roll {
            Some(schedule) => schedule.heading(t),
            None if self.time_s > 0.0 => self.angle_rad * t / self.time_s,
            None => 0.0,
        };
        self.side.sign() * unsigned
    }

    /// Position in the start frame, still air, at time `t_s` (clamped to the turn), for drawing
    /// paths (method §5 arc, method §7 with a roll rate; add **w**t for the method §14.5 ground
    /// trochoid).
    pub fn position_body_at(&self, t_s: f64) -> Vec2 {
        let t = t_s.clamp(0.0, self.time_s);
        let s = self.side.sign();
        let right = match &self.roll {
            Some(schedule) => {
                let end_right = Vec2::new(s * self.end_body.x, self.end_body.y);
                schedule.position(t, end_right, self.angle_rad)
            }
            None => {
                let theta = s * self.heading_at(t);
                Vec2::new(
                    self.radius_m * (1.0 - theta.cos()),
                    self.radius_m * theta.sin(),
                )
            }
        };
        Vec2::new(s * right.x, right.y)
    }
}

/// Constant-C_L turn speed V_φ = V_io √(sec φ), EAS (method §5, eq 25), capped at V_NE; an error
/// if the bank is outside (0°, 75°] or so steep that 1.05·V_stall·√n exceeds V_NE.
pub fn turn_speed_eas_mps(polar: &Polar, bank_rad: f64) -> Result<f64, TurnError> {
    check_bank(bank_rad)?;
    let n = 1.0 / bank_rad.cos();
    let (lo, hi) = polar.speed_range_eas(n);
    if lo > hi {
        return Err(TurnError::OutOfRange(OutOfRange {
            field: "bank_rad",
            value: bank_rad,
            allowed: "shallow enough that 1.05 × stall speed × √(sec φ) stays below V_NE",
        }));
    }
    Ok(polar.clamp_eas(polar.best_glide().v_eas_mps * n.sqrt(), n))
}

/// Fly a turn of `angle_rad` ∈ [0, 2π] to `side` at density ratio `sigma` at the model's EAS
/// ([`TurnModel::speed_eas_mps`]: by default the constant-C_L V_φ = V_io √(sec φ), capped at
/// V_NE), flown in TAS V_φ/√σ: instant bank (method §5) or, with a roll rate, the method §7
/// roll-in / steady / roll-out schedule. See [`turn_at_tas`] for the formulas.
pub fn turn(
    polar: &Polar,
    model: &TurnModel,
    sigma: f64,
    angle_rad: f64,
    side: Side,
) -> Result<Turn, TurnError> {
    let v_eas = model.speed_eas_mps(polar)?;
    check_sigma(sigma)?;
    turn_at_tas(polar, model, sigma, v_eas / sigma.sqrt(), angle_rad, side)
}

/// Fly a turn at a given constant true airspeed `v_tas_mps` (its EAS within
/// [`Polar::speed_range_eas`] at n = sec φ).
///
/// Instant bank (method §5): R = V²/(g tan φ), t = aR/V, Δh = Vs_T(V, n) t, end (sR(1 − cos a), R
/// sin a). Roll rate φ̇ (method §7): K = g/(Vφ̇), f1 = K ln sec φ_ss; if a ≥ 2f1, τ1 = φ_ss/φ̇ and
/// τ2 = (a − 2f1)/ψ̇_ss, else the short turn τ1 = arccos(exp(−a/(2K)))/φ̇, τ2 = 0. Phase-1 position by
/// 16-point Gauss–Legendre, phase 3 its mirror rot((−X1, Y1), a); the height loss is the exact
/// ∫Vs_T(V, sec φ(t)) dt (for a parabolic polar A_T V³ T + (B_T/V)(2 tan φ_pk/φ̇ + τ2 sec² φ_ss)).
pub fn turn_at_tas(
    polar: &Polar,
    model: &TurnModel,
    sigma: f64,
    v_tas_mps: f64,
    angle_rad: f64,
    side: Side,
) -> Result<Turn, TurnError> {
    let bank = model.bank_rad;
    check_bank(bank)?;
    check_sigma(sigma)?;
    if !(angle_rad.is_finite() && (0.0..=TAU).contains(&angle_rad)) {
        return Err(TurnError::OutOfRange(OutOfRange {
            field: "angle_rad",
            value: angle_rad,
            allowed: "in [0, 2π]",
        }));
    }
    let n = 1.0 / bank.cos();
    let v_eas = v_tas_mps * sigma.sqrt();
    let (slowest, fastest) = polar.speed_range_eas(n);
    if !(v_tas_mps.is_finite()
        && v_eas >= slowest * (1.0 - 1e-12)
        && v_eas <= fastest * (1.0 + 1e-12))
    {
        return Err(TurnError::OutOfRange(OutOfRange {
            field: "v_tas_mps",
            value: v_tas_mps,
            allowed:
                "an EAS in the polar's speed range at this bank, [1.05·V_stall·√(sec φ), V_NE]",
        }));
    }
    let v = v_tas_mps;
    let radius = v * v / (G0 * bank.tan());
    let s = side.sign();
    let Some(rate) = model.roll_rate_rad_s else {
        let time_s = angle_rad * radius / v;
        return Ok(Turn {
            end_body: Vec2::new(
                s * radius * (1.0 - angle_rad.cos()),
                radius * angle_rad.sin(),
            ),
            time_s,
            height_loss_m: polar.sink_tas_mps(v, n, sigma) * time_s,
            air_path_m: radius * angle_rad,
            v_tas_mps: v,
            radius_m: radius,
            angle_rad,
            side,
            roll: None,
        });
    };
    OutOfRange::positive("roll_rate_rad_s", rate)?;
    let k = G0 / (v * rate);
    let psi_dot_ss = G0 * bank.tan() / v;
    let f1_full = -k * bank.cos().ln();
    let (tau1_s, tau2_s, phi_pk_rad, f1_rad) = if angle_rad >= 2.0 * f1_full {
        (
            bank / rate,
            (angle_rad - 2.0 * f1_full) / psi_dot_ss,
            bank,
            f1_full,
        )
    } else {
        let phi_pk = (-angle_rad / (2.0 * k)).exp().acos();
        (phi_pk / rate, 0.0, phi_pk, 0.5 * angle_rad)
    };
    let schedule = RollSchedule {
        rate_rad_s: rate,
        k,
        tau1_s,
        tau2_s,
        phi_pk_rad,
        psi_dot_ss,
        f1_rad,
        v_tas_mps: v,
    };
    let p1 = schedule.roll_in(phi_pk_rad);
    let (a1, a2) = (f1_rad, f1_rad + psi_dot_ss * tau2_s);
    let steady = Vec2::new(
        radius * (a1.cos() - a2.cos()),
        radius * (a2.sin() - a1.sin()),
    );
    let end_right = p1 + steady + Vec2::new(-p1.x, p1.y).rotate_cw(angle_rad);
    // ∫ Vs dt: two transition phases (dt = dφ/φ̇) and the steady phase.
    let transition_sink: f64 = nodes(&GL16, 0.0, phi_pk_rad)
        .map(|(phi, w)| w * polar.sink_tas_mps(v, 1.0 / phi.cos(), sigma))
        .sum::<f64>()
        / rate;
    let time_s = 2.0 * tau1_s + tau2_s;
    Ok(Turn {
        end_body: Vec2::new(s * end_right.x, end_right.y),
        time_s,
        height_loss_m: 2.0 * transition_sink + tau2_s * polar.sink_tas_mps(v, n, sigma),
        air_path_m: v * time_s,
        v_tas_mps: v,
        radius_m: radius,
        angle_rad,
        side,
        roll: Some(schedule),
    })
}

fn check_bank(bank_rad: f64) -> Result<(), TurnError> {
    if bank_rad.is_finite() && bank_rad > 0.0 && bank_rad <= MAX_BANK_RAD {
        Ok(())
    } else {
        Err(TurnError::OutOfRange(OutOfRange {
            field: "bank_rad",
            value: bank_rad,
            allowed: "in (0°, 75°]",
        }))
    }
}

fn check_sigma(sigma: f64) -> Result<(), TurnError> {
    OutOfRange::positive("sigma", sigma)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::c182;

    fn instant(bank_deg: f64) -> TurnModel {
        TurnModel::instant(bank_deg.to_radians())
    }

    #[test]
    fn side_of_a_signed_turn_round_trips_the_sign() {
        assert_eq!(Side::of_turn(-0.1), Side::Left);
        assert_eq!(Side::of_turn(0.0), Side::Right);
        assert_eq!(Side::of_turn(3.0), Side::Right);
        for side in [Side::Left, Side::Right] {
            assert_eq!(Side::of_turn(side.sign()), side);
        }
    }

    #[test]
    fn spec_section5_table() {
        // (φ, V_φ, Vs_φ, R, Δh per 180°, t per 180°), C182 at sea level.
        let table = [
            (10.0, 46.47, 3.528, 1248.8, 297.9, 84.4),
            (20.0, 47.57, 3.786, 634.0, 158.5, 41.9),
            (30.0, 49.55, 4.279, 433.7, 117.6, 27.5),
            (45.0, 54.84, 5.799, 306.7, 101.9, 17.6),
            (60.0, 65.22, 9.753, 250.4, 117.6, 12.1),
        ];
        let p = c182();
        for (bank, v, vs, r, dh, t) in table {
            let tr = turn(&p, &instant(bank), 1.0, PI, Side::Right).unwrap();
            assert!(
                (tr.v_tas_mps - v).abs() < 0.01,
                "{bank}: V {}",
                tr.v_tas_mps
            );
            assert!((tr.mean_sink_tas_mps() - vs).abs() < 0.001, "{bank}: Vs");
            assert!((tr.radius_m - r).abs() < 0.1, "{bank}: R {}", tr.radius_m);
            assert!(
                (tr.height_loss_m - dh).abs() < 0.1,
                "{bank}: Δh {}",
                tr.height_loss_m
            );
            assert!((tr.time_s - t).abs() < 0.1, "{bank}: t {}", tr.time_s);
        }
    }

    #[test]
    fn height_loss_matches_closed_form() {
        // Δh = 2 a V_io² γ_min /(σ g sin 2φ) (method §5).
        let p = c182();
        let bg = p.best_glide();
        let sigma: f64 = 0.925424;
        for bank in [10.0f64, 30.0, 45.0, 60.0] {
            let a = 2.3;
            let tr = turn(&p, &instant(bank), sigma, a, Side::Left).unwrap();
            let phi = bank.to_radians();
            let exact =
                2.0 * a * bg.v_eas_mps.powi(2) / bg.glide_ratio / (sigma * G0 * (2.0 * phi).sin());
            assert!((tr.height_loss_m - exact).abs() < 1e-9 * exact, "{bank}");
            // R scales with 1/σ.
            let r1 = turn(&p, &instant(bank), 1.0, a, Side::Left)
                .unwrap()
                .radius_m;
            assert!((tr.radius_m - r1 / sigma).abs() < 1e-9 * r1);
        }
    }

    #[test]
    fn end_point_has_no_singularity_at_half_turn() {
        let p = c182();
        let tr = turn(&p, &instant(45.0), 1.0, PI, Side::Right).unwrap();
        let r = tr.radius_m;
        assert!((tr.end_body - Vec2::new(2.0 * r, 0.0)).norm() < 1e-9);
        let left = turn(&p, &instant(45.0), 1.0, PI / 2.0, Side::Left).unwrap();
        assert!((left.end_body - Vec2::new(-r, r)).norm() < 1e-9);
        let full = turn(&p, &instant(45.0), 1.0, TAU, Side::Right).unwrap();
        assert!(full.end_body.norm() < 1e-9);
        // Chord form (s C sin(a/2), C cos(a/2)), C = 2R sin(a/2).
        let a = 2.0;
        let tr = turn(&p, &instant(45.0), 1.0, a, Side::Right).unwrap();
        let c = 2.0 * r * (a / 2.0).sin();
        assert!((tr.end_body - Vec2::new(c * (a / 2.0).sin(), c * (a / 2.0).cos())).norm() < 1e-9);
    }

    #[test]
    fn path_sampling_ends_at_the_end_point() {
        let p = c182();
        let tr = turn(&p, &instant(30.0), 1.0, 1.5 * PI, Side::Left).unwrap();
        assert!((tr.position_body_at(tr.time_s) - tr.end_body).norm() < 1e-9);
        assert_eq!(tr.position_body_at(-1.0), Vec2::ZERO);
        assert!((tr.heading_at(tr.time_s) + 1.5 * PI).abs() < 1e-12);
        assert!((tr.heading_at(0.5 * tr.time_s) + 0.75 * PI).abs() < 1e-12);
    }

    fn rolling(rate_deg_s: f64, bank_deg: f64) -> TurnModel {
        TurnModel {
            bank_rad: bank_deg.to_radians(),
            roll_rate_rad_s: Some(rate_deg_s.to_radians()),
            v_eas_mps: None,
        }
    }

    #[test]
    fn spec_row8_fig4_roll_rate_turn() {
        // method §7 Fig 4: V = 45 m/s, φ̇ = 15°/s, φ_ss = 50°, δ = 120°, σ = 1.
        let p = c182();
        let delta = 120f64.to_radians();
        let tr = turn_at_tas(&p, &rolling(15.0, 50.0), 1.0, 45.0, delta, Side::Right).unwrap();
        let sch = tr.roll.unwrap();
        assert!((sch.k - 0.832413).abs() < 2e-6, "K {}", sch.k);
        assert!((sch.tau1_s - 3.3333).abs() < 1e-3);
        assert!((sch.f1_rad.to_degrees() - 21.078).abs() < 1e-3);
        assert!((sch.psi_dot_ss.to_degrees() - 14.8805).abs() < 1e-3);
        assert!((sch.tau2_s - 5.2313).abs() < 1e-3);
        assert!((tr.time_s - 11.898).abs() < 1e-3, "T {}", tr.time_s);
        assert!(
            (tr.air_path_m - 535.4).abs() < 535.4e-3,
            "path {}",
            tr.air_path_m
        );
        let p1 = sch.roll_in(sch.phi_pk_rad);
        assert!((p1 - Vec2::new(17.110, 148.158)).norm() < 1e-3, "{p1:?}");
        assert!(
            (tr.end_body - Vec2::new(342.52, 197.75)).norm() < 0.01,
            "{:?}",
            tr.end_body
        );
        // Instant-bank comparison at the same speed.
        let inst = turn_at_tas(&p, &instant(50.0), 1.0, 45.0, delta, Side::Right).unwrap();
        assert!((inst.radius_m - 173.27).abs() < 0.01);
        assert!((inst.time_s - 8.064).abs() < 1e-3);
        assert!((inst.air_path_m - 362.9).abs() < 362.9e-3);
        assert!((inst.end_body - Vec2::new(259.90, 150.05)).norm() < 0.01);
        // Once both fly 120°, the roll-rate end point is 82.6 m farther outside the turn (along
        // the outward normal of the final heading, r̂(120°) in the start frame).
        let outward = (tr.end_body - inst.end_body).dot(Vec2::right_of(delta) * -1.0);
        assert!((outward.abs() - 82.6).abs() < 0.1, "outward {outward}");
    }

    #[test]
    fn fig4_height_loss_exact_and_eq48() {
        let p = c182();
        let (a, b) = p.coefficients().unwrap();
        let delta = 120f64.to_radians();
        let phi_ss = 50f64.to_radians();
        let rate = 15f64.to_radians();
        let tr = turn_at_tas(&p, &rolling(15.0, 50.0), 1.0, 45.0, delta, Side::Left).unwrap();
        let sch = tr.roll.unwrap();
        let v: f64 = 45.0;
        // Closed form of method §7 (σ = 1, parabolic polar).
        let exact = a * v.powi(3) * tr.time_s
            + (b / v) * (2.0 * sch.phi_pk_rad.tan() / rate + sch.tau2_s / phi_ss.cos().powi(2));
        assert!(
            (tr.height_loss_m - exact).abs() < 1e-9,
            "{} vs {exact}",
            tr.height_loss_m
        );
        assert!((tr.height_loss_m - 57.52).abs() < 0.01);
        // method §7, eq 48 (sink at full bank throughout): 69.94 with Vs(45, n_ss), 79.61
        // literally.
        let n_ss = 1.0 / phi_ss.cos();
        assert!((tr.time_s * p.sink_eas_mps(45.0, n_ss) - 69.94).abs() < 0.01);
        let literal = tr.time_s * p.best_glide().sink_eas_mps * n_ss.powf(1.5);
        assert!((literal - 79.61).abs() < 0.01);
    }

    #[test]
    fn spec_fig5_short_turn() {
        let p = c182();
        let tr = turn_at_tas(
            &p,
            &rolling(5.0, 50.0),
            1.0,
            45.0,
            20f64.to_radians(),
            Side::Right,
        )
        .unwrap();
        let sch = tr.roll.unwrap();
        assert_eq!(sch.tau2_s, 0.0);
        assert!((sch.tau1_s - 4.2345).abs() < 1e-3, "τ1 {}", sch.tau1_s);
        assert!((sch.phi_pk_rad.to_degrees() - 21.173).abs() < 1e-3);
        assert!((tr.time_s - 8.469).abs() < 1e-3);
        assert!((tr.heading_at(tr.time_s) - 20f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn roll_rate_path_is_continuous_and_consistent() {
        let p = c182();
        for (delta, side) in [(2.0, Side::Right), (0.3, Side::Left), (TAU, Side::Left)] {
            let tr = turn(&p, &rolling(10.0, 45.0), 0.9, delta, side).unwrap();
            assert!((tr.heading_at(tr.time_s) - side.sign() * delta).abs() < 1e-12);
            assert!((tr.position_body_at(tr.time_s) - tr.end_body).norm() < 1e-6);
            assert_eq!(tr.position_body_at(0.0), Vec2::ZERO);
            // Finite differences of the position follow the heading at speed V.
            let n = 400;
            let dt = tr.time_s / f64::from(n);
            let mut length = 0.0;
            for i in 0..n {
                let (t0, t1) = (f64::from(i) * dt, f64::from(i + 1) * dt);
                let step = tr.position_body_at(t1) - tr.position_body_at(t0);
                length += step.norm();
                let dir = Vec2::heading(tr.heading_at(0.5 * (t0 + t1)));
                assert!(
                    (step * (1.0 / dt) - dir * tr.v_tas_mps).norm() < 1e-2 * tr.v_tas_mps,
                    "{delta} at {t0}"
                );
            }
            assert!((length - tr.air_path_m).abs() < 1e-3 * tr.air_path_m);
        }
        // A zero-angle roll-rate turn is empty.
        let zero = turn(&p, &rolling(10.0, 45.0), 1.0, 0.0, Side::Right).unwrap();
        assert_eq!((zero.time_s, zero.height_loss_m), (0.0, 0.0));
        assert!(zero.end_body.norm() < 1e-12);
    }

    #[test]
    fn fast_roll_tends_to_instant_bank() {
        let p = c182();
        let inst = turn(&p, &instant(45.0), 1.0, 2.5, Side::Right).unwrap();
        let fast = turn(&p, &rolling(1e5, 45.0), 1.0, 2.5, Side::Right).unwrap();
        assert!((fast.end_body - inst.end_body).norm() < 0.01);
        // The roll costs ≈ τ1 = φ_ss/φ̇ of extra time at turn sink: 0.45 ms here.
        assert!((fast.height_loss_m - inst.height_loss_m).abs() < 0.01);
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let p = c182();
        let cases = [
            (0.0, 1.0, 1.0, "bank_rad"),
            (76.0, 1.0, 1.0, "bank_rad"),
            (f64::NAN, 1.0, 1.0, "bank_rad"),
            (45.0, -0.1, 1.0, "angle_rad"),
            (45.0, 7.0, 1.0, "angle_rad"),
            (45.0, f64::INFINITY, 1.0, "angle_rad"),
            (45.0, 1.0, f64::NAN, "sigma"),
            (45.0, 1.0, -1.0, "sigma"),
        ];
        for (bank, angle, sigma, field) in cases {
            match turn(&p, &instant(bank), sigma, angle, Side::Right) {
                Err(TurnError::OutOfRange(OutOfRange { field: f, .. })) => {
                    assert_eq!(f, field, "{bank} {angle}")
                }
                other => panic!("{field}: {other:?}"),
            }
        }
        let err = turn(&p, &rolling(0.0, 45.0), 1.0, 1.0, Side::Right).unwrap_err();
        assert!(err.to_string().starts_with("roll_rate_rad_s"), "{err}");
        let err = turn_at_tas(&p, &instant(45.0), 1.0, 20.0, 1.0, Side::Right).unwrap_err();
        assert!(err.to_string().starts_with("v_tas_mps"), "{err}");
        let err = turn(&p, &instant(80.0), 1.0, 1.0, Side::Right).unwrap_err();
        assert!(err.to_string().contains("(0°, 75°]"), "{err}");
        assert!(turn(&p, &instant(75.0), 1.0, 1.0, Side::Right).is_ok());
    }
}
