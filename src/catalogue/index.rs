//! The in-memory spatial index over the sites' aiming points (rstar R-tree), built from the store
//! at start-up and then immutable: share it as `Arc<SiteIndex>` and swap in a rebuilt one after
//! an import.
//!
//! Points are stored as their surface normals, unit vectors (x, y, z) from the geodetic latitude
//! and longitude, so the index has no antimeridian or pole seams. Distances are WGS84 geodesics,
//! bounded below by the angle ψ = 2·asin(c/2) between the normals (chord c):
//! s ≥ [`MIN_RADIUS_OF_CURVATURE_M`]·ψ. A radius query takes the chord ball of that bound and
//! keeps the hits within the radius; k-nearest walks the normals in chord order and stops once the
//! bound passes the k-th geodesic found. Both are exact.

use rstar::primitives::GeomWithData;
use rstar::RTree;

use super::site::{Site, SiteKind};
use crate::geodesy::{distance_m, LatLon, MAX_RADIUS_OF_CURVATURE_M, MIN_RADIUS_OF_CURVATURE_M};

type Entry = GeomWithData<[f64; 3], usize>;

fn unit_vector(p: LatLon) -> [f64; 3] {
    let (lat, lon) = (p.lat_deg.to_radians(), p.lon_deg.to_radians());
    [lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()]
}

/// The squared chord between normals that holds every point within `radius_m` (geodesic): the
/// normal-angle bound of the module doc, padded by a relative 1e-12 against rounding.
fn chord_ball(radius_m: f64) -> f64 {
    let half_angle =
        (radius_m.max(0.0) / (2.0 * MIN_RADIUS_OF_CURVATURE_M)).min(std::f64::consts::FRAC_PI_2);
    let chord = 2.0 * half_angle.sin();
    chord * chord * (1.0 + 1e-12)
}

/// A site found by a query, with its geodesic distance from the query point.
#[derive(Debug, Clone, Copy)]
pub struct Hit<'a> {
    /// The site.
    pub site: &'a Site,
    /// Its position in [`SiteIndex::sites`].
    pub index: usize,
    /// Geodesic (WGS84) distance from the query point to the aiming point (m).
    pub distance_m: f64,
}

/// A site found by [`SiteIndex::walk_within_radius`]: within the radius, its geodesic distance
/// computed only when asked.
#[derive(Debug, Clone, Copy)]
pub struct Near<'a> {
    /// The site.
    pub site: &'a Site,
    /// Its position in [`SiteIndex::sites`].
    pub index: usize,
    centre: LatLon,
}

impl Near<'_> {
    /// Geodesic (WGS84) distance from the query point to the aiming point (m).
    pub fn distance_m(&self) -> f64 {
        distance_m(self.centre, self.site.aiming_point())
    }
}

/// Which sites a query returns.
#[derive(Debug, Clone, Copy, Default)]
pub struct SiteFilter {
    /// Include water landing areas.
    pub include_water: bool,
    /// Include sites of closed aerodromes.
    pub include_closed: bool,
}

impl SiteFilter {
    /// Whether `site` passes.
    pub fn accepts(&self, site: &Site) -> bool {
        (self.include_water || site.kind != SiteKind::Water)
            && (self.include_closed || !site.closed)
    }
}

/// An immutable R-tree over the aiming points of a set of sites.
#[derive(Debug)]
pub struct SiteIndex {
    sites: Vec<Site>,
    tree: RTree<Entry>,
}

impl SiteIndex {
    /// Bulk-load the index (O(n log n)).
    pub fn build(sites: Vec<Site>) -> Self {
        let entries = sites
            .iter()
            .enumerate()
            .map(|(i, s)| Entry::new(unit_vector(s.aiming_point()), i))
            .collect();
        SiteIndex {
            tree: RTree::bulk_load(entries),
            sites,
        }
    }

    /// All indexed sites.
    pub fn sites(&self) -> &[Site] {
        &self.sites
    }

    /// Number of sites.
    pub fn len(&self) -> usize {
        self.sites.len()
    }

    /// True when no site is indexed.
    pub fn is_empty(&self) -> bool {
        self.sites.is_empty()
    }

    /// A site by catalogue id (linear scan; ids are for `show`, not hot paths).
    pub fn get(&self, id: &str) -> Option<&Site> {
        self.sites.iter().find(|s| s.id == id)
    }

    fn hit(&self, index: usize, from: LatLon) -> Hit<'_> {
        let site = &self.sites[index];
        Hit {
            site,
            index,
            distance_m: distance_m(from, site.aiming_point()),
        }
    }

    /// Sites whose aiming point lies within `radius_m` (geodesic) of `centre`, nearest first.
    pub fn within_radius(&self, centre: LatLon, radius_m: f64, filter: SiteFilter) -> Vec<Hit<'_>> {
        let mut hits: Vec<Hit<'_>> = self
            .tree
            .locate_within_distance(unit_vector(centre), chord_ball(radius_m))
            .filter(|e| filter.accepts(&self.sites[e.data]))
            .map(|e| self.hit(e.data, centre))
            .filter(|h| h.distance_m <= radius_m)
            .collect();
        hits.sort_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
        hits
    }

    /// The same sites as [`SiteIndex::within_radius`], found lazily in order of the angle ψ
    /// between the normals (near, not exactly, geodesic order): a caller that stops early (a query
    /// refused for its cost) pays only for the sites it took. A site with
    /// [`MAX_RADIUS_OF_CURVATURE_M`]·ψ within the radius is inside without a geodesic (module doc);
    /// only those in the band between the two bounds are decided by one.
    pub fn walk_within_radius(
        &self,
        centre: LatLon,
        radius_m: f64,
        filter: SiteFilter,
    ) -> impl Iterator<Item = Near<'_>> + '_ {
        let ball = chord_ball(radius_m);
        self.tree
            .nearest_neighbor_iter_with_distance_2(unit_vector(centre))
            .take_while(move |(_, chord2)| *chord2 <= ball)
            .filter(move |(e, _)| filter.accepts(&self.sites[e.data]))
            .filter(move |(e, chord2)| {
                let psi = 2.0 * (0.5 * chord2.sqrt()).min(1.0).asin();
                MAX_RADIUS_OF_CURVATURE_M * psi * (1.0 + 1e-9) <= radius_m
                    || distance_m(centre, self.sites[e.data].aiming_point()) <= radius_m
            })
            .map(move |(e, _)| Near {
                site: &self.sites[e.data],
                index: e.data,
                centre,
            })
    }

    /// The `k` sites nearest to `centre` (geodesic) that pass `filter`, nearest first.
    pub fn nearest(&self, centre: LatLon, k: usize, filter: SiteFilter) -> Vec<Hit<'_>> {
        let mut best: Vec<Hit<'_>> = Vec::with_capacity(k.min(self.sites.len()) + 1);
        if k == 0 {
            return best;
        }
        for (e, chord2) in self
            .tree
            .nearest_neighbor_iter_with_distance_2(unit_vector(centre))
        {
            // Every later site is at least the normal-angle bound away (module doc).
            let bound_m = MIN_RADIUS_OF_CURVATURE_M * 2.0 * (0.5 * chord2.sqrt()).min(1.0).asin();
            if best.len() == k && bound_m * (1.0 - 1e-12) > best[k - 1].distance_m {
                break;
            }
            if !filter.accepts(&self.sites[e.data]) {
                continue;
            }
            let hit = self.hit(e.data, centre);
            let at = best.partition_point(|h| h.distance_m <= hit.distance_m);
            if at < k {
                best.insert(at, hit);
                best.truncate(k);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catalogue::site::test_field;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn site_at(i: usize, p: LatLon, kind: SiteKind) -> Site {
        Site {
            kind,
            ..test_field(i, p, 1.0, 600.0)
        }
    }

    fn config() -> Config {
        Config {
            cases: 48,
            rng_seed: RngSeed::Fixed(0x5eed_0004),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// Points clustered around the query so radius queries are not trivially empty; latitudes
    /// up to ±89.9° and longitudes across the antimeridian.
    fn scene() -> impl Strategy<Value = (LatLon, Vec<LatLon>, f64)> {
        (-89.0..89.0f64, -180.0..180.0f64).prop_flat_map(|(lat, lon)| {
            let pts =
                prop::collection::vec((-1.5..1.5f64, -3.0..3.0f64), 1..200).prop_map(move |d| {
                    d.into_iter()
                        .map(|(dlat, dlon)| {
                            let l = (lon + dlon + 540.0).rem_euclid(360.0) - 180.0;
                            LatLon::new((lat + dlat).clamp(-89.9, 89.9), l)
                        })
                        .collect::<Vec<_>>()
                });
            (Just(LatLon::new(lat, lon)), pts, 1_000.0..300_000.0f64)
        })
    }

    proptest! {
        #![proptest_config(config())]

        #[test]
        fn radius_and_nearest_match_brute_force((centre, pts, radius_m) in scene()) {
            let sites: Vec<Site> = pts
                .iter()
                .enumerate()
                .map(|(i, p)| site_at(i, *p, if i % 7 == 0 { SiteKind::Water } else { SiteKind::Runway }))
                .collect();
            let index = SiteIndex::build(sites);
            let dist: Vec<f64> = index.sites().iter().map(|s| distance_m(centre, s.aiming_point())).collect();
            let filter = SiteFilter::default();
            let mut want: Vec<usize> = (0..dist.len())
                .filter(|&i| dist[i] <= radius_m && filter.accepts(&index.sites()[i]))
                .collect();
            want.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
            let got: Vec<usize> = index.within_radius(centre, radius_m, filter).iter().map(|h| h.index).collect();
            prop_assert_eq!(&got, &want);
            let mut walked: Vec<Near<'_>> = index.walk_within_radius(centre, radius_m, filter).collect();
            walked.sort_by(|a, b| a.distance_m().total_cmp(&b.distance_m()));
            prop_assert_eq!(walked.iter().map(|h| h.index).collect::<Vec<_>>(), want.clone());

            let everything = SiteFilter { include_water: true, include_closed: true };
            let mut order: Vec<usize> = (0..dist.len()).collect();
            order.sort_by(|&a, &b| dist[a].total_cmp(&dist[b]));
            let k = 5.min(order.len());
            let nearest = index.nearest(centre, k, everything);
            prop_assert_eq!(nearest.len(), k);
            for (h, &i) in nearest.iter().zip(&order) {
                prop_assert!((h.distance_m - dist[i]).abs() < 1e-6);
            }
        }
    }
}
