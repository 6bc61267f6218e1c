//! A DEM read through GDAL: any raster GDAL opens (GeoTIFF, SRTM `.hgt`, VRT mosaics) in
//! geographic WGS84 coordinates, sampled bilinearly between pixel centres with nodata respected.

use gdal::raster::GdalType;
use gdal::{Dataset, Metadata};

use super::{Terrain, TerrainError};
use crate::geodesy::LatLon;

/// WGS84 / GRS80 semi-major axis (m): the ellipsoids accepted as "WGS84" (they differ by 0.1 mm).
const WGS84_A_M: f64 = 6_378_137.0;

/// A single-band elevation raster opened through GDAL.
///
/// Sampling treats pixel values as cell-centre samples (GDAL's pixel-is-area convention puts the
/// centre of pixel `(i, j)` at `(i + ½, j + ½)` in raster coordinates) and interpolates
/// bilinearly between the four surrounding centres. Nodata neighbours are dropped and the
/// remaining weights renormalised; a point whose own pixel is nodata has no elevation. Within half
/// a pixel of the raster edge the edge value is held.
#[derive(Debug)]
pub struct GdalDem {
    path: String,
    dataset: Dataset,
    /// Geotransform: raster (column, row) → (lon, lat), GDAL's six coefficients.
    geo_transform: [f64; 6],
    /// Inverse geotransform: (lon, lat) → raster (column, row) coordinates.
    inverse: [f64; 6],
    width: usize,
    height: usize,
    block: (usize, usize),
    nodata: Option<f64>,
    scale: f64,
    offset: f64,
    sources: VrtSources,
}

/// The sources of a VRT mosaic (none for a plain raster), in painting order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VrtSources(Vec<VrtSource>);

impl VrtSources {
    /// Pixels of the raster per pixel of the data behind pixel `(col, row)`, along x and y:
    /// (1, 1) for a plain raster; for a VRT mosaic, the last (topmost) source that covers the
    /// pixel, e.g. (100, 100) where the shipped 3″ mosaic paints the 5′ world DEM. Nodata inside
    /// a covering source is not looked through (the VRT shows the source beneath there).
    pub fn pixels_per_source_pixel(&self, col: usize, row: usize) -> (f64, f64) {
        let (c, r) = (col as f64 + 0.5, row as f64 + 0.5);
        self.0
            .iter()
            .rev()
            .find(|s| {
                let [x, y, w, h] = s.dst;
                c >= x && c < x + w && r >= y && r < y + h
            })
            .map_or((1.0, 1.0), |s| s.pixels_per_source)
    }

    /// Every source lies within a raster of `cols` × `rows` pixels: outside it
    /// [`Self::pixels_per_source_pixel`] is (1, 1).
    pub fn within(&self, cols: usize, rows: usize) -> bool {
        self.0.iter().all(|s| {
            let [x, y, w, h] = s.dst;
            x >= 0.0 && y >= 0.0 && x + w <= cols as f64 && y + h <= rows as f64
        })
    }

    /// [`Self::pixels_per_source_pixel`] shared by every pixel of the columns `c0 ..= c1` and rows
    /// `r0 ..= r1`, `None` when they differ: at once when the topmost source that reaches the
    /// rectangle covers all of it (or none does), else pixel by pixel.
    pub fn uniform_over(&self, c0: usize, c1: usize, r0: usize, r1: usize) -> Option<(f64, f64)> {
        let (x0, x1, y0, y1) = (
            c0 as f64 + 0.5,
            c1 as f64 + 0.5,
            r0 as f64 + 0.5,
            r1 as f64 + 0.5,
        );
        let reaching = self.0.iter().rev().find(|s| {
            let [x, y, w, h] = s.dst;
            x1 >= x && x0 < x + w && y1 >= y && y0 < y + h
        });
        match reaching {
            None => return Some((1.0, 1.0)),
            Some(s) => {
                let [x, y, w, h] = s.dst;
                if x0 >= x && x1 < x + w && y0 >= y && y1 < y + h {
                    return Some(s.pixels_per_source);
                }
            }
        }
        let first = self.pixels_per_source_pixel(c0, r0);
        let all = (r0..=r1).all(|r| (c0..=c1).all(|c| self.pixels_per_source_pixel(c, r) == first));
        all.then_some(first)
    }
}

/// Where a VRT mosaic paints one source raster, and how many of its own pixels one source pixel
/// spans: a coarse DEM resampled onto the mosaic's fine lattice keeps its coarse resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
struct VrtSource {
    /// Destination rectangle in mosaic pixels: x offset, y offset, x size, y size.
    dst: [f64; 4],
    /// Mosaic pixels per source pixel (x, y).
    pixels_per_source: (f64, f64),
}

impl GdalDem {
    /// Open a DEM; fails with [`TerrainError::UnsupportedCrs`] unless it is geographic WGS84.
    pub fn open(path: &std::path::Path) -> Result<Self, TerrainError> {
        let name = path.display().to_string();
        if !path.exists() {
            return Err(TerrainError::Missing { path: name });
        }
        let gdal_err = |e: gdal::errors::GdalError| TerrainError::Gdal {
            path: name.clone(),
            message: e.to_string(),
        };
        let dataset = Dataset::open(path).map_err(gdal_err)?;
        let unsupported = |crs: String| TerrainError::UnsupportedCrs {
            path: name.clone(),
            crs,
        };
        let srs = dataset
            .spatial_ref()
            .map_err(|_| unsupported(String::new()))?;
        let crs = srs.name().unwrap_or_default();
        let on_wgs84 = srs
            .semi_major()
            .map(|a| (a - WGS84_A_M).abs() < 1.0)
            .unwrap_or(false);
        let in_degrees = (srs.angular_units() - 1f64.to_radians()).abs() < 1e-9;
        if !(srs.is_geographic() && on_wgs84 && in_degrees) {
            return Err(unsupported(crs));
        }
        let gt = dataset.geo_transform().map_err(gdal_err)?;
        let det = gt[1] * gt[5] - gt[2] * gt[4];
        if !det.is_finite() || det == 0.0 {
            return Err(TerrainError::Gdal {
                path: name,
                message: format!("degenerate geotransform {gt:?}"),
            });
        }
        // Invert x = gt0 + c·gt1 + r·gt2, y = gt3 + c·gt4 + r·gt5.
        let (i1, i2, i4, i5) = (gt[5] / det, -gt[2] / det, -gt[4] / det, gt[1] / det);
        let inverse = [
            -(i1 * gt[0] + i2 * gt[3]),
            i1,
            i2,
            -(i4 * gt[0] + i5 * gt[3]),
            i4,
            i5,
        ];
        let band = dataset.rasterband(1).map_err(gdal_err)?;
        let (nodata, scale, offset) = (
            band.no_data_value(),
            band.scale().unwrap_or(1.0),
            band.offset().unwrap_or(0.0),
        );
        let block = band.block_size();
        let (width, height) = dataset.raster_size();
        let sources = dataset
            .metadata_domain("xml:VRT")
            .map(|xml| vrt_sources(&xml.concat()))
            .unwrap_or_default();
        Ok(GdalDem {
            path: name,
            geo_transform: gt,
            inverse,
            width,
            height,
            block: (block.0.max(1), block.1.max(1)),
            nodata,
            scale,
            offset,
            sources,
            dataset,
        })
    }

    /// The file path as given.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// GDAL's geotransform: lon = g0 + (col)·g1 + (row)·g2, lat = g3 + (col)·g4 + (row)·g5 at
    /// raster coordinates (pixel edges at integers).
    pub fn geo_transform(&self) -> [f64; 6] {
        self.geo_transform
    }

    /// The band's natural block size (columns, rows): the unit GDAL reads and caches.
    pub fn block_size(&self) -> (usize, usize) {
        self.block
    }

    /// The band's nodata value, if it has one.
    pub fn nodata(&self) -> Option<f64> {
        self.nodata
    }

    /// The band's scale and offset: elevation = raw · scale + offset.
    pub fn scale_offset(&self) -> (f64, f64) {
        (self.scale, self.offset)
    }

    /// The mosaic sources behind the pixels (empty for a plain raster).
    pub fn sources(&self) -> &VrtSources {
        &self.sources
    }

    /// Raster size in pixels (columns, rows).
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The raw values of the window of `w × h` pixels at `(col, row)`, row-major. Blocking I/O.
    pub fn read_window<T: Copy + GdalType>(
        &self,
        col: usize,
        row: usize,
        w: usize,
        h: usize,
    ) -> Result<Vec<T>, TerrainError> {
        let band = self.dataset.rasterband(1).map_err(|e| self.gdal_error(e))?;
        let buf = band
            .read_as::<T>((col as isize, row as isize), (w, h), (w, h), None)
            .map_err(|e| self.gdal_error(e))?;
        Ok(buf.data().to_vec())
    }

    fn gdal_error(&self, e: gdal::errors::GdalError) -> TerrainError {
        TerrainError::Gdal {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn valid(&self, v: f64) -> bool {
        v.is_finite() && self.nodata.is_none_or(|nd| v != nd)
    }
}

/// The sources of a VRT's XML (`xml:VRT` metadata) that name both a source and a destination
/// rectangle (gdalbuildvrt writes both); a source without them is left out, so its pixels count
/// as the mosaic's own resolution.
fn vrt_sources(xml: &str) -> VrtSources {
    let attr = |tag: &str, name: &str| -> Option<f64> {
        let key = format!("{name}=\"");
        let start = tag.find(&key)? + key.len();
        tag[start..].split('"').next()?.trim().parse().ok()
    };
    let rect = |tag: &str| -> Option<[f64; 4]> {
        Some([
            attr(tag, "xOff")?,
            attr(tag, "yOff")?,
            attr(tag, "xSize")?,
            attr(tag, "ySize")?,
        ])
    };
    let mut out = Vec::new();
    for source in xml.split("Source>") {
        let tag_of = |name: &str| {
            let start = source.find(name)?;
            source[start..].split('>').next()
        };
        let (Some(src), Some(dst)) = (
            tag_of("<SrcRect").and_then(rect),
            tag_of("<DstRect").and_then(rect),
        ) else {
            continue;
        };
        if src[2] > 0.0 && src[3] > 0.0 && dst[2] > 0.0 && dst[3] > 0.0 {
            out.push(VrtSource {
                dst,
                pixels_per_source: (dst[2] / src[2], dst[3] / src[3]),
            });
        }
    }
    VrtSources(out)
}

/// Lower index and fraction of the bilinear stencil along one axis of `n` samples for the raster
/// coordinate `p` (pixel edges at integers, centres at +½), holding the edge value.
fn stencil(p: f64, n: usize) -> (usize, f64) {
    if n < 2 {
        return (0, 0.0);
    }
    let f = p - 0.5;
    let i = f.floor().clamp(0.0, (n - 2) as f64);
    (i as usize, (f - i).clamp(0.0, 1.0))
}

impl Terrain for GdalDem {
    fn elevation_m(&self, p: LatLon) -> Result<Option<f64>, TerrainError> {
        if !(p.lat_deg.is_finite() && p.lon_deg.is_finite()) {
            return Err(TerrainError::NotFinite {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
            });
        }
        let g = &self.inverse;
        let col = g[0] + p.lon_deg * g[1] + p.lat_deg * g[2];
        let row = g[3] + p.lon_deg * g[4] + p.lat_deg * g[5];
        if !(col >= 0.0 && row >= 0.0 && col < self.width as f64 && row < self.height as f64) {
            return Ok(None);
        }
        let (c0, tx) = stencil(col, self.width);
        let (r0, ty) = stencil(row, self.height);
        let (w, h) = (self.width.min(2), self.height.min(2));
        let v = self.read_window::<f64>(c0, r0, w, h)?;
        let at = |dc: usize, dr: usize| v[dr.min(h - 1) * w + dc.min(w - 1)];
        // The pixel containing the point decides whether there is ground here at all.
        let own = at(
            (col.floor() as usize).saturating_sub(c0),
            (row.floor() as usize).saturating_sub(r0),
        );
        if !self.valid(own) {
            return Ok(None);
        }
        let (mut sum, mut weight) = (0.0, 0.0);
        for (dc, dr, wgt) in [
            (0, 0, (1.0 - tx) * (1.0 - ty)),
            (1, 0, tx * (1.0 - ty)),
            (0, 1, (1.0 - tx) * ty),
            (1, 1, tx * ty),
        ] {
            let value = at(dc, dr);
            if wgt > 0.0 && self.valid(value) {
                sum += wgt * value;
                weight += wgt;
            }
        }
        if weight <= 0.0 {
            return Ok(Some(own * self.scale + self.offset));
        }
        Ok(Some((sum / weight) * self.scale + self.offset))
    }
}

#[cfg(test)]
mod tests {
    use super::{stencil, vrt_sources, VrtSource};

    #[test]
    fn vrt_sources_carry_their_destination_and_resolution() {
        let xml = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/data/dem/reachmap.vrt"
        ))
        .unwrap();
        let s = vrt_sources(&xml).0;
        assert_eq!(s.len(), 2);
        // The 5′ world DEM (4320 columns) painted on 432 000 mosaic columns: 100 per pixel.
        assert_eq!(s[0].pixels_per_source, (100.0, 100.0));
        assert_eq!(
            s[1],
            VrtSource {
                dst: [114704.0, 63921.0, 403.0, 344.0],
                pixels_per_source: (1.0, 1.0),
            }
        );
        assert!(vrt_sources("<VRTDataset></VRTDataset>").0.is_empty());
        let both = vrt_sources(&xml);
        assert_eq!(both.pixels_per_source_pixel(0, 0), (100.0, 100.0));
        assert_eq!(both.pixels_per_source_pixel(114_704, 63_921), (1.0, 1.0));
        assert_eq!(
            both.pixels_per_source_pixel(114_703, 63_921),
            (100.0, 100.0)
        );
    }

    #[test]
    fn stencil_centres_and_edges() {
        assert_eq!(stencil(0.5, 10), (0, 0.0));
        assert_eq!(stencil(1.25, 10), (0, 0.75));
        assert_eq!(stencil(0.1, 10), (0, 0.0));
        assert_eq!(stencil(9.9, 10), (8, 1.0));
        assert_eq!(stencil(3.0, 1), (0, 0.0));
    }
}
