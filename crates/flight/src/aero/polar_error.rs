//! The error of a bad polar or speed-limit input, shared by every polar form.

use crate::numeric::out_of_range::OutOfRange;
use thiserror::Error;

/// A bad polar or speed-limit input: names the field and the allowed range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolarError {
    /// A scalar input outside its allowed range (NaN and ±∞ included).
    #[error(transparent)]
    OutOfRange(#[from] OutOfRange),
}
