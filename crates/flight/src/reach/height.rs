//! The reachable-height field (method §14.14).
//!
//! **Definition.** The reachable height at a point p is the minimum altitude AMSL from which the
//! aircraft at p, already on its best track (no turn, or an optional turn allowance), reaches the
//! circuit join point of at least one landing site with the margins, under the wind case:
//!
//!   h_req(p) = min over landing directions of  h_start(χ_J, h_J + m_arr, f·|J − p|) + a·Δh_turn/rad
//!
//! where J is the join point chosen for p by method §10 Table 1 (corrected) from p's
//! relative bearing, h_J = z_site + its circuit height, χ_J the ground bearing from p to J,
//! h_start(χ, h_to, d) the start altitude of a straight crab-to-track glide covering d down to
//! h_to (method §6 generalised, method §14.2; the [`GlideTable`] inverse), m_arr the arrival
//! margin, f ≥ 1 the distance factor, a the turn allowance (radians) and Δh_turn/rad the turn
//! table's height loss per radian at the start altitude. In still air h_start = h_to + d/G_max, so
//! one site on flat ground gives the cone z_site + h_circuit + |J − p|/G.

use crate::manoeuvre::circuit::{to_world, Circuit, CircuitDirection, JoinLeg};
use crate::table::glide_table::GlideTable;
use crate::Vec2;

/// The sector order of [`CircuitTarget`] join points: the five Table 1 choices.
const SECTORS: [(CircuitDirection, JoinLeg); 5] = [
    (CircuitDirection::Anticlockwise, JoinLeg::Final),
    (CircuitDirection::Anticlockwise, JoinLeg::Base),
    (CircuitDirection::Anticlockwise, JoinLeg::Downwind),
    (CircuitDirection::Clockwise, JoinLeg::Downwind),
    (CircuitDirection::Clockwise, JoinLeg::Base),
];

/// The circuit direction and leg of join index `k` in [`CircuitTarget::joins`] order (final is
/// index 0 for both directions: its key points are the same).
pub fn sector_of_join(k: usize) -> (CircuitDirection, JoinLeg) {
    SECTORS[k.min(SECTORS.len() - 1)]
}

/// method §10 Table 1 (corrected, `circuit::select_join`) without an angle: the relative
/// bearing β of the aircraft from the IAP is measured clockwise from the direction Ψ_L + π, and
/// its sector [330°, 30°) final, [30°, 120°) anticlockwise base, [120°, 180°) anticlockwise
/// downwind, [180°, 240°) clockwise downwind, [240°, 330°) clockwise base is told from the signs
/// of sin(β − θ) at the boundaries θ, i.e. of b·cos θ − a·sin θ with a, b the components of the
/// offset along and to the right of that direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table1Axes {
    /// ĥ(Ψ_L + π): β = 0 along it.
    pub along: Vec2,
    /// r̂(Ψ_L + π): β = 90° along it.
    pub right: Vec2,
}

/// √3, for the 30°/120°/240°/330° boundaries (tan 60°).
const SQRT_3: f64 = 1.732_050_807_568_877_2;

impl Table1Axes {
    /// The axes of landing heading `landing_heading_rad`.
    pub fn new(landing_heading_rad: f64) -> Self {
        let psi = landing_heading_rad + std::f64::consts::PI;
        Table1Axes {
            along: Vec2::heading(psi),
            right: Vec2::right_of(psi),
        }
    }

    /// The join for an aircraft at `offset` from the IAP: its index in [`SECTORS`] order (final
    /// is 0 for both directions), direction and leg.
    pub fn sector(&self, offset: Vec2) -> (usize, CircuitDirection, JoinLeg) {
        let (a, b) = (offset.dot(self.along), offset.dot(self.right));
        // 2 sin(β − θ)·|v|: θ = 30° → √3 b − a; 120° → −b − √3 a; 240° → √3 a − b; 330° → √3 b + a.
        if b >= 0.0 {
            if SQRT_3 * b - a < 0.0 {
                (0, CircuitDirection::Anticlockwise, JoinLeg::Final)
            } else if -b - SQRT_3 * a < 0.0 {
                (1, CircuitDirection::Anticlockwise, JoinLeg::Base)
            } else {
                (2, CircuitDirection::Anticlockwise, JoinLeg::Downwind)
            }
        } else if SQRT_3 * a - b < 0.0 {
            (3, CircuitDirection::Clockwise, JoinLeg::Downwind)
        } else if SQRT_3 * b + a < 0.0 {
            (4, CircuitDirection::Clockwise, JoinLeg::Base)
        } else {
            (0, CircuitDirection::Clockwise, JoinLeg::Final)
        }
    }
}

/// One landing direction of one site with its join points precomputed in world metres.
#[derive(Debug, Clone, PartialEq)]
pub struct CircuitTarget {
    /// Index of the site in the caller's list.
    pub site_index: usize,
    /// Initial aiming point, world metres.
    pub iap: Vec2,
    /// Landing heading Ψ_L, radians clockwise from north.
    pub landing_heading_rad: f64,
    /// Site elevation, metres AMSL.
    pub elevation_m: f64,
    /// Join points (world metres) and their altitudes AMSL, in [`SECTORS`] order.
    joins: [(Vec2, f64); 5],
    /// Lowest join altitude, for lower bounds.
    min_join_alt_m: f64,
    /// Largest distance of a join point from the IAP, for lower bounds.
    join_radius_m: f64,
    /// Table 1 sector axes of the landing heading.
    axes: Table1Axes,
}

impl CircuitTarget {
    /// The target for landing on heading `landing_heading_rad` at `iap` (elevation
    /// `elevation_m`) with `circuit`; join points through method §10, eq 60 (corrected).
    pub fn new(
        site_index: usize,
        iap: Vec2,
        landing_heading_rad: f64,
        elevation_m: f64,
        circuit: &Circuit,
    ) -> Self {
        let joins = SECTORS.map(|(dir, leg)| {
            let (p, h) = circuit.point(leg.key_point(), dir);
            (to_world(iap, landing_heading_rad, p), elevation_m + h)
        });
        Self::from_joins(site_index, iap, landing_heading_rad, elevation_m, joins)
    }

    /// A target from join points already placed in the world (e.g. converted from latitude and
    /// longitude into a tile's frame), in the order anticlockwise final, anticlockwise base,
    /// anticlockwise downwind, clockwise downwind, clockwise base; altitudes AMSL.
    pub fn from_joins(
        site_index: usize,
        iap: Vec2,
        landing_heading_rad: f64,
        elevation_m: f64,
        joins: [(Vec2, f64); 5],
    ) -> Self {
        let min_join_alt_m = joins.iter().map(|j| j.1).fold(f64::INFINITY, f64::min);
        let join_radius_m = joins.iter().map(|j| (j.0 - iap).norm()).fold(0.0, f64::max);
        CircuitTarget {
            site_index,
            iap,
            landing_heading_rad,
            elevation_m,
            joins,
            min_join_alt_m,
            join_radius_m,
            axes: Table1Axes::new(landing_heading_rad),
        }
    }

    /// The join points in [`CircuitTarget::from_joins`] order.
    pub fn joins(&self) -> &[(Vec2, f64); 5] {
        &self.joins
    }

    /// The largest distance of a join point from the aiming point (m): the radius of the circuit
    /// area (no key point lies farther out than the downwind and base joins).
    pub fn join_radius_m(&self) -> f64 {
        self.join_radius_m
    }

    /// The join points still flown after joining `leg` of the `direction` circuit, in flying
    /// order, with their altitudes: downwind → DW, EB1, DH2; base → EB1, DH2; final → DH2.
    pub fn joins_from(&self, direction: CircuitDirection, leg: JoinLeg) -> Vec<(Vec2, f64)> {
        let (downwind, base) = match direction {
            CircuitDirection::Anticlockwise => (2, 1),
            CircuitDirection::Clockwise => (3, 4),
        };
        let order: &[usize] = match leg {
            JoinLeg::Downwind => &[downwind, base, 0],
            JoinLeg::Base => &[base, 0],
            JoinLeg::Final => &[0],
        };
        order.iter().map(|&k| self.joins[k]).collect()
    }

    /// The Table 1 join for an aircraft at `p`: (direction, leg, point, altitude AMSL).
    pub fn join_for(&self, p: Vec2) -> (CircuitDirection, JoinLeg, Vec2, f64) {
        let (k, dir, leg) = self.axes.sector(p - self.iap);
        (dir, leg, self.joins[k].0, self.joins[k].1)
    }

    /// The index of the join [`CircuitTarget::join_for`] picks for `p` in [`CircuitTarget::joins`]
    /// order.
    pub fn join_index_for(&self, p: Vec2) -> usize {
        self.axes.sector(p - self.iap).0
    }

    /// A lower bound on the required altitude from `p` for this target: the lowest join
    /// altitude plus the distance to the nearest possible join point over the table's largest
    /// ground distance per height.
    pub fn lower_bound_alt_m(&self, p: Vec2, opts: &ReachHeightOptions, g_max: f64) -> f64 {
        let d = ((p - self.iap).norm() - self.join_radius_m).max(0.0);
        self.min_join_alt_m + opts.arrival_margin_m + opts.distance_factor * d / g_max
    }
}

/// Margins and the turn allowance of the field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachHeightOptions {
    /// Height added to the join altitude (m).
    pub arrival_margin_m: f64,
    /// Factor ≥ 1 on the ground distance to the join point.
    pub distance_factor: f64,
    /// Heading change allowed before the straight glide (radians ≥ 0; 0 = already on track).
    pub turn_allowance_rad: f64,
}

impl Default for ReachHeightOptions {
    /// No margin, no turn: the bare definition.
    fn default() -> Self {
        ReachHeightOptions {
            arrival_margin_m: 0.0,
            distance_factor: 1.0,
            turn_allowance_rad: 0.0,
        }
    }
}

/// The reachable height at a point and the landing that achieves it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachHeight {
    /// Minimum altitude AMSL (m).
    pub required_alt_m: f64,
    /// Index of the target in the slice given to [`reach_height`].
    pub target_index: usize,
    /// Circuit direction joined.
    pub direction: CircuitDirection,
    /// Leg joined.
    pub leg: JoinLeg,
    /// Join point, world metres.
    pub join: Vec2,
    /// Join altitude AMSL (m), without the arrival margin.
    pub join_alt_m: f64,
}

/// The required altitude at `p` for one target (`None` if the glide table cannot cover it).
pub fn required_alt_for(
    target: &CircuitTarget,
    p: Vec2,
    table: &GlideTable,
    opts: &ReachHeightOptions,
) -> Option<(f64, CircuitDirection, JoinLeg, Vec2, f64)> {
    let (dir, leg, join, join_alt_m) = target.join_for(p);
    let h = required_alt_via(p, join, join_alt_m, table, opts)?;
    Some((h, dir, leg, join, join_alt_m))
}

/// The required altitude at `p` to glide to `join` (altitude `join_alt_m` AMSL): table inverse
/// plus margins and the turn allowance (module docs).
fn required_alt_via(
    p: Vec2,
    join: Vec2,
    join_alt_m: f64,
    table: &GlideTable,
    opts: &ReachHeightOptions,
) -> Option<f64> {
    let to_join = join - p;
    let h = table.start_alt_m(
        to_join.bearing(),
        join_alt_m + opts.arrival_margin_m,
        opts.distance_factor * to_join.norm(),
    )?;
    Some(h + opts.turn_allowance_rad * table.turn_loss_m_per_rad(h))
}

/// The reachable height at `p` over `targets` (the minimum over them), skipping targets whose
/// lower bound cannot beat the best found or `cap_alt_m`. `hint` is tried first (the previous
/// pixel's winner makes the bound tight at once). `None` if nothing is reachable at or below
/// the cap.
pub fn reach_height(
    p: Vec2,
    targets: &[CircuitTarget],
    table: &GlideTable,
    opts: &ReachHeightOptions,
    cap_alt_m: f64,
    hint: Option<usize>,
) -> Option<ReachHeight> {
    let g_max = table.g_max();
    if g_max <= 0.0 {
        return None;
    }
    let mut best: Option<ReachHeight> = None;
    let mut bound = cap_alt_m;
    let consider = |i: usize, best: &mut Option<ReachHeight>, bound: &mut f64| {
        let t = &targets[i];
        if t.lower_bound_alt_m(p, opts, g_max) > *bound {
            return;
        }
        // Tighter bound at the Table 1 join itself before the table lookup.
        let (direction, leg, join, join_alt_m) = t.join_for(p);
        let d = opts.distance_factor * (join - p).norm();
        if join_alt_m + opts.arrival_margin_m + d / g_max > *bound {
            return;
        }
        let Some(h) = required_alt_via(p, join, join_alt_m, table, opts) else {
            return;
        };
        if h <= *bound {
            *bound = h;
            *best = Some(ReachHeight {
                required_alt_m: h,
                target_index: i,
                direction,
                leg,
                join,
                join_alt_m,
            });
        }
    };
    if let Some(i) = hint.filter(|&i| i < targets.len()) {
        consider(i, &mut best, &mut bound);
    }
    for i in 0..targets.len() {
        if Some(i) != hint {
            consider(i, &mut best, &mut bound);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::glide_table::TableGrid;
    use proptest::prelude::*;

    /// C182 best glide (method §3): V_io (EAS) and L/D.
    const V_IO: f64 = 46.1150;
    const G: f64 = 13.3731;

    fn circuit() -> Circuit {
        Circuit::at_bank(V_IO, G, 1.0, 45f64.to_radians()).unwrap()
    }

    fn still_table() -> GlideTable {
        GlideTable::from_integrand(TableGrid::standard(), |_, _| Some(G)).unwrap()
    }

    #[test]
    fn still_air_single_site_is_the_analytic_cone() {
        // Site at the origin, 93 m elevation, landing 270° (method §12 EMA-like).
        let c = circuit();
        let heading = 270f64.to_radians();
        let t = CircuitTarget::new(0, Vec2::ZERO, heading, 93.0, &c);
        let table = still_table();
        let opts = ReachHeightOptions::default();
        for i in 0..400 {
            let a = i as f64 * 0.7371;
            let r = 300.0 + 97.3 * i as f64;
            let p = Vec2::new(r * a.sin(), r * a.cos());
            let j = c.join(Vec2::ZERO, heading, p);
            let cone = 93.0 + j.height_m + (j.point - p).norm() / G;
            let got = reach_height(p, std::slice::from_ref(&t), &table, &opts, 1e5, None).unwrap();
            assert!(
                (got.required_alt_m - cone).abs() < 1e-6,
                "p {p:?}: {} vs {cone}",
                got.required_alt_m
            );
            assert_eq!((got.leg, got.join), (j.leg, j.point));
        }
    }

    #[test]
    fn table1_axes_agree_with_select_join_away_from_the_boundaries() {
        use crate::manoeuvre::circuit::{relative_bearing, select_join};
        let mut checked = 0;
        for k in 0..20_000 {
            let heading = 0.618_034 * k as f64;
            let a = 0.001_357 * k as f64;
            let iap = Vec2::new(-300.0, 1200.0);
            let p = iap + Vec2::heading(a) * (10.0 + (k % 53) as f64 * 700.0);
            let beta = relative_bearing(iap, heading, p).to_degrees();
            if [0.0, 30.0, 120.0, 180.0, 240.0, 330.0, 360.0]
                .iter()
                .any(|edge| (beta - edge).abs() < 1e-6)
            {
                continue;
            }
            let (_, dir, leg) = Table1Axes::new(heading).sector(p - iap);
            assert_eq!((dir, leg), select_join(beta.to_radians()), "beta {beta}");
            checked += 1;
        }
        assert!(checked > 19_900);
    }

    #[test]
    fn due_north_of_a_runway_27_joins_clockwise_base_at_1000_ft() {
        // method §12 EMA scenario: 6000 m north of the IAP, Ψ_L = 270° ⇒ β_rel = 270° ⇒ cEB1,
        // offset (+2038.1 E, +1288.9 N) at 45°, h_J = 93 + 304.8 = 397.8 m.
        let t = CircuitTarget::new(0, Vec2::ZERO, 270f64.to_radians(), 93.0, &circuit());
        let r = reach_height(
            Vec2::new(0.0, 6000.0),
            &[t],
            &still_table(),
            &ReachHeightOptions::default(),
            1e5,
            None,
        )
        .unwrap();
        assert_eq!(
            (r.direction, r.leg),
            (CircuitDirection::Clockwise, JoinLeg::Base)
        );
        assert!(
            (r.join.x - 2038.1).abs() < 0.1 && (r.join.y - 1288.9).abs() < 0.1,
            "{:?}",
            r.join
        );
        let d = (r.join - Vec2::new(0.0, 6000.0)).norm();
        assert!((r.required_alt_m - (397.8 + d / G)).abs() < 1e-6);
    }

    #[test]
    fn margins_and_turn_allowance_add_up() {
        let t = CircuitTarget::new(0, Vec2::ZERO, 0.0, 0.0, &circuit());
        let table = still_table().with_turn_table(|_| 40.0);
        let p = Vec2::new(-9000.0, 3000.0);
        let bare = reach_height(
            p,
            std::slice::from_ref(&t),
            &table,
            &ReachHeightOptions::default(),
            1e5,
            None,
        )
        .unwrap();
        let opts = ReachHeightOptions {
            arrival_margin_m: 100.0,
            distance_factor: 1.1,
            turn_allowance_rad: 0.5,
        };
        let m = reach_height(p, &[t], &table, &opts, 1e5, None).unwrap();
        let d = (bare.join - p).norm();
        let expect = bare.join_alt_m + 100.0 + 1.1 * d / G + 0.5 * 40.0;
        assert!((m.required_alt_m - expect).abs() < 1e-6);
    }

    #[test]
    fn above_the_cap_is_unreachable() {
        let t = CircuitTarget::new(0, Vec2::ZERO, 0.0, 0.0, &circuit());
        let p = Vec2::new(0.0, -60_000.0);
        assert!(reach_height(
            p,
            &[t],
            &still_table(),
            &ReachHeightOptions::default(),
            3000.0,
            None
        )
        .is_none());
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]
        /// Pruning by lower bounds never changes the answer: it equals the brute-force minimum.
        #[test]
        fn pruned_minimum_equals_brute_force(
            sites in proptest::collection::vec((-30e3f64..30e3, -30e3f64..30e3, 0f64..std::f64::consts::TAU, 0f64..800.0), 1..25),
            px in -40e3f64..40e3, py in -40e3f64..40e3, hint in 0usize..30,
        ) {
            let c = circuit();
            // A headwind-ish, bearing-dependent table so the bound is not exact.
            let table = GlideTable::from_integrand(TableGrid::standard(), |chi, _| Some(G * (1.0 + 0.2 * chi.cos()))).unwrap();
            let targets: Vec<_> = sites.iter().enumerate()
                .map(|(i, &(x, y, h, z))| CircuitTarget::new(i, Vec2::new(x, y), h, z, &c)).collect();
            let p = Vec2::new(px, py);
            let opts = ReachHeightOptions::default();
            let brute = targets.iter()
                .filter_map(|t| required_alt_for(t, p, &table, &opts).map(|r| r.0))
                .filter(|h| *h <= 4000.0)
                .fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.min(h))));
            let fast = reach_height(p, &targets, &table, &opts, 4000.0, Some(hint)).map(|r| r.required_alt_m);
            prop_assert_eq!(fast, brute);
        }
    }
}
