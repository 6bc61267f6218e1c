//! Bearer API-key check for the write endpoints (sites, wind cases).
//!
//! No `Authorization: Bearer …` header (the scheme in any letter case, RFC 9110 §11.1) is 401 with
//! `WWW-Authenticate: Bearer` (RFC 6750 §3); a wrong key, or no key configured at all (writes
//! disabled), is 403. The key is compared through SHA-256 digests in constant time, so the timing
//! tells neither where a guess first differs nor how long the key is.

use crate::http::error::ApiError;
use crate::http::state::AppState;
use axum::extract::FromRequestParts;
use axum::http::header::{AUTHORIZATION, WWW_AUTHENTICATE};
use axum::http::request::Parts;
use axum::response::{IntoResponse, Response};
use sha2::{Digest, Sha256};
use std::sync::Arc;

/// Proof that the request carried the configured API key; take it as a handler argument.
#[derive(Debug, Clone, Copy)]
pub struct WriteAccess;

/// The challenge sent with every 401.
pub const CHALLENGE: &str = "Bearer realm=\"reachmap\"";

impl FromRequestParts<Arc<AppState>> for WriteAccess {
    type Rejection = Response;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, Self::Rejection> {
        let Some(token) = parts
            .headers
            .get(AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(bearer_token)
        else {
            return Err(([(WWW_AUTHENTICATE, CHALLENGE)], ApiError::Unauthorized).into_response());
        };
        let Some(key) = state.config.api_key.as_deref() else {
            return Err(ApiError::Forbidden(
                "writes are disabled: no api_key is configured".to_string(),
            )
            .into_response());
        };
        if same_key(token, key) {
            Ok(WriteAccess)
        } else {
            Err(ApiError::Forbidden("the API key is not valid".to_string()).into_response())
        }
    }
}

/// The token of an `Authorization` value with the `Bearer` scheme (any case), if non-empty.
fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim().split_once([' ', '\t'])?;
    let token = token.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

/// Whether `token` is `key`: their SHA-256 digests (fixed length, whatever the inputs') compared
/// with every byte visited, so the time taken depends on neither input.
fn same_key(token: &str, key: &str) -> bool {
    let (a, b) = (Sha256::digest(token), Sha256::digest(key));
    let diff = a
        .iter()
        .zip(b.iter())
        .fold(0u8, |acc, (x, y)| acc | (x ^ y));
    std::hint::black_box(diff) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_compare_by_digest() {
        assert!(same_key("secret", "secret"));
        assert!(!same_key("secret", "secreT"));
        assert!(!same_key("secret", "secrets"));
        assert!(!same_key("", "secret"));
    }

    #[test]
    fn sha256_of_abc_is_the_fips_180_2_example() {
        // FIPS 180-2, appendix B.1.
        let hex: String = Sha256::digest("abc")
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(
            hex,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn the_scheme_is_case_insensitive() {
        assert_eq!(bearer_token("Bearer abc"), Some("abc"));
        assert_eq!(bearer_token("bearer abc"), Some("abc"));
        assert_eq!(bearer_token("BEARER  abc "), Some("abc"));
        assert_eq!(bearer_token("Basic abc"), None);
        assert_eq!(bearer_token("Bearer "), None);
        assert_eq!(bearer_token("Bearerabc"), None);
    }
}
