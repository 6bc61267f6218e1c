//! From catalogue sites to what the planners consume: the selection of usable sites
//! ([`LandingFilter`]) and their conversion to the core's [`LandingOption`]s (through
//! [`LocalFrame`]), the core CLI's runways ([`crate::sites_file::Runway`]) and the tile map's
//! [`crate::tiles::field::reach_map::LandingSite`].
//!
//! A site is usable when it has an elevation (catalogue or DEM) and its two ends are apart; its
//! elevation z_site is [`Site::elevation_m`] (the mean of the ends), its aiming point the
//! midpoint of the ends (method §10), its landing headings those of [`Site::landing_ends`].

use super::index::{SiteFilter, SiteIndex};
use super::site::{LengthCheck, Site};
use crate::flight::reach::LandingOption;
use crate::geodesy::{LatLon, LocalFrame};
use crate::sites_file::Runway;
use crate::tiles::field::reach_map::LandingSite;

/// Which sites the planners get.
#[derive(Debug, Clone, Copy, Default)]
pub struct LandingFilter {
    /// Water and closed-aerodrome selection.
    pub sites: SiteFilter,
    /// The aircraft's required landing length (m): shorter sites, and sites of unknown length,
    /// are left out. `None` keeps every length.
    pub min_length_m: Option<f64>,
}

impl LandingFilter {
    /// Whether `site` passes.
    pub fn accepts(&self, site: &Site) -> bool {
        self.sites.accepts(site)
            && self
                .min_length_m
                .is_none_or(|l| site.check_length(l) == LengthCheck::Sufficient)
    }
}

/// Landing headings of a site (radians clockwise from true north), one per allowed direction.
pub fn landing_headings_rad(site: &Site) -> Vec<f64> {
    site.landing_ends()
        .iter()
        .filter_map(|&i| site.landing_heading_rad(i))
        .collect()
}

/// The site as the tile map's landing site; `None` without an elevation or a landing heading.
pub fn landing_site(site: &Site) -> Option<LandingSite> {
    let headings = landing_headings_rad(site);
    if headings.is_empty() {
        return None;
    }
    Some(LandingSite {
        id: site.id.clone(),
        iap: site.aiming_point(),
        elevation_m: site.elevation_m()?,
        landing_headings_rad: headings,
    })
}

/// The landing options (one per allowed direction, method §10–§11) of `sites`, given with
/// the index the results should refer back to (e.g. [`super::Hit::index`]), in `frame`'s
/// east/north metres. Sites without an elevation are left out.
pub fn landing_options<'a>(
    sites: impl IntoIterator<Item = (usize, &'a Site)>,
    frame: &LocalFrame,
) -> Vec<LandingOption> {
    let mut out = Vec::new();
    for (site_index, site) in sites {
        let Some(elevation_m) = site.elevation_m() else {
            continue;
        };
        let iap = frame.to_local(site.aiming_point());
        for landing_heading_rad in landing_headings_rad(site) {
            out.push(LandingOption {
                site_index,
                iap,
                landing_heading_rad,
                elevation_m,
            });
        }
    }
    out
}

/// The site as a core-CLI runway (both directions, between its ends); `None` without an
/// elevation, when the ends coincide, or when the site allows only one direction (a runway
/// always offers both).
pub fn runway(site: &Site) -> Option<Runway> {
    if landing_headings_rad(site).len() != 2 {
        return None;
    }
    Some(Runway {
        id: site.id.clone(),
        name: site.name.clone(),
        end1: site.ends[0].position,
        end2: site.ends[1].position,
        elevation_m: site.elevation_m()?,
    })
}

/// Runways of the sites within `radius_m` of `centre` that pass `filter`, nearest first.
pub fn runways_near(
    index: &SiteIndex,
    centre: LatLon,
    radius_m: f64,
    filter: &LandingFilter,
) -> Vec<Runway> {
    index
        .within_radius(centre, radius_m, filter.sites)
        .into_iter()
        .filter(|h| filter.accepts(h.site))
        .filter_map(|h| runway(h.site))
        .collect()
}

/// Tile-map landing sites of every indexed site passing `filter`.
pub fn landing_sites(index: &SiteIndex, filter: &LandingFilter) -> Vec<LandingSite> {
    index
        .sites()
        .iter()
        .filter(|s| filter.accepts(s))
        .filter_map(landing_site)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::site::{Directions, Elevation, SiteEnd, SiteKind, SurfaceClass};

    fn site(directions: Directions, length_m: Option<f64>, elev: Option<f64>) -> Site {
        let end = |lat, lon| SiteEnd {
            ident: String::new(),
            position: LatLon::new(lat, lon),
            elevation: Elevation::catalogue(elev),
        };
        Site {
            id: "t:1".into(),
            name: "t".into(),
            source: "t".into(),
            source_id: "1".into(),
            kind: SiteKind::Field,
            // Due east, 1000 m at the equator (0.008983°).
            ends: [end(0.0, 0.0), end(0.0, 0.008983)],
            length_m,
            width_m: None,
            surface: SurfaceClass::Grass,
            surface_raw: None,
            lighted: false,
            closed: false,
            directions,
            approximate: false,
            polygon: None,
        }
    }

    #[test]
    fn directions_elevation_and_length_filter() {
        let both = site(Directions::Both, Some(1000.0), Some(10.0));
        let h = landing_headings_rad(&both);
        assert!(
            (h[0].to_degrees() - 90.0).abs() < 1e-6 && (h[1].to_degrees() - 270.0).abs() < 1e-6
        );
        let one = site(Directions::SecondToFirst, Some(1000.0), Some(10.0));
        let ls = landing_site(&one).unwrap();
        assert_eq!(ls.landing_headings_rad.len(), 1);
        assert!((ls.landing_headings_rad[0].to_degrees() - 270.0).abs() < 1e-6);
        assert!(runway(&one).is_none());
        assert!(runway(&site(Directions::Both, None, None)).is_none());
        let r = runway(&both).unwrap();
        assert_eq!((r.end1, r.elevation_m), (LatLon::new(0.0, 0.0), 10.0));

        let f = LandingFilter {
            sites: SiteFilter::default(),
            min_length_m: Some(800.0),
        };
        assert!(f.accepts(&both));
        assert!(!f.accepts(&site(Directions::Both, Some(500.0), Some(10.0))));
        assert!(!f.accepts(&site(Directions::Both, None, Some(10.0))));
    }

    #[test]
    fn landing_options_match_the_core_cli_runway_conversion() {
        // The same runway through the catalogue and through `reach --sites`' conversion.
        let both = site(Directions::Both, Some(1000.0), Some(10.0));
        let frame = LocalFrame::new(LatLon::new(0.05, -0.02));
        let ours = landing_options([(7, &both)], &frame);
        let cli = crate::cli::reach::landing_options(&[runway(&both).unwrap()], &frame);
        assert_eq!(ours.len(), 2);
        for (a, b) in ours.iter().zip(&cli) {
            assert_eq!(a.site_index, 7);
            assert!((a.iap - b.iap).norm() < 1e-3, "{:?} {:?}", a.iap, b.iap);
            assert!((a.landing_heading_rad - b.landing_heading_rad).abs() < 1e-6);
            assert_eq!(a.elevation_m, b.elevation_m);
        }
        let one = site(Directions::FirstToSecond, Some(1000.0), Some(10.0));
        assert_eq!(landing_options([(0, &one)], &frame).len(), 1);
        assert!(landing_options([(0, &site(Directions::Both, None, None))], &frame).is_empty());
    }
}
