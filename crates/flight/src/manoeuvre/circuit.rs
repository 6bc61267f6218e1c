//! The "high key / low key" descent circuit flown to land on a site (method §10).
//!
//! The circuit is built in the runway ("unrotated") frame: origin at the initial aiming point
//! (IAP), landing direction −y, final approach along +y, +x to the *left* of the landing
//! direction. The anticlockwise circuit lies at +x; the clockwise one is its mirror (x → −x).
//! [`to_world`] rotates a runway-frame point into the world frame (method §10, eq 60) and
//! [`select_join`] picks the circuit point to fly to from the aircraft's relative bearing
//! (Table 1, corrected).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::aero::polar::Polar;
use crate::aero::turn_sink::MAX_BANK_RAD;
use crate::manoeuvre::speeds::{Speeds, SpeedsError};
use crate::numeric::units::G0;
use crate::Vec2;

/// Height of the final join point DH2 above the site: 500 ft (m).
pub const FINAL_JOIN_HEIGHT_M: f64 = 152.4;
/// Height of the base join point EB1 above the site: 1000 ft (m).
pub const BASE_JOIN_HEIGHT_M: f64 = 304.8;
/// Height of the downwind join point DW above the site: 2000 ft (m).
pub const DOWNWIND_JOIN_HEIGHT_M: f64 = 609.6;
/// Largest 90° turn height loss for which the base leg has non-negative length:
/// `L_b = G (152.4 − 2 Δh90) ≥ 0` (m).
const MAX_DH90_M: f64 = FINAL_JOIN_HEIGHT_M / 2.0;

/// Which way round the circuit is flown, seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CircuitDirection {
    /// Right-hand circuit: all turns to the right; points mirrored to −x of the runway frame.
    Clockwise,
    /// Left-hand circuit: all turns to the left; points at +x of the runway frame.
    Anticlockwise,
}

impl CircuitDirection {
    /// The x mirror factor of the runway frame: +1 anticlockwise, −1 clockwise (method §10 table).
    pub fn mirror(self) -> f64 {
        match self {
            CircuitDirection::Anticlockwise => 1.0,
            CircuitDirection::Clockwise => -1.0,
        }
    }

    /// Lower-case name for reports and the CLI/API output: `clockwise`, `anticlockwise`.
    pub fn name(self) -> &'static str {
        match self {
            CircuitDirection::Clockwise => "clockwise",
            CircuitDirection::Anticlockwise => "anticlockwise",
        }
    }
}

/// The leg of the circuit the aircraft joins (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JoinLeg {
    /// Join at DH2, 500 ft, on the extended centreline.
    Final,
    /// Join at EB1, 1000 ft, the start of the base turn.
    Base,
    /// Join at DW, 2000 ft, the start of the downwind leg.
    Downwind,
}

/// The five key points of a circuit, in flying order (method §10 table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyPoint {
    /// DW: downwind join, 2000 ft.
    Downwind,
    /// EB1: base join / start of the 90° turn onto base, 1000 ft.
    BaseJoin,
    /// EB2: end of the turn onto base, start of the straight base leg.
    BaseLeg,
    /// DH1: end of the base leg, start of the 90° turn onto final.
    FinalTurn,
    /// DH2: final join, 500 ft, then a straight glide to the IAP.
    FinalJoin,
}

impl KeyPoint {
    /// All key points in flying order.
    pub const ALL: [KeyPoint; 5] = [
        KeyPoint::Downwind,
        KeyPoint::BaseJoin,
        KeyPoint::BaseLeg,
        KeyPoint::FinalTurn,
        KeyPoint::FinalJoin,
    ];

    /// The paper's short name (`DW`, `EB1`, `EB2`, `DH1`, `DH2`).
    pub fn name(self) -> &'static str {
        match self {
            KeyPoint::Downwind => "DW",
            KeyPoint::BaseJoin => "EB1",
            KeyPoint::BaseLeg => "EB2",
            KeyPoint::FinalTurn => "DH1",
            KeyPoint::FinalJoin => "DH2",
        }
    }
}

impl JoinLeg {
    /// Lower-case name for reports and the CLI/API output: `final`, `base`, `downwind`.
    pub fn name(self) -> &'static str {
        match self {
            JoinLeg::Final => "final",
            JoinLeg::Base => "base",
            JoinLeg::Downwind => "downwind",
        }
    }

    /// The key point at which this leg is joined (method §10 table).
    pub fn key_point(self) -> KeyPoint {
        match self {
            JoinLeg::Final => KeyPoint::FinalJoin,
            JoinLeg::Base => KeyPoint::BaseJoin,
            JoinLeg::Downwind => KeyPoint::Downwind,
        }
    }
}

/// Why a circuit cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CircuitError {
    /// The circuit bank gives a 90° turn losing more than 76.2 m, so the base leg would be
    /// negative (method §10 validity: `L_b ≥ 0`).
    #[error(
        "circuit bank {bank_deg:.1}° is outside the valid range {min_deg:.1}°–{max_deg:.1}° for this aircraft",
        bank_deg = bank_rad.to_degrees(),
        min_deg = min_rad.to_degrees(),
        max_deg = max_rad.to_degrees()
    )]
    BankOutOfRange {
        /// The requested circuit bank (rad).
        bank_rad: f64,
        /// The smallest valid bank (rad).
        min_rad: f64,
        /// The largest valid bank (rad).
        max_rad: f64,
    },
    /// No bank at all keeps the base leg non-negative (a very poor glider).
    #[error("no circuit bank gives a non-negative base leg for this aircraft (90° turn loses more than 76.2 m at every bank)")]
    NoValidBank,
    /// At the configured airspeeds a 90° circuit turn loses more than 76.2 m, so the base leg
    /// would be negative (method §14.16, eq 92).
    #[error(
        "at {turn_eas_mps:.1} m/s EAS and {bank_deg:.1}° bank a 90° circuit turn loses {dh90_m:.1} m, more than the 76.2 m that leave a base leg",
        bank_deg = bank_rad.to_degrees()
    )]
    TurnTooCostly {
        /// The circuit's turn airspeed (m/s EAS).
        turn_eas_mps: f64,
        /// The circuit bank (rad).
        bank_rad: f64,
        /// The 90° turn's height loss (m).
        dh90_m: f64,
    },
    /// A configured airspeed cannot be flown at the circuit bank (method §14.16).
    #[error(transparent)]
    Speed(#[from] SpeedsError),
    /// An input was not finite or out of its physical range.
    #[error("circuit input {name} = {value} must be finite and positive")]
    BadInput {
        /// The input's name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// The valid circuit bank range `[φ_min, φ_max]` (rad) from `sin 2φ ≥ π V_io² γ_min / (σ g 76.2)`
/// (method §10 validity), for best-glide EAS `v_io_eas_mps`, best glide ratio `glide_ratio` (G
/// = 1/γ_min) and density ratio `sigma`. C182 at σ = 1: 21.0°–69.0°.
pub fn bank_range(
    v_io_eas_mps: f64,
    glide_ratio: f64,
    sigma: f64,
) -> Result<(f64, f64), CircuitError> {
    positive("v_io_eas_mps", v_io_eas_mps)?;
    positive("glide_ratio", glide_ratio)?;
    positive("sigma", sigma)?;
    let k = PI * v_io_eas_mps * v_io_eas_mps / (glide_ratio * sigma * G0 * MAX_DH90_M);
    if k > 1.0 {
        return Err(CircuitError::NoValidBank);
    }
    let min = k.asin() / 2.0;
    Ok((min, FRAC_PI_2 - min))
}

fn positive(name: &'static str, value: f64) -> Result<(), CircuitError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CircuitError::BadInput { name, value })
    }
}

/// The valid circuit bank range `[φ_min, φ_max]` (rad) at the configured `speeds`: with none,
/// [`bank_range`] at best glide; else the banks at which [`Circuit::flown`] leaves a base leg and
/// the turn speed lies in the polar's range (method §14.16, eq 92), found on a 0.5° scan and
/// bisected to 1e-9 rad at both ends. The scan keeps the first run of valid banks.
pub fn flown_bank_range(
    polar: &Polar,
    speeds: &Speeds,
    sigma: f64,
) -> Result<(f64, f64), CircuitError> {
    if *speeds == Speeds::default() {
        let best = polar.best_glide();
        return bank_range(best.v_eas_mps, best.glide_ratio, sigma);
    }
    positive("sigma", sigma)?;
    let valid = |b: f64| Circuit::flown(polar, speeds, sigma, b).is_ok();
    let step = 0.5f64.to_radians();
    let count = (MAX_BANK_RAD / step).round() as usize;
    let bank = |k: usize| (k as f64 * step).min(MAX_BANK_RAD);
    let first = (1..=count)
        .find(|&k| valid(bank(k)))
        .ok_or(CircuitError::NoValidBank)?;
    let last = (first..=count)
        .take_while(|&k| valid(bank(k)))
        .last()
        .unwrap_or(first);
    let edge = |mut ok: f64, mut bad: f64| {
        while (ok - bad).abs() > 1e-9 {
            let mid = 0.5 * (ok + bad);
            if valid(mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        ok
    };
    let lo = edge(bank(first), bank(first - 1));
    let hi = if last == count {
        MAX_BANK_RAD
    } else {
        edge(bank(last), bank(last + 1))
    };
    Ok((lo, hi))
}

/// A circuit's shape: turn radius, 90° turn height loss and glide ratio, and the derived
/// `Y2 = 152.4 G` and base leg `L_b = G (152.4 − 2 Δh90)` (method §10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circuit {
    radius_m: f64,
    dh90_m: f64,
    glide_ratio: f64,
    y2_m: f64,
    base_leg_m: f64,
}

impl Circuit {
    /// A circuit from turn radius `radius_m` (TAS, method §5), 90° turn height loss `dh90_m` and
    /// glide ratio `glide_ratio` (distance per height). Fails if the base leg would be negative.
    pub fn new(radius_m: f64, dh90_m: f64, glide_ratio: f64) -> Result<Self, CircuitError> {
        positive("radius_m", radius_m)?;
        positive("dh90_m", dh90_m)?;
        positive("glide_ratio", glide_ratio)?;
        // A relative slack of 1e-12 accepts the range limits of [`bank_range`] themselves.
        if dh90_m > MAX_DH90_M * (1.0 + 1e-12) {
            return Err(CircuitError::NoValidBank);
        }
        Ok(Circuit {
            radius_m,
            dh90_m,
            glide_ratio,
            y2_m: FINAL_JOIN_HEIGHT_M * glide_ratio,
            base_leg_m: (glide_ratio * (FINAL_JOIN_HEIGHT_M - 2.0 * dh90_m)).max(0.0),
        })
    }

    /// The circuit flown at bank `bank_rad` with the paper's constant-C_L turn (method §5):
    /// `R = V_io² / (σ g sin φ)`, `Δh90 = (π/2) R γ_min sec φ`. `sigma` is taken at
    /// z_site + 300 m for the corrected model and is 1 for the paper's. Checks the bank against
    /// [`bank_range`].
    pub fn at_bank(
        v_io_eas_mps: f64,
        glide_ratio: f64,
        sigma: f64,
        bank_rad: f64,
    ) -> Result<Self, CircuitError> {
        let (min_rad, max_rad) = bank_range(v_io_eas_mps, glide_ratio, sigma)?;
        if !(bank_rad.is_finite() && bank_rad >= min_rad - 1e-12 && bank_rad <= max_rad + 1e-12) {
            return Err(CircuitError::BankOutOfRange {
                bank_rad,
                min_rad,
                max_rad,
            });
        }
        let radius_m = v_io_eas_mps * v_io_eas_mps / (sigma * G0 * bank_rad.sin());
        let dh90_m = FRAC_PI_2 * radius_m / (glide_ratio * bank_rad.cos());
        Circuit::new(radius_m, dh90_m, glide_ratio)
    }

    /// The circuit flown at the configured `speeds` (method §14.16, eq 92): with none set, the
    /// paper's [`Circuit::at_bank`] at best glide; else [`Circuit::at_speeds`] at the airspeeds
    /// of [`Speeds::circuit_eas_mps`] — the glide speed (else V_io) on the straight legs and the
    /// turn speed at the circuit bank (else the glide speed's constant-lift V·√(sec φ)).
    pub fn flown(
        polar: &Polar,
        speeds: &Speeds,
        sigma: f64,
        bank_rad: f64,
    ) -> Result<Self, CircuitError> {
        if *speeds == Speeds::default() {
            let best = polar.best_glide();
            return Circuit::at_bank(best.v_eas_mps, best.glide_ratio, sigma, bank_rad);
        }
        let (glide_eas_mps, turn_eas_mps) = speeds.circuit_eas_mps(polar, bank_rad);
        Circuit::at_speeds(polar, glide_eas_mps, turn_eas_mps, sigma, bank_rad)
    }

    /// The circuit with straight legs at `glide_eas_mps` and turns at `turn_eas_mps` (both EAS)
    /// at bank `bank_rad` in air of density ratio `sigma` (method §14.16, eq 92): G = V_g/Vs(V_g),
    /// R = V_T²/(g tan φ) with V_T = V_t/√σ, Δh90 = (π/2) R Vs_T(V_T, sec φ)/V_T (the polar's turn
    /// sink, its fitted correction included). Both speeds are checked against the polar's range
    /// (the turn's at sec φ); a 90° turn losing more than 76.2 m is [`CircuitError::TurnTooCostly`].
    pub fn at_speeds(
        polar: &Polar,
        glide_eas_mps: f64,
        turn_eas_mps: f64,
        sigma: f64,
        bank_rad: f64,
    ) -> Result<Self, CircuitError> {
        positive("sigma", sigma)?;
        if !(bank_rad.is_finite() && bank_rad > 0.0 && bank_rad <= MAX_BANK_RAD) {
            return Err(CircuitError::BadInput {
                name: "bank_rad",
                value: bank_rad,
            });
        }
        let speeds = Speeds {
            glide_eas_mps: Some(glide_eas_mps),
            turn_eas_mps: Some(turn_eas_mps),
        };
        speeds.check_glide(polar)?;
        speeds.check_turn(polar, bank_rad)?;
        let n = 1.0 / bank_rad.cos();
        let v_tas_mps = turn_eas_mps / sigma.sqrt();
        let radius_m = v_tas_mps * v_tas_mps / (G0 * bank_rad.tan());
        let dh90_m = FRAC_PI_2 * radius_m * polar.sink_tas_mps(v_tas_mps, n, sigma) / v_tas_mps;
        if dh90_m > MAX_DH90_M * (1.0 + 1e-12) {
            return Err(CircuitError::TurnTooCostly {
                turn_eas_mps,
                bank_rad,
                dh90_m,
            });
        }
        let glide_ratio = glide_eas_mps / polar.sink_eas_mps(glide_eas_mps, 1.0);
        Circuit::new(radius_m, dh90_m, glide_ratio)
    }

    /// Turn radius R (m) at the circuit bank (method §5, §10).
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Height lost in each 90° turn, Δh90 = (π/2) R γ_min sec φ_c (m, method §10).
    pub fn dh90_m(&self) -> f64 {
        self.dh90_m
    }

    /// Glide ratio G used for the straight legs (method §0, §10).
    pub fn glide_ratio(&self) -> f64 {
        self.glide_ratio
    }

    /// `Y2 = 152.4 G`: the final leg length, and half the downwind leg (m, method §10).
    pub fn final_leg_m(&self) -> f64 {
        self.y2_m
    }

    /// Base leg length `L_b = G (152.4 − 2 Δh90)` (m, method §10).
    pub fn base_leg_m(&self) -> f64 {
        self.base_leg_m
    }

    /// A key point in the runway frame (m) and its height above the site (m), method §10 table.
    pub fn point(&self, key: KeyPoint, direction: CircuitDirection) -> (Vec2, f64) {
        let (r, lb, y2, dh) = (self.radius_m, self.base_leg_m, self.y2_m, self.dh90_m);
        let (x, y, h) = match key {
            KeyPoint::Downwind => (2.0 * r + lb, -y2, DOWNWIND_JOIN_HEIGHT_M),
            KeyPoint::BaseJoin => (2.0 * r + lb, y2, BASE_JOIN_HEIGHT_M),
            KeyPoint::BaseLeg => (r + lb, y2 + r, BASE_JOIN_HEIGHT_M - dh),
            KeyPoint::FinalTurn => (r, y2 + r, FINAL_JOIN_HEIGHT_M + dh),
            KeyPoint::FinalJoin => (0.0, y2, FINAL_JOIN_HEIGHT_M),
        };
        (Vec2::new(direction.mirror() * x, y), h)
    }
}

/// A runway-frame point `p_unrot` in the world: `p_IAP + rot(p_unrot, Ψ_L − π)` (method §10, eq 60,
/// corrected: a clockwise rotation by the landing heading minus 180°, plus the translation).
pub fn to_world(iap: Vec2, landing_heading_rad: f64, p_unrot: Vec2) -> Vec2 {
    iap + p_unrot.rotate_cw(landing_heading_rad - PI)
}

/// The aircraft's relative bearing β_rel in [0, 2π): the bearing from the IAP to the aircraft,
/// measured clockwise from the approach side of the extended centreline (Ψ_L + 180°), method §10.
pub fn relative_bearing(iap: Vec2, landing_heading_rad: f64, aircraft: Vec2) -> f64 {
    ((aircraft - iap).bearing() - landing_heading_rad - PI).rem_euclid(TAU)
}

/// The circuit direction and leg to join for relative bearing `rel_bearing_rad` (method §10
/// Table 1, corrected so that the clockwise rows mirror the anticlockwise ones):
/// [330°, 30°) final, [30°, 120°) anticlockwise base, [120°, 180°) anticlockwise downwind,
/// [180°, 240°) clockwise downwind, [240°, 330°) clockwise base. Final is flown as the
/// circuit whose side the aircraft is on.
pub fn select_join(rel_bearing_rad: f64) -> (CircuitDirection, JoinLeg) {
    let b = rel_bearing_rad.rem_euclid(TAU).to_degrees();
    if b < 30.0 {
        (CircuitDirection::Anticlockwise, JoinLeg::Final)
    } else if b < 120.0 {
        (CircuitDirection::Anticlockwise, JoinLeg::Base)
    } else if b < 180.0 {
        (CircuitDirection::Anticlockwise, JoinLeg::Downwind)
    } else if b < 240.0 {
        (CircuitDirection::Clockwise, JoinLeg::Downwind)
    } else if b < 330.0 {
        (CircuitDirection::Clockwise, JoinLeg::Base)
    } else {
        (CircuitDirection::Clockwise, JoinLeg::Final)
    }
}

/// The join chosen for one landing direction of a site: which circuit, which leg, where (world
/// metres) and at what height above the site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Join {
    /// Circuit direction.
    pub direction: CircuitDirection,
    /// Joined leg.
    pub leg: JoinLeg,
    /// Join point, world east/north metres.
    pub point: Vec2,
    /// Join height above the site elevation (m).
    pub height_m: f64,
}

impl Circuit {
    /// The join for an aircraft at `aircraft` landing at `iap` on heading `landing_heading_rad`
    /// (method §10: Table 1 selection, method §10 eq 60 world point).
    pub fn join(&self, iap: Vec2, landing_heading_rad: f64, aircraft: Vec2) -> Join {
        let (direction, leg) = select_join(relative_bearing(iap, landing_heading_rad, aircraft));
        let (p, height_m) = self.point(leg.key_point(), direction);
        Join {
            direction,
            leg,
            point: to_world(iap, landing_heading_rad, p),
            height_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// C182 best glide (method §3): V_io (EAS) and G_max.
    const V_IO: f64 = 46.1150;
    const G: f64 = 13.3731;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// The paper's C182 polar coefficients (method §2, Table 2): Vs_E = A V³ + B n²/V.
    const A: f64 = 1.758145e-5;
    const B: f64 = 79.5104;

    fn sink_eas(v: f64, n: f64) -> f64 {
        A * v.powi(3) + B * n * n / v
    }

    #[test]
    fn a_circuit_at_set_speeds_loses_the_closed_form_heights() {
        // Glide 52 m/s, turn 58 m/s EAS at 45° bank, σ = 0.9 (method §14.16, eq 92): a straight
        // leg of d metres at V loses d·Vs(V)/V, a 180° turn π r Vs_T/V_T, r = V_T²/(g tan φ).
        let polar = crate::test_support::c182();
        let (vg, vt, sigma, phi) = (52.0, 58.0, 0.9, 45f64.to_radians());
        let c = Circuit::at_speeds(&polar, vg, vt, sigma, phi).unwrap();
        let final_loss = c.final_leg_m() * sink_eas(vg, 1.0) / vg;
        assert!(
            (final_loss - FINAL_JOIN_HEIGHT_M).abs() < 1e-4,
            "{final_loss}"
        );
        let v_tas = vt / sigma.sqrt();
        let r = v_tas * v_tas / (9.80665 * phi.tan());
        assert!((c.radius_m() - r).abs() < 1e-9 * r, "{}", c.radius_m());
        let sink_tas = sink_eas(vt, 1.0 / phi.cos()) / sigma.sqrt();
        let loss_180 = PI * r * sink_tas / v_tas;
        assert!(
            (2.0 * c.dh90_m() - loss_180).abs() < 1e-5,
            "{} vs {loss_180}",
            2.0 * c.dh90_m()
        );
        // The heights still close: EB1 → DH2 loses 2 Δh90 + L_b/G = 152.4 m.
        let base_loss = c.base_leg_m() * sink_eas(vg, 1.0) / vg;
        assert!((2.0 * c.dh90_m() + base_loss - FINAL_JOIN_HEIGHT_M).abs() < 1e-4);
    }

    #[test]
    fn a_circuit_at_set_speeds_turns_as_the_turn_model_does() {
        // The same 180° turn flown by the turn model at the same TAS loses 2 Δh90 (method §5).
        use crate::manoeuvre::turn::{turn_at_tas, Side, TurnModel};
        let polar = crate::test_support::c182();
        let (vt, sigma, phi) = (58.0, 0.8, 45f64.to_radians());
        let c = Circuit::at_speeds(&polar, 50.0, vt, sigma, phi).unwrap();
        let t = turn_at_tas(
            &polar,
            &TurnModel::instant(phi),
            sigma,
            vt / sigma.sqrt(),
            PI,
            Side::Left,
        )
        .unwrap();
        assert!((t.height_loss_m - 2.0 * c.dh90_m()).abs() < 1e-9, "{t:?}");
        assert!((t.radius_m - c.radius_m()).abs() < 1e-9);
    }

    #[test]
    fn the_circuit_at_best_glide_speeds_is_the_papers() {
        let polar = crate::test_support::c182();
        let best = polar.best_glide();
        let phi = 45f64.to_radians();
        let paper = Circuit::at_bank(best.v_eas_mps, best.glide_ratio, 0.95, phi).unwrap();
        assert_eq!(
            Circuit::flown(&polar, &Speeds::default(), 0.95, phi),
            Ok(paper)
        );
        // V_io set explicitly turns at V_io √(sec φ): the constant-C_L turn (method §10, eq 78).
        let at_vio = Speeds {
            glide_eas_mps: Some(best.v_eas_mps),
            turn_eas_mps: None,
        };
        let c = Circuit::flown(&polar, &at_vio, 0.95, phi).unwrap();
        for (a, b) in [
            (c.radius_m(), paper.radius_m()),
            (c.dh90_m(), paper.dh90_m()),
            (c.final_leg_m(), paper.final_leg_m()),
            (c.base_leg_m(), paper.base_leg_m()),
        ] {
            assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
        }
        let (lo, hi) = flown_bank_range(&polar, &at_vio, 0.95).unwrap();
        let (plo, phi_hi) = bank_range(best.v_eas_mps, best.glide_ratio, 0.95).unwrap();
        assert!(
            (lo - plo).abs() < 1e-8 && (hi - phi_hi).abs() < 1e-8,
            "{lo} {hi}"
        );
    }

    #[test]
    fn a_faster_glide_shortens_the_final_leg_and_a_fixed_turn_speed_bounds_the_bank() {
        let polar = crate::test_support::c182();
        let fast = Speeds {
            glide_eas_mps: Some(52.0),
            turn_eas_mps: None,
        };
        let c = Circuit::flown(&polar, &fast, 1.0, 45f64.to_radians()).unwrap();
        let g = 52.0 / sink_eas(52.0, 1.0);
        assert!((c.final_leg_m() - FINAL_JOIN_HEIGHT_M * g).abs() < 1e-3);
        assert!(c.final_leg_m() < FINAL_JOIN_HEIGHT_M * G);
        // A turn at 40 m/s: the stall floor 1.05·28.81·√(sec φ) = 40 at cos φ = (30.25/40)²,
        // φ = 55.1°, caps the range; the Δh90 = 76.2 m edge sets its floor.
        let slow_turn = Speeds {
            glide_eas_mps: None,
            turn_eas_mps: Some(40.0),
        };
        let (lo, hi) = flown_bank_range(&polar, &slow_turn, 1.0).unwrap();
        let stall_bank = ((1.05f64 * 28.81 / 40.0).powi(2)).acos();
        assert!(
            (hi - stall_bank).abs() < 1e-8,
            "{} vs {}",
            hi.to_degrees(),
            stall_bank.to_degrees()
        );
        let edge = Circuit::at_speeds(&polar, 46.115, 40.0, 1.0, lo + 1e-7).unwrap();
        assert!((edge.dh90_m() - 76.2).abs() < 1e-3, "{}", edge.dh90_m());
        let e = Circuit::flown(&polar, &slow_turn, 1.0, 60f64.to_radians()).unwrap_err();
        assert!(
            matches!(e, CircuitError::Speed(SpeedsError::Turn { .. })),
            "{e}"
        );
        let steep = Circuit::flown(&polar, &slow_turn, 1.0, lo - 1e-3).unwrap_err();
        assert!(
            steep.to_string().starts_with("at 40.0 m/s EAS and ")
                && steep
                    .to_string()
                    .ends_with("more than the 76.2 m that leave a base leg"),
            "{steep}"
        );
    }

    #[test]
    fn c182_bank_range_is_21_to_69_degrees() {
        let (lo, hi) = bank_range(V_IO, G, 1.0).unwrap();
        assert!(close(lo.to_degrees(), 21.0, 0.05), "{}", lo.to_degrees());
        assert!(close(hi.to_degrees(), 69.0, 0.05), "{}", hi.to_degrees());
    }

    #[test]
    fn c182_circuit_at_45_degrees_matches_spec_table() {
        let c = Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap();
        assert!(close(c.radius_m(), 306.7, 0.1), "{}", c.radius_m());
        assert!(close(c.dh90_m(), 50.94, 0.01), "{}", c.dh90_m());
        assert!(close(c.base_leg_m(), 675.5, 0.1), "{}", c.base_leg_m());
        assert!(close(c.final_leg_m(), 2038.1, 0.1));
        let expect = [
            (KeyPoint::BaseJoin, 1288.9, 2038.1),
            (KeyPoint::Downwind, 1288.9, -2038.1),
            (KeyPoint::FinalTurn, 306.7, 2344.7),
            (KeyPoint::BaseLeg, 982.2, 2344.7),
            (KeyPoint::FinalJoin, 0.0, 2038.1),
        ];
        for (k, x, y) in expect {
            for d in [CircuitDirection::Anticlockwise, CircuitDirection::Clockwise] {
                let (p, _) = c.point(k, d);
                assert!(
                    close(p.x, d.mirror() * x, 0.15),
                    "{} {:?} {p:?}",
                    k.name(),
                    d
                );
                assert!(close(p.y, y, 0.15), "{} {:?} {p:?}", k.name(), d);
            }
        }
    }

    #[test]
    fn c182_circuit_at_30_degrees_matches_spec_table() {
        let c = Circuit::at_bank(V_IO, G, 1.0, 30f64.to_radians()).unwrap();
        assert!(close(c.radius_m(), 433.7, 0.1));
        assert!(close(c.dh90_m(), 58.82, 0.01), "{}", c.dh90_m());
        assert!(close(c.base_leg_m(), 464.7, 0.1), "{}", c.base_leg_m());
        let (p, _) = c.point(KeyPoint::BaseJoin, CircuitDirection::Clockwise);
        assert!(
            close(p.x, -1332.2, 0.15) && close(p.y, 2038.1, 0.15),
            "{p:?}"
        );
    }

    #[test]
    fn heights_close_along_the_legs() {
        // EB1 → DH2 loses 2 Δh90 + L_b / G = 152.4 m; DW → EB1 loses 2 Y2 / G = 304.8 m.
        let c = Circuit::at_bank(V_IO, G, 1.0, 40f64.to_radians()).unwrap();
        let h = |k| c.point(k, CircuitDirection::Anticlockwise).1;
        assert!(close(
            h(KeyPoint::BaseJoin) - h(KeyPoint::BaseLeg),
            c.dh90_m(),
            1e-9
        ));
        let base_loss = h(KeyPoint::BaseLeg) - h(KeyPoint::FinalTurn);
        assert!(close(base_loss, c.base_leg_m() / G, 1e-9));
        assert!(close(
            h(KeyPoint::FinalTurn) - h(KeyPoint::FinalJoin),
            c.dh90_m(),
            1e-9
        ));
        let dw_loss = h(KeyPoint::Downwind) - h(KeyPoint::BaseJoin);
        assert!(close(dw_loss, 2.0 * c.final_leg_m() / G, 1e-9));
        assert!(close(h(KeyPoint::FinalJoin), c.final_leg_m() / G, 1e-9));
    }

    #[test]
    fn base_leg_is_straight_and_turns_are_quarter_circles() {
        let c = Circuit::at_bank(V_IO, G, 1.0, 50f64.to_radians()).unwrap();
        let p = |k| c.point(k, CircuitDirection::Clockwise).0;
        let (eb1, eb2, dh1, dh2) = (
            p(KeyPoint::BaseJoin),
            p(KeyPoint::BaseLeg),
            p(KeyPoint::FinalTurn),
            p(KeyPoint::FinalJoin),
        );
        assert!(close(eb2.y, dh1.y, 1e-9));
        assert!(close((dh1 - eb2).norm(), c.base_leg_m(), 1e-9));
        // 90° arcs of radius R: chord R√2.
        let chord = c.radius_m() * 2f64.sqrt();
        assert!(close((eb2 - eb1).norm(), chord, 1e-9));
        assert!(close((dh2 - dh1).norm(), chord, 1e-9));
    }

    #[test]
    fn bank_outside_range_is_an_error_naming_the_range() {
        let e = Circuit::at_bank(V_IO, G, 1.0, 15f64.to_radians()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "circuit bank 15.0° is outside the valid range 21.0°–69.0° for this aircraft"
        );
        assert!(Circuit::at_bank(V_IO, G, 1.0, 70f64.to_radians()).is_err());
        assert!(Circuit::at_bank(V_IO, G, 1.0, f64::NAN).is_err());
        assert_eq!(bank_range(V_IO, 3.0, 1.0), Err(CircuitError::NoValidBank));
    }

    #[test]
    fn world_rotation_puts_points_where_the_spec_says() {
        let c = Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap();
        let iap = Vec2::new(100.0, -50.0);
        let w = |k, d, psi: f64| to_world(iap, psi.to_radians(), c.point(k, d).0) - iap;
        // Ψ_L = 270°: DH2 2038 m east of the IAP, aEB1 south, cEB1 north.
        let dh2 = w(KeyPoint::FinalJoin, CircuitDirection::Anticlockwise, 270.0);
        assert!(
            close(dh2.x, 2038.1, 0.15) && close(dh2.y, 0.0, 1e-9),
            "{dh2:?}"
        );
        let a = w(KeyPoint::BaseJoin, CircuitDirection::Anticlockwise, 270.0);
        assert!(
            close(a.x, 2038.1, 0.15) && close(a.y, -1288.9, 0.15),
            "{a:?}"
        );
        let cw = w(KeyPoint::BaseJoin, CircuitDirection::Clockwise, 270.0);
        assert!(close(cw.y, 1288.9, 0.15), "{cw:?}");
        // Ψ_L = 0°: DH2 south, aEB1 west.
        let dh2 = w(KeyPoint::FinalJoin, CircuitDirection::Anticlockwise, 0.0);
        assert!(
            close(dh2.y, -2038.1, 0.15) && close(dh2.x, 0.0, 1e-9),
            "{dh2:?}"
        );
        let a = w(KeyPoint::BaseJoin, CircuitDirection::Anticlockwise, 0.0);
        assert!(close(a.x, -1288.9, 0.15), "{a:?}");
    }

    #[test]
    fn join_selection_follows_corrected_table_1() {
        let deg = |d: f64| d.to_radians();
        use CircuitDirection::*;
        assert_eq!(select_join(deg(0.0)).1, JoinLeg::Final);
        assert_eq!(select_join(deg(335.0)).1, JoinLeg::Final);
        assert_eq!(select_join(deg(30.5)), (Anticlockwise, JoinLeg::Base));
        assert_eq!(select_join(deg(119.9)), (Anticlockwise, JoinLeg::Base));
        assert_eq!(select_join(deg(120.5)), (Anticlockwise, JoinLeg::Downwind));
        assert_eq!(select_join(deg(200.0)), (Clockwise, JoinLeg::Downwind));
        assert_eq!(select_join(deg(270.0)), (Clockwise, JoinLeg::Base));
        // Mirror symmetry: each point lies in its own sector.
        let c = Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap();
        for d in [Anticlockwise, Clockwise] {
            for leg in [JoinLeg::Base, JoinLeg::Downwind] {
                let p = c.point(leg.key_point(), d).0;
                assert_eq!(select_join(p.bearing()), (d, leg), "{d:?} {leg:?}");
            }
        }
    }

    #[test]
    fn ema_scenario_joins_clockwise_base_of_runway_27() {
        // Aircraft 6000 m north of the IAP, runway 27: β_rel = 270° ⇒ cEB1 (+2038.1 E, +1288.9 N).
        let c = Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap();
        let j = c.join(Vec2::ZERO, 270f64.to_radians(), Vec2::new(0.0, 6000.0));
        assert_eq!(
            (j.direction, j.leg),
            (CircuitDirection::Clockwise, JoinLeg::Base)
        );
        assert!(close(j.point.x, 2038.1, 0.15) && close(j.point.y, 1288.9, 0.15));
        assert!(close(
            (j.point - Vec2::new(0.0, 6000.0)).norm(),
            5133.0,
            1.0
        ));
        assert!(close(j.height_m, 304.8, 1e-12));
    }
}
