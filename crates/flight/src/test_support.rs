//! Test fixtures: the shipped Cessna 182 (`data/aircraft/c182.toml`: the paper's Table 2 geometry,
//! method §2, and the POH speed limits), one definition for the core's unit tests and, through
//! the `test-support` feature, the main crate's tests and benches (which check that the profile
//! it loads is exactly this polar), with the descents, wind profiles and exact-glide oracle the
//! tests share. Not compiled into normal builds.

use crate::aero::atmosphere::Atmosphere;
use crate::aero::physics::Physics;
use crate::aero::polar::{Polar, PolarGeometry, SpeedLimits};
use crate::aero::speed_to_fly::SpeedPolicy;
use crate::aero::wind::{Wind, WindKnot, WindProfile};
use crate::manoeuvre::circuit::Circuit;
use crate::manoeuvre::descent::Descent;
use crate::manoeuvre::glide::{glide, GlideSettings, Hold};
use crate::manoeuvre::turn::TurnModel;
use crate::reach::terrain::{check_path, PathPlan, TerrainSettings};
use crate::reach::{ReachQuery, ReachResult, TerrainCheck, CIRCUIT_SIGMA_HEIGHT_M};
use crate::terrain::{Cell, GridGeometry, TerrainGrid};
use crate::Vec2;

/// Paper Table 2 (method §2): A = 1.758145e-5 s²/m², B = 79.5104 m²/s²; V_io = 46.115 m/s
/// EAS, L/D 13.373.
pub const C182_GEOMETRY: PolarGeometry = PolarGeometry {
    cd0: 0.0245,
    wing_area_m2: 16.16,
    aspect_ratio: 7.48,
    k: 1.3408,
    weight_n: 13793.0,
};

/// POH limits: clean stall 56 KCAS, V_NE 175 KIAS.
pub const C182_LIMITS: SpeedLimits = SpeedLimits {
    stall_eas_mps: 28.81,
    never_exceed_eas_mps: 90.03,
};

/// The profile's default bank, degrees (no roll rate: instant bank).
pub const C182_DEFAULT_BANK_DEG: f64 = 45.0;

/// The C182 polar of the shipped profile.
pub fn c182() -> Polar {
    Polar::from_geometry(&C182_GEOMETRY, C182_LIMITS).expect("the C182 fixture is a valid polar")
}

/// The C182 descent the table tests build their tables for: default turn model, ISA, the
/// optimal speed policy, in `wind` with `physics`.
pub fn c182_descent(wind: Wind, physics: Physics) -> Descent {
    Descent {
        polar: c182(),
        wind,
        turn_model: TurnModel::default(),
        atmosphere: Atmosphere::Isa,
        policy: SpeedPolicy::Optimal,
        physics,
    }
}

/// The C182 descent of the paper's own figures (method §6): an instant bank of `bank_deg`, the
/// small-angle physics, in `atmosphere` with `policy` and `wind`.
pub fn c182_small_angle(
    atmosphere: Atmosphere,
    policy: SpeedPolicy,
    wind: Wind,
    bank_deg: f64,
) -> Descent {
    Descent {
        turn_model: TurnModel::instant(bank_deg.to_radians()),
        atmosphere,
        policy,
        ..c182_descent(wind, Physics::SmallAngle)
    }
}

/// A wind profile from its knots: (altitude AMSL m, direction the wind blows from in degrees,
/// speed m/s).
pub fn profile(knots: &[(f64, f64, f64)]) -> WindProfile {
    let knots: Vec<WindKnot> = knots
        .iter()
        .map(|&(alt_m, from_deg, speed_mps)| WindKnot {
            alt_m,
            from_rad: from_deg.to_radians(),
            speed_mps,
        })
        .collect();
    WindProfile::new(&knots).expect("the profile fixture is valid")
}

/// The exact start altitude (m) of the flat glide that covers `distance_m` along `track_rad` and
/// arrives at `alt_to_m` (ISA, optimal speeds, `physics`): bisection on altitude with the exact
/// straight glide [`glide`] on the track (method §14.2), the oracle the tables are tested against.
pub fn exact_start_alt_m(
    polar: &Polar,
    wind: &Wind,
    physics: Physics,
    track_rad: f64,
    alt_to_m: f64,
    distance_m: f64,
) -> f64 {
    let settings = GlideSettings {
        policy: SpeedPolicy::Optimal,
        atmosphere: Atmosphere::Isa,
        physics,
    };
    let covered = |h: f64| {
        glide(polar, wind, Hold::Track(track_rad), h, alt_to_m, &settings)
            .map_or(0.0, |g| g.ground.norm())
    };
    let (mut lo, mut hi) = (alt_to_m, alt_to_m + 1.0);
    while covered(hi) < distance_m {
        hi = alt_to_m + 2.0 * (hi - alt_to_m);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) < distance_m {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Each result's terrain verdict keyed by (site index, landing heading bits), sorted: the form
/// the terrain check's tests compare.
pub type TerrainVerdicts = Vec<(usize, u64, Option<TerrainCheck>)>;

/// The verdicts `results` carry (after `check_reach_terrain`), as [`TerrainVerdicts`].
pub fn terrain_verdicts(results: &[ReachResult]) -> TerrainVerdicts {
    let mut out: TerrainVerdicts = results
        .iter()
        .map(|r| {
            let heading = r.option.landing_heading_rad.to_bits();
            (r.option.site_index, heading, r.terrain)
        })
        .collect();
    out.sort_by_key(|v| (v.0, v.1));
    out
}

/// The reference the terrain check's branch and bound must equal (method §14.11, eq 94): every
/// result's flown path with all its glide altitudes taken, checked cell by cell by
/// [`check_path`], as [`TerrainVerdicts`].
pub fn terrain_full_walk<G: TerrainGrid>(
    d: &Descent,
    q: &ReachQuery,
    results: &[ReachResult],
    grid: &G,
    settings: &TerrainSettings,
) -> TerrainVerdicts {
    let delayed = d
        .delay(q.start, q.delay_s, f64::NEG_INFINITY)
        .expect("the reference's delay is flown");
    let turns = d
        .turn_paths(delayed)
        .expect("the reference's turns are flown");
    let mut out: TerrainVerdicts = results
        .iter()
        .map(|r| {
            let sigma = d
                .atmosphere
                .sigma(r.option.elevation_m + CIRCUIT_SIGMA_HEIGHT_M);
            let circuit = Circuit::flown(&d.polar, &q.circuit_speeds, sigma, q.circuit_bank_rad)
                .expect("the reference's circuit is flown");
            let check = PathPlan::new(d, q, delayed, &turns, &circuit, r)
                .and_then(|plan| plan.map(|p| p.flown(d)).transpose())
                .expect("the reference's path is flown")
                .map(|p| check_path(grid, &p, settings).expect("the reference's walk reads"));
            let heading = r.option.landing_heading_rad.to_bits();
            (r.option.site_index, heading, check)
        })
        .collect();
    out.sort_by_key(|v| (v.0, v.1));
    out
}

/// A synthetic terrain: heights `f(p)` at the posts of `geometry`, unknown beyond |x|, |y| ≤
/// `extent` and inside the `hole` (centre, radius m); a known cell's top is its highest corner,
/// so the brute-force checks see exactly what the walk sees.
pub struct PostField<F: Fn(Vec2) -> f64> {
    /// Where the posts are.
    pub geometry: GridGeometry,
    /// Half-width of the known square about the origin (m).
    pub extent: f64,
    /// A nodata hole, if any.
    pub hole: Option<(Vec2, f64)>,
    /// The box outside which every cell is unknown, if declared ([`TerrainGrid::known_cells`]).
    pub known_cells: Option<(Cell, Cell)>,
    /// The height at a post (m).
    pub f: F,
}

impl<F: Fn(Vec2) -> f64> TerrainGrid for PostField<F> {
    type Error = std::convert::Infallible;
    fn geometry(&self) -> GridGeometry {
        self.geometry
    }
    fn cell_top_m(&self, cell: Cell) -> Result<Option<f64>, Self::Error> {
        let mut top = f64::NEG_INFINITY;
        for (dc, dr) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let p = self
                .geometry
                .position((cell.col + dc) as f64, (cell.row + dr) as f64);
            let in_hole = self.hole.is_some_and(|(c, r)| (p - c).norm() < r);
            if p.x.abs() > self.extent || p.y.abs() > self.extent || in_hole {
                return Ok(None);
            }
            top = top.max((self.f)(p));
        }
        Ok(Some(top))
    }
    fn known_cells(&self) -> Option<(Cell, Cell)> {
        self.known_cells
    }
}
