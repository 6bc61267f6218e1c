//! Query-string validation: every parameter parsed, range-checked and named in the error.
//!
//! All problems of one request are reported at once: unparseable, missing or non-finite values
//! are 400, well-formed values outside their range are 422. Unknown parameter names are 400, so a
//! typo (`alt=` for `alt_m=`) is never silently ignored.

use super::spec::{query_names, Kind, Param};
use crate::http::error::{ApiError, InvalidParam, MAX_LISTED_PARAMS};
use crate::situation::Notation;

/// The unit of a list parameter, for its "required" message.
fn kind_unit(kind: &Kind) -> &'static str {
    match kind {
        Kind::List { unit, .. } | Kind::Number { unit, .. } => unit,
        _ => "",
    }
}

/// A parsed query string being validated.
#[derive(Debug)]
pub struct QueryParams {
    pairs: Vec<(String, String)>,
    malformed: Vec<InvalidParam>,
    out_of_range: Vec<InvalidParam>,
    /// The route's parameter specs the typed readers look names up in ([`Self::of`]).
    specs: Vec<&'static Param>,
}

impl QueryParams {
    /// [`QueryParams::new`] allowing the query parameters of `groups` (a route's parameter
    /// lists, e.g. its own and [`super::flight_query::FLIGHT_PARAMS`]), whose specs the typed
    /// readers ([`Self::number`] and friends) check the values against.
    pub fn of(pairs: Vec<(String, String)>, groups: &[&'static [Param]]) -> Self {
        let mut q = Self::new(pairs, &query_names(groups));
        q.specs = groups.iter().flat_map(|g| g.iter()).collect();
        q
    }

    /// Start validating the decoded `pairs` (axum's `Query<Vec<(String, String)>>`), rejecting
    /// names not in `allowed` and repeated names.
    pub fn new(pairs: Vec<(String, String)>, allowed: &[&str]) -> Self {
        let mut malformed = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for (name, _) in &pairs {
            if !allowed.contains(&name.as_str()) {
                // The allowed list once per listed parameter: a problem lists only the first.
                let reason = if malformed.len() < MAX_LISTED_PARAMS {
                    format!("unknown parameter; allowed: {}", allowed.join(", "))
                } else {
                    "unknown parameter".to_string()
                };
                malformed.push(InvalidParam::new(name.clone(), reason));
            } else if !seen.insert(name.as_str()) {
                malformed.push(InvalidParam::new(name.clone(), "given more than once"));
            }
        }
        QueryParams {
            pairs,
            malformed,
            out_of_range: Vec::new(),
            specs: Vec::new(),
        }
    }

    /// The raw value of `name`, if present.
    pub fn raw(&self, name: &str) -> Option<&str> {
        self.pairs
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// Record a malformed value (400).
    pub fn reject(&mut self, name: &str, reason: impl Into<String>) {
        self.malformed.push(InvalidParam::new(name, reason));
    }

    /// Record a well-formed but unacceptable value (422).
    pub fn reject_range(&mut self, name: &str, reason: impl Into<String>) {
        self.out_of_range.push(InvalidParam::new(name, reason));
    }

    /// An optional finite number (any value; the range is checked elsewhere); records the
    /// failure as "`raw` is not {what}" and returns `None` otherwise.
    pub fn opt_number(&mut self, name: &str, what: &str) -> Option<f64> {
        let raw = self.raw(name)?.trim().to_owned();
        match raw.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(v),
            _ => {
                self.reject(name, format!("`{raw}` is not {what}"));
                None
            }
        }
    }

    /// A required finite number (see [`Self::opt_number`]); missing is "required: {what}".
    pub fn req_number(&mut self, name: &str, what: &str) -> Option<f64> {
        if self.raw(name).is_none() {
            self.reject(name, format!("required: {what}"));
            return None;
        }
        self.opt_number(name, what)
    }

    /// The spec of the route's parameter `name`; a name the route does not declare is recorded
    /// and gives `None`.
    fn spec(&mut self, name: &str) -> Option<&'static Param> {
        let found = self.specs.iter().copied().find(|p| p.name == name);
        if found.is_none() {
            self.reject(name, "not a parameter of this route");
        }
        found
    }

    /// The number `name` (a [`Kind::Number`]): the value given if it is finite and inside the
    /// spec's range, else the spec's default when absent; a missing required, malformed or
    /// out-of-range value is recorded and gives `None`.
    pub fn number(&mut self, name: &str) -> Option<f64> {
        let p = self.spec(name)?;
        let Kind::Number { range, default, .. } = &p.kind else {
            self.reject(p.name, "not a number parameter");
            return None;
        };
        let allowed = format!("a finite number in {}", range.show(Notation::Rust));
        if self.raw(p.name).is_none() {
            if p.required {
                self.reject(p.name, format!("required: {allowed}"));
            }
            return *default;
        }
        let v = self.opt_number(p.name, &allowed)?;
        if range.contains(v) {
            Some(v)
        } else {
            self.reject_range(p.name, format!("{v} is out of range; allowed {allowed}"));
            None
        }
    }

    /// The integer `name` (a [`Kind::Integer`]), or its default when absent (see
    /// [`Self::number`]).
    pub fn integer(&mut self, name: &str) -> Option<u64> {
        let p = self.spec(name)?;
        let Kind::Integer { min, max, default } = p.kind else {
            self.reject(p.name, "not an integer parameter");
            return None;
        };
        let allowed = format!("an integer in {min} ..= {max}");
        let Some(raw) = self.raw(p.name).map(|r| r.trim().to_owned()) else {
            if p.required {
                self.reject(p.name, format!("required: {allowed}"));
            }
            return default;
        };
        match raw.parse::<u64>() {
            Ok(v) if (min..=max).contains(&v) => Some(v),
            Ok(v) => {
                self.reject_range(p.name, format!("{v} is out of range; allowed {allowed}"));
                None
            }
            Err(_) => {
                self.reject(p.name, format!("`{raw}` is not {allowed}"));
                None
            }
        }
    }

    /// The boolean `name` (`true` / `false`, a [`Kind::Boolean`]), its default when absent or
    /// malformed (recorded).
    pub fn boolean(&mut self, name: &str) -> bool {
        let Some(p) = self.spec(name) else {
            return false;
        };
        let default = matches!(p.kind, Kind::Boolean { default: true });
        match self.raw(p.name).map(str::trim) {
            None => default,
            Some("true") => true,
            Some("false") => false,
            Some(other) => {
                let msg = format!("`{other}` is not one of true, false");
                self.reject(p.name, msg);
                default
            }
        }
    }

    /// The word `name` (a [`Kind::OneOf`]) if it is one of the spec's words, else its default
    /// when absent; anything else is recorded and gives `None`.
    pub fn one_of(&mut self, name: &str) -> Option<&'static str> {
        let p = self.spec(name)?;
        let Kind::OneOf { values, default } = p.kind else {
            self.reject(p.name, "not a word parameter");
            return None;
        };
        let Some(raw) = self.raw(p.name) else {
            if p.required {
                self.reject(p.name, format!("required: one of {}", values.join(", ")));
            }
            return default;
        };
        let found = values.iter().copied().find(|v| *v == raw);
        if found.is_none() {
            let msg = format!("`{raw}` is not one of {}", values.join(", "));
            self.reject(p.name, msg);
        }
        found
    }

    /// The text `name` (a [`Kind::Text`]) as given, else its default.
    pub fn text(&mut self, name: &str) -> Option<String> {
        let p = self.spec(name)?;
        let default = match p.kind {
            Kind::Text { default } => default,
            _ => None,
        };
        match self.raw(p.name) {
            Some(v) => Some(v.to_owned()),
            None => {
                if p.required {
                    self.reject(p.name, format!("required: {}", p.description));
                }
                default.map(str::to_owned)
            }
        }
    }

    /// The comma-separated list `name` (a [`Kind::List`] of exactly `N` parts, e.g.
    /// `bbox=W,S,E,N`), each part checked against its own range; `None` when absent.
    pub fn list<const N: usize>(&mut self, name: &str) -> Option<[f64; N]> {
        let p = self.spec(name)?;
        let Kind::List { parts: specs, .. } = p.kind else {
            self.reject(p.name, "not a list parameter");
            return None;
        };
        let shape: Vec<&str> = specs.iter().map(|(n, _)| *n).collect();
        let shape = shape.join(",");
        let Some(raw) = self.raw(p.name).map(str::to_owned) else {
            if p.required {
                self.reject(
                    p.name,
                    format!("required: {shape} in {}", kind_unit(&p.kind)),
                );
            }
            return None;
        };
        let parts: Vec<&str> = raw.split(',').map(str::trim).collect();
        let nums: Vec<f64> = parts
            .iter()
            .filter_map(|p| p.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if specs.len() != N || parts.len() != N || nums.len() != N {
            self.reject(
                p.name,
                format!("`{raw}` is not {shape} ({N} finite numbers)"),
            );
            return None;
        }
        let mut out = [0.0; N];
        for (i, (v, (_, r))) in nums.iter().zip(specs.iter()).enumerate() {
            if !r.contains(*v) {
                self.reject_range(
                    p.name,
                    format!(
                        "component {} of {shape} = {v} is out of range {}",
                        i + 1,
                        r.show(Notation::Rust)
                    ),
                );
                return None;
            }
            out[i] = *v;
        }
        Some(out)
    }

    /// Ok if nothing was rejected; otherwise the 400 (if anything was malformed) or 422 listing
    /// every rejected parameter.
    pub fn finish(self) -> Result<(), ApiError> {
        if !self.malformed.is_empty() {
            let mut all = self.malformed;
            all.extend(self.out_of_range);
            Err(ApiError::BadRequest(all))
        } else if !self.out_of_range.is_empty() {
            Err(ApiError::Unprocessable(self.out_of_range))
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::spec::{closed, left_open, BBOX_PARTS};
    use super::*;

    fn names(e: &ApiError) -> Vec<String> {
        match e {
            ApiError::BadRequest(p) | ApiError::Unprocessable(p) => {
                p.iter().map(|p| p.name.clone()).collect()
            }
            _ => panic!("{e:?}"),
        }
    }

    /// The specs of the tests' route.
    const SPECS: &[Param] = &[
        Param::required("lat", closed(-90.0, 90.0, "degrees", None), "latitude"),
        Param::required("lon", closed(-180.0, 180.0, "degrees", None), "longitude"),
        Param::required("alt_m", closed(-500.0, 15_000.0, "m", None), "altitude"),
        Param::required("heading_deg", closed(0.0, 360.0, "deg", None), "heading"),
        Param::query(
            "bbox",
            Kind::List {
                parts: BBOX_PARTS,
                unit: "degrees",
            },
            "box",
        ),
        Param::query(
            "limit",
            Kind::Integer {
                min: 1,
                max: 100,
                default: Some(10),
            },
            "page size",
        ),
        Param::query("f", left_open(0.0, 1.0, "", Some(1.0)), "factor"),
    ];

    fn parse(raw: &str) -> QueryParams {
        let pairs = raw
            .split('&')
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        QueryParams::of(pairs, &[SPECS])
    }

    #[test]
    fn every_bad_parameter_is_reported_at_once() {
        let mut q = parse("lat=NaN&lon=1e999&alt_m=abc&bogus=1");
        assert_eq!(q.number("lat"), None);
        assert_eq!(q.number("lon"), None);
        assert_eq!(q.number("alt_m"), None);
        assert_eq!(q.number("heading_deg"), None);
        let e = q.finish().unwrap_err();
        assert!(matches!(e, ApiError::BadRequest(_)));
        let mut n = names(&e);
        n.sort();
        assert_eq!(n, ["alt_m", "bogus", "heading_deg", "lat", "lon"]);
    }

    #[test]
    fn out_of_range_is_422_with_the_range() {
        let mut q = parse("lat=91");
        assert_eq!(q.number("lat"), None);
        match q.finish().unwrap_err() {
            ApiError::Unprocessable(p) => {
                assert_eq!(p[0].name, "lat");
                assert!(p[0].reason.contains("-90 ..= 90"), "{}", p[0].reason);
            }
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn defaults_apply_only_when_absent() {
        let mut q = parse("");
        assert_eq!(q.integer("limit"), Some(10));
        assert!(q.finish().is_ok());
        let mut q = parse("limit=0");
        assert_eq!(q.integer("limit"), None);
        assert!(matches!(q.finish(), Err(ApiError::Unprocessable(_))));
        let mut q = parse("f=0");
        assert_eq!(q.number("f"), None);
        assert!(matches!(q.finish(), Err(ApiError::Unprocessable(_))));
    }

    #[test]
    fn lists_and_repeats() {
        let mut q = parse("bbox=-2,52,-1,53&limit=5&limit=6");
        assert_eq!(q.list("bbox"), Some([-2.0, 52.0, -1.0, 53.0]));
        assert_eq!(names(&q.finish().unwrap_err()), ["limit"]);
        let mut q = parse("bbox=1,2,3");
        assert_eq!(q.list::<4>("bbox"), None);
        assert!(matches!(q.finish(), Err(ApiError::BadRequest(_))));
        let mut q = parse("bbox=1,95,3,4");
        assert_eq!(q.list::<4>("bbox"), None);
        match q.finish().unwrap_err() {
            ApiError::Unprocessable(p) => assert_eq!(
                p[0].reason,
                "component 2 of W,S,E,N = 95 is out of range -90 ..= 90"
            ),
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn a_name_the_route_does_not_declare_is_refused() {
        let mut q = parse("");
        assert_eq!(q.number("alt_ft"), None);
        match q.finish().unwrap_err() {
            ApiError::BadRequest(p) => assert_eq!(p[0].reason, "not a parameter of this route"),
            e => panic!("{e:?}"),
        }
    }
}
