//! The reachable-height map of one (aircraft, wind case): the landing targets of every site with
//! an R-tree over their aiming points, the descent and its glide table, the margins and the
//! altitude cap. Answers single points (`GET /v1/reach/height`), XYZ tiles and GeoTIFF rasters.
//!
//! Candidates for an area are the targets whose aiming point lies within the largest glide
//! distance the cap allows, (cap − lowest join altitude)·g_max, plus the farthest a join point of
//! a circuit below the cap lies from its aiming point ([`join_offset_bound_m`]), of it; the field's
//! own lower bounds prune the rest per pixel. (Areas crossing the antimeridian are split by the
//! caller; tiles never cross it.)

use std::sync::Arc;

use rstar::{primitives::GeomWithData, RTree, AABB};

use crate::aircraft::Aircraft;
use crate::catalogue::landing::site_options;
use crate::catalogue::Site;
use crate::flight::aero::atmosphere::sigma;
use crate::flight::manoeuvre::circuit::Circuit;
use crate::flight::manoeuvre::descent::Descent;
use crate::flight::numeric::stop::{Stop, Stopped};
use crate::flight::reach::bounds::join_offset_bound_m;
use crate::flight::reach::height::{reach_height, ReachHeight, ReachHeightOptions};
use crate::flight::reach::terrain::{reach_height_over_terrain, TerrainHeight, TerrainSettings};
use crate::flight::reach::CIRCUIT_SIGMA_HEIGHT_M;
use crate::flight::table::fingerprint::{TableFingerprint, TableMismatch};
use crate::flight::table::glide_table::{EnvelopeError, GlideTable, TableGrid};
use crate::flight::terrain::{ClearanceError, TerrainGrid};
use crate::flight::Speeds;
use crate::flight::Vec2;
use crate::flight::Wind;
use crate::geodesy::{LatLon, LocalFrame};
use crate::situation::{glide_policy_name, Model};
use crate::terrain::{DemCache, DemGrid, TerrainError};

use super::inputs::{FieldInputs, GeoTarget};
use super::sample::{sample, sample_raised, sample_tile, tile_axes, FieldGrid, BLOCK_PX};
use super::sweep_cache::{SweepCache, TileSweepInputs, TileSweeps};
use crate::situation::answer::SpeedsFlown;
use crate::tiles::grid::raster_grid::RasterGrid;
use crate::tiles::grid::tilejson::median_point;
use crate::tiles::grid::xyz::{Bounds, TileId};

/// Why a map could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ReachMapError {
    /// The glide table could not be built (bad wind or grid).
    #[error(transparent)]
    Table(#[from] EnvelopeError),
}

/// Why a terrain-aware field could not be sampled.
#[derive(Debug, thiserror::Error)]
pub enum TerrainFieldError {
    /// The table is not the descent's.
    #[error(transparent)]
    Table(#[from] TableMismatch),
    /// The DEM could not be read.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
    /// The path check failed.
    #[error(transparent)]
    Clearance(#[from] ClearanceError<TerrainError>),
    /// The caller stopped the computation (its deadline passed).
    #[error(transparent)]
    Stopped(#[from] Stopped),
}

/// The answer at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointReach {
    /// Minimum altitude AMSL (m).
    pub required_alt_m: f64,
    /// Catalogue id of the site.
    pub site_id: String,
    /// Landing heading, radians.
    pub landing_heading_rad: f64,
    /// Join point.
    pub join: LatLon,
    /// Join altitude AMSL (m).
    pub join_alt_m: f64,
}

/// One (aircraft, wind case) map; see the module docs.
#[derive(Debug)]
pub struct ReachMap {
    /// Catalogue ids of the sites, by site index.
    site_ids: Vec<String>,
    skipped_sites: usize,
    targets: Vec<GeoTarget>,
    tree: RTree<GeomWithData<[f64; 2], usize>>,
    descent: Descent,
    table: Arc<GlideTable>,
    options: ReachHeightOptions,
    cap_alt_m: f64,
    search_radius_m: f64,
    /// What the terrain sweeps of this map depend on besides the targets (its glides, margins
    /// and cap, as exact text): their key in a [`SweepCache`].
    sweep_id: Arc<str>,
}

impl ReachMap {
    /// The descent of `aircraft`'s maps in `wind` at the configured `speeds` (checked already,
    /// [`crate::situation::circuit_speeds`]): the corrected model (ISA, speed to fly or the fixed
    /// glide speed, the energy physics) and the profile's default bank and roll rate for the
    /// circuit and the turn table. Its straight glides are those of
    /// [`Model::table_descent`] at the same glide speed, the table it is drawn on.
    pub fn descent_of(aircraft: &Aircraft, wind: Wind, speeds: &Speeds) -> Descent {
        speeds.applied(Model::Corrected.descent(
            aircraft.polar.clone(),
            wind,
            aircraft.turn_model(),
        ))
    }

    /// The map of `sites` for `descent` (circuits flown at its speeds, [`Speeds::of_descent`],
    /// and at its turn model's bank: the paper's best-glide circuit when it flies none, method
    /// §14.16, eq 92), glide table `table` (the descent's: checked on use, see
    /// [`FieldInputs::check_table`]), margins `options` and cap `cap_alt_m`. Each site's landing
    /// options ([`site_options`]) are placed in its own tangent plane at its aiming point.
    /// Circuits use σ at z_site + 300 m (method §10); a site where no circuit can be flown at that
    /// bank (high elevation: the 90° turn loses more than 76.2 m) is left out and counted in
    /// [`ReachMap::skipped_sites`].
    pub fn new<'a>(
        sites: impl IntoIterator<Item = &'a Site>,
        descent: Descent,
        table: Arc<GlideTable>,
        options: ReachHeightOptions,
        cap_alt_m: f64,
    ) -> Self {
        let speeds = Speeds::of_descent(&descent);
        let mut site_ids = Vec::new();
        let mut targets = Vec::new();
        let mut skipped_sites = 0;
        for (i, site) in sites.into_iter().enumerate() {
            site_ids.push(site.id.clone());
            let frame = LocalFrame::new(site.aiming_point());
            let options: Vec<_> = site_options(i, site, &frame).collect();
            let Some(elevation_m) = options.first().map(|o| o.elevation_m) else {
                continue;
            };
            let Ok(circuit) = Circuit::flown(
                &descent.polar,
                &speeds,
                sigma(elevation_m + CIRCUIT_SIGMA_HEIGHT_M),
                descent.turn_model.bank_rad,
            ) else {
                skipped_sites += 1;
                continue;
            };
            for o in &options {
                targets.push(GeoTarget::new(
                    i,
                    frame.to_latlon(o.iap),
                    o.landing_heading_rad,
                    o.elevation_m,
                    &circuit,
                ));
            }
        }
        let tree = RTree::bulk_load(
            targets
                .iter()
                .enumerate()
                .map(|(i, t)| GeomWithData::new([t.iap.lon_deg, t.iap.lat_deg], i))
                .collect(),
        );
        let min_join = targets
            .iter()
            .flat_map(|t| t.joins.iter().map(|j| j.1))
            .fold(f64::INFINITY, f64::min);
        let reach_m = if min_join.is_finite() && table.g_max() > 0.0 {
            ((cap_alt_m - min_join).max(0.0) * table.g_max() / options.distance_factor.max(1.0))
                .min(1_000_000.0)
        } else {
            0.0
        };
        // No site whose circuit joins below the cap has its circuit in thinner air than σ at
        // cap + 300 m, and circuits grow as 1/σ.
        let join_offset_m = join_offset_bound_m(
            &descent.polar,
            &speeds,
            sigma(cap_alt_m + CIRCUIT_SIGMA_HEIGHT_M),
            descent.turn_model.bank_rad,
        );
        let sweep_id = format!(
            "{:?} {:?} {:?} {:?}",
            TableFingerprint::of(&descent),
            table.grid(),
            options,
            cap_alt_m.to_bits()
        )
        .into();
        ReachMap {
            site_ids,
            skipped_sites,
            targets,
            tree,
            descent,
            table,
            options,
            cap_alt_m,
            search_radius_m: reach_m + join_offset_m,
            sweep_id,
        }
    }

    /// The configured airspeeds the map is flown at, as its layers state them (method §14.16):
    /// `None` when it flies the model's own (speed to fly, constant-lift turns).
    pub fn speeds(&self) -> Option<SpeedsFlown> {
        let speeds = Speeds::of_descent(&self.descent);
        if speeds == Speeds::default() {
            return None;
        }
        Some(SpeedsFlown {
            glide_policy: glide_policy_name(self.descent.policy),
            glide_eas_mps: speeds.glide_eas_mps,
            turn_eas_mps: self
                .descent
                .turn_model
                .speed_eas_mps(&self.descent.polar)
                .ok()?,
        })
    }

    /// Sites left out because no circuit can be flown there at the bank.
    pub fn skipped_sites(&self) -> usize {
        self.skipped_sites
    }

    /// Bytes the map holds of its own (the ids, the targets and their R-tree; the shared glide
    /// table is counted by its own cache): what a cache of maps weighs it by. The tree's nodes are
    /// counted as twice its leaves, an upper estimate for rstar's bulk-loaded trees.
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let ids: usize = self
            .site_ids
            .iter()
            .map(|s| s.capacity() + size_of::<String>())
            .sum();
        let leaves = self.tree.size() * size_of::<GeomWithData<[f64; 2], usize>>();
        ids + self.targets.capacity() * size_of::<GeoTarget>() + 2 * leaves
    }

    /// The map of `sites` for `aircraft` in `wind` at `speeds` ([`ReachMap::descent_of`]) with a
    /// glide table of its own, no margins, cap `cap_alt_m`.
    pub fn for_aircraft<'a>(
        sites: impl IntoIterator<Item = &'a Site>,
        aircraft: &Aircraft,
        wind: Wind,
        speeds: &Speeds,
        cap_alt_m: f64,
    ) -> Result<Self, ReachMapError> {
        let descent = ReachMap::descent_of(aircraft, wind, speeds);
        let table = GlideTable::for_descent(&descent, TableGrid::standard())?;
        Ok(ReachMap::new(
            sites,
            descent,
            Arc::new(table),
            ReachHeightOptions::default(),
            cap_alt_m,
        ))
    }

    /// The glide table.
    pub fn table(&self) -> &GlideTable {
        &self.table
    }

    /// The altitude cap (m AMSL).
    pub fn cap_alt_m(&self) -> f64 {
        self.cap_alt_m
    }

    /// The box of all aiming points grown by the search radius (where tiles can have data), or
    /// `None` without sites.
    pub fn data_bounds(&self) -> Option<Bounds> {
        if self.targets.is_empty() {
            return None;
        }
        let env = self.tree.root().envelope();
        let (lo, hi) = (env.lower(), env.upper());
        let b = Bounds {
            west_deg: lo[0],
            south_deg: lo[1],
            east_deg: hi[0].max(lo[0] + 1e-6),
            north_deg: hi[1].max(lo[1] + 1e-6),
        };
        Some(b.expanded_m(self.search_radius_m))
    }

    /// A default view centre on the data: the aiming point nearest the median of all of them
    /// ([`median_point`]); `None` without sites.
    pub fn data_centre(&self) -> Option<LatLon> {
        let points: Vec<[f64; 2]> = self
            .targets
            .iter()
            .map(|t| [t.iap.lon_deg, t.iap.lat_deg])
            .collect();
        median_point(&points).map(|[lon, lat]| LatLon::new(lat, lon))
    }

    /// The targets that can matter inside `area`.
    pub fn candidates(&self, area: &Bounds) -> Vec<GeoTarget> {
        let b = area.expanded_m(self.search_radius_m);
        let env = AABB::from_corners([b.west_deg, b.south_deg], [b.east_deg, b.north_deg]);
        self.tree
            .locate_in_envelope(env)
            .map(|g| self.targets[g.data].clone())
            .collect()
    }

    fn inputs<'a>(&'a self, targets: &'a [GeoTarget]) -> FieldInputs<'a> {
        FieldInputs {
            targets,
            descent: &self.descent,
            table: &self.table,
            options: self.options,
            cap_alt_m: self.cap_alt_m,
        }
    }

    /// The field over an XYZ tile; `cells[i].target_index` indexes `targets` as returned
    /// alongside. An error if the table is not the descent's.
    pub fn tile(
        &self,
        tile: TileId,
        size: u32,
    ) -> Result<(FieldGrid, Vec<GeoTarget>), TableMismatch> {
        let targets = self.candidates(&tile.bounds());
        let grid = sample_tile(tile, size, &self.inputs(&targets))?;
        Ok((grid, targets))
    }

    /// The field on a lon/lat raster grid; an error if the table is not the descent's.
    pub fn raster(&self, grid: &RasterGrid) -> Result<Vec<Option<f64>>, TableMismatch> {
        let targets = self.candidates(&grid.bounds);
        let columns: Vec<f64> = (0..grid.width)
            .map(|c| grid.pixel_centre(c, 0).lon_deg)
            .collect();
        let rows: Vec<f64> = (0..grid.height)
            .map(|r| grid.pixel_centre(0, r).lat_deg)
            .collect();
        let g = sample(&columns, &rows, &self.inputs(&targets))?;
        Ok(g.altitudes().collect())
    }

    /// The terrain-aware reachable height at `p` (method §14.11, eq 90) over `dem` and the
    /// landing that achieves it, with the terrain statement (`None`: nothing reachable at or below
    /// the cap). Blocking: reads the DEM.
    pub fn at_over_terrain(
        &self,
        p: LatLon,
        dem: &DemCache,
        settings: &TerrainSettings,
    ) -> Result<Option<(PointReach, TerrainHeight)>, TerrainFieldError> {
        let geo = self.candidates(&Bounds {
            west_deg: p.lon_deg,
            south_deg: p.lat_deg,
            east_deg: p.lon_deg,
            north_deg: p.lat_deg,
        });
        self.inputs(&geo).check_table()?;
        let frame = LocalFrame::new(p);
        let grid = DemGrid::new(dem, &frame)?;
        let local: Vec<_> = geo.iter().map(|t| t.in_frame(&frame)).collect();
        let found = reach_height_over_terrain(
            Vec2::ZERO,
            &local,
            &self.table,
            &self.options,
            self.cap_alt_m,
            &grid,
            settings,
        )?;
        Ok(found.map(|(r, t)| {
            let g = &geo[r.target_index];
            (
                PointReach {
                    required_alt_m: r.required_alt_m,
                    site_id: self.site_ids[g.site_index].clone(),
                    landing_heading_rad: g.landing_heading_rad,
                    join: frame.to_latlon(r.join),
                    join_alt_m: r.join_alt_m,
                },
                t,
            )
        }))
    }

    /// The terrain-aware field (method §14.11, eq 90) on a lon/lat raster grid, pixel by pixel in
    /// the tangent plane at the grid's centre (a cell walk per pixel: seconds for a large
    /// raster, not a tile budget), asking `stop` before each row. Blocking: reads the DEM.
    pub fn raster_over_terrain(
        &self,
        grid: &RasterGrid,
        dem: &DemCache,
        settings: &TerrainSettings,
        stop: &dyn Stop,
    ) -> Result<Vec<Option<f64>>, TerrainFieldError> {
        let geo = self.candidates(&grid.bounds);
        self.inputs(&geo).check_table()?;
        let b = &grid.bounds;
        let frame = LocalFrame::new(LatLon::new(
            0.5 * (b.south_deg + b.north_deg),
            0.5 * (b.west_deg + b.east_deg),
        ));
        let terrain = DemGrid::new(dem, &frame)?;
        let local: Vec<_> = geo.iter().map(|t| t.in_frame(&frame)).collect();
        let mut out = Vec::with_capacity((grid.width * grid.height) as usize);
        for r in 0..grid.height {
            stop.check()?;
            for c in 0..grid.width {
                let p = frame.to_local(grid.pixel_centre(c, r));
                let found = reach_height_over_terrain(
                    p,
                    &local,
                    &self.table,
                    &self.options,
                    self.cap_alt_m,
                    &terrain,
                    settings,
                )?;
                out.push(found.map(|(h, _)| h.required_alt_m));
            }
        }
        Ok(out)
    }

    /// The terrain-aware field over an XYZ tile (method §14.11, eqs 90, 93, 95): the flat tile's
    /// own search ([`sample_raised`]), each target's value raised by the shortfall read off the
    /// field of its join in the tile's plane, over `dem` max-pooled by whole DEM cells to about a
    /// pixel, the fields and their swept chunks kept in `sweeps` for later tiles; asking `stop`
    /// before each row of blocks. With it, per pixel, whether its glide crossed unknown terrain (outside the DEM,
    /// nodata: not checked there). Blocking: reads the DEM.
    pub fn tile_over_terrain(
        &self,
        tile: TileId,
        size: u32,
        dem: &DemCache,
        sweeps: &SweepCache,
        settings: &TerrainSettings,
        stop: &dyn Stop,
    ) -> Result<(FieldGrid, Vec<bool>), TerrainFieldError> {
        let geo = self.candidates(&tile.bounds());
        self.inputs(&geo).check_table()?;
        let b = tile.bounds();
        let frame = LocalFrame::new(LatLon::new(
            0.5 * (b.south_deg + b.north_deg),
            0.5 * (b.west_deg + b.east_deg),
        ));
        let fine = DemGrid::new(dem, &frame)?;
        let n = size as usize;
        let (lons, lats) = tile_axes(tile, size);
        let o = frame.origin();
        // The plane's x depends on longitude only and y on latitude only.
        let xs: Vec<f64> = lons
            .iter()
            .map(|&lon| frame.to_local(LatLon::new(o.lat_deg, lon)).x)
            .collect();
        let ys: Vec<f64> = lats
            .iter()
            .map(|&lat| frame.to_local(LatLon::new(lat, o.lon_deg)).y)
            .collect();
        let pixel = Vec2::new(
            (xs[n - 1] - xs[0]).abs() / (n.max(2) - 1) as f64,
            (ys[n - 1] - ys[0]).abs() / (n.max(2) - 1) as f64,
        );
        let g = fine.geometry();
        let pool = |px: f64, cell: f64| ((px / cell).floor() as i64).max(1);
        let inputs = TileSweepInputs {
            cache: sweeps,
            dem,
            geo: &geo,
            map_id: &self.sweep_id,
            table: &self.table,
            opts: self.options,
            cap_alt_m: self.cap_alt_m,
            settings: *settings,
            plane: frame,
            pool: (pool(pixel.x, g.col_step_m()), pool(pixel.y, g.row_step_m())),
            block_radius_m: pixel.norm() * BLOCK_PX as f64,
        };
        let mut joins = TileSweeps::new(inputs);
        let mut raise = |t: usize, k: usize, col: usize, row: usize| {
            joins
                .shortfall(t, k, Vec2::new(xs[col], ys[row]))
                .map_err(TerrainFieldError::from)
        };
        let sampled = sample_raised(&lons, &lats, &self.inputs(&geo), &mut raise, &mut || {
            stop.check().map_err(TerrainFieldError::from)
        });
        drop(joins);
        sweeps.trim();
        sampled
    }

    /// The reachable height at `p` and the landing that achieves it (`None`: nothing reachable
    /// at or below the cap); an error if the table is not the descent's.
    pub fn at(&self, p: LatLon) -> Result<Option<PointReach>, TableMismatch> {
        let area = Bounds {
            west_deg: p.lon_deg,
            south_deg: p.lat_deg,
            east_deg: p.lon_deg,
            north_deg: p.lat_deg,
        };
        let geo = self.candidates(&area);
        self.inputs(&geo).check_table()?;
        let frame = LocalFrame::new(p);
        let local: Vec<_> = geo.iter().map(|t| t.in_frame(&frame)).collect();
        let Some(r): Option<ReachHeight> = reach_height(
            Vec2::ZERO,
            &local,
            &self.table,
            &self.options,
            self.cap_alt_m,
            None,
        ) else {
            return Ok(None);
        };
        let t = &geo[r.target_index];
        Ok(Some(PointReach {
            required_alt_m: r.required_alt_m,
            site_id: self.site_ids[t.site_index].clone(),
            landing_heading_rad: t.landing_heading_rad,
            join: frame.to_latlon(r.join),
            join_alt_m: r.join_alt_m,
        }))
    }
}
