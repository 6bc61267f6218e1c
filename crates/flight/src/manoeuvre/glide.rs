//! Straight glides between two altitudes as altitude integrals (method §6 generalised, method §8,
//! eq 50).
//!
//! With altitude as the variable, dt/dh = 1/Vs_T(h) and dp/dh = V_ground(h)/Vs_T(h), the speed to
//! fly re-evaluated at every altitude. Uniform wind with σ ≡ 1 is method §6's closed form,
//! evaluated exactly; otherwise 8-point Gauss–Legendre per wind-profile segment (pieces ≤ 1500 m).
//! The fast path of footprint and reach: no allocation, a few dozen speed-to-fly solves per glide.
//!
//! With [`Physics::Energy`] the motion at each altitude ([`LegMotion`]) has the horizontal
//! airspeed √(V_T² − Vs²) and the sink Vs/(1 + (V_T/g)·d(w_h + V_T,cmd)/dh) (shear along the
//! heading plus the change of the speed to fly with the shear; see `physics.rs`).

use crate::aero::atmosphere::Atmosphere;
use crate::aero::physics::Physics;
use crate::aero::polar::Polar;
use crate::aero::speed_to_fly::{
    speed_to_fly, speed_to_fly_on_track, SpeedPolicy, SpeedToFlyError,
};
use crate::aero::wind::Wind;
use crate::numeric::gauss_legendre::{nodes, GL8};
use crate::numeric::out_of_range::OutOfRange;
use crate::Vec2;
use std::f64::consts::TAU;
use thiserror::Error;

/// Longest altitude piece integrated by one Gauss–Legendre rule (m).
const MAX_PIECE_M: f64 = 1500.0;

/// Half-width (m/s) of the central difference of the speed to fly in the wind along the shear.
pub const SPEED_SLOPE_DW_MPS: f64 = 0.2;

/// Lowest altitude accepted (m AMSL): below the Dead Sea shore with margin.
pub const MIN_ALT_M: f64 = -1000.0;

/// Highest altitude accepted (m AMSL): far above any gliding aircraft, inside the ISA model.
pub const MAX_ALT_M: f64 = 50_000.0;

/// `height_for_track_distance` gives up beyond this height loss (m): the target is out of reach of
/// any real glide and of the atmosphere model.
pub const MAX_HEIGHT_LOSS_M: f64 = 20_000.0;

/// A failed straight-glide computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GlideError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
    /// No speed to fly at some altitude of the glide (e.g. wind too strong).
    #[error(transparent)]
    SpeedToFly(#[from] SpeedToFlyError),
    /// The wind input itself is bad.
    #[error(transparent)]
    Wind(#[from] crate::aero::wind::WindError),
}

/// How straight legs are flown: speed policy, density model and physics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlideSettings {
    /// Best-glide speed (method §6, eq 34), speed to fly (method §4, §14.2) or a fixed EAS.
    pub policy: SpeedPolicy,
    /// ISA or σ ≡ 1.
    pub atmosphere: Atmosphere,
    /// Small-angle point mass or the energy-consistent model.
    pub physics: Physics,
}

impl GlideSettings {
    /// The small-angle glide of method §6/§8/§14.2 as written, at `policy` in `atmosphere`.
    pub fn small_angle(policy: SpeedPolicy, atmosphere: Atmosphere) -> GlideSettings {
        GlideSettings {
            policy,
            atmosphere,
            physics: Physics::SmallAngle,
        }
    }
}

/// Result of a straight glide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StraightGlide {
    /// Ground displacement, world east/north (m).
    pub ground: Vec2,
    /// Duration (s).
    pub time_s: f64,
}

/// The motion of a straight glide at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegMotion {
    /// Airspeed flown, EAS (m/s).
    pub v_eas_mps: f64,
    /// Airspeed flown, TAS (m/s).
    pub v_tas_mps: f64,
    /// Heading minus ground track (rad; 0 at constant heading).
    pub crab_rad: f64,
    /// Ground velocity, world east/north (m/s).
    pub ground_mps: Vec2,
    /// Rate of descent (m/s, > 0), the physics' sink factor included.
    pub sink_mps: f64,
}

impl LegMotion {
    /// Ground distance per metre of height lost (ground speed / sink).
    pub fn ground_glide_ratio(&self) -> f64 {
        self.ground_mps.norm() / self.sink_mps
    }
}

/// The speed to fly's TAS slope with altitude from the wind's shear, (1/√σ)·(∂V_E/∂w)·dw/dh
/// (1/s): zero unless the energy physics flies the speed to fly through a sheared wind (best
/// glide and a fixed speed do not follow the wind); else a
/// central difference of `v_eas_at(w)` over ±[`SPEED_SLOPE_DW_MPS`] along the shear. (The slope
/// from density alone, through v̂ ∝ √σ, is below 0.03 % of the sink and left out.)
fn commanded_slope(
    wind: &Wind,
    settings: &GlideSettings,
    alt_m: f64,
    v_eas_at: impl Fn(Vec2) -> Result<f64, GlideError>,
) -> Result<f64, GlideError> {
    let shear = wind.shear_at(alt_m);
    let rate = shear.norm();
    let wind_dependent = settings.policy == SpeedPolicy::Optimal;
    if !settings.physics.is_energy() || !wind_dependent || rate == 0.0 {
        return Ok(0.0);
    }
    let (w, dw) = (wind.at(alt_m), shear * (SPEED_SLOPE_DW_MPS / rate));
    let dv_dw = (v_eas_at(w + dw)? - v_eas_at(w - dw)?) / (2.0 * SPEED_SLOPE_DW_MPS);
    Ok(dv_dw * rate / settings.atmosphere.sigma(alt_m).sqrt())
}

/// The factor the shear's energy term multiplies the sink by at `alt_m` (method §9a, eq 75):
/// q = the shear along the heading flown `heading` plus the speed to fly's slope
/// ([`commanded_slope`], from `v_eas_at(w)`, the EAS flown in wind w at `alt_m`), at true
/// airspeed `v_tas_mps`; 1 without shear or with the small-angle physics.
pub fn shear_sink_factor(
    wind: &Wind,
    settings: &GlideSettings,
    alt_m: f64,
    heading: Vec2,
    v_tas_mps: f64,
    v_eas_at: impl Fn(Vec2) -> Result<f64, GlideError>,
) -> Result<f64, GlideError> {
    let slope = commanded_slope(wind, settings, alt_m, v_eas_at)?;
    let q = wind.shear_at(alt_m).dot(heading) + slope;
    Ok(settings.physics.sink_factor(v_tas_mps, q)?)
}

/// The direction a straight glide holds (rad, clockwise from true north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hold {
    /// A constant heading ψ, drifting with the wind (method §6).
    Heading(f64),
    /// A constant ground track χ, crabbing into the crosswind (method §14.2).
    Track(f64),
}

impl Hold {
    /// The angle held (rad).
    pub fn rad(self) -> f64 {
        match self {
            Hold::Heading(rad) | Hold::Track(rad) => rad,
        }
    }

    /// The same hold with its angle in [0, 2π).
    pub fn wrapped(self) -> Hold {
        match self {
            Hold::Heading(rad) => Hold::Heading(rad.rem_euclid(TAU)),
            Hold::Track(rad) => Hold::Track(rad.rem_euclid(TAU)),
        }
    }

    /// The input an error about the angle names.
    fn field(self) -> &'static str {
        match self {
            Hold::Heading(_) => "heading_rad",
            Hold::Track(_) => "track_rad",
        }
    }
}

/// The motion at `alt_m` holding `hold`, with the physics' terms. At a heading ψ: the speed to
/// fly for w_t = w·ĥ(ψ) (method §4), ground velocity V_h ĥ(ψ) + w. On a track χ (method §14.2):
/// the crosswind speed to fly, crab ψ − χ = −asin(w_c/V_h), ground speed w_t + √(V_h² − w_c²),
/// failing if that is not positive. The shear is taken along the heading flown.
pub fn motion(
    polar: &Polar,
    wind: &Wind,
    hold: Hold,
    alt_m: f64,
    settings: &GlideSettings,
) -> Result<LegMotion, GlideError> {
    let sigma = settings.atmosphere.sigma(alt_m);
    let speed_in = |w: Vec2| match hold {
        Hold::Heading(psi) => speed_to_fly(
            polar,
            sigma,
            w.dot(Vec2::heading(psi)),
            0.0,
            settings.policy,
        ),
        Hold::Track(chi) => speed_to_fly_on_track(polar, sigma, w, chi, settings.policy),
    };
    let w = wind.at(alt_m);
    let stf = speed_in(w)?;
    let along = Vec2::heading(hold.rad());
    let v_h = settings
        .physics
        .horizontal_tas_mps(stf.v_tas_mps, stf.sink_tas_mps);
    let (heading, crab_rad, ground_mps) = match hold {
        Hold::Heading(_) => (along, 0.0, along * v_h + w),
        Hold::Track(chi) => {
            let (tail, cross) = (w.dot(along), w.dot(Vec2::right_of(chi)));
            let ground_speed = tail + (v_h * v_h - cross * cross).max(0.0).sqrt();
            if !(stf.ground_speed_mps > 0.0 && v_h > cross.abs() && ground_speed > 0.0) {
                return Err(no_ground_speed(chi));
            }
            let crab_rad = -(cross / v_h).asin();
            (
                Vec2::heading(chi + crab_rad),
                crab_rad,
                along * ground_speed,
            )
        }
    };
    let factor = shear_sink_factor(wind, settings, alt_m, heading, stf.v_tas_mps, |w| {
        Ok(speed_in(w)?.v_eas_mps)
    })?;
    Ok(LegMotion {
        v_eas_mps: stf.v_eas_mps,
        v_tas_mps: stf.v_tas_mps,
        crab_rad,
        ground_mps,
        sink_mps: stf.sink_tas_mps * factor,
    })
}

/// Glide holding `hold` from `alt_from_m` down to `alt_to_m` with the physics of `settings`:
/// ∫ V_g/Vs dh and ∫ 1/Vs dh of [`motion`], drifting at a heading (method §6: V* from method §4
/// with w_t = w(h)·ĥ(ψ), ground velocity V_T ĥ(ψ) + w(h)) or crabbing on a track (method §14.2:
/// ground speed w_t + √(V² − w_c²), speed to fly with crosswind).
pub fn glide(
    polar: &Polar,
    wind: &Wind,
    hold: Hold,
    alt_from_m: f64,
    alt_to_m: f64,
    settings: &GlideSettings,
) -> Result<StraightGlide, GlideError> {
    check_inputs(wind, hold.field(), hold.rad(), alt_from_m, alt_to_m)?;
    // Per metre of height: the ground velocity (on a track, whose direction is fixed, the ground
    // speed alone) and time.
    let rates = |h: f64| -> Result<[f64; 3], GlideError> {
        let m = motion(polar, wind, hold, h, settings)?;
        let per_m = 1.0 / m.sink_mps;
        let [a, b] = match hold {
            Hold::Heading(_) => [m.ground_mps.x, m.ground_mps.y],
            Hold::Track(_) => [m.ground_mps.norm(), 0.0],
        };
        Ok([a * per_m, b * per_m, per_m])
    };
    let [a, b, time_s] = integrate(wind, settings.atmosphere, alt_to_m, alt_from_m, rates)?;
    let ground = match hold {
        Hold::Heading(_) => Vec2::new(a, b),
        Hold::Track(chi) => Vec2::heading(chi) * a,
    };
    Ok(StraightGlide { ground, time_s })
}

/// Height (m) lost gliding `distance_m` along ground track `track_rad` starting at `alt_from_m`
/// (the inverse of [`glide`] on a track, method §14.2): the h with
/// ∫_{alt_from − h}^{alt_from} V_g/Vs dh' = distance.
pub fn height_for_track_distance(
    polar: &Polar,
    wind: &Wind,
    track_rad: f64,
    alt_from_m: f64,
    distance_m: f64,
    settings: &GlideSettings,
) -> Result<f64, GlideError> {
    check_inputs(wind, "track_rad", track_rad, alt_from_m, alt_from_m)?;
    check_distance(distance_m)?;
    let ratio = |h: f64| -> Result<f64, GlideError> {
        Ok(motion(polar, wind, Hold::Track(track_rad), h, settings)?.ground_glide_ratio())
    };
    if wind.is_uniform() && settings.atmosphere == Atmosphere::SeaLevel {
        return Ok(distance_m / ratio(alt_from_m)?);
    }
    let piece_distance = |lo: f64, hi: f64| -> Result<f64, GlideError> {
        nodes(&GL8, lo, hi).try_fold(0.0, |acc, (h, w)| Ok(acc + w * ratio(h)?))
    };
    let floor = (alt_from_m - MAX_HEIGHT_LOSS_M).max(MIN_ALT_M);
    let mut hi = alt_from_m;
    let mut remaining = distance_m;
    while hi > floor {
        let lo = piece_below(wind, hi, floor);
        let piece = piece_distance(lo, hi)?;
        if piece >= remaining {
            // Newton on δ: ∫_{hi−δ}^{hi} ratio = remaining, derivative ratio(hi − δ) > 0.
            let mut delta = (hi - lo) * remaining / piece;
            for _ in 0..30 {
                let err = piece_distance(hi - delta, hi)? - remaining;
                let step = err / ratio(hi - delta)?;
                delta = (delta - step).clamp(0.0, hi - lo);
                if step.abs() < 1e-9 {
                    break;
                }
            }
            return Ok(alt_from_m - hi + delta);
        }
        remaining -= piece;
        hi = lo;
    }
    Err(beyond_reach(distance_m))
}

/// Refuse a distance that is not finite and ≥ 0.
fn check_distance(distance_m: f64) -> Result<(), GlideError> {
    if distance_m.is_finite() && distance_m >= 0.0 {
        return Ok(());
    }
    Err(GlideError::OutOfRange(OutOfRange {
        field: "distance_m",
        value: distance_m,
        allowed: "finite and ≥ 0",
    }))
}

/// A distance no glide within [`MAX_HEIGHT_LOSS_M`] and above [`MIN_ALT_M`] covers.
fn beyond_reach(distance_m: f64) -> GlideError {
    GlideError::OutOfRange(OutOfRange {
        field: "distance_m",
        value: distance_m,
        allowed: "coverable within 20 000 m of height loss and above −1000 m AMSL",
    })
}

/// The heights a glide holding one ground track loses over any ground distance from any start,
/// from one quadrature (method §14.11, eq 99): the altitudes are cut into fixed pieces (every
/// [`MAX_PIECE_M`] from 0 m and at the wind profile's knots), each sampled once, when a glide
/// first crosses it, at its eight Gauss–Legendre nodes; the ground glide ratio inside a piece is
/// the degree-7 polynomial through those samples, whose integral over the whole piece is the
/// Gauss–Legendre sum. Every distance is then a root of that polynomial's integral instead of a
/// new integration, and the pieces do not depend on the start, so glides from different starts
/// read the same samples. The heights agree with [`height_for_track_distance`] to the
/// quadrature's own error (test `the_glide_profile_is_the_integration`).
#[derive(Debug, Clone)]
pub struct TrackGlideProfile<'a> {
    polar: &'a Polar,
    wind: &'a Wind,
    settings: GlideSettings,
    track_rad: f64,
    /// The ground glide ratio when it is the same at every height (uniform wind, σ ≡ 1).
    uniform_ratio: Option<f64>,
    /// The pieces sampled so far.
    pieces: Vec<ProfilePiece>,
}

/// One altitude piece [lo, hi] of a [`TrackGlideProfile`]: the monomial coefficients, in
/// x = (h − mid)/half ∈ [−1, 1], of the polynomial through the ground glide ratio at its eight
/// Gauss–Legendre nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ProfilePiece {
    lo: f64,
    hi: f64,
    coeffs: [f64; 8],
}

impl ProfilePiece {
    /// The piece [lo, hi], from the glide ratio `ratio`.
    fn sample(
        lo: f64,
        hi: f64,
        ratio: impl Fn(f64) -> Result<f64, GlideError>,
    ) -> Result<Self, GlideError> {
        let mut x = [0.0; 8];
        for (i, &(a, _)) in GL8.iter().enumerate() {
            (x[3 - i], x[4 + i]) = (-a, a);
        }
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        // Newton's divided differences, then the Newton form expanded into monomials.
        let mut a = [0.0; 8];
        for (ai, xi) in a.iter_mut().zip(x) {
            *ai = ratio(mid + half * xi)?;
        }
        for j in 1..8 {
            for i in (j..8).rev() {
                a[i] = (a[i] - a[i - 1]) / (x[i] - x[i - j]);
            }
        }
        let mut coeffs = [0.0; 8];
        coeffs[0] = a[7];
        for k in (0..7).rev() {
            for i in (1..8).rev() {
                coeffs[i] = coeffs[i - 1] - x[k] * coeffs[i];
            }
            coeffs[0] = a[k] - x[k] * coeffs[0];
        }
        Ok(ProfilePiece { lo, hi, coeffs })
    }

    fn half(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }

    /// x of the height `h`.
    fn x_of(&self, h: f64) -> f64 {
        ((h - 0.5 * (self.lo + self.hi)) / self.half()).clamp(-1.0, 1.0)
    }

    /// The height at x.
    fn h_of(&self, x: f64) -> f64 {
        0.5 * (self.lo + self.hi) + self.half() * x
    }

    /// The polynomial's value at x.
    fn ratio(&self, x: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, c| acc * x + c)
    }

    /// Its antiderivative at x, zero at x = 0.
    fn integral(&self, x: f64) -> f64 {
        let mut s = 0.0;
        for (k, c) in self.coeffs.iter().enumerate().rev() {
            s = s * x + c / (k as f64 + 1.0);
        }
        s * x
    }

    /// The x ∈ [`x_end`, `x_top`] down to which `remaining_m` of ground is covered from `x_top`,
    /// `total_m` being the ground down to `x_end` (≥ `remaining_m`): Newton's method, kept inside
    /// a bracket of the root (bisecting when a step would leave it), to 1e-9 m of height.
    fn solve(&self, x_top: f64, x_end: f64, remaining_m: f64, total_m: f64) -> f64 {
        let half = self.half();
        let top = self.integral(x_top);
        let (mut lo, mut hi) = (x_end, x_top);
        let mut x = if total_m > 0.0 {
            x_top - (x_top - x_end) * (remaining_m / total_m)
        } else {
            x_end
        };
        for _ in 0..60 {
            let err = half * (top - self.integral(x)) - remaining_m;
            if err > 0.0 {
                lo = x;
            } else {
                hi = x;
            }
            let slope = half * self.ratio(x);
            let newton = x + err / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = (next - x) * half;
            x = next;
            if step.abs() < 1e-9 {
                break;
            }
        }
        x
    }
}

/// The fixed piece of a [`TrackGlideProfile`] that holds the heights just below `h` (lo < h ≤ hi):
/// between multiples of [`MAX_PIECE_M`] and the wind profile's knots.
fn profile_piece(wind: &Wind, h: f64) -> (f64, f64) {
    let k = (h / MAX_PIECE_M).ceil();
    let knots = wind.breakpoints_m();
    let hi = knots
        .iter()
        .copied()
        .find(|&z| z >= h)
        .map_or(k * MAX_PIECE_M, |z| z.min(k * MAX_PIECE_M));
    let lo = knots
        .iter()
        .rev()
        .copied()
        .find(|&z| z < h)
        .map_or((k - 1.0) * MAX_PIECE_M, |z| z.max((k - 1.0) * MAX_PIECE_M));
    (lo, hi)
}

/// The [`TrackGlideProfile`] of glides holding `track_rad` (method §14.11, eq 99), nothing
/// sampled yet.
pub fn track_glide_profile<'a>(
    polar: &'a Polar,
    wind: &'a Wind,
    track_rad: f64,
    settings: &GlideSettings,
) -> Result<TrackGlideProfile<'a>, GlideError> {
    check_inputs(wind, "track_rad", track_rad, 0.0, 0.0)?;
    let uniform_ratio = if wind.is_uniform() && settings.atmosphere == Atmosphere::SeaLevel {
        Some(motion(polar, wind, Hold::Track(track_rad), 0.0, settings)?.ground_glide_ratio())
    } else {
        None
    };
    Ok(TrackGlideProfile {
        polar,
        wind,
        settings: *settings,
        track_rad,
        uniform_ratio,
        pieces: Vec::new(),
    })
}

impl TrackGlideProfile<'_> {
    /// The ground track (rad).
    pub fn track_rad(&self) -> f64 {
        self.track_rad
    }

    /// Height (m) lost over `distance_m` of ground from `alt_from_m` (method §14.11, eq 99): what
    /// [`height_for_track_distance`] integrates, from the pieces sampled once.
    pub fn height_lost_m(&mut self, alt_from_m: f64, distance_m: f64) -> Result<f64, GlideError> {
        check_inputs(
            self.wind,
            "track_rad",
            self.track_rad,
            alt_from_m,
            alt_from_m,
        )?;
        check_distance(distance_m)?;
        if let Some(ratio) = self.uniform_ratio {
            return Ok(distance_m / ratio);
        }
        let floor = (alt_from_m - MAX_HEIGHT_LOSS_M).max(MIN_ALT_M);
        let (mut h, mut remaining) = (alt_from_m, distance_m);
        while h > floor {
            let p = self.piece(h)?;
            let end = floor.max(p.lo);
            let (x_top, x_end) = (p.x_of(h), p.x_of(end));
            let available = p.half() * (p.integral(x_top) - p.integral(x_end));
            if remaining <= available {
                let x = p.solve(x_top, x_end, remaining, available);
                return Ok(alt_from_m - p.h_of(x));
            }
            remaining -= available;
            h = end;
        }
        Err(beyond_reach(distance_m))
    }

    /// The piece holding the heights just below `h`, sampled now if not yet.
    fn piece(&mut self, h: f64) -> Result<ProfilePiece, GlideError> {
        let (lo, hi) = profile_piece(self.wind, h);
        if let Some(p) = self.pieces.iter().find(|p| p.lo == lo && p.hi == hi) {
            return Ok(*p);
        }
        let (polar, wind, track, settings) =
            (self.polar, self.wind, self.track_rad, &self.settings);
        let piece = ProfilePiece::sample(lo, hi, |h| {
            Ok(motion(polar, wind, Hold::Track(track), h, settings)?.ground_glide_ratio())
        })?;
        self.pieces.push(piece);
        Ok(piece)
    }
}

/// The lower end of the quadrature piece of [`height_for_track_distance`] that ends at `hi`: the
/// wind profile's next knot below, at most [`MAX_PIECE_M`] down and not below `floor`.
fn piece_below(wind: &Wind, hi: f64, floor: f64) -> f64 {
    let knot_below = wind
        .breakpoints_m()
        .iter()
        .rev()
        .copied()
        .find(|&k| k < hi)
        .unwrap_or(f64::NEG_INFINITY);
    knot_below.max(hi - MAX_PIECE_M).max(floor)
}

fn no_ground_speed(track_rad: f64) -> GlideError {
    GlideError::OutOfRange(OutOfRange {
        field: "track_rad",
        value: track_rad,
        allowed: "a track with positive ground speed in this wind",
    })
}

fn check_inputs(
    wind: &Wind,
    direction_field: &'static str,
    direction_rad: f64,
    alt_from_m: f64,
    alt_to_m: f64,
) -> Result<(), GlideError> {
    wind.validated()?;
    OutOfRange::all_finite([
        (direction_field, direction_rad),
        ("alt_from_m", alt_from_m),
        ("alt_to_m", alt_to_m),
    ])?;
    for (field, value) in [("alt_from_m", alt_from_m), ("alt_to_m", alt_to_m)] {
        if !(MIN_ALT_M..=MAX_ALT_M).contains(&value) {
            return Err(GlideError::OutOfRange(OutOfRange {
                field,
                value,
                allowed: "in [−1000, 50 000] m AMSL",
            }));
        }
    }
    if alt_to_m > alt_from_m {
        return Err(GlideError::OutOfRange(OutOfRange {
            field: "alt_to_m",
            value: alt_to_m,
            allowed: "≤ alt_from_m (a glide descends)",
        }));
    }
    Ok(())
}

/// ∫_{lo}^{hi} rates(h) dh: one evaluation when the integrand is constant (uniform wind, σ ≡ 1),
/// else 8-point Gauss–Legendre on each wind segment, split into pieces of at most [`MAX_PIECE_M`].
fn integrate(
    wind: &Wind,
    atmosphere: Atmosphere,
    lo: f64,
    hi: f64,
    rates: impl Fn(f64) -> Result<[f64; 3], GlideError>,
) -> Result<[f64; 3], GlideError> {
    let mut total = [0.0; 3];
    if hi <= lo {
        return Ok(total);
    }
    if wind.is_uniform() && atmosphere == Atmosphere::SeaLevel {
        let r = rates(hi)?;
        return Ok(r.map(|v| v * (hi - lo)));
    }
    let inside = wind
        .breakpoints_m()
        .iter()
        .copied()
        .filter(|&k| k > lo && k < hi);
    let mut seg_lo = lo;
    for seg_hi in inside.chain(std::iter::once(hi)) {
        let pieces = ((seg_hi - seg_lo) / MAX_PIECE_M).ceil().max(1.0);
        let step = (seg_hi - seg_lo) / pieces;
        // `pieces` is a small positive integer (altitudes are finite), so the cast is exact.
        for k in 0..pieces as usize {
            let a = seg_lo + step * k as f64;
            let b = if k + 1 == pieces as usize {
                seg_hi
            } else {
                a + step
            };
            for (h, w) in nodes(&GL8, a, b) {
                let r = rates(h)?;
                for (t, v) in total.iter_mut().zip(r) {
                    *t += w * v;
                }
            }
        }
        seg_lo = seg_hi;
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::physics::Physics;
    use crate::aero::wind::{from_met, WindKnot, WindProfile};
    use crate::manoeuvre::turn::{turn, Side, TurnModel};
    use crate::test_support::c182;
    use std::f64::consts::{FRAC_PI_2, PI};

    use crate::numeric::units::KT_MPS as KT;

    /// method §6 composition: turn (start frame) + straight glide at constant heading, with wind
    /// drift, σ = 1. Returns the end point (world, start at the origin, ψ0 = 0) and the total time.
    fn fig14(dpsi_rad: f64, wind: &Wind, policy: SpeedPolicy) -> (Vec2, f64) {
        let p = c182();
        let model = TurnModel::instant(10f64.to_radians());
        let side = Side::of_turn(dpsi_rad);
        let tr = turn(&p, &model, 1.0, dpsi_rad.abs(), side).unwrap();
        let h0 = 800.0;
        let h1 = h0 - tr.height_loss_m;
        let drift = wind.drift_constant_sink(h0, h1, tr.mean_sink_tas_mps());
        let g = glide(
            &p,
            wind,
            Hold::Heading(dpsi_rad),
            h1,
            152.4,
            &GlideSettings::small_angle(policy, Atmosphere::SeaLevel),
        )
        .unwrap();
        (
            Vec2::from_body(tr.end_body.x, tr.end_body.y, 0.0) + drift + g.ground,
            tr.time_s + g.time_s,
        )
    }

    fn assert_near(got: Vec2, x: f64, y: f64, tol: f64) {
        assert!(
            (got.x - x).abs() < tol && (got.y - y).abs() < tol,
            "got {got:?}, want ({x}, {y})"
        );
    }

    #[test]
    fn spec_row4_fig14_still_air() {
        let calm = Wind::Calm;
        let pol = SpeedPolicy::BestGlide;
        assert_near(fig14(0.0, &calm, pol).0, 0.0, 8660.4, 0.5);
        assert_near(fig14(FRAC_PI_2, &calm, pol).0, 7917.3, 1248.8, 0.5);
        assert_near(fig14(-FRAC_PI_2, &calm, pol).0, -7917.3, 1248.8, 0.5);
        let (e, _) = fig14(PI, &calm, pol);
        assert_near(e, 2497.6, -4676.6, 0.5);
        assert!((e.norm() - 5301.8).abs() < 0.5);
    }

    #[test]
    fn spec_row5_fig14_wind_270_10kt() {
        let wind = Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT));
        let pol = SpeedPolicy::BestGlide;
        let cases = [
            (0.0, 966.1, 8660.4, 8714.1, 187.8),
            (FRAC_PI_2, 8878.4, 1248.8, 8965.8, 186.8),
            (-FRAC_PI_2, -6956.2, 1248.8, 7067.4, 186.8),
            (PI, 3453.6, -4676.6, 5813.7, 185.8),
        ];
        for (dpsi, x, y, range, time) in cases {
            let (e, t) = fig14(dpsi, &wind, pol);
            assert_near(e, x, y, 0.5);
            assert!((e.norm() - range).abs() < 0.5, "{dpsi}: range {}", e.norm());
            assert!((t - time).abs() < 0.1, "{dpsi}: time {t}");
        }
    }

    #[test]
    fn sea_level_constant_wind_equals_closed_form_exactly() {
        // method §6: t_g = h/Vs*, ground = (V* ĥ + w) t_g with V* the quintic root for w_t
        // = w·ĥ(ψ).
        let p = c182();
        let w = from_met(200f64.to_radians(), 9.0);
        let psi = 1.1;
        let g = glide(
            &p,
            &Wind::Constant(w),
            Hold::Heading(psi),
            900.0,
            100.0,
            &GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::SeaLevel),
        )
        .unwrap();
        let stf = speed_to_fly(
            &p,
            1.0,
            w.dot(Vec2::heading(psi)),
            0.0,
            SpeedPolicy::Optimal,
        )
        .unwrap();
        let t = 800.0 / stf.sink_tas_mps;
        let exact = (Vec2::heading(psi) * stf.v_tas_mps + w) * t;
        assert!(
            (g.ground - exact).norm() < 1e-9,
            "{:?} vs {exact:?}",
            g.ground
        );
        assert!((g.time_s - t).abs() < 1e-12);
    }

    #[test]
    fn isa_still_air_distance_is_density_independent() {
        // method §6: still-air straight distance is G·Δh at any density; time scales with √σ.
        let p = c182();
        let bg = p.best_glide();
        let isa = glide(
            &p,
            &Wind::Calm,
            Hold::Heading(0.3),
            3000.0,
            0.0,
            &GlideSettings::small_angle(SpeedPolicy::BestGlide, Atmosphere::Isa),
        )
        .unwrap();
        assert!((isa.ground.norm() - bg.glide_ratio * 3000.0).abs() < 1e-6);
        // t = ∫ √σ(h) dh / Vs_io: compare with a fine midpoint sum.
        let n = 30_000;
        let exact: f64 = (0..n)
            .map(|i| crate::aero::atmosphere::sigma((f64::from(i) + 0.5) * 0.1).sqrt() * 0.1)
            .sum::<f64>()
            / bg.sink_eas_mps;
        assert!(
            (isa.time_s - exact).abs() < 1e-4 * exact,
            "{} vs {exact}",
            isa.time_s
        );
    }

    fn shear_profile() -> Wind {
        Wind::Profile(crate::test_support::profile(&[
            (100.0, 180.0, 2.0),
            (600.0, 250.0, 12.0),
            (1500.0, 300.0, 20.0),
        ]))
    }

    #[test]
    fn profile_glide_matches_fine_quadrature() {
        // Independent check: a 20 000-step midpoint sum of the same integrand.
        let p = c182();
        let wind = shear_profile();
        let psi = 2.0;
        let settings = GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::Isa);
        let g = glide(&p, &wind, Hold::Heading(psi), 2500.0, 50.0, &settings).unwrap();
        let n = 20_000;
        let dh = 2450.0 / f64::from(n);
        let mut sum = Vec2::ZERO;
        let mut t = 0.0;
        for i in 0..n {
            let h = 50.0 + (f64::from(i) + 0.5) * dh;
            let w = wind.at(h);
            let s = speed_to_fly(
                &p,
                crate::aero::atmosphere::sigma(h),
                w.dot(Vec2::heading(psi)),
                0.0,
                SpeedPolicy::Optimal,
            )
            .unwrap();
            sum += (Vec2::heading(psi) * s.v_tas_mps + w) * (dh / s.sink_tas_mps);
            t += dh / s.sink_tas_mps;
        }
        assert!((g.ground - sum).norm() < 0.05, "{:?} vs {sum:?}", g.ground);
        assert!((g.time_s - t).abs() < 1e-3);
    }

    #[test]
    fn track_glide_holds_the_track_and_inverse_round_trips() {
        let p = c182();
        for (wind, atm) in [
            (
                Wind::Constant(from_met(300f64.to_radians(), 10.0)),
                Atmosphere::SeaLevel,
            ),
            (shear_profile(), Atmosphere::Isa),
        ] {
            let chi = 0.4;
            let settings = GlideSettings::small_angle(SpeedPolicy::Optimal, atm);
            let g = glide(&p, &wind, Hold::Track(chi), 1800.0, 200.0, &settings).unwrap();
            assert!(g.ground.bearing() - chi < 1e-12);
            let h = height_for_track_distance(&p, &wind, chi, 1800.0, g.ground.norm(), &settings)
                .unwrap();
            assert!((h - 1600.0).abs() < 1e-6, "{atm:?}: {h}");
        }
    }

    /// A proptest run of `cases` cases from the fixed seed `seed` (the same inputs every run).
    fn seeded(cases: u32, seed: u64) -> proptest::prelude::ProptestConfig {
        proptest::prelude::ProptestConfig {
            cases,
            rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
            ..proptest::prelude::ProptestConfig::default()
        }
    }

    /// The proptests' wind profile: from `from_lo` at `speed_lo` at 200 m AMSL to `from_hi` at
    /// `speed_hi` at 2200 m.
    fn two_knots(from_lo: f64, speed_lo: f64, from_hi: f64, speed_hi: f64) -> Wind {
        Wind::Profile(
            WindProfile::new(&[
                WindKnot {
                    alt_m: 200.0,
                    from_rad: from_lo,
                    speed_mps: speed_lo,
                },
                WindKnot {
                    alt_m: 2200.0,
                    from_rad: from_hi,
                    speed_mps: speed_hi,
                },
            ])
            .unwrap(),
        )
    }

    proptest::proptest! {
        #![proptest_config(seeded(48, 11))]
        /// `height_for_track_distance` inverts `glide` for any track, start and wind profile.
        #[test]
        fn height_for_distance_inverts_track_glide(
            chi in 0.0f64..std::f64::consts::TAU,
            h0 in 300.0f64..4000.0,
            frac in 0.05f64..0.95,
            from_lo in 0.0f64..std::f64::consts::TAU,
            from_hi in 0.0f64..std::f64::consts::TAU,
            speed_lo in 0.0f64..15.0,
            speed_hi in 0.0f64..25.0,
        ) {
            let p = c182();
            let wind = two_knots(from_lo, speed_lo, from_hi, speed_hi);
            let h1 = h0 * (1.0 - frac);
            let g = glide(&p, &wind, Hold::Track(chi), h0, h1, &GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::Isa)).unwrap();
            let lost = height_for_track_distance(&p, &wind, chi, h0, g.ground.norm(), &GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::Isa))
                .unwrap();
            proptest::prop_assert!((lost - (h0 - h1)).abs() < 1e-6, "lost {} want {}", lost, h0 - h1);
        }
    }

    proptest::proptest! {
        #![proptest_config(seeded(64, 12))]
        /// One profile serves every start and distance: the heights it gives are those of the
        /// forward glide to each height (`glide` on the track) and of a fresh integration
        /// (`height_for_track_distance`) to a micrometre, for any track, start, wind profile,
        /// policy, density model and physics, across knots and pieces; and a profile that
        /// sampled nothing before gives the same, to the bit.
        #[test]
        fn the_glide_profile_is_the_integration(
            chi in 0.0f64..std::f64::consts::TAU,
            h0 in 300.0f64..4500.0,
            from_lo in 0.0f64..std::f64::consts::TAU,
            from_hi in 0.0f64..std::f64::consts::TAU,
            speed_lo in 0.0f64..15.0,
            speed_hi in 0.0f64..25.0,
            kind in 0usize..4,
            energy in proptest::bool::ANY,
        ) {
            let p = c182();
            let wind = match kind {
                0 => Wind::Calm,
                1 => Wind::Constant(from_met(from_lo, speed_lo)),
                _ => two_knots(from_lo, speed_lo, from_hi, speed_hi),
            };
            let settings = GlideSettings {
                policy: if kind == 3 { SpeedPolicy::BestGlide } else { SpeedPolicy::Optimal },
                atmosphere: if kind == 1 && !energy { Atmosphere::SeaLevel } else { Atmosphere::Isa },
                physics: if energy { Physics::ENERGY } else { Physics::SmallAngle },
            };
            let mut profile = track_glide_profile(&p, &wind, chi, &settings).unwrap();
            for (frac, start) in [(0.9, 1.0), (0.02, 0.97), (0.5, 1.0), (0.31, 0.61), (0.77, 0.999), (0.0, 0.5)] {
                let from = h0 * start;
                let h1 = from * (1.0 - frac);
                let d = glide(&p, &wind, Hold::Track(chi), from, h1, &settings).unwrap().ground.norm();
                let lost = profile.height_lost_m(from, d).unwrap();
                let fresh = height_for_track_distance(&p, &wind, chi, from, d, &settings).unwrap();
                proptest::prop_assert!((lost - (from - h1)).abs() < 1e-6, "lost {} want {}", lost, from - h1);
                proptest::prop_assert!((lost - fresh).abs() < 1e-6, "lost {} fresh {}", lost, fresh);
                // A profile that has sampled nothing yet reads the same samples.
                let mut own = track_glide_profile(&p, &wind, chi, &settings).unwrap();
                proptest::prop_assert_eq!(own.height_lost_m(from, d).unwrap(), lost);
            }
            proptest::prop_assert!(profile.height_lost_m(h0, -1.0).is_err());
            let far = height_for_track_distance(&p, &wind, chi, h0, 1e9, &settings);
            proptest::prop_assert_eq!(profile.height_lost_m(h0, 1e9).is_err(), far.is_err());
        }
    }

    /// A tailwind toward north growing linearly with height: 2 m/s at 0 m, 12 m/s at 2000 m
    /// (c = 0.005 /s).
    fn linear_tail_shear() -> Wind {
        let knot = |alt_m, speed_mps| WindKnot {
            alt_m,
            from_rad: PI,
            speed_mps,
        };
        Wind::Profile(WindProfile::new(&[knot(0.0, 2.0), knot(2000.0, 12.0)]).unwrap())
    }

    #[test]
    fn energy_glide_in_constant_shear_is_the_closed_form() {
        // Heading 000 at best glide, σ ≡ 1, from 1500 to 100 m. Sink Vs/k, k = 1 + (V/g)c, so
        // t = kΔh/Vs and y = (k/Vs)(√(V² − Vs²)Δh + ∫w dh), ∫_{100}^{1500}(2 + 0.005h)dh = 8400.
        let p = c182();
        let bg = p.best_glide();
        let (v, vs) = (bg.v_eas_mps, bg.sink_eas_mps);
        let settings = GlideSettings {
            policy: SpeedPolicy::BestGlide,
            atmosphere: Atmosphere::SeaLevel,
            physics: Physics::ENERGY,
        };
        let fly = |settings: &GlideSettings| {
            glide(
                &p,
                &linear_tail_shear(),
                Hold::Heading(0.0),
                1500.0,
                100.0,
                settings,
            )
            .unwrap()
        };
        let g = fly(&settings);
        let k = 1.0 + v / crate::numeric::units::G0 * 0.005;
        let want_t = k * 1400.0 / vs;
        let want_y = k / vs * ((v * v - vs * vs).sqrt() * 1400.0 + 8400.0);
        assert!(
            (g.time_s - want_t).abs() < 1e-9 * want_t,
            "{} vs {want_t}",
            g.time_s
        );
        assert!(
            (g.ground.y - want_y).abs() < 1e-9 * want_y,
            "{} vs {want_y}",
            g.ground.y
        );
        assert!(g.ground.x.abs() < 1e-9);
        // Descending out of the tailwind raises the airspeed: k > 1 buys 2.35 % of range,
        // cos γ costs 0.28 %.
        let small = fly(&GlideSettings::small_angle(
            SpeedPolicy::BestGlide,
            Atmosphere::SeaLevel,
        ));
        assert!((small.ground.y - (v * 1400.0 + 8400.0) / vs).abs() < 1e-6);
    }

    #[test]
    fn energy_sink_includes_the_speed_to_flys_change_with_the_shear() {
        // method §4 quintic p(V̂, v̂) = 0, σ = 1: dV̂/dv̂ = −(1.5V̂⁴ − 0.5)/(5V̂⁴ + 6v̂V̂³ − 1),
        // and with v̂ = w_t/V_io, dV_E/dh = (dV̂/dv̂)·c. The sink is Vs(V*)/(1 + (V*/g)(c
        // + dV_E/dh)).
        let p = c182();
        let settings = GlideSettings {
            policy: SpeedPolicy::Optimal,
            atmosphere: Atmosphere::SeaLevel,
            physics: Physics::ENERGY,
        };
        let wind = linear_tail_shear();
        let c = 0.005;
        for h in [150.0, 900.0, 1800.0] {
            let m = motion(&p, &wind, Hold::Heading(0.0), h, &settings).unwrap();
            let w_t = 2.0 + c * h;
            let stf = speed_to_fly(&p, 1.0, w_t, 0.0, SpeedPolicy::Optimal).unwrap();
            let v_io = p.best_glide().v_eas_mps;
            let (x, vh) = (stf.v_eas_mps / v_io, w_t / v_io);
            let dx_dvh = -(1.5 * x.powi(4) - 0.5) / (5.0 * x.powi(4) + 6.0 * vh * x.powi(3) - 1.0);
            let q = c + dx_dvh * c;
            let want = stf.sink_tas_mps / (1.0 + stf.v_tas_mps / crate::numeric::units::G0 * q);
            assert!(
                (m.sink_mps - want).abs() < 1e-6 * want,
                "{h}: {} vs {want}",
                m.sink_mps
            );
            assert!(dx_dvh < -0.15 && dx_dvh > -0.3, "{dx_dvh}");
        }
    }

    #[test]
    fn track_glide_in_pure_crosswind_crabs() {
        // Crosswind only: ground speed √(V² − w_c²) at the crosswind speed to fly.
        let p = c182();
        let wind = Wind::Constant(Vec2::new(8.0, 0.0));
        let g = glide(
            &p,
            &wind,
            Hold::Track(0.0),
            1000.0,
            0.0,
            &GlideSettings::small_angle(SpeedPolicy::BestGlide, Atmosphere::SeaLevel),
        )
        .unwrap();
        let bg = p.best_glide();
        let ground_speed = (bg.v_eas_mps.powi(2) - 64.0).sqrt();
        assert!((g.ground.y - ground_speed * 1000.0 / bg.sink_eas_mps).abs() < 1e-6);
        assert!(g.ground.x.abs() < 1e-9);
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let p = c182();
        let calm = Wind::Calm;
        let settings = GlideSettings::small_angle(SpeedPolicy::Optimal, Atmosphere::Isa);
        let field = |e: GlideError| match e {
            GlideError::OutOfRange(OutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let heading =
            |wind: &Wind, from: f64| glide(&p, wind, Hold::Heading(0.0), from, 0.0, &settings);
        let height =
            |distance: f64| height_for_track_distance(&p, &calm, 0.0, 100.0, distance, &settings);
        let nan_heading = glide(&p, &calm, Hold::Heading(f64::NAN), 900.0, 0.0, &settings);
        let upward = glide(&p, &calm, Hold::Track(0.0), 100.0, 200.0, &settings);
        assert_eq!(field(nan_heading.unwrap_err()), "heading_rad");
        assert_eq!(
            field(heading(&calm, f64::INFINITY).unwrap_err()),
            "alt_from_m"
        );
        assert_eq!(field(upward.unwrap_err()), "alt_to_m");
        assert_eq!(field(heading(&calm, 1e300).unwrap_err()), "alt_from_m");
        assert_eq!(field(height(-5.0).unwrap_err()), "distance_m");
        assert_eq!(field(height(1e9).unwrap_err()), "distance_m");
        let gale = Wind::Constant(Vec2::new(0.0, -45.0));
        assert!(matches!(
            heading(&gale, 900.0),
            Err(GlideError::SpeedToFly(
                SpeedToFlyError::WindTooStrong { .. }
            ))
        ));
        assert!(matches!(
            heading(&Wind::Constant(Vec2::new(f64::NAN, 0.0)), 900.0),
            Err(GlideError::Wind(_))
        ));
    }
}
