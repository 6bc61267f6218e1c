//! The colour ramp of the reachable-height tiles: required altitude AMSL → RGBA.
//!
//! Low required altitude (a site is easy to reach) is green, then yellow, orange, red, and
//! magenta toward the altitude cap; a pixel is fully transparent where nothing is reachable at or
//! below the cap. Colours are interpolated linearly in sRGB between the stops. The ramp is
//! drawn with its altitudes by [`crate::tiles::encode::legend`].

/// One ramp stop: at `alt_m` the colour is `rgba`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Required altitude AMSL, metres.
    pub alt_m: f64,
    /// Colour at this altitude (straight, not premultiplied, alpha).
    pub rgba: [u8; 4],
}

/// Why a ramp is rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RampError {
    /// Fewer than two stops.
    #[error("colour ramp needs at least 2 stops, got {0}")]
    TooFewStops(usize),
    /// Stop altitudes must be finite and strictly increasing.
    #[error(
        "colour ramp stop {index} alt_m = {alt_m}: must be finite and above the previous stop"
    )]
    NotIncreasing {
        /// Index of the offending stop.
        index: usize,
        /// Its altitude.
        alt_m: f64,
    },
    /// The cap must be finite and above the first stop.
    #[error("altitude cap {0} m invalid: must be finite and above the first stop")]
    Cap(f64),
}

/// A piecewise-linear colour ramp with an altitude cap.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourRamp {
    stops: Vec<Stop>,
    cap_alt_m: f64,
}

/// Overlay opacity of the default ramp (lets the base map show through).
const ALPHA: u8 = 190;

impl ColourRamp {
    /// A ramp from stops (altitudes strictly increasing) and the altitude cap above which pixels
    /// are transparent.
    pub fn new(stops: Vec<Stop>, cap_alt_m: f64) -> Result<Self, RampError> {
        if stops.len() < 2 {
            return Err(RampError::TooFewStops(stops.len()));
        }
        for (index, w) in stops.windows(2).enumerate() {
            if !(w[1].alt_m.is_finite() && w[1].alt_m > w[0].alt_m) {
                return Err(RampError::NotIncreasing {
                    index: index + 1,
                    alt_m: w[1].alt_m,
                });
            }
        }
        if !stops[0].alt_m.is_finite() {
            return Err(RampError::NotIncreasing {
                index: 0,
                alt_m: stops[0].alt_m,
            });
        }
        if !(cap_alt_m.is_finite() && cap_alt_m > stops[0].alt_m) {
            return Err(RampError::Cap(cap_alt_m));
        }
        Ok(ColourRamp { stops, cap_alt_m })
    }

    /// The documented default ramp, 0 m → 3000 m AMSL (cap 3000 m): green 0, yellow-green 500,
    /// yellow 1000, orange 1500, red 2000, magenta 3000.
    pub fn default_ramp() -> Self {
        let s = |alt_m, r, g, b| Stop {
            alt_m,
            rgba: [r, g, b, ALPHA],
        };
        ColourRamp {
            stops: vec![
                s(0.0, 26, 152, 80),
                s(500.0, 145, 207, 96),
                s(1000.0, 254, 224, 80),
                s(1500.0, 252, 141, 60),
                s(2000.0, 215, 48, 39),
                s(3000.0, 170, 20, 160),
            ],
            cap_alt_m: 3000.0,
        }
    }

    /// The stops, lowest first.
    pub fn stops(&self) -> &[Stop] {
        &self.stops
    }

    /// The altitude cap, metres AMSL.
    pub fn cap_alt_m(&self) -> f64 {
        self.cap_alt_m
    }

    /// The colour for a required altitude; `None` (nothing reachable) or anything above the cap is
    /// transparent `[0, 0, 0, 0]`. Below the first stop the first colour is used, between the
    /// last stop and the cap the last colour.
    pub fn colour(&self, required_alt_m: Option<f64>) -> [u8; 4] {
        let h = match required_alt_m {
            Some(h) if h.is_finite() && h <= self.cap_alt_m => h,
            _ => return [0, 0, 0, 0],
        };
        let first = self.stops[0];
        if h <= first.alt_m {
            return first.rgba;
        }
        for w in self.stops.windows(2) {
            if h <= w[1].alt_m {
                let t = (h - w[0].alt_m) / (w[1].alt_m - w[0].alt_m);
                let mut out = [0u8; 4];
                for (o, (a, b)) in out.iter_mut().zip(w[0].rgba.iter().zip(w[1].rgba.iter())) {
                    *o = (f64::from(*a) + t * (f64::from(*b) - f64::from(*a))).round() as u8;
                }
                return out;
            }
        }
        self.stops[self.stops.len() - 1].rgba
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_are_hit_exactly_and_midpoints_interpolate() {
        let r = ColourRamp::default_ramp();
        assert_eq!(r.colour(Some(0.0)), [26, 152, 80, ALPHA]);
        assert_eq!(r.colour(Some(1000.0)), [254, 224, 80, ALPHA]);
        // Halfway 1000 → 1500: ((254+252)/2, (224+141)/2, (80+60)/2) = (253, 182.5→183, 70).
        assert_eq!(r.colour(Some(1250.0)), [253, 183, 70, ALPHA]);
        assert_eq!(r.colour(Some(-50.0)), [26, 152, 80, ALPHA]);
    }

    #[test]
    fn unreachable_and_above_cap_are_transparent() {
        let r = ColourRamp::default_ramp();
        assert_eq!(r.colour(None), [0, 0, 0, 0]);
        assert_eq!(r.colour(Some(3000.1)), [0, 0, 0, 0]);
        assert_eq!(r.colour(Some(f64::NAN)), [0, 0, 0, 0]);
        assert_eq!(r.colour(Some(3000.0))[3], ALPHA);
    }

    #[test]
    fn invalid_ramps_are_rejected() {
        let s = |alt_m| Stop {
            alt_m,
            rgba: [0; 4],
        };
        assert_eq!(
            ColourRamp::new(vec![s(0.0)], 10.0),
            Err(RampError::TooFewStops(1))
        );
        assert!(matches!(
            ColourRamp::new(vec![s(0.0), s(0.0)], 10.0),
            Err(RampError::NotIncreasing { index: 1, .. })
        ));
        assert_eq!(
            ColourRamp::new(vec![s(0.0), s(5.0)], -1.0),
            Err(RampError::Cap(-1.0))
        );
    }
}
