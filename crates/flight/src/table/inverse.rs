//! Repeated inversion of one [`GlideTable`] (method §14.13), for callers that take many start
//! altitudes from the same table (a map tile takes one per pixel and landing target).
//!
//! [`TableInverse::start_alt_m`] returns what [`GlideTable::start_alt_m`] returns — the same
//! bracketing layer of the same bearing-blended column C(χ, ·), the same linear interpolation in
//! it — but finds the layer by walking from a guess instead of a binary search: the guess extends
//! the slope of C at the arrival altitude over the distance (exact where g does not vary with
//! height; a step or two off where it does), and since C increases with h the walk ends on the
//! layer the search would. The arrival cell is computed once per arrival altitude ([`Arrival`]),
//! the bearing by [`fast_bearing::bearing_rad`] (within 10⁻¹¹ rad of `atan2`), and a still-air
//! table, whose bearing columns are all equal (up to rounding), skips the bearing altogether.
//! Tables with infeasible layers go through [`GlideTable::start_alt_m`] unchanged.
//!
//! Lower bounds: the height a glide along χ needs for a distance d is at least d / S, where S is the
//! largest layer slope ΔC/Δh of the two columns blended at χ (C is piecewise linear in h with
//! those slopes). [`TableInverse::slope_bound`] gives the largest S over a range of bearings, so a
//! caller can bound all tracks from an area to a point at once; in wind it is well below the
//! table-wide g_max for headwind directions.

use std::f64::consts::{PI, TAU};

use crate::manoeuvre::descent::Descent;
use crate::numeric::fast_bearing::bearing_rad;
use crate::table::fingerprint::TableMismatch;
use crate::table::glide_table::GlideTable;
use crate::Vec2;

/// Relative allowance on the layer slopes for rounding in the cumulative sums (the bounds must
/// never exceed the value they bound).
const SLOPE_ROUNDING: f64 = 1e-9;

/// Columns that agree to this relative difference count as equal (still air: the integrand is
/// the same on every bearing up to rounding, parts in 10¹⁶); reading column 0 for every track then
/// moves an answer by at most this fraction of its glide distance over g.
const SAME_COLUMN: f64 = 1e-12;

/// An arrival altitude placed in the table's altitude grid (node below and fraction in the layer,
/// clamped to the grid as [`GlideTable::start_alt_m`] does).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// Arrival altitude, metres AMSL.
    pub alt_m: f64,
    k: usize,
    t: f64,
}

/// Fast repeated lookups into one table; see the module docs.
#[derive(Debug, Clone)]
pub struct TableInverse<'a> {
    table: &'a GlideTable,
    /// Every bearing column is the same to [`SAME_COLUMN`] (still air): column 0 serves every
    /// track.
    bearing_free: bool,
    /// Some layer cannot hold its track: queries go through [`GlideTable::start_alt_m`].
    infeasible: bool,
    /// `range_max[l][i]` = largest layer slope over the 2^l columns i, i + 1, … (cyclic).
    range_max: Vec<Vec<f64>>,
    /// Largest layer slope of the table.
    slope_max: f64,
    /// n_bearings / 2π.
    columns_per_rad: f64,
}

impl<'a> TableInverse<'a> {
    /// The lookups of `table`, which must hold `descent`'s straight glides
    /// ([`GlideTable::check_glides`]): another descent's table is a [`TableMismatch`].
    pub fn new(table: &'a GlideTable, descent: &Descent) -> Result<Self, TableMismatch> {
        table.check_glides(descent)?;
        Ok(Self::of(table))
    }

    /// The lookups of any table, whatever it was built from.
    fn of(table: &'a GlideTable) -> Self {
        let grid = table.grid();
        let nb = grid.n_bearings;
        let first = table.column_m(0);
        let bearing_free = (1..nb).all(|i| {
            table
                .column_m(i)
                .iter()
                .zip(first)
                .all(|(c, c0)| (c - c0).abs() <= SAME_COLUMN * c0.abs().max(1.0))
        });
        let slopes: Vec<f64> = (0..nb)
            .map(|i| {
                let c = table.column_m(i);
                let s = c
                    .windows(2)
                    .map(|w| (w[1] - w[0]) / grid.alt_step_m)
                    .fold(0.0, f64::max);
                s * (1.0 + SLOPE_ROUNDING)
            })
            .collect();
        let slope_max = slopes.iter().copied().fold(0.0, f64::max);
        let mut range_max = vec![slopes];
        let mut width = 1;
        while 2 * width <= nb {
            let prev = &range_max[range_max.len() - 1];
            let next = (0..nb)
                .map(|i| prev[i].max(prev[(i + width) % nb]))
                .collect();
            range_max.push(next);
            width *= 2;
        }
        TableInverse {
            table,
            bearing_free,
            infeasible: table.has_infeasible_layers(),
            range_max,
            slope_max,
            columns_per_rad: nb as f64 / TAU,
        }
    }

    /// The table.
    pub fn table(&self) -> &GlideTable {
        self.table
    }

    /// `alt_m` placed in the altitude grid.
    pub fn arrival(&self, alt_m: f64) -> Arrival {
        let g = self.table.grid();
        let u = ((alt_m - g.alt_min_m) / g.alt_step_m).clamp(0.0, (g.n_alts - 1) as f64);
        // u ≥ 0, so truncation is the floor.
        let k = (u as usize).min(g.n_alts - 2);
        Arrival {
            alt_m,
            k,
            t: u - k as f64,
        }
    }

    /// [`GlideTable::start_alt_m`] along the track of `to_join` (ground vector from the start to
    /// the arrival point), for a ground distance `distance_m` arriving at `arrival`.
    pub fn start_alt_m(&self, to_join: Vec2, distance_m: f64, arrival: &Arrival) -> Option<f64> {
        if self.infeasible {
            return self
                .table
                .start_alt_m(bearing_rad(to_join), arrival.alt_m, distance_m);
        }
        if !(distance_m >= 0.0 && arrival.alt_m.is_finite()) {
            return None;
        }
        let g = self.table.grid();
        let alt = |(lo, frac): (usize, f64)| {
            (g.alt_min_m + g.alt_step_m * (lo as f64 + frac)).max(arrival.alt_m)
        };
        if self.bearing_free {
            // One column for every track: the blend below with s = 0, without the second column.
            let c = self.table.column_m(0);
            return invert_column(|k| c[k], arrival, distance_m, g.n_alts).map(alt);
        }
        let nb = g.n_bearings;
        let u = bearing_rad(to_join) * self.columns_per_rad;
        let i = (u as usize).min(nb - 1);
        let (j, s) = (if i + 1 == nb { 0 } else { i + 1 }, u - i as f64);
        let (ci, cj) = (self.table.column_m(i), self.table.column_m(j));
        invert_column(
            |k| ci[k] + s * (cj[k] - ci[k]),
            arrival,
            distance_m,
            g.n_alts,
        )
        .map(alt)
    }

    /// The largest layer slope (ground metres per metre of height) of every column that a track
    /// within `half_width_rad` of the bearing of `toward` blends: distance / slope_bound is a
    /// lower bound on the table height for any such track (module docs).
    pub fn slope_bound(&self, toward: Vec2, half_width_rad: f64) -> f64 {
        let nb = self.table.grid().n_bearings;
        if self.bearing_free || half_width_rad.is_nan() || half_width_rad >= PI {
            return self.slope_max;
        }
        let per_col = self.columns_per_rad;
        let bearing = bearing_rad(toward);
        // Columns floor((χ − w)/Δ) … floor((χ + w)/Δ) + 1, cyclic; shifted by one turn so that
        // truncation is the floor (χ ∈ [0, 2π], w < π).
        let first = ((bearing - half_width_rad) * per_col + nb as f64) as usize;
        let last = ((bearing + half_width_rad) * per_col + nb as f64) as usize + 1;
        let len = last - first + 1;
        if len >= nb {
            return self.slope_max;
        }
        let l = (usize::BITS - 1 - len.leading_zeros()) as usize;
        let w = 1usize << l;
        let start = first % nb;
        let second = (start + len - w) % nb;
        self.range_max[l][start].max(self.range_max[l][second])
    }

    /// The largest layer slope of the whole table.
    pub fn slope_max(&self) -> f64 {
        self.slope_max
    }
}

/// The layer `lo` and fraction in it where the column `node` (C at the altitude nodes, n_alts of
/// them) reaches C(arrival) + `distance_m`: the bracket and interpolation of
/// [`GlideTable::start_alt_m`], found by the walk of the module docs. `None` above the top node.
fn invert_column(
    node: impl Fn(usize) -> f64,
    arrival: &Arrival,
    distance_m: f64,
    n_alts: usize,
) -> Option<(usize, f64)> {
    let (k, t) = (arrival.k, arrival.t);
    let (n_k, n_k1) = (node(k), node(k + 1));
    let c_lo = n_k + t * (n_k1 - n_k);
    let target = c_lo + distance_m;
    let top = n_alts - 2;
    let slope = n_k1 - n_k;
    let mut lo = if slope > 0.0 {
        // Non-negative, so truncation is the floor (and saturates when far off the top).
        k + ((t + distance_m / slope) as usize).min(top - k)
    } else {
        k
    };
    let mut c_a = node(lo);
    while lo > k && c_a >= target {
        lo -= 1;
        c_a = node(lo);
    }
    let mut c_b = node(lo + 1);
    while lo < top && c_b < target {
        lo += 1;
        c_a = c_b;
        c_b = node(lo + 1);
    }
    if c_b < target {
        return None;
    }
    let frac = if c_b > c_a {
        ((target - c_a) / (c_b - c_a)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    Some((lo, frac))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::glide_table::TableGrid;
    use proptest::prelude::*;

    /// A constant wind of `wind` m/s toward north on airspeed `v`, sink `vs`, plus a height
    /// dependence so that the columns are not linear: the closed form V_g = w_t + √(V² − w_c²).
    fn wind_table(wind: f64) -> GlideTable {
        GlideTable::from_integrand(TableGrid::standard(), move |chi, h| {
            let (v, vs) = (46.115 * (1.0 + h / 20_000.0), 3.44835);
            let (wt, wc) = (wind * chi.cos(), -wind * chi.sin());
            let vg = wt + (v * v - wc * wc).sqrt();
            (vg > 0.0).then_some(vg / vs)
        })
        .unwrap()
    }

    fn close(a: Option<f64>, b: Option<f64>) -> bool {
        match (a, b) {
            (Some(a), Some(b)) => (a - b).abs() < 1e-6,
            (None, None) => true,
            _ => false,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 500, rng_seed: proptest::test_runner::RngSeed::Fixed(11), ..ProptestConfig::default() })]
        /// Same answer as the table's own binary-search inverse, in wind and in still air.
        #[test]
        fn equals_the_table_inverse(
            chi in 0f64..std::f64::consts::TAU, alt_to in -800f64..9000.0,
            d in 0f64..150_000.0, wind in prop_oneof![Just(0.0), 0f64..30.0],
        ) {
            let table = wind_table(wind);
            let inv = TableInverse::of(&table);
            let v = Vec2::heading(chi) * 1000.0;
            let want = table.start_alt_m(v.bearing(), alt_to, d);
            let got = inv.start_alt_m(v, d, &inv.arrival(alt_to));
            prop_assert!(close(got, want), "{:?} vs {:?}", got, want);
            if let Some(h) = want {
                prop_assert!(h - alt_to >= d / inv.slope_bound(Vec2::heading(chi), 0.0) - 1e-9);
            }
        }

        /// The slope bound over a bearing range holds for every track inside it.
        #[test]
        fn slope_bound_covers_the_range(
            chi in -7f64..7.0, half in 0f64..4.0, f in -1f64..1.0, wind in 0f64..30.0,
        ) {
            let table = wind_table(wind);
            let inv = TableInverse::of(&table);
            let track = chi + f * half.min(PI);
            let s = inv.slope_bound(Vec2::heading(chi), half);
            let d = 20_000.0;
            let h = table.start_alt_m(track, 300.0, d).unwrap();
            prop_assert!(h - 300.0 >= d / s - 1e-9, "{} vs {}", h - 300.0, d / s);
        }
    }

    #[test]
    fn still_air_table_is_bearing_free_and_its_slope_is_the_glide_ratio() {
        let table =
            GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(13.3731)).unwrap();
        let inv = TableInverse::of(&table);
        assert!(inv.bearing_free);
        let h = inv
            .start_alt_m(Vec2::new(-3.0, 4.0), 10_000.0, &inv.arrival(300.0))
            .unwrap();
        assert!((h - (300.0 + 10_000.0 / 13.3731)).abs() < 1e-6, "{h}");
        assert!((inv.slope_bound(Vec2::heading(1.0), 0.1) - 13.3731).abs() < 1e-6);
        assert!((inv.slope_bound(Vec2::heading(1.0), 4.0) - 13.3731).abs() < 1e-6);
    }

    #[test]
    fn the_c182_still_air_table_is_bearing_free() {
        use crate::test_support::c182_descent;
        use crate::{Physics, Wind};
        for physics in [Physics::ENERGY, Physics::SmallAngle] {
            let descent = c182_descent(Wind::Calm, physics);
            let table = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
            let inv = TableInverse::new(&table, &descent).unwrap();
            assert!(inv.bearing_free, "{physics:?}");
        }
    }

    #[test]
    fn another_descents_table_is_an_error() {
        use crate::test_support::c182_descent;
        use crate::{Atmosphere, Physics, Wind};
        let descent = c182_descent(Wind::Calm, Physics::ENERGY);
        let table = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
        let paper = Descent {
            atmosphere: Atmosphere::SeaLevel,
            ..descent.clone()
        };
        let err = TableInverse::new(&table, &paper).unwrap_err();
        assert_eq!(err.differs, "atmosphere");
        // A table of a bare integrand serves no descent.
        let bare = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(13.3731)).unwrap();
        assert_eq!(
            TableInverse::new(&bare, &descent).unwrap_err().differs,
            "descent"
        );
    }

    #[test]
    fn slope_bound_in_wind_is_the_steepest_layer_downwind_and_upwind() {
        // 20 m/s toward north; the steepest layer is the top one (8400–8500 m, mid-layer airspeed
        // 46.115·(1 + 8450/20 000)): g = (V + 20)/3.44835 along 0°, (V − 20)/3.44835 along 180°.
        let table = wind_table(20.0);
        let inv = TableInverse::of(&table);
        let v_top = 46.115 * (1.0 + 8450.0 / 20_000.0);
        let down = inv.slope_bound(Vec2::heading(0.0), 0.0);
        let up = inv.slope_bound(Vec2::heading(PI), 0.0);
        assert!(
            (down / ((v_top + 20.0) / 3.44835) - 1.0).abs() < 1e-3,
            "{down}"
        );
        // Upwind the two blended columns (178°, 180°) are the same to 0.1 %.
        assert!((up / ((v_top - 20.0) / 3.44835) - 1.0).abs() < 1e-3, "{up}");
        // All round: the downwind column; the layer means stay below the nodes' g_max.
        assert_eq!(inv.slope_bound(Vec2::heading(PI), 10.0), down);
        assert!(down <= table.g_max());
    }

    #[test]
    fn infeasible_layers_fall_back_to_the_table() {
        let table = GlideTable::from_integrand(TableGrid::standard(), |_, h| {
            (!(1000.0..=1500.0).contains(&h)).then_some(12.0)
        })
        .unwrap();
        let inv = TableInverse::of(&table);
        let v = Vec2::new(1.0, 0.0);
        assert!(inv
            .start_alt_m(v, 400.0 * 12.0, &inv.arrival(500.0))
            .is_some());
        assert!(inv
            .start_alt_m(v, 2000.0 * 12.0, &inv.arrival(500.0))
            .is_none());
    }
}
