//! Numbers in answers rounded to what they mean: 0.1 m of height or distance, 0.01° of angle,
//! 1e-7° of latitude or longitude (about 1 cm), 0.01 m/s of speed, 0.001 ms of time. The model is
//! good to metres (method §13), so more digits only look like precision.
//!
//! A value is scaled by a power of ten, rounded and divided back, so `serde_json` prints the
//! shortest decimal (`465.3`, not `465.30000000000001`); a rounded zero is `0.0`, never `-0.0`.
//! A safety margin is rounded to the safe side instead: spare height or distance down
//! ([`spare_metres`]), a needed one up ([`needed_metres`]), so a printed number never promises more
//! than was computed and keeps its sign (an excess of −0.04 m prints −0.1, not 0.0, beside
//! `reachable: false`).
//! The `serde` adapters take `&f64` or `&Option<f64>` for `#[serde(serialize_with = "...")]`.

use serde::Serializer;

/// `x` to `decimals` places (`decimals` ≥ 0), for a quantity none of the kinds below fits.
pub fn to_places(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let r = (x * scale).round() / scale;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// `x` to `decimals` places towards −∞ (`up` false) or +∞ (`up` true), keeping its sign: a
/// negative value never becomes 0 going down, a positive one never going up. Values within 1e-6 of
/// a step are taken as on it, so a decimal that binary cannot hold exactly (2.3) is not moved a
/// step by its representation error.
fn directed(x: f64, decimals: i32, up: bool) -> f64 {
    let scale = 10f64.powi(decimals);
    let y = x * scale;
    let r = if up {
        let c = (y - 1e-6).ceil();
        if x > 0.0 && c <= 0.0 {
            1.0
        } else {
            c
        }
    } else {
        let f = (y + 1e-6).floor();
        if x < 0.0 && f >= 0.0 {
            -1.0
        } else {
            f
        }
    };
    if r == 0.0 {
        0.0
    } else {
        r / scale
    }
}

/// Spare height or distance (excess, clearance): 0.1 m, rounded down.
pub fn spare_metres(x: f64) -> f64 {
    directed(x, 1, false)
}

/// Needed height or distance (required height, deficit): 0.1 m, rounded up.
pub fn needed_metres(x: f64) -> f64 {
    directed(x, 1, true)
}

/// Heights and distances: 0.1 m.
pub fn metres(x: f64) -> f64 {
    to_places(x, 1)
}

/// Angles (headings, turns, banks): 0.01°.
pub fn degrees(x: f64) -> f64 {
    to_places(x, 2)
}

/// Latitudes and longitudes: 1e-7° (about 1 cm on the ground).
pub fn coordinate(x: f64) -> f64 {
    to_places(x, 7)
}

/// Speeds: 0.01 m/s.
pub fn speed(x: f64) -> f64 {
    to_places(x, 2)
}

/// Durations in milliseconds: 0.001 ms.
pub fn millis(x: f64) -> f64 {
    to_places(x, 3)
}

/// Distances in kilometres: 0.0001 km (0.1 m).
pub fn kilometres(x: f64) -> f64 {
    to_places(x, 4)
}

macro_rules! adapters {
    (values: $($v:ident),*; options: $($o:ident => $f:ident),* $(,)?) => {
        /// `serialize_with` adapters for the kinds of number the answers print: a value, or an
        /// optional value (`null` stays `null`).
        pub mod ser {
            use super::Serializer;
            $(
                #[doc = concat!("Serialize through [`", stringify!($v), "`](super::", stringify!($v), ").")]
                pub fn $v<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
                    s.serialize_f64(super::$v(*x))
                }
            )*
            $(
                #[doc = concat!("An optional value through [`", stringify!($f), "`](super::", stringify!($f), ").")]
                pub fn $o<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
                    match x {
                        Some(x) => s.serialize_some(&super::$f(*x)),
                        None => s.serialize_none(),
                    }
                }
            )*
        }
    };
}

adapters! {
    values: metres, degrees, coordinate, speed, millis, kilometres;
    options: metres_opt => metres,
        degrees_opt => degrees,
        coordinate_opt => coordinate,
        speed_opt => speed,
        spare_metres_opt => spare_metres,
        needed_metres_opt => needed_metres,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_print_as_their_shortest_decimal() {
        let printed = |x: f64| serde_json::to_string(&x).unwrap();
        assert_eq!(printed(metres(465.2984274195136)), "465.3");
        assert_eq!(printed(metres(3061.5257769217415)), "3061.5");
        assert_eq!(printed(degrees(268.23420805725203)), "268.23");
        assert_eq!(printed(coordinate(52.84288212968656)), "52.8428821");
        assert_eq!(printed(coordinate(-1.2984350195510657)), "-1.298435");
        assert_eq!(printed(speed(5.142001531965911)), "5.14");
        assert_eq!(printed(millis(0.123456)), "0.123");
        assert_eq!(printed(kilometres(12.345678)), "12.3457");
    }

    #[test]
    fn margins_round_to_the_safe_side_and_keep_their_sign() {
        assert_eq!(spare_metres(3061.5257), 3061.5);
        assert_eq!(spare_metres(3061.59), 3061.5);
        assert_eq!(spare_metres(-0.04), -0.1);
        assert_eq!(spare_metres(-1e-12), -0.1);
        assert_eq!(spare_metres(0.04), 0.0);
        assert_eq!(spare_metres(2.3), 2.3);
        assert_eq!(needed_metres(465.2984), 465.3);
        assert_eq!(needed_metres(465.21), 465.3);
        assert_eq!(needed_metres(1e-12), 0.1);
        assert_eq!(needed_metres(-0.04), 0.0);
        assert_eq!(needed_metres(2.3), 2.3);
        for k in 0..10_000 {
            let x = -500.0 + 0.010_37 * f64::from(k);
            let (down, up) = (spare_metres(x), needed_metres(x));
            assert!(down <= x + 1e-7 && x - down < 0.1 + 1e-9, "{x} {down}");
            assert!(up >= x - 1e-7 && up - x < 0.1 + 1e-9, "{x} {up}");
            assert_eq!(down >= 0.0, x >= 0.0, "{x} {down}");
            assert_eq!(up > 0.0, x > 0.0, "{x} {up}");
        }
    }

    #[test]
    fn a_rounded_zero_has_no_sign() {
        assert_eq!(serde_json::to_string(&metres(-0.04)).unwrap(), "0.0");
        assert_eq!(serde_json::to_string(&degrees(-0.0)).unwrap(), "0.0");
    }

    #[test]
    fn rounding_moves_a_value_by_at_most_half_a_step() {
        for k in 0..10_000 {
            let x = -5000.0 + 1.000_37 * f64::from(k);
            assert!((metres(x) - x).abs() <= 0.05 + 1e-9, "{x}");
            assert!(
                (coordinate(x * 1e-3) - x * 1e-3).abs() <= 0.5e-7 + 1e-15,
                "{x}"
            );
        }
    }

    #[test]
    fn adapters_round_values_and_options() {
        #[derive(serde::Serialize)]
        struct Row {
            #[serde(serialize_with = "ser::metres")]
            h: f64,
            #[serde(serialize_with = "ser::coordinate_opt")]
            lat: Option<f64>,
            #[serde(serialize_with = "ser::degrees_opt")]
            turn: Option<f64>,
        }
        let row = Row {
            h: 10.06,
            lat: Some(1.234_567_891),
            turn: None,
        };
        assert_eq!(
            serde_json::to_string(&row).unwrap(),
            r#"{"h":10.1,"lat":1.2345679,"turn":null}"#
        );
    }
}
