//! From catalogue sites to the core's landing options: the selection of usable sites
//! ([`LandingFilter`]) and the one conversion of a site to [`LandingOption`]s in a
//! [`LocalFrame`] ([`site_options`], [`landing_options`]), which every planner uses (`reach`,
//! `circuit`, `raster`, `/v1/reach`, the tiles).
//!
//! A site is usable when it has an elevation (catalogue or DEM) and its two ends are apart; its
//! elevation z_site is [`Site::elevation_m`] (the mean of the ends), its aiming point the
//! midpoint of the ends (method §10), its landing headings those of [`Site::landing_ends`]:
//! both directions, or for a one-way site only its landing direction.

use super::index::SiteFilter;
use super::site::{LengthCheck, Site};
use crate::flight::reach::LandingOption;
use crate::geodesy::LocalFrame;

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

/// The landing options of `site` (method §10–§11), one per allowed landing direction, given
/// the index the results should refer back to, in `frame`'s east/north metres: aiming at the
/// midpoint of the ends, on the true heading from the threshold of each allowed end toward the
/// other, at the site elevation. None without an elevation or when the ends coincide.
pub fn site_options<'a>(
    site_index: usize,
    site: &'a Site,
    frame: &LocalFrame,
) -> impl Iterator<Item = LandingOption> + 'a {
    let landing = site
        .elevation_m()
        .map(|elevation_m| (frame.to_local(site.aiming_point()), elevation_m));
    landing.into_iter().flat_map(move |(iap, elevation_m)| {
        site.landing_ends().iter().filter_map(move |&end| {
            Some(LandingOption {
                site_index,
                iap,
                landing_heading_rad: site.landing_heading_rad(end)?,
                elevation_m,
            })
        })
    })
}

/// [`site_options`] of every site of `sites`, each given with the index the results should refer
/// back to (e.g. its position in the caller's list or [`super::Hit::index`]).
pub fn landing_options<'a>(
    sites: impl IntoIterator<Item = (usize, &'a Site)>,
    frame: &LocalFrame,
) -> Vec<LandingOption> {
    sites
        .into_iter()
        .flat_map(|(site_index, site)| site_options(site_index, site, frame))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::site::{Directions, Elevation, SiteEnd, SiteKind, SurfaceClass};
    use crate::geodesy::LatLon;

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

    fn headings_deg(options: &[LandingOption]) -> Vec<f64> {
        options
            .iter()
            .map(|o| o.landing_heading_rad.to_degrees())
            .collect()
    }

    #[test]
    fn both_directions_aim_at_the_midpoint_at_the_site_elevation() {
        // A frame 0.01° north of the equator (1105.7 m of meridian arc) and 0.02° west: the
        // midpoint at 0.0044915° E lies 0.0244915° east, 2726.4 m at 111 319.5 m per degree
        // (equatorial radius), and 1105.7 m south.
        let frame = LocalFrame::new(LatLon::new(0.01, -0.02));
        let both = site(Directions::Both, Some(1000.0), Some(10.0));
        let o = landing_options([(7, &both)], &frame);
        assert_eq!(o.len(), 2);
        let h = headings_deg(&o);
        assert!(
            (h[0] - 90.0).abs() < 1e-6 && (h[1] - 270.0).abs() < 1e-6,
            "{h:?}"
        );
        for o in &o {
            assert_eq!((o.site_index, o.elevation_m), (7, 10.0));
            assert!((o.iap.x - 2726.4).abs() < 0.5, "{:?}", o.iap);
            assert!((o.iap.y + 1105.7).abs() < 0.5, "{:?}", o.iap);
        }
    }

    #[test]
    fn a_one_way_site_offers_only_its_landing_direction() {
        let frame = LocalFrame::new(LatLon::new(0.0, 0.0));
        let first = site(Directions::FirstToSecond, None, Some(10.0));
        assert_eq!(
            headings_deg(&landing_options([(0, &first)], &frame)).len(),
            1
        );
        assert!((headings_deg(&landing_options([(0, &first)], &frame))[0] - 90.0).abs() < 1e-6);
        let second = site(Directions::SecondToFirst, None, Some(10.0));
        let h = headings_deg(&landing_options([(0, &second)], &frame));
        assert!(h.len() == 1 && (h[0] - 270.0).abs() < 1e-6, "{h:?}");
    }

    #[test]
    fn no_elevation_or_coincident_ends_no_option() {
        let frame = LocalFrame::new(LatLon::new(0.0, 0.0));
        assert!(landing_options([(0, &site(Directions::Both, None, None))], &frame).is_empty());
        let mut point = site(Directions::Both, None, Some(10.0));
        point.ends[1].position = point.ends[0].position;
        assert!(landing_options([(0, &point)], &frame).is_empty());
    }

    #[test]
    fn length_filter() {
        let f = LandingFilter {
            sites: SiteFilter::default(),
            min_length_m: Some(800.0),
        };
        assert!(f.accepts(&site(Directions::Both, Some(1000.0), Some(10.0))));
        assert!(!f.accepts(&site(Directions::Both, Some(500.0), Some(10.0))));
        assert!(!f.accepts(&site(Directions::Both, None, Some(10.0))));
    }
}
