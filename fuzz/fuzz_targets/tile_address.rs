//! The tile address parser and the tile route: `{aircraft}/{wind_case}/{z}/{x}/{y}` after
//! `/v1/tiles/`. `parse_address` must accept exactly the canonical decimal addresses of real
//! tiles; the route must answer every address with a PNG (or TileJSON), a 304 or a problem,
//! never a 5xx.
#![no_main]

use axum::body::Body;
use axum::http::{Request, StatusCode};
use libfuzzer_sys::fuzz_target;
use reachmap::http::error::ApiError;
use reachmap::http::tiles::parse_address;
use reachmap::tiles::grid::xyz::MAX_ZOOM;
use reachmap_fuzz::{assert_problem, send};

const PNG_MAGIC: &[u8] = b"\x89PNG\r\n\x1a\n";

fuzz_target!(|data: &[u8]| {
    let Ok(path) = std::str::from_utf8(data) else {
        return;
    };
    let segs: Vec<&str> = path.split('/').collect();
    if let [.., z, x, y] = segs[..] {
        match parse_address(z, x, y) {
            Ok((id, size, layer)) => {
                assert!(
                    id.z <= MAX_ZOOM && u64::from(id.x) < 1 << id.z && u64::from(id.y) < 1 << id.z
                );
                assert!(size == 256 || size == 512);
                assert!(y.ends_with(&format!(".{}", layer.suffix())));
                assert_eq!(size == 512, y.contains("@2x"));
                for (seg, v) in [(z, u32::from(id.z)), (x, id.x)] {
                    assert!(
                        seg.bytes().all(|b| b.is_ascii_digit()),
                        "`{seg}` accepted as {v}"
                    );
                    assert_eq!(seg.trim_start_matches('0').parse::<u32>().unwrap_or(0), v);
                }
                let retina = if size == 512 { "@2x" } else { "" };
                let suffix = format!("{retina}.{}", layer.suffix());
                let row = y.strip_suffix(&suffix).expect("y keeps its suffix");
                assert_eq!(
                    row.trim_start_matches('0').parse::<u32>().unwrap_or(0),
                    id.y
                );
            }
            Err(ApiError::BadRequest(p)) => assert_eq!(p.len(), 1),
            Err(other) => panic!("a bad address must be a 400, got {other:?}"),
        }
    }
    let Ok(request) = Request::get(format!("/v1/tiles/{path}")).body(Body::empty()) else {
        return;
    };
    let (status, content_type, body) = send(request);
    match status {
        StatusCode::OK if content_type == "image/png" => {
            assert!(body.starts_with(PNG_MAGIC), "tile is not a PNG");
        }
        StatusCode::OK => {
            assert_eq!(content_type, "application/json", "{path}");
            let doc: serde_json::Value = serde_json::from_slice(&body).expect("TileJSON");
            assert!(doc["tiles"].is_array(), "{doc}");
        }
        StatusCode::NOT_MODIFIED => {}
        s if s.is_client_error() => {
            assert_problem(s, &content_type, &body);
        }
        s => panic!(
            "tile route answered {s}: {}",
            String::from_utf8_lossy(&body)
        ),
    }
});
