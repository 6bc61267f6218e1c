//! The order of reach answers (method §11) and the best `k` of many landing options found
//! while solving as few of them as possible.

use std::cmp::Ordering;

use super::query::{LandingOption, ReachResult, TIE_M};

/// The answer order: options whose path the terrain blocks after all others, then largest
/// excess first, options no path reaches last; excesses within [`TIE_M`] of each other are a tie,
/// broken in favour of the into-wind landing. So every option ahead of a blocked one has a
/// [`ReachResult::ranked_excess_m`], and no option behind the k-th such excess can beat it.
pub fn rank(a: &ReachResult, b: &ReachResult) -> Ordering {
    let blocked = |r: &ReachResult| r.terrain.is_some_and(|t| t.blocked);
    let by_terrain = blocked(a).cmp(&blocked(b));
    if by_terrain != Ordering::Equal {
        return by_terrain;
    }
    let (ea, eb) = (
        a.excess_m.unwrap_or(f64::NEG_INFINITY),
        b.excess_m.unwrap_or(f64::NEG_INFINITY),
    );
    if (ea - eb).abs() <= TIE_M || ea == eb {
        b.headwind_mps.total_cmp(&a.headwind_mps)
    } else {
        eb.total_cmp(&ea)
    }
}

/// The best `k` of `options`, each given with an upper bound on its excess (e.g. the glide-range
/// bound minus the least distance to a join point, since excess = (h_av − h_req)·G_g ≤
/// h_av·B − |J − p| with B the per-metre range bound), exactly as ranking all of them would give,
/// solving as few as possible: options are handed to `solve` in decreasing order of their bound,
/// in batches of max(k, 4), and the search stops once k solved excesses beat the next bound by
/// more than [`TIE_M`]. Returns every solved result in [`rank`] order (at least the best `k`) and
/// how many options were solved.
pub fn best_k<E>(
    mut options: Vec<(LandingOption, f64)>,
    k: usize,
    mut solve: impl FnMut(&[LandingOption]) -> Result<Vec<ReachResult>, E>,
) -> Result<(Vec<ReachResult>, usize), E> {
    options.sort_by(|a, b| b.1.total_cmp(&a.1));
    let chunk = k.max(4);
    let mut results: Vec<ReachResult> = Vec::with_capacity(chunk * 2);
    let mut solved = 0;
    while solved < options.len() {
        let end = (solved + chunk).min(options.len());
        let batch: Vec<LandingOption> = options[solved..end].iter().map(|o| o.0).collect();
        results.extend(solve(&batch)?);
        solved = end;
        results.sort_by(rank);
        let Some(next_bound) = options.get(solved).map(|o| o.1) else {
            break;
        };
        let kth = k
            .checked_sub(1)
            .and_then(|i| results.get(i))
            .and_then(ReachResult::ranked_excess_m);
        if kth.is_some_and(|e| e > next_bound + TIE_M) {
            break;
        }
    }
    Ok((results, solved))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::manoeuvre::circuit::{CircuitDirection, Join, JoinLeg};
    use crate::reach::query::TerrainCheck;
    use crate::Vec2;

    fn option(site_index: usize) -> LandingOption {
        LandingOption {
            site_index,
            iap: Vec2::ZERO,
            landing_heading_rad: 0.0,
            elevation_m: 0.0,
        }
    }

    fn result(site_index: usize, excess_m: Option<f64>, headwind_mps: f64) -> ReachResult {
        ReachResult {
            option: option(site_index),
            join: Join {
                direction: CircuitDirection::Clockwise,
                leg: JoinLeg::Final,
                point: Vec2::ZERO,
                height_m: 152.4,
            },
            join_alt_m: 152.4,
            distance_m: 0.0,
            required_height_m: None,
            excess_m,
            excess_after_margins_m: excess_m,
            reachable: excess_m.is_some_and(|e| e >= 0.0),
            turn_rad: None,
            schedule: None,
            headwind_mps,
            terrain: None,
        }
    }

    fn blocked(mut r: ReachResult) -> ReachResult {
        r.terrain = Some(TerrainCheck {
            blocked: true,
            critical: None,
            required_clearance_m: 150.0,
            first_unknown: None,
            cell_m: 30.0,
            coarse: false,
        });
        r.reachable = false;
        r
    }

    #[test]
    fn larger_excess_first_ties_into_wind_unreachable_last() {
        let mut r = [
            result(0, None, 9.0),
            result(1, Some(100.0), -5.0),
            result(2, Some(100.6), -1.0),
            result(3, Some(99.9), 3.0),
            result(4, Some(500.0), 0.0),
            result(5, Some(-20.0), 0.0),
        ];
        r.sort_by(rank);
        let order: Vec<usize> = r.iter().map(|r| r.option.site_index).collect();
        // 100.0, 100.6 and 99.9 are within 1 m of each other: the headwinds 3, -1, -5 order them.
        assert_eq!(order, [4, 3, 2, 1, 5, 0]);
    }

    /// A solver whose excess for option i is `truth[i]`, counting what it is asked.
    fn solver<'a>(
        truth: &'a [f64],
        asked: &'a mut usize,
    ) -> impl FnMut(&[LandingOption]) -> Result<Vec<ReachResult>, ()> + 'a {
        move |batch| {
            *asked += batch.len();
            Ok(batch
                .iter()
                .map(|o| result(o.site_index, Some(truth[o.site_index]), 0.0))
                .collect())
        }
    }

    #[test]
    fn best_k_matches_ranking_everything_and_stops_early() {
        // Twenty options, true excess 10·i, each bound 5 m above the truth: the best three are
        // 19, 18, 17. The first batch (4 options, bounds 195…165) solves 190…160; its third,
        // 170, beats the next bound 155 + 1, so no other batch is solved.
        let truth: Vec<f64> = (0..20).map(|i| 10.0 * f64::from(i)).collect();
        let options: Vec<_> = (0..20).map(|i| (option(i), truth[i] + 5.0)).collect();
        let mut asked = 0;
        let (r, solved) = best_k(options, 3, solver(&truth, &mut asked)).unwrap();
        let top: Vec<usize> = r.iter().take(3).map(|r| r.option.site_index).collect();
        assert_eq!(top, [19, 18, 17]);
        assert_eq!((solved, asked), (4, 4));
    }

    #[test]
    fn best_k_solves_on_while_a_bound_could_still_win() {
        // Bounds that say nothing (all 1000 m): every option must be solved.
        let truth = [5.0, 50.0, 20.0, 40.0, 30.0, 10.0];
        let options: Vec<_> = (0..6).map(|i| (option(i), 1000.0)).collect();
        let mut asked = 0;
        let (r, solved) = best_k(options, 2, solver(&truth, &mut asked)).unwrap();
        let top: Vec<usize> = r.iter().take(2).map(|r| r.option.site_index).collect();
        assert_eq!(top, [1, 3]);
        assert_eq!((solved, asked), (6, 6));
        let mut asked = 0;
        let none = best_k(Vec::new(), 0, solver(&truth, &mut asked)).unwrap();
        assert_eq!((none.0.len(), none.1, asked), (0, 0, 0));
    }

    /// Options the terrain blocks rank with the unreachable ones, and best-k keeps solving past
    /// them: the four best bounds are blocked, so the answer is the best four that are not.
    #[test]
    fn blocked_options_rank_last_and_never_hide_a_reachable_one() {
        let truth: Vec<f64> = (0..12).map(|i| 10.0 * f64::from(i)).collect();
        let options: Vec<_> = (0..12).map(|i| (option(i), truth[i] + 5.0)).collect();
        let mut asked = 0;
        let (r, _) = best_k(options, 4, |batch: &[LandingOption]| {
            asked += batch.len();
            Ok::<_, ()>(
                batch
                    .iter()
                    .map(|o| {
                        let r = result(o.site_index, Some(truth[o.site_index]), 0.0);
                        if o.site_index >= 8 {
                            blocked(r)
                        } else {
                            r
                        }
                    })
                    .collect(),
            )
        })
        .unwrap();
        let top: Vec<usize> = r.iter().take(4).map(|r| r.option.site_index).collect();
        assert_eq!(top, [7, 6, 5, 4]);
        assert_eq!(asked, 8);
        // Behind them the solved blocked ones, in excess order.
        let rest: Vec<usize> = r[4..].iter().map(|r| r.option.site_index).collect();
        assert_eq!(rest, [11, 10, 9, 8]);
        assert!(r[4..].iter().all(|r| !r.reachable));
    }
}
