//! The query-string parser and the flight situation built from it: a raw query string, decoded
//! as axum's `Query` decodes it, read through `QueryParams` and `FlightQuery::parse`. A refusal
//! must be a 400/422 naming each parameter at fault; an acceptance must be a complete, finite,
//! in-range situation. The same pairs, re-encoded, then go to `GET /v1/reach`, which must answer
//! with a consistent reach answer or a problem, never a 5xx.
#![no_main]

use axum::body::Body;
use axum::http::{Request, StatusCode};
use libfuzzer_sys::fuzz_target;
use reachmap::http::error::ApiError;
use reachmap::http::input::flight_query::{FlightQuery, FLIGHT_PARAMS};
use reachmap::http::input::params::QueryParams;
use reachmap::http::input::spec::query_names;
use reachmap::situation::{MAX_ALT_M, MAX_DELAY_S, MAX_ROLL_RATE_DEG_S, MIN_ALT_M};
use reachmap_fuzz::{assert_problem, assert_reach_response, send, state};

fuzz_target!(|data: &[u8]| {
    let pairs: Vec<(String, String)> = form_urlencoded::parse(data).into_owned().collect();
    let allowed = query_names(&[FLIGHT_PARAMS]);
    let mut q = QueryParams::new(pairs.clone(), &allowed);
    let s = state();
    let flight = FlightQuery::parse(&mut q, s.all_aircraft(), &s.wind_cases());
    match q.finish() {
        Ok(()) => {
            let f = flight.expect("accepted without a situation");
            let e = &f.echo;
            assert!((-90.0..=90.0).contains(&e.lat) && (-180.0..=180.0).contains(&e.lon));
            assert!((MIN_ALT_M..=MAX_ALT_M).contains(&e.alt_m), "{e:?}");
            assert!((0.0..=360.0).contains(&e.heading_deg), "{e:?}");
            assert!(e.bank_deg > 0.0 && e.bank_deg <= 90.0, "{e:?}");
            assert!((0.0..=MAX_DELAY_S).contains(&e.delay_s), "{e:?}");
            if let Some(r) = e.roll_rate_deg_s {
                assert!(r > 0.0 && r <= MAX_ROLL_RATE_DEG_S, "{e:?}");
            }
            assert!(
                e.start_eas_mps.is_finite() && e.start_eas_mps > 0.0,
                "{e:?}"
            );
            assert!(
                f.situation.max_wind_mps.is_finite() && f.situation.max_wind_mps >= 0.0,
                "{e:?}"
            );
            assert!(
                (0.0..std::f64::consts::TAU).contains(&f.situation.start.heading_rad),
                "{e:?}"
            );
            assert_eq!(f.situation.start.alt_m, e.alt_m);
            assert_eq!(f.situation.aircraft.id, e.aircraft);
            for h in [0.0, 100.0, e.alt_m - MIN_ALT_M] {
                let b = f.range.range_m(h);
                assert!(
                    b.is_finite() && b >= 0.0,
                    "range bound {b} for {h} m: {e:?}"
                );
            }
            assert!(f.range.range_m(1000.0) >= f.range.range_m(100.0), "{e:?}");
        }
        Err(err) => {
            let (status, listed) = match &err {
                ApiError::BadRequest(p) => (400, p),
                ApiError::Unprocessable(p) => (422, p),
                other => panic!("a query refusal must be 400 or 422, got {other:?}"),
            };
            assert!(!listed.is_empty(), "refused without naming a parameter");
            for p in listed {
                assert!(!p.reason.is_empty(), "{p:?}");
                assert!(
                    pairs.iter().any(|(n, _)| *n == p.name) || allowed.contains(&p.name.as_str()),
                    "names a parameter that was neither given nor allowed: {p:?}"
                );
            }
            let problem = err.to_problem();
            assert_eq!(problem.status, status);
            serde_json::to_vec(&problem).expect("problem serialises");
        }
    }
    let query = form_urlencoded::Serializer::new(String::new())
        .extend_pairs(&pairs)
        .finish();
    let request = Request::get(format!("/v1/reach?{query}"))
        .body(Body::empty())
        .expect("an encoded query is a valid URI");
    let (status, content_type, body) = send(request);
    match status {
        StatusCode::OK => {
            let r: serde_json::Value = serde_json::from_slice(&body).expect("answer is JSON");
            assert_reach_response(&r);
        }
        StatusCode::BAD_REQUEST | StatusCode::UNPROCESSABLE_ENTITY => {
            assert_problem(status, &content_type, &body);
        }
        s => panic!(
            "/v1/reach?{query} answered {s}: {}",
            String::from_utf8_lossy(&body)
        ),
    }
});
