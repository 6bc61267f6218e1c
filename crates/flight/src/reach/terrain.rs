//! Terrain under the flown path of each reach answer (method §14.11, eq 89): the reaction delay,
//! the turn, the straight glide to the join point and the circuit's key points, checked against a
//! [`TerrainGrid`] with the conservative cell walk of [`path_clearance`].
//!
//! The path is flown from the aircraft's altitude, so it arrives over the join point with the
//! option's spare height. En route it must keep [`Clearances::en_route_m`] above the terrain; from
//! where it first enters the circuit area (the circle about the aiming point that holds the
//! circuit's key points) the pattern is flown visually at pattern heights and
//! [`Clearances::circuit_m`] applies, to the rest of the path and to the key points still to be
//! flown, each at its pattern height above the site. An option whose path comes closer than that
//! is blocked and is no longer reachable; it ranks with the options no path reaches (method §11),
//! so a blocked option never hides a reachable one.
//!
//! Only the lowest path of the flat-earth solve is checked: a blocked option may still be reached
//! by another turn, which this check does not look for (it can only say no too often, never yes).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::TAU;

use super::bounds::RangeBound;
use super::footprint::EnvelopeSample;
use super::height::{required_alt_for, CircuitTarget, ReachHeight, ReachHeightOptions};
use super::query::{ReachQuery, ReachResult, StartTurns, TerrainCheck, CIRCUIT_SIGMA_HEIGHT_M};
use super::rank::rank;
use crate::aero::wind::Wind;
use crate::manoeuvre::circuit::{to_world, Circuit, CircuitDirection, CircuitError, KeyPoint};
use crate::manoeuvre::descent::{Descent, DescentError, State, TurnPath};
use crate::manoeuvre::glide::{Hold, TrackGlideProfile, MIN_ALT_M};
use crate::manoeuvre::turn::Side;
use crate::numeric::out_of_range::OutOfRange;
use crate::table::glide_table::GlideTable;
use crate::terrain::{
    first_below, path_clearance, CellWalk, ClearanceError, CriticalPoint, PathClearance, PathPoint,
    QualitySettings, TerrainGrid, WalkCells,
};
use crate::Vec2;

/// Default en-route terrain clearance (m): 150 m, about 500 ft.
pub const DEFAULT_EN_ROUTE_CLEARANCE_M: f64 = 150.0;
/// Default clearance inside the circuit area (m): 50 m; the final join itself is 152.4 m (500 ft)
/// above the site.
pub const DEFAULT_CIRCUIT_CLEARANCE_M: f64 = 50.0;
/// Largest turn angle between two vertices of a flown path (rad): 2°, a chord that stays within
/// R(1 − cos 1°) < 0.02 % of the radius of the arc.
const TURN_PIECE_RAD: f64 = TAU / 180.0;
/// [`TURN_PIECE_RAD`] in whole degrees.
const TURN_PIECE_DEGREES: usize = 2;
/// Most chords of a turn (a full circle).
const TURN_CHORDS_MAX: usize = 360 / TURN_PIECE_DEGREES;
/// Longest straight-glide piece between two vertices whose altitudes are flown exactly (m).
const LEG_PIECE_M: f64 = 1000.0;
/// Margin (m) below the glide profile's altitudes (method §14.11, eq 99): they agree with a fresh
/// integration to 1e-6 m (test `the_glide_profile_is_the_integration`), so each is below it.
const PROFILE_MARGIN_M: f64 = 1e-3;
/// Margin (m) off each lower bound on a piece's slack (method §14.11, eq 94), for the rounding of
/// the altitudes it bounds (the glide's are solved to 1e-9 m).
const BOUND_MARGIN_M: f64 = 0.01;

/// The heights a path must keep above the terrain (method §14.11, eq 89).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearances {
    en_route_m: f64,
    circuit_m: f64,
}

impl Default for Clearances {
    fn default() -> Self {
        Clearances {
            en_route_m: DEFAULT_EN_ROUTE_CLEARANCE_M,
            circuit_m: DEFAULT_CIRCUIT_CLEARANCE_M,
        }
    }
}

impl Clearances {
    /// The clearances, checked: finite, ≥ 0, and the circuit's no more than the en-route one.
    pub fn new(en_route_m: f64, circuit_m: f64) -> Result<Self, OutOfRange> {
        if !(en_route_m.is_finite() && en_route_m >= 0.0) {
            return Err(OutOfRange {
                field: "terrain_clearance_m",
                value: en_route_m,
                allowed: "finite and ≥ 0",
            });
        }
        if !(circuit_m.is_finite() && circuit_m >= 0.0 && circuit_m <= en_route_m) {
            return Err(OutOfRange {
                field: "circuit_clearance_m",
                value: circuit_m,
                allowed: "finite, ≥ 0 and ≤ terrain_clearance_m",
            });
        }
        Ok(Clearances {
            en_route_m,
            circuit_m,
        })
    }

    /// Height to keep above the terrain until the circuit area (m).
    pub fn en_route_m(&self) -> f64 {
        self.en_route_m
    }

    /// Height to keep above the terrain inside the circuit area and at its key points (m).
    pub fn circuit_m(&self) -> f64 {
        self.circuit_m
    }
}

/// How paths are checked: the clearances and how the DEM's quality is stated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TerrainSettings {
    /// The clearances.
    pub clearances: Clearances,
    /// The coarse-DEM threshold and allowance.
    pub quality: QualitySettings,
}

/// The flown path of one option, split where the clearance changes.
#[derive(Debug, Clone, PartialEq)]
pub struct FlownPath {
    /// From the aircraft to where the path enters the circuit area (empty if it starts inside).
    pub en_route: Vec<PathPoint>,
    /// From there to the join point.
    pub circuit: Vec<PathPoint>,
    /// The key points still to be flown from the join on, each at its pattern height.
    pub key_points: Vec<PathPoint>,
}

/// A failed terrain check.
#[derive(Debug, thiserror::Error)]
pub enum TerrainReachError<E: std::error::Error + 'static> {
    /// Re-flying the path failed.
    #[error(transparent)]
    Descent(#[from] DescentError),
    /// The circuit could not be built.
    #[error(transparent)]
    Circuit(#[from] CircuitError),
    /// The terrain could not be checked.
    #[error(transparent)]
    Clearance(#[from] ClearanceError<E>),
}

/// The radius of the circuit area about the aiming point (m): the farthest key point.
pub fn circuit_area_radius_m(circuit: &Circuit) -> f64 {
    KeyPoint::ALL
        .iter()
        .map(|&k| circuit.point(k, CircuitDirection::Clockwise).0.norm())
        .fold(0.0, f64::max)
}

/// A vertex of a flown path by where it comes from: a vertex of the polyline, the point where
/// the polyline enters the circuit area, or a key point.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Vertex {
    At(usize),
    Entry,
    Key(usize),
}

/// Where a polyline of `n` vertices enters the circuit area: the first vertex inside and the
/// parameter t of the entry on the piece before it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Split {
    /// It starts inside.
    Inside(usize),
    /// It never enters: the circuit part is the last vertex alone.
    Never(usize),
    /// It enters on the piece to vertex `first` (≥ 1), at `t` along it.
    Enters { first: usize, t: f64, n: usize },
}

impl Split {
    /// Where the polyline through `positions` first comes within `radius` of `iap`.
    fn of(positions: &[Vec2], iap: Vec2, radius: f64) -> Self {
        let n = positions.len();
        let inside = |p: &Vec2| {
            let d = *p - iap;
            d.dot(d) <= radius * radius
        };
        match positions.iter().position(inside) {
            Some(0) => Split::Inside(n),
            None => Split::Never(n),
            Some(first) => Split::Enters {
                first,
                t: circle_entry(positions[first - 1] - iap, positions[first] - iap, radius),
                n,
            },
        }
    }

    /// The vertices before the circuit area (empty if it starts inside) and from there on (at
    /// least the last vertex; none for an empty polyline).
    fn parts(&self) -> (Vec<Vertex>, Vec<Vertex>) {
        match *self {
            Split::Inside(n) => (Vec::new(), (0..n).map(Vertex::At).collect()),
            Split::Never(n) => (
                (0..n).map(Vertex::At).collect(),
                n.checked_sub(1).map(Vertex::At).into_iter().collect(),
            ),
            Split::Enters { first, n, .. } => {
                let before = (0..first).map(Vertex::At).chain([Vertex::Entry]);
                let after = std::iter::once(Vertex::Entry).chain((first..n).map(Vertex::At));
                (before.collect(), after.collect())
            }
        }
    }
}

/// The path flown for an option whose straight glide's altitudes are taken only when asked for
/// (each read off the glide's profile, method §14.11, eq 99): its vertex positions, the known
/// altitudes, where it enters the circuit area and its key points. [`PathPlan::flown`] takes
/// them all.
#[derive(Debug, Clone)]
pub struct PathPlan {
    /// The delay, the turn's chords, the exit speed change, then the straight glide's vertices.
    positions: Vec<Vec2>,
    /// Altitude of each vertex (m AMSL), NaN for a glide vertex not taken yet.
    alts: Vec<f64>,
    /// Per vertex, the first vertex from it on whose altitude is known (the last vertex until
    /// none is).
    next_known: Vec<usize>,
    /// Index of the straight glide's first vertex.
    glide_start: usize,
    /// Ground track of the straight glide (rad).
    track_rad: f64,
    /// Its length (m) and number of pieces.
    glide_m: f64,
    glide_pieces: usize,
    split: Split,
    key_points: Vec<PathPoint>,
}

impl PathPlan {
    /// The path flown for `result` from `query.start`: the delay to `delayed`, the turn of
    /// `result.turn_rad` on `turns` (the turn paths from `delayed`, right then left), the exit
    /// speed change and the straight glide to the join point, split at the circuit area of
    /// `circuit`; its glide's altitudes not taken yet. `None` when the option has no path.
    pub fn new(
        descent: &Descent,
        query: &ReachQuery,
        delayed: State,
        turns: &[TurnPath<'_>; 2],
        circuit: &Circuit,
        result: &ReachResult,
    ) -> Result<Option<Self>, DescentError> {
        let Some(turn_rad) = result.turn_rad else {
            return Ok(None);
        };
        let mut head = Vec::with_capacity(TURN_CHORDS_MAX + 3);
        head.extend([query.start, delayed]);
        let turn = match Side::of_turn(turn_rad) {
            Side::Right => &turns[0],
            Side::Left => &turns[1],
        };
        let angle = turn_rad.abs().min(TAU);
        let pieces = (angle / TURN_PIECE_RAD).ceil() as usize;
        let end = turn.at(angle)?;
        for k in 1..pieces {
            // A chord's end is a whole number of degrees: the composed turn's node when there is one.
            let a = (k as f64 * TURN_PIECE_RAD).min(angle);
            let state = match turn.at_whole_degrees(k * TURN_PIECE_DEGREES) {
                Some(node) if a < angle => node,
                _ => turn.at(a)?.state,
            };
            head.push(state);
        }
        if pieces > 0 {
            head.push(end.state);
        }
        let to_join = result.join.point - end.state.position;
        let track_rad = to_join.bearing();
        let leg_eas_mps = descent
            .motion(Hold::Track(track_rad), end.state.alt_m)?
            .v_eas_mps;
        let s = descent.roll_out(&end, leg_eas_mps);
        head.push(s);
        let glide_m = to_join.norm();
        let glide_pieces = ((glide_m / LEG_PIECE_M).ceil() as usize).max(1);
        let n = head.len() + glide_pieces;
        let mut positions: Vec<Vec2> = Vec::with_capacity(n);
        positions.extend(head.iter().map(|s| s.position));
        let mut alts: Vec<f64> = Vec::with_capacity(n);
        alts.extend(head.iter().map(|s| s.alt_m));
        for k in 1..=glide_pieces {
            let d = glide_m * k as f64 / glide_pieces as f64;
            positions.push(s.position + to_join * (d / glide_m.max(f64::MIN_POSITIVE)));
            alts.push(f64::NAN);
        }
        let o = &result.option;
        let split = Split::of(&positions, o.iap, circuit_area_radius_m(circuit));
        let joined = KeyPoint::ALL
            .iter()
            .position(|&k| k == result.join.leg.key_point())
            .unwrap_or(0);
        let key_points = KeyPoint::ALL[joined..]
            .iter()
            .map(|&k| {
                let (p, height_m) = circuit.point(k, result.join.direction);
                PathPoint {
                    position: to_world(o.iap, o.landing_heading_rad, p),
                    alt_m: o.elevation_m + height_m,
                }
            })
            .collect();
        Ok(Some(PathPlan {
            positions,
            next_known: (0..n)
                .map(|i| if i < head.len() { i } else { n - 1 })
                .collect(),
            alts,
            glide_start: head.len() - 1,
            track_rad,
            glide_m,
            glide_pieces,
            split,
            key_points,
        }))
    }

    /// Distance (m) along the straight glide of its vertex `i`.
    fn glide_distance_m(&self, i: usize) -> f64 {
        self.glide_m * (i - self.glide_start) as f64 / self.glide_pieces as f64
    }

    /// The whole path, every glide altitude taken (the altitudes the glide loses).
    pub fn flown(mut self, descent: &Descent) -> Result<FlownPath, DescentError> {
        let mut glides = Glides::new(descent);
        for i in self.glide_start + 1..self.positions.len() {
            self.alt(&mut glides, i)?;
        }
        let (en_route, circuit_part) = self.split.parts();
        let point = |v: &Vertex| self.point(v);
        Ok(FlownPath {
            en_route: en_route.iter().map(point).collect(),
            circuit: circuit_part.iter().map(point).collect(),
            key_points: self.key_points.clone(),
        })
    }

    /// The altitude of vertex `i`, the glide's taken (and kept) now if not yet: read off
    /// `glides`, [`PROFILE_MARGIN_M`] below it (method §14.11, eq 99).
    fn alt(&mut self, glides: &mut Glides<'_>, i: usize) -> Result<f64, DescentError> {
        if self.alts[i].is_nan() {
            let from = self.alts[self.glide_start];
            let lost = glides.height_lost_m(self.track_rad, from, self.glide_distance_m(i))?;
            self.alts[i] = from - lost - PROFILE_MARGIN_M;
            self.next_known[i] = i;
            for k in (0..i).rev().take_while(|&k| self.alts[k].is_nan()) {
                self.next_known[k] = i;
            }
        }
        Ok(self.alts[i])
    }

    /// The polyline vertices `v` takes its altitude from.
    fn sources(&self, v: Vertex) -> [Option<usize>; 2] {
        match (v, self.split) {
            (Vertex::At(i), _) => [Some(i), None],
            (Vertex::Entry, Split::Enters { first, .. }) => [Some(first - 1), Some(first)],
            _ => [None, None],
        }
    }

    /// The vertex `v` with its altitude, which must be known.
    fn point(&self, v: &Vertex) -> PathPoint {
        match (*v, self.split) {
            (Vertex::At(i), _) => PathPoint {
                position: self.positions[i],
                alt_m: self.alts[i],
            },
            (Vertex::Entry, Split::Enters { first, t, .. }) => {
                let (a, b) = (first - 1, first);
                let (pa, pb) = (self.positions[a], self.positions[b]);
                PathPoint {
                    position: pa + (pb - pa) * t,
                    alt_m: self.alts[a] + (self.alts[b] - self.alts[a]) * t,
                }
            }
            (Vertex::Key(k), _) => self.key_points[k],
            // No entry vertex is made unless the path enters the circuit area. Were one asked
            // for all the same, an altitude of −∞ fails the clearance (the safe side) where NaN
            // would compare as neither blocked nor clear.
            (Vertex::Entry, _) => PathPoint {
                position: self.positions.first().copied().unwrap_or(Vec2::ZERO),
                alt_m: f64::NEG_INFINITY,
            },
        }
    }

    /// A lower bound on the altitude of `v` (method §14.11, eqs 94, 97): a known altitude itself;
    /// for a glide vertex not taken yet, the next taken glide vertex's altitude plus the least
    /// height a straight glide loses over the distance between them (`range`); the entry, the
    /// lower of its two vertices'.
    fn alt_floor_m(&self, v: Vertex, range: &RangeBound) -> f64 {
        let floor = |i: usize| {
            if !self.alts[i].is_nan() {
                return self.alts[i];
            }
            let j = self.next_known[i];
            let gap_m = self.glide_distance_m(j) - self.glide_distance_m(i);
            self.alts[j] + range.least_glide_height_m(gap_m)
        };
        match v {
            Vertex::Key(k) => self.key_points[k].alt_m,
            _ => self
                .sources(v)
                .into_iter()
                .flatten()
                .map(floor)
                .fold(f64::INFINITY, f64::min),
        }
    }
}

/// The glide profiles the paths of one query read their straight glides' altitudes from (method
/// §14.11, eq 99), one per track. In still air the glide does not depend on the track, so every
/// path reads the profile along track 0: one quadrature for the whole query.
#[derive(Debug)]
struct Glides<'d> {
    descent: &'d Descent,
    profiles: Vec<TrackGlideProfile<'d>>,
}

impl<'d> Glides<'d> {
    fn new(descent: &'d Descent) -> Self {
        Glides {
            descent,
            profiles: Vec::new(),
        }
    }

    /// Height (m) lost gliding `distance_m` along `track_rad` from `from_m`.
    fn height_lost_m(
        &mut self,
        track_rad: f64,
        from_m: f64,
        distance_m: f64,
    ) -> Result<f64, DescentError> {
        let track = if self.descent.wind.is_still() {
            0.0
        } else {
            track_rad.rem_euclid(TAU)
        };
        let i = match self.profiles.iter().position(|p| p.track_rad() == track) {
            Some(i) => i,
            None => {
                self.profiles.push(self.descent.track_glide_profile(track)?);
                self.profiles.len() - 1
            }
        };
        Ok(self.profiles[i].height_lost_m(from_m, distance_m)?)
    }
}

/// `path` split where it first comes within `radius` of `iap` (the circuit area): the part before
/// (empty if it starts inside) and the rest (at least the last vertex).
fn split_at_circuit_area(
    path: Vec<PathPoint>,
    iap: Vec2,
    radius: f64,
) -> (Vec<PathPoint>, Vec<PathPoint>) {
    let positions: Vec<Vec2> = path.iter().map(|p| p.position).collect();
    let plan = PathPlan {
        split: Split::of(&positions, iap, radius),
        next_known: (0..path.len()).collect(),
        alts: path.iter().map(|p| p.alt_m).collect(),
        positions,
        glide_start: 0,
        track_rad: 0.0,
        glide_m: 0.0,
        glide_pieces: 1,
        key_points: Vec::new(),
    };
    let (before, after) = plan.split.parts();
    let point = |v: &Vertex| plan.point(v);
    (
        before.iter().map(point).collect(),
        after.iter().map(point).collect(),
    )
}

/// The parameter t ∈ [0, 1] where the segment a → b (relative to the circle's centre) first comes
/// within `radius`; 1 when it never does before b.
fn circle_entry(a: Vec2, b: Vec2, radius: f64) -> f64 {
    let d = b - a;
    let (qa, qb, qc) = (d.dot(d), 2.0 * a.dot(d), a.dot(a) - radius * radius);
    if qa <= 0.0 || qc <= 0.0 {
        return 0.0;
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return 1.0;
    }
    ((-qb - disc.sqrt()) / (2.0 * qa)).clamp(0.0, 1.0)
}

/// Check `path` against `grid` (method §14.11, eq 89): en route against the en-route clearance,
/// the rest and the key points against the circuit clearance.
pub fn check_path<G: TerrainGrid>(
    grid: &G,
    path: &FlownPath,
    settings: &TerrainSettings,
) -> Result<TerrainCheck, ClearanceError<G::Error>> {
    let c = settings.clearances;
    let mut parts: Vec<(PathClearance, f64)> = Vec::with_capacity(2 + path.key_points.len());
    if !path.en_route.is_empty() {
        parts.push((
            path_clearance(grid, &path.en_route, &settings.quality)?,
            c.en_route_m,
        ));
    }
    parts.push((
        path_clearance(grid, &path.circuit, &settings.quality)?,
        c.circuit_m,
    ));
    for k in &path.key_points {
        parts.push((
            path_clearance(grid, std::slice::from_ref(k), &settings.quality)?,
            c.circuit_m,
        ));
    }
    Ok(verdict(parts, c.en_route_m))
}

/// The verdict on a path from the checks of its parts in path order, each with the clearance it
/// must keep: the critical point is the first part's lowest point of least slack.
fn verdict(parts: impl IntoIterator<Item = (PathClearance, f64)>, en_route_m: f64) -> TerrainCheck {
    let mut out = TerrainCheck {
        blocked: false,
        critical: None,
        required_clearance_m: en_route_m,
        first_unknown: None,
        cell_m: 0.0,
        coarse: false,
    };
    let mut least_slack = f64::INFINITY;
    for (part, required) in parts {
        out.cell_m = out.cell_m.max(part.cell_m);
        out.coarse |= part.coarse;
        if out.first_unknown.is_none() {
            out.first_unknown = part.first_unknown;
        }
        if let Some(critical) = part.critical {
            let slack = critical.clearance_m() - required;
            if slack < least_slack {
                least_slack = slack;
                out.critical = Some(critical);
                out.required_clearance_m = required;
            }
        }
    }
    out.blocked = least_slack < 0.0;
    out
}

/// Check the flown path of every result of `query`, turning on `turns` (the query's, shared with
/// its flat solve), against `grid` (method §14.11, eq 89), mark the
/// blocked ones unreachable, and rank again (method §11): blocked options rank with the ones no
/// path reaches. Each verdict is [`check_path`]'s on the [`PathPlan`]'s path, found taking only the
/// glide altitudes that can matter (method §14.11, eq 94).
pub fn check_reach_terrain<G: TerrainGrid>(
    descent: &Descent,
    query: &ReachQuery,
    turns: &StartTurns<'_>,
    results: &mut [ReachResult],
    grid: &G,
    settings: &TerrainSettings,
) -> Result<(), TerrainReachError<G::Error>> {
    if results.is_empty() {
        return Ok(());
    }
    let delayed = turns.delayed();
    let range = RangeBound::new(
        descent,
        query.start.alt_m,
        0.0,
        max_wind_mps(&descent.wind),
        descent.polar.limits().never_exceed_eas_mps,
        MIN_ALT_M,
    );
    let mut glides = Glides::new(descent);
    for r in results.iter_mut() {
        let sigma = descent
            .atmosphere
            .sigma(r.option.elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
        let circuit = Circuit::flown(
            &descent.polar,
            &query.circuit_speeds,
            sigma,
            query.circuit_bank_rad,
        )?;
        let Some(mut plan) = PathPlan::new(descent, query, delayed, turns.paths(), &circuit, r)?
        else {
            continue;
        };
        let check = check_plan(&mut glides, grid, &mut plan, settings, &range)?;
        r.reachable &= !check.blocked;
        r.terrain = Some(check);
    }
    results.sort_by(rank);
    Ok(())
}

/// The strongest wind at any altitude (m/s): a profile's is at a knot (it is linear between them
/// and constant beyond).
fn max_wind_mps(wind: &Wind) -> f64 {
    wind.breakpoints_m()
        .iter()
        .map(|&h| wind.at(h).norm())
        .fold(wind.at(0.0).norm(), f64::max)
}

/// [`check_path`] on the path of `plan`, by branch and bound (method §14.11, eq 94): the cells are
/// walked once; the pieces whose altitudes are known are checked; then, lowest bound first, each
/// piece whose lower bound on the slack (clearance less the clearance required) is not above the
/// least slack found has its glide altitudes taken and is checked, until none is left. A piece
/// left out cannot hold the least slack, so the verdict is [`check_path`]'s to the bit.
fn check_plan<G: TerrainGrid>(
    glides: &mut Glides<'_>,
    grid: &G,
    plan: &mut PathPlan,
    settings: &TerrainSettings,
    range: &RangeBound,
) -> Result<TerrainCheck, TerrainReachError<G::Error>> {
    let c = settings.clearances;
    let (en_route, circuit) = plan.split.parts();
    let mut parts: Vec<(Vec<Vertex>, f64)> = Vec::with_capacity(2 + plan.key_points.len());
    if !en_route.is_empty() {
        parts.push((en_route, c.en_route_m));
    }
    parts.push((circuit, c.circuit_m));
    parts.extend((0..plan.key_points.len()).map(|k| (vec![Vertex::Key(k)], c.circuit_m)));
    // The leading vertices of a part whose altitudes are flown, not taken (the delay, the turn's
    // chords, the exit): their pieces are bounded together first.
    let head = |vertices: &[Vertex]| {
        let flown = |v: &Vertex| matches!(*v, Vertex::At(i) if i <= plan.glide_start);
        vertices
            .iter()
            .take_while(|v| flown(v))
            .count()
            .saturating_sub(1)
    };
    let mut walks = parts
        .iter()
        .map(|(vertices, _)| {
            let positions: Vec<Vec2> = vertices.iter().map(|v| plan.point(v).position).collect();
            let when = WalkCells::WhenAsked {
                head: head(vertices),
            };
            CellWalk::new(grid, &positions, &settings.quality, when)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let ends =
        |vertices: &[Vertex], k: usize| (vertices[k], vertices[(k + 1).min(vertices.len() - 1)]);
    // The join's altitude anchors the bounds of the glide vertices before it.
    plan.alt(glides, plan.alts.len() - 1)?;
    // The lower bound (method §14.11, eq 94) on the slack of the pieces `pieces` of part `p`
    // under the cells' highest top `top_m`: from their ends' altitudes where they are known (the
    // delay, the turn, the key points), from their floors where not.
    let bound = |plan: &PathPlan, p: usize, pieces: std::ops::Range<usize>, top_m: f64| {
        let vertices = &parts[p].0;
        let last = vertices.len() - 1;
        (pieces.start..=pieces.end.min(last))
            .map(|i| plan.alt_floor_m(vertices[i], range))
            .fold(f64::INFINITY, f64::min)
            - top_m
            - parts[p].1
            - BOUND_MARGIN_M
    };
    let waiting = |plan: &PathPlan, p: usize, item: Item, top_m: f64| {
        let pieces = match item {
            Item::Piece(k) => k..k + 1,
            Item::Head(n) => 0..n,
        };
        Waiting {
            bound: bound(plan, p, pieces, top_m),
            part: p,
            item,
            top_m,
        }
    };
    let mut todo = Vec::with_capacity(walks.iter().map(CellWalk::piece_count).sum());
    for (p, walk) in walks.iter().enumerate() {
        let first = match walk.head() {
            Some((pieces, top_m)) => {
                todo.push(waiting(plan, p, Item::Head(pieces.end), top_m));
                pieces.end
            }
            None => 0,
        };
        for k in first..walk.piece_count() {
            if let Some(top_m) = walk.piece_top_m(k) {
                todo.push(waiting(plan, p, Item::Piece(k), top_m));
            }
        }
    }
    // Lowest bound first, taken off a heap only as far as the bounds stay below the least slack;
    // the order among equal bounds does not matter (ties go to the first in path order below).
    let mut todo = BinaryHeap::from(todo);
    // Per part: the first lowest point found and its piece; the least slack over the parts.
    let mut best: Vec<Option<(CriticalPoint, usize)>> = vec![None; parts.len()];
    let mut least_slack = f64::INFINITY;
    while let Some(Waiting {
        bound: first_bound,
        part: p,
        item,
        top_m,
    }) = todo.pop()
    {
        if first_bound > least_slack {
            break;
        }
        let k = match item {
            Item::Piece(k) => k,
            // The head's bound is its pieces' lowest: each is bounded now from its own blocks.
            Item::Head(_) => {
                for k in walks[p].open_head(grid)? {
                    if let Some(top_m) = walks[p].piece_top_m(k) {
                        todo.push(waiting(plan, p, Item::Piece(k), top_m));
                    }
                }
                continue;
            }
        };
        // The altitudes taken since may have raised the bound above the least slack, and the
        // piece's own cells may be lower than its cover's bound (method §14.11, eq 98): both are
        // cheaper than its altitudes.
        if bound(plan, p, k..k + 1, top_m) > least_slack {
            continue;
        }
        walks[p].walk_piece(grid, k)?;
        match walks[p].piece_top_m(k) {
            Some(cells_top_m) if bound(plan, p, k..k + 1, cells_top_m) <= least_slack => {}
            _ => continue,
        }
        let (u, v) = ends(&parts[p].0, k);
        for j in plan.sources(u).into_iter().chain(plan.sources(v)).flatten() {
            plan.alt(glides, j)?;
        }
        let (a, b) = (plan.point(&u), plan.point(&v));
        let Some(here) = walks[p].piece_critical(grid, k, a.alt_m, b.alt_m)? else {
            continue;
        };
        let first = best[p].is_none_or(|(cp, at)| {
            here.clearance_m() < cp.clearance_m()
                || (here.clearance_m() == cp.clearance_m() && k < at)
        });
        if first {
            best[p] = Some((here, k));
            least_slack = least_slack.min(here.clearance_m() - parts[p].1);
        }
    }
    let checked = walks
        .iter()
        .zip(&best)
        .map(|(walk, b)| walk.clearance(b.map(|(cp, _)| cp)));
    Ok(verdict(
        checked.zip(parts.iter().map(|(_, required)| *required)),
        c.en_route_m,
    ))
}

/// A piece, or the head, of a part waiting in [`check_plan`]'s branch and bound with its lower
/// bound on the slack (method §14.11, eq 94) under the top `top_m`; the lowest bound is the
/// greatest, so a [`BinaryHeap`] gives it first.
#[derive(Debug, Clone, Copy)]
struct Waiting {
    bound: f64,
    part: usize,
    item: Item,
    top_m: f64,
}

/// What waits in [`check_plan`]'s branch and bound.
#[derive(Debug, Clone, Copy)]
enum Item {
    /// One piece of the part.
    Piece(usize),
    /// Its first pieces, still bounded together ([`CellWalk::head`]).
    Head(usize),
}

impl PartialEq for Waiting {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Waiting {}

impl PartialOrd for Waiting {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Waiting {
    fn cmp(&self, other: &Self) -> Ordering {
        other.bound.total_cmp(&self.bound)
    }
}

/// The terrain-aware reachable height at one point for one join (method §14.11, eq 90).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainHeight {
    /// The lowest altitude from which the straight glide to the join keeps the clearances (m
    /// AMSL): the flat value raised by the largest shortfall along the way.
    pub required_alt_m: f64,
    /// The check of the glide from the flat altitude: blocked exactly when the terrain raised the
    /// height above the flat value, its critical point where that glide comes closest to its
    /// clearance.
    pub flat_glide: TerrainCheck,
}

impl TerrainHeight {
    /// The terrain raised the height above the flat value.
    pub fn limited(&self) -> bool {
        self.flat_glide.blocked
    }
}

/// The glide of a height-field point to its join, for [`terrain_height`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeGlide<'a> {
    /// The flat-earth glide from the point to the join: vertices at the altitudes that just reach
    /// the join (the first is the point at its flat required altitude, the last the join).
    pub cone: &'a [PathPoint],
    /// The aiming point of the site.
    pub iap: Vec2,
    /// Radius of the circuit area about the aiming point (m, [`circuit_area_radius_m`]).
    pub circuit_area_m: f64,
    /// The key points flown from the join on, at their pattern heights.
    pub key_points: &'a [PathPoint],
}

/// The terrain-aware reachable height (method §14.11, eq 90): h_T(p) = h_flat(p) + max(0, max over q of c(q) − (h_cone(q) − z̄(q))),
/// the flat value raised by the largest shortfall of the flat glide's clearance below the
/// clearance c that applies at q (en route, or inside the circuit area, whose key points are held
/// to the circuit clearance too). Raising the start by Δ raises the whole straight glide by Δ (the
/// glide loses the same height over the same distance; exactly so in still air), so this is the
/// lowest altitude whose glide keeps the clearances. `None` when the cone is empty.
pub fn terrain_height<G: TerrainGrid>(
    grid: &G,
    glide: &ConeGlide<'_>,
    settings: &TerrainSettings,
) -> Result<Option<TerrainHeight>, ClearanceError<G::Error>> {
    let Some(start) = glide.cone.first() else {
        return Ok(None);
    };
    let (en_route, circuit) =
        split_at_circuit_area(glide.cone.to_vec(), glide.iap, glide.circuit_area_m);
    let path = FlownPath {
        en_route,
        circuit,
        key_points: glide.key_points.to_vec(),
    };
    let check = check_path(grid, &path, settings)?;
    let shortfall = check.critical.map_or(0.0, |c| {
        (check.required_clearance_m - c.clearance_m()).max(0.0)
    });
    Ok(Some(TerrainHeight {
        required_alt_m: start.alt_m + shortfall,
        flat_glide: check,
    }))
}

/// The reachable height at `p` over terrain (method §14.11, eq 90): the least over `targets` of
/// that height on each target's Table 1 join (method §14.14, eq 86 for the flat value and the cone, read
/// off `table`), at or below `cap_alt_m`, with the target that achieves it. Targets are tried in
/// order of their flat value, which the terrain can only raise, so the search stops at the first flat
/// value above the best found.
pub fn reach_height_over_terrain<G: TerrainGrid>(
    p: Vec2,
    targets: &[CircuitTarget],
    table: &GlideTable,
    opts: &ReachHeightOptions,
    cap_alt_m: f64,
    grid: &G,
    settings: &TerrainSettings,
) -> Result<Option<(ReachHeight, TerrainHeight)>, ClearanceError<G::Error>> {
    let mut flat: Vec<_> = targets
        .iter()
        .enumerate()
        .filter_map(|(i, t)| required_alt_for(t, p, table, opts).map(|r| (i, r)))
        .filter(|(_, r)| r.0 <= cap_alt_m)
        .collect();
    flat.sort_by(|a, b| a.1 .0.total_cmp(&b.1 .0));
    let mut best: Option<(ReachHeight, TerrainHeight)> = None;
    for (i, (h, direction, leg, join, join_alt_m)) in flat {
        let bound = best.map_or(cap_alt_m, |b| b.0.required_alt_m);
        if h > bound {
            break;
        }
        let to_join = join - p;
        let (dist, track) = (to_join.norm(), to_join.bearing());
        let arrival = join_alt_m + opts.arrival_margin_m;
        let pieces = ((dist / LEG_PIECE_M).ceil() as usize).max(1);
        let mut cone = Vec::with_capacity(pieces + 1);
        for k in 0..=pieces {
            let s = dist * k as f64 / pieces as f64;
            // (dist · k / pieces can round past dist at the join: no negative distance.)
            let left = (dist - s).max(0.0);
            let Some(alt_m) = table.start_alt_m(track, arrival, opts.distance_factor * left) else {
                break;
            };
            cone.push(PathPoint {
                position: p + to_join * (s / dist.max(f64::MIN_POSITIVE)),
                alt_m,
            });
        }
        if cone.len() != pieces + 1 {
            continue;
        }
        let target = &targets[i];
        let key_points: Vec<PathPoint> = target
            .joins_from(direction, leg)
            .into_iter()
            .map(|(position, alt_m)| PathPoint { position, alt_m })
            .collect();
        let glide = ConeGlide {
            cone: &cone,
            iap: target.iap,
            circuit_area_m: target.join_radius_m(),
            key_points: &key_points,
        };
        let Some(mut t) = terrain_height(grid, &glide, settings)? else {
            continue;
        };
        // The turn allowance (method §14.14, eq 86) on top of the raised glide.
        t.required_alt_m += h - cone[0].alt_m;
        if t.required_alt_m <= bound {
            best = Some((
                ReachHeight {
                    required_alt_m: t.required_alt_m,
                    target_index: i,
                    direction,
                    leg,
                    join,
                    join_alt_m,
                },
                t,
            ));
        }
    }
    Ok(best)
}

/// A bearing-envelope vertex cut where its glide meets terrain plus the en-route clearance
/// (method §14.11, eq 89): the terrain-shaped footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintCut {
    /// The vertex: where the glide first comes closer than the clearance, else the sample's end.
    pub end: Vec2,
    /// The point of the cut, with the terrain held against there, if the glide was cut.
    pub cut: Option<CriticalPoint>,
    /// Every cell under the glide (to the cut) had known terrain.
    pub known: bool,
    /// The largest source cell under it (m).
    pub cell_m: f64,
    /// A cell under it was coarse.
    pub coarse: bool,
}

/// Cut each bearing-envelope sample (method §11, §14.8) from `start` where its glide — the chord
/// from the aircraft to the turn's end at the altitudes there, then the straight glide down to
/// the floor at `floor_alt_m`, its altitude linear in distance — first comes closer than the
/// en-route clearance to the terrain (method §14.11, eq 89).
pub fn cut_footprint<G: TerrainGrid>(
    grid: &G,
    start: &State,
    samples: &[EnvelopeSample],
    floor_alt_m: f64,
    settings: &TerrainSettings,
) -> Result<Vec<FootprintCut>, ClearanceError<G::Error>> {
    let c = settings.clearances.en_route_m();
    samples
        .iter()
        .map(|s| {
            let path = [
                PathPoint {
                    position: start.position,
                    alt_m: start.alt_m,
                },
                PathPoint {
                    position: s.turn_end,
                    alt_m: s.leg_start_alt_m,
                },
                PathPoint {
                    position: s.end,
                    alt_m: floor_alt_m,
                },
            ];
            let cut = first_below(grid, &path, c, &settings.quality)?;
            let end = cut.map_or(s.end, |q| q.position);
            // The statement covers the glide as far as it is flown.
            let flown: Vec<PathPoint> = match cut {
                Some(q) => {
                    let on_leg = (q.position - s.turn_end).dot(s.end - s.turn_end) >= 0.0
                        && (q.position - start.position).norm()
                            >= (s.turn_end - start.position).norm();
                    let last = PathPoint {
                        position: q.position,
                        alt_m: q.path_alt_m,
                    };
                    if on_leg {
                        vec![path[0], path[1], last]
                    } else {
                        vec![path[0], last]
                    }
                }
                None => path.to_vec(),
            };
            let check = path_clearance(grid, &flown, &settings.quality)?;
            Ok(FootprintCut {
                end,
                cut,
                known: check.is_known(),
                cell_m: check.cell_m,
                coarse: check.coarse,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::exact::tests::paper_still_air;
    use crate::reach::{reach, LandingOption, Margins, StartTurns};
    use crate::terrain::{Cell, GridGeometry};
    use crate::test_support::{terrain_full_walk, terrain_verdicts, PostField};

    /// A synthetic terrain: `f(x, y)` at posts every `step` metres, unknown outside `extent`.
    fn field<F: Fn(Vec2) -> f64>(step: f64, extent: f64, f: F) -> PostField<F> {
        PostField {
            geometry: GridGeometry::new(Vec2::new(-extent, -extent), step, step).unwrap(),
            extent,
            hole: None,
            known_cells: None,
            f,
        }
    }

    /// `grid` with the max-pooled cover of `n` × `n` cells the trait makes from its cells
    /// (method §14.11, eq 98), none for `None`.
    struct Covered<'g, G> {
        grid: &'g G,
        n: Option<i64>,
    }

    impl<G: TerrainGrid> TerrainGrid for Covered<'_, G> {
        type Error = G::Error;
        fn geometry(&self) -> GridGeometry {
            self.grid.geometry()
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, G::Error> {
            self.grid.cell_top_m(cell)
        }
        fn pool_cells(&self) -> Option<i64> {
            self.n
        }
    }

    fn query(alt_m: f64) -> ReachQuery {
        ReachQuery {
            start: State::at_origin(alt_m, 0.0),
            delay_s: 3.0,
            circuit_bank_rad: 30f64.to_radians(),
            circuit_speeds: Default::default(),
            margins: Margins::default(),
        }
    }

    /// The flat-earth answer to `q` for [`options`], each option checked over `grid` with the
    /// default settings.
    fn checked_over<G: TerrainGrid>(d: &Descent, q: &ReachQuery, grid: &G) -> Vec<ReachResult> {
        let mut results = reach(d, q, &options()).unwrap();
        let turns = StartTurns::new(d, q).unwrap();
        let settings = TerrainSettings::default();
        check_reach_terrain(d, q, &turns, &mut results, grid, &settings).unwrap();
        results
    }

    /// Two sites landing north: 12 km due north (behind the test's ridge) and 13 km north-north-west
    /// (its path passes west of the ridge's end).
    fn options() -> [LandingOption; 2] {
        [
            LandingOption {
                site_index: 0,
                iap: Vec2::new(0.0, 12_000.0),
                landing_heading_rad: 0.0,
                elevation_m: 0.0,
            },
            LandingOption {
                site_index: 1,
                iap: Vec2::new(-7000.0, 11_000.0),
                landing_heading_rad: 0.0,
                elevation_m: 0.0,
            },
        ]
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]

        /// Random rough terrain (with a ridge and random posts), random sites, altitudes, winds
        /// and clearances, in the standard atmosphere (whose glide altitudes are integrated),
        /// with and without a max-pooled cover of the grid: every option's verdict by branch and
        /// bound equals the full cell walk's to the bit.
        #[test]
        fn branch_and_bound_equals_the_full_walk(
            seed in proptest::prelude::any::<u64>(),
            alt_m in 700.0f64..2500.0,
            ridge_m in 0.0f64..1400.0,
            wind_kt in 0.0f64..25.0,
            wind_from_deg in 0.0f64..360.0,
            en_route_m in 50.0f64..300.0,
            pool in proptest::option::of(2i64..9),
            sites in proptest::collection::vec(
                (-14_000.0f64..14_000.0, -14_000.0f64..14_000.0, 0.0f64..360.0, 0.0f64..300.0),
                1..5,
            ),
        ) {
            let hash = move |p: Vec2| {
                let (c, r) = ((p.x / 90.0).round() as i64, (p.y / 90.0).round() as i64);
                let mut h = seed
                    ^ (c as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (r as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
                h ^= h >> 31;
                h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
                (h >> 11) as f64 / (1u64 << 53) as f64
            };
            let grid = field(90.0, 16_000.0, move |p: Vec2| {
                    let ridge = ridge_m * (-((p.x - 0.4 * p.y - 3000.0) / 600.0).powi(2)).exp();
                    150.0 + 250.0 * hash(p) + ridge
                });
            let wind = crate::aero::wind::from_met(wind_from_deg.to_radians(), wind_kt * 1852.0 / 3600.0);
            let d = Descent {
                atmosphere: crate::aero::atmosphere::Atmosphere::Isa,
                wind: if wind_kt < 1.0 { Wind::Calm } else { Wind::Constant(wind) },
                ..paper_still_air(30.0)
            };
            let q = query(alt_m);
            let options: Vec<LandingOption> = sites
                .iter()
                .enumerate()
                .map(|(i, &(x, y, heading_deg, z))| LandingOption {
                    site_index: i,
                    iap: Vec2::new(x, y),
                    landing_heading_rad: heading_deg.to_radians(),
                    elevation_m: z,
                })
                .collect();
            let settings = TerrainSettings {
                clearances: Clearances::new(en_route_m, 50.0).unwrap(),
                ..Default::default()
            };
            let mut results = reach(&d, &q, &options).unwrap();
            let want = terrain_full_walk(&d, &q, &results, &grid, &settings);
            let covered = Covered { grid: &grid, n: pool };
            check_reach_terrain(&d, &q, &StartTurns::new(&d, &q).unwrap(), &mut results, &covered, &settings).unwrap();
            proptest::prop_assert_eq!(terrain_verdicts(&results), want);
        }
    }

    #[test]
    fn clearances_are_checked_and_ordered() {
        assert_eq!(
            Clearances::new(-1.0, 0.0).unwrap_err().field,
            "terrain_clearance_m"
        );
        assert_eq!(
            Clearances::new(100.0, 120.0).unwrap_err().field,
            "circuit_clearance_m"
        );
        let c = Clearances::new(100.0, 100.0).unwrap();
        assert_eq!((c.en_route_m(), c.circuit_m()), (100.0, 100.0));
        assert_eq!(Clearances::default().en_route_m(), 150.0);
    }

    #[test]
    fn circle_entry_is_where_the_segment_meets_the_circle() {
        // From (−5, 0) to (5, 0) into a circle of radius 3: entry at x = −3, t = 0.2.
        let t = circle_entry(Vec2::new(-5.0, 0.0), Vec2::new(5.0, 0.0), 3.0);
        assert!((t - 0.2).abs() < 1e-12, "{t}");
        assert_eq!(
            circle_entry(Vec2::new(-5.0, 4.0), Vec2::new(5.0, 4.0), 3.0),
            1.0
        );
        assert_eq!(
            circle_entry(Vec2::new(0.0, 1.0), Vec2::new(5.0, 4.0), 3.0),
            0.0
        );
    }

    /// The flown path starts at the aircraft, ends at the join point, never climbs, and arrives
    /// with the option's spare height: start altitude minus the required height.
    #[test]
    fn the_flown_path_ends_at_the_join_with_the_spare_height() {
        let d = paper_still_air(30.0);
        let q = query(2000.0);
        let results = reach(&d, &q, &options()).unwrap();
        let delayed = d.delay(q.start, q.delay_s, f64::NEG_INFINITY).unwrap();
        let turns = d.turn_paths(delayed).unwrap();
        for r in &results {
            let best = d.polar.best_glide();
            let circuit =
                Circuit::at_bank(best.v_eas_mps, best.glide_ratio, 1.0, q.circuit_bank_rad)
                    .unwrap();
            let p = PathPlan::new(&d, &q, delayed, &turns, &circuit, r)
                .unwrap()
                .unwrap()
                .flown(&d)
                .unwrap();
            let all: Vec<PathPoint> = p.en_route.iter().chain(&p.circuit).copied().collect();
            assert_eq!(all[0].position, Vec2::ZERO);
            let last = all.last().unwrap();
            assert!((last.position - r.join.point).norm() < 1e-6, "{last:?}");
            let arrival = q.start.alt_m - r.required_height_m.unwrap();
            assert!(
                (last.alt_m - arrival).abs() < 0.5,
                "{} vs {arrival}",
                last.alt_m
            );
            assert!(all.windows(2).all(|w| w[1].alt_m <= w[0].alt_m + 1e-9));
            let radius = circuit_area_radius_m(&circuit);
            let entry = p.circuit[0].position - r.option.iap;
            assert!((entry.norm() - radius).abs() < 1e-6, "{entry:?} {radius}");
            assert_eq!(p.en_route.last(), p.circuit.first());
            assert!(!p.key_points.is_empty());
        }
    }

    /// A 1350 m ridge 5 km north blocks the site whose path crosses it low; the other, whose path
    /// passes west of the ridge's end, stays reachable and now ranks first. The blocked option says where and by how much.
    #[test]
    fn a_ridge_across_the_track_blocks_the_site_behind_it() {
        let d = paper_still_air(30.0);
        let q = query(1800.0);
        let ridge = field(50.0, 20_000.0, |p: Vec2| {
            if (p.y - 5000.0).abs() < 200.0 && p.x > -1500.0 {
                1350.0
            } else {
                0.0
            }
        });
        let results = reach(&d, &q, &options()).unwrap();
        assert_eq!(
            results[0].option.site_index, 0,
            "flat earth: the far site first"
        );
        assert!(results.iter().all(|r| r.reachable));
        let results = checked_over(&d, &q, &ridge);
        let (first, second) = (&results[0], &results[1]);
        assert_eq!(first.option.site_index, 1);
        assert!(first.reachable && !first.terrain.unwrap().blocked);
        let t = second.terrain.unwrap();
        assert!(t.blocked && !second.reachable, "{t:?}");
        let c = t.critical.unwrap();
        assert_eq!(c.terrain_m, 1350.0);
        assert!((c.position.y - 5000.0).abs() <= 250.0, "{c:?}");
        assert!(
            c.path_alt_m < 1350.0 + 150.0 && c.path_alt_m > 1350.0 - 200.0,
            "{c:?}"
        );
        assert_eq!(t.required_clearance_m, 150.0);
        assert!(t.first_unknown.is_none() && !t.coarse);
    }

    /// Flat ground 100 m below the circuit: the circuit clearance (50 m) applies to the key
    /// points (the final join is 152.4 m up), the en-route one would not allow the final join.
    #[test]
    fn circuit_key_points_are_held_to_the_circuit_clearance() {
        let d = paper_still_air(30.0);
        let q = query(2000.0);
        let flat = |z: f64| field(100.0, 30_000.0, move |_| z);
        let results = checked_over(&d, &q, &flat(90.0));
        assert!(results.iter().all(|r| r.reachable), "{results:?}");
        let t = results[0].terrain.unwrap();
        assert_eq!(t.required_clearance_m, 50.0);
        assert!(
            (t.min_clearance_m().unwrap() - (152.4 - 90.0)).abs() < 1e-9,
            "{t:?}"
        );
        let results = checked_over(&d, &q, &flat(110.0));
        assert!(results.iter().all(|r| !r.reachable));
    }

    /// Terrain outside the grid is unknown: said, and not taken as sea level or as a wall.
    #[test]
    fn unknown_terrain_is_stated_not_assumed() {
        let d = paper_still_air(30.0);
        let q = query(2000.0);
        let small = field(100.0, 6000.0, |_| 0.0);
        let results = checked_over(&d, &q, &small);
        let far = results.iter().find(|r| r.option.site_index == 0).unwrap();
        let t = far.terrain.unwrap();
        let u = t.first_unknown.unwrap();
        assert!((u.y - 6000.0).abs() < 200.0, "{u:?}");
        assert!(far.reachable && !t.blocked);
    }

    /// Still air, glide ratio 10, a join 10 km north at 200 m: the cone from the origin is
    /// 1200 m. A 100 m wide, 800 m ridge across the track at 5 km: the glide from H is at
    /// H − y/10 over it and must keep 150 m above 800 m up to its far edge (y = 5050 m), so the
    /// lowest start is 950 + 505 = 1455 m. The cell walk may add at most the height lost across the
    /// cells the ridge's posts touch (2 × 50 m / 10).
    #[test]
    fn the_height_field_is_raised_by_the_largest_shortfall() {
        let cone: Vec<PathPoint> = (0..=10)
            .map(|k| {
                let y = 1000.0 * f64::from(k);
                PathPoint {
                    position: Vec2::new(0.0, y),
                    alt_m: 200.0 + (10_000.0 - y) / 10.0,
                }
            })
            .collect();
        let glide = ConeGlide {
            cone: &cone,
            iap: Vec2::new(0.0, 11_000.0),
            circuit_area_m: 1500.0,
            key_points: &[],
        };
        let ridge = field(50.0, 20_000.0, |p: Vec2| {
            if (p.y - 5000.0).abs() <= 50.0 {
                800.0
            } else {
                0.0
            }
        });
        let h = terrain_height(&ridge, &glide, &TerrainSettings::default())
            .unwrap()
            .unwrap();
        assert!(h.limited(), "{h:?}");
        assert!(
            h.required_alt_m >= 1455.0 && h.required_alt_m <= 1455.0 + 10.0,
            "{h:?}"
        );
        let c = h.flat_glide.critical.unwrap();
        assert_eq!(
            (c.terrain_m, h.flat_glide.required_clearance_m),
            (800.0, 150.0)
        );
        let flat = field(50.0, 20_000.0, |_| 0.0);
        let h = terrain_height(&flat, &glide, &TerrainSettings::default())
            .unwrap()
            .unwrap();
        assert!(!h.limited() && h.required_alt_m == 1200.0, "{h:?}");
        let none = ConeGlide { cone: &[], ..glide };
        assert!(terrain_height(&flat, &none, &TerrainSettings::default())
            .unwrap()
            .is_none());
    }

    /// A 1000 m plateau from 4 km east: the eastward sample is cut where its glide comes down to
    /// 1150 m; the northward one keeps its end.
    #[test]
    fn the_footprint_is_cut_where_the_glide_meets_terrain_plus_clearance() {
        let start = State::at_origin(2000.0, 0.0);
        let sample = |bearing: f64| EnvelopeSample {
            bearing_rad: bearing,
            max_range_m: 20_000.0,
            end: Vec2::heading(bearing) * 20_000.0,
            turn_rad: 0.0,
            time_s: 0.0,
            turn_end: Vec2::heading(bearing) * 500.0,
            leg_start_alt_m: 1960.0,
            schedule: crate::manoeuvre::speeds::SpeedSchedule {
                turn_eas_mps: 46.0,
                bank_rad: 0.5,
                leg_start_eas_mps: 46.0,
                leg_end_eas_mps: 46.0,
                straight: crate::manoeuvre::integrate::StraightMode::ConstantHeading,
            },
        };
        let wall = field(
            50.0,
            30_000.0,
            |p: Vec2| if p.x > 4000.0 { 1000.0 } else { 0.0 },
        );
        let east = std::f64::consts::FRAC_PI_2;
        let cuts = cut_footprint(
            &wall,
            &start,
            &[sample(east), sample(0.0)],
            200.0,
            &TerrainSettings::default(),
        )
        .unwrap();
        let c = cuts[0].cut.unwrap();
        // The glide falls from 1960 m to the 200 m floor over the 19.5 km from the turn's end at
        // 500 m: it is down to 1150 m, the plateau plus 150 m, 810 / 1760 × 19 500 = 8974.4 m
        // further, at x = 9474.4 m. Northward, over the ground at 0 m, it ends at 200 m uncut.
        assert!((c.position.x - 9474.432).abs() < 0.01, "{c:?}");
        assert!((c.path_alt_m - 1150.0).abs() < 1e-9);
        assert_eq!(c.terrain_m, 1000.0);
        assert_eq!(cuts[0].end, c.position);
        assert!(cuts[0].known);
        assert!(cuts[1].cut.is_none() && cuts[1].end == sample(0.0).end);
    }

    /// Over terrain far below every glide (clearances 0) the terrain-aware height is the flat
    /// one at every point, whichever landing wins: no target is lost on the way (a cone whose
    /// last vertex rounds past the join once made one vanish).
    #[test]
    fn over_low_terrain_the_height_is_the_flat_one_everywhere() {
        use crate::reach::height::reach_height;
        use crate::table::glide_table::TableGrid;
        let g = 13.3731;
        let table = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(g)).unwrap();
        let circuit = Circuit::at_bank(46.115, g, 1.0, 45f64.to_radians()).unwrap();
        let targets = [
            CircuitTarget::new(0, Vec2::new(2585.7, 7412.9), 0.31, 359.0, &circuit),
            CircuitTarget::new(1, Vec2::new(-14573.8, -3584.5), 0.68, 417.0, &circuit),
            CircuitTarget::new(2, Vec2::new(5850.8, -43740.0), 0.79, 360.0, &circuit),
        ];
        let low = field(90.0, 80_000.0, |_| -1000.0);
        let settings = TerrainSettings {
            clearances: Clearances::new(0.0, 0.0).unwrap(),
            ..Default::default()
        };
        let opts = ReachHeightOptions::default();
        for i in 0..300 {
            let a = f64::from(i) * 0.7371;
            let r = 100.0 + 97.3 * f64::from(i);
            let p = Vec2::new(r * a.sin() + 1234.567, r * a.cos() - 765.4321);
            let flat = reach_height(p, &targets, &table, &opts, 3000.0, None);
            let over =
                reach_height_over_terrain(p, &targets, &table, &opts, 3000.0, &low, &settings)
                    .unwrap();
            match (flat, over) {
                (None, None) => {}
                (Some(f), Some((h, t))) => {
                    assert!(!t.limited(), "{p:?}: {t:?}");
                    assert!(
                        (f.required_alt_m - h.required_alt_m).abs() < 1e-9,
                        "{p:?}: flat {f:?}, over terrain {h:?}"
                    );
                }
                (f, o) => panic!("{p:?}: flat {f:?}, over terrain {o:?}"),
            }
        }
    }
}
