//! Reachability with the straight glide read off a table ([`TrackGlides`]: a wind's glide
//! table, method §14.13, or the σ-normalised table under a constant wind, method §14.18):
//! the same method §11 target-directed solve as [`reach`](crate::reach::exact::reach), in
//! microseconds instead of milliseconds per landing option.
//!
//! The turn is flown exactly once per query and sampled every 1° of heading on both sides. For a
//! join point p the heading mismatch after turning a is
//!
//!   f(a) = ψ₀ ± a − (χ(a) + c(χ(a), h(a))),  χ(a) = bearing of p from the turn's end,
//!
//! with the crab angle c from the table. Its roots are the turn angles after which the straight
//! leg holds its track to p (method §11, §14.2). Where p is far from the turn, f is monotone and
//! one sign test per 8° block finds the root: a block whose turn moves the aircraft at most ds per
//! radian of heading, seen from at least a distance d, turns the bearing χ by at most ds/d per
//! radian, and the crab by at most |∂c/∂χ|·ds/d, so f′ keeps its sign while
//! (1 + |∂c/∂χ|)·ds/d < 1. Other blocks are scanned at 1°, as the exact solver does. Each root is
//! refined on the 1° samples interpolated linearly (the chord of a 1° arc departs from the arc by
//! R(1 − cos 0.5°) ≈ 4·10⁻⁵ R), and the straight glide's height and the leg's airspeed (for the
//! energy physics' exit speed change) come from the table; the ground glide ratio at the join is
//! solved exactly (one speed to fly per landing option).
//!
//! The table must be the descent's
//! ([`GlideTable::for_descent`](crate::table::glide_table::GlideTable::for_descent) or
//! [`ConstantWindGlides::new`](crate::table::sigma_table::ConstantWindGlides::new); checked, see
//! [`crate::table::fingerprint`]) up to the turn model: the turn (bank, roll rate) and the
//! reaction delay are the descent's own and are flown exactly.

use std::borrow::Cow;
use std::f64::consts::TAU;

use crate::manoeuvre::descent::{Descent, DescentError, State, TurnPath};
use crate::manoeuvre::glide::{Hold, MIN_ALT_M};
use crate::numeric::root::brent_root;
use crate::numeric::stop::{NeverStop, Stop};
use crate::reach::exact::{check_margins, evaluate, reach_until, wrap_pi, Path, PathSolver};
use crate::reach::query::{LandingOption, ReachError, ReachQuery, ReachResult, StartTurns};
use crate::table::TrackGlides;
use crate::Vec2;

/// Samples over a full turn (the scan grid is 1°).
const SAMPLES: usize = 360;
/// 1° scan step (rad).
const STEP_RAD: f64 = TAU / SAMPLES as f64;
/// Samples per coarse block (8°).
const BLOCK: usize = 8;
/// Fraction of the monotonicity bound a block may use (the rest covers arc-over-chord and
/// interpolation slack).
const MONOTONE_SAFETY: f64 = 0.8;
/// Root tolerance on the turn angle (rad).
const ROOT_TOL_RAD: f64 = 1e-9;

/// One side's turn sampled every 1° of heading, with per-block bounds for the scan.
#[derive(Debug, Clone)]
struct Samples<'a> {
    /// +1 right, −1 left.
    sign: f64,
    /// States after 0°, 1°, …, 360° of turn; the first is the turn's entry (after the entry
    /// speed change of the energy physics, so interpolation in the first degree has it).
    states: Cow<'a, [State]>,
    /// The airspeed through the turn, V_φ (EAS, m/s), changed to the leg's at its end.
    turn_eas_mps: f64,
    /// Per block: largest ground distance moved per radian of heading in the block (m/rad),
    /// scaled by 1 + |∂c/∂χ| and the safety factor, and the largest distance from the block's
    /// first sample to any of its samples (m).
    blocks: Vec<(f64, f64)>,
    /// Largest block spread (m/rad) and largest distance of any sample from the start (m): a
    /// target farther than their sum from the start sees f monotone over the whole turn.
    whole_turn: (f64, f64),
}

impl<'a> Samples<'a> {
    fn new(path: &'a TurnPath<'_>, crab_slope: f64) -> Result<Self, DescentError> {
        let sign = path.side().sign();
        let turn_eas_mps = path.turn_eas_mps();
        let states = path.every_degree()?;
        // Largest squared distance from `from` to any of `to` (one square root per maximum).
        let farthest = |from: Vec2, to: &[State]| {
            to.iter()
                .map(|s| {
                    let d = s.position - from;
                    d.dot(d)
                })
                .fold(0.0, f64::max)
                .sqrt()
        };
        let blocks: Vec<(f64, f64)> = (0..SAMPLES / BLOCK)
            .map(|b| {
                let seg = &states[b * BLOCK..=(b + 1) * BLOCK];
                let step_sq = seg
                    .windows(2)
                    .map(|w| {
                        let d = w[1].position - w[0].position;
                        d.dot(d)
                    })
                    .fold(0.0, f64::max);
                let per_rad = step_sq.sqrt() / STEP_RAD;
                (
                    per_rad * (1.0 + crab_slope) / MONOTONE_SAFETY,
                    farthest(seg[0].position, seg),
                )
            })
            .collect();
        let spread = blocks.iter().map(|b| b.0).fold(0.0, f64::max);
        let reach = farthest(states[0].position, &states);
        Ok(Samples {
            sign,
            states,
            turn_eas_mps,
            blocks,
            whole_turn: (spread, reach),
        })
    }

    /// The turn's end after `k` samples plus a fraction `t` of the next, interpolated linearly.
    fn interpolated(&self, k: usize, t: f64) -> State {
        let (a, b) = (self.states[k], self.states[(k + 1).min(SAMPLES)]);
        State {
            position: a.position + (b.position - a.position) * t,
            alt_m: a.alt_m + t * (b.alt_m - a.alt_m),
            heading_rad: a.heading_rad + t * (b.heading_rad - a.heading_rad),
            time_s: a.time_s + t * (b.time_s - a.time_s),
        }
    }
}

/// The table-driven solver of one query: both sides' samples and the table.
struct TableSolver<'a, T: TrackGlides + ?Sized> {
    descent: &'a Descent,
    table: &'a T,
    start: State,
    sides: [Samples<'a>; 2],
}

impl<'a, T: TrackGlides + ?Sized> TableSolver<'a, T> {
    fn new(
        descent: &'a Descent,
        table: &'a T,
        turns: &'a StartTurns<'_>,
    ) -> Result<Self, DescentError> {
        let slope = table.crab_slope_max();
        let [right, left] = turns.paths();
        Ok(TableSolver {
            descent,
            table,
            start: turns.delayed(),
            sides: [Samples::new(right, slope)?, Samples::new(left, slope)?],
        })
    }

    /// Mismatch f and (track, distance) to `p` from a turn end `e` after turning `a`.
    fn mismatch(&self, side: &Samples, e: &State, a: f64, p: Vec2) -> (f64, f64, f64) {
        let v = p - e.position;
        let track = v.bearing();
        let heading = self.start.heading_rad + side.sign * a;
        let f = wrap_pi(heading - (track + self.table.crab_rad(track, e.alt_m)));
        (f, track, v.norm())
    }

    /// Mismatch at sample `k`.
    fn at_sample(&self, side: &Samples, k: usize, p: Vec2) -> f64 {
        self.mismatch(side, &side.states[k], k as f64 * STEP_RAD, p)
            .0
    }

    /// A 1° bracket [k, k + 1] with a sign change of f (not the ±π wrap): the root's path.
    fn root_path(&self, side: &Samples, k: usize, f0: f64, f1: f64, p: Vec2) -> Option<Path> {
        let f_of = |t: f64| {
            let e = side.interpolated(k, t);
            Ok::<f64, DescentError>(self.mismatch(side, &e, (k as f64 + t) * STEP_RAD, p).0)
        };
        let t = brent_root(f_of, 0.0, 1.0, f0, f1, ROOT_TOL_RAD / STEP_RAD).ok()?;
        let e = side.interpolated(k, t);
        let a = (k as f64 + t) * STEP_RAD;
        let (_, track, dist) = self.mismatch(side, &e, a, p);
        // The exit speed change to the leg's speed to fly (energy physics), read off the table.
        let leg_eas_mps = self.table.v_eas_mps(track, e.alt_m);
        let e = self
            .descent
            .change_speed(&e, side.turn_eas_mps, leg_eas_mps);
        let end_alt = match self.table.end_alt_m(track, e.alt_m, dist) {
            Some(alt) => alt,
            None => self.below_grid_end_alt_m(track, e.alt_m, dist)?,
        };
        Some(Path {
            required_height_m: self.start.alt_m - end_alt,
            turn_rad: side.sign * a,
            track_rad: track,
            turn_eas_mps: side.turn_eas_mps,
            leg_start_eas_mps: leg_eas_mps,
        })
    }

    /// Where a glide that runs out of the table's bottom ends: the rest of the distance at the
    /// bottom node's glide ratio, down to the exact glide's floor ([`MIN_ALT_M`]). Such a site is
    /// out of reach; its required height still says by how much.
    fn below_grid_end_alt_m(&self, track: f64, alt_from_m: f64, distance_m: f64) -> Option<f64> {
        let bottom = self.table.floor_alt_m();
        let covered = self.table.distance_m(track, alt_from_m, bottom)?;
        let g = self.table.ground_glide_ratio(track, bottom);
        let end = bottom - (distance_m - covered) / g;
        (g > 0.0 && covered <= distance_m && end >= MIN_ALT_M).then_some(end)
    }

    /// The 1° bracket of the one root of f when f is monotone over the whole turn (f′ has the
    /// side's sign): start at the turn that would point at p from the start, walk toward the
    /// zero a block at a time, then bisect to 1°. `None` when the walk leaves [0, 2π] first.
    fn monotone_bracket(&self, side: &Samples, p: Vec2) -> Option<(usize, f64, f64)> {
        let s0 = side.states[0];
        let track = (p - s0.position).bearing();
        let guess = (side.sign * (track + self.table.crab_rad(track, s0.alt_m) - s0.heading_rad))
            .rem_euclid(TAU);
        let mut k = ((guess / STEP_RAD).round() as usize).min(SAMPLES);
        let mut f = self.at_sample(side, k, p);
        // f rises with a on a right turn, falls on a left one: step toward its zero.
        let up = side.sign * f < 0.0;
        loop {
            let next = if up {
                (k + BLOCK).min(SAMPLES)
            } else {
                k.saturating_sub(BLOCK)
            };
            if next == k {
                return None;
            }
            let f_next = self.at_sample(side, next, p);
            if f * f_next <= 0.0 {
                if (f_next - f).abs() >= std::f64::consts::PI {
                    return None;
                }
                let (lo, hi) = if up {
                    ((k, f), (next, f_next))
                } else {
                    ((next, f_next), (k, f))
                };
                return Some(self.bisect(side, lo, hi, p));
            }
            (k, f) = (next, f_next);
        }
    }

    /// Bisect on samples between `(lo, f(lo))` and `(hi, f(hi))`, which bracket a sign change of
    /// a monotone stretch of f, down to the 1° bracket `(k, f(k), f(k + 1))`.
    fn bisect(
        &self,
        side: &Samples,
        (mut lo, mut f_lo): (usize, f64),
        (mut hi, mut f_hi): (usize, f64),
        p: Vec2,
    ) -> (usize, f64, f64) {
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let f_mid = self.at_sample(side, mid, p);
            if f_lo * f_mid <= 0.0 {
                (hi, f_hi) = (mid, f_mid);
            } else {
                (lo, f_lo) = (mid, f_mid);
            }
        }
        (lo, f_lo, f_hi)
    }

    /// The best root on one side.
    fn solve_side(&self, side: &Samples, p: Vec2) -> Option<Path> {
        let mut best: Option<Path> = None;
        let mut consider = |k: usize, f0: f64, f1: f64| {
            if f0 * f1 <= 0.0 && (f1 - f0).abs() < std::f64::consts::PI {
                if let Some(path) = self.root_path(side, k, f0, f1, p) {
                    if best.is_none_or(|b| path.required_height_m < b.required_height_m) {
                        best = Some(path);
                    }
                }
            }
        };
        let (spread, reach) = side.whole_turn;
        if (p - side.states[0].position).norm() - reach > spread {
            if let Some((k, f0, f1)) = self.monotone_bracket(side, p) {
                consider(k, f0, f1);
            }
            return best;
        }
        let mut f_first = self.at_sample(side, 0, p);
        for (b, &(spread_per_rad, reach_m)) in side.blocks.iter().enumerate() {
            let k0 = b * BLOCK;
            let d_min = (p - side.states[k0].position).norm() - reach_m;
            let f_last = self.at_sample(side, k0 + BLOCK, p);
            if d_min > spread_per_rad {
                // f is monotone over the block: at most one root, found by bisection on samples.
                if f_first * f_last <= 0.0 && (f_last - f_first).abs() < std::f64::consts::PI {
                    let (k, f0, f1) = self.bisect(side, (k0, f_first), (k0 + BLOCK, f_last), p);
                    consider(k, f0, f1);
                }
            } else {
                let mut f0 = f_first;
                for k in k0..k0 + BLOCK {
                    let f1 = if k + 1 == k0 + BLOCK {
                        f_last
                    } else {
                        self.at_sample(side, k + 1, p)
                    };
                    consider(k, f0, f1);
                    f0 = f1;
                }
            }
            f_first = f_last;
        }
        best
    }
}

impl<T: TrackGlides + ?Sized> PathSolver for TableSolver<'_, T> {
    fn best_path(&self, p: Vec2) -> Result<Option<Path>, DescentError> {
        let mut best: Option<Path> = None;
        for side in &self.sides {
            if let Some(s) = self.solve_side(side, p) {
                if best.is_none_or(|b| s.required_height_m < b.required_height_m) {
                    best = Some(s);
                }
            }
        }
        Ok(best)
    }

    /// Read off the table where the wind is smooth; solved exactly within one table layer of a
    /// wind knot: with the energy physics the ratio jumps with the shear at a knot, which the
    /// table's layers smooth, and join heights (152.4, 304.8, 609.6 m above a site) sit on the
    /// rule-of-thumb profile's knots.
    fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError> {
        let layer = self.table.layer_m();
        let near_knot = self
            .descent
            .wind
            .breakpoints_m()
            .iter()
            .any(|k| (k - alt_m).abs() <= layer);
        if near_knot {
            Ok(self
                .descent
                .motion(Hold::Track(track_rad), alt_m)?
                .ground_glide_ratio())
        } else {
            Ok(self.table.ground_glide_ratio(track_rad, alt_m))
        }
    }

    fn leg_eas_mps(&self, track_rad: f64, alt_m: f64) -> Result<f64, DescentError> {
        Ok(self.table.v_eas_mps(track_rad, alt_m))
    }
}

/// [`reach`] with the straight glides read off `table`, which must be `descent`'s (a wind's
/// glide table or the σ-normalised one under its constant wind, [`TrackGlides`]; its turn model
/// aside, the turns being flown exactly): another descent's table is [`ReachError::Table`]. Agrees with the exact solver within the table's
/// accuracy (max(5 m, 0.5 %) of the required height; see tests).
///
/// A glide-ratio margin other than 1 changes the polar, which the table does not cover: those
/// queries are solved exactly.
pub fn reach_with_table<T: TrackGlides + ?Sized>(
    descent: &Descent,
    table: &T,
    query: &ReachQuery,
    options: &[LandingOption],
) -> Result<Vec<ReachResult>, ReachError> {
    let turns = StartTurns::new(descent, query)?;
    reach_with_table_until(descent, table, query, &turns, options, &NeverStop)
}

/// [`reach_with_table`] on `turns` (the query's, [`StartTurns::new`]: the caller composes them
/// once for this solve and the terrain check), checking `stop` before each landing option:
/// [`ReachError::Stopped`] once it says so.
pub fn reach_with_table_until<T: TrackGlides + ?Sized>(
    descent: &Descent,
    table: &T,
    query: &ReachQuery,
    turns: &StartTurns<'_>,
    options: &[LandingOption],
    stop: &dyn Stop,
) -> Result<Vec<ReachResult>, ReachError> {
    table.check_glides(descent)?;
    check_margins(&query.margins)?;
    if query.margins.glide_ratio_factor != 1.0 {
        return reach_until(descent, query, options, stop);
    }
    let solver = TableSolver::new(descent, table, turns)?;
    evaluate(
        descent,
        query,
        options,
        turns.delayed(),
        &solver,
        None,
        stop,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::physics::Physics;
    use crate::aero::wind::{from_met, Hemisphere, Wind, WindProfile};
    use crate::manoeuvre::turn::TurnModel;
    use crate::numeric::units::KT_MPS as KT;
    use crate::reach::exact::reach;
    use crate::reach::query::Margins;
    use crate::table::fingerprint::TableMismatch;
    use crate::table::glide_table::{GlideTable, TableGrid};
    use crate::test_support::c182_descent;

    fn descent(wind: Wind, turn_model: TurnModel) -> Descent {
        Descent {
            turn_model,
            ..c182_descent(wind, Physics::ENERGY)
        }
    }

    fn table(d: &Descent) -> GlideTable {
        GlideTable::for_descent(d, TableGrid::standard()).unwrap()
    }

    /// Landing options on a ring around the origin: distances × bearings × two landing headings.
    fn ring(elevation_m: f64) -> Vec<LandingOption> {
        let mut out = Vec::new();
        for (i, dist) in [600.0, 2_500.0, 7_000.0, 15_000.0].iter().enumerate() {
            for k in 0..12 {
                let b = (k as f64 * 30.0 + 7.0 * i as f64).to_radians();
                for heading_deg in [40.0, 220.0 + 13.0 * k as f64] {
                    out.push(LandingOption {
                        site_index: out.len(),
                        iap: Vec2::heading(b) * *dist,
                        landing_heading_rad: f64::to_radians(heading_deg),
                        elevation_m,
                    });
                }
            }
        }
        out
    }

    fn query(alt_m: f64, heading_deg: f64, delay_s: f64) -> ReachQuery {
        ReachQuery {
            start: State {
                position: Vec2::new(120.0, -340.0),
                alt_m,
                heading_rad: heading_deg.to_radians(),
                time_s: 0.0,
            },
            delay_s,
            circuit_bank_rad: 45f64.to_radians(),
            circuit_speeds: Default::default(),
            margins: Margins::default(),
        }
    }

    /// The table solver's promised accuracy on required height: max(5 m, 0.5 %) (method §14.13).
    fn tol(h: f64) -> f64 {
        5f64.max(0.005 * h.abs())
    }

    /// Every option's required height and excess against the exact solver; returns how many
    /// options had a path and the worst height error as a fraction of the tolerance.
    fn agrees(d: &Descent, q: &ReachQuery, options: &[LandingOption]) -> (usize, f64) {
        let t = table(d);
        let exact = reach(d, q, options).unwrap();
        let fast = reach_with_table(d, &t, q, options).unwrap();
        assert_eq!(exact.len(), fast.len());
        let by_index =
            |rs: &[ReachResult], i: usize| *rs.iter().find(|r| r.option.site_index == i).unwrap();
        let mut compared = 0;
        let mut worst: f64 = 0.0;
        for o in options {
            let (e, f) = (
                by_index(&exact, o.site_index),
                by_index(&fast, o.site_index),
            );
            match (e.required_height_m, f.required_height_m) {
                (Some(he), Some(hf)) => {
                    assert!(
                        (he - hf).abs() < tol(he),
                        "{:?} option {}: required {hf} vs exact {he}",
                        d.wind,
                        o.site_index
                    );
                    worst = worst.max((he - hf).abs() / tol(he));
                    let (xe, xf) = (e.excess_m.unwrap(), f.excess_m.unwrap());
                    // The excess is the spare height times G_g: the height tolerance scaled.
                    let g = d.polar.best_glide().glide_ratio * 2.0;
                    assert!((xe - xf).abs() < tol(he) * g, "excess {xf} vs {xe}");
                    if xe.abs() > tol(he) * g {
                        assert_eq!(e.reachable, f.reachable);
                    }
                    compared += 1;
                }
                (None, None) => {}
                (he, hf) => panic!("option {}: exact {he:?}, table {hf:?}", o.site_index),
            }
        }
        (compared, worst)
    }

    #[test]
    fn agrees_with_the_exact_solver_in_still_air_and_constant_wind() {
        let options = ring(120.0);
        for wind in [
            Wind::Calm,
            Wind::Constant(from_met(270f64.to_radians(), 10.0 * KT)),
            Wind::Constant(from_met(40f64.to_radians(), 30.0 * KT)),
        ] {
            let d = descent(wind, TurnModel::instant(45f64.to_radians()));
            for (alt, heading) in [(1500.0, 0.0), (2600.0, 135.0), (700.0, 250.0)] {
                let (n, worst) = agrees(&d, &query(alt, heading, 0.0), &options);
                assert!(n > 20, "only {n} options compared");
                // Measured: at most 0.16 of the tolerance (30 kt wind, 700 m).
                assert!(
                    worst < 0.25,
                    "{:?} {alt} m: {worst} of the tolerance",
                    d.wind
                );
            }
        }
    }

    #[test]
    fn one_sigma_table_agrees_with_the_exact_solver_in_any_constant_wind() {
        use crate::table::sigma_table::{ConstantWindGlides, SigmaTable};
        let options = ring(120.0);
        let sigma = SigmaTable::for_descent(
            &descent(Wind::Calm, TurnModel::instant(45f64.to_radians())),
            42.0,
        );
        for (from_deg, kt) in [(270.0, 10.0), (40.0, 30.0), (123.0, 25.0), (0.0, 0.0)] {
            let wind = Wind::Constant(from_met(f64::to_radians(from_deg), kt * KT));
            let d = descent(wind, TurnModel::instant(45f64.to_radians()));
            let glides = ConstantWindGlides::new(&sigma, &d).unwrap();
            for (alt, heading) in [(1500.0, 0.0), (2600.0, 135.0), (700.0, 250.0)] {
                let q = query(alt, heading, 0.0);
                let exact = reach(&d, &q, &options).unwrap();
                let fast = reach_with_table(&d, &glides, &q, &options).unwrap();
                let mut compared = 0;
                for e in &exact {
                    let f = fast
                        .iter()
                        .find(|f| f.option.site_index == e.option.site_index)
                        .unwrap();
                    match (e.required_height_m, f.required_height_m) {
                        (Some(he), Some(hf)) => {
                            assert!(
                                (he - hf).abs() < 0.5 * tol(he),
                                "{from_deg}/{kt} {alt} m option {}: {hf} vs exact {he}",
                                e.option.site_index
                            );
                            compared += 1;
                        }
                        (None, None) => {}
                        (he, hf) => panic!("option {}: {he:?} vs {hf:?}", e.option.site_index),
                    }
                }
                assert!(compared > 20, "only {compared} compared");
            }
        }
    }

    #[test]
    fn agrees_with_the_exact_solver_with_roll_rate_delay_and_a_wind_profile() {
        let options = ring(250.0);
        let profile = Wind::Profile(
            WindProfile::rule_of_thumb(230f64.to_radians(), 25.0 * KT, 250.0, Hemisphere::Northern)
                .unwrap(),
        );
        let rolling = TurnModel {
            bank_rad: 30f64.to_radians(),
            roll_rate_rad_s: Some(5f64.to_radians()),
            v_eas_mps: None,
        };
        for (wind, model) in [
            (profile.clone(), TurnModel::instant(30f64.to_radians())),
            (profile, rolling),
            (Wind::Calm, rolling),
        ] {
            let d = descent(wind, model);
            let (n, worst) = agrees(&d, &query(2200.0, 300.0, 5.0), &options);
            assert!(n > 20, "only {n} options compared");
            // Measured: at most 0.04 of the tolerance.
            assert!(worst < 0.25, "{:?}: {worst} of the tolerance", d.turn_model);
        }
    }

    #[test]
    fn still_air_matches_the_tangent_closed_form() {
        // method §11 in still air at sea level with the best-glide speed (the exact solver's test).
        use crate::reach::exact::tests::{closed_form, paper_still_air, TANGENT_TARGETS};
        let d = paper_still_air(30.0);
        let mut q = query(2000.0, 0.0, 0.0);
        q.start.position = Vec2::ZERO;
        let t = table(&d);
        let turns = StartTurns::new(&d, &q).unwrap();
        let solver = TableSolver::new(&d, &t, &turns).unwrap();
        for p in TANGENT_TARGETS {
            let got = solver.best_path(p).unwrap().unwrap().required_height_m;
            let want = closed_form(&d, p);
            assert!((got - want).abs() < 0.05, "{p:?}: {got} vs {want}");
        }
    }

    #[test]
    fn a_glide_ratio_margin_falls_back_to_the_exact_solver() {
        let d = descent(Wind::Calm, TurnModel::instant(45f64.to_radians()));
        let t = table(&d);
        let mut q = query(1500.0, 0.0, 0.0);
        q.margins.glide_ratio_factor = 0.8;
        let options = ring(100.0);
        assert_eq!(
            reach_with_table(&d, &t, &q, &options).unwrap(),
            reach(&d, &q, &options).unwrap()
        );
    }

    #[test]
    fn another_descents_table_is_an_error_and_another_turn_model_is_not() {
        let d = descent(
            Wind::Constant(from_met(4.0, 8.0)),
            TurnModel::instant(45f64.to_radians()),
        );
        let q = query(1500.0, 30.0, 0.0);
        let options = ring(100.0);
        let calm = table(&descent(Wind::Calm, d.turn_model));
        assert_eq!(
            reach_with_table(&d, &calm, &q, &options),
            Err(ReachError::Table(TableMismatch { differs: "wind" }))
        );
        // The turns are flown exactly: a table built with another bank serves this descent.
        let banked = table(&descent(d.wind.clone(), TurnModel::instant(0.5)));
        assert_eq!(
            reach_with_table(&d, &banked, &q, &options).unwrap(),
            reach_with_table(&d, &table(&d), &q, &options).unwrap()
        );
    }
}
