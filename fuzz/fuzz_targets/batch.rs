//! The `/v1/reach/batch` body: any bytes posted as JSON. A refused body is a problem (400, 413,
//! 415 or 422); an accepted one answers every query in order, each item a consistent reach answer
//! or a 400/422 problem of its own — never a 5xx.
#![no_main]

use axum::body::Body;
use axum::http::{Request, StatusCode};
use libfuzzer_sys::fuzz_target;
use reachmap_fuzz::{assert_problem, assert_reach_response, send};
use serde_json::Value;

fuzz_target!(|data: &[u8]| {
    let request = Request::post("/v1/reach/batch")
        .header("content-type", "application/json")
        .body(Body::from(data.to_vec()))
        .expect("request");
    let (status, content_type, body) = send(request);
    match status {
        StatusCode::OK => {
            let sent: Value = serde_json::from_slice(data).expect("accepted body is JSON");
            let n = sent["queries"]
                .as_array()
                .expect("accepted body has queries")
                .len();
            let answer: Value = serde_json::from_slice(&body).expect("answer is JSON");
            let results = answer["results"].as_array().expect("results");
            assert_eq!(results.len(), n, "one result per query");
            for item in results {
                match item["status"].as_u64() {
                    Some(200) => assert_reach_response(&item["result"]),
                    Some(s @ (400 | 422)) => {
                        assert_eq!(item["problem"]["status"], s, "{item}");
                        assert!(item["problem"]["title"].is_string(), "{item}");
                    }
                    other => panic!("batch item status {other:?}: {item}"),
                }
            }
        }
        StatusCode::BAD_REQUEST
        | StatusCode::PAYLOAD_TOO_LARGE
        | StatusCode::UNSUPPORTED_MEDIA_TYPE
        | StatusCode::UNPROCESSABLE_ENTITY => {
            assert_problem(status, &content_type, &body);
        }
        s => panic!("batch answered {s}: {}", String::from_utf8_lossy(&body)),
    }
});
