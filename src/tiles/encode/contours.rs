//! Isolines of the reachable-height field on a raster grid: the lines of equal required altitude
//! a GIS styles as vectors. Marching squares over the cell centres (the `contour` crate, linear
//! interpolation along each cell edge), with the closing runs the algorithm draws along the grid's
//! border removed, since the border is not an isoline.

use contour::ContourBuilder;

use crate::geodesy::LatLon;
use crate::tiles::grid::raster_grid::RasterGrid;

/// Most levels one request may ask for.
pub const MAX_LEVELS: usize = 500;

/// Why isolines could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContourError {
    /// The value count is not `width × height`.
    #[error("raster has {len} values, expected {expected}")]
    Size {
        /// Values given.
        len: usize,
        /// Values needed.
        expected: usize,
    },
    /// The interval gives more than [`MAX_LEVELS`] levels over the field's range.
    #[error("interval_m = {interval_m} gives {levels} levels between {lo_m:.0} and {hi_m:.0} m, above the {MAX_LEVELS} allowed: raise interval_m or shrink bbox")]
    TooManyLevels {
        /// The requested interval (m).
        interval_m: f64,
        /// Levels it would give.
        levels: usize,
        /// Lowest value (m).
        lo_m: f64,
        /// Highest value (m).
        hi_m: f64,
    },
}

/// One isoline level: its required altitude and its lines (each a `[lat, lon]` path; closed
/// where the line closes inside the grid).
#[derive(Debug, Clone, PartialEq)]
pub struct Isoline {
    /// Required altitude AMSL along the lines (m).
    pub alt_m: f64,
    /// The lines.
    pub lines: Vec<Vec<LatLon>>,
}

/// The levels `k · interval_m` that cross the reachable values of `values` (below `cap_m`,
/// where unreachable cells sit).
pub fn levels(
    values: &[Option<f64>],
    interval_m: f64,
    cap_m: f64,
) -> Result<Vec<f64>, ContourError> {
    let (lo, hi) = values
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    if lo > hi {
        return Ok(Vec::new());
    }
    // A level L has cells on both sides when lo < L ≤ the highest value (the cap when a cell is
    // unreachable); levels at or above the cap are not drawn (nothing is known above it).
    let top = if values.iter().any(Option::is_none) {
        cap_m
    } else {
        hi
    };
    let first = (lo / interval_m).floor() as i64 + 1;
    let below_cap = (cap_m / interval_m).ceil() as i64 - 1;
    let last = ((top / interval_m).floor() as i64)
        .min(below_cap)
        .max(first - 1);
    let levels = (last - first + 1) as usize;
    if levels > MAX_LEVELS {
        return Err(ContourError::TooManyLevels {
            interval_m,
            levels,
            lo_m: lo,
            hi_m: hi,
        });
    }
    Ok((first..=last).map(|k| k as f64 * interval_m).collect())
}

/// The isolines of `values` (row-major, north row first, `None` = unreachable below `cap_m`) on
/// `grid` at each of `levels`. Unreachable cells count as `cap_m`: every level below the cap
/// separates them from the reachable cells under it.
pub fn isolines(
    grid: &RasterGrid,
    values: &[Option<f64>],
    cap_m: f64,
    levels: &[f64],
) -> Result<Vec<Isoline>, ContourError> {
    let (w, h) = (grid.width as usize, grid.height as usize);
    if values.len() != w * h {
        return Err(ContourError::Size {
            len: values.len(),
            expected: w * h,
        });
    }
    let field: Vec<f64> = values.iter().map(|v| v.unwrap_or(cap_m)).collect();
    let lines = ContourBuilder::new(w, h, true)
        .lines(&field, levels)
        .map_err(|_| ContourError::Size {
            len: values.len(),
            expected: w * h,
        })?;
    let to_latlon = |x: f64, y: f64| {
        LatLon::new(
            grid.bounds.north_deg - y * grid.dlat_deg,
            grid.bounds.west_deg + x * grid.dlon_deg,
        )
    };
    Ok(lines
        .into_iter()
        .map(|line| {
            let (geometry, alt_m) = line.into_inner();
            let lines = geometry
                .0
                .iter()
                .flat_map(|ring| inner_runs(&ring.0, w as f64, h as f64))
                .map(|run| run.iter().map(|c| to_latlon(c.x, c.y)).collect())
                .collect();
            Isoline { alt_m, lines }
        })
        .collect())
}

/// The runs of a closed ring (grid units: cell `i` spans `[i, i + 1)`) between its vertices on
/// the grid border, each at least two vertices long; the whole ring when it touches no border.
fn inner_runs(ring: &[contour::Pt], w: f64, h: f64) -> Vec<Vec<contour::Pt>> {
    let on_border = |p: &contour::Pt| p.x <= 0.0 || p.y <= 0.0 || p.x >= w || p.y >= h;
    let Some(start) = ring.iter().position(on_border) else {
        return vec![ring.to_vec()];
    };
    // Walk the ring once from a border vertex, so no run wraps past the ring's first vertex.
    let open = ring.len().saturating_sub(1).max(1);
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for i in 0..=open {
        let p = ring[(start + i) % open];
        if on_border(&p) {
            if run.len() >= 2 {
                runs.push(std::mem::take(&mut run));
            }
            run.clear();
        } else {
            run.push(p);
        }
    }
    if run.len() >= 2 {
        runs.push(run);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiles::grid::xyz::Bounds;

    /// A cone of required altitude around a site at the grid's centre: 200 m there, rising by
    /// 1 m per 10 m of distance, unreachable beyond 2 400 m AMSL.
    fn cone() -> (RasterGrid, Vec<Option<f64>>) {
        let grid = RasterGrid::new(Bounds::new(-1.5, 52.7, -1.2, 52.9).unwrap(), 500.0).unwrap();
        let centre = grid.bounds.centre();
        let values = (0..grid.height)
            .flat_map(|r| (0..grid.width).map(move |c| (c, r)))
            .map(|(c, r)| {
                let d = crate::geodesy::distance_m(centre, grid.pixel_centre(c, r));
                let alt = 200.0 + d / 10.0;
                (alt < 2400.0).then_some(alt)
            })
            .collect();
        (grid, values)
    }

    /// The independent check: every vertex of the 1000 m isoline lies on the segment between two
    /// neighbouring cell centres whose values bracket 1000 m, at the linearly interpolated point;
    /// and every such bracketing pair inside the grid has a vertex between it.
    #[test]
    fn the_1000_m_isoline_separates_cells_below_and_above_1000_m() {
        let (grid, values) = cone();
        let (w, h) = (grid.width as usize, grid.height as usize);
        let v = |c: usize, r: usize| values[r * w + c].unwrap_or(2400.0);
        let iso = isolines(&grid, &values, 2400.0, &[1000.0]).unwrap();
        assert_eq!(iso.len(), 1);
        assert_eq!(iso[0].alt_m, 1000.0);
        let mut hit = std::collections::HashSet::new();
        for p in iso[0].lines.iter().flatten() {
            // Back to grid units, cell centres at integer + 0.5.
            let x = (p.lon_deg - grid.bounds.west_deg) / grid.dlon_deg - 0.5;
            let y = (grid.bounds.north_deg - p.lat_deg) / grid.dlat_deg - 0.5;
            let on_row = (y - y.round()).abs() < 1e-6;
            let on_col = (x - x.round()).abs() < 1e-6;
            assert!(on_row || on_col, "vertex ({x}, {y}) is on no cell edge");
            let (a, b, t) = if on_row {
                let (c, r) = (x.floor() as usize, y.round() as usize);
                ((c, r), (c + 1, r), x - x.floor())
            } else {
                let (c, r) = (x.round() as usize, y.floor() as usize);
                ((c, r), (c, r + 1), y - y.floor())
            };
            let (va, vb) = (v(a.0, a.1), v(b.0, b.1));
            assert!(
                (va < 1000.0) != (vb < 1000.0),
                "vertex between {va} and {vb} m"
            );
            let want = (1000.0 - va) / (vb - va);
            assert!((t - want).abs() < 1e-6, "at {t}, interpolation says {want}");
            hit.insert((a, b));
        }
        let mut pairs = 0;
        for r in 0..h {
            for c in 0..w {
                for (c2, r2) in [(c + 1, r), (c, r + 1)] {
                    if c2 < w && r2 < h && (v(c, r) < 1000.0) != (v(c2, r2) < 1000.0) {
                        pairs += 1;
                        assert!(
                            hit.contains(&((c, r), (c2, r2))),
                            "no vertex between {c},{r} and {c2},{r2}"
                        );
                    }
                }
            }
        }
        assert!(pairs > 50, "the cone crosses 1000 m on {pairs} edges");
        // A closed circle inside the grid: one ring, first vertex = last.
        assert_eq!(iso[0].lines.len(), 1);
        let ring = &iso[0].lines[0];
        assert_eq!(ring.first(), ring.last());
    }

    #[test]
    fn a_line_cut_by_the_border_has_no_vertex_on_the_border() {
        let (grid, values) = cone();
        // 1 250 m is 10.5 km from the centre: outside the 20.2 km-wide box east and west, inside
        // the 22.2 km-high box north and south, so the circle is cut into a north and a south arc.
        let iso = isolines(&grid, &values, 2400.0, &[1250.0]).unwrap();
        assert_eq!(iso[0].lines.len(), 2);
        for p in iso[0].lines.iter().flatten() {
            assert!(
                grid.bounds.west_deg < p.lon_deg
                    && p.lon_deg < grid.bounds.west_deg + grid.width as f64 * grid.dlon_deg
            );
            assert!(
                grid.bounds.north_deg - grid.height as f64 * grid.dlat_deg < p.lat_deg
                    && p.lat_deg < grid.bounds.north_deg
            );
        }
    }

    #[test]
    fn levels_cross_the_reachable_values_only() {
        let values = [Some(230.0), Some(1010.0), Some(480.0)];
        assert_eq!(
            levels(&values, 250.0, 2400.0).unwrap(),
            [250.0, 500.0, 750.0, 1000.0]
        );
        // Above the lowest value (230 m: nothing is below it), below the cap.
        assert_eq!(levels(&values, 10.0, 250.0).unwrap(), [240.0]);
        // Unreachable cells sit at the cap: levels up to just below it cross them.
        assert_eq!(
            levels(&[Some(900.0), None], 500.0, 2400.0).unwrap(),
            [1000.0, 1500.0, 2000.0]
        );
        assert_eq!(
            levels(&[None, None], 100.0, 2400.0).unwrap(),
            Vec::<f64>::new()
        );
        assert!(matches!(
            levels(&[Some(0.0), None], 1.0, 2400.0),
            Err(ContourError::TooManyLevels { levels: 2399, .. })
        ));
    }
}
