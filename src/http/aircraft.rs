//! `GET /v1/aircraft` and `GET /v1/aircraft/{id}`: the aircraft profiles loaded from
//! `<data_dir>/aircraft/*.toml`, with the numbers a client needs to plan (best glide, limits,
//! bank, roll rate) and the citations.

use super::error::ApiError;
use super::state::AppState;
use crate::aircraft::Aircraft;
use axum::extract::{Path, State};
use axum::routing::get;
use axum::{Json, Router};
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Arc;
use utoipa::ToSchema;

/// An aircraft profile summary.
#[derive(Debug, Serialize, ToSchema)]
pub struct AircraftInfo {
    /// Profile id (`aircraft=` in reach and footprint queries).
    pub id: String,
    /// Name.
    pub name: String,
    /// Where the numbers come from.
    pub source: String,
    /// Best-glide speed V_io, EAS, m/s (method §3).
    pub best_glide_eas_mps: f64,
    /// Sink at best glide, EAS, m/s.
    pub best_glide_sink_eas_mps: f64,
    /// Best glide ratio L/D.
    pub glide_ratio: f64,
    /// 1-g stall speed, EAS, m/s.
    pub stall_eas_mps: f64,
    /// Never-exceed speed, EAS, m/s.
    pub never_exceed_eas_mps: f64,
    /// Default turn bank, degrees.
    pub default_bank_deg: f64,
    /// Steepest bank allowed, degrees.
    pub max_bank_deg: f64,
    /// Roll rate, deg/s (absent = instant bank).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub roll_rate_deg_s: Option<f64>,
    /// One citation per number.
    pub citations: BTreeMap<String, String>,
}

impl From<&Aircraft> for AircraftInfo {
    fn from(a: &Aircraft) -> Self {
        let best = a.polar.best_glide();
        let limits = a.polar.limits();
        AircraftInfo {
            id: a.id.clone(),
            name: a.name.clone(),
            source: a.source.clone(),
            best_glide_eas_mps: best.v_eas_mps,
            best_glide_sink_eas_mps: best.sink_eas_mps,
            glide_ratio: best.glide_ratio,
            stall_eas_mps: limits.stall_eas_mps,
            never_exceed_eas_mps: limits.never_exceed_eas_mps,
            default_bank_deg: a.default_bank_rad.to_degrees(),
            max_bank_deg: a.max_bank_rad.to_degrees(),
            roll_rate_deg_s: a.roll_rate_rad_s.map(f64::to_degrees),
            citations: a.citations.clone(),
        }
    }
}

/// The list of profiles.
#[derive(Debug, Serialize, ToSchema)]
pub struct AircraftList {
    /// Every loaded profile, by id.
    pub aircraft: Vec<AircraftInfo>,
}

/// List the aircraft profiles.
#[utoipa::path(get, path = "/v1/aircraft", tag = "aircraft", operation_id = "listAircraft",
    responses((status = 200, body = AircraftList)))]
pub async fn list(State(state): State<Arc<AppState>>) -> Json<AircraftList> {
    Json(AircraftList {
        aircraft: state
            .all_aircraft()
            .values()
            .map(|a| AircraftInfo::from(a.as_ref()))
            .collect(),
    })
}

/// One aircraft profile.
#[utoipa::path(get, path = "/v1/aircraft/{id}", tag = "aircraft", operation_id = "getAircraft",
    params(("id" = String, Path, description = "profile id")),
    responses((status = 200, body = AircraftInfo),
              super::error::NotFoundRefusal))]
pub async fn show(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<AircraftInfo>, ApiError> {
    state
        .aircraft(&id)
        .map(|a| Json(AircraftInfo::from(a.as_ref())))
        .ok_or_else(|| {
            ApiError::NotFound(format!(
                "no aircraft `{id}`; available: {}",
                state.aircraft_ids().join(", ")
            ))
        })
}

/// The aircraft routes.
pub fn router() -> Router<Arc<AppState>> {
    Router::new()
        .route("/v1/aircraft", get(list))
        .route("/v1/aircraft/{id}", get(show))
}
