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
use crate::flight::manoeuvre::circuit::CircuitDirection;
use crate::flight::reach::{LandingOption, ReachResult};
use crate::geodesy::LocalFrame;
use crate::rounding;
use serde::Serialize;
use utoipa::ToSchema;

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

/// What a pilot acts on for one landing option, beside the solver's numbers: the runway, the
/// aerodrome, the threshold to aim for, the field elevation, the hand of the circuit and, when
/// it is out of reach, by how much. The one block every reach answer carries (HTTP reach and
/// batch, the CLI's JSON).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct LandingFacts {
    /// Runway designator of the landing direction (`27`, `09L`; from the true heading when the
    /// source gives none).
    pub runway: String,
    /// Aerodrome code, ICAO or local (`EGNX`, `GB-0030`).
    pub site_ident: String,
    /// Site name.
    pub site_name: String,
    /// Latitude of the threshold the landing starts at, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub threshold_lat: f64,
    /// Longitude of that threshold, degrees.
    #[serde(serialize_with = "rounding::ser::coordinate")]
    pub threshold_lon: f64,
    /// Field elevation (the site's, as planned with), m AMSL.
    #[serde(serialize_with = "rounding::ser::metres")]
    pub field_elevation_m: f64,
    /// Hand of the circuit's turns: `right` (a clockwise circuit) or `left`.
    pub pattern: &'static str,
    /// Glide distance short of the join point after the margins, m (unreachable options with
    /// a path only): "2.3 km short".
    #[serde(skip_serializing_if = "Option::is_none")]
    #[serde(serialize_with = "rounding::ser::needed_metres_opt")]
    pub deficit_m: Option<f64>,
}

impl LandingFacts {
    /// The facts of the answer `result` for a landing on `site`.
    pub fn of(site: &Site, result: &ReachResult) -> Self {
        Self::of_option(site, &result.option, result.join.direction).with_deficit(result)
    }

    /// The facts of landing `option` on `site` with a circuit flown `direction` (no deficit).
    fn of_option(site: &Site, option: &LandingOption, direction: CircuitDirection) -> Self {
        let end = site.landing_end(option.landing_heading_rad).unwrap_or(0);
        let threshold = site.ends[end].position;
        LandingFacts {
            runway: site.runway_designator(end),
            site_ident: site.ident(),
            site_name: site.name.clone(),
            threshold_lat: threshold.lat_deg,
            threshold_lon: threshold.lon_deg,
            field_elevation_m: option.elevation_m,
            pattern: match direction {
                CircuitDirection::Clockwise => "right",
                CircuitDirection::Anticlockwise => "left",
            },
            deficit_m: None,
        }
    }

    /// With the glide distance `result` is short by after its margins, if it is out of reach
    /// and has a path.
    fn with_deficit(mut self, result: &ReachResult) -> Self {
        self.deficit_m = result
            .excess_after_margins_m
            .filter(|&e| !result.reachable && e < 0.0)
            .map(|e| -e);
        self
    }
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
    fn the_facts_name_the_runway_threshold_and_hand_of_the_circuit() {
        let frame = LocalFrame::new(LatLon::new(0.0, 0.0));
        let mut s = site(Directions::Both, Some(1000.0), Some(10.0));
        s.name = "East Midlands Airport (EGNX) 09/27".into();
        let o = landing_options([(0, &s)], &frame);
        let east = LandingFacts::of_option(&s, &o[0], CircuitDirection::Clockwise);
        assert_eq!(
            (east.runway.as_str(), east.site_ident.as_str(), east.pattern),
            ("09", "EGNX", "right")
        );
        assert_eq!((east.threshold_lat, east.threshold_lon), (0.0, 0.0));
        assert_eq!(east.field_elevation_m, 10.0);
        let west = LandingFacts::of_option(&s, &o[1], CircuitDirection::Anticlockwise);
        assert_eq!((west.runway.as_str(), west.pattern), ("27", "left"));
        assert_eq!(
            west.threshold_lon, 0.008983,
            "the far end starts the westbound landing"
        );
        s.ends[1].ident = "27L".into();
        assert_eq!(s.runway_designator(1), "27L", "the source's own designator");
        for (source_id, ident) in [
            ("EGNX-09-27", "EGNX"),
            ("GB-0030-07-25", "GB-0030"),
            ("FARM", "FARM"),
            ("09-27", "09-27"),
        ] {
            s.name = "a field".into();
            s.source_id = source_id.into();
            assert_eq!(s.ident(), ident, "{source_id}");
        }
        // Due north: 0° is runway 36.
        s.ends[1].position = LatLon::new(0.009, 0.0);
        s.ends[0].ident.clear();
        assert_eq!(s.runway_designator(0), "36");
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
