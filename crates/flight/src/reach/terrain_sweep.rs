//! The terrain-aware reachable height over a whole area at once (method §14.11, eqs 90, 92): for
//! map tiles, where a cell walk per pixel ([`super::terrain::reach_height_over_terrain`]) is
//! too slow.
//!
//! Eq 90's shortfall at q, S(q) = c(q) + z̄(q) − h_cone(q), depends on q and the join J only (the
//! flat glide that just reaches J from q), so along each ray out of J the shortfall of a point
//! is a running maximum, as in a viewshed sweep. Rays leave J at angles φ_0 + i·Δφ over the
//! area's angular window, close enough that the gap between two neighbours stays below one
//! cell of the grid everywhere out to the area's far edge: then no cell fits between them, and
//! every cell that a glide from a point of the wedge between rays i and i + 1 to J crosses is
//! crossed by one of the two rays. Each cell a ray crosses counts, in every later radial bin
//! (width Δr) of both wedges beside the ray, with its top plus the larger clearance it may
//! need, against the flat glide's altitude at the cell's nearest point to J, rounded down to a
//! bin and taken on the lower of the wedge's two tracks (method §14.11, eq 92). So the sweep is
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

/// The running maxima of eq 90's shortfall on the rays out of one join (method §14.11, eq 92).
#[derive(Debug, Clone)]
pub struct JoinSweep {
    join: Vec2,
    phi0: f64,
    dphi: f64,
    wedges: usize,
    dr: f64,
    bins: usize,
    /// Per wedge and radial bin: the largest shortfall from J out to that bin (−∞: none known).
    peak: Vec<f64>,
    /// Per wedge and bin: a cell from J out to that bin was unknown.
    unknown: Vec<bool>,
    /// The key points' shortfall (−∞: none known) and whether one was unknown.
    key_shortfall_m: f64,
    key_unknown: bool,
}

/// What the sweep says at one point for one join.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepShortfall {
    /// How far the flat glide from the point falls short of the clearances (m, ≥ 0).
    pub shortfall_m: f64,
    /// Some terrain under the glide or at a key point was unknown (not checked there).
    pub unknown: bool,
}

impl JoinSweep {
    /// Sweep `grid` out of `j` over `area` for glides read off `table` with distance factor
    /// `distance_factor` (method §14.11, eq 92).
    pub fn new<G: TerrainGrid>(
        grid: &G,
        j: &SweepJoin<'_>,
        table: &GlideTable,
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
        let dphi = span / wedges as f64;
        let dr = 0.5 * cell;
        let bins = (reach / dr).ceil() as usize + 1;
        let (en_route, circuit) = (
            settings.clearances.en_route_m(),
            settings.clearances.circuit_m(),
        );
        let quality = settings.quality;
        let top_of = |c: Cell| -> Result<Option<f64>, G::Error> {
            let coarse = grid.source_cell_m(c) > quality.coarse_cell_m;
            let allowance = if coarse {
                quality.coarse_allowance_m
            } else {
                0.0
            };
            Ok(grid.cell_top_m(c)?.map(|z| z + allowance))
        };
        // One ray: the flat glide's altitudes by bin, and per bin the largest clearance plus top
        // of the cells whose nearest point to J falls in it, and whether one was unknown.
        let ray = |i: usize,
                   profile: &mut Vec<Option<f64>>,
                   raw: &mut Vec<f64>,
                   unknown: &mut Vec<bool>|
         -> Result<(), G::Error> {
            let phi = phi0 + i as f64 * dphi;
            let dir = Vec2::new(phi.cos(), phi.sin());
            profile.clear();
            table.start_alt_profile(
                (-dir).bearing(),
                j.arrival_alt_m,
                distance_factor * dr,
                bins,
                profile,
            );
            raw.clear();
            raw.resize(bins, f64::NEG_INFINITY);
            unknown.clear();
            unknown.resize(bins, false);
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
                    (lo.x - j.join.x).max(j.join.x - hi.x).max(0.0),
                    (lo.y - j.join.y).max(j.join.y - hi.y).max(0.0),
                )
                .norm();
                let bin = ((near / dr) as usize).min(bins - 1);
                let far = Vec2::new(
                    (lo.x - j.iap.x).abs().max((hi.x - j.iap.x).abs()),
                    (lo.y - j.iap.y).abs().max((hi.y - j.iap.y).abs()),
                )
                .norm();
                let clearance = if far <= j.circuit_area_m {
                    circuit
                } else {
                    en_route
                };
                match top_of(c)? {
                    Some(z) => raw[bin] = raw[bin].max(z + clearance),
                    None => unknown[bin] = true,
                }
                Ok(())
            };
            traverse(grid, j.join, j.join + dir * reach, &mut visit)
        };
        let mut peak = vec![f64::NEG_INFINITY; wedges * bins];
        let mut unknown = vec![false; wedges * bins];
        let (mut prof_a, mut raw_a, mut unk_a) = (Vec::new(), Vec::new(), Vec::new());
        let (mut prof_b, mut raw_b, mut unk_b) = (Vec::new(), Vec::new(), Vec::new());
        ray(0, &mut prof_a, &mut raw_a, &mut unk_a)?;
        for w in 0..wedges {
            ray(w + 1, &mut prof_b, &mut raw_b, &mut unk_b)?;
            let (mut run, mut unk_run) = (f64::NEG_INFINITY, false);
            for b in 0..bins {
                let low = match (prof_a[b], prof_b[b]) {
                    (Some(x), Some(y)) => x.min(y),
                    // Beyond the table: no glide from here reaches J, nothing to raise.
                    _ => f64::INFINITY,
                };
                run = run.max(raw_a[b].max(raw_b[b]) - low);
                unk_run |= unk_a[b] | unk_b[b];
                peak[w * bins + b] = run;
                unknown[w * bins + b] = unk_run;
            }
            std::mem::swap(&mut prof_a, &mut prof_b);
            std::mem::swap(&mut raw_a, &mut raw_b);
            std::mem::swap(&mut unk_a, &mut unk_b);
        }
        let mut key_shortfall_m = f64::NEG_INFINITY;
        let mut key_unknown = false;
        for k in j.key_points {
            match top_of(geometry.cell_of(k.position))? {
                Some(z) => key_shortfall_m = key_shortfall_m.max(z + circuit - k.alt_m),
                None => key_unknown = true,
            }
        }
        Ok(JoinSweep {
            join: j.join,
            phi0,
            dphi,
            wedges,
            dr,
            bins,
            peak,
            unknown,
            key_shortfall_m,
            key_unknown,
        })
    }

    /// The shortfall of the flat glide from `p` (a point of the swept area) to the join.
    pub fn at(&self, p: Vec2) -> SweepShortfall {
        let rel = p - self.join;
        let u = (angle(rel) - self.phi0).rem_euclid(TAU) / self.dphi;
        let wedge = if u < self.wedges as f64 {
            u as usize
        } else if u - self.wedges as f64 <= 0.5 * (TAU / self.dphi - self.wedges as f64) {
            self.wedges - 1
        } else {
            0
        };
        let bin = ((rel.norm() / self.dr) as usize).min(self.bins - 1);
        let i = wedge * self.bins + bin;
        SweepShortfall {
            shortfall_m: self.peak[i].max(self.key_shortfall_m).max(0.0),
            unknown: self.unknown[i] || self.key_unknown,
        }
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

/// The terrain-aware field over one area (method §14.11, eqs 90, 92): each join's sweep built on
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

    /// Joins swept so far.
    pub fn sweeps_built(&self) -> usize {
        self.sweeps.iter().filter(|s| s.is_some()).count()
    }

    /// The shortfall at `p` on the sweep of `target`'s join `join`, swept on first use.
    fn shortfall(
        &mut self,
        target: usize,
        join: usize,
        p: Vec2,
    ) -> Result<SweepShortfall, G::Error> {
        let slot = target * 5 + join;
        if let Some(s) = &self.sweeps[slot] {
            return Ok(s.at(p));
        }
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
        let s = JoinSweep::new(
            self.grid,
            &j,
            self.table,
            self.opts.distance_factor,
            &self.area,
            &self.settings,
        )?;
        let out = s.at(p);
        self.sweeps[slot] = Some(s);
        Ok(out)
    }

    /// The terrain-aware reachable height at `p` (`None`: nothing reachable at or below the
    /// cap), trying target `hint` first (the previous pixel's winner).
    pub fn at(
        &mut self,
        p: Vec2,
        hint: Option<usize>,
    ) -> Result<Option<SweptHeight>, ClearanceError<G::Error>> {
        let g_max = self.table.g_max();
        if g_max <= 0.0 {
            return Ok(None);
        }
        let mut best: Option<SweptHeight> = None;
        let mut bound = self.cap_alt_m;
        let order = hint
            .filter(|&h| h < self.targets.len())
            .into_iter()
            .chain((0..self.targets.len()).filter(|&i| Some(i) != hint));
        for i in order {
            let t = &self.targets[i];
            if t.lower_bound_alt_m(p, &self.opts, g_max) > bound {
                continue;
            }
            let Some((h, direction, leg, join, join_alt_m)) =
                required_alt_for(t, p, self.table, &self.opts)
            else {
                continue;
            };
            if h > bound {
                continue;
            }
            let k = t.join_index_for(p);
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

    /// Against the per-point cell walk over the same grid (the independent reference, eq 90):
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
        assert!(swept.sweeps_built() <= 15);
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
        let s =
            JoinSweep::new(&flat, &j, &table(), 1.0, &area, &TerrainSettings::default()).unwrap();
        let reach = Vec2::new(20_000.0, 5_000.0).norm() + 2.0 * 100f64.hypot(125.0);
        assert!(reach * s.dphi < 100.0, "{}", reach * s.dphi);
        // The window is the area's angle from the join, ±atan(5/10) at the near side.
        assert!((s.wedges as f64 * s.dphi - 2.0 * 0.5f64.atan()).abs() < 1e-5);
        // Flat ground at 0 m: the glide arrives at 100 m, 50 m short of its 150 m clearance.
        let near = s.at(Vec2::new(10_000.0, 0.0));
        assert!(
            (near.shortfall_m - 50.0).abs() < 1e-9 && !near.unknown,
            "{near:?}"
        );
    }
}
