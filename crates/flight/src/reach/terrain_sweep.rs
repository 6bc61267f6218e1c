//! The terrain-aware reachable height over a whole area at once (method §14.11, eqs 90, 93): for
//! map tiles, where a cell walk per pixel ([`super::terrain::reach_height_over_terrain`]) is
//! too slow.
//!
//! The shortfall at q (method §14.11, eq 90), S(q) = c(q) + z̄(q) − h_cone(q), depends on q and the
//! join J only (the flat glide that just reaches J from q), so along each ray out of J the
//! shortfall of a point is a running maximum, as in a viewshed sweep. Rays leave J at angles φ_0 + i·Δφ over the
//! area's angular window, close enough that the gap between two neighbours stays below one
//! cell of the grid everywhere out to the area's far edge: then no cell fits between them, and
//! every cell that a glide from a point of the wedge between rays i and i + 1 to J crosses is
//! crossed by one of the two rays. Each cell a ray crosses counts, in every later radial bin
//! (width Δr) of both wedges beside the ray, with its top plus the larger clearance it may
//! need, against the flat glide's altitude at the cell's nearest point to J, rounded down to a
//! bin and taken on the lower of the wedge's two tracks (method §14.11, eq 93). So the sweep is
//! never below the per-pixel walk over the same grid (up to the walk's own altitude steps)
//! and above it by at most the terrain within one cell of the path plus Δr of glide.

use std::f64::consts::{PI, TAU};

use super::height::{
    required_alt_for, sector_of_join, CircuitTarget, ReachHeight, ReachHeightOptions,
};
use super::terrain::TerrainSettings;
use crate::table::glide_table::GlideTable;
use crate::terrain::clearance::traverse;
use crate::terrain::{Cell, ClearanceError, PathPoint, TerrainGrid};
use crate::Vec2;

/// Largest fraction of a cell the gap between neighbouring rays may reach at the far edge.
const GAP_FRACTION: f64 = 0.95;

/// The rectangle of the local plane an area's pixel centres lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepArea {
    /// South-west corner.
    pub min: Vec2,
    /// North-east corner.
    pub max: Vec2,
}

impl SweepArea {
    fn corners(&self) -> [Vec2; 4] {
        [
            self.min,
            Vec2::new(self.max.x, self.min.y),
            self.max,
            Vec2::new(self.min.x, self.max.y),
        ]
    }

    fn contains(&self, p: Vec2, margin: f64) -> bool {
        (self.min.x - margin..=self.max.x + margin).contains(&p.x)
            && (self.min.y - margin..=self.max.y + margin).contains(&p.y)
    }
}

/// One join point as the sweep sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepJoin<'a> {
    /// The join point.
    pub join: Vec2,
    /// The altitude the flat glide arrives at there (join altitude plus the arrival margin, m).
    pub arrival_alt_m: f64,
    /// The site's aiming point, centre of the circuit area.
    pub iap: Vec2,
    /// Radius of the circuit area (m).
    pub circuit_area_m: f64,
    /// The key points flown from the join on, at their pattern heights.
    pub key_points: &'a [PathPoint],
}

/// The running maxima of the shortfall (method §14.11, eq 90) on the rays out of one join
/// (method §14.11, eq 93), swept wedge by wedge as pixels first need them (a join serves only
/// its Table 1 sector, a part of the window).
#[derive(Debug, Clone)]
pub struct JoinSweep {
    join: Vec2,
    arrival_alt_m: f64,
    iap: Vec2,
    circuit_area_m: f64,
    distance_factor: f64,
    settings: TerrainSettings,
    phi0: f64,
    dphi: f64,
    dr: f64,
    bins: usize,
    reach: f64,
    /// Per wedge, once swept.
    wedges: Vec<Option<Wedge>>,
    /// The last two rays swept (a wedge's neighbour shares one).
    rays: Vec<(usize, Ray)>,
    /// The key points' shortfall (−∞: none known) and whether one was unknown.
    key_shortfall_m: f64,
    key_unknown: bool,
}

/// One wedge's running maximum as a step function of the radial bin, and the first bin from
/// which some crossed cell was unknown.
#[derive(Debug, Clone)]
struct Wedge {
    /// (first bin, shortfall from there on), increasing; before the first: nothing known.
    steps: Vec<(u32, f64)>,
    unknown_from: u32,
}

/// One ray: the flat glide's altitude by bin (`None` beyond the table), the largest clearance
/// plus top of the cells whose nearest point to J falls in each bin, and whether one was unknown.
#[derive(Debug, Clone, Default)]
struct Ray {
    profile: Vec<Option<f64>>,
    raw: Vec<f64>,
    unknown: Vec<bool>,
}

/// What the sweep says at one point for one join.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepShortfall {
    /// How far the flat glide from the point falls short of the clearances (m, ≥ 0).
    pub shortfall_m: f64,
    /// Some terrain under the glide or at a key point was unknown (not checked there).
    pub unknown: bool,
}

/// The top of `c` on `grid` plus the coarse allowance where its source is coarse.
fn top_of<G: TerrainGrid>(
    grid: &G,
    c: Cell,
    settings: &TerrainSettings,
) -> Result<Option<f64>, G::Error> {
    let q = settings.quality;
    let allowance = if grid.source_cell_m(c) > q.coarse_cell_m {
        q.coarse_allowance_m
    } else {
        0.0
    };
    Ok(grid.cell_top_m(c)?.map(|z| z + allowance))
}

impl JoinSweep {
    /// The sweep of `grid` out of `j` over `area` for glides with distance factor
    /// `distance_factor` (method §14.11, eq 93): its rays and bins, and the key points checked.
    pub fn new<G: TerrainGrid>(
        grid: &G,
        j: &SweepJoin<'_>,
        distance_factor: f64,
        area: &SweepArea,
        settings: &TerrainSettings,
    ) -> Result<Self, G::Error> {
        let geometry = grid.geometry();
        let cell = geometry.col_step_m().min(geometry.row_step_m());
        let diagonal = geometry.col_step_m().hypot(geometry.row_step_m());
        let corners = area.corners();
        let reach = corners
            .iter()
            .map(|c| (*c - j.join).norm())
            .fold(0.0, f64::max)
            + 2.0 * diagonal;
        let (phi0, span) = if area.contains(j.join, diagonal) {
            (0.0, TAU)
        } else {
            let centre = angle((area.min + area.max) * 0.5 - j.join);
            let rel = corners.map(|c| wrap_pi(angle(c - j.join) - centre));
            let lo = rel.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = rel.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (centre + lo - 1e-6, hi - lo + 2e-6)
        };
        let dphi_max = GAP_FRACTION * 2.0 * (cell / (2.0 * reach)).atan();
        let wedges = ((span / dphi_max).ceil() as usize).max(1);
        let dr = 0.5 * cell;
        let mut key_shortfall_m = f64::NEG_INFINITY;
        let mut key_unknown = false;
        for k in j.key_points {
            match top_of(grid, geometry.cell_of(k.position), settings)? {
                Some(z) => {
                    key_shortfall_m =
                        key_shortfall_m.max(z + settings.clearances.circuit_m() - k.alt_m)
                }
                None => key_unknown = true,
            }
        }
        Ok(JoinSweep {
            join: j.join,
            arrival_alt_m: j.arrival_alt_m,
            iap: j.iap,
            circuit_area_m: j.circuit_area_m,
            distance_factor,
            settings: *settings,
            phi0,
            dphi: span / wedges as f64,
            dr,
            bins: (reach / dr).ceil() as usize + 1,
            reach,
            wedges: vec![None; wedges],
            rays: Vec::with_capacity(2),
            key_shortfall_m,
            key_unknown,
        })
    }

    /// Wedges swept so far.
    pub fn wedges_swept(&self) -> usize {
        self.wedges.iter().filter(|w| w.is_some()).count()
    }

    /// Sweep ray `i` into `out`.
    fn ray<G: TerrainGrid>(
        &self,
        grid: &G,
        table: &GlideTable,
        i: usize,
        out: &mut Ray,
    ) -> Result<(), G::Error> {
        let geometry = grid.geometry();
        let (bins, dr, join, iap) = (self.bins, self.dr, self.join, self.iap);
        let phi = self.phi0 + i as f64 * self.dphi;
        let dir = Vec2::new(phi.cos(), phi.sin());
        out.profile.clear();
        table.start_alt_profile(
            (-dir).bearing(),
            self.arrival_alt_m,
            self.distance_factor * dr,
            bins,
            &mut out.profile,
        );
        out.raw.clear();
        out.raw.resize(bins, f64::NEG_INFINITY);
        out.unknown.clear();
        out.unknown.resize(bins, false);
        let (en_route, circuit) = (
            self.settings.clearances.en_route_m(),
            self.settings.clearances.circuit_m(),
        );
        let mut visit = |c: Cell, _t0: f64, _t1: f64| -> Result<(), G::Error> {
            let (a, b) = (
                geometry.position(c.col as f64, c.row as f64),
                geometry.position((c.col + 1) as f64, (c.row + 1) as f64),
            );
            let (lo, hi) = (
                Vec2::new(a.x.min(b.x), a.y.min(b.y)),
                Vec2::new(a.x.max(b.x), a.y.max(b.y)),
            );
            let near = Vec2::new(
                (lo.x - join.x).max(join.x - hi.x).max(0.0),
                (lo.y - join.y).max(join.y - hi.y).max(0.0),
            )
            .norm();
            let bin = ((near / dr) as usize).min(bins - 1);
            let far = Vec2::new(
                (lo.x - iap.x).abs().max((hi.x - iap.x).abs()),
                (lo.y - iap.y).abs().max((hi.y - iap.y).abs()),
            )
            .norm();
            let clearance = if far <= self.circuit_area_m {
                circuit
            } else {
                en_route
            };
            match top_of(grid, c, &self.settings)? {
                Some(z) => out.raw[bin] = out.raw[bin].max(z + clearance),
                None => out.unknown[bin] = true,
            }
            Ok(())
        };
        traverse(grid, join, join + dir * self.reach, &mut visit)
    }

    /// Ray `i`, swept unless it is one of the last two.
    fn cached_ray<G: TerrainGrid>(
        &mut self,
        grid: &G,
        table: &GlideTable,
        i: usize,
    ) -> Result<Ray, G::Error> {
        if let Some((_, r)) = self.rays.iter().find(|(k, _)| *k == i) {
            return Ok(r.clone());
        }
        let mut r = if self.rays.len() == 2 {
            self.rays.remove(0).1
        } else {
            Ray::default()
        };
        self.ray(grid, table, i, &mut r)?;
        self.rays.push((i, r.clone()));
        Ok(r)
    }

    /// Wedge `w` from its two rays (method §14.11, eq 93).
    fn sweep_wedge<G: TerrainGrid>(
        &mut self,
        grid: &G,
        table: &GlideTable,
        w: usize,
    ) -> Result<Wedge, G::Error> {
        let a = self.cached_ray(grid, table, w)?;
        let b = self.cached_ray(grid, table, w + 1)?;
        let mut steps = Vec::new();
        let mut run = f64::NEG_INFINITY;
        let mut unknown_from = self.bins as u32;
        for k in 0..self.bins {
            let low = match (a.profile[k], b.profile[k]) {
                (Some(x), Some(y)) => x.min(y),
                // Beyond the table: no glide from here reaches J, nothing to raise.
                _ => f64::INFINITY,
            };
            let s = a.raw[k].max(b.raw[k]) - low;
            if s > run {
                run = s;
                steps.push((k as u32, s));
            }
            if unknown_from == self.bins as u32 && (a.unknown[k] || b.unknown[k]) {
                unknown_from = k as u32;
            }
        }
        Ok(Wedge {
            steps,
            unknown_from,
        })
    }

    /// The shortfall of the flat glide from `p` (a point of the swept area) to the join, its
    /// wedge swept on first use over `grid` with `table`.
    pub fn at<G: TerrainGrid>(
        &mut self,
        grid: &G,
        table: &GlideTable,
        p: Vec2,
    ) -> Result<SweepShortfall, G::Error> {
        let rel = p - self.join;
        let n = self.wedges.len();
        let u = (angle(rel) - self.phi0).rem_euclid(TAU) / self.dphi;
        let w = if u < n as f64 {
            u as usize
        } else if u - n as f64 <= 0.5 * (TAU / self.dphi - n as f64) {
            n - 1
        } else {
            0
        };
        if self.wedges[w].is_none() {
            let wedge = self.sweep_wedge(grid, table, w)?;
            self.wedges[w] = Some(wedge);
        }
        let bin = ((rel.norm() / self.dr) as usize).min(self.bins - 1) as u32;
        let (peak, unknown) = match &self.wedges[w] {
            Some(wedge) => {
                let i = wedge.steps.partition_point(|&(b, _)| b <= bin);
                let peak = if i == 0 {
                    f64::NEG_INFINITY
                } else {
                    wedge.steps[i - 1].1
                };
                (peak, bin >= wedge.unknown_from)
            }
            None => (f64::NEG_INFINITY, false),
        };
        Ok(SweepShortfall {
            shortfall_m: peak.max(self.key_shortfall_m).max(0.0),
            unknown: unknown || self.key_unknown,
        })
    }
}

/// The terrain-aware reachable height at one point of a swept area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweptHeight {
    /// The height and the landing that achieves it.
    pub height: ReachHeight,
    /// The terrain raised it above the flat value.
    pub limited: bool,
    /// Part of the terrain under its glide was unknown (not checked there).
    pub unknown: bool,
}

/// The terrain-aware field over one area (method §14.11, eqs 90, 93): each join's sweep built on
/// first use, the least over the targets as in
/// [`super::terrain::reach_height_over_terrain`].
#[derive(Debug)]
pub struct SweptField<'a, G> {
    grid: &'a G,
    targets: &'a [CircuitTarget],
    table: &'a GlideTable,
    opts: ReachHeightOptions,
    cap_alt_m: f64,
    settings: TerrainSettings,
    area: SweepArea,
    /// By target and join index ([`CircuitTarget::joins`] order).
    sweeps: Vec<Option<JoinSweep>>,
}

impl<'a, G> SweptField<'a, G>
where
    G: TerrainGrid,
    G::Error: std::error::Error + 'static,
{
    /// The field over `area` for `targets`, glides read off `table`, margins `opts`, cap
    /// `cap_alt_m`, terrain `grid` (usually a [`crate::terrain::PooledGrid`] at the area's
    /// pixel size) and `settings`.
    pub fn new(
        grid: &'a G,
        targets: &'a [CircuitTarget],
        table: &'a GlideTable,
        opts: ReachHeightOptions,
        cap_alt_m: f64,
        settings: TerrainSettings,
        area: SweepArea,
    ) -> Self {
        SweptField {
            grid,
            targets,
            table,
            opts,
            cap_alt_m,
            settings,
            area,
            sweeps: vec![None; targets.len() * 5],
        }
    }

    /// Joins set up so far and the wedges swept over all of them.
    pub fn sweeps_built(&self) -> (usize, usize) {
        self.sweeps
            .iter()
            .flatten()
            .fold((0, 0), |(j, w), s| (j + 1, w + s.wedges_swept()))
    }

    /// The shortfall at `p` on the sweep of `target`'s join `join`, set up on first use.
    fn shortfall(
        &mut self,
        target: usize,
        join: usize,
        p: Vec2,
    ) -> Result<SweepShortfall, G::Error> {
        let slot = target * 5 + join;
        let mut sweep = match self.sweeps[slot].take() {
            Some(s) => s,
            None => {
                let t = &self.targets[target];
                let (position, alt_m) = t.joins()[join];
                let (direction, leg) = sector_of_join(join);
                let key_points: Vec<PathPoint> = t
                    .joins_from(direction, leg)
                    .into_iter()
                    .map(|(position, alt_m)| PathPoint { position, alt_m })
                    .collect();
                let j = SweepJoin {
                    join: position,
                    arrival_alt_m: alt_m + self.opts.arrival_margin_m,
                    iap: t.iap,
                    circuit_area_m: t.join_radius_m(),
                    key_points: &key_points,
                };
                JoinSweep::new(
                    self.grid,
                    &j,
                    self.opts.distance_factor,
                    &self.area,
                    &self.settings,
                )?
            }
        };
        let out = sweep.at(self.grid, self.table, p);
        self.sweeps[slot] = Some(sweep);
        out
    }

    /// The terrain-aware reachable height at `p` (`None`: nothing reachable at or below the
    /// cap), trying target `hint` first (the previous pixel's winner).
    pub fn at(
        &mut self,
        p: Vec2,
        hint: Option<usize>,
    ) -> Result<Option<SweptHeight>, ClearanceError<G::Error>> {
        let targets = self.targets;
        self.at_in_plane(p, targets, p, hint)
    }

    /// [`SweptField::at`] with the flat values and the Table 1 joins taken in another plane:
    /// `local` (the same targets, in the same order) at `p_local`, the point that is `p` in the
    /// swept area's plane. A tile takes its flat values block by block, each in its own plane
    /// (as its flat-earth twin does, so the terrain only ever raises it), and its sweeps in one.
    pub fn at_in_plane(
        &mut self,
        p: Vec2,
        local: &[CircuitTarget],
        p_local: Vec2,
        hint: Option<usize>,
    ) -> Result<Option<SweptHeight>, ClearanceError<G::Error>> {
        let g_max = self.table.g_max();
        if g_max <= 0.0 {
            return Ok(None);
        }
        let mut best: Option<SweptHeight> = None;
        let mut bound = self.cap_alt_m;
        let n = local.len().min(self.targets.len());
        let order = hint
            .filter(|&h| h < n)
            .into_iter()
            .chain((0..n).filter(|&i| Some(i) != hint));
        for i in order {
            let t = &local[i];
            if t.lower_bound_alt_m(p_local, &self.opts, g_max) > bound {
                continue;
            }
            let Some((h, direction, leg, join, join_alt_m)) =
                required_alt_for(t, p_local, self.table, &self.opts)
            else {
                continue;
            };
            if h > bound {
                continue;
            }
            let k = t.join_index_for(p_local);
            let s = self.shortfall(i, k, p).map_err(ClearanceError::Grid)?;
            let v = h + s.shortfall_m;
            if v <= bound {
                bound = v;
                best = Some(SweptHeight {
                    height: ReachHeight {
                        required_alt_m: v,
                        target_index: i,
                        direction,
                        leg,
                        join,
                        join_alt_m,
                    },
                    limited: s.shortfall_m > 0.0,
                    unknown: s.unknown,
                });
            }
        }
        Ok(best)
    }
}

/// Mathematical angle of `v` (rad, anticlockwise from east).
fn angle(v: Vec2) -> f64 {
    v.y.atan2(v.x)
}

/// `a` wrapped to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    if w > PI {
        w - TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manoeuvre::circuit::Circuit;
    use crate::reach::terrain::{reach_height_over_terrain, Clearances};
    use crate::table::glide_table::TableGrid;
    use crate::terrain::{GridGeometry, PooledGrid};
    use std::convert::Infallible;

    /// Posts of `f` every `step` m (east) × `step · 1.25` m (south), unknown outside `extent`
    /// and in a nodata hole of 1.2 km radius.
    struct Field<F: Fn(Vec2) -> f64> {
        step: f64,
        extent: f64,
        f: F,
    }

    impl<F: Fn(Vec2) -> f64> TerrainGrid for Field<F> {
        type Error = Infallible;
        fn geometry(&self) -> GridGeometry {
            let y0 = self.extent;
            GridGeometry::new(Vec2::new(-self.extent, y0), self.step, -1.25 * self.step).unwrap()
        }
        fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Infallible> {
            let g = self.geometry();
            let mut top = f64::NEG_INFINITY;
            for (dc, dr) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = g.position((cell.col + dc) as f64, (cell.row + dr) as f64);
                let hole = (p - Vec2::new(4000.0, -3000.0)).norm() < 1200.0;
                if p.x.abs() > self.extent || p.y.abs() > self.extent || hole {
                    return Ok(None);
                }
                top = top.max((self.f)(p));
            }
            Ok(Some(top))
        }
    }

    /// Ridges up to 950 m, slope at most 600·(1/2700 + 1/1900) < 0.54.
    fn ridges(p: Vec2) -> f64 {
        350.0 + 600.0 * (p.x / 2700.0).sin() * (p.y / 1900.0).cos()
    }

    /// A glide ratio that depends on the track and the altitude (a wind-like table).
    fn table() -> GlideTable {
        GlideTable::from_integrand(TableGrid::standard(), |chi, h| {
            Some(30.0 * (1.0 + 0.2 * chi.cos()) * (1.0 + h / 20_000.0))
        })
        .unwrap()
    }

    fn targets() -> Vec<CircuitTarget> {
        let circuit = Circuit::at_bank(46.115, 13.3731, 1.0, 45f64.to_radians()).unwrap();
        vec![
            CircuitTarget::new(0, Vec2::new(2585.7, 7412.9), 0.31, 520.0, &circuit),
            CircuitTarget::new(1, Vec2::new(-14573.8, -3584.5), 0.68, 417.0, &circuit),
            CircuitTarget::new(2, Vec2::new(5850.8, -19740.0), 3.79, 360.0, &circuit),
        ]
    }

    /// Against the per-point cell walk over the same grid (the independent reference, method
    /// §14.11, eq 90):
    /// never more than 1 m below it, above it by at most the terrain within two cell diagonals
    /// of the path (slope × 2 diagonals) plus one radial bin of glide, and raised by the ridges
    /// at many points; where the walk met unknown terrain the sweep says so too. Pooled 3 × 2,
    /// it is still never below the walk.
    #[test]
    fn the_sweep_holds_to_the_per_point_walk() {
        let table = table();
        let targets = targets();
        let opts = ReachHeightOptions::default();
        let settings = TerrainSettings {
            clearances: Clearances::new(150.0, 50.0).unwrap(),
            ..Default::default()
        };
        let fine = Field {
            step: 90.0,
            extent: 20_000.0,
            f: ridges,
        };
        let area = SweepArea {
            min: Vec2::new(-12_000.0, -9_000.0),
            max: Vec2::new(13_000.0, 14_000.0),
        };
        let pooled =
            PooledGrid::new(&fine, 3, 2, Vec2::new(-40e3, -40e3), Vec2::new(40e3, 40e3)).unwrap();
        let mut swept = SweptField::new(&fine, &targets, &table, opts, 5000.0, settings, area);
        let mut coarse = SweptField::new(&pooled, &targets, &table, opts, 5000.0, settings, area);
        let diagonal = 90f64.hypot(112.5);
        let above_m = 0.54 * 2.0 * diagonal + 45.0 / 30.0 + 1.0;
        let (mut limited, mut unknown, mut n) = (0, 0, 0);
        for i in 0..31 {
            for k in 0..29 {
                let p = Vec2::new(
                    area.min.x + (area.max.x - area.min.x) * i as f64 / 30.0,
                    area.min.y + (area.max.y - area.min.y) * k as f64 / 28.0,
                );
                let (walk, t) =
                    reach_height_over_terrain(p, &targets, &table, &opts, 5000.0, &fine, &settings)
                        .unwrap()
                        .unwrap();
                let s = swept.at(p, None).unwrap().unwrap();
                let c = coarse.at(p, None).unwrap().unwrap();
                let (w, got) = (walk.required_alt_m, s.height.required_alt_m);
                assert!(got >= w - 1.0, "{p:?}: sweep {got} below walk {w}");
                assert!(got <= w + above_m, "{p:?}: sweep {got}, walk {w}");
                assert!(
                    c.height.required_alt_m >= w - 1.0,
                    "{p:?}: pooled {c:?}, walk {w}"
                );
                if t.first_unknown.is_some() {
                    assert!(s.unknown, "{p:?}: the walk met unknown terrain");
                    unknown += 1;
                }
                limited += usize::from(t.limited && s.limited);
                n += 1;
            }
        }
        assert!(limited > n / 5, "{limited} of {n} raised");
        assert!(unknown > 10, "{unknown} of {n} over unknown terrain");
        let (joins, wedges) = swept.sweeps_built();
        assert!(joins <= 15 && wedges > 0, "{joins} joins, {wedges} wedges");
    }

    /// The gap between neighbouring rays stays under a cell at the far edge, and a point in the
    /// window finds its own wedge.
    #[test]
    fn rays_are_a_cell_apart_at_the_far_edge() {
        let flat = Field {
            step: 100.0,
            extent: 50_000.0,
            f: |_| 0.0,
        };
        let area = SweepArea {
            min: Vec2::new(10_000.0, -5_000.0),
            max: Vec2::new(20_000.0, 5_000.0),
        };
        let j = SweepJoin {
            join: Vec2::ZERO,
            arrival_alt_m: 100.0,
            iap: Vec2::ZERO,
            circuit_area_m: 0.0,
            key_points: &[],
        };
        let mut s = JoinSweep::new(&flat, &j, 1.0, &area, &TerrainSettings::default()).unwrap();
        let reach = Vec2::new(20_000.0, 5_000.0).norm() + 2.0 * 100f64.hypot(125.0);
        assert!(reach * s.dphi < 100.0, "{}", reach * s.dphi);
        // The window is the area's angle from the join, ±atan(5/10) at the near side.
        assert!((s.wedges.len() as f64 * s.dphi - 2.0 * 0.5f64.atan()).abs() < 1e-5);
        // Flat ground at 0 m: the glide arrives at 100 m, 50 m short of its 150 m clearance.
        let near = s.at(&flat, &table(), Vec2::new(10_000.0, 0.0)).unwrap();
        assert_eq!(s.wedges_swept(), 1);
        assert!(
            (near.shortfall_m - 50.0).abs() < 1e-9 && !near.unknown,
            "{near:?}"
        );
    }
}
