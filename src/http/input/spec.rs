//! What each query and path parameter accepts — name, type, unit, range, default — as data, in
//! one table per route (its `…_PARAMS`, a parameter several routes share a named const): the
//! handlers read each parameter by its name, validated against its spec in the route's tables
//! ([`super::params::QueryParams::number`] and friends), and the OpenAPI document describes the
//! parameters from the very same tables, so the two cannot disagree.

use crate::situation::{Interval, LAT_DEG, LON_DEG};

/// Where a parameter is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// In the query string.
    Query,
    /// A segment of the path template.
    Path,
}

/// What a parameter's value is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A finite number inside `range`, in `unit` (empty: dimensionless).
    Number {
        /// The accepted values.
        range: Interval,
        /// The unit, as the document prints it.
        unit: &'static str,
        /// The value when absent.
        default: Option<f64>,
    },
    /// An integer in `min ..= max`.
    Integer {
        /// Smallest accepted.
        min: u64,
        /// Largest accepted.
        max: u64,
        /// The value when absent.
        default: Option<u64>,
    },
    /// `true` or `false`.
    Boolean {
        /// The value when absent.
        default: bool,
    },
    /// Free text (an id), checked by the handler against what exists.
    Text {
        /// The value when absent.
        default: Option<&'static str>,
    },
    /// One of a fixed list of words.
    OneOf {
        /// The accepted words.
        values: &'static [&'static str],
        /// The value when absent.
        default: Option<&'static str>,
    },
    /// Comma-separated finite numbers, one per named part, each in its range (e.g. `W,S,E,N`).
    List {
        /// The parts, in order, with their accepted values.
        parts: &'static [(&'static str, Interval)],
        /// The unit of every part.
        unit: &'static str,
    },
}

/// One parameter of one route.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Its name in the query string or path template.
    pub name: &'static str,
    /// Query or path.
    pub location: Location,
    /// Whether a request without it is refused.
    pub required: bool,
    /// Its type, range, unit and default.
    pub kind: Kind,
    /// What it means.
    pub description: &'static str,
}

impl Param {
    /// An optional query parameter.
    pub const fn query(name: &'static str, kind: Kind, description: &'static str) -> Param {
        Param {
            name,
            location: Location::Query,
            required: false,
            kind,
            description,
        }
    }

    /// A required query parameter.
    pub const fn required(name: &'static str, kind: Kind, description: &'static str) -> Param {
        Param {
            name,
            location: Location::Query,
            required: true,
            kind,
            description,
        }
    }

    /// A path segment (always required).
    pub const fn path(name: &'static str, kind: Kind, description: &'static str) -> Param {
        Param {
            name,
            location: Location::Path,
            required: true,
            kind,
            description,
        }
    }

    /// The range of a [`Kind::Number`] parameter (the whole line for any other kind).
    pub fn range(&self) -> Interval {
        match &self.kind {
            Kind::Number { range, .. } => range.clone(),
            _ => Interval::closed(f64::NEG_INFINITY, f64::INFINITY),
        }
    }
}

/// The query-parameter names of `groups`, for [`super::params::QueryParams::new`] (see
/// [`super::params::QueryParams::of`]).
pub fn query_names(groups: &[&[Param]]) -> Vec<&'static str> {
    groups
        .iter()
        .flat_map(|g| g.iter())
        .filter(|p| p.location == Location::Query)
        .map(|p| p.name)
        .collect()
}

/// A number in `range`, in `unit`, `default` when absent.
pub const fn number(range: Interval, unit: &'static str, default: Option<f64>) -> Kind {
    Kind::Number {
        range,
        unit,
        default,
    }
}

/// A number in `lo ..= hi`.
pub const fn closed(lo: f64, hi: f64, unit: &'static str, default: Option<f64>) -> Kind {
    number(Interval::closed(lo, hi), unit, default)
}

/// A number in `(lo, hi]`.
pub const fn left_open(lo: f64, hi: f64, unit: &'static str, default: Option<f64>) -> Kind {
    number(Interval::left_open(lo, hi), unit, default)
}

/// Any positive number (for values whose upper end depends on the aircraft).
pub const POSITIVE: Interval = Interval::left_open(0.0, f64::INFINITY);

/// A `W,S,E,N` box in degrees.
pub const BBOX_PARTS: &[(&str, Interval)] = &[
    ("W", LON_DEG),
    ("S", LAT_DEG),
    ("E", LON_DEG),
    ("N", LAT_DEG),
];
/// A `lat,lon` point in degrees.
pub const POINT_PARTS: &[(&str, Interval)] = &[("lat", LAT_DEG), ("lon", LON_DEG)];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_query_parameters_are_query_names() {
        const P: &[Param] = &[
            Param::path("id", Kind::Text { default: None }, "id"),
            Param::query("limit", Kind::Boolean { default: false }, "x"),
        ];
        assert_eq!(query_names(&[P]), ["limit"]);
    }

    #[test]
    fn left_open_excludes_its_lower_end() {
        let Kind::Number { range, .. } = left_open(0.0, 1.0, "", None) else {
            unreachable!()
        };
        assert!(!range.contains(0.0) && range.contains(1.0) && range.contains(1e-9));
    }
}
