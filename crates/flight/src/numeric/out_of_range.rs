//! The error every flight-core input check shares: which field, its value and what is allowed.

/// A scalar input outside its allowed range (NaN and ±∞ included): names the field, its value
/// and the allowed range in words, so a caller can report it as it stands.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range: must be {allowed}")]
pub struct OutOfRange {
    /// The offending field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

#[cfg(test)]
mod tests {
    use super::OutOfRange;
    use crate::manoeuvre::turn::TurnError;

    #[test]
    fn message_names_field_value_and_range_through_every_wrapper() {
        let e = OutOfRange {
            field: "bank_rad",
            value: 2.0,
            allowed: "in (0, π/2)",
        };
        let want = "bank_rad = 2 is out of range: must be in (0, π/2)";
        assert_eq!(e.to_string(), want);
        assert_eq!(TurnError::from(e).to_string(), want);
    }
}
