//! One straight-glide table per aircraft (and model and glide speed) for every constant wind:
//! the σ-normalised table (method §14.18, eq 91).
//!
//! At density ratio σ the true-airspeed polar is the sea-level one scaled: V_T = V_E/√σ and
//! Vs_T = Vs_E/√σ (method §1). A glide holding ground track χ in a constant wind with tail and
//! cross components (w_t, w_c) then has, with every speed multiplied by √σ,
//!
//!   g = (w_t + √(V_h² − w_c²)) / Vs_T = (w_t√σ + √(V_hE² − (w_c√σ)²)) / Vs_E,
//!   crab = −asin(w_c/V_h) = −asin(w_c√σ / V_hE),
//!
//! (V_h the horizontal airspeed, V_hE = V_h√σ the same of the sea-level polar; method §14.18,
//! eq 91), and the
//! speed to fly that maximises g at σ maximises the sea-level expression at the scaled wind: the
//! ground glide ratio, the crab angle and the EAS flown at altitude h depend on the wind only
//! through (w_t√σ(h), w_c√σ(h)). A constant wind has no shear, so the energy physics adds no sink
//! term (method §9a). So one table over the normalised components (τ, κ) = (w_t, w_c)·√σ,
//! solved at sea level, serves every constant wind at every altitude; a query reads it along
//! its track, and integrates g over height per 100 m layer (Simpson, as the per-wind table).

use crate::aero::atmosphere::Atmosphere;
use crate::aero::wind::Wind;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::glide::{
    motion, shear_sink_factor, GlideError, GlideSettings, Hold, MIN_ALT_M,
};
use crate::numeric::out_of_range::OutOfRange;
use crate::numeric::vec2::Vec2;
use crate::table::fingerprint::{TableFingerprint, TableMismatch};
use crate::table::glide_table::{EnvelopeError, GlideTable, TableGrid, TrackGlide};
use crate::table::TrackGlides;

/// Normalised wind nodes per best-glide speed: the spacing is V_io/100 (0.46 m/s for the C182,
/// 0.12 m/s for a small UAS), so the interpolation error is the same fraction of every polar.
pub const NODES_PER_BEST_GLIDE: f64 = 100.0;
/// Largest spread of a cell's four airspeeds, in node spacings, that is interpolated: the speed
/// to fly moves by under half a spacing per spacing of wind where it is smooth, and a wider
/// spread is a jump between two near-equal optima of a flat polar, which interpolation would
/// smear (up to 5 m of the exit speed change's height).
const SMOOTH_SPREAD_STEPS: f64 = 2.0;
/// Height of one integration layer, m (the standard per-wind table's).
const LAYER_M: f64 = 100.0;

/// The sea-level glide of every normalised wind (τ, κ) on a square grid; see the module docs.
#[derive(Debug, Clone)]
pub struct SigmaTable {
    /// Nodes per axis: τ and κ run over `-half·step ..= half·step`.
    half: usize,
    /// Node spacing, m/s.
    step_mps: f64,
    /// The normalised descent, solved exactly where the grid cannot be interpolated.
    descent: Descent,
    /// `[g, crab, v_eas]` per node, row-major in τ then κ; NaN where the track cannot be held.
    nodes: Vec<[f64; 3]>,
    /// The descent the table serves, with its wind and atmosphere taken out.
    fingerprint: TableFingerprint,
}

/// The descent with the inputs a σ-normalised table does not depend on set to fixed values.
fn normalised(descent: &Descent) -> Descent {
    Descent {
        wind: Wind::Calm,
        atmosphere: Atmosphere::SeaLevel,
        ..descent.clone()
    }
}

impl SigmaTable {
    /// The table of `descent`'s polar, speed policy and physics (its wind is not used) for
    /// every constant wind up to `max_wind_mps` at every altitude down to [`MIN_ALT_M`] in its
    /// atmosphere (normalised components up to `max_wind_mps`·√σ(MIN_ALT_M)): one sea-level
    /// crab-to-track speed to fly per node (`glide::motion`). Only the nodes of a cell a
    /// wind of that strength can fall in are solved (the rest are read exactly, see
    /// [`Self::at`]), and a crosswind from the right mirrors one from the left (the same glide
    /// ratio and airspeed, the opposite crab).
    pub fn for_descent(descent: &Descent, max_wind_mps: f64) -> Self {
        let bound_mps = max_wind_mps.max(0.0) * descent.atmosphere.sigma(MIN_ALT_M).sqrt();
        let step_mps = descent.polar.best_glide().v_eas_mps / NODES_PER_BEST_GLIDE;
        let half = (bound_mps / step_mps).ceil() as usize + 1;
        let n = 2 * half + 1;
        let mut table = SigmaTable {
            half,
            step_mps,
            descent: normalised(descent),
            nodes: Vec::with_capacity(n * n),
            fingerprint: TableFingerprint::of(&normalised(descent)),
        };
        let reach_mps = bound_mps + 2.0 * step_mps;
        table.nodes.resize(n * n, [f64::NAN; 3]);
        for i in 0..n {
            let tau = (i as f64 - half as f64) * step_mps;
            for j in half..n {
                let kappa = (j - half) as f64 * step_mps;
                if tau.hypot(kappa) > reach_mps {
                    break;
                }
                let node = table.solve(tau, kappa).map_or([f64::NAN; 3], |g| {
                    [g.ground_glide_ratio, g.crab_rad, g.v_eas_mps]
                });
                table.nodes[i * n + j] = node;
                table.nodes[i * n + 2 * half - j] = [node[0], -node[1], node[2]];
            }
        }
        table
    }

    /// The sea-level crab-to-track speed to fly in the normalised wind (τ, κ), solved
    /// (`glide::motion`); `None` where the track cannot be held.
    fn solve(&self, tau_mps: f64, kappa_mps: f64) -> Option<TrackGlide> {
        let settings = GlideSettings {
            policy: self.descent.policy,
            atmosphere: Atmosphere::SeaLevel,
            physics: self.descent.physics,
        };
        // Track north: the tailwind is the wind's north component, the crosswind (from the
        // left, toward the right) its east one.
        let wind = Wind::Constant(Vec2::new(kappa_mps, tau_mps));
        motion(&self.descent.polar, &wind, Hold::Track(0.0), 0.0, &settings)
            .ok()
            .filter(|m| m.sink_mps > 0.0)
            .map(|m| TrackGlide {
                ground_glide_ratio: m.ground_glide_ratio(),
                crab_rad: m.crab_rad,
                v_eas_mps: m.v_eas_mps,
            })
    }

    /// The glide holding `track_rad` at `alt_m` in `descent`'s wind, whatever its shape, read
    /// at the height's own wind (method §14.18, eqs 91, 96): the constant-wind glide at
    /// (w_t, w_c)(h)·√σ(h), its sink times the shear's energy term (method §9a, eq 75) with
    /// the speed to fly's slope from the table's airspeeds at w ± δw. `descent` must be one
    /// the table serves ([`Self::check`]).
    pub fn glide_aloft(&self, descent: &Descent, track_rad: f64, alt_m: f64) -> Option<TrackGlide> {
        let (ahead, right) = (Vec2::heading(track_rad), Vec2::right_of(track_rad));
        let root_sigma = descent.atmosphere.sigma(alt_m).sqrt();
        let read = |w: Vec2| self.at(w.dot(ahead) * root_sigma, w.dot(right) * root_sigma);
        let glide = read(descent.wind.at(alt_m))?;
        if descent.wind.is_uniform() {
            return Some(glide);
        }
        let heading = Vec2::heading(track_rad + glide.crab_rad);
        let v_tas_mps = glide.v_eas_mps / root_sigma;
        let v_eas_at = |w| {
            read(w)
                .map(|g| g.v_eas_mps)
                .ok_or(GlideError::OutOfRange(OutOfRange {
                    field: "wind along the shear",
                    value: w.norm(),
                    allowed: "a wind the track can be held in",
                }))
        };
        let settings = descent.settings();
        let factor = shear_sink_factor(
            &descent.wind,
            &settings,
            alt_m,
            heading,
            v_tas_mps,
            v_eas_at,
        )
        .ok()?;
        Some(TrackGlide {
            ground_glide_ratio: glide.ground_glide_ratio / factor,
            ..glide
        })
    }

    /// The glide table of `descent` (any wind: a profile's, for one) with every node read off
    /// this table ([`Self::glide_aloft`], method §14.18, eq 96) instead of solved: a few
    /// milliseconds where [`GlideTable::for_descent`] takes tens. Fails if the table does not
    /// serve `descent` ([`Self::check`]).
    pub fn glide_table(
        &self,
        descent: &Descent,
        grid: TableGrid,
    ) -> Result<GlideTable, EnvelopeError> {
        self.check(descent)?;
        GlideTable::of_glides(descent, grid, |chi, h| self.glide_aloft(descent, chi, h))
    }

    /// `Ok` when the table serves `descent`'s straight glides (its polar, speed policy and
    /// physics; the wind must be constant or calm, which [`ConstantWindGlides::new`] takes).
    pub fn check(&self, descent: &Descent) -> Result<(), TableMismatch> {
        self.fingerprint.check_glides(&normalised(descent))
    }

    /// Bytes of the node array (the polar it keeps is a few hundred more).
    pub fn heap_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<[f64; 3]>()
    }

    /// The glide at normalised wind (τ, κ), bilinear between nodes; solved exactly outside
    /// the grid, next to a node where the track cannot be held (the edge of the winds a glide
    /// can hold its track in, which interpolation would move) and in a cell where the speed to
    /// fly jumps ([`SMOOTH_SPREAD_STEPS`]); `None` where the track cannot be held.
    pub fn at(&self, tau_mps: f64, kappa_mps: f64) -> Option<TrackGlide> {
        let n = 2 * self.half + 1;
        let u = tau_mps / self.step_mps + self.half as f64;
        let v = kappa_mps / self.step_mps + self.half as f64;
        if !(u >= 0.0 && v >= 0.0 && u < (n - 1) as f64 && v < (n - 1) as f64) {
            return self.solve(tau_mps, kappa_mps);
        }
        let (i, j) = (u.floor() as usize, v.floor() as usize);
        let (s, t) = (u - i as f64, v - j as f64);
        let node = |a: usize, b: usize| self.nodes[a * n + b];
        let (a, b, c, d) = (
            node(i, j),
            node(i, j + 1),
            node(i + 1, j),
            node(i + 1, j + 1),
        );
        let mix = |k: usize| {
            let lo = a[k] + t * (b[k] - a[k]);
            let hi = c[k] + t * (d[k] - c[k]);
            lo + s * (hi - lo)
        };
        let g = mix(0);
        let airspeeds = [a[2], b[2], c[2], d[2]];
        let spread = airspeeds.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
            - airspeeds.iter().fold(f64::INFINITY, |m, &v| m.min(v));
        if !(g.is_finite() && spread <= SMOOTH_SPREAD_STEPS * self.step_mps) {
            return self.solve(tau_mps, kappa_mps);
        }
        Some(TrackGlide {
            ground_glide_ratio: g,
            crab_rad: mix(1),
            v_eas_mps: mix(2),
        })
    }
}

/// A σ-normalised table read under one constant wind (method §14.18, eq 91): the straight glides of a
/// descent in that wind, in the atmosphere's σ(h), as the table solver reads them.
#[derive(Debug, Clone)]
pub struct ConstantWindGlides<'a> {
    table: &'a SigmaTable,
    wind: Vec2,
    atmosphere: Atmosphere,
    crab_slope_max: f64,
}

impl<'a> ConstantWindGlides<'a> {
    /// `table` under `descent`'s wind and atmosphere; `None` unless the wind is constant (or
    /// calm) and the table is the descent's ([`SigmaTable::check`]).
    pub fn new(table: &'a SigmaTable, descent: &Descent) -> Option<Self> {
        let wind = match descent.wind {
            Wind::Calm => Vec2::ZERO,
            Wind::Constant(w) => w,
            Wind::Profile(_) => return None,
        };
        table.check(descent).ok()?;
        let mut glides = ConstantWindGlides {
            table,
            wind,
            atmosphere: descent.atmosphere,
            crab_slope_max: 0.0,
        };
        // |∂crab/∂χ| on 1° steps at the bottom (the largest √σ, the strongest normalised wind)
        // and at sea level, with a quarter added for what lies between the samples. Each
        // track's wind components serve both heights and each sample both of its steps.
        let step = 1f64.to_radians();
        let winds: Vec<(f64, f64)> = (0..=360)
            .map(|k| glides.track_wind(f64::from(k) * step))
            .collect();
        let mut slope = 0.0f64;
        for h in [MIN_ALT_M, 0.0] {
            let root_sigma = glides.atmosphere.sigma(h).sqrt();
            let crabs: Vec<f64> = winds
                .iter()
                .map(|&(tail, cross)| {
                    let g = table.at(tail * root_sigma, cross * root_sigma);
                    g.map_or(0.0, |g| g.crab_rad)
                })
                .collect();
            for pair in crabs.windows(2) {
                slope = slope.max((pair[1] - pair[0]).abs() / step);
            }
        }
        glides.crab_slope_max = 1.25 * slope;
        Some(glides)
    }

    /// The glide holding `track_rad` at `alt_m`; `None` where it cannot be held.
    pub fn glide(&self, track_rad: f64, alt_m: f64) -> Option<TrackGlide> {
        self.glide_on(self.track_wind(track_rad), alt_m)
    }

    /// The wind's (tailwind, right crosswind) components along `track_rad` (m/s), before the
    /// √σ scaling: computed once per track, not once per altitude read.
    fn track_wind(&self, track_rad: f64) -> (f64, f64) {
        let (s, c) = track_rad.sin_cos();
        (
            self.wind.dot(Vec2 { x: s, y: c }),
            self.wind.dot(Vec2 { x: c, y: -s }),
        )
    }

    /// The glide at `alt_m` under a track's wind components ([`Self::track_wind`]), read at the
    /// normalised wind (tail·√σ, cross·√σ) (method §14.18, eq 91).
    fn glide_on(&self, (tail_mps, cross_mps): (f64, f64), alt_m: f64) -> Option<TrackGlide> {
        let root_sigma = self.atmosphere.sigma(alt_m).sqrt();
        self.table.at(tail_mps * root_sigma, cross_mps * root_sigma)
    }

    /// Ground distance per metre of height at `alt_m` under a track's wind components.
    fn ratio_on(&self, wind: (f64, f64), alt_m: f64) -> Option<f64> {
        self.glide_on(wind, alt_m).map(|g| g.ground_glide_ratio)
    }

    /// Simpson's rule for the ground distance of the layer from `hi` down to `lo`, given the
    /// ratio already read at `hi`; also returns the ratio at `lo`, the next layer's top.
    fn layer_from(&self, wind: (f64, f64), hi: f64, g_hi: f64, lo: f64) -> Option<(f64, f64)> {
        let g_mid = self.ratio_on(wind, 0.5 * (hi + lo))?;
        let g_lo = self.ratio_on(wind, lo)?;
        Some(((hi - lo) * (g_hi + 4.0 * g_mid + g_lo) / 6.0, g_lo))
    }
}

impl TrackGlides for ConstantWindGlides<'_> {
    /// Ground distance per metre of height holding `track_rad` at `alt_m` (0 where it cannot
    /// be held, as [`crate::table::glide_table::GlideTable::ground_glide_ratio`]).
    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.glide(track_rad, alt_m)
            .map_or(0.0, |g| g.ground_glide_ratio)
    }

    /// Crab angle holding `track_rad` at `alt_m` (rad; 0 where it cannot be held).
    fn crab_rad(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.glide(track_rad, alt_m).map_or(0.0, |g| g.crab_rad)
    }

    /// Airspeed flown holding `track_rad` at `alt_m` (EAS, m/s; 0 where it cannot be held).
    fn v_eas_mps(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.glide(track_rad, alt_m).map_or(0.0, |g| g.v_eas_mps)
    }

    /// Largest |∂crab/∂χ| of this wind (sampled, with a margin): bounds how fast the heading
    /// that holds a track turns as the track does.
    fn crab_slope_max(&self) -> f64 {
        self.crab_slope_max
    }

    /// Ground distance covered along `track_rad` gliding from `alt_from_m` down to `alt_to_m`
    /// (Simpson per layer of at most 100 m); `None` if it cannot be held on the way or
    /// `alt_to_m > alt_from_m`.
    fn distance_m(&self, track_rad: f64, alt_from_m: f64, alt_to_m: f64) -> Option<f64> {
        if !(alt_from_m >= alt_to_m && track_rad.is_finite() && alt_to_m.is_finite()) {
            return None;
        }
        let layers = ((alt_from_m - alt_to_m) / LAYER_M).ceil().max(1.0);
        let dh = (alt_from_m - alt_to_m) / layers;
        let wind = self.track_wind(track_rad);
        // Each layer's bottom is read once and is the next layer's top.
        let mut g_hi = self.ratio_on(wind, alt_from_m)?;
        let mut total = 0.0;
        for k in 0..layers as usize {
            let hi = alt_from_m - dh * k as f64;
            let (layer, g_lo) = self.layer_from(wind, hi, g_hi, (hi - dh).max(alt_to_m))?;
            total += layer;
            g_hi = g_lo;
        }
        Some(total)
    }

    /// The altitude at which a straight glide along `track_rad` from `alt_from_m` has covered
    /// `distance_m` of ground ([`Self::distance_m`] inverted: 100 m layers down to the last,
    /// then two Newton steps in it); `None` below [`MIN_ALT_M`] or where the track cannot be
    /// held.
    fn end_alt_m(&self, track_rad: f64, alt_from_m: f64, distance_m: f64) -> Option<f64> {
        if !(distance_m >= 0.0 && track_rad.is_finite() && alt_from_m.is_finite()) {
            return None;
        }
        let wind = self.track_wind(track_rad);
        let (mut hi, mut left) = (alt_from_m, distance_m);
        let mut g_hi = self.ratio_on(wind, hi)?;
        loop {
            let lo = (hi - LAYER_M).max(MIN_ALT_M);
            if lo >= hi {
                return None;
            }
            let (layer, g_lo) = self.layer_from(wind, hi, g_hi, lo)?;
            if layer >= left {
                // Within this layer: start from the mean ratio, correct with the local one.
                let mut x = hi - left * (hi - lo) / layer.max(f64::MIN_POSITIVE);
                for _ in 0..2 {
                    let (covered, g) = self.layer_from(wind, hi, g_hi, x)?;
                    if g <= 0.0 {
                        return None;
                    }
                    x = (x - (left - covered) / g).clamp(lo, hi);
                }
                return Some(x);
            }
            left -= layer;
            hi = lo;
            g_hi = g_lo;
        }
    }

    /// `Ok` when these glides are `descent`'s: its polar, policy and physics are the table's,
    /// and its wind and atmosphere are these.
    fn check_glides(&self, descent: &Descent) -> Result<(), TableMismatch> {
        self.table.check(descent)?;
        let same_wind = match descent.wind {
            Wind::Calm => self.wind == Vec2::ZERO,
            Wind::Constant(w) => w == self.wind,
            Wind::Profile(_) => false,
        };
        if !same_wind {
            return Err(TableMismatch { differs: "wind" });
        }
        if descent.atmosphere != self.atmosphere {
            return Err(TableMismatch {
                differs: "atmosphere",
            });
        }
        Ok(())
    }

    fn floor_alt_m(&self) -> f64 {
        MIN_ALT_M
    }

    fn layer_m(&self) -> f64 {
        LAYER_M
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::physics::Physics;
    use crate::aero::speed_to_fly::SpeedPolicy;
    use crate::aero::wind::from_met;
    use crate::manoeuvre::glide::glide;
    use crate::manoeuvre::turn::TurnModel;
    use crate::test_support::{c182, c182_descent};

    fn descent(wind: Wind, policy: SpeedPolicy) -> Descent {
        Descent {
            turn_model: TurnModel::instant(45f64.to_radians()),
            policy,
            ..c182_descent(wind, Physics::ENERGY)
        }
    }

    /// The scaling itself (method §14.18, eq 91), against the exact crab-to-track speed to fly: the glide at
    /// altitude h in wind w is the sea-level glide in wind w·√σ(h), for ground glide ratio,
    /// crab angle and EAS.
    #[test]
    fn the_glide_aloft_is_the_sea_level_glide_in_the_scaled_wind() {
        for policy in [SpeedPolicy::Optimal, SpeedPolicy::Fixed { v_eas_mps: 55.0 }] {
            for (from_deg, kt) in [(270.0, 10.0), (35.0, 25.0), (180.0, 40.0)] {
                let w = from_met(
                    f64::to_radians(from_deg),
                    kt * crate::numeric::units::KT_MPS,
                );
                for alt in [-300.0, 1500.0, 6000.0] {
                    let root_sigma = Atmosphere::Isa.sigma(alt).sqrt();
                    for track_deg in [0.0, 77.0, 190.0, 300.0] {
                        let chi = f64::to_radians(track_deg);
                        let aloft = GlideSettings {
                            policy,
                            atmosphere: Atmosphere::Isa,
                            physics: Physics::ENERGY,
                        };
                        let sea = GlideSettings {
                            atmosphere: Atmosphere::SeaLevel,
                            ..aloft
                        };
                        let a = motion(&c182(), &Wind::Constant(w), Hold::Track(chi), alt, &aloft)
                            .unwrap();
                        let s = motion(
                            &c182(),
                            &Wind::Constant(w * root_sigma),
                            Hold::Track(chi),
                            0.0,
                            &sea,
                        )
                        .unwrap();
                        let rel = (a.ground_glide_ratio() / s.ground_glide_ratio() - 1.0).abs();
                        assert!(rel < 1e-9, "{from_deg}/{kt} {alt} m {track_deg}°: {rel}");
                        assert!((a.crab_rad - s.crab_rad).abs() < 1e-9);
                        assert!((a.v_eas_mps - s.v_eas_mps).abs() < 1e-6);
                    }
                }
            }
        }
    }

    /// An independent number (method §14.18, eq 91): at best glide (fixed V_E = V_io, the
    /// small-angle physics) in a pure crosswind w the glide at altitude h is
    /// g = √(V_E² − σw²)/Vs_E and crab = −asin(w√σ/V_E), σ from the ISA troposphere formula.
    #[test]
    fn a_crosswind_aloft_reads_the_closed_form() {
        let mut d = descent(Wind::Calm, SpeedPolicy::BestGlide);
        d.physics = Physics::SmallAngle;
        let table = SigmaTable::for_descent(&d, 30.0);
        // 10 m/s from the west: on a northerly track all crosswind, pushing to the right.
        d.wind = Wind::Constant(Vec2::new(10.0, 0.0));
        let glides = ConstantWindGlides::new(&table, &d).unwrap();
        let best = c182().best_glide();
        for alt in [0.0_f64, 1000.0, 3000.0, 5500.0] {
            let sigma = (1.0 - 2.25577e-5 * alt).powf(4.25588);
            let want_g = (best.v_eas_mps.powi(2) - sigma * 100.0).sqrt() / best.sink_eas_mps;
            let want_crab = -(10.0 * sigma.sqrt() / best.v_eas_mps).asin();
            let g = glides.ground_glide_ratio(0.0, alt);
            assert!((g / want_g - 1.0).abs() < 1e-4, "{alt} m: {g} vs {want_g}");
            assert!((glides.crab_rad(0.0, alt) - want_crab).abs() < 1e-4);
            assert!((glides.v_eas_mps(0.0, alt) - best.v_eas_mps).abs() < 1e-9);
        }
    }

    /// Distances from 2300 m down to 310 m along four tracks read off `glides` against the exact
    /// straight glide of `d` (`glide::glide`): within 0.1 %. Returns (track, from, got).
    fn distances_match_the_exact_track_glide(
        glides: &impl TrackGlides,
        d: &Descent,
        what: &str,
    ) -> Vec<(f64, f64, f64)> {
        let (from, to) = (2300.0, 310.0);
        [0.0, 45.0, 181.0, 275.0]
            .map(|track_deg: f64| {
                let chi = track_deg.to_radians();
                let exact = glide(&d.polar, &d.wind, Hold::Track(chi), from, to, &d.settings())
                    .unwrap()
                    .ground
                    .norm();
                let got = glides.distance_m(chi, from, to).unwrap();
                assert!(
                    (got / exact - 1.0).abs() < 1e-3,
                    "{what} {track_deg}°: {got} vs {exact}"
                );
                (chi, from, got)
            })
            .to_vec()
    }

    /// A profile's glide table read off the σ table (method §14.18, eq 96) against the exact
    /// straight glide through the same sheared profile (`glide::glide`, the altitude
    /// integral of the solved speed to fly with the shear term): distances within 0.1 %, as the
    /// constant-wind reads; with the speed to fly (whose slope the shear term carries) and at a
    /// fixed speed; and in a constant wind the reads are those of [`ConstantWindGlides`].
    #[test]
    fn a_profile_table_read_off_the_sigma_table_matches_the_exact_track_glide() {
        let kt = crate::numeric::units::KT_MPS;
        let profiles = [
            crate::test_support::profile(&[
                (0.0, 250.0, 5.0 * kt),
                (900.0, 270.0, 20.0 * kt),
                (2500.0, 290.0, 30.0 * kt),
            ]),
            crate::test_support::profile(&[
                (100.0, 10.0, 25.0 * kt),
                (1000.0, 140.0, 4.0 * kt),
                (2500.0, 200.0, 18.0 * kt),
            ]),
        ];
        for policy in [SpeedPolicy::Optimal, SpeedPolicy::Fixed { v_eas_mps: 50.0 }] {
            let table = SigmaTable::for_descent(&descent(Wind::Calm, policy), 42.0);
            for knots in &profiles {
                let wind = Wind::Profile(knots.clone());
                let d = descent(wind.clone(), policy);
                let glides = table.glide_table(&d, TableGrid::standard()).unwrap();
                assert_eq!(glides.check_glides(&d), Ok(()));
                distances_match_the_exact_track_glide(
                    &glides,
                    &d,
                    &format!("{policy:?} {knots:?}"),
                );
            }
            let constant = descent(Wind::Constant(from_met(1.2, 9.0)), policy);
            let reads = ConstantWindGlides::new(&table, &constant).unwrap();
            for (chi, h) in [(0.3, 150.0), (2.9, 1800.0), (5.0, 4100.0)] {
                assert_eq!(table.glide_aloft(&constant, chi, h), reads.glide(chi, h));
            }
        }
        let other = Descent {
            policy: SpeedPolicy::BestGlide,
            ..descent(Wind::Calm, SpeedPolicy::Optimal)
        };
        let table = SigmaTable::for_descent(&descent(Wind::Calm, SpeedPolicy::Optimal), 42.0);
        assert!(matches!(
            table.glide_table(&other, TableGrid::standard()),
            Err(EnvelopeError::Mismatch(_))
        ));
    }

    /// The table read under a wind against the exact straight glide (`glide::glide`):
    /// distances within 0.1 % and the inverse consistent with them.
    #[test]
    fn glides_read_off_the_table_match_the_exact_track_glide() {
        let table = SigmaTable::for_descent(&descent(Wind::Calm, SpeedPolicy::Optimal), 42.0);
        for (from_deg, kt) in [(0.0, 0.0), (270.0, 10.0), (123.0, 25.0)] {
            let wind = Wind::Constant(from_met(
                f64::to_radians(from_deg),
                kt * crate::numeric::units::KT_MPS,
            ));
            let d = descent(wind.clone(), SpeedPolicy::Optimal);
            let glides = ConstantWindGlides::new(&table, &d).unwrap();
            assert_eq!(glides.check_glides(&d), Ok(()));
            let what = format!("{from_deg}/{kt}");
            for (chi, from, got) in distances_match_the_exact_track_glide(&glides, &d, &what) {
                let back = glides.end_alt_m(chi, from, got).unwrap();
                assert!((back - 310.0).abs() < 0.05, "{back} vs 310 m");
            }
        }
        // Another polar's descent, or a profile, is not served.
        let mut other = descent(Wind::Calm, SpeedPolicy::BestGlide);
        assert_eq!(
            table.check(&other),
            Err(TableMismatch {
                differs: "speed policy"
            })
        );
        other.policy = SpeedPolicy::Optimal;
        assert_eq!(table.check(&other), Ok(()));
    }
}
