//! Per-(aircraft, wind case) lookup tables for O(1) straight-glide queries (method §14.13).
//!
//! A straight glide that holds ground track χ (crabbing, method §14.2) covers, between altitudes
//! h_a < h_b, the ground distance ∫_{h_a}^{h_b} g(χ, h) dh where g = V_ground / Vs_T is the ground
//! distance per metre of height at altitude h (method §6 generalised to height-varying σ and wind,
//! method §8). The table stores the cumulative distance
//!
//!   C(χ_i, h_k) = ∫_{h_0}^{h_k} g(χ_i, h) dh
//!
//! on a regular bearing × altitude grid (trapezoid rule on the integrand sampled at the nodes and
//! at mid-layer points, i.e. Simpson per layer). "How far from h_a to h_b along χ" is then
//! C(χ, h_b) − C(χ, h_a), and its inverse "from which altitude is a distance d along χ covered
//! down to h_a" is a monotone search in the column, C being increasing in h. Between grid bearings
//! C is interpolated linearly in χ; between altitude nodes linearly in h.
//!
//! Layers where no glide can hold the track (wind too strong, method §4 |v̂| ≥ 0.9) are marked
//! infeasible; any query that crosses one returns `None`.
//!
//! Turn tables: the height lost per radian of heading change in a turn at each altitude node
//! (method §5 / method §7), used for the optional turn allowance of the reachable-height field.

use std::f64::consts::TAU;

use crate::aero::wind::WindError;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::glide::{motion, GlideSettings, Hold};
use crate::manoeuvre::turn::{turn, Side};
use crate::table::fingerprint::{TableFingerprint, TableMismatch};

/// The bearing × altitude grid of a [`GlideTable`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableGrid {
    /// Number of ground bearings, evenly spaced over [0, 2π) starting at north.
    pub n_bearings: usize,
    /// Lowest altitude node, metres AMSL.
    pub alt_min_m: f64,
    /// Altitude spacing, metres.
    pub alt_step_m: f64,
    /// Number of altitude nodes (≥ 2).
    pub n_alts: usize,
}

impl TableGrid {
    /// The default grid: 2° bearings, 100 m layers from −500 m to 8500 m AMSL (91 nodes; Simpson
    /// per layer), which keeps the table within a fifth of the max(5 m, 0.5 %) tolerance against
    /// the exact glide for winds up to 0.5 V_io (see tests) and builds in tens of milliseconds.
    pub fn standard() -> Self {
        TableGrid {
            n_bearings: 180,
            alt_min_m: -500.0,
            alt_step_m: 100.0,
            n_alts: 91,
        }
    }

    /// The highest altitude node, metres AMSL.
    pub fn alt_max_m(&self) -> f64 {
        self.alt_min_m + self.alt_step_m * (self.n_alts - 1) as f64
    }

    fn validate(&self) -> Result<(), EnvelopeError> {
        if self.n_bearings < 4 {
            return Err(EnvelopeError::Grid {
                field: "n_bearings",
                value: self.n_bearings as f64,
            });
        }
        if self.n_alts < 2 {
            return Err(EnvelopeError::Grid {
                field: "n_alts",
                value: self.n_alts as f64,
            });
        }
        if !(self.alt_step_m.is_finite() && self.alt_step_m > 0.0) {
            return Err(EnvelopeError::Grid {
                field: "alt_step_m",
                value: self.alt_step_m,
            });
        }
        if !self.alt_min_m.is_finite() {
            return Err(EnvelopeError::Grid {
                field: "alt_min_m",
                value: self.alt_min_m,
            });
        }
        Ok(())
    }
}

/// Why a table could not be built or queried.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvelopeError {
    /// A grid parameter is out of range (n_bearings ≥ 4, n_alts ≥ 2, alt_step_m > 0, all finite).
    #[error("envelope grid {field} = {value} out of range (n_bearings >= 4, n_alts >= 2, alt_step_m > 0, finite)")]
    Grid {
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The wind case is not valid.
    #[error(transparent)]
    Wind(#[from] WindError),
    /// The table the glides are read off is of another descent.
    #[error(transparent)]
    Mismatch(#[from] TableMismatch),
    /// The integrand returned a non-finite or negative distance per height.
    #[error("ground distance per height at track {track_rad} rad, {alt_m} m is {value}: must be finite and >= 0")]
    Integrand {
        /// Track, radians.
        track_rad: f64,
        /// Altitude, metres AMSL.
        alt_m: f64,
        /// The value returned.
        value: f64,
    },
}

/// What a straight glide holding one ground track does at one altitude: the table's integrand.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackGlide {
    /// Ground distance per metre of height, g = V_ground / Vs_T (≥ 0).
    pub ground_glide_ratio: f64,
    /// Crab angle (rad, heading minus track) that holds the track (method §14.2).
    pub crab_rad: f64,
    /// The airspeed flown (EAS, m/s; 0 when the integrand does not say).
    pub v_eas_mps: f64,
}

/// The integrand of `descent`'s table: the straight glide holding track χ at altitude h, flown
/// at its speed policy in its wind, atmosphere and physics (method §14.2, `glide::motion`).
fn integrand(descent: &Descent) -> impl Fn(f64, f64) -> Option<TrackGlide> + '_ {
    let settings = GlideSettings {
        policy: descent.policy,
        atmosphere: descent.atmosphere,
        physics: descent.physics,
    };
    move |chi, h| {
        motion(
            &descent.polar,
            &descent.wind,
            Hold::Track(chi),
            h,
            &settings,
        )
        .ok()
        .map(|m| TrackGlide {
            ground_glide_ratio: m.ground_glide_ratio(),
            crab_rad: m.crab_rad,
            v_eas_mps: m.v_eas_mps,
        })
    }
}

/// Cumulative ground distance per bearing and altitude, plus the turn table; see the module docs.
#[derive(Debug, Clone)]
pub struct GlideTable {
    grid: TableGrid,
    /// `cum_m[i * n_alts + k]` = C(χ_i, h_k).
    cum_m: Vec<f64>,
    /// `g_node[i * n_alts + k]` = g(χ_i, h_k) (0 where the track cannot be held).
    g_node: Vec<f64>,
    /// `crab_rad[i * n_alts + k]` = crab angle holding χ_i at h_k (0 where it cannot be held).
    crab_rad: Vec<f64>,
    /// `v_eas[i * n_alts + k]` = airspeed (EAS, m/s) flown holding χ_i at h_k.
    v_eas: Vec<f64>,
    /// Largest |∂crab/∂χ| between neighbouring bearing columns (for the reach scan's step bound).
    crab_slope_max: f64,
    /// `blocked[i * n_alts + k]` = number of infeasible layers below node k on bearing i.
    blocked: Vec<u32>,
    /// Largest g over the grid: distance / g_max is a lower bound on the height for a distance.
    g_max: f64,
    /// Height lost per radian of turn at each altitude node (empty when no turn table was given).
    turn_loss_m_per_rad: Vec<f64>,
    /// What the table was built from ([`GlideTable::for_descent`]); `None` for a table of a bare
    /// integrand or with a turn table of its own, which serves no descent.
    fingerprint: Option<TableFingerprint>,
}

impl GlideTable {
    /// Build the table from the integrand `g(track_rad, alt_m)` = ground distance per metre of
    /// height along `track_rad` at `alt_m` (`None` where the track cannot be held).
    pub fn from_integrand(
        grid: TableGrid,
        g: impl Fn(f64, f64) -> Option<f64>,
    ) -> Result<Self, EnvelopeError> {
        Self::from_track_glides(grid, |chi, h| {
            g(chi, h).map(|ground_glide_ratio| TrackGlide {
                ground_glide_ratio,
                crab_rad: 0.0,
                v_eas_mps: 0.0,
            })
        })
    }

    /// Build the table from `glide(track_rad, alt_m)`, the straight glide holding `track_rad` at
    /// `alt_m` (`None` where the track cannot be held); its crab angles and airspeeds are tabled
    /// too.
    pub fn from_track_glides(
        grid: TableGrid,
        glide: impl Fn(f64, f64) -> Option<TrackGlide>,
    ) -> Result<Self, EnvelopeError> {
        Self::tabulate(grid, glide, false)
    }

    /// [`GlideTable::from_track_glides`]; when `same_every_track` (`glide` does not depend on
    /// the track: still air) only the north column is evaluated, and every bearing gets a copy.
    fn tabulate(
        grid: TableGrid,
        glide: impl Fn(f64, f64) -> Option<TrackGlide>,
        same_every_track: bool,
    ) -> Result<Self, EnvelopeError> {
        grid.validate()?;
        let (nb, na, dh) = (grid.n_bearings, grid.n_alts, grid.alt_step_m);
        let mut cum_m = vec![0.0; nb * na];
        let mut g_node = vec![0.0; nb * na];
        let mut crab_rad = vec![0.0; nb * na];
        let mut v_eas = vec![0.0; nb * na];
        let mut blocked = vec![0u32; nb * na];
        let mut g_max: f64 = 0.0;
        let checked = |chi: f64, h: f64| -> Result<Option<TrackGlide>, EnvelopeError> {
            match glide(chi, h) {
                Some(v)
                    if v.ground_glide_ratio.is_finite()
                        && v.ground_glide_ratio >= 0.0
                        && v.crab_rad.is_finite()
                        && v.v_eas_mps.is_finite() =>
                {
                    Ok(Some(v))
                }
                Some(v) => Err(EnvelopeError::Integrand {
                    track_rad: chi,
                    alt_m: h,
                    value: v.ground_glide_ratio,
                }),
                None => Ok(None),
            }
        };
        let mut store = |idx: usize, v: Option<TrackGlide>| {
            if let Some(v) = v {
                g_node[idx] = v.ground_glide_ratio;
                crab_rad[idx] = v.crab_rad;
                v_eas[idx] = v.v_eas_mps;
            }
        };
        let evaluated = if same_every_track { 1 } else { nb };
        for i in 0..evaluated {
            let chi = TAU * i as f64 / nb as f64;
            let first = checked(chi, grid.alt_min_m)?;
            store(i * na, first);
            let mut lower = first.map(|v| v.ground_glide_ratio);
            for k in 1..na {
                let h_hi = grid.alt_min_m + dh * k as f64;
                let mid = checked(chi, h_hi - 0.5 * dh)?.map(|v| v.ground_glide_ratio);
                let top = checked(chi, h_hi)?;
                let idx = i * na + k;
                store(idx, top);
                let upper = top.map(|v| v.ground_glide_ratio);
                match (lower, mid, upper) {
                    (Some(a), Some(m), Some(b)) => {
                        cum_m[idx] = cum_m[idx - 1] + dh * (a + 4.0 * m + b) / 6.0;
                        blocked[idx] = blocked[idx - 1];
                        g_max = g_max.max(a).max(m).max(b);
                    }
                    _ => {
                        cum_m[idx] = cum_m[idx - 1];
                        blocked[idx] = blocked[idx - 1] + 1;
                    }
                }
                lower = upper;
            }
        }
        for i in evaluated..nb {
            for column in [&mut cum_m, &mut g_node, &mut crab_rad, &mut v_eas] {
                column.copy_within(0..na, i * na);
            }
            blocked.copy_within(0..na, i * na);
        }
        let dchi = TAU / nb as f64;
        let crab_slope_max = (0..nb * na)
            .map(|idx| {
                let next = ((idx / na + 1) % nb) * na + idx % na;
                (crab_rad[next] - crab_rad[idx]).abs() / dchi
            })
            .fold(0.0, f64::max);
        Ok(GlideTable {
            grid,
            cum_m,
            g_node,
            crab_rad,
            v_eas,
            crab_slope_max,
            blocked,
            g_max,
            turn_loss_m_per_rad: Vec::new(),
            fingerprint: None,
        })
    }

    /// The table of `descent`: g(χ, h) is the ground glide ratio of the crab-to-track speed to
    /// fly of its polar in its wind, atmosphere, speed policy and physics (method §14.2,
    /// w_t = w(h)·ĥ(χ), w_c = w(h)·r̂(χ); `glide::motion`), the integrand of
    /// `glide::glide`; the turn table holds the height lost per radian of a turn of its turn
    /// model (method §5/§7) at each altitude node. The table keeps the descent's [`TableFingerprint`].
    /// In still air ([`Wind::is_still`](crate::aero::wind::Wind::is_still)) g does not depend on
    /// χ: one column is evaluated for all (a service's start-up waits for these tables).
    pub fn for_descent(descent: &Descent, grid: TableGrid) -> Result<Self, EnvelopeError> {
        Self::of_glides(descent, grid, integrand(descent))
    }

    /// The table of `descent` with the straight glides `glide(track_rad, alt_m)` (the
    /// descent's, however they are obtained), its turn table and its fingerprint.
    pub(crate) fn of_glides(
        descent: &Descent,
        grid: TableGrid,
        glide: impl Fn(f64, f64) -> Option<TrackGlide>,
    ) -> Result<Self, EnvelopeError> {
        descent.wind.validated()?;
        let table = GlideTable::tabulate(grid, glide, descent.wind.is_still())?;
        let sigma = |h| descent.atmosphere.sigma(h);
        let mut table = table.with_turn_table(|h| {
            turn(
                &descent.polar,
                &descent.turn_model,
                sigma(h),
                1.0,
                Side::Right,
            )
            .map_or(0.0, |t| t.height_loss_m)
        });
        table.fingerprint = Some(TableFingerprint::of(descent));
        Ok(table)
    }

    /// Attach a turn table: `loss(alt_m)` = height lost per radian of heading change at `alt_m`.
    /// The table then serves no descent (its fingerprint is dropped).
    pub fn with_turn_table(mut self, loss: impl Fn(f64) -> f64) -> Self {
        self.turn_loss_m_per_rad = (0..self.grid.n_alts)
            .map(|k| loss(self.grid.alt_min_m + self.grid.alt_step_m * k as f64).max(0.0))
            .collect();
        self.fingerprint = None;
        self
    }

    /// `Ok` when the straight-glide entries are those of `descent` (its turn model aside: for
    /// callers that fly turns themselves), else which input differs.
    pub fn check_glides(&self, descent: &Descent) -> Result<(), TableMismatch> {
        self.fingerprint
            .as_ref()
            .ok_or(TableMismatch { differs: "descent" })?
            .check_glides(descent)
    }

    /// `Ok` when every entry, the turn table included, is that of `descent`, else which input
    /// differs.
    pub fn check(&self, descent: &Descent) -> Result<(), TableMismatch> {
        self.fingerprint
            .as_ref()
            .ok_or(TableMismatch { differs: "descent" })?
            .check(descent)
    }

    /// Bytes the table holds on the heap (its node arrays), for caches bounded in memory.
    pub fn heap_bytes(&self) -> usize {
        let f64s = self.cum_m.len()
            + self.g_node.len()
            + self.crab_rad.len()
            + self.v_eas.len()
            + self.turn_loss_m_per_rad.len();
        f64s * std::mem::size_of::<f64>() + self.blocked.len() * std::mem::size_of::<u32>()
    }

    /// The grid.
    pub fn grid(&self) -> &TableGrid {
        &self.grid
    }

    /// Largest ground distance per height anywhere in the table (for lower bounds / pruning).
    pub fn g_max(&self) -> f64 {
        self.g_max
    }

    /// Height lost per radian of turn at `alt_m` (linear in altitude between nodes; 0 without a
    /// turn table).
    pub fn turn_loss_m_per_rad(&self, alt_m: f64) -> f64 {
        if self.turn_loss_m_per_rad.is_empty() {
            return 0.0;
        }
        let (k, t) = self.alt_cell(alt_m);
        let t_loss = &self.turn_loss_m_per_rad;
        t_loss[k] + t * (t_loss[k + 1] - t_loss[k])
    }

    /// Altitude → (node below, fraction in the layer), clamped to the grid.
    fn alt_cell(&self, alt_m: f64) -> (usize, f64) {
        let u = ((alt_m - self.grid.alt_min_m) / self.grid.alt_step_m)
            .clamp(0.0, (self.grid.n_alts - 1) as f64);
        let k = (u.floor() as usize).min(self.grid.n_alts - 2);
        (k, u - k as f64)
    }

    /// Track → (bearing column below, next column, fraction).
    fn bearing_cell(&self, track_rad: f64) -> (usize, usize, f64) {
        let nb = self.grid.n_bearings;
        let u = track_rad.rem_euclid(TAU) / TAU * nb as f64;
        let i = (u.floor() as usize).min(nb - 1);
        (i, (i + 1) % nb, u - i as f64)
    }

    /// C and the blocked count of one column at a fractional altitude index.
    fn column_at(&self, i: usize, k: usize, t: f64) -> (f64, f64) {
        let na = self.grid.n_alts;
        let c = &self.cum_m[i * na..(i + 1) * na];
        let b = &self.blocked[i * na..(i + 1) * na];
        (
            c[k] + t * (c[k + 1] - c[k]),
            f64::from(b[k]) + t * f64::from(b[k + 1] - b[k]),
        )
    }

    /// Interpolated (C, blocked) at `(track_rad, alt_m)`.
    fn at(&self, cell: (usize, usize, f64), alt_m: f64) -> (f64, f64) {
        let (k, t) = self.alt_cell(alt_m);
        let (i, j, s) = cell;
        let (c0, b0) = self.column_at(i, k, t);
        let (c1, b1) = self.column_at(j, k, t);
        (c0 + s * (c1 - c0), b0 + s * (b1 - b0))
    }

    /// Ground distance covered along `track_rad` gliding from `alt_from_m` down to `alt_to_m`
    /// (`None` if a layer in between cannot hold the track or `alt_to_m > alt_from_m`).
    /// Altitudes outside the grid are clamped to it.
    pub fn distance_m(&self, track_rad: f64, alt_from_m: f64, alt_to_m: f64) -> Option<f64> {
        if !(alt_from_m >= alt_to_m && track_rad.is_finite()) {
            return None;
        }
        let cell = self.bearing_cell(track_rad);
        let (c_hi, b_hi) = self.at(cell, alt_from_m);
        let (c_lo, b_lo) = self.at(cell, alt_to_m);
        (b_hi - b_lo < 1e-9).then_some(c_hi - c_lo)
    }

    /// Bilinear value of a node grid (`g_node`, `crab_rad`, `v_eas`) at `(track_rad, alt_m)`.
    fn node_value(&self, values: &[f64], track_rad: f64, alt_m: f64) -> f64 {
        let na = self.grid.n_alts;
        let (i, j, s) = self.bearing_cell(track_rad);
        let (k, t) = self.alt_cell(alt_m);
        let col = |c: usize| {
            let v = &values[c * na + k..c * na + k + 2];
            v[0] + t * (v[1] - v[0])
        };
        let (a, b) = (col(i), col(j));
        a + s * (b - a)
    }

    /// Ground distance per metre of height holding `track_rad` at `alt_m` (bilinear between
    /// nodes; 0 where the track cannot be held).
    pub fn ground_glide_ratio(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.node_value(&self.g_node, track_rad, alt_m)
    }

    /// Crab angle (rad, heading minus track) holding `track_rad` at `alt_m` (method §14.2; bilinear
    /// between nodes, 0 in still air).
    pub fn crab_rad(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.node_value(&self.crab_rad, track_rad, alt_m)
    }

    /// Airspeed (EAS, m/s) flown holding `track_rad` at `alt_m` (bilinear between nodes; 0 for
    /// a table built from a bare integrand).
    pub fn v_eas_mps(&self, track_rad: f64, alt_m: f64) -> f64 {
        self.node_value(&self.v_eas, track_rad, alt_m)
    }

    /// Largest |∂crab/∂χ| of the table (0 in still air): bounds how fast the heading that holds a
    /// track turns as the track does.
    pub fn crab_slope_max(&self) -> f64 {
        self.crab_slope_max
    }

    /// The altitude at which a straight glide along `track_rad` from `alt_from_m` has covered
    /// `distance_m` of ground — [`GlideTable::distance_m`] inverted for its lower end
    /// (`glide.rs` `height_for_track_distance` is the exact reference). `None` if the glide
    /// reaches the bottom of the grid first or crosses a layer that cannot hold the track.
    pub fn end_alt_m(&self, track_rad: f64, alt_from_m: f64, distance_m: f64) -> Option<f64> {
        if !(distance_m >= 0.0 && track_rad.is_finite() && alt_from_m.is_finite()) {
            return None;
        }
        let cell = self.bearing_cell(track_rad);
        let (c_hi, b_hi) = self.at(cell, alt_from_m);
        let target = c_hi - distance_m;
        if self.column_node(cell, 0) > target {
            return None;
        }
        let (k_hi, _) = self.alt_cell(alt_from_m);
        let alt_m = self
            .alt_where(cell, target, 0, k_hi + 1, false)
            .min(alt_from_m);
        let (_, b_lo) = self.at(cell, alt_m);
        (b_hi - b_lo < 1e-9).then_some(alt_m)
    }

    /// The altitude from which a straight glide along `track_rad` covers `distance_m` of ground
    /// and arrives at `alt_to_m` — the inverse of [`GlideTable::distance_m`] (`glide.rs`
    /// `height_for_track_distance` is the exact reference). `None` if the distance cannot be
    /// covered below the top of the grid or an infeasible layer is in the way.
    pub fn start_alt_m(&self, track_rad: f64, alt_to_m: f64, distance_m: f64) -> Option<f64> {
        if !(distance_m >= 0.0 && track_rad.is_finite() && alt_to_m.is_finite()) {
            return None;
        }
        let cell = self.bearing_cell(track_rad);
        let (c_lo, b_lo) = self.at(cell, alt_to_m);
        let target = c_lo + distance_m;
        let na = self.grid.n_alts;
        if self.column_node(cell, na - 1) < target {
            return None;
        }
        let (k_lo, _) = self.alt_cell(alt_to_m);
        let alt_m = self
            .alt_where(cell, target, k_lo, na - 1, true)
            .max(alt_to_m);
        let (_, b_hi) = self.at(cell, alt_m);
        (b_hi - b_lo < 1e-9).then_some(alt_m)
    }

    /// [`GlideTable::start_alt_m`] at the distances `k · step_m`, k = 0..n, appended to `out`
    /// (`None` from the first one the table cannot cover): the flat glide that just reaches
    /// `alt_to_m` along `track_rad`, seen from ever farther out. The distances grow, so each layer
    /// search resumes where the last one ended (one pass up the column, not a bisection each).
    pub fn start_alt_profile(
        &self,
        track_rad: f64,
        alt_to_m: f64,
        step_m: f64,
        n: usize,
        out: &mut Vec<Option<f64>>,
    ) {
        let first = out.len();
        if !(step_m >= 0.0 && track_rad.is_finite() && alt_to_m.is_finite()) {
            out.resize(first + n, None);
            return;
        }
        let cell = self.bearing_cell(track_rad);
        let (c_lo, b_lo) = self.at(cell, alt_to_m);
        let na = self.grid.n_alts;
        let top = self.column_node(cell, na - 1);
        let (k_lo, _) = self.alt_cell(alt_to_m);
        let mut hi = k_lo + 1;
        for k in 0..n {
            let target = c_lo + k as f64 * step_m;
            if top < target {
                break;
            }
            // The first node above `k_lo` whose C reaches the target: where `alt_where`'s
            // bisection ends.
            while hi < na - 1 && self.column_node(cell, hi) < target {
                hi += 1;
            }
            let lo = hi - 1;
            let (c_a, c_b) = (self.column_node(cell, lo), self.column_node(cell, hi));
            let frac = if c_b > c_a {
                ((target - c_a) / (c_b - c_a)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let alt_m =
                (self.grid.alt_min_m + self.grid.alt_step_m * (lo as f64 + frac)).max(alt_to_m);
            let (_, b_hi) = self.at(cell, alt_m);
            if b_hi - b_lo >= 1e-9 {
                break;
            }
            out.push(Some(alt_m));
        }
        out.resize(first + n, None);
    }

    /// C at altitude node `k` of the bearing cell (interpolated between its two columns).
    fn column_node(&self, (i, j, s): (usize, usize, f64), k: usize) -> f64 {
        let na = self.grid.n_alts;
        let (c0, c1) = (self.cum_m[i * na + k], self.cum_m[j * na + k]);
        c0 + s * (c1 - c0)
    }

    /// The altitude where the cell's C equals `target`, between nodes `lo` < `hi` with
    /// C(lo) ≤ target ≤ C(hi), linear within a layer. Where C is flat at the target (layers that
    /// cannot hold the track) the lowest such altitude if `lowest`, else the highest.
    fn alt_where(
        &self,
        cell: (usize, usize, f64),
        target: f64,
        mut lo: usize,
        mut hi: usize,
        lowest: bool,
    ) -> f64 {
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            let c = self.column_node(cell, mid);
            if c < target || (!lowest && c == target) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (c_a, c_b) = (self.column_node(cell, lo), self.column_node(cell, hi));
        let frac = if c_b > c_a {
            ((target - c_a) / (c_b - c_a)).clamp(0.0, 1.0)
        } else if lowest {
            1.0
        } else {
            0.0
        };
        self.grid.alt_min_m + self.grid.alt_step_m * (lo as f64 + frac)
    }
}

/// Raw access for repeated fast lookups ([`crate::table::inverse`]).
impl GlideTable {
    /// C(χ_i, h_k) of bearing column `i` for k = 0..n_alts, metres.
    pub fn column_m(&self, i: usize) -> &[f64] {
        let na = self.grid.n_alts;
        &self.cum_m[i * na..(i + 1) * na]
    }

    /// Whether a layer of some bearing cannot hold the track.
    pub fn has_infeasible_layers(&self) -> bool {
        self.blocked.iter().any(|&b| b > 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// g for a glide ratio `ratio` in still air, or with the closed form of a constant wind
    /// (w = `wind` m/s toward north, airspeed `v` m/s, sink `vs` m/s): V_g = w_t + √(V² − w_c²).
    fn wind_g(v: f64, vs: f64, wind: f64) -> impl Fn(f64, f64) -> Option<f64> {
        move |chi: f64, _h: f64| {
            let (wt, wc) = (wind * chi.cos(), -wind * chi.sin());
            let vg = wt + (v * v - wc * wc).sqrt();
            (vg > 0.0).then_some(vg / vs)
        }
    }

    #[test]
    fn still_air_is_distance_over_glide_ratio() {
        // C182 best glide L/D = 13.3731 (method §12 row 2): 10 km from 1000 m lands at 252.24 m.
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(13.3731)).unwrap();
        let h = t.start_alt_m(1.234, 300.0, 10_000.0).unwrap();
        assert!((h - (300.0 + 10_000.0 / 13.3731)).abs() < 1e-6, "{h}");
        let d = t.distance_m(5.0, 1000.0, 252.24).unwrap();
        assert!((d - 747.76 * 13.3731).abs() < 1e-6);
        assert_eq!(t.g_max(), 13.3731);
    }

    /// The one-pass profile is `start_alt_m` at every distance, bit for bit, in wind (bearing-
    /// dependent columns), from an arrival between nodes, up to the top of the grid, and across
    /// layers that cannot hold the track (a 50 m/s wind against a 46 m/s glide aloft).
    #[test]
    fn start_alt_profile_is_start_alt_at_each_distance() {
        let calm_below = |chi: f64, h: f64| {
            wind_g(46.115, 3.44835, if h < 4000.0 { 20.0 } else { 50.0 })(chi, h)
        };
        let t = GlideTable::from_integrand(TableGrid::standard(), calm_below).unwrap();
        let mut out = Vec::new();
        let (mut some, mut none) = (0, 0);
        for k in 0..37 {
            let chi = 0.1745 * k as f64 + 0.003;
            out.clear();
            t.start_alt_profile(chi, 417.6, 250.0, 800, &mut out);
            assert_eq!(out.len(), 800);
            for (i, got) in out.iter().enumerate() {
                let want = t.start_alt_m(chi, 417.6, 250.0 * i as f64);
                assert_eq!(*got, want, "track {chi}, distance {}", 250.0 * i as f64);
                if got.is_some() {
                    some += 1;
                } else {
                    none += 1;
                }
            }
        }
        assert!(some > 5000 && none > 5000, "{some} / {none}");
    }

    #[test]
    fn constant_wind_matches_the_closed_form_at_off_grid_bearings() {
        // V = 46.115 m/s, Vs = 3.44835 m/s (C182 best glide), 20 m/s wind toward north (v̂ ≈ 0.43).
        let g = wind_g(46.115, 3.44835, 20.0);
        let t = GlideTable::from_integrand(TableGrid::standard(), &g).unwrap();
        for k in 0..97 {
            let chi = 0.0654 * k as f64 + 0.0123;
            let d = 12_000.0;
            let exact = 200.0 + d / g(chi, 0.0).unwrap();
            let got = t.start_alt_m(chi, 200.0, d).unwrap();
            let tol = 5.0_f64.max(0.005 * (exact - 200.0)) * 0.1;
            assert!((got - exact).abs() < tol, "chi {chi}: {got} vs {exact}");
        }
    }

    /// The table of g(h) = 10 + h/1000, two altitudes a = 123 m < b = 2345 m and the distance
    /// between them, ∫_{a}^{b} g = 10(b − a) + (b² − a²)/2000.
    fn rising_table() -> (GlideTable, f64, f64, f64) {
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, h| Some(10.0 + h / 1000.0))
            .unwrap();
        let (a, b) = (123.0_f64, 2345.0_f64);
        (t, a, b, 10.0 * (b - a) + (b * b - a * a) / 2000.0)
    }

    #[test]
    fn height_varying_integrand_inverts_its_own_integral() {
        let (t, a, b, d) = rising_table();
        assert!((t.distance_m(0.3, b, a).unwrap() - d).abs() < 0.5);
        assert!((t.start_alt_m(0.3, a, d).unwrap() - b).abs() < 0.05);
    }

    #[test]
    fn infeasible_layers_block_queries_that_cross_them() {
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, h| {
            (!(1000.0..=1500.0).contains(&h)).then_some(12.0)
        })
        .unwrap();
        assert!(t.start_alt_m(0.0, 500.0, 400.0 * 12.0).is_some());
        assert!(t.start_alt_m(0.0, 500.0, 2000.0 * 12.0).is_none());
        assert!(t.distance_m(0.0, 2500.0, 1600.0).is_some());
        assert!(t.distance_m(0.0, 2500.0, 500.0).is_none());
    }

    #[test]
    fn too_far_and_bad_inputs_are_none_or_errors() {
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(10.0)).unwrap();
        assert!(t.start_alt_m(0.0, 0.0, 1e7).is_none());
        assert!(t.start_alt_m(f64::NAN, 0.0, 1.0).is_none());
        assert!(t.start_alt_m(0.0, 0.0, -1.0).is_none());
        let bad = TableGrid {
            n_alts: 1,
            ..TableGrid::standard()
        };
        assert!(matches!(
            GlideTable::from_integrand(bad, |_, _| Some(1.0)),
            Err(EnvelopeError::Grid {
                field: "n_alts",
                ..
            })
        ));
        assert!(matches!(
            GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(f64::NAN)),
            Err(EnvelopeError::Integrand { .. })
        ));
    }

    use crate::aero::atmosphere::Atmosphere;
    use crate::aero::physics::Physics;
    use crate::aero::speed_to_fly::SpeedPolicy;
    use crate::aero::wind::{from_met, Hemisphere, Wind, WindKnot, WindProfile};
    use crate::manoeuvre::turn::TurnModel;
    use crate::test_support::{c182, c182_descent, exact_start_alt_m};

    #[test]
    fn aircraft_table_matches_the_exact_glide_over_a_grid_of_profiles() {
        let polar = c182();
        let kt = 1852.0 / 3600.0;
        let winds = [
            Wind::Calm,
            Wind::Constant(from_met(270f64.to_radians(), 10.0 * kt)),
            Wind::Constant(from_met(40f64.to_radians(), 30.0 * kt)),
            Wind::Profile(
                WindProfile::rule_of_thumb(
                    230f64.to_radians(),
                    25.0 * kt,
                    100.0,
                    Hemisphere::Northern,
                )
                .unwrap(),
            ),
            Wind::Profile(
                WindProfile::new(&[
                    WindKnot {
                        alt_m: 0.0,
                        from_rad: 0.0,
                        speed_mps: 5.0,
                    },
                    WindKnot {
                        alt_m: 1500.0,
                        from_rad: 1.5,
                        speed_mps: 15.0,
                    },
                    WindKnot {
                        alt_m: 3000.0,
                        from_rad: 2.5,
                        speed_mps: 20.0,
                    },
                ])
                .unwrap(),
            ),
        ];
        let mut worst: f64 = 0.0;
        for (wind, physics) in winds
            .iter()
            .flat_map(|w| [(w, Physics::SmallAngle), (w, Physics::ENERGY)])
        {
            let t = GlideTable::for_descent(
                &Descent {
                    polar: polar.clone(),
                    wind: wind.clone(),
                    turn_model: TurnModel::default(),
                    atmosphere: Atmosphere::Isa,
                    policy: SpeedPolicy::Optimal,
                    physics,
                },
                TableGrid::standard(),
            )
            .unwrap();
            for k in 0..12 {
                let chi = 0.5237 * k as f64 + 0.031;
                for (alt_to, d) in [
                    (93.0, 3_000.0),
                    (400.0, 12_000.0),
                    (1200.0, 27_000.0),
                    (-20.0, 500.0),
                ] {
                    let exact = exact_start_alt_m(&polar, wind, physics, chi, alt_to, d);
                    let got = t.start_alt_m(chi, alt_to, d).unwrap();
                    let tol = 5f64.max(0.005 * (exact - alt_to));
                    worst = worst.max((got - exact).abs() / tol);
                    assert!(
                        (got - exact).abs() < tol,
                        "{wind:?} {physics:?} chi {chi} to {alt_to} d {d}: {got} vs {exact}"
                    );
                }
            }
        }
        // Far inside the tolerance: report the worst fraction of it used.
        assert!(worst < 0.2, "worst error {worst} of the tolerance");
    }

    #[test]
    fn c182_still_air_turn_table_is_the_closed_form() {
        // method §5 table: 45° bank, sea level, 101.9 m per 180°.
        let descent = c182_descent(Wind::Calm, Physics::SmallAngle);
        let t = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
        assert!((t.turn_loss_m_per_rad(0.0) * std::f64::consts::PI - 101.9).abs() < 0.1);
        assert!((t.g_max() - 13.3731).abs() < 1e-3);
    }

    #[test]
    fn end_alt_inverts_distance_from_the_top() {
        // From b the glide covering d lands at a.
        let (t, a, b, d) = rising_table();
        assert!((t.end_alt_m(0.3, b, d).unwrap() - a).abs() < 0.05);
        assert_eq!(t.end_alt_m(0.3, b, 0.0), Some(b));
        assert!(t.end_alt_m(0.3, b, 1e7).is_none());
        assert!(t.end_alt_m(f64::NAN, b, 1.0).is_none());
    }

    #[test]
    fn blocked_layers_stop_a_glide_from_the_top() {
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, h| {
            (!(1000.0..=1500.0).contains(&h)).then_some(12.0)
        })
        .unwrap();
        assert!((t.end_alt_m(0.0, 2500.0, 900.0 * 12.0).unwrap() - 1600.0).abs() < 1e-6);
        assert!(t.end_alt_m(0.0, 2500.0, 1600.0 * 12.0).is_none());
    }

    #[test]
    fn crab_and_glide_ratio_match_the_crosswind_closed_form() {
        // C182 best glide (EAS 46.115 m/s) in a 10 m/s wind from the west at sea level, BestGlide
        // policy so the airspeed is fixed: on a northerly track the wind pushes 10 m/s to the
        // right, so the heading is asin(10/V) left of the track (crab < 0), V_g = √(V² − 10²),
        // g = V_g/Vs.
        let polar = c182();
        let t = GlideTable::for_descent(
            &Descent {
                polar: polar.clone(),
                wind: Wind::Constant(from_met(270f64.to_radians(), 10.0)),
                turn_model: TurnModel::default(),
                atmosphere: Atmosphere::SeaLevel,
                policy: SpeedPolicy::BestGlide,
                physics: Physics::SmallAngle,
            },
            TableGrid::standard(),
        )
        .unwrap();
        let best = polar.best_glide();
        let v = best.v_eas_mps;
        let want_crab = -(10.0 / v).asin();
        assert!((t.crab_rad(0.0, 500.0) - want_crab).abs() < 1e-9);
        assert!(
            (t.v_eas_mps(0.0, 500.0) - v).abs() < 1e-9,
            "BestGlide flies V_io"
        );
        let want_g = (v * v - 100.0).sqrt() / best.sink_eas_mps;
        assert!((t.ground_glide_ratio(0.0, 500.0) - want_g).abs() < 1e-9);
        // East track: pure tailwind, no crab, V_g = V + 10.
        assert!(t.crab_rad(std::f64::consts::FRAC_PI_2, 10.0).abs() < 1e-9);
        assert!(t.crab_slope_max() > 0.0);
    }

    #[test]
    fn a_still_air_table_is_the_table_evaluated_at_every_bearing() {
        use crate::numeric::vec2::Vec2;
        let knot = |alt_m, from_rad| WindKnot {
            alt_m,
            from_rad,
            speed_mps: 0.0,
        };
        let profile = WindProfile::new(&[knot(0.0, 4.7), knot(3000.0, 1.0)]).unwrap();
        for (wind, physics) in [
            (Wind::Calm, Physics::ENERGY),
            (Wind::Constant(Vec2::ZERO), Physics::SmallAngle),
            (Wind::Profile(profile), Physics::ENERGY),
        ] {
            assert!(wind.is_still());
            let descent = c182_descent(wind, physics);
            let fast = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
            let every =
                GlideTable::from_track_glides(TableGrid::standard(), integrand(&descent)).unwrap();
            // Equal but for rounding: evaluated at χ, g is |V_ground ĥ(χ)| / Vs, whose norm
            // rounds differently at each bearing (the north column's is exact).
            let close = |a: &[f64], b: &[f64]| {
                a.len() == b.len()
                    && a.iter()
                        .zip(b)
                        .all(|(x, y)| (x - y).abs() <= 1e-12 * x.abs().max(1.0))
            };
            assert!(close(&fast.cum_m, &every.cum_m));
            assert!(close(&fast.g_node, &every.g_node));
            assert!(close(&fast.crab_rad, &every.crab_rad));
            assert!(close(&fast.v_eas, &every.v_eas));
            assert!(close(&[fast.g_max], &[every.g_max]));
            assert_eq!(fast.blocked, every.blocked);
            assert_eq!(fast.crab_slope_max, 0.0);
            if physics == Physics::SmallAngle {
                // C182 best glide L/D (method §12 row 2) at any bearing and altitude.
                assert!((fast.ground_glide_ratio(2.345, 1234.0) - 13.3731).abs() < 1e-3);
            }
        }
        assert!(!Wind::Constant(Vec2::new(0.0, 1e-9)).is_still());
    }

    #[test]
    fn turn_table_interpolates_in_altitude() {
        let t = GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(10.0))
            .unwrap()
            .with_turn_table(|h| 30.0 + h / 100.0);
        assert!((t.turn_loss_m_per_rad(1025.0) - 40.25).abs() < 1e-9);
    }

    #[test]
    fn a_descents_table_checks_against_it_and_weighs_its_nodes() {
        let descent = c182_descent(Wind::Calm, Physics::ENERGY);
        let t = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
        assert_eq!(t.check(&descent), Ok(()));
        // 180 × 91 nodes of C, g, crab and airspeed (f64) and blocked counts (u32), plus 91 turn
        // losses (f64).
        assert_eq!(t.heap_bytes(), 180 * 91 * (4 * 8 + 4) + 91 * 8);
        // Its own turn table: it serves no descent any more.
        let custom = t.with_turn_table(|_| 10.0);
        assert_eq!(
            custom.check_glides(&descent),
            Err(TableMismatch { differs: "descent" })
        );
    }
}
