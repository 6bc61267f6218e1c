//! The configured DEM on an XYZ tile's pixels, for the dashboard's hillshade: each pixel is the
//! elevation of the DEM pixel whose area holds the pixel's centre (no interpolation: the value
//! `gdallocationinfo` reports there), read through the shared block cache.

use crate::terrain::{DemCache, PixelReader, TerrainError};
use crate::tiles::grid::xyz::{Bounds, TileId, XyzError, MAX_LAT_DEG, MAX_ZOOM};

/// Most DEM pixels one tile pixel may span at the lowest zoom served: a 256 px tile then reads at
/// most 9 × 9 blocks of 128² pixels, so a low-zoom tile of a fine DEM never reads thousands.
pub const MAX_DEM_PIXELS_PER_TILE_PIXEL: f64 = 4.0;

/// DEM pixels one 256 px tile pixel spans along a row at zoom `z` for DEM pixels
/// `pixel_deg` wide: a tile is 360°/2^z wide.
fn dem_pixels_per_tile_pixel(z: u8, pixel_deg: f64) -> f64 {
    360.0 / (256.0 * f64::from(1u32 << z)) / pixel_deg
}

/// The zooms served for a DEM of pixels `pixel_deg` wide: from the first whose tile pixels span
/// at most [`MAX_DEM_PIXELS_PER_TILE_PIXEL`] DEM pixels to the first whose tile pixels are no
/// wider than a DEM pixel (clients overscale beyond; deeper tiles are still served).
pub fn zoom_range(pixel_deg: f64) -> (u8, u8) {
    let first = |most: f64| {
        (0..=MAX_ZOOM)
            .find(|&z| dem_pixels_per_tile_pixel(z, pixel_deg) <= most)
            .unwrap_or(MAX_ZOOM)
    };
    let min = first(MAX_DEM_PIXELS_PER_TILE_PIXEL);
    (min, first(1.0).max(min))
}

/// The DEM's edges inside the Web Mercator square (what its tiles can cover).
pub fn dem_bounds(dem: &DemCache) -> Result<Bounds, XyzError> {
    let [w, s, e, n] = dem.edges_deg();
    Bounds::new(
        w.max(-180.0),
        s.max(-MAX_LAT_DEG),
        e.min(180.0),
        n.min(MAX_LAT_DEG),
    )
}

/// The elevations (m) at the centres of the `size` × `size` pixels of tile `id`, row-major,
/// top row first; `None` outside the DEM or on nodata. Blocking (DEM reads).
pub fn dem_tile(dem: &DemCache, id: TileId, size: u32) -> Result<Vec<Option<f64>>, TerrainError> {
    // Web Mercator columns are meridians and rows parallels: one DEM column per tile column and
    // one DEM row per tile row.
    let cols: Vec<i64> = (0..size)
        .map(|c| dem.pixel_containing(id.pixel_centre(c, 0, size)).0)
        .collect();
    let rows: Vec<i64> = (0..size)
        .map(|r| dem.pixel_containing(id.pixel_centre(0, r, size)).1)
        .collect();
    let mut reader = PixelReader::new(dem);
    let mut out = Vec::with_capacity(cols.len() * rows.len());
    for &row in &rows {
        for &col in &cols {
            out.push(reader.pixel_m(col, row)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiles::encode::terrarium;

    fn shipped_dem() -> DemCache {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/dem/reachmap.vrt");
        DemCache::open(std::path::Path::new(path), 16 << 20).unwrap()
    }

    /// The DEM's value at `(lon, lat)` as GDAL's own command-line tool reads it.
    fn gdallocationinfo(lon: f64, lat: f64) -> f64 {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/dem/reachmap.vrt");
        let out = std::process::Command::new("gdallocationinfo")
            .args([
                "-valonly",
                "-wgs84",
                path,
                &lon.to_string(),
                &lat.to_string(),
            ])
            .output()
            .expect("gdallocationinfo (gdal-bin, scripts/setup.sh)");
        String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
    }

    #[test]
    fn zooms_of_the_shipped_three_second_lattice() {
        // 360° · 1200 px/° / 256 px = 1687.5 DEM pixels per tile pixel at zoom 0: 3.3 at
        // zoom 9 (6.6 at 8), 0.82 at zoom 11 (1.65 at 10).
        assert_eq!(zoom_range(1.0 / 1200.0), (9, 11));
        assert!((dem_pixels_per_tile_pixel(9, 1.0 / 1200.0) - 1687.5 / 512.0).abs() < 1e-9);
        // A 1° DEM: 1.41 at zoom 0, 0.70 at zoom 1.
        assert_eq!(zoom_range(1.0), (0, 1));
    }

    #[test]
    fn a_decoded_tile_pixel_is_the_dem_height_at_its_centre() {
        let dem = shipped_dem();
        // Over the 3″ Cumberland Mountains patch (zoom 12) and the 5′ world DEM under the East
        // Midlands (zoom 9), at 256 and 512 px.
        let cases = [
            (
                TileId::containing(crate::geodesy::LatLon::new(36.6, -84.25), 12).unwrap(),
                256,
            ),
            (
                TileId::containing(crate::geodesy::LatLon::new(52.83, -1.33), 9).unwrap(),
                512,
            ),
        ];
        for (id, size) in cases {
            let heights = dem_tile(&dem, id, size).unwrap();
            let png = terrarium::heights_png(size, size, &heights).unwrap();
            let mut reader = png::Decoder::new(std::io::Cursor::new(png))
                .read_info()
                .unwrap();
            let mut buf = vec![0; reader.output_buffer_size().unwrap()];
            let info = reader.next_frame(&mut buf).unwrap();
            let channels = info.line_size / size as usize;
            let mut spread = (f64::INFINITY, f64::NEG_INFINITY);
            for (col, row) in [
                (0, 0),
                (size - 1, size - 1),
                (17, 200),
                (size / 2, 3),
                (101, 77),
            ] {
                let i = (row * size + col) as usize * channels;
                let got = terrarium::decode([buf[i], buf[i + 1], buf[i + 2]]);
                let p = id.pixel_centre(col, row, size);
                let want = gdallocationinfo(p.lon_deg, p.lat_deg);
                assert!(
                    (got - want).abs() <= 1.0 / 256.0,
                    "{id:?} ({col}, {row}): tile {got} m, GDAL {want} m"
                );
                spread = (spread.0.min(want), spread.1.max(want));
            }
            assert!(
                spread.1 - spread.0 > 10.0,
                "a flat sample proves little: {spread:?}"
            );
        }
    }

    #[test]
    fn outside_the_dem_is_none() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/data/dem/jacksboro_3arcsec.tif"
        );
        let dem = DemCache::open(std::path::Path::new(path), 1 << 20).unwrap();
        let b = dem_bounds(&dem).unwrap();
        assert!(
            (b.west_deg - -84.41375).abs() < 1e-6 && (b.north_deg - 36.732_916_667).abs() < 1e-6
        );
        // A zoom-12 tile straddling the patch's west edge: its left column is off the DEM.
        let id = TileId::containing(crate::geodesy::LatLon::new(36.6, -84.41375), 12).unwrap();
        let h = dem_tile(&dem, id, 256).unwrap();
        assert!(h[0].is_none() && h.iter().any(Option::is_some));
    }
}
