//! The catalogue-versus-DEM elevation cross-check: which site ends disagree by more than a
//! threshold (30 m by default), with the DEM either stored at import or sampled now.

use super::site::Site;
use crate::terrain::{Terrain, TerrainError};

/// The default threshold (m): about the vertical RMSE of the coarse DEMs (data/README.md).
pub const DEFAULT_THRESHOLD_M: f64 = 30.0;

/// One site end whose catalogue and DEM elevations disagree.
#[derive(Debug, Clone, PartialEq)]
pub struct Disagreement {
    /// Catalogue id of the site.
    pub site_id: String,
    /// Site name.
    pub name: String,
    /// Which end (its designator, or `1`/`2` when it has none).
    pub end: String,
    /// The catalogue's elevation (m).
    pub catalogue_m: f64,
    /// The DEM's elevation (m).
    pub dem_m: f64,
}

impl Disagreement {
    /// Catalogue minus DEM (m).
    pub fn difference_m(&self) -> f64 {
        self.catalogue_m - self.dem_m
    }
}

/// Ends of `sites` where |catalogue − DEM| > `threshold_m`, largest disagreement first. With a
/// `terrain`, the DEM is sampled now (replacing any stored DEM value); without, the DEM values
/// stored at import are used. Ends lacking either value are not listed.
pub fn cross_check(
    sites: &[Site],
    terrain: Option<&dyn Terrain>,
    threshold_m: f64,
) -> Result<Vec<Disagreement>, TerrainError> {
    let mut out = Vec::new();
    for site in sites {
        for (i, end) in site.ends.iter().enumerate() {
            let dem_m = match terrain {
                Some(t) => t.elevation_m(end.position)?,
                None => end.elevation.dem_m,
            };
            let (Some(catalogue_m), Some(dem_m)) = (end.elevation.catalogue_m, dem_m) else {
                continue;
            };
            if (catalogue_m - dem_m).abs() > threshold_m {
                out.push(Disagreement {
                    site_id: site.id.clone(),
                    name: site.name.clone(),
                    end: if end.ident.is_empty() {
                        (i + 1).to_string()
                    } else {
                        end.ident.clone()
                    },
                    catalogue_m,
                    dem_m,
                });
            }
        }
    }
    out.sort_by(|a, b| b.difference_m().abs().total_cmp(&a.difference_m().abs()));
    Ok(out)
}
