//! The reachable-height field (`flight::reach::height`) over one evaluation block of pixels, the
//! inner loop of [`super::sample::sample`]: the same minimum over landing targets as
//! [`crate::flight::reach::height::reach_height`], organised so that a pixel costs a few
//! multiplications, one square root and one table inversion per target that can still win.
//!
//! Per area (tile or raster), each candidate target gets its Table 1 axes, the arrival cells of
//! its five join altitudes in the glide table ([`TableInverse`]) and the latitude/longitude span
//! of its joins around the IAP. Per block (one tangent plane at the block centre c, all pixels
//! within r of c), a target at distance D from c whose joins lie within ρ of its IAP (ρ from the
//! span and the plane's metres per degree)
//! - is dropped at once if even h_min + m_arr + f·max(0, D − ρ − r)/g_max exceeds the cap;
//! - gets the largest layer slope S_t of the table over the bearings from the block to its joins:
//!   every such track is within asin((r + ρ)/D) ≤ (π/2)(r + ρ)/D of the bearing c → IAP (all
//!   bearings when D ≤ r + ρ). In wind S_t is the headwind or tailwind glide ratio, not the
//!   table-wide g_max, so upwind targets get bounds they cannot beat;
//! - gets its floor, min over its joins J of h_J + m_arr + f·max(0, |J − c| − r)/S_t, a lower
//!   bound on its required altitude anywhere in the block.
//!
//! Targets are ranked by floor; a pixel tries the previous pixel's winner first, then the ranking
//! until a floor exceeds the best found, and skips a target whose bound at its own join,
//! h_J + m_arr + f·|J − p|/S_t, already does (compared in squares, before the square root). None
//! of the bounds changes the minimum.

use crate::flight::manoeuvre::circuit::{CircuitDirection, JoinLeg};
use crate::flight::reach::height::{ReachHeight, ReachHeightOptions, Table1Axes};
use crate::flight::reach::terrain_sweep::SweepShortfall;
use crate::flight::table::fingerprint::TableMismatch;
use crate::flight::table::inverse::{Arrival, TableInverse};
use crate::flight::Vec2;
use crate::geodesy::{LatLon, LocalFrame};

use super::inputs::FieldInputs;

/// One candidate target, prepared once per area.
#[derive(Debug, Clone)]
struct AreaTarget {
    axes: Table1Axes,
    /// Join altitudes AMSL, without the arrival margin.
    join_alt_m: [f64; 5],
    /// Join altitudes plus the arrival margin, placed in the table.
    arrivals: [Arrival; 5],
    /// The lowest of those.
    min_arrival_m: f64,
    /// Largest |Δlatitude| and |Δlongitude| of a join point from the IAP, degrees.
    join_span_deg: (f64, f64),
}

/// One target in the block's tangent plane.
#[derive(Debug, Clone, Copy)]
struct BlockTarget {
    /// Lower bound on its required altitude in the block.
    floor_m: f64,
    /// Index into the area targets (and [`FieldInputs::targets`]).
    area: usize,
    iap: Vec2,
    joins: [Vec2; 5],
    /// Largest layer slope over the tracks from the block to the joins, over the distance
    /// factor: a join at distance d needs at least d / `slope_per_factor` above its arrival.
    slope_per_factor: f64,
}

/// The winner so far at one pixel (its altitude is the search bound).
#[derive(Debug, Clone, Copy)]
struct Best {
    rank: usize,
    /// Join index in `CircuitTarget::from_joins` order.
    sector: usize,
    direction: CircuitDirection,
    leg: JoinLeg,
    /// What the terrain raised it by (nothing on the flat field).
    raised: SweepShortfall,
}

/// The field's search state for one area, reused block after block.
#[derive(Debug)]
pub struct BlockField<'a> {
    inputs: &'a FieldInputs<'a>,
    inverse: TableInverse<'a>,
    area: Vec<AreaTarget>,
    /// Targets of the current block, lowest floor first.
    ranked: Vec<BlockTarget>,
    /// Scratch: the block's targets before ranking, and (floor, index) keys to sort.
    unranked: Vec<BlockTarget>,
    keys: Vec<(f64, u32)>,
}

impl<'a> BlockField<'a> {
    /// The search over `inputs`' targets; an error if the table is not the descent's
    /// ([`FieldInputs::check_table`]).
    pub fn new(inputs: &'a FieldInputs<'a>) -> Result<Self, TableMismatch> {
        inputs.check_table()?;
        let inverse = TableInverse::new(inputs.table, inputs.descent)?;
        let margin = inputs.options.arrival_margin_m;
        let area = inputs
            .targets
            .iter()
            .map(|t| {
                let arrivals = t.joins.map(|j| inverse.arrival(j.1 + margin));
                let span = |f: fn(&LatLon) -> f64| {
                    t.joins
                        .iter()
                        .map(|(j, _)| {
                            let d = (f(j) - f(&t.iap)).abs();
                            // Longitude differences wrap (a site next to the antimeridian).
                            d.min(360.0 - d)
                        })
                        .fold(0.0, f64::max)
                };
                AreaTarget {
                    axes: Table1Axes::new(t.landing_heading_rad),
                    join_alt_m: t.joins.map(|j| j.1),
                    arrivals,
                    min_arrival_m: arrivals
                        .iter()
                        .map(|a| a.alt_m)
                        .fold(f64::INFINITY, f64::min),
                    join_span_deg: (span(|p| p.lat_deg), span(|p| p.lon_deg)),
                }
            })
            .collect();
        Ok(BlockField {
            inputs,
            inverse,
            area,
            ranked: Vec::new(),
            unranked: Vec::new(),
            keys: Vec::new(),
        })
    }

    /// Rank the targets for a block in `frame` (centred on the block) whose pixels all lie
    /// within `radius_m` of the centre; targets that cannot come below the cap are left out.
    pub fn set_block(&mut self, frame: &LocalFrame, radius_m: f64) {
        let f = self.inputs.options.distance_factor;
        let cap = self.inputs.cap_alt_m;
        let slope_max = self.inverse.slope_max();
        if slope_max <= 0.0 {
            self.ranked.clear();
            return;
        }
        // Metres per degree of latitude and longitude in this plane.
        let o = frame.origin();
        let per_deg = frame.to_local(LatLon::new(o.lat_deg + 1.0, o.lon_deg + 1.0));
        self.unranked.clear();
        for (area, (a, g)) in self.area.iter().zip(self.inputs.targets).enumerate() {
            let iap = frame.to_local(g.iap);
            let dist = norm(iap);
            // Every join lies within this of the IAP in the plane.
            let join_radius = norm(Vec2::new(
                a.join_span_deg.1 * per_deg.x,
                a.join_span_deg.0 * per_deg.y,
            ));
            let reach = radius_m + join_radius;
            // Cheap cut first: the lowest arrival over the nearest possible join at g_max.
            if a.min_arrival_m + f * (dist - reach).max(0.0) / slope_max > cap {
                continue;
            }
            let half_width = if dist > reach {
                std::f64::consts::FRAC_PI_2 * reach / dist
            } else {
                std::f64::consts::PI
            };
            let slope_per_factor = self.inverse.slope_bound(iap, half_width) / f;
            let joins = g.joins.map(|(j, _)| frame.to_local(j));
            let floor_m = joins
                .iter()
                .zip(&a.arrivals)
                .map(|(j, arr)| arr.alt_m + (norm(*j) - radius_m).max(0.0) / slope_per_factor)
                .fold(f64::INFINITY, f64::min);
            if floor_m <= cap {
                self.unranked.push(BlockTarget {
                    floor_m,
                    area,
                    iap,
                    joins,
                    slope_per_factor,
                });
            }
        }
        self.keys.clear();
        self.keys.extend(
            self.unranked
                .iter()
                .enumerate()
                .map(|(i, t)| (t.floor_m, i as u32)),
        );
        self.keys.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        self.ranked.clear();
        self.ranked
            .extend(self.keys.iter().map(|&(_, i)| self.unranked[i as usize]));
    }

    /// The position in the current block's ranking of the target that was `area_index`.
    pub fn rank_of(&self, area_index: usize) -> Option<usize> {
        self.ranked.iter().position(|t| t.area == area_index)
    }

    /// The area index of the target at `rank` in the current block.
    pub fn area_of(&self, rank: usize) -> usize {
        self.ranked[rank].area
    }

    /// The reachable height at `p` (block-plane metres) and the rank of its target, trying rank
    /// `hint` first; `None` if nothing is reachable at or below the cap. Each target's value is
    /// raised by `raise(target, join)` (the target's index in the inputs, its join in
    /// `CircuitTarget::from_joins` order): nothing for the flat field, the terrain shortfall for
    /// the terrain-aware one (method §14.11, eq 90), which is then the least over the targets of
    /// flat value plus shortfall. The bounds still hold (a raise is never negative), so the same
    /// targets are skipped.
    #[inline]
    pub fn at_raised<E>(
        &self,
        p: Vec2,
        hint: Option<usize>,
        raise: &mut impl FnMut(usize, usize) -> Result<SweepShortfall, E>,
    ) -> Result<Option<(usize, ReachHeight, SweepShortfall)>, E> {
        let mut best: Option<Best> = None;
        let mut bound = self.inputs.cap_alt_m;
        if let Some(h) = hint.filter(|&h| h < self.ranked.len()) {
            self.consider(h, p, &mut best, &mut bound, raise)?;
        }
        for (rank, t) in self.ranked.iter().enumerate() {
            if t.floor_m > bound {
                break;
            }
            if Some(rank) != hint {
                self.consider(rank, p, &mut best, &mut bound, raise)?;
            }
        }
        // The answer is assembled once, from the winner's rank and sector (not copied around).
        Ok(best.map(|b| {
            let t = &self.ranked[b.rank];
            (
                b.rank,
                ReachHeight {
                    required_alt_m: bound,
                    target_index: t.area,
                    direction: b.direction,
                    leg: b.leg,
                    join: t.joins[b.sector],
                    join_alt_m: self.area[t.area].join_alt_m[b.sector],
                },
                b.raised,
            )
        }))
    }

    /// Evaluate the target at `rank` at `p`, raised by `raise`; if it needs no more than
    /// `bound`, it becomes `best` and its altitude the new `bound`.
    fn consider<E>(
        &self,
        rank: usize,
        p: Vec2,
        best: &mut Option<Best>,
        bound: &mut f64,
        raise: &mut impl FnMut(usize, usize) -> Result<SweepShortfall, E>,
    ) -> Result<(), E> {
        let opts: &ReachHeightOptions = &self.inputs.options;
        let t = &self.ranked[rank];
        let a = &self.area[t.area];
        let (sector, direction, leg): (usize, CircuitDirection, JoinLeg) = a.axes.sector(p - t.iap);
        let to_join = t.joins[sector] - p;
        let arrival = &a.arrivals[sector];
        // Skip unless arrival + f·|to_join|/S ≤ bound, tested on squares before the root.
        let room = (*bound - arrival.alt_m) * t.slope_per_factor;
        let q = to_join.x * to_join.x + to_join.y * to_join.y;
        if room < 0.0 || q > room * room {
            return Ok(());
        }
        let d = opts.distance_factor * q.sqrt();
        let Some(mut h) = self.inverse.start_alt_m(to_join, d, arrival) else {
            return Ok(());
        };
        if opts.turn_allowance_rad > 0.0 {
            h += opts.turn_allowance_rad * self.inputs.table.turn_loss_m_per_rad(h);
        }
        if h > *bound {
            return Ok(());
        }
        let raised = raise(t.area, sector)?;
        if raised.shortfall_m > 0.0 {
            h += raised.shortfall_m;
        }
        if h <= *bound {
            *bound = h;
            *best = Some(Best {
                rank,
                sector,
                direction,
                leg,
                raised,
            });
        }
        Ok(())
    }
}

/// Euclidean length without `hypot`'s overflow care (tile distances are far from overflow).
fn norm(v: Vec2) -> f64 {
    (v.x * v.x + v.y * v.y).sqrt()
}

#[cfg(test)]
mod tests {
    use crate::flight::manoeuvre::circuit::Circuit;
    use crate::flight::manoeuvre::descent::Descent;
    use crate::flight::reach::height::{reach_height, CircuitTarget, ReachHeightOptions};
    use crate::flight::table::fingerprint::TableMismatch;
    use crate::flight::table::glide_table::{GlideTable, TableGrid};
    use crate::flight::test_support::c182;
    use crate::flight::{from_met, Atmosphere, Physics, SpeedPolicy, TurnModel, Wind};
    use crate::geodesy::{LatLon, LocalFrame};
    use crate::tiles::field::inputs::{FieldInputs, GeoTarget};
    use crate::tiles::field::sample::sample;

    /// Pixels per block side in `sample::sample`.
    const BLOCK: usize = 16;

    /// The C182 in 20 m/s toward north-east (ISA, speed to fly: a bearing- and height-dependent
    /// table), turning at 45° with a 15°/s roll rate (the turn table).
    fn wind_descent() -> Descent {
        Descent {
            polar: c182(),
            wind: Wind::Constant(from_met(225f64.to_radians(), 20.0)),
            turn_model: TurnModel {
                bank_rad: 45f64.to_radians(),
                roll_rate_rad_s: Some(15f64.to_radians()),
                v_eas_mps: None,
            },
            atmosphere: Atmosphere::Isa,
            policy: SpeedPolicy::Optimal,
            physics: Physics::ENERGY,
        }
    }

    fn targets() -> Vec<GeoTarget> {
        let circuit = Circuit::at_bank(46.115, 13.3731, 0.97, 45f64.to_radians()).unwrap();
        (0..40)
            .map(|i| {
                let f = i as f64;
                let iap = LatLon::new(
                    52.6 + (f * 0.618_034).fract() * 0.8,
                    -1.6 + (f * 0.414_214).fract() * 1.0,
                );
                GeoTarget::new(i, iap, f * 1.234, 30.0 + 13.0 * f, &circuit)
            })
            .collect()
    }

    /// Every pixel equals the reference `reach_height` evaluated in its block's tangent plane
    /// (up to the fast bearing's 10⁻¹¹ rad), in wind, with margins, a turn allowance and a cap
    /// that leaves some pixels unreachable.
    #[test]
    fn every_pixel_equals_the_reference_search() {
        let descent = wind_descent();
        let table = GlideTable::for_descent(&descent, TableGrid::standard()).unwrap();
        let targets = targets();
        let options = ReachHeightOptions {
            arrival_margin_m: 50.0,
            distance_factor: 1.1,
            turn_allowance_rad: 0.3,
        };
        let inputs = FieldInputs {
            targets: &targets,
            descent: &descent,
            table: &table,
            options,
            cap_alt_m: 1400.0,
        };
        let cols: Vec<f64> = (0..45).map(|c| -1.9 + 0.035 * c as f64).collect();
        let rows: Vec<f64> = (0..37).map(|r| 53.5 - 0.028 * r as f64).collect();
        let grid = sample(&cols, &rows, &inputs).unwrap();
        let (mut reachable, mut unreachable) = (0, 0);
        for (row, _) in rows.iter().enumerate() {
            for (col, _) in cols.iter().enumerate() {
                let (bx, by) = (col / BLOCK * BLOCK, row / BLOCK * BLOCK);
                let (ex, ey) = ((bx + BLOCK).min(cols.len()), (by + BLOCK).min(rows.len()));
                let frame = LocalFrame::new(LatLon::new(rows[(by + ey) / 2], cols[(bx + ex) / 2]));
                let local: Vec<CircuitTarget> =
                    targets.iter().map(|t| t.in_frame(&frame)).collect();
                let p = frame.to_local(LatLon::new(rows[row], cols[col]));
                let want = reach_height(p, &local, &table, &options, 1400.0, None);
                let got = grid.cells[row * cols.len() + col];
                match (got, want) {
                    (Some(g), Some(w)) => {
                        assert!(
                            (g.required_alt_m - w.required_alt_m).abs() < 1e-6,
                            "({col}, {row}): {g:?} vs {w:?}"
                        );
                        assert_eq!(g.target_index, w.target_index);
                        assert_eq!((g.direction, g.leg), (w.direction, w.leg));
                        reachable += 1;
                    }
                    (None, None) => unreachable += 1,
                    _ => panic!("({col}, {row}): {got:?} vs {want:?}"),
                }
            }
        }
        assert!(
            reachable > 300 && unreachable > 100,
            "{reachable} / {unreachable}"
        );
    }

    /// A table of another descent is an error, and so is one of another turn model once a turn
    /// allowance reads its turn table.
    #[test]
    fn another_descents_table_is_an_error() {
        let descent = wind_descent();
        let calm = Descent {
            wind: Wind::Calm,
            ..wind_descent()
        };
        let table = GlideTable::for_descent(&calm, TableGrid::standard()).unwrap();
        let targets = targets();
        let mut inputs = FieldInputs {
            targets: &targets,
            descent: &descent,
            table: &table,
            options: ReachHeightOptions::default(),
            cap_alt_m: 1400.0,
        };
        let (cols, rows) = ([-1.2, -1.1], [53.0, 52.9]);
        let err = sample(&cols, &rows, &inputs).unwrap_err();
        assert_eq!(err, TableMismatch { differs: "wind" });
        let banked = Descent {
            turn_model: TurnModel::instant(0.5),
            ..wind_descent()
        };
        let table = GlideTable::for_descent(&banked, TableGrid::standard()).unwrap();
        inputs.table = &table;
        assert!(sample(&cols, &rows, &inputs).is_ok(), "no turn allowance");
        inputs.options.turn_allowance_rad = 0.3;
        let err = sample(&cols, &rows, &inputs).unwrap_err();
        assert_eq!(
            err,
            TableMismatch {
                differs: "turn model"
            }
        );
    }
}
