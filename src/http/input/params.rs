//! Query-string validation: every parameter parsed, range-checked and named in the error.
//!
//! All problems of one request are reported at once: unparseable, missing or non-finite values
//! are 400, well-formed values outside their range are 422. Unknown parameter names are 400, so a
//! typo (`alt=` for `alt_m=`) is never silently ignored.

use crate::http::error::{ApiError, InvalidParam};
use std::ops::RangeInclusive;

/// A parsed query string being validated.
#[derive(Debug)]
pub struct QueryParams {
    pairs: Vec<(String, String)>,
    malformed: Vec<InvalidParam>,
    out_of_range: Vec<InvalidParam>,
}

impl QueryParams {
    /// Start validating the decoded `pairs` (axum's `Query<Vec<(String, String)>>`), rejecting
    /// names not in `allowed` and repeated names.
    pub fn new(pairs: Vec<(String, String)>, allowed: &[&str]) -> Self {
        let mut malformed = Vec::new();
        for (i, (name, _)) in pairs.iter().enumerate() {
            if !allowed.contains(&name.as_str()) {
                malformed.push(InvalidParam::new(
                    name.clone(),
                    format!("unknown parameter; allowed: {}", allowed.join(", ")),
                ));
            } else if pairs[..i].iter().any(|(n, _)| n == name) {
                malformed.push(InvalidParam::new(name.clone(), "given more than once"));
            }
        }
        QueryParams {
            pairs,
            malformed,
            out_of_range: Vec::new(),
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

    /// An optional finite number within `range`; records the failure and returns `None` otherwise.
    pub fn opt_f64(&mut self, name: &str, range: RangeInclusive<f64>) -> Option<f64> {
        let allowed = format!("a finite number in {} ..= {}", range.start(), range.end());
        let v = self.opt_number(name, &allowed)?;
        if range.contains(&v) {
            Some(v)
        } else {
            self.reject_range(name, format!("{v} is out of range; allowed {allowed}"));
            None
        }
    }

    /// A required finite number within `range`.
    pub fn req_f64(&mut self, name: &str, range: RangeInclusive<f64>) -> Option<f64> {
        let allowed = format!("a finite number in {} ..= {}", range.start(), range.end());
        if self.raw(name).is_none() {
            self.reject(name, format!("required: {allowed}"));
            return None;
        }
        self.opt_f64(name, range)
    }

    /// An optional integer within `range`.
    pub fn opt_usize(&mut self, name: &str, range: RangeInclusive<usize>) -> Option<usize> {
        let raw = self.raw(name)?.trim().to_owned();
        let allowed = format!("an integer in {} ..= {}", range.start(), range.end());
        match raw.parse::<usize>() {
            Ok(v) if range.contains(&v) => Some(v),
            Ok(v) => {
                self.reject_range(name, format!("{v} is out of range; allowed {allowed}"));
                None
            }
            Err(_) => {
                self.reject(name, format!("`{raw}` is not {allowed}"));
                None
            }
        }
    }

    /// An optional boolean (`true` / `false`).
    pub fn opt_bool(&mut self, name: &str) -> Option<bool> {
        match self.raw(name)?.trim() {
            "true" => Some(true),
            "false" => Some(false),
            other => {
                let msg = format!("`{other}` is not one of true, false");
                self.reject(name, msg);
                None
            }
        }
    }

    /// A comma-separated list of exactly `N` finite numbers (e.g. `bbox=W,S,E,N`), each checked
    /// against its own range.
    pub fn opt_f64_list<const N: usize>(
        &mut self,
        name: &str,
        ranges: [RangeInclusive<f64>; N],
        shape: &str,
    ) -> Option<[f64; N]> {
        let raw = self.raw(name)?.to_owned();
        let parts: Vec<&str> = raw.split(',').map(str::trim).collect();
        let nums: Vec<f64> = parts
            .iter()
            .filter_map(|p| p.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if parts.len() != N || nums.len() != N {
            self.reject(name, format!("`{raw}` is not {shape} ({N} finite numbers)"));
            return None;
        }
        let mut out = [0.0; N];
        for (i, (v, r)) in nums.iter().zip(ranges.iter()).enumerate() {
            if !r.contains(v) {
                self.reject_range(
                    name,
                    format!(
                        "component {} of {shape} = {v} is out of range {} ..= {}",
                        i + 1,
                        r.start(),
                        r.end()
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
    use super::*;

    fn names(e: &ApiError) -> Vec<String> {
        match e {
            ApiError::BadRequest(p) | ApiError::Unprocessable(p) => {
                p.iter().map(|p| p.name.clone()).collect()
            }
            _ => panic!("{e:?}"),
        }
    }

    fn parse(raw: &str, allowed: &[&str]) -> QueryParams {
        let pairs = raw
            .split('&')
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        QueryParams::new(pairs, allowed)
    }

    #[test]
    fn every_bad_parameter_is_reported_at_once() {
        let mut q = parse(
            "lat=NaN&lon=1e999&alt_m=abc&bogus=1",
            &["lat", "lon", "alt_m", "heading_deg"],
        );
        assert_eq!(q.req_f64("lat", -90.0..=90.0), None);
        assert_eq!(q.req_f64("lon", -180.0..=180.0), None);
        assert_eq!(q.req_f64("alt_m", -500.0..=15_000.0), None);
        assert_eq!(q.req_f64("heading_deg", 0.0..=360.0), None);
        let e = q.finish().unwrap_err();
        assert!(matches!(e, ApiError::BadRequest(_)));
        let mut n = names(&e);
        n.sort();
        assert_eq!(n, ["alt_m", "bogus", "heading_deg", "lat", "lon"]);
    }

    #[test]
    fn out_of_range_is_422_with_the_range() {
        let mut q = parse("lat=91", &["lat"]);
        assert_eq!(q.req_f64("lat", -90.0..=90.0), None);
        match q.finish().unwrap_err() {
            ApiError::Unprocessable(p) => {
                assert_eq!(p[0].name, "lat");
                assert!(p[0].reason.contains("-90 ..= 90"), "{}", p[0].reason);
            }
            e => panic!("{e:?}"),
        }
    }

    #[test]
    fn lists_and_repeats() {
        let mut q = parse("bbox=-2,52,-1,53&limit=5&limit=6", &["bbox", "limit"]);
        let b = q.opt_f64_list(
            "bbox",
            [-180.0..=180.0, -90.0..=90.0, -180.0..=180.0, -90.0..=90.0],
            "W,S,E,N",
        );
        assert_eq!(b, Some([-2.0, 52.0, -1.0, 53.0]));
        assert_eq!(names(&q.finish().unwrap_err()), ["limit"]);
        let mut q = parse("bbox=1,2,3", &["bbox"]);
        let b = q.opt_f64_list(
            "bbox",
            [-180.0..=180.0, -90.0..=90.0, -180.0..=180.0, -90.0..=90.0],
            "W,S,E,N",
        );
        assert_eq!(b, None);
        assert!(matches!(q.finish(), Err(ApiError::BadRequest(_))));
    }
}
