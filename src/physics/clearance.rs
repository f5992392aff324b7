//! The body's clearance over the ground: each clearance point's height
//! above the soil or a rock under it, and the underside between the points
//! (their lower convex envelope, `Underside`) over rocks and crater rim
//! crests, with the bounds that let a watch skip what cannot lower the
//! least clearance known ([`body_clearance`]).

use nalgebra::{Matrix3, Vector2, Vector3};

use super::terrain::{Crater, Surface, Terrain};

/// Least `2 d r`, m^2, the law of cosines divides by (a point over a
/// crater's centre).
const MIN_COSINE_DENOMINATOR_M2: f64 = 1e-12;

/// Twice a triangle's area, m^2, below which its three points are in a
/// line and span no plane.
const DEGENERATE_TRIANGLE_M2: f64 = 1e-12;

/// Most body clearance points (the watch keeps them on the stack).
pub const MAX_CLEARANCE_POINTS: usize = 32;

/// Where the body is: its reference point (world, m) and its rotation
/// (body to world).
pub type Pose<'a> = (&'a Vector3<f64>, &'a Matrix3<f64>);

/// The body's least clearance over the ground, m, and the tallest rock
/// under it, m:
///
/// * each clearance point's height above the ground under it (the soil's
///   surface: the plane, or a crater's bowl or rim; or a rock's top);
/// * the underside (`Underside`: the lower convex envelope of the
///   points) over the apex of every rock within the points' circle about
///   the body, so that a rock under the body's centre is found between
///   the points;
/// * the underside over every crater's rim crest under it, at
///   `CREST_SAMPLES` + 1 points of the crest's arc within the points'
///   circle (the bowl rises to the crest and the rim falls from it, so
///   the crest is where the soil stands highest under a level body).
///
/// A rock whose top stays at least the least clearance already known
/// below the lowest point can lower neither a point's clearance nor the
/// underside's, and is skipped, as are the crests when the rims of every
/// crater near the body added stay that far below it. (On the plane the
/// least clearance starts as the lowest point's height, so this skips a
/// rock only once a rock or a crater has lowered it: under a level body
/// every rock within the circle is examined.)
///
/// `known` is a clearance the caller already has (the landing's least so
/// far): a rock or crest that cannot lower the clearance below it is
/// skipped too: a rock by the lowest point and the body's base plane
/// (`BasePlane`) over its apex, a crest by the lowest point and each of
/// its samples by the plane of the underside's face under the sample
/// before or by the underside there, against the soil's highest. The
/// clearance returned is exact when it is below `known`; otherwise it is
/// at least `known` (pass `∞` for the exact clearance).
/// Each skipped contribution is at least the lesser of the clearance then
/// and `known`, so the lesser of the answer and `known` is exact.
pub fn body_clearance(
    points: &[Vector3<f64>],
    (origin, rot): Pose,
    terrain: &Terrain,
    surface: &Surface,
    scratch: &mut ClearanceScratch,
    known: f64,
) -> (f64, f64) {
    let ClearanceScratch {
        underside,
        near,
        base_z,
    } = scratch;
    let n = points.len().min(MAX_CLEARANCE_POINTS);
    let mut at = [(Vector2::zeros(), 0.0); MAX_CLEARANCE_POINTS];
    for (k, p) in points.iter().take(n).enumerate() {
        let p = origin + rot * p;
        at[k] = (surface.xy(&p), surface.height(&p));
    }
    let at = &at[..n];
    if terrain.rocks.is_empty() && terrain.craters.is_empty() {
        return (at.iter().map(|p| p.1).fold(f64::INFINITY, f64::min), 0.0);
    }
    let centre = surface.xy(origin);
    let reach = at
        .iter()
        .map(|(xy, _)| (xy - centre).norm())
        .fold(0.0, f64::max);
    // The craters near the body, listed once (in their order): the others
    // are beyond their rims' reach of every point within the points'
    // circle.
    near.clear();
    near.extend(
        terrain
            .craters
            .iter()
            .enumerate()
            .filter(|(_, c)| (c.xy_m - centre).norm() < reach + 0.75 * c.diameter_m)
            .map(|(k, _)| k),
    );
    let body = Body {
        at,
        centre,
        reach,
        lowest: at.iter().map(|p| p.1).fold(f64::INFINITY, f64::min),
        terrain,
        near,
    };
    // The soil under each point: the plane, or the craters' surface.
    let mut clearance = f64::INFINITY;
    for &(xy, z) in at {
        let soil = if terrain.craters.is_empty() {
            0.0
        } else {
            body.soil_at(&xy)
        };
        clearance = clearance.min(z - soil);
    }
    let base = BasePlane::new(*base_z, (origin, rot), surface);
    let mut built = false;
    let tallest = body.rocks(base, underside, &mut built, &mut clearance, known);
    // The soil stands nowhere higher than the rims of the craters near the
    // body added.
    let rims: f64 = body.near_craters().map(|c| c.rim_height_m).sum();
    if body.lowest - rims >= clearance.min(known) {
        return (clearance, tallest);
    }
    if !built {
        underside.build(at);
    }
    underside.keep_faces(at);
    (body.crests(underside, rims, clearance, known), tallest)
}

/// The body over the ground as the watch sees it: its clearance points
/// (plane coordinates and height), its circle, its lowest point, and the
/// craters near it.
struct Body<'a> {
    at: &'a [(Vector2<f64>, f64)],
    centre: Vector2<f64>,
    reach: f64,
    lowest: f64,
    terrain: &'a Terrain,
    near: &'a [usize],
}

impl Body<'_> {
    fn near_craters(&self) -> impl Iterator<Item = &Crater> + '_ {
        self.near.iter().map(|&k| &self.terrain.craters[k])
    }

    /// The soil's height at `xy` (the plane and the craters near the body).
    fn soil_at(&self, xy: &Vector2<f64>) -> f64 {
        Terrain::soil_surface_among(self.near_craters(), xy).0
    }

    /// The rocks: each point over a rock's top, and the underside (built
    /// once, when a rock needs it) over the apex of each rock under the
    /// body; lowers `clearance`, returns the tallest rock under the body.
    fn rocks(
        &self,
        base: Option<BasePlane>,
        underside: &mut Underside,
        built: &mut bool,
        clearance: &mut f64,
        known: f64,
    ) -> f64 {
        let mut tallest = 0.0_f64;
        for rock in self.terrain.rocks_near(self.centre.x, self.reach) {
            let off_centre = (rock.xy_m - self.centre).norm();
            let under_body = off_centre <= self.reach;
            if under_body {
                tallest = tallest.max(rock.height_m);
            }
            if self.lowest - rock.height_m >= clearance.min(known)
                || off_centre > self.reach + 0.5 * rock.diameter_m
            {
                continue;
            }
            // The points over the rock's top.
            for &(xy, z) in self.at {
                if let Some(top) = rock.top_at(&xy) {
                    *clearance = clearance.min(z - top);
                }
            }
            let least = clearance.min(known);
            if !under_body
                || self.lowest - rock.height_m >= least
                || base.is_some_and(|b| b.at(&rock.xy_m) - rock.height_m - ROUNDING_M >= least)
            {
                continue;
            }
            if !*built {
                underside.build(self.at);
                *built = true;
            }
            *clearance = clearance.min(underside.at(&rock.xy_m) - rock.height_m);
        }
        tallest
    }

    /// A crater's rim crest between the points: its arc within the points'
    /// circle, sampled under the underside (its faces kept); the soil
    /// stands nowhere higher than `rims`. Returns `clearance` lowered.
    fn crests(&self, underside: &Underside, rims: f64, mut clearance: f64, known: f64) -> f64 {
        for crater in self.near_craters() {
            let radius = 0.5 * crater.diameter_m;
            let Some(arc) = CrestArc::new(crater.xy_m, radius, self.centre, self.reach) else {
                continue;
            };
            // The crest stands its rim height above the plane unless another
            // crater's rim or bowl reaches it; the soil on it stands no higher
            // than `highest`.
            let alone = self.near_craters().all(|o| {
                std::ptr::eq(o, crater)
                    || (o.xy_m - crater.xy_m).norm() >= radius + 0.75 * o.diameter_m
            });
            let highest = if alone { crater.rim_height_m } else { rims };
            if self.lowest - highest >= clearance.min(known) {
                continue;
            }
            // The face the last sample was on bounds the underside at the
            // next from below: a sample it holds high enough is skipped.
            let mut face = None;
            for x in arc {
                if let Some(k) = face {
                    let bound = underside.plane(k, &x) - FACE_TOLERANCE_M - ROUNDING_M;
                    if bound - highest >= clearance.min(known) {
                        continue;
                    }
                }
                let (under, on) = underside.at_face(&x);
                face = on.or(face);
                if under.is_finite() && under - highest < clearance.min(known) {
                    let soil = if alone {
                        crater.rim_height_m
                    } else {
                        self.soil_at(&x)
                    };
                    clearance = clearance.min(under - soil);
                }
            }
        }
        clearance
    }
}

/// What the clearance watch rebuilds each step, kept between steps so
/// that it allocates nothing: the underside and the craters near the body
/// (room for every crater of the terrain).
#[derive(Debug, Clone)]
pub struct ClearanceScratch {
    underside: Underside,
    near: Vec<usize>,
    /// The clearance points' least body `z`, m (`∞` with none): the
    /// height of the body's base plane (`BasePlane`).
    base_z: f64,
}

impl ClearanceScratch {
    /// The scratch of a body with clearance `points` (body axes) over a
    /// terrain with `craters` craters.
    pub fn for_points(points: &[Vector3<f64>], craters: usize) -> ClearanceScratch {
        ClearanceScratch {
            underside: Underside::for_points(points.len()),
            near: Vec::with_capacity(craters),
            base_z: points.iter().map(|p| p.z).fold(f64::INFINITY, f64::min),
        }
    }
}

/// A bound on the round-off of the underside's height against its base
/// plane's (`BasePlane`), m: the heights are of order metres, their
/// round-off of order 1e-15 m.
const ROUNDING_M: f64 = 1e-9;

/// The body's base plane: the plane along the body's axes through its
/// lowest clearance point in body axes (`z_body = min z`), as a height
/// over the surface plane, `h(x, y) = c + g · (x, y)`. Every clearance
/// point is on it or above it along the body's vertical, so while the body
/// stands upright on the surface (its vertical within 84 deg of the
/// surface's normal) every point is above it, and so is each triangle of
/// points (`Underside`) between its corners (the plane is affine): a
/// rock whose apex stands that far below it can lower no clearance.
#[derive(Debug, Clone, Copy)]
struct BasePlane {
    c: f64,
    g: Vector2<f64>,
}

impl BasePlane {
    /// `u · (P − b) = 0` with `P = x t₁ + y t₂ + h n`, `u` the body's
    /// vertical and `b` the base point (`base_z` along `u` from the body's
    /// origin, [`ClearanceScratch::base_z`]): `h = (u·b − x u·t₁ − y u·t₂)
    /// / u·n`.
    fn new(base_z: f64, (origin, rot): Pose, surface: &Surface) -> Option<BasePlane> {
        let u = rot.column(2).into_owned();
        let un = u.dot(&surface.n);
        if un < 0.1 || !base_z.is_finite() {
            return None;
        }
        let b = origin + u * base_z;
        Some(BasePlane {
            c: u.dot(&b) / un,
            g: -Vector2::new(u.dot(&surface.t1), u.dot(&surface.t2)) / un,
        })
    }

    fn at(&self, xy: &Vector2<f64>) -> f64 {
        self.c + self.g.dot(xy)
    }
}

/// The `CREST_SAMPLES` + 1 points of a crater's rim crest (centre
/// `crater`, radius `radius`) within `reach` of the body's `centre`, end to
/// end, evenly spaced (plane coordinates).
struct CrestArc {
    crater: Vector2<f64>,
    radius: f64,
    /// The next point's direction from the crater's centre.
    dir: Vector2<f64>,
    /// The rotation from one point to the next, `(sin, cos)`.
    turn: (f64, f64),
    left: usize,
}

impl CrestArc {
    /// `None` when no point of the crest is within `reach`.
    fn new(
        crater: Vector2<f64>,
        radius: f64,
        centre: Vector2<f64>,
        reach: f64,
    ) -> Option<CrestArc> {
        let to_body = centre - crater;
        let distance = to_body.norm();
        // The crest points within `reach` of the centre are those at most
        // `ψ` from the direction to it (law of cosines).
        let cos_psi = (distance * distance + radius * radius - reach * reach)
            / (2.0 * distance * radius).max(MIN_COSINE_DENOMINATOR_M2);
        if cos_psi > 1.0 {
            return None;
        }
        let psi = cos_psi.max(-1.0).acos();
        let start = to_body.y.atan2(to_body.x) - psi;
        Some(CrestArc {
            crater,
            radius,
            dir: Vector2::new(start.cos(), start.sin()),
            turn: (2.0 * psi / CREST_SAMPLES as f64).sin_cos(),
            left: CREST_SAMPLES + 1,
        })
    }
}

impl Iterator for CrestArc {
    type Item = Vector2<f64>;

    fn next(&mut self) -> Option<Vector2<f64>> {
        if self.left == 0 {
            return None;
        }
        self.left -= 1;
        let x = self.crater + self.dir * self.radius;
        let ((sin, cos), d) = (self.turn, self.dir);
        self.dir = Vector2::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y);
        Some(x)
    }
}

/// Samples of a crater's rim crest over its arc under the body, less one.
/// Between two samples the underside is missed by at most its slope times
/// half their spacing: 2 cm for the Viking body (0.84 m circle, a slope of
/// 0.2), 6 cm for the Apollo LM's (2.7 m, the skirt's 0.17).
const CREST_SAMPLES: usize = 24;

/// The body's underside over the plane: its lower convex envelope, over a
/// plane point the least height of any triangle of clearance points that
/// covers it, barycentric. Each triangle keeps the vectors whose dot
/// products with `x − a` are its barycentric coordinates,
/// `p₁ = (c − a)⊥ / det` and `p₂ = −(b − a)⊥ / det`, so that a point costs
/// two dot products a triangle. Built once a step, when a rock or a crater
/// needs it.
#[derive(Debug, Clone, Default)]
struct Underside {
    triangles: Vec<Triangle>,
}

/// How far below a triangle's plane a clearance point must be for the
/// triangle not to be a face of the underside, m (round-off above).
const FACE_TOLERANCE_M: f64 = 1e-9;

/// One triangle of clearance points (`Underside`).
#[derive(Debug, Clone, Copy)]
struct Triangle {
    a: Vector2<f64>,
    p1: Vector2<f64>,
    p2: Vector2<f64>,
    za: f64,
    db: f64,
    dc: f64,
}

impl Underside {
    /// Room for every triangle of `n` points (allocated once a landing).
    fn for_points(n: usize) -> Underside {
        Underside {
            triangles: Vec::with_capacity(n * n.saturating_sub(1) * n.saturating_sub(2) / 6),
        }
    }

    /// The triangles of the clearance points `at` (plane coordinates and
    /// height) this step; degenerate ones are left out.
    fn build(&mut self, at: &[(Vector2<f64>, f64)]) {
        self.triangles.clear();
        let n = at.len();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let ((a, za), (b, zb), (c, zc)) = (at[i], at[j], at[k]);
                    let (ab, ac) = (b - a, c - a);
                    let det = ab.perp(&ac);
                    if det.abs() < DEGENERATE_TRIANGLE_M2 {
                        continue;
                    }
                    let p1 = Vector2::new(ac.y, -ac.x) / det;
                    let p2 = Vector2::new(-ab.y, ab.x) / det;
                    self.triangles.push(Triangle {
                        a,
                        p1,
                        p2,
                        za,
                        db: zb - za,
                        dc: zc - za,
                    });
                }
            }
        }
    }

    /// Keep only the triangles on the envelope: no clearance point of `at`
    /// below a triangle's plane by more than [`FACE_TOLERANCE_M`]. Over a
    /// point the least height of the triangles that cover it is taken on
    /// one of these (for the many points of a crest, fewer triangles).
    fn keep_faces(&mut self, at: &[(Vector2<f64>, f64)]) {
        self.triangles.retain(|t| {
            at.iter().all(|(x, z)| {
                let d = x - t.a;
                *z >= t.za + d.dot(&t.p1) * t.db + d.dot(&t.p2) * t.dc - FACE_TOLERANCE_M
            })
        });
    }

    /// The underside's height over `x`, m above the plane (`∞` off it).
    fn at(&self, x: &Vector2<f64>) -> f64 {
        self.at_face(x).0
    }

    /// [`Underside::at`] and the triangle it was taken on.
    fn at_face(&self, x: &Vector2<f64>) -> (f64, Option<usize>) {
        let (mut under, mut face) = (f64::INFINITY, None);
        for (k, t) in self.triangles.iter().enumerate() {
            let d = x - t.a;
            let (l1, l2) = (d.dot(&t.p1), d.dot(&t.p2));
            if l1 >= 0.0 && l2 >= 0.0 && l1 + l2 <= 1.0 {
                let z = t.za + l1 * t.db + l2 * t.dc;
                if z < under {
                    face = Some(k);
                }
                under = under.min(z);
            }
        }
        (under, face)
    }

    /// The plane of triangle `k` over `x`, inside the triangle or not, m.
    /// Once [`Underside::keep_faces`] has kept the faces, no point is
    /// more than [`FACE_TOLERANCE_M`] below any face's plane, so neither
    /// is the underside anywhere (a convex function above an affine one at
    /// its points is above it everywhere between them).
    fn plane(&self, k: usize, x: &Vector2<f64>) -> f64 {
        let t = &self.triangles[k];
        let d = x - t.a;
        t.za + d.dot(&t.p1) * t.db + d.dot(&t.p2) * t.dc
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::terrain::{rocks::RockPopulation, Crater};
    use nalgebra::{Rotation3, UnitQuaternion};
    use rand::{RngExt as _, SeedableRng};

    /// The body's clearance given a least clearance already known is exact
    /// below it and at least it otherwise (rocks and crests that cannot go
    /// below it skipped), whatever the pose over a rock field, then with
    /// craters (two alone, two whose rims overlap), then for a body whose
    /// lowest point is under its centre; the base plane lies under the
    /// underside (a landing's report with an observer reading the exact
    /// clearance each step: the monitor's tests).
    #[test]
    fn clearance_below_the_least_known_is_exact() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mars.toml");
        let sets = ["terrain.slope_deg=10".to_string()];
        let (_, mut model) = crate::load_model(&path, &sets).unwrap();
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let pop = RockPopulation {
            abundance: 0.2,
            min_diameter_m: 0.1,
            max_diameter_m: 1.5,
            height_ratio: 0.5,
            area_radius_m: 4.0,
        };
        model.terrain.rocks = pop.sample(&mut rng);
        model.terrain.index_rocks();
        let surface = Surface::new(&model.terrain);
        let (mut origin, mut rot): (Vector3<f64>, Matrix3<f64>);
        let mut scratch;
        let (mut exact_below, mut skipped) = (0, 0);
        for round in 0..3 {
            if round == 2 {
                // A body whose lowest point is under its centre (the LM's
                // descent engine skirt below its stage's corners).
                model.lander.clearance_points_m = vec![
                    Vector3::new(0.0, 0.0, -0.45),
                    Vector3::new(1.9, 1.9, 0.0),
                    Vector3::new(-1.9, 1.9, 0.0),
                    Vector3::new(-1.9, -1.9, 0.0),
                    Vector3::new(1.9, -1.9, 0.0),
                ];
            }
            if round == 1 {
                model.terrain.craters = vec![
                    Crater {
                        xy_m: Vector2::new(0.8, 0.3),
                        diameter_m: 2.0,
                        depth_m: 0.3,
                        rim_height_m: 0.08,
                    },
                    Crater {
                        xy_m: Vector2::new(-1.0, -0.9),
                        diameter_m: 1.2,
                        depth_m: 0.2,
                        rim_height_m: 0.05,
                    },
                    // Not alone: its rim reaches the first one's crest.
                    Crater {
                        xy_m: Vector2::new(1.9, 1.0),
                        diameter_m: 1.5,
                        depth_m: 0.15,
                        rim_height_m: 0.06,
                    },
                ];
            }
            // The watch's scratch is the model's: its points and craters.
            scratch = ClearanceScratch::for_points(
                &model.lander.clearance_points_m,
                model.terrain.craters.len(),
            );
            for _ in 0..4000 {
                let tilt = Rotation3::from_euler_angles(
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-3.2..3.2),
                );
                rot = (surface_rotation(&surface) * tilt).into_inner();
                let xy = Vector2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
                origin = surface.world(&xy) + surface.n * rng.random_range(0.1..1.2);
                let points = &model.lander.clearance_points_m;
                let terrain = &model.terrain;
                let pose = (&origin, &rot);
                let (exact, tallest) =
                    body_clearance(points, pose, terrain, &surface, &mut scratch, f64::INFINITY);
                let base = BasePlane::new(scratch.base_z, pose, &surface).expect("an upright body");
                let underside = &mut scratch.underside;
                let at = underside_of(points, pose, &surface, underside);
                for _ in 0..20 {
                    let x = Vector2::new(rng.random_range(-2.5..2.5), rng.random_range(-2.5..2.5));
                    let u = underside.at(&(surface.xy(&origin) + x));
                    let b = base.at(&(surface.xy(&origin) + x));
                    assert!(u >= b - 1e-12, "underside {u} below its base plane {b}");
                }
                assert!(at >= base.at(&surface.xy(&origin)) - 1e-12);
                for known in [exact - 0.05, exact, exact + 1e-6, exact + 0.02, exact + 0.3] {
                    let (got, t) =
                        body_clearance(points, pose, terrain, &surface, &mut scratch, known);
                    assert_eq!(t.to_bits(), tallest.to_bits());
                    if exact < known {
                        assert_eq!(got.to_bits(), exact.to_bits(), "below {known}");
                        exact_below += 1;
                    } else {
                        assert!(got >= known, "{got} below the known {known} ({exact})");
                    }
                    skipped += usize::from(got != exact);
                }
            }
        }
        assert!(
            exact_below > 10_000 && skipped > 1000,
            "{exact_below} {skipped}"
        );
    }

    /// The rotation that takes the body's axes to the surface's.
    fn surface_rotation(surface: &Surface) -> Rotation3<f64> {
        let m = nalgebra::Matrix3::from_columns(&[surface.t1, surface.t2, surface.n]);
        UnitQuaternion::from_matrix(&m).to_rotation_matrix()
    }

    /// The underside of the clearance points at the body's centre.
    fn underside_of(
        points: &[Vector3<f64>],
        (origin, rot): Pose,
        surface: &Surface,
        underside: &mut Underside,
    ) -> f64 {
        let at: Vec<_> = points
            .iter()
            .map(|p| {
                let p = origin + rot * p;
                (surface.xy(&p), surface.height(&p))
            })
            .collect();
        underside.build(&at);
        underside.at(&surface.xy(origin))
    }

    /// A crest that crosses the body's circle is sampled on the crest,
    /// within the circle, evenly, from one crossing to the other; a crest
    /// wholly inside it all round (the first point again last), one wholly
    /// outside it (beyond it, or around it) not at all.
    #[test]
    fn crest_samples_lie_on_the_crest_within_the_body_circle() {
        let (centre, reach) = (Vector2::new(0.3, -0.2), 2.0);
        let crater = Vector2::new(3.5, 1.0);
        let points: Vec<_> = CrestArc::new(crater, 3.0, centre, reach)
            .expect("the crest crosses the circle")
            .collect();
        assert_eq!(points.len(), CREST_SAMPLES + 1);
        for p in &points {
            assert!(((p - crater).norm() - 3.0).abs() < 1e-9, "{p}");
            assert!((p - centre).norm() <= reach + 1e-9, "{p}");
        }
        for end in [points[0], points[CREST_SAMPLES]] {
            assert!(((end - centre).norm() - reach).abs() < 1e-9, "{end}");
        }
        let gap = (points[1] - points[0]).norm();
        assert!(gap > 0.0);
        for w in points.windows(2) {
            assert!(((w[1] - w[0]).norm() - gap).abs() < 1e-9);
        }
        let inside: Vec<_> = CrestArc::new(centre + Vector2::new(0.1, 0.0), 0.5, centre, reach)
            .expect("the crest is inside the circle")
            .collect();
        assert!((inside[0] - inside[CREST_SAMPLES]).norm() < 1e-9);
        assert!(CrestArc::new(Vector2::new(10.0, 0.0), 1.0, centre, reach).is_none());
        assert!(CrestArc::new(centre + Vector2::new(1.0, 0.0), 10.0, centre, reach).is_none());
    }
}
