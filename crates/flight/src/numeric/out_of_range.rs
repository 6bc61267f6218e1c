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

impl OutOfRange {
    /// `value` if it is finite and strictly positive, else the refusal naming `field`.
    pub fn positive(field: &'static str, value: f64) -> Result<f64, OutOfRange> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(OutOfRange {
                field,
                value,
                allowed: "finite and > 0",
            })
        }
    }

    /// Ok if every one of the `named` values is finite, else the first that is not.
    pub fn all_finite<const N: usize>(named: [(&'static str, f64); N]) -> Result<(), OutOfRange> {
        match named.into_iter().find(|(_, value)| !value.is_finite()) {
            Some((field, value)) => Err(OutOfRange {
                field,
                value,
                allowed: "finite",
            }),
            None => Ok(()),
        }
    }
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

    #[test]
    fn positive_refuses_zero_negative_and_non_finite() {
        assert_eq!(OutOfRange::positive("k", 0.5), Ok(0.5));
        for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
            let e = OutOfRange::positive("k", bad).unwrap_err();
            assert_eq!((e.field, e.allowed), ("k", "finite and > 0"));
        }
    }

    #[test]
    fn the_first_value_that_is_not_finite_is_named() {
        assert_eq!(OutOfRange::all_finite([("a", 1.0), ("b", -2.5)]), Ok(()));
        let e = OutOfRange::all_finite([("a", 1.0), ("b", f64::INFINITY), ("c", f64::NAN)]);
        assert_eq!(
            e,
            Err(OutOfRange {
                field: "b",
                value: f64::INFINITY,
                allowed: "finite",
            })
        );
    }
}
