//! `JsonBody<T>`: axum's `Json` extractor with its rejections turned into problem+json
//! (400 bad syntax, 413 too large, 415 wrong media type, 422 wrong shape naming the field).

use crate::http::error::ApiError;
use axum::extract::{FromRequest, Request};
use axum::Json;

/// A JSON request body; a rejected body becomes an [`ApiError::Body`] with the parser's message.
#[derive(Debug)]
pub struct JsonBody<T>(pub T);

impl<T, S> FromRequest<S> for JsonBody<T>
where
    Json<T>: FromRequest<S, Rejection = axum::extract::rejection::JsonRejection>,
    S: Send + Sync,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        match Json::<T>::from_request(req, state).await {
            Ok(Json(v)) => Ok(JsonBody(v)),
            Err(r) => Err(ApiError::Body(r.status(), r.body_text())),
        }
    }
}
