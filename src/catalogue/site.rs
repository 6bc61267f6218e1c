//! The landing-site model: runways, fields/strips and water areas, each reduced to two ends
//! (thresholds) between which the aircraft may land, plus the facts needed to choose among them.
//!
//! A site's initial aiming point (IAP) is the midpoint of its two ends (method §10: "origin =
//! IAP, midpoint of the landing site"); a landing direction is "from one end towards the other".

use crate::geodesy::{distance_m, LatLon, LocalFrame};

/// What kind of landing area a site is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SiteKind {
    /// A surveyed or published runway of an aerodrome.
    Runway,
    /// A field or strip (outlanding field, farm strip, polygon from an operator).
    Field,
    /// A water landing area (seaplane base): excluded from landing options unless asked for.
    Water,
}

impl SiteKind {
    /// The stable lower-case name used in the database and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SiteKind::Runway => "runway",
            SiteKind::Field => "field",
            SiteKind::Water => "water",
        }
    }

    /// Parse [`SiteKind::as_str`]'s names back.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "runway" => Some(SiteKind::Runway),
            "field" => Some(SiteKind::Field),
            "water" => Some(SiteKind::Water),
            _ => None,
        }
    }
}

/// Surface class: what a forced landing cares about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceClass {
    /// Asphalt, concrete, bitumen and similar.
    Paved,
    /// Grass or turf.
    Grass,
    /// Water (seaplane lanes).
    Water,
    /// Gravel, dirt, sand, or a surface the source does not say.
    Unknown,
}

impl SurfaceClass {
    /// The stable lower-case name used in the database and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            SurfaceClass::Paved => "paved",
            SurfaceClass::Grass => "grass",
            SurfaceClass::Water => "water",
            SurfaceClass::Unknown => "unknown",
        }
    }

    /// Parse [`SurfaceClass::as_str`]'s names back.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "paved" => Some(SurfaceClass::Paved),
            "grass" => Some(SurfaceClass::Grass),
            "water" => Some(SurfaceClass::Water),
            "unknown" => Some(SurfaceClass::Unknown),
            _ => None,
        }
    }

    /// Classify a free-text surface code (OurAirports `surface`, GeoJSON/CSV `surface`).
    ///
    /// The first word decides (`ASPH-TURF` is paved): `ASP*`, `CON*`, `BIT*`, `PEM`, `TAR*`, `PAV*`,
    /// `TARMAC`, `MAC*` → paved; `GR?S*`, `TURF`, `GRE` → grass; `WATER` → water; else unknown.
    pub fn classify(raw: &str) -> Self {
        let upper = raw.trim().to_ascii_uppercase();
        let first = upper
            .split(|c: char| !c.is_ascii_alphanumeric())
            .find(|w| !w.is_empty())
            .unwrap_or("");
        const PAVED: [&str; 8] = ["ASP", "CON", "BIT", "PEM", "TAR", "PAV", "MAC", "SEAL"];
        const GRASS: [&str; 4] = ["GRAS", "GRS", "TURF", "GRE"];
        if PAVED.iter().any(|p| first.starts_with(p)) || first == "PAVED" {
            SurfaceClass::Paved
        } else if GRASS.iter().any(|p| first.starts_with(p)) || first == "GRASS" {
            SurfaceClass::Grass
        } else if first.starts_with("WAT") {
            SurfaceClass::Water
        } else {
            SurfaceClass::Unknown
        }
    }
}

/// Where an elevation came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElevationSource {
    /// Only the catalogue (the imported file) gave it.
    Catalogue,
    /// Only the DEM gave it.
    Dem,
    /// Both did; the catalogue value is used and the difference is kept.
    Both,
    /// Neither: the site cannot be used for a reach computation.
    None,
}

impl ElevationSource {
    /// The stable lower-case name used in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            ElevationSource::Catalogue => "catalogue",
            ElevationSource::Dem => "dem",
            ElevationSource::Both => "both",
            ElevationSource::None => "none",
        }
    }
}

/// An elevation (m AMSL) with its provenance: the catalogue's value and the DEM's, either optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elevation {
    /// The value the imported file gave, metres AMSL.
    pub catalogue_m: Option<f64>,
    /// The value sampled from the DEM (bilinear), metres AMSL.
    pub dem_m: Option<f64>,
}

impl Elevation {
    /// An elevation known from the catalogue only.
    pub fn catalogue(elevation_m: Option<f64>) -> Self {
        Elevation {
            catalogue_m: elevation_m,
            dem_m: None,
        }
    }

    /// The elevation to use: the catalogue's (published, usually surveyed at the runway) when there
    /// is one, else the DEM's.
    pub fn value_m(&self) -> Option<f64> {
        self.catalogue_m.or(self.dem_m)
    }

    /// Which sources are present.
    pub fn source(&self) -> ElevationSource {
        match (self.catalogue_m, self.dem_m) {
            (Some(_), Some(_)) => ElevationSource::Both,
            (Some(_), None) => ElevationSource::Catalogue,
            (None, Some(_)) => ElevationSource::Dem,
            (None, None) => ElevationSource::None,
        }
    }

    /// Catalogue minus DEM (m), when both are present: the cross-check quantity.
    pub fn difference_m(&self) -> Option<f64> {
        Some(self.catalogue_m? - self.dem_m?)
    }
}

/// One end of a site: where a landing in one direction starts (the threshold).
#[derive(Debug, Clone, PartialEq)]
pub struct SiteEnd {
    /// Designator or label, e.g. `09` or `27L`; empty when the source gives none.
    pub ident: String,
    /// Position of the threshold.
    pub position: LatLon,
    /// Elevation of the threshold with provenance.
    pub elevation: Elevation,
}

/// Which landing directions a site allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Directions {
    /// Both: from the first end towards the second and the reverse.
    Both,
    /// Only from the first end towards the second (`ends[0]` → `ends[1]`).
    FirstToSecond,
    /// Only from the second end towards the first.
    SecondToFirst,
}

impl Directions {
    /// The stable name used in the database and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Directions::Both => "both",
            Directions::FirstToSecond => "first_to_second",
            Directions::SecondToFirst => "second_to_first",
        }
    }

    /// Parse [`Directions::as_str`]'s names back.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "both" => Some(Directions::Both),
            "first_to_second" => Some(Directions::FirstToSecond),
            "second_to_first" => Some(Directions::SecondToFirst),
            _ => None,
        }
    }
}

/// The outcome of the minimum-length check against an aircraft's required landing length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LengthCheck {
    /// The site is at least as long as required.
    Sufficient,
    /// The site is shorter than required (its length in metres).
    TooShort(f64),
    /// The source gives no length.
    Unknown,
}

/// A landing site in the catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct Site {
    /// Catalogue id, `"{source}:{source_id}"`: unique, stable across re-imports.
    pub id: String,
    /// Human-readable name (airport name and runway designators, field name).
    pub name: String,
    /// The import source, e.g. `ourairports` or `cup:sample`: re-imports upsert within it.
    pub source: String,
    /// The record's id within its source (OurAirports runway id, feature id, waypoint code).
    pub source_id: String,
    /// Runway, field or water.
    pub kind: SiteKind,
    /// The two ends; for a field given by centre and heading they are computed from them.
    pub ends: [SiteEnd; 2],
    /// Usable length in metres (declared when the source says, else the threshold distance).
    pub length_m: Option<f64>,
    /// Width in metres, when known.
    pub width_m: Option<f64>,
    /// Surface class.
    pub surface: SurfaceClass,
    /// The source's surface text, kept for display.
    pub surface_raw: Option<String>,
    /// Whether the runway is lighted.
    pub lighted: bool,
    /// Whether the aerodrome is closed (a disused airfield kept as a possible field).
    pub closed: bool,
    /// Allowed landing directions.
    pub directions: Directions,
    /// True when the geometry is approximate: ends computed from an airport reference point and a
    /// heading read off runway designators rather than from surveyed thresholds.
    pub approximate: bool,
    /// Outline of a polygon field, `[lat, lon]` vertices, when the source gave one.
    pub polygon: Option<Vec<LatLon>>,
}

impl Site {
    /// The site `source_id` of `source` (its id `source:source_id`) between `ends`, before
    /// the source says more: no length, width or surface known, unlit, open, landable both ways,
    /// surveyed ends, no outline.
    pub fn new(
        source: &str,
        source_id: String,
        name: String,
        kind: SiteKind,
        ends: [SiteEnd; 2],
    ) -> Site {
        Site {
            id: Site::make_id(source, &source_id),
            name,
            source: source.to_owned(),
            source_id,
            kind,
            ends,
            length_m: None,
            width_m: None,
            surface: SurfaceClass::Unknown,
            surface_raw: None,
            lighted: false,
            closed: false,
            directions: Directions::Both,
            approximate: false,
            polygon: None,
        }
    }

    /// Build the catalogue id from a source and a source id.
    pub fn make_id(source: &str, source_id: &str) -> String {
        format!("{source}:{source_id}")
    }

    /// The initial aiming point: the midpoint of the two ends (method §10).
    pub fn aiming_point(&self) -> LatLon {
        let frame = LocalFrame::new(self.ends[0].position);
        let b = frame.to_local(self.ends[1].position);
        frame.to_latlon(b * 0.5)
    }

    /// Distance between the two ends (m), the geometric length.
    pub fn threshold_distance_m(&self) -> f64 {
        distance_m(self.ends[0].position, self.ends[1].position)
    }

    /// Landing heading (radians clockwise from true north, `[0, 2π)`) when landing from end `from`
    /// (0 or 1) towards the other end; `None` if the ends coincide.
    pub fn landing_heading_rad(&self, from: usize) -> Option<f64> {
        let (a, b) = (&self.ends[from % 2], &self.ends[(from + 1) % 2]);
        let v = LocalFrame::new(a.position).to_local(b.position);
        if v.norm() < 1.0 {
            return None;
        }
        Some(v.bearing())
    }

    /// The ends a landing may start from, per [`Site::directions`].
    pub fn landing_ends(&self) -> &'static [usize] {
        match self.directions {
            Directions::Both => &[0, 1],
            Directions::FirstToSecond => &[0],
            Directions::SecondToFirst => &[1],
        }
    }

    /// The end a landing on `landing_heading_rad` starts from: the allowed end whose
    /// [`Site::landing_heading_rad`] it is (bit for bit, as [`super::landing::site_options`]
    /// computes it).
    pub fn landing_end(&self, landing_heading_rad: f64) -> Option<usize> {
        self.landing_ends()
            .iter()
            .copied()
            .find(|&e| self.landing_heading_rad(e) == Some(landing_heading_rad))
    }

    /// The runway designator of a landing from end `from`: the end's own (`09`, `27L`), else,
    /// when the source gave none, the true landing heading in tens of degrees (`09` for 88°,
    /// `36` for 2°; no magnetic variation applied).
    pub fn runway_designator(&self, from: usize) -> String {
        let own = self.ends[from % 2].ident.trim();
        if !own.is_empty() {
            return own.to_string();
        }
        let tens = self
            .landing_heading_rad(from)
            .map_or(0.0, |h| (h.to_degrees() / 10.0).round());
        format!("{:02.0}", if tens < 0.5 { 36.0 } else { tens })
    }

    /// The aerodrome's code (ICAO or local): the `(IDENT)` of an OurAirports name
    /// (`East Midlands Airport (EGNX) 09/27`), else the source id without its trailing runway
    /// designators (`EGNX-09-27` → `EGNX`, `GB-0030-07-25` → `GB-0030`), else the source id
    /// (also when it starts with a designator: `09-27`).
    pub fn ident(&self) -> String {
        let in_name = self.name.rsplit_once(" (").and_then(|(_, rest)| {
            let code = rest.split_once(')')?.0;
            let ok = (2..=10).contains(&code.len())
                && code.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'-');
            ok.then(|| code.to_string())
        });
        in_name.unwrap_or_else(|| {
            let is_designator = |p: &str| {
                let digits = p.bytes().take_while(u8::is_ascii_digit).count();
                digits == 2 && matches!(&p[2..], "" | "L" | "R" | "C")
            };
            let mut parts: Vec<&str> = self.source_id.split('-').collect();
            while parts.len() > 1
                && !is_designator(parts[0])
                && parts.last().is_some_and(|p| is_designator(p))
            {
                parts.pop();
            }
            parts.join("-")
        })
    }

    /// The site elevation: the mean of the ends' elevations that are known (m AMSL).
    pub fn elevation_m(&self) -> Option<f64> {
        match (
            self.ends[0].elevation.value_m(),
            self.ends[1].elevation.value_m(),
        ) {
            (Some(a), Some(b)) => Some(0.5 * (a + b)),
            (a, b) => a.or(b),
        }
    }

    /// Provenance of the site elevation: the first end's, or the second's if the first has none.
    pub fn elevation_source(&self) -> ElevationSource {
        match self.ends[0].elevation.source() {
            ElevationSource::None => self.ends[1].elevation.source(),
            s => s,
        }
    }

    /// The minimum-length check: is the site at least `required_m` long (an aircraft profile's
    /// landing distance, with whatever margin the caller includes)?
    pub fn check_length(&self, required_m: f64) -> LengthCheck {
        match self.length_m {
            Some(l) if l >= required_m => LengthCheck::Sufficient,
            Some(l) => LengthCheck::TooShort(l),
            None => LengthCheck::Unknown,
        }
    }
}

/// Ends of a strip given by its centre, true heading and length: the first end is where a
/// landing on `heading_rad` starts (half a length behind the centre).
pub fn ends_from_centre(
    centre: LatLon,
    heading_rad: f64,
    length_m: f64,
    idents: [String; 2],
    elevation: Elevation,
) -> [SiteEnd; 2] {
    let frame = LocalFrame::new(centre);
    let half = crate::flight::Vec2::heading(heading_rad) * (0.5 * length_m);
    let [first, second] = idents;
    [
        SiteEnd {
            ident: first,
            position: frame.to_latlon(-half),
            elevation,
        },
        SiteEnd {
            ident: second,
            position: frame.to_latlon(half),
            elevation,
        },
    ]
}

/// A test site `t:{n}`: an unnamed field of unknown surface, `length_m` long through `centre`
/// on `heading_rad`, both ways, its ends at unknown elevation.
#[cfg(test)]
pub(crate) fn test_field(n: usize, centre: LatLon, heading_rad: f64, length_m: f64) -> Site {
    let ends = ends_from_centre(
        centre,
        heading_rad,
        length_m,
        Default::default(),
        Elevation::default(),
    );
    Site {
        length_m: Some(length_m),
        ..Site::new("t", n.to_string(), String::new(), SiteKind::Field, ends)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn egnx() -> Site {
        let e = |ident: &str, lat, lon| SiteEnd {
            ident: ident.into(),
            position: LatLon::new(lat, lon),
            elevation: Elevation::catalogue(Some(93.3)),
        };
        Site {
            id: Site::make_id("test", "egnx"),
            name: "EGNX 09/27".into(),
            source: "test".into(),
            source_id: "egnx".into(),
            kind: SiteKind::Runway,
            ends: [e("09", 52.830601, -1.349570), e("27", 52.831402, -1.306670)],
            length_m: Some(2893.0),
            width_m: Some(46.0),
            surface: SurfaceClass::Paved,
            surface_raw: Some("ASP".into()),
            lighted: true,
            closed: false,
            directions: Directions::Both,
            approximate: false,
            polygon: None,
        }
    }

    #[test]
    fn egnx_headings_are_true_bearings_of_the_thresholds() {
        // atan2(Δeast, Δnorth) of the OurAirports thresholds: 2893 m east, 89 m north → 88.24°;
        // OurAirports le_heading_degT is 88.2.
        let s = egnx();
        let h09 = s.landing_heading_rad(0).unwrap().to_degrees();
        let h27 = s.landing_heading_rad(1).unwrap().to_degrees();
        assert!((h09 - 88.2).abs() < 0.1, "{h09}");
        assert!((h27 - 268.2).abs() < 0.1, "{h27}");
    }

    #[test]
    fn aiming_point_is_the_midpoint() {
        let p = egnx().aiming_point();
        assert!((p.lat_deg - 0.5 * (52.830601 + 52.831402)).abs() < 1e-6);
        assert!((p.lon_deg - 0.5 * (-1.349570 - 1.306670)).abs() < 1e-6);
    }

    #[test]
    fn strip_from_centre_has_its_length_and_heading() {
        let ends = ends_from_centre(
            LatLon::new(36.6, -84.2),
            40f64.to_radians(),
            914.0,
            ["04".into(), "22".into()],
            Elevation::default(),
        );
        let d = distance_m(ends[0].position, ends[1].position);
        assert!((d - 914.0).abs() < 0.5, "{d}");
        let v = LocalFrame::new(ends[0].position).to_local(ends[1].position);
        assert!((v.bearing().to_degrees() - 40.0).abs() < 0.01);
    }

    #[test]
    fn elevation_provenance_and_difference() {
        let e = Elevation {
            catalogue_m: Some(417.6),
            dem_m: Some(379.0),
        };
        assert_eq!(e.source(), ElevationSource::Both);
        assert_eq!(e.value_m(), Some(417.6));
        assert!((e.difference_m().unwrap() - 38.6).abs() < 1e-9);
        let d = Elevation {
            catalogue_m: None,
            dem_m: Some(379.0),
        };
        assert_eq!(
            (d.source(), d.value_m()),
            (ElevationSource::Dem, Some(379.0))
        );
    }

    #[test]
    fn surface_classes() {
        for (raw, class) in [
            ("ASPH-G", SurfaceClass::Paved),
            ("CONC", SurfaceClass::Paved),
            ("asphalt", SurfaceClass::Paved),
            ("TURF", SurfaceClass::Grass),
            ("Grass", SurfaceClass::Grass),
            ("GRS", SurfaceClass::Grass),
            ("WATER", SurfaceClass::Water),
            ("GRVL", SurfaceClass::Unknown),
            ("", SurfaceClass::Unknown),
        ] {
            assert_eq!(SurfaceClass::classify(raw), class, "{raw}");
        }
    }

    #[test]
    fn length_check() {
        let s = egnx();
        assert_eq!(s.check_length(500.0), LengthCheck::Sufficient);
        assert_eq!(s.check_length(3000.0), LengthCheck::TooShort(2893.0));
    }
}
