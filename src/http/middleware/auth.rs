//! Bearer API-key check for the write endpoints (sites, wind cases).
//!
//! No `Authorization: Bearer …` header is 401; a wrong key, or no key configured at all (writes
//! disabled), is 403. Keys are compared in constant time.

use crate::http::error::ApiError;
use crate::http::state::AppState;
use axum::extract::FromRequestParts;
use axum::http::header::AUTHORIZATION;
use axum::http::request::Parts;
use std::sync::Arc;

/// Proof that the request carried the configured API key; take it as a handler argument.
#[derive(Debug, Clone, Copy)]
pub struct WriteAccess;

impl FromRequestParts<Arc<AppState>> for WriteAccess {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &Arc<AppState>,
    ) -> Result<Self, Self::Rejection> {
        let token = parts
            .headers
            .get(AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "))
            .map(str::trim)
            .ok_or(ApiError::Unauthorized)?;
        let Some(key) = state.config.api_key.as_deref() else {
            return Err(ApiError::Forbidden(
                "writes are disabled: no api_key is configured".to_string(),
            ));
        };
        if constant_time_eq(token.as_bytes(), key.as_bytes()) {
            Ok(WriteAccess)
        } else {
            Err(ApiError::Forbidden("the API key is not valid".to_string()))
        }
    }
}

/// Byte equality whose running time does not depend on where the inputs differ.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::constant_time_eq;

    #[test]
    fn equality() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secrets"));
    }
}
