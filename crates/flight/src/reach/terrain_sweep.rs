//! The terrain-aware reachable height over a whole area at once (method §14.11, eqs 90, 93, 95):
//! for map tiles, where a cell walk per pixel ([`super::terrain::reach_height_over_terrain`]) is
//! too slow.
//!
//! The shortfall at q (method §14.11, eq 90), S(q) = c(q) + z̄(q) − h_cone(q), depends on q and the
//! join J only (the flat glide that just reaches J from q), so along each ray out of J the
//! shortfall of a point is a running maximum, as in a viewshed sweep. A [`JoinField`] holds the
//! rays of one join over the whole circle, at angles i·Δφ, close enough that the gap between two
//! neighbours stays below one cell of the grid out to the farthest point whose flat glide reaches
//! J under the cap: then no cell fits between them, and every cell that a glide from a point of
//! the wedge between rays i and i + 1 to J crosses is crossed by one of the two rays. Each cell a
//! ray crosses counts, in every later radial bin (width Δr) of both wedges beside the ray, with
//! its top plus the larger clearance it may need, against the flat glide's altitude at the
//! cell's nearest point to J, rounded down to a bin and taken on the lower of the wedge's two
//! tracks (method §14.11, eq 93). So the sweep is never below the per-pixel walk over the same
//! grid (up to the walk's own altitude steps) and above it by at most the terrain within one
//! cell of the path plus Δr of glide.
//!
//! The rays do not depend on the area asked for, so a field is built in chunks of
//! [`CHUNK_WEDGES`] wedges as areas first need them and can serve every later area (a shell
//! keeps them across map tiles and takes, per target, its flat value plus the shortfall of its
//! join); distances in the join's plane are scaled so that the field holds for any other plane
//! a caller measures its glides in (method §14.11, eq 95).

use std::f64::consts::TAU;

use super::height::{sector_of_join, CircuitTarget, ReachHeightOptions};
use super::terrain::TerrainSettings;
use crate::table::glide_table::GlideTable;
use crate::terrain::clearance::traverse;
use crate::terrain::{Cell, PathPoint, TerrainGrid};
use crate::Vec2;

/// Largest fraction of a cell the gap between neighbouring rays may reach at the far end.
const GAP_FRACTION: f64 = 0.95;

/// Wedges swept together (one run of rays, each shared by the two wedges beside it): the unit a
/// field is built and kept in.
pub const CHUNK_WEDGES: usize = 64;

/// Rays run this fraction farther than the farthest point whose flat glide reaches the join
/// under the cap (method §14.11, eq 95): a margin on the table's largest glide ratio.
const REACH_MARGIN: f64 = 0.05;

/// The rays of one join over the whole circle (method §14.11, eqs 93, 95): their geometry, the
/// join's key points checked, and the chunks of wedges swept on demand
/// ([`JoinField::sweep_chunk`]).
#[derive(Debug, Clone)]
pub struct JoinField {
    join: Vec2,
    arrival_alt_m: f64,
    iap: Vec2,
    circuit_area_m: f64,
    distance_factor: f64,
    distance_scale: f64,
    settings: TerrainSettings,
    dphi: f64,
    wedges: usize,
    dr: f64,
    bins: usize,
    reach: f64,
    /// The key points' shortfall (−∞: none known) and whether one was unknown.
    key_shortfall_m: f64,
    key_unknown: bool,
}

/// Where a point falls in a [`JoinField`]: its chunk, its wedge in the chunk and its radial bin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Spot {
    /// Chunk index.
    pub chunk: usize,
    wedge: usize,
    bin: u32,
}

/// The running maxima of [`CHUNK_WEDGES`] wedges of one join (method §14.11, eq 93): per wedge a
/// step function of the radial bin, and the first bin from which some crossed cell was unknown.
#[derive(Debug, Clone, PartialEq)]
pub struct WedgeChunk {
    /// Where each wedge's steps start in `steps`, and the end.
    starts: Vec<u32>,
    /// (first bin, shortfall from there on), increasing per wedge; before a wedge's first:
    /// nothing known.
    steps: Vec<(u32, f64)>,
    unknown_from: Vec<u32>,
}

impl WedgeChunk {
    /// Bytes the chunk holds (what a cache of fields weighs it by).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        (self.starts.capacity() + self.unknown_from.capacity()) * size_of::<u32>()
            + self.steps.capacity() * size_of::<(u32, f64)>()
            + size_of::<Self>()
    }
}

/// One ray: the largest clearance plus top of the cells whose nearest point to J falls in each
/// bin, and whether one was unknown.
#[derive(Debug, Clone, Default)]
struct Ray {
    raw: Vec<f64>,
    unknown: Vec<bool>,
}

/// What the sweep says at one point for one join.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepShortfall {
    /// How far the flat glide from the point falls short of the clearances (m, ≥ 0; +∞ beyond
    /// the field's reach, where no glide under the cap reaches the join).
    pub shortfall_m: f64,
    /// Some terrain under the glide or at a key point was unknown (not checked there).
    pub unknown: bool,
}

impl SweepShortfall {
    /// Nothing to raise: the flat field.
    pub const NONE: SweepShortfall = SweepShortfall {
        shortfall_m: 0.0,
        unknown: false,
    };

    /// Beyond a field's reach ([`JoinField::locate`] is `None`): no glide from there reaches the
    /// join under the cap.
    pub const UNREACHED: SweepShortfall = SweepShortfall {
        shortfall_m: f64::INFINITY,
        unknown: false,
    };
}

/// The top of `c` on `grid` plus the coarse allowance where its source is coarse.
fn top_of<G: TerrainGrid>(
    grid: &G,
    c: Cell,
    settings: &TerrainSettings,
) -> Result<Option<f64>, G::Error> {
    let q = settings.quality;
    // The source cell is looked up only when an allowance would be added.
    let allowance = if q.coarse_allowance_m != 0.0 && grid.source_cell_m(c) > q.coarse_cell_m {
        q.coarse_allowance_m
    } else {
        0.0
    };
    Ok(grid.cell_top_m(c)?.map(|z| z + allowance))
}

impl JoinField {
    /// The field of `target`'s join `join` (in [`CircuitTarget::joins`] order) over `grid`, for
    /// glides read off `table` with margins `opts` under the cap `cap_alt_m`: rays out to the
    /// farthest point such a glide can start from, divided by `distance_scale` (≤ 1: the least
    /// ratio of a caller's distances to this plane's, method §14.11, eq 95), and the join's key
    /// points checked.
    #[allow(clippy::too_many_arguments)]
    pub fn new<G: TerrainGrid>(
        grid: &G,
        target: &CircuitTarget,
        join: usize,
        table: &GlideTable,
        opts: &ReachHeightOptions,
        cap_alt_m: f64,
        distance_scale: f64,
        settings: &TerrainSettings,
    ) -> Result<Self, G::Error> {
        let geometry = grid.geometry();
        let cell = geometry.col_step_m().min(geometry.row_step_m());
        let diagonal = geometry.col_step_m().hypot(geometry.row_step_m());
        let (position, alt_m) = target.joins()[join];
        let arrival_alt_m = alt_m + opts.arrival_margin_m;
        let distance_scale = distance_scale.clamp(f64::MIN_POSITIVE, 1.0);
        let reach = Self::glide_reach_m(target, join, table, opts, cap_alt_m) / distance_scale
            + 2.0 * diagonal;
        // Past the farthest corner of the known box every cell is unknown: the rays need be a
        // cell apart, and binned, only out to there.
        let swept = grid.known_cells().map_or(reach, |(lo, hi)| {
            let (c, r) = ([lo.col, hi.col + 1], [lo.row, hi.row + 1]);
            let far = c
                .iter()
                .flat_map(|&c| r.iter().map(move |&r| (c, r)))
                .map(|(c, r)| (geometry.position(c as f64, r as f64) - position).norm())
                .fold(0.0, f64::max);
            reach.min(far + 2.0 * diagonal)
        });
        let dphi_max = GAP_FRACTION * 2.0 * (cell / (2.0 * swept)).atan();
        let wedges = ((TAU / dphi_max).ceil() as usize).max(1);
        let dr = 0.5 * cell;
        let (direction, leg) = sector_of_join(join);
        let mut key_shortfall_m = f64::NEG_INFINITY;
        let mut key_unknown = false;
        for (position, alt_m) in target.joins_from(direction, leg) {
            let k = PathPoint { position, alt_m };
            match top_of(grid, geometry.cell_of(k.position), settings)? {
                Some(z) => {
                    key_shortfall_m =
                        key_shortfall_m.max(z + settings.clearances.circuit_m() - k.alt_m)
                }
                None => key_unknown = true,
            }
        }
        Ok(JoinField {
            join: position,
            arrival_alt_m,
            iap: target.iap,
            circuit_area_m: target.join_radius_m(),
            distance_factor: opts.distance_factor,
            distance_scale,
            settings: *settings,
            dphi: TAU / wedges as f64,
            wedges,
            dr,
            bins: (swept / dr).ceil() as usize + 1,
            reach,
            key_shortfall_m,
            key_unknown,
        })
    }

    /// How far from `target`'s join `join` a glide under `cap_alt_m` may start, measured in the
    /// plane the glides are (the table's largest glide ratio over the height to the cap, with
    /// margins `opts`, and 5 % more): the rays of its field run this far, over the distance
    /// scale (method §14.11, eq 95).
    pub fn glide_reach_m(
        target: &CircuitTarget,
        join: usize,
        table: &GlideTable,
        opts: &ReachHeightOptions,
        cap_alt_m: f64,
    ) -> f64 {
        let arrival_alt_m = target.joins()[join].1 + opts.arrival_margin_m;
        (cap_alt_m - arrival_alt_m).max(0.0) * table.g_max().max(0.0)
            / opts.distance_factor.max(1.0)
            * (1.0 + REACH_MARGIN)
    }

    /// Chunks of [`CHUNK_WEDGES`] wedges the circle is divided into.
    pub fn chunks(&self) -> usize {
        self.wedges.div_ceil(CHUNK_WEDGES)
    }

    /// The box (south-west, north-east corners) the rays of chunk `k` run in: where a grid
    /// that remembers what it read ([`crate::terrain::PooledGrid`]) should remember, since the
    /// chunk's rays cross the cells near the join many times.
    pub fn chunk_box(&self, k: usize) -> (Vec2, Vec2) {
        let first = k * CHUNK_WEDGES;
        let end = (first + CHUNK_WEDGES).min(self.wedges);
        let (a, b) = (first as f64 * self.dphi, end as f64 * self.dphi);
        let swept = (self.bins - 1) as f64 * self.dr;
        // The ends of the arc and every axis direction between them.
        let quarter = std::f64::consts::FRAC_PI_2;
        let axes = ((a / quarter).ceil() as usize..=(b / quarter).floor() as usize)
            .map(|q| q as f64 * quarter);
        let (mut lo, mut hi) = (self.join, self.join);
        for phi in [a, b].into_iter().chain(axes) {
            let p = self.join + Vec2::new(phi.cos(), phi.sin()) * swept;
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        (lo, hi)
    }

    /// Where `p` falls, `None` beyond the rays' reach.
    pub fn locate(&self, p: Vec2) -> Option<Spot> {
        let rel = p - self.join;
        // Not `hypot`: no overflow to guard against here, and this runs per pixel and target.
        let d = (rel.x * rel.x + rel.y * rel.y).sqrt();
        if d.is_nan() || d > self.reach {
            return None;
        }
        let u = angle(rel).rem_euclid(TAU) / self.dphi;
        let w = (u as usize).min(self.wedges - 1);
        Some(Spot {
            chunk: w / CHUNK_WEDGES,
            wedge: w % CHUNK_WEDGES,
            bin: ((d / self.dr) as usize).min(self.bins - 1) as u32,
        })
    }

    /// The shortfall at `spot` (from [`JoinField::locate`]) read off its swept `chunk`.
    pub fn read(&self, chunk: &WedgeChunk, spot: Spot) -> SweepShortfall {
        let (a, b) = (
            chunk.starts[spot.wedge] as usize,
            chunk.starts[spot.wedge + 1] as usize,
        );
        let steps = &chunk.steps[a..b];
        let i = steps.partition_point(|&(b, _)| b <= spot.bin);
        let peak = if i == 0 {
            f64::NEG_INFINITY
        } else {
            steps[i - 1].1
        };
        SweepShortfall {
            shortfall_m: peak.max(self.key_shortfall_m).max(0.0),
            unknown: spot.bin >= chunk.unknown_from[spot.wedge] || self.key_unknown,
        }
    }

    /// Sweep ray `i` into `out`.
    fn ray<G: TerrainGrid>(&self, grid: &G, i: usize, out: &mut Ray) -> Result<(), G::Error> {
        let geometry = grid.geometry();
        let (bins, dr, join, iap) = (self.bins, self.dr, self.join, self.iap);
        let phi = i as f64 * self.dphi;
        let dir = Vec2::new(phi.cos(), phi.sin());
        out.raw.clear();
        out.raw.resize(bins, f64::NEG_INFINITY);
        out.unknown.clear();
        out.unknown.resize(bins, false);
        let (en_route, circuit) = (
            self.settings.clearances.en_route_m(),
            self.settings.clearances.circuit_m(),
        );
        // Only the part of the ray inside the grid's known box is walked, and one cell past it
        // each way: every cell outside is unknown, which the first one outside states.
        let swept = (bins - 1) as f64 * dr;
        let end = join + dir * swept;
        let Some((t0, t1)) = grid.known_cells().map_or(Some((0.0, 1.0)), |(lo, hi)| {
            clip(&geometry.lattice(join), &geometry.lattice(end), lo, hi)
        }) else {
            out.unknown[0] = true;
            return Ok(());
        };
        let past = 1e-6;
        let (t0, t1) = (if t0 > 0.0 { t0 - past } else { 0.0 }, (t1 + past).min(1.0));
        out.unknown[0] = t0 > 0.0;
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
        traverse(
            grid,
            join + dir * (swept * t0),
            join + dir * (swept * t1),
            &mut visit,
        )
    }

    /// Chunk `k` of the field (method §14.11, eq 93): its wedges from their rays, each ray
    /// swept once. The same for every area that asks, so a chunk may be kept and shared.
    pub fn sweep_chunk<G: TerrainGrid>(
        &self,
        grid: &G,
        table: &GlideTable,
        k: usize,
    ) -> Result<WedgeChunk, G::Error> {
        let first = k * CHUNK_WEDGES;
        let end = (first + CHUNK_WEDGES).min(self.wedges);
        let mut chunk = WedgeChunk {
            starts: vec![0],
            steps: Vec::new(),
            unknown_from: Vec::new(),
        };
        // The flat glide's altitude by bin at the table's bearing nodes around the chunk's
        // tracks (toward J: the bearing falls as the ray's angle rises). Between two nodes the
        // table is linear in bearing, so a glide on any track between them needs at least the
        // lower of the two nodes' altitudes (+∞ where neither covers the distance).
        let nb = table.grid().n_bearings;
        let step = TAU / nb as f64;
        let phi = first as f64 * self.dphi;
        let first_track = Vec2::new(-phi.cos(), -phi.sin()).bearing();
        // Ray i's track, unwrapped from the chunk's first (it may go below zero).
        let track = |i: usize| first_track - (i - first) as f64 * self.dphi;
        let (n0, n1) = ((track(end) / step).floor(), (first_track / step).ceil());
        let mut nodes = Vec::with_capacity((n1 - n0) as usize + 1);
        let mut profile = Vec::with_capacity(self.bins);
        for n in n0 as i64..=n1 as i64 {
            profile.clear();
            table.start_alt_profile(
                n as f64 * step,
                self.arrival_alt_m,
                self.distance_factor * self.distance_scale * self.dr,
                self.bins,
                &mut profile,
            );
            nodes.push(
                profile
                    .iter()
                    .map(|h| h.unwrap_or(f64::INFINITY))
                    .collect::<Vec<f64>>(),
            );
        }
        let (mut a, mut b) = (Ray::default(), Ray::default());
        self.ray(grid, first, &mut a)?;
        for w in first..end {
            self.ray(grid, w + 1, &mut b)?;
            let lo = ((track(w + 1) / step).floor() - n0) as usize;
            let hi = ((track(w) / step).ceil() - n0) as usize;
            let around = &nodes[lo..=hi.min(nodes.len() - 1)];
            let mut run = f64::NEG_INFINITY;
            let mut unknown_from = self.bins as u32;
            for k in 0..self.bins {
                let low = around.iter().map(|n| n[k]).fold(f64::INFINITY, f64::min);
                let s = a.raw[k].max(b.raw[k]) - low;
                if s > run {
                    run = s;
                    chunk.steps.push((k as u32, s));
                }
                if unknown_from == self.bins as u32 && (a.unknown[k] || b.unknown[k]) {
                    unknown_from = k as u32;
                }
            }
            chunk.unknown_from.push(unknown_from);
            chunk.starts.push(chunk.steps.len() as u32);
            std::mem::swap(&mut a, &mut b);
        }
        chunk.steps.shrink_to_fit();
        Ok(chunk)
    }
}

/// The parameter interval `[t0, t1] ⊂ [0, 1]` of the segment `a → b` (lattice coordinates)
/// inside the cells `lo..=hi`, `None` if it misses them (slab clipping).
fn clip(a: &(f64, f64), b: &(f64, f64), lo: Cell, hi: Cell) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q, min, max) in [
        (a.0, b.0, lo.col as f64, (hi.col + 1) as f64),
        (a.1, b.1, lo.row as f64, (hi.row + 1) as f64),
    ] {
        let d = q - p;
        if d == 0.0 {
            if !(min..=max).contains(&p) {
                return None;
            }
            continue;
        }
        let (u, v) = ((min - p) / d, (max - p) / d);
        t0 = t0.max(u.min(v));
        t1 = t1.min(u.max(v));
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Mathematical angle of `v` (rad, anticlockwise from east).
fn angle(v: Vec2) -> f64 {
    v.y.atan2(v.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manoeuvre::circuit::Circuit;
    use crate::reach::height::required_alt_for;
    use crate::reach::terrain::{reach_height_over_terrain, Clearances};
    use crate::table::glide_table::TableGrid;
    use crate::terrain::{GridGeometry, PooledGrid};
    use crate::test_support::PostField;
    use std::collections::hash_map::Entry;
    use std::collections::HashMap;

    /// Posts of `f` every `step` m (east) × `step · 1.25` m (south), unknown outside `extent`
    /// and in a nodata hole of 1.2 km radius; its known box is one cell more each way than the
    /// cells whose posts all lie inside the extent.
    fn field<F: Fn(Vec2) -> f64>(step: f64, extent: f64, f: F) -> PostField<F> {
        let n = |step: f64| (2.0 * extent / step).floor() as i64;
        PostField {
            geometry: GridGeometry::new(Vec2::new(-extent, extent), step, -1.25 * step).unwrap(),
            extent,
            hole: Some((Vec2::new(4000.0, -3000.0), 1200.0)),
            known_cells: Some((
                Cell { col: -1, row: -1 },
                Cell {
                    col: n(step),
                    row: n(1.25 * step),
                },
            )),
            f,
        }
    }

    /// The sweep's field in the targets' own plane: every join's field made and its chunks
    /// swept on first use; at a point, the least over the targets of the flat value plus the
    /// shortfall of the target's join (what a tile takes per pixel).
    struct PlaneField<'a, G> {
        grid: &'a G,
        targets: &'a [CircuitTarget],
        table: &'a GlideTable,
        settings: TerrainSettings,
        fields: HashMap<(usize, usize), (JoinField, HashMap<usize, WedgeChunk>)>,
    }

    /// The terrain-aware height at a point: the value, whether the terrain raised it and
    /// whether its glide met unknown terrain.
    struct Swept {
        alt_m: f64,
        limited: bool,
        unknown: bool,
    }

    impl<'a, G: TerrainGrid> PlaneField<'a, G> {
        fn new(
            grid: &'a G,
            targets: &'a [CircuitTarget],
            table: &'a GlideTable,
            settings: TerrainSettings,
        ) -> Self {
            PlaneField {
                grid,
                targets,
                table,
                settings,
                fields: HashMap::new(),
            }
        }

        fn shortfall(&mut self, t: usize, k: usize, p: Vec2) -> Result<SweepShortfall, G::Error> {
            let opts = ReachHeightOptions::default();
            let (field, chunks) = match self.fields.entry((t, k)) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(e) => {
                    let f = JoinField::new(
                        self.grid,
                        &self.targets[t],
                        k,
                        self.table,
                        &opts,
                        CAP_M,
                        1.0,
                        &self.settings,
                    )?;
                    e.insert((f, HashMap::new()))
                }
            };
            let Some(s) = field.locate(p) else {
                return Ok(SweepShortfall::UNREACHED);
            };
            let chunk = match chunks.entry(s.chunk) {
                Entry::Occupied(e) => e.into_mut(),
                Entry::Vacant(e) => e.insert(field.sweep_chunk(self.grid, self.table, s.chunk)?),
            };
            Ok(field.read(chunk, s))
        }

        fn at(&mut self, p: Vec2) -> Result<Option<Swept>, G::Error> {
            let opts = ReachHeightOptions::default();
            let mut best: Option<Swept> = None;
            for (i, t) in self.targets.iter().enumerate() {
                let Some((h, ..)) = required_alt_for(t, p, self.table, &opts) else {
                    continue;
                };
                let s = self.shortfall(i, t.join_index_for(p), p)?;
                let v = h + s.shortfall_m;
                if v <= CAP_M && best.as_ref().is_none_or(|b| v < b.alt_m) {
                    best = Some(Swept {
                        alt_m: v,
                        limited: s.shortfall_m > 0.0,
                        unknown: s.unknown,
                    });
                }
            }
            Ok(best)
        }
    }

    /// The cap of the test fields (m).
    const CAP_M: f64 = 5000.0;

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
        let fine = field(90.0, 20_000.0, ridges);
        let (min, max) = (
            Vec2::new(-12_000.0, -9_000.0),
            Vec2::new(13_000.0, 14_000.0),
        );
        let pooled =
            PooledGrid::new(&fine, 3, 2, Vec2::new(-40e3, -40e3), Vec2::new(40e3, 40e3)).unwrap();
        let mut swept = PlaneField::new(&fine, &targets, &table, settings);
        let mut coarse = PlaneField::new(&pooled, &targets, &table, settings);
        let diagonal = 90f64.hypot(112.5);
        let above_m = 0.54 * 2.0 * diagonal + 45.0 / 30.0 + 1.0;
        let (mut limited, mut unknown, mut n) = (0, 0, 0);
        for i in 0..31 {
            for k in 0..29 {
                let p = Vec2::new(
                    min.x + (max.x - min.x) * i as f64 / 30.0,
                    min.y + (max.y - min.y) * k as f64 / 28.0,
                );
                let (walk, t) =
                    reach_height_over_terrain(p, &targets, &table, &opts, CAP_M, &fine, &settings)
                        .unwrap()
                        .unwrap();
                let s = swept.at(p).unwrap().unwrap();
                let c = coarse.at(p).unwrap().unwrap();
                let (w, got) = (walk.required_alt_m, s.alt_m);
                assert!(got >= w - 1.0, "{p:?}: sweep {got} below walk {w}");
                assert!(got <= w + above_m, "{p:?}: sweep {got}, walk {w}");
                assert!(c.alt_m >= w - 1.0, "{p:?}: pooled {}, walk {w}", c.alt_m);
                if t.flat_glide.first_unknown.is_some() {
                    assert!(s.unknown, "{p:?}: the walk met unknown terrain");
                    unknown += 1;
                }
                limited += usize::from(t.limited() && s.limited);
                n += 1;
            }
        }
        assert!(limited > n / 5, "{limited} of {n} raised");
        assert!(unknown > 10, "{unknown} of {n} over unknown terrain");
        let fields = &swept.fields;
        let chunks: usize = fields.values().map(|(_, c)| c.len()).sum();
        assert!(
            fields.len() <= 15 && chunks > 0,
            "{} joins, {chunks} chunks",
            fields.len()
        );
    }

    /// The gap between neighbouring rays stays under a cell at the far end, the far end is the
    /// glide from the cap (with its margin and the distance scale), a point finds its own wedge
    /// and bin, and a point beyond the reach is never reached.
    #[test]
    fn rays_are_a_cell_apart_at_the_far_end() {
        let flat = field(100.0, 50_000.0, |_| 0.0);
        let circuit = Circuit::at_bank(46.115, 13.3731, 1.0, 45f64.to_radians()).unwrap();
        let target = CircuitTarget::new(0, Vec2::ZERO, 0.0, 0.0, &circuit);
        // Calm air, glide ratio 10: from a 1000 m cap the final join at 152.4 m is reached from
        // 8476 m; the rays run 5 % farther, over a distance scale of 0.99, plus two diagonals.
        let table = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(10.0)).unwrap();
        let opts = ReachHeightOptions::default();
        let f = JoinField::new(
            &flat,
            &target,
            0,
            &table,
            &opts,
            1000.0,
            0.99,
            &TerrainSettings::default(),
        )
        .unwrap();
        let (join, join_alt_m) = target.joins()[0];
        let reach = (1000.0 - join_alt_m) * 10.0 * 1.05 / 0.99 + 2.0 * 100f64.hypot(125.0);
        assert!(
            (f.reach - reach).abs() < 1e-6,
            "{} against {reach}",
            f.reach
        );
        assert!(f.reach * f.dphi < 100.0, "{}", f.reach * f.dphi);
        assert!((f.wedges as f64 * f.dphi - TAU).abs() < 1e-9);
        // Flat ground at 0 m: the glide arrives at the join's 152.4 m, at its circuit height;
        // from 3 km out the en-route clearance of 150 m is kept.
        let p = join + Vec2::new(3000.0, 10.0);
        let spot = f.locate(p).unwrap();
        assert_eq!(spot.bin, (3000f64.hypot(10.0) / 50.0) as u32);
        let chunk = f.sweep_chunk(&flat, &table, spot.chunk).unwrap();
        let s = f.read(&chunk, spot);
        assert!(s.shortfall_m == 0.0 && !s.unknown, "{s:?}");
        assert!(f.locate(join + Vec2::new(reach + 1.0, 0.0)).is_none());
    }
}
