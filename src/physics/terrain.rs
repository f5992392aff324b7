//! The terrain: a plane through the world origin with a slope and a
//! downhill direction, the craters in its soil and the rocks on it.
//!
//! Rocks are rigid spherical caps standing on the plane, placed in the
//! plane's own coordinates (`xy` along the downhill direction and across
//! it, `z` the height above the plane): a cap of base diameter `D` and
//! height `h` is the part above the plane of a sphere of radius
//! `ρ = (D²/4 + h²)/(2h)` centred `ρ − h` below it. A pad on a rock meets
//! a rigid surface with the rock's own friction; the soil law applies
//! elsewhere ([`Terrain::rock_contact`]). Sampled rock populations follow
//! the landing-site statistics of Golombek and Rapp (1997), see
//! [`rocks`].
//!
//! Craters are bowls in the soil: a spherical cap `h` deep below its rim
//! crest at radius `R = D/2`, the crest `h_r` above the plane, and a rim
//! falling off outside as `h_r (1 − s)²` over `R ≤ r ≤ 1.5 R`
//! (`s = (r − R)/(R/2)`; an assumption of this tool for the ejecta rim).
//! Overlapping craters add. The soil law acts along the bowl's local
//! normal ([`Terrain::soil_surface`]); sampled populations follow a
//! cumulative size-frequency law, see [`craters`].

/// Distance, m, from a rock's or a crater's centre within which its radial
/// direction is undefined (the normal or gradient there is taken as none).
const AT_CENTRE_M: f64 = 1e-12;

pub mod craters;
pub mod rocks;

use nalgebra::{Vector2, Vector3};
use rand::{Rng, RngExt as _};
use rand_distr::{Distribution, Poisson};

/// A Poisson number of features with mean `mean` (none for a mean of
/// zero).
fn poisson_count(mean: f64, rng: &mut impl Rng) -> usize {
    if mean > 0.0 {
        Poisson::new(mean)
            .map(|p| p.sample(rng) as usize)
            .unwrap_or(0)
    } else {
        0
    }
}

/// A point uniform in the disc of `radius` about the origin.
fn uniform_in_disc(radius: f64, rng: &mut impl Rng) -> Vector2<f64> {
    let r = radius * rng.random::<f64>().sqrt();
    let t = std::f64::consts::TAU * rng.random::<f64>();
    Vector2::new(r * t.cos(), r * t.sin())
}

/// Terrain plane through the world origin, and its rocks.
#[derive(Debug, Clone, Default)]
pub struct Terrain {
    /// Slope, rad.
    pub slope_rad: f64,
    /// Downhill azimuth in the reference frame, rad.
    pub downhill_azimuth_rad: f64,
    /// Rocks on the plane.
    pub rocks: Vec<Rock>,
    /// Craters in the soil.
    pub craters: Vec<Crater>,
    /// Coulomb friction between a footpad and rock.
    pub rock_friction_coefficient: f64,
    /// How many of `rocks` [`Terrain::index_rocks`] sorted (by their
    /// downhill coordinate), and the largest base radius among them, m:
    /// a pad's query then scans only the rocks within reach.
    pub(crate) indexed: (usize, f64),
}

/// A rock: a rigid spherical cap standing on the terrain plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rock {
    /// Centre of its base in plane coordinates (downhill, across), m.
    pub xy_m: Vector2<f64>,
    /// Base diameter D, m.
    pub diameter_m: f64,
    /// Height h above the plane, m.
    pub height_m: f64,
}

/// A crater: a bowl in the soil with a raised rim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crater {
    /// Centre in plane coordinates (downhill, across), m.
    pub xy_m: Vector2<f64>,
    /// Rim-crest diameter D, m.
    pub diameter_m: f64,
    /// Depth h of the floor below the rim crest, m.
    pub depth_m: f64,
    /// Height h_r of the rim crest above the plane, m.
    pub rim_height_m: f64,
}

impl Crater {
    /// The surface's height above the plane at distance `r` from the
    /// centre, and its slope `dz/dr`.
    pub fn profile(&self, r: f64) -> (f64, f64) {
        let big = 0.5 * self.diameter_m;
        let (h, hr) = (self.depth_m, self.rim_height_m);
        if r <= big {
            let rho = (big * big + h * h) / (2.0 * h);
            let root = (rho * rho - r * r).sqrt();
            (hr - h + rho - root, r / root)
        } else if r < 1.5 * big {
            let s = (r - big) / (0.5 * big);
            (
                hr * (1.0 - s) * (1.0 - s),
                -2.0 * hr * (1.0 - s) / (0.5 * big),
            )
        } else {
            (0.0, 0.0)
        }
    }
}

impl Rock {
    /// Radius of the rock's sphere, `(D²/4 + h²)/(2h)`, m.
    pub fn sphere_radius_m(&self) -> f64 {
        let a = 0.5 * self.diameter_m;
        (a * a + self.height_m * self.height_m) / (2.0 * self.height_m)
    }

    /// Height of the rock's surface above the plane at `xy`, m (`None`
    /// off its base).
    pub fn top_at(&self, xy: &Vector2<f64>) -> Option<f64> {
        let r2 = (xy - self.xy_m).norm_squared();
        let a = 0.5 * self.diameter_m;
        if r2 >= a * a {
            return None;
        }
        let rho = self.sphere_radius_m();
        Some((rho * rho - r2).sqrt() - (rho - self.height_m))
    }

    /// Penetration of the point `(xy, z)` (plane coordinates) into the
    /// rock, m (negative: its gap), and the rock's outward unit normal
    /// there (plane coordinates), where the nearest point of the sphere is
    /// on the cap (above the plane); `None` otherwise.
    pub fn contact(&self, xy: &Vector2<f64>, z: f64) -> Option<(f64, Vector3<f64>)> {
        let rho = self.sphere_radius_m();
        let centre_z = self.height_m - rho;
        let rel = Vector3::new(xy.x - self.xy_m.x, xy.y - self.xy_m.y, z - centre_z);
        let dist = rel.norm();
        if dist <= AT_CENTRE_M {
            return None;
        }
        let n = rel / dist;
        // The sphere's nearest point must be on the cap, above the plane.
        if centre_z + rho * n.z <= 0.0 {
            return None;
        }
        Some((rho - dist, n))
    }
}

impl Terrain {
    /// Unit surface normal (world): tilted towards downhill.
    pub fn normal(&self) -> Vector3<f64> {
        let (s, c) = self.slope_rad.sin_cos();
        Vector3::new(
            s * self.downhill_azimuth_rad.cos(),
            s * self.downhill_azimuth_rad.sin(),
            c,
        )
    }

    /// The rock the point `(xy, z)` (plane coordinates) meets, if it is
    /// nearer to (or deeper in) a rock than `plane_depth` allows: a pad
    /// above the plane takes the rock it is closer to than to the plane, a
    /// pad in the soil takes a rock once it touches it. Returns the rock's
    /// index, the penetration into it (m) and its normal (plane
    /// coordinates).
    pub fn rock_contact(
        &self,
        xy: &Vector2<f64>,
        z: f64,
        plane_depth: f64,
    ) -> Option<(usize, f64, Vector3<f64>)> {
        let mut best: Option<(usize, f64, Vector3<f64>)> = None;
        // Indexed: only the rocks whose downhill coordinate is within reach.
        let (start, limit) = match self.indexed {
            (n, radius) if n == self.rocks.len() => {
                let reach = radius + z.abs();
                let lo = xy.x - reach;
                (self.rocks.partition_point(|r| r.xy_m.x < lo), xy.x + reach)
            }
            _ => (0, f64::INFINITY),
        };
        for (k, rock) in self.rocks.iter().enumerate().skip(start) {
            if rock.xy_m.x > limit {
                break;
            }
            // Cheap rejection: farther than the rock's base radius plus the
            // height the point is above it.
            let reach = 0.5 * rock.diameter_m + z.abs();
            if (xy - rock.xy_m).norm_squared() > reach * reach {
                continue;
            }
            if let Some((depth, n)) = rock.contact(xy, z) {
                if depth >= plane_depth.min(0.0) && best.is_none_or(|b| depth > b.1) {
                    best = Some((k, depth, n));
                }
            }
        }
        best
    }

    /// Sort the rocks by their downhill coordinate, so that a pad's query
    /// scans only those within reach (call after the rocks change; the
    /// order of the rocks is theirs from then on).
    pub fn index_rocks(&mut self) {
        self.rocks.sort_by(|a, b| a.xy_m.x.total_cmp(&b.xy_m.x));
        let radius = self
            .rocks
            .iter()
            .map(|r| 0.5 * r.diameter_m)
            .fold(0.0, f64::max);
        self.indexed = (self.rocks.len(), radius);
    }

    /// The soil's surface at `xy`: its height above the plane (m) and its
    /// gradient (the craters' bowls and rims; the plane itself elsewhere).
    pub fn soil_surface(&self, xy: &Vector2<f64>) -> (f64, Vector2<f64>) {
        Self::soil_surface_among(&self.craters, xy)
    }

    /// [`Terrain::soil_surface`] of `craters` alone: the same as of every
    /// crater, bit for bit, when the others are all at least their rims'
    /// reach (0.75 D) from `xy`.
    pub fn soil_surface_among<'a>(
        craters: impl IntoIterator<Item = &'a Crater>,
        xy: &Vector2<f64>,
    ) -> (f64, Vector2<f64>) {
        let mut z = 0.0;
        let mut grad = Vector2::zeros();
        for c in craters {
            let d = xy - c.xy_m;
            let (r2, outer) = (d.norm_squared(), 0.75 * c.diameter_m);
            if r2 >= outer * outer {
                continue;
            }
            let r = r2.sqrt();
            let (h, slope) = c.profile(r);
            z += h;
            if r > AT_CENTRE_M {
                grad += d * (slope / r);
            }
        }
        (z, grad)
    }

    /// Height of the ground (the soil's surface or a rock's top) above the
    /// plane at `xy`, m.
    pub fn ground_height(&self, xy: &Vector2<f64>) -> f64 {
        let soil = if self.craters.is_empty() {
            0.0
        } else {
            self.soil_surface(xy).0
        };
        self.rocks_near(xy.x, 0.0)
            .iter()
            .filter_map(|r| r.top_at(xy))
            .fold(soil, f64::max)
    }

    /// The rocks whose base may reach within `reach` of the downhill
    /// coordinate `x` (those whose centre is within `reach` plus the
    /// largest base radius, once indexed; all of them before).
    pub fn rocks_near(&self, x: f64, reach: f64) -> &[Rock] {
        match self.indexed {
            (n, radius) if n == self.rocks.len() => {
                let (lo, hi) = (x - reach - radius, x + reach + radius);
                let start = self.rocks.partition_point(|r| r.xy_m.x < lo);
                let end = self.rocks.partition_point(|r| r.xy_m.x <= hi);
                &self.rocks[start..end.max(start)]
            }
            _ => &self.rocks,
        }
    }

    /// Unit downhill direction in the surface plane (world).
    pub fn downhill(&self) -> Vector3<f64> {
        let (s, c) = self.slope_rad.sin_cos();
        Vector3::new(
            c * self.downhill_azimuth_rad.cos(),
            c * self.downhill_azimuth_rad.sin(),
            -s,
        )
    }
}

/// The surface frame: the plane's unit normal and two in-plane axes
/// (world): downhill, then across.
#[derive(Debug, Clone, Copy, Default)]
pub struct Surface {
    /// Unit normal.
    pub n: Vector3<f64>,
    /// Downhill in-plane axis.
    pub t1: Vector3<f64>,
    /// Across-slope in-plane axis, `n × t1`.
    pub t2: Vector3<f64>,
}

impl Surface {
    /// The frame of `terrain`'s plane.
    pub fn new(terrain: &Terrain) -> Surface {
        let n = terrain.normal();
        let t1 = terrain.downhill();
        Surface {
            n,
            t1,
            t2: n.cross(&t1),
        }
    }
    /// Height of `p` above the surface plane, m.
    pub fn height(&self, p: &Vector3<f64>) -> f64 {
        self.n.dot(p)
    }
    /// In-plane coordinates of `p` (downhill, then across), m.
    pub fn xy(&self, p: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(self.t1.dot(p), self.t2.dot(p))
    }
    /// World vector of in-plane components `v`.
    pub fn world(&self, v: &Vector2<f64>) -> Vector3<f64> {
        self.t1 * v.x + self.t2 * v.y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The indexed rock query (sorted rocks, scanned within reach) finds
    /// the same rock, depth and normal as a scan of every rock, the same
    /// ground height, and every rock within reach.
    #[test]
    fn indexed_rock_query_matches_the_full_scan() {
        let pop = rocks::RockPopulation {
            abundance: 0.2,
            min_diameter_m: 0.1,
            max_diameter_m: 2.0,
            height_ratio: 0.5,
            area_radius_m: 4.0,
        };
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(3);
        let mut terrain = Terrain {
            rocks: pop.sample(&mut rng),
            ..Terrain::default()
        };
        terrain.index_rocks();
        let full = Terrain {
            indexed: (0, 0.0),
            ..terrain.clone()
        };
        assert!(terrain.rocks.len() > 50);
        let mut hits = 0;
        for _ in 0..20_000 {
            let xy = Vector2::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
            let z = rng.random_range(-0.05..0.6);
            let a = terrain.rock_contact(&xy, z, -z);
            assert_eq!(a, full.rock_contact(&xy, z, -z));
            hits += usize::from(a.is_some());
            assert_eq!(terrain.ground_height(&xy), full.ground_height(&xy));
            // Every rock within reach of the point is among the near ones.
            let reach = rng.random_range(0.0..2.0);
            let near = terrain.rocks_near(xy.x, reach);
            for r in &full.rocks {
                if (r.xy_m.x - xy.x).abs() <= reach + 0.5 * r.diameter_m {
                    assert!(near.contains(r), "{r:?} missing within {reach} of {xy:?}");
                }
            }
        }
        assert!(hits > 1000, "{hits}");
    }

    /// The soil's surface over the craters within their rims' reach of a
    /// circle is that over every crater, bit for bit, anywhere in the
    /// circle (the body's clearance watch takes it so).
    #[test]
    fn soil_surface_among_the_craters_near_a_circle_is_the_whole_one() {
        let pop = craters::CraterPopulation {
            density_coefficient: 0.3,
            exponent: 2.0,
            min_diameter_m: 0.5,
            max_diameter_m: 6.0,
            depth_ratio: 0.15,
            rim_height_ratio: 0.04,
            area_radius_m: 8.0,
        };
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        let terrain = Terrain {
            craters: pop.sample(&mut rng),
            ..Terrain::default()
        };
        assert!(terrain.craters.len() > 30, "{}", terrain.craters.len());
        let (mut inside, mut fewer) = (0, 0);
        for _ in 0..2000 {
            let centre = Vector2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let reach = rng.random_range(0.3..3.0);
            let near: Vec<_> = terrain
                .craters
                .iter()
                .filter(|c| (c.xy_m - centre).norm() < reach + 0.75 * c.diameter_m)
                .collect();
            fewer += usize::from(near.len() < terrain.craters.len());
            for _ in 0..20 {
                let (r, a) = (
                    reach * rng.random_range(0.0..=1.0_f64).sqrt(),
                    rng.random_range(0.0..6.3_f64),
                );
                let xy = centre + Vector2::new(a.cos(), a.sin()) * r;
                let (z, g) = terrain.soil_surface(&xy);
                let (zn, gn) = Terrain::soil_surface_among(near.iter().copied(), &xy);
                assert_eq!(
                    (z.to_bits(), g.x.to_bits(), g.y.to_bits()),
                    (zn.to_bits(), gn.x.to_bits(), gn.y.to_bits())
                );
                inside += usize::from(z != 0.0);
            }
        }
        assert!(inside > 5000 && fewer > 1900, "{inside} {fewer}");
    }
}
