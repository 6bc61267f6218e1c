//! The unit-aware names of the situation's query parameters, shared by the reach routes' flight
//! query and the map routes' airspeeds: which parameter a field was given as (SI, or feet and
//! knots), and one value read from either.

use super::params::QueryParams;
use crate::situation::{self, Field};

/// The query parameter of a situation field: the SI one, or (`other_unit`) the one in feet or
/// knots the caller gave instead.
pub fn param(field: Field, other_unit: bool) -> &'static str {
    match (field, other_unit) {
        (Field::Lat, _) => "lat",
        (Field::Lon, _) => "lon",
        (Field::Alt, false) => "alt_m",
        (Field::Alt, true) => "alt_ft",
        (Field::Heading, _) => "heading_deg",
        (Field::Delay, _) => "delay_s",
        (Field::Bank, _) => "bank_deg",
        (Field::RollRate, _) => "roll_rate_deg_s",
        (Field::Wind, _) => "wind",
        (Field::WindProfile, false) => "wind_case",
        (Field::WindProfile, true) => "wind_profile",
        (Field::Eas, false) => "eas_mps",
        (Field::Eas, true) => "eas_kt",
        (Field::GlideEas, false) => "glide_eas_mps",
        (Field::GlideEas, true) => "glide_eas_kt",
        (Field::TurnEas, false) => "turn_eas_mps",
        (Field::TurnEas, true) => "turn_eas_kt",
    }
}

/// Whether `field` was given in its other unit (feet, knots) or, for the wind, as a profile:
/// which parameter [`param`] names for it.
pub fn in_other_unit(field: Field, q: &QueryParams) -> bool {
    let other = match field {
        Field::Alt => "alt_ft",
        Field::Eas => "eas_kt",
        Field::GlideEas => "glide_eas_kt",
        Field::TurnEas => "turn_eas_kt",
        Field::WindProfile => "wind_profile",
        _ => return false,
    };
    q.raw(other).is_some()
}

/// The SI value of a quantity given as `si` or `other` (see [`situation::one_unit`]), both
/// names rejected (400) when both are given.
pub fn one_unit(
    q: &mut QueryParams,
    si: &'static str,
    other: &'static str,
    per: f64,
) -> Option<f64> {
    let what = "a finite number";
    let (a, b) = (q.opt_number(si, what), q.opt_number(other, what));
    match situation::one_unit((si, a), (other, b), per) {
        Ok(v) => v,
        Err(e) => {
            q.reject(si, e.to_string());
            q.reject(other, e.to_string());
            None
        }
    }
}
