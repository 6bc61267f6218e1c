//! The reference integrator (method §9): RK4 in time through a turn phase and a straight phase,
//! with density and wind evaluated at the current altitude. Every fast path is tested against it.
//!
//! Turn phase: constant-C_L EAS V_φ (method §5), TAS V_φ/√σ(h), ψ̇ = s g tan φ / V_T,
//! event |Δψ| = a; with a roll rate the bank is a state rolled at ±φ̇ (method §7), the roll-out
//! starting when the heading still to turn equals K ln sec φ (what rolling out will turn), sink
//! Vs_T(V, sec φ). Straight phase: speed to fly re-evaluated every stage (method §4/§14.2),
//! event h = floor. A step that would cross an event is shortened (Newton on the step length) to
//! land on it exactly.
//!
//! With [`Physics::Energy`] (see `physics.rs`): the altitude drops by the kinetic energy of the
//! speed change at the turn's entry (start airspeed → V_φ) and exit (V_φ → the straight leg's
//! speed), the sink is Vs/(1 + (V_T/g)·q) with q the shear along the present heading (plus, on
//! the straight leg, the speed to fly's slope through the shear by a central difference), and the
//! straight leg flies the horizontal airspeed √(V_T² − Vs²).

use crate::aero::atmosphere::Atmosphere;
use crate::aero::physics::Physics;
use crate::aero::polar::Polar;
use crate::aero::speed_to_fly::{
    speed_to_fly, speed_to_fly_on_track, SpeedPolicy, SpeedToFlyError,
};
use crate::aero::wind::{Wind, WindError};
use crate::manoeuvre::glide::Hold;
use crate::manoeuvre::turn::{Side, TurnError, TurnModel};
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::units::G0;
use crate::Vec2;
use std::f64::consts::TAU;
use thiserror::Error;

/// Largest time step accepted (s), method §9.
pub const MAX_DT_S: f64 = 0.5;

/// Half-width (m) of the central difference of the speed to fly through the shear (energy
/// physics): the wind extrapolated this far along its slope.
const COMMAND_DH_M: f64 = 100.0;

/// A flight stops with an error after this many steps (a glide of days cannot be meant).
const MAX_STEPS: usize = 10_000_000;

/// Aircraft state: world position (m, east/north of the origin), altitude AMSL and heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightState {
    /// Position, world east/north (m).
    pub position: Vec2,
    /// Altitude AMSL (m).
    pub alt_m: f64,
    /// Heading (radians clockwise from true north; not wrapped while integrating).
    pub heading_rad: f64,
}

/// What the straight phase holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StraightMode {
    /// Constant heading, drifting with the wind (the paper's fan, method §6; speed to fly with w_t
    /// only).
    #[default]
    ConstantHeading,
    /// Constant ground track = the heading at the end of the turn, crabbing (method §14.2).
    HoldTrack,
}

impl StraightMode {
    /// What the straight phase holds when it starts on `heading_rad`: that heading, or that
    /// direction as ground track.
    pub fn hold(self, heading_rad: f64) -> Hold {
        match self {
            StraightMode::ConstantHeading => Hold::Heading(heading_rad),
            StraightMode::HoldTrack => Hold::Track(heading_rad),
        }
    }
}

/// The manoeuvre flown: a turn of `angle_rad` to `side`, then a straight glide to the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Manoeuvre {
    /// Unsigned heading change of the turn (radians, in [0, 2π]).
    pub angle_rad: f64,
    /// Turn direction.
    pub side: Side,
    /// Bank and roll rate of the turn (instant bank, or method §7 roll-in / steady / roll-out).
    pub turn_model: TurnModel,
    /// What the straight phase holds.
    pub straight: StraightMode,
}

/// Integrator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorOptions {
    /// Time step (s), in (0, 0.5].
    pub dt_s: f64,
    /// Speed flown in the straight phase.
    pub policy: SpeedPolicy,
    /// Density model.
    pub atmosphere: Atmosphere,
    /// Small-angle point mass or the energy-consistent model.
    pub physics: Physics,
    /// Keep every step in [`Trajectory::path`] (for drawing).
    pub record_path: bool,
}

impl Default for IntegratorOptions {
    /// dt = 0.1 s, speed to fly, ISA, energy physics from the speed to fly, no path recording.
    fn default() -> Self {
        IntegratorOptions {
            dt_s: 0.1,
            policy: SpeedPolicy::Optimal,
            atmosphere: Atmosphere::Isa,
            physics: Physics::ENERGY,
            record_path: false,
        }
    }
}

/// The integrated flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// State at the floor (or where the turn or the exit speed change met the floor).
    pub end: FlightState,
    /// Total time (s).
    pub time_s: f64,
    /// State at the end of the turn phase.
    pub turn_end: FlightState,
    /// Duration of the turn phase (s).
    pub turn_time_s: f64,
    /// False when the floor was reached before the turn was complete (method §6: Δh_turn > h_av).
    pub turn_completed: bool,
    /// (time, state) at every step, start and end included, when recording was asked for.
    pub path: Vec<(f64, FlightState)>,
}

/// A failed integration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrateError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// The turn cannot be flown.
    #[error(transparent)]
    Turn(#[from] TurnError),
    /// No speed to fly somewhere on the glide.
    #[error(transparent)]
    SpeedToFly(#[from] SpeedToFlyError),
    /// The wind input is bad.
    #[error(transparent)]
    Wind(#[from] WindError),
}

/// State vector [x, y, h, ψ, φ] (φ = bank angle).
type State = [f64; 5];

/// Sub-phases of a turn: instant bank is `Steady` throughout; a roll-rate turn rolls in at +φ̇,
/// holds φ_ss, and rolls out at −φ̇ (method §7; short turns skip `Steady`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TurnPhase {
    RollIn,
    Steady,
    RollOut,
}

/// What a shortened step lands on.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    /// State component `index` equal to `target` (altitude = floor, bank = φ_ss, bank = 0).
    Component { index: usize, target: f64 },
    /// The heading still to turn equals what the roll-out will turn (instant bank: zero remaining).
    RollOutGap,
}

/// Fly `manoeuvre` from `start` down to `floor_alt_m` (method §9).
pub fn fly(
    polar: &Polar,
    wind: &Wind,
    start: FlightState,
    manoeuvre: &Manoeuvre,
    floor_alt_m: f64,
    options: &IntegratorOptions,
) -> Result<Trajectory, IntegrateError> {
    wind.validated()?;
    check_inputs(start, manoeuvre, floor_alt_m, options)?;
    let bank = manoeuvre.turn_model.bank_rad;
    let v_turn_eas = manoeuvre.turn_model.speed_eas_mps(polar)?;
    let roll_rate = manoeuvre
        .turn_model
        .roll_rate_rad_s
        .map(|rate| OutOfRange::positive("roll_rate_rad_s", rate))
        .transpose()?;
    let s = manoeuvre.side.sign();
    let atm = options.atmosphere;
    let physics = options.physics.validated()?;
    let psi0 = start.heading_rad;
    let angle = manoeuvre.angle_rad;
    let v_tas_at = |h: f64| v_turn_eas / atm.sigma(h).sqrt();
    // Kinetic energy of a speed change at altitude h (EAS in, height out; 0 for small angle).
    let speed_change_m = |h: f64, from_eas: f64, to_eas: f64| {
        let root_sigma = atm.sigma(h).sqrt();
        physics.speed_change_height_m(from_eas / root_sigma, to_eas / root_sigma)
    };
    // The straight leg's speed to fly at altitude h and wind w, on heading or track chi.
    let leg_speed = |chi: f64, h: f64, w: Vec2| match manoeuvre.straight {
        StraightMode::ConstantHeading => speed_to_fly(
            polar,
            atm.sigma(h),
            w.dot(Vec2::heading(chi)),
            0.0,
            options.policy,
        ),
        StraightMode::HoldTrack => {
            speed_to_fly_on_track(polar, atm.sigma(h), w, chi, options.policy)
        }
    };
    let start_eas = match physics {
        Physics::Energy {
            start_eas_mps: Some(v),
        } => v,
        _ => {
            let w = wind.at(start.alt_m);
            speed_to_fly(
                polar,
                atm.sigma(start.alt_m),
                w.dot(Vec2::heading(psi0)),
                0.0,
                options.policy,
            )?
            .v_eas_mps
        }
    };

    let turn_rates = |phase: TurnPhase, y: &State| -> Result<State, IntegrateError> {
        let sigma = atm.sigma(y[2]);
        let v_tas = v_turn_eas / sigma.sqrt();
        let w = wind.at(y[2]);
        let dir = Vec2::heading(y[3]);
        let rate = roll_rate.unwrap_or(0.0);
        let bank_rate = match phase {
            TurnPhase::RollIn => rate,
            TurnPhase::Steady => 0.0,
            TurnPhase::RollOut => -rate,
        };
        let factor = physics.sink_factor(v_tas, wind.shear_at(y[2]).dot(dir))?;
        Ok([
            v_tas * dir.x + w.x,
            v_tas * dir.y + w.y,
            -polar.sink_tas_mps(v_tas, 1.0 / y[4].cos(), sigma) * factor,
            s * G0 * y[4].tan() / v_tas,
            bank_rate,
        ])
    };
    // Heading still to turn minus what rolling out from the current bank will turn, K ln sec φ with
    // K = g/(V φ̇) (method §7, eq 39); for instant bank simply the heading still to turn.
    let roll_out_gap = |y: &State| -> f64 {
        let remaining = angle - s * (y[3] - psi0);
        match roll_rate {
            Some(rate) => remaining + G0 / (v_tas_at(y[2]) * rate) * y[4].cos().ln(),
            None => remaining,
        }
    };
    let gap_rate = |y: &State, r: &State| -> f64 {
        let k = roll_rate.map_or(0.0, |rate| G0 / (v_tas_at(y[2]) * rate));
        -s * r[3] - k * y[4].tan() * r[4]
    };

    let value = |e: Event, y: &State| match e {
        Event::Component { index, target } => y[index] - target,
        Event::RollOutGap => roll_out_gap(y),
    };
    let slope = |e: Event, y: &State, r: &State| match e {
        Event::Component { index, .. } => r[index],
        Event::RollOutGap => gap_rate(y, r),
    };
    let (bank0, mut phase) = match roll_rate {
        Some(_) => (0.0, TurnPhase::RollIn),
        None => (bank, TurnPhase::Steady),
    };
    let mut flight = Flight {
        y: [start.position.x, start.position.y, start.alt_m, psi0, bank0],
        t: 0.0,
        path: Vec::new(),
        record: options.record_path,
        steps: 0,
    };
    flight.push();
    // The entry speed change is instantaneous: the path shows it at the next step.
    if angle > 0.0 {
        flight.y[2] -= speed_change_m(start.alt_m, start_eas, v_turn_eas);
    }
    let mut turn_completed = angle == 0.0;
    while !turn_completed && flight.y[2] > floor_alt_m {
        let f = |y: &State| turn_rates(phase, y);
        let rates = f(&flight.y)?;
        let floor = Event::Component {
            index: 2,
            target: floor_alt_m,
        };
        // The phase's own end event and a linear guess of the time to it.
        let (own, to_own) = match phase {
            TurnPhase::RollIn => {
                let to_bank = (bank - flight.y[4]) / rates[4];
                let to_gap = roll_out_gap(&flight.y) / -gap_rate(&flight.y, &rates);
                if to_bank < to_gap {
                    (
                        Event::Component {
                            index: 4,
                            target: bank,
                        },
                        to_bank,
                    )
                } else {
                    (Event::RollOutGap, to_gap)
                }
            }
            TurnPhase::Steady => (
                Event::RollOutGap,
                roll_out_gap(&flight.y) / -gap_rate(&flight.y, &rates),
            ),
            TurnPhase::RollOut => (
                Event::Component {
                    index: 4,
                    target: 0.0,
                },
                -flight.y[4] / rates[4],
            ),
        };
        let to_floor = (floor_alt_m - flight.y[2]) / rates[2];
        if to_own <= options.dt_s && to_own <= to_floor {
            flight.step_to_event(&f, to_own.max(0.0), own, &value, &slope)?;
            phase = match (phase, own, roll_rate) {
                (_, Event::RollOutGap, None) | (TurnPhase::RollOut, _, _) => {
                    turn_completed = true;
                    phase
                }
                (_, Event::RollOutGap, Some(_)) => TurnPhase::RollOut,
                (_, Event::Component { .. }, _) => TurnPhase::Steady,
            };
        } else if to_floor <= options.dt_s {
            flight.step_to_event(&f, to_floor, floor, &value, &slope)?;
        } else {
            flight.step(&f, options.dt_s)?;
        }
    }
    let turn_end = flight.state();
    let turn_time_s = flight.t;

    if turn_completed {
        let chi = flight.y[3];
        let h = flight.y[2];
        let v_before = if angle > 0.0 { v_turn_eas } else { start_eas };
        flight.y[2] -= speed_change_m(h, v_before, leg_speed(chi, h, wind.at(h))?.v_eas_mps);
        let straight_rates = |y: &State| -> Result<State, IntegrateError> {
            let sigma = atm.sigma(y[2]);
            let w = wind.at(y[2]);
            let stf = leg_speed(chi, y[2], w)?;
            let v_h = physics.horizontal_tas_mps(stf.v_tas_mps, stf.sink_tas_mps);
            let (ground, dir) = match manoeuvre.straight {
                StraightMode::ConstantHeading => {
                    let dir = Vec2::heading(chi);
                    (dir * v_h + w, dir)
                }
                StraightMode::HoldTrack => {
                    let cross = w.dot(Vec2::right_of(chi));
                    let along = (v_h * v_h - cross * cross).max(0.0).sqrt();
                    let ground_speed = w.dot(Vec2::heading(chi)) + along;
                    let crab = -(cross / v_h).asin();
                    (Vec2::heading(chi) * ground_speed, Vec2::heading(chi + crab))
                }
            };
            // Speed to fly's TAS slope with altitude through the shear, at fixed density: the
            // wind moved ±COMMAND_DH_M of altitude along its present slope.
            let shear = wind.shear_at(y[2]);
            let commanded = if physics.is_energy() && options.policy == SpeedPolicy::Optimal {
                let at = |dh: f64| {
                    Ok::<f64, IntegrateError>(leg_speed(chi, y[2], w + shear * dh)?.v_eas_mps)
                };
                (at(COMMAND_DH_M)? - at(-COMMAND_DH_M)?) / (2.0 * COMMAND_DH_M) / sigma.sqrt()
            } else {
                0.0
            };
            let q = shear.dot(dir) + commanded;
            let sink = stf.sink_tas_mps * physics.sink_factor(stf.v_tas_mps, q)?;
            Ok([ground.x, ground.y, -sink, 0.0, 0.0])
        };
        while flight.y[2] > floor_alt_m {
            let rates = straight_rates(&flight.y)?;
            let to_floor = (floor_alt_m - flight.y[2]) / rates[2];
            if to_floor <= options.dt_s {
                flight.step_to_event(
                    &straight_rates,
                    to_floor,
                    Event::Component {
                        index: 2,
                        target: floor_alt_m,
                    },
                    &value,
                    &slope,
                )?;
            } else {
                flight.step(&straight_rates, options.dt_s)?;
            }
        }
    }
    Ok(Trajectory {
        end: flight.state(),
        time_s: flight.t,
        turn_end,
        turn_time_s,
        turn_completed,
        path: flight.path,
    })
}

/// The integration state while flying.
struct Flight {
    y: State,
    t: f64,
    path: Vec<(f64, FlightState)>,
    record: bool,
    steps: usize,
}

impl Flight {
    fn state(&self) -> FlightState {
        FlightState {
            position: Vec2::new(self.y[0], self.y[1]),
            alt_m: self.y[2],
            heading_rad: self.y[3],
        }
    }

    fn push(&mut self) {
        if self.record {
            self.path.push((self.t, self.state()));
        }
    }

    fn step(
        &mut self,
        f: &impl Fn(&State) -> Result<State, IntegrateError>,
        dt: f64,
    ) -> Result<(), IntegrateError> {
        self.steps += 1;
        if self.steps > MAX_STEPS {
            return Err(IntegrateError::OutOfRange(OutOfRange {
                field: "floor_alt_m",
                value: self.y[2],
                allowed: "reachable within 10 million integration steps",
            }));
        }
        self.y = rk4(f, &self.y, dt)?;
        self.t += dt;
        self.push();
        Ok(())
    }

    /// Step so that `event` lands on zero: start from the linear guess `dt` and correct it by
    /// Newton (the event's rate at the trial end) until the miss is < 1e-10; a component event is
    /// then set exactly.
    fn step_to_event(
        &mut self,
        f: &impl Fn(&State) -> Result<State, IntegrateError>,
        mut dt: f64,
        event: Event,
        value: &impl Fn(Event, &State) -> f64,
        slope: &impl Fn(Event, &State, &State) -> f64,
    ) -> Result<(), IntegrateError> {
        let mut end = rk4(f, &self.y, dt)?;
        for _ in 0..8 {
            let miss = value(event, &end);
            if miss.abs() < 1e-10 {
                break;
            }
            let rate = slope(event, &end, &f(&end)?);
            if rate == 0.0 || !rate.is_finite() {
                break;
            }
            dt -= miss / rate;
            end = rk4(f, &self.y, dt)?;
        }
        if let Event::Component { index, target } = event {
            end[index] = target;
        }
        self.y = end;
        self.t += dt;
        self.steps += 1;
        self.push();
        Ok(())
    }
}

/// One classical Runge–Kutta step of length `dt`.
fn rk4(
    f: &impl Fn(&State) -> Result<State, IntegrateError>,
    y: &State,
    dt: f64,
) -> Result<State, IntegrateError> {
    let add = |a: &State, k: &State, h: f64| -> State {
        let mut out = *a;
        for (o, k) in out.iter_mut().zip(k) {
            *o += h * k;
        }
        out
    };
    let k1 = f(y)?;
    let k2 = f(&add(y, &k1, 0.5 * dt))?;
    let k3 = f(&add(y, &k2, 0.5 * dt))?;
    let k4 = f(&add(y, &k3, dt))?;
    let mut out = *y;
    for i in 0..out.len() {
        out[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    Ok(out)
}

fn check_inputs(
    start: FlightState,
    manoeuvre: &Manoeuvre,
    floor_alt_m: f64,
    options: &IntegratorOptions,
) -> Result<(), IntegrateError> {
    OutOfRange::all_finite([
        ("start.position.x", start.position.x),
        ("start.position.y", start.position.y),
        ("start.alt_m", start.alt_m),
        ("start.heading_rad", start.heading_rad),
        ("floor_alt_m", floor_alt_m),
    ])?;
    if floor_alt_m > start.alt_m {
        return Err(IntegrateError::OutOfRange(OutOfRange {
            field: "floor_alt_m",
            value: floor_alt_m,
            allowed: "≤ start.alt_m",
        }));
    }
    let a = manoeuvre.angle_rad;
    if !(a.is_finite() && (0.0..=TAU).contains(&a)) {
        return Err(IntegrateError::OutOfRange(OutOfRange {
            field: "angle_rad",
            value: a,
            allowed: "in [0, 2π]",
        }));
    }
    let dt = options.dt_s;
    if !(dt.is_finite() && dt > 0.0 && dt <= MAX_DT_S) {
        return Err(IntegrateError::OutOfRange(OutOfRange {
            field: "dt_s",
            value: dt,
            allowed: "in (0, 0.5] s",
        }));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::atmosphere::sigma;
    use crate::aero::wind::{from_met, WindKnot, WindProfile};
    use crate::manoeuvre::glide::{glide, GlideSettings};
    use crate::manoeuvre::turn::turn;
    use crate::test_support::c182;
    use std::f64::consts::{FRAC_PI_2, PI};

    use crate::numeric::units::KT_MPS as KT;

    /// Heading north from the origin at `alt_m`.
    fn start_at(alt_m: f64) -> FlightState {
        FlightState {
            position: Vec2::ZERO,
            alt_m,
            heading_rad: 0.0,
        }
    }

    fn start() -> FlightState {
        start_at(800.0)
    }

    fn manoeuvre(dpsi: f64, bank_deg: f64) -> Manoeuvre {
        Manoeuvre {
            angle_rad: dpsi.abs(),
            side: Side::of_turn(dpsi),
            turn_model: TurnModel::instant(bank_deg.to_radians()),
            straight: StraightMode::ConstantHeading,
        }
    }

    fn options(policy: SpeedPolicy, atmosphere: Atmosphere) -> IntegratorOptions {
        IntegratorOptions {
            dt_s: 0.5,
            policy,
            atmosphere,
            physics: Physics::SmallAngle,
            record_path: false,
        }
    }

    fn fig14(dpsi: f64, wind: &Wind, policy: SpeedPolicy, atm: Atmosphere) -> Trajectory {
        fly(
            &c182(),
            wind,
            start(),
            &manoeuvre(dpsi, 10.0),
            152.4,
            &options(policy, atm),
        )
        .unwrap()
    }

    fn assert_near(got: Vec2, x: f64, y: f64, tol: f64) {
        assert!(
            (got.x - x).abs() < tol && (got.y - y).abs() < tol,
            "got {got:?}, want ({x}, {y})"
        );
    }

    fn energy(policy: SpeedPolicy, start_eas_mps: Option<f64>) -> IntegratorOptions {
        IntegratorOptions {
            dt_s: 0.1,
            policy,
            atmosphere: Atmosphere::SeaLevel,
            physics: Physics::Energy { start_eas_mps },
            record_path: false,
        }
    }

    #[test]
    fn energy_turn_pays_entry_and_gets_exit_back_in_still_air() {
        // σ ≡ 1, 45°, from 60 m/s: entry (V_φ² − 60²)/(2g), the method §5 turn (2R, 0) and Δh, exit
        // (V_io² − V_φ²)/(2g), then south at the horizontal speed √(V_io² − Vs_io²) per Vs_io.
        let p = c182();
        let m = manoeuvre(PI, 45.0);
        let tr = fly(
            &p,
            &Wind::Calm,
            start(),
            &m,
            100.0,
            &energy(SpeedPolicy::BestGlide, Some(60.0)),
        )
        .unwrap();
        let t = turn(&p, &m.turn_model, 1.0, PI, Side::Right).unwrap();
        let bg = p.best_glide();
        let ke = |a: f64, b: f64| (b * b - a * a) / (2.0 * G0);
        let h =
            800.0 - ke(60.0, t.v_tas_mps) - t.height_loss_m - ke(t.v_tas_mps, bg.v_eas_mps) - 100.0;
        let along = (bg.v_eas_mps.powi(2) - bg.sink_eas_mps.powi(2)).sqrt();
        assert_near(
            tr.end.position,
            2.0 * t.radius_m,
            -h * along / bg.sink_eas_mps,
            0.5,
        );
        assert!(
            (tr.turn_end.alt_m - (800.0 - ke(60.0, t.v_tas_mps) - t.height_loss_m)).abs() < 0.01
        );
    }

    #[test]
    fn energy_glide_in_constant_shear_matches_the_closed_form() {
        // Tailwind toward north 2 m/s at 0 m growing 0.005 /s, σ ≡ 1, best glide, 1500 → 100 m:
        // sink Vs/k, k = 1 + (V/g)·0.005, y = (k/Vs)(√(V² − Vs²)·1400 + ∫w dh = 8400).
        let p = c182();
        let knot = |alt_m, speed_mps| WindKnot {
            alt_m,
            from_rad: PI,
            speed_mps,
        };
        let wind = Wind::Profile(WindProfile::new(&[knot(0.0, 2.0), knot(2000.0, 12.0)]).unwrap());
        let tr = fly(
            &p,
            &wind,
            start_at(1500.0),
            &manoeuvre(0.0, 45.0),
            100.0,
            &energy(SpeedPolicy::BestGlide, None),
        )
        .unwrap();
        let bg = p.best_glide();
        let (v, vs) = (bg.v_eas_mps, bg.sink_eas_mps);
        let k = 1.0 + v / G0 * 0.005;
        let y = k / vs * ((v * v - vs * vs).sqrt() * 1400.0 + 8400.0);
        assert_near(tr.end.position, 0.0, y, 0.05);
        assert!((tr.time_s - k * 1400.0 / vs).abs() < 1e-3);
    }

    #[test]
    fn energy_integrator_agrees_with_the_altitude_integrals_in_a_profile() {
        // The method §9 integrator and glide.rs compute the shear and speed-to-fly terms
        // independently (time steps against Gauss–Legendre in altitude): both modes, ISA, speed to
        // fly, the start airspeed that leg's speed to fly (so no speed change precedes the glide).
        let p = c182();
        let wind = strong_shear();
        let settings = crate::manoeuvre::glide::GlideSettings {
            policy: SpeedPolicy::Optimal,
            atmosphere: Atmosphere::Isa,
            physics: Physics::ENERGY,
        };
        let (sg, w0) = (sigma(2500.0), wind.at(2500.0));
        for psi in [0.3, 2.0, 4.4] {
            let start = FlightState {
                heading_rad: psi,
                ..start_at(2500.0)
            };
            let heading_speed = speed_to_fly(
                &p,
                sg,
                w0.dot(Vec2::heading(psi)),
                0.0,
                SpeedPolicy::Optimal,
            );
            let track_speed = speed_to_fly_on_track(&p, sg, w0, psi, SpeedPolicy::Optimal);
            let legs = [
                (
                    StraightMode::ConstantHeading,
                    heading_speed.unwrap().v_eas_mps,
                    glide(&p, &wind, Hold::Heading(psi), 2500.0, 50.0, &settings).unwrap(),
                ),
                (
                    StraightMode::HoldTrack,
                    track_speed.unwrap().v_eas_mps,
                    glide(&p, &wind, Hold::Track(psi), 2500.0, 50.0, &settings).unwrap(),
                ),
            ];
            for (mode, v0, glide) in legs {
                let opts = IntegratorOptions {
                    atmosphere: Atmosphere::Isa,
                    ..energy(SpeedPolicy::Optimal, Some(v0))
                };
                let m = Manoeuvre {
                    straight: mode,
                    ..manoeuvre(0.0, 30.0)
                };
                let tr = fly(&p, &wind, start, &m, 50.0, &opts).unwrap();
                let range = glide.ground.norm();
                assert!(
                    (tr.end.position - glide.ground).norm() < 1e-4 * range,
                    "{psi} {mode:?}: {:?} vs {:?}",
                    tr.end.position,
                    glide.ground
                );
                assert!((tr.time_s - glide.time_s).abs() < 1e-4 * glide.time_s);
            }
        }
    }

    #[test]
    fn sea_level_reproduces_spec_rows_4_and_5() {
        let still = [
            (0.0, 0.0, 8660.4),
            (FRAC_PI_2, 7917.3, 1248.8),
            (-FRAC_PI_2, -7917.3, 1248.8),
            (PI, 2497.6, -4676.6),
        ];
        for (dpsi, x, y) in still {
            let tr = fig14(
                dpsi,
                &Wind::Calm,
                SpeedPolicy::BestGlide,
                Atmosphere::SeaLevel,
            );
            assert_near(tr.end.position, x, y, 0.5);
        }
        let wind = Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let windy = [
            (0.0, 966.1, 8660.4, 187.8),
            (FRAC_PI_2, 8878.4, 1248.8, 186.8),
            (-FRAC_PI_2, -6956.2, 1248.8, 186.8),
            (PI, 3453.6, -4676.6, 185.8),
        ];
        for (dpsi, x, y, t) in windy {
            let tr = fig14(dpsi, &wind, SpeedPolicy::BestGlide, Atmosphere::SeaLevel);
            assert_near(tr.end.position, x, y, 0.5);
            assert!((tr.time_s - t).abs() < 0.1, "{dpsi}: {}", tr.time_s);
            assert!(tr.turn_completed && (tr.end.alt_m - 152.4).abs() < 1e-9);
        }
    }

    #[test]
    fn sea_level_speed_to_fly_matches_closed_form_composition() {
        // method §6 with V* (the default policy): turn + drift + glide at a heading, all closed
        // form at σ = 1.
        let p = c182();
        let wind = Wind::Constant(from_met(250f64.to_radians(), 12.0));
        for dpsi in [0.0, 1.0, -2.0, PI, -1.5 * PI] {
            let m = manoeuvre(dpsi, 45.0);
            let tr = fly(
                &p,
                &wind,
                start(),
                &m,
                100.0,
                &options(SpeedPolicy::Optimal, Atmosphere::SeaLevel),
            )
            .unwrap();
            let t = turn(&p, &m.turn_model, 1.0, m.angle_rad, m.side).unwrap();
            let h1 = 800.0 - t.height_loss_m;
            let settings = GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::SeaLevel);
            let g = glide(&p, &wind, Hold::Heading(dpsi), h1, 100.0, &settings).unwrap();
            let closed = t.end_body + wind.at(0.0) * t.time_s + g.ground;
            assert!(
                (tr.end.position - closed).norm() < 0.5,
                "{dpsi}: {:?} vs {closed:?}",
                tr.end.position
            );
            assert!((tr.time_s - t.time_s - g.time_s).abs() < 1e-6);
        }
    }

    #[test]
    fn spec_row6_isa_fig14() {
        let at = |dpsi: f64, wind: &Wind| {
            fig14(dpsi, wind, SpeedPolicy::BestGlide, Atmosphere::Isa)
                .end
                .position
        };
        let calm = Wind::Calm;
        assert_near(at(0.0, &calm), 0.0, 8660.0, 3.0);
        assert_near(at(FRAC_PI_2, &calm), 7861.0, 1342.0, 3.0);
        let r180 = at(PI, &calm);
        assert_near(r180, 2657.0, -4396.0, 3.0);
        assert!((r180.norm() - 5136.0).abs() < 3.0);
        let wind = Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        assert_near(at(0.0, &wind), 944.0, 8660.0, 3.0);
        assert_near(at(FRAC_PI_2, &wind), 8800.0, 1342.0, 3.0);
        assert_near(at(-FRAC_PI_2, &wind), -6922.0, 1342.0, 3.0);
        let r180 = at(PI, &wind);
        assert_near(r180, 3591.0, -4396.0, 3.0);
        assert!((r180.norm() - 5676.0).abs() < 3.0);
    }

    fn strong_shear() -> Wind {
        Wind::Profile(
            WindProfile::new(&[
                WindKnot {
                    alt_m: 0.0,
                    from_rad: 90f64.to_radians(),
                    speed_mps: 3.0,
                },
                WindKnot {
                    alt_m: 300.0,
                    from_rad: 200f64.to_radians(),
                    speed_mps: 10.0,
                },
                WindKnot {
                    alt_m: 900.0,
                    from_rad: 290f64.to_radians(),
                    speed_mps: 22.0,
                },
                WindKnot {
                    alt_m: 2000.0,
                    from_rad: 320f64.to_radians(),
                    speed_mps: 30.0,
                },
            ])
            .unwrap(),
        )
    }

    #[test]
    fn glide_fast_path_matches_integrator_straight() {
        // Zero turn: glide.rs integrates the same ODE over altitude, so the two agree tightly.
        let p = c182();
        let high = start_at(2500.0);
        for (wind, policy) in [
            (Wind::Calm, SpeedPolicy::Optimal),
            (
                Wind::Constant(from_met(30f64.to_radians(), 15.0)),
                SpeedPolicy::Optimal,
            ),
            (strong_shear(), SpeedPolicy::Optimal),
            (strong_shear(), SpeedPolicy::BestGlide),
        ] {
            for psi in [0.0, 1.2, 3.5, 5.0] {
                let start = FlightState {
                    heading_rad: psi,
                    ..high
                };
                let m = manoeuvre(0.0, 45.0);
                let opts = options(policy, Atmosphere::Isa);
                let settings = GlideSettings::small_angle(policy, Atmosphere::Isa);
                let tr = fly(&p, &wind, start, &m, 50.0, &opts).unwrap();
                let g = glide(&p, &wind, Hold::Heading(psi), 2500.0, 50.0, &settings).unwrap();
                let range = tr.end.position.norm();
                assert!(
                    (tr.end.position - g.ground).norm() < 1e-4 * range,
                    "{psi}: {:?} vs {:?}",
                    tr.end.position,
                    g.ground
                );
                assert!((tr.time_s - g.time_s).abs() < 1e-3);
                // Hold-track mode against the glide on the track.
                let mt = Manoeuvre {
                    straight: StraightMode::HoldTrack,
                    ..m
                };
                let trk = fly(&p, &wind, start, &mt, 50.0, &opts).unwrap();
                let gt = glide(&p, &wind, Hold::Track(psi), 2500.0, 50.0, &settings).unwrap();
                assert!((trk.end.position - gt.ground).norm() < 1e-4 * range);
            }
        }
    }

    /// The footprint's fast path — turn at σ(h0), drift over the turn, then glide.rs — lands within
    /// 0.5 % of the range of the integrator, which lets σ and wind vary through the turn.
    fn assert_fast_path_within_half_percent(make: impl Fn(f64) -> Manoeuvre) {
        let p = c182();
        for wind in [Wind::Calm, strong_shear()] {
            for dpsi in [FRAC_PI_2, -PI, 1.8 * PI] {
                let m = make(dpsi);
                let h0 = 2500.0;
                let start = start_at(h0);
                let tr = fly(
                    &p,
                    &wind,
                    start,
                    &m,
                    50.0,
                    &options(SpeedPolicy::Optimal, Atmosphere::Isa),
                )
                .unwrap();
                let t = turn(&p, &m.turn_model, sigma(h0), m.angle_rad, m.side).unwrap();
                let h1 = h0 - t.height_loss_m;
                let drift = wind.drift_constant_sink(h0, h1, t.mean_sink_tas_mps());
                let settings = GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::Isa);
                let g = glide(&p, &wind, Hold::Heading(dpsi), h1, 50.0, &settings).unwrap();
                let fast = t.end_body + drift + g.ground;
                let range = tr.end.position.norm();
                let err = (tr.end.position - fast).norm();
                assert!(
                    err < 0.005 * range,
                    "{dpsi}: err {err:.1} m of {range:.0} m"
                );
            }
        }
    }

    #[test]
    fn turn_then_glide_composition_within_half_percent_of_range() {
        assert_fast_path_within_half_percent(|dpsi| manoeuvre(dpsi, 45.0));
    }

    fn rolling(dpsi: f64, bank_deg: f64, rate_deg_s: f64) -> Manoeuvre {
        let mut m = manoeuvre(dpsi, bank_deg);
        m.turn_model.roll_rate_rad_s = Some(rate_deg_s.to_radians());
        m
    }

    #[test]
    fn roll_rate_turn_matches_the_section7_closed_form() {
        // σ ≡ 1, still air: the integrated turn equals turn()'s method §7 schedule (long and short
        // turns).
        let p = c182();
        let opts = IntegratorOptions {
            dt_s: 0.05,
            ..options(SpeedPolicy::Optimal, Atmosphere::SeaLevel)
        };
        for (dpsi, bank, rate) in [
            (120f64, 50.0, 15.0),
            (-20.0, 50.0, 5.0),
            (300.0, 45.0, 10.0),
            (-200.0, 30.0, 20.0),
        ] {
            let m = rolling(dpsi.to_radians(), bank, rate);
            let tr = fly(&p, &Wind::Calm, start(), &m, 0.0, &opts).unwrap();
            let t = turn(&p, &m.turn_model, 1.0, m.angle_rad, m.side).unwrap();
            assert!(tr.turn_completed);
            assert!(
                (tr.turn_time_s - t.time_s).abs() < 1e-3,
                "{dpsi}: T {} vs {}",
                tr.turn_time_s,
                t.time_s
            );
            assert!(
                (tr.turn_end.position - t.end_body).norm() < 0.05,
                "{dpsi}: {:?} vs {:?}",
                tr.turn_end.position,
                t.end_body
            );
            assert!(
                (800.0 - tr.turn_end.alt_m - t.height_loss_m).abs() < 0.01,
                "{dpsi}: Δh"
            );
            assert!(
                (tr.turn_end.heading_rad - dpsi.to_radians()).abs() < 1e-4,
                "{dpsi}: heading {}",
                tr.turn_end.heading_rad
            );
        }
    }

    #[test]
    fn roll_rate_fast_path_within_half_percent_of_range() {
        assert_fast_path_within_half_percent(|dpsi| rolling(dpsi, 45.0, 15.0));
    }

    #[test]
    fn floor_inside_the_turn_ends_the_flight_there() {
        let p = c182();
        let start = start_at(200.0);
        let m = manoeuvre(PI, 10.0);
        let tr = fly(
            &p,
            &Wind::Calm,
            start,
            &m,
            152.4,
            &options(SpeedPolicy::Optimal, Atmosphere::Isa),
        )
        .unwrap();
        assert!(!tr.turn_completed);
        assert!((tr.end.alt_m - 152.4).abs() < 1e-9);
        assert!(tr.end.heading_rad > 0.0 && tr.end.heading_rad < PI);
    }

    #[test]
    fn path_recording_starts_and_ends_at_the_states() {
        let p = c182();
        let opts = IntegratorOptions {
            record_path: true,
            ..IntegratorOptions::default()
        };
        let tr = fly(
            &p,
            &Wind::Calm,
            start(),
            &manoeuvre(1.0, 30.0),
            400.0,
            &opts,
        )
        .unwrap();
        assert_eq!(tr.path.first().map(|s| s.1), Some(start()));
        assert_eq!(tr.path.last().map(|s| s.1), Some(tr.end));
        assert!(tr
            .path
            .windows(2)
            .all(|w| w[1].0 > w[0].0 && w[1].0 - w[0].0 <= MAX_DT_S + 1e-12));
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let p = c182();
        let calm = Wind::Calm;
        let field = |e: IntegrateError| match e {
            IntegrateError::OutOfRange(OutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let ok = options(SpeedPolicy::Optimal, Atmosphere::Isa);
        let m = manoeuvre(1.0, 30.0);
        let nan_start = start_at(f64::NAN);
        assert_eq!(
            field(fly(&p, &calm, nan_start, &m, 0.0, &ok).unwrap_err()),
            "start.alt_m"
        );
        assert_eq!(
            field(fly(&p, &calm, start(), &m, 900.0, &ok).unwrap_err()),
            "floor_alt_m"
        );
        let big_dt = IntegratorOptions { dt_s: 0.6, ..ok };
        assert_eq!(
            field(fly(&p, &calm, start(), &m, 0.0, &big_dt).unwrap_err()),
            "dt_s"
        );
        let big_turn = Manoeuvre {
            angle_rad: 7.0,
            ..m
        };
        assert_eq!(
            field(fly(&p, &calm, start(), &big_turn, 0.0, &ok).unwrap_err()),
            "angle_rad"
        );
        let bad_rate = rolling(1.0, 30.0, 0.0);
        assert_eq!(
            field(fly(&p, &calm, start(), &bad_rate, 0.0, &ok).unwrap_err()),
            "roll_rate_rad_s"
        );
        let steep = manoeuvre(1.0, 80.0);
        assert!(matches!(
            fly(&p, &calm, start(), &steep, 0.0, &ok),
            Err(IntegrateError::Turn(_))
        ));
    }
}
