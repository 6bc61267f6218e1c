//! The start of every absolute URL the service prints (TileJSON, WMTS, OpenAPI `servers`):
//! the configured `public_url`; else, when the peer is a configured trusted proxy, its
//! `X-Forwarded-Proto` and `X-Forwarded-Host`; else `http://` and the local address the
//! connection arrived on (the listen address when unknown). The `Host` header is never used, so
//! a client cannot make the service print a host of its choosing.

use axum::http::request::Parts;
use axum::http::HeaderMap;

use super::server::Connection;
use crate::config::Config;

/// `scheme://host[:port][/path]` without a trailing `/`, for a request with these `parts`.
pub fn base_url(config: &Config, parts: &Parts) -> String {
    if let Some(url) = &config.public_url {
        return url.clone();
    }
    let connection = parts.extensions.get::<Connection>();
    let trusted = connection.is_some_and(|c| config.trusted_proxies.contains(&c.peer.ip()));
    if let Some(url) = trusted.then(|| forwarded(&parts.headers)).flatten() {
        return url;
    }
    let local = connection.and_then(|c| c.local).unwrap_or(config.bind);
    format!("http://{local}")
}

/// `X-Forwarded-Proto://X-Forwarded-Host` (the first value of each list), if the host is a
/// plain `host[:port]` and the scheme `http` or `https` (default `http`).
fn forwarded(headers: &HeaderMap) -> Option<String> {
    let first = |name: &str| {
        headers
            .get(name)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.split(',').next())
            .map(str::trim)
    };
    let host = first("x-forwarded-host").filter(|h| is_host(h))?;
    let scheme = match first("x-forwarded-proto") {
        None | Some("http") => "http",
        Some("https") => "https",
        Some(_) => return None,
    };
    Some(format!("{scheme}://{host}"))
}

/// A host name or IP literal with an optional port: letters, digits, `.-:[]` only.
fn is_host(h: &str) -> bool {
    !h.is_empty()
        && h.len() <= 255
        && h.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-.:[]".contains(&b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ConfigLayer;
    use axum::http::Request;

    fn parts(peer: &str, headers: &[(&str, &str)]) -> Parts {
        let mut req = Request::builder().uri("/v1/x");
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let (mut parts, ()) = req.body(()).unwrap().into_parts();
        parts.extensions.insert(Connection {
            peer: peer.parse().unwrap(),
            local: Some("10.0.0.5:8080".parse().unwrap()),
        });
        parts
    }

    fn config(public_url: Option<&str>, proxies: &[&str]) -> Config {
        ConfigLayer {
            public_url: public_url.map(String::from),
            trusted_proxies: Some(proxies.iter().map(|p| p.parse().unwrap()).collect()),
            ..ConfigLayer::default()
        }
        .resolve()
        .unwrap()
    }

    #[test]
    fn host_is_never_echoed() {
        let p = parts("203.0.113.9:5000", &[("host", "evil.example")]);
        assert_eq!(base_url(&config(None, &[]), &p), "http://10.0.0.5:8080");
    }

    #[test]
    fn forwarded_headers_only_from_a_trusted_proxy() {
        let fwd = [
            ("x-forwarded-proto", "https"),
            ("x-forwarded-host", "maps.example, inner"),
        ];
        let cfg = config(None, &["192.0.2.1"]);
        assert_eq!(
            base_url(&cfg, &parts("192.0.2.1:4000", &fwd)),
            "https://maps.example"
        );
        assert_eq!(
            base_url(&cfg, &parts("192.0.2.2:4000", &fwd)),
            "http://10.0.0.5:8080"
        );
        let bad = [("x-forwarded-host", "a/b@c")];
        assert_eq!(
            base_url(&cfg, &parts("192.0.2.1:4000", &bad)),
            "http://10.0.0.5:8080"
        );
    }

    #[test]
    fn public_url_wins_without_its_trailing_slash() {
        let cfg = config(Some("https://glide.example/reach/"), &["192.0.2.1"]);
        let p = parts("192.0.2.1:4000", &[("x-forwarded-host", "other.example")]);
        assert_eq!(base_url(&cfg, &p), "https://glide.example/reach");
    }
}
