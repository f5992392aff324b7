//! Contact and friction that stick, lock and come to rest (issue: implicit
//! contact and friction). The lander is the issue's: 600 kg, four
//! telescoping legs (spring 2e5 N/m, Coulomb friction 8000 N, damping
//! 1000 N s/m), 5 kg pads, rigid ground, built from the config schema.

mod common;

use envelope::config::Document;
use envelope::landing::{self, initial_state, simulate, Workspace};
use envelope::Model;

/// The issue's lander: a telescoping main strut per leg (a spring with
/// Coulomb friction and damping, no honeycomb) held laterally by stiff
/// drag struts that never stroke (a cantilever whose drag struts do not
/// crush).
const TELESCOPING: &str = r#"
name = "telescoping"
[environment]
gravity_mps2 = 3.71
[body]
mass_kg = 580.0
cg_m = [0.0, 0.0, 0.5]
inertia_kgm2 = { xx = 150.0, yy = 150.0, zz = 220.0 }
clearance_points_m = [[0.0, 0.0, -0.2]]
[footpad]
mass_kg = 5.0
diameter_m = 0.3
dynamics = "attached"
[gear]
kind = "cantilever"
azimuths_deg = [45.0, 135.0, 225.0, 315.0]
[gear.leg]
main_upper_attach_m = [1.5, 0.0, 0.8]
drag_upper_attach_m = [0.9, 0.5, 0.0]
footpad_m = [1.5, 0.0, -0.7]
junction_from_upper_m = 0.6
[gear.leg.main_strut]
stiffness_n_per_m = 2.0e5
stroke_compression_m = 0.5
stroke_extension_m = 0.05
damping_n_s_per_m = 1000.0
friction_n = 8000.0
[gear.leg.drag_strut]
stiffness_n_per_m = 1.0e9
stroke_compression_m = 0.05
stroke_extension_m = 0.05
[soil]
model = "rigid"
friction_coefficient = 0.6
[terrain]
slope_deg = 0.0
downhill_azimuth_deg = 0.0
[touchdown]
vertical_velocity_mps = 2.4
horizontal_velocity_mps = 0.0
velocity_azimuth_deg = 0.0
[limits]
max_normal_accel_g = 50.0
max_lateral_accel_g = 50.0
[simulation]
dt_s = 5e-4
max_time_s = 6.0
accel_filter_hz = 0.0
"#;

fn telescoping(sets: &[&str]) -> Model {
    let mut doc = Document::parse(TELESCOPING, "telescoping").expect("parses");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    doc.apply_sets(&sets).expect("overrides apply");
    envelope::build_model(&doc).unwrap_or_else(|e| panic!("model builds: {e}"))
}

/// Drive a landing step by step for `seconds`, calling `each` after every
/// step's loads.
fn drive(m: &Model, seconds: f64, mut each: impl FnMut(f64, &landing::LandingState, &Workspace)) {
    let mut s = initial_state(m);
    let mut ws = Workspace::for_model(m);
    let steps = (seconds / m.sim.dt_s).round() as usize;
    for _ in 0..steps {
        landing::step(m, &mut s, &mut ws);
        each(s.t, &s, &ws);
    }
}

/// A friction strut under a steady load below its friction force does not
/// creep: after the landing, each leg holds its stroke to 1e-6 m/s over
/// 2 s (the regularised friction crept back at about 4 cm/s).
#[test]
fn a_friction_strut_below_its_friction_load_holds_without_creep() {
    let m = telescoping(&[]);
    let at = |t: f64| -> Vec<f64> {
        let mut strokes = Vec::new();
        drive(&m, t, |_, _, ws| {
            strokes = ws.legs.iter().map(|l| l.kin.stroke_m[0]).collect();
        });
        strokes
    };
    let (early, late) = (at(2.0), at(4.0));
    for (i, (a, b)) in early.iter().zip(&late).enumerate() {
        assert!(*a > 0.01, "leg {i} stroked {a} m");
        let creep = (b - a).abs() / 2.0;
        assert!(creep < 1e-6, "leg {i}: creep {creep} m/s");
    }
}

/// A lander dropped on rigid ground at 2.4 m/s comes to rest: the pads
/// strike plastically, the friction legs lock, the body rebounds at most
/// 2 % of the impact speed and no pad leaves the ground after its first
/// contact (each pad's first touchdown is its one contact change).
#[test]
fn a_drop_on_rigid_ground_comes_to_rest_without_rebound_or_chatter() {
    let m = telescoping(&["simulation.dt_s=2.5e-4"]);
    let impact = m.touchdown.vertical_velocity_mps;
    let mut rebound: f64 = 0.0;
    drive(&m, 1.0, |t, s, _| {
        if t > 0.01 {
            rebound = rebound.max(s.vel.z);
        }
    });
    assert!(rebound < 0.02 * impact, "rebound {rebound} m/s");
    let r = simulate(&m, None);
    assert_eq!(r.outcome, envelope::landing::outcome::Outcome::Stable);
    assert_eq!(
        r.contact_changes,
        m.lander.legs.len() as u64,
        "{:?}",
        r.pads
    );
}

/// A stuck pad holds its anchor: landing on a 12 deg slope (below atan μ)
/// a loaded pad travels less than 1 mm in the plane while it sticks (the
/// stick spring let it scrub about 1 cm).
#[test]
fn a_loaded_stuck_pad_does_not_scrub() {
    let m = telescoping(&[
        "terrain.slope_deg=12",
        "touchdown.attitude_relative_to=surface",
    ]);
    let mut first = vec![None; m.lander.legs.len()];
    let mut travel: f64 = 0.0;
    let mut loaded = 0;
    drive(&m, 3.0, |t, s, ws| {
        for (i, p) in s.pads.iter().enumerate() {
            let l = &ws.legs[i];
            if !l.active || l.soil_normal_n <= 0.0 || p.contact.slipping {
                // Travel counts from where a pad sticks, until it slips.
                first[i] = None;
                continue;
            }
            if t < 0.1 {
                continue;
            }
            loaded += 1;
            let at = *first[i].get_or_insert(p.pos);
            let d = p.pos - at;
            let n = m.terrain.normal();
            travel = travel.max((d - n * n.dot(&d)).norm());
        }
    });
    assert!(loaded > 1000, "pads must be loaded ({loaded} samples)");
    assert!(travel < 1e-3, "stuck pad travelled {travel} m");
}

/// Step halving on every shipped landing config at its shipped step: the
/// same outcome, the largest main-strut stroke, the peak normal
/// acceleration and the settle time within 1 %. The settle time follows
/// the lander's elastic hops on its struts and soil after the impact; it
/// moved 7–10 % under halving while the soil law was taken at the
/// end-of-step depth (backward Euler, a numerical damper `k dt` that bled
/// an `O(dt)` share of each hop's energy; `physics::footpad`'s module doc).
/// On `viking` at 1, 0.5, 0.25 and 0.125 ms it is now 1.199, 1.193,
/// 1.187 and 1.187 s (before: 1.001, 1.072, 1.125 and 1.166 s).
#[test]
fn halving_the_shipped_step_changes_nothing_that_matters() {
    for name in common::LANDERS {
        let base = common::model(name, &[]);
        let dt = base.sim.dt_s;
        let run = |dt: f64| {
            simulate(
                &common::model(name, &[&format!("simulation.dt_s={dt}")]),
                None,
            )
        };
        let (a, b) = (run(dt), run(0.5 * dt));
        assert_eq!(a.outcome, b.outcome, "{name}");
        let stroke = |r: &envelope::landing::outcome::LandingResult| {
            r.struts
                .iter()
                .map(|l| l[0].max_compression_m)
                .fold(0.0, f64::max)
        };
        let rel = |x: f64, y: f64| ((x - y) / y).abs();
        assert!(
            rel(stroke(&a), stroke(&b)) < 0.01,
            "{name}: stroke {} vs {}",
            stroke(&a),
            stroke(&b)
        );
        assert!(
            rel(a.peak_normal_accel_g, b.peak_normal_accel_g) < 0.01,
            "{name}: peak g {} vs {}",
            a.peak_normal_accel_g,
            b.peak_normal_accel_g
        );
        assert_eq!(a.settled, b.settled, "{name}");
        if a.settled {
            let (x, y) = (a.settle_time_s, b.settle_time_s);
            eprintln!("{name}: settled at {x} and {y} s");
            assert!(rel(x, y) < 0.01, "{name}: settled at {x} and {y} s");
        }
        assert!(
            a.energy_error_fraction < 0.005,
            "{name}: {}",
            a.energy_error_fraction
        );
    }
}

/// The reference for two pads striking a slope together while sliding
/// obliquely: an impulse-level Coulomb solution for the rigid lander (legs
/// locked, pads part of the body), mass `m` and world inertia `I` about its
/// c.g., contact points `r_i` (from the c.g.) striking a plane of normal
/// `n` plastically. The impulses `P_i` obey, with the contact velocities
/// `u_i = u0_i + Σ_j W_ij P_j`, `W_ij = I/m − [r_i]× I⁻¹ [r_j]×`:
/// `u_i·n = 0` where `P_i·n > 0` (else `u_i·n ≥ 0`, `P_i = 0`), and
/// Coulomb: `|P_i,t| ≤ μ P_i·n`, with `P_i,t = −μ (P_i·n) u_i,t/|u_i,t|`
/// where the point slips. Solved by Gauss–Seidel over the contacts, each
/// contact exactly given the others (stick by a 3×3 solve, else the slip
/// direction by a fine scan of the circle and bisection: a different
/// algorithm from the engine's), to 1e-12. No regularisation anywhere.
mod two_pad {
    use nalgebra::{Matrix3, Vector2, Vector3};

    pub struct Contact {
        pub r: Vector3<f64>,
    }

    fn skew(r: &Vector3<f64>) -> Matrix3<f64> {
        r.cross_matrix()
    }

    /// One contact's impulse given the velocity `c` it would have without
    /// it.
    fn single(
        w: &Matrix3<f64>,
        c: &Vector3<f64>,
        n: &Vector3<f64>,
        t: &[Vector3<f64>; 2],
        mu: f64,
    ) -> Vector3<f64> {
        if n.dot(c) >= 0.0 {
            return Vector3::zeros();
        }
        let stick = -(w.try_inverse().unwrap() * c);
        let pn = n.dot(&stick);
        if pn > 0.0 && (stick - n * pn).norm() <= mu * pn {
            return stick;
        }
        // Slip along d(θ): P = pₙ (n − μ d), pₙ from the normal row, and
        // the slip u_t must be along +d.
        let at = |theta: f64| {
            let d = t[0] * theta.cos() + t[1] * theta.sin();
            let dir = n - d * mu;
            let pn = -n.dot(c) / n.dot(&(w * dir));
            let p = dir * pn;
            let u = c + w * p;
            let (ut, d2) = (
                Vector2::new(t[0].dot(&u), t[1].dot(&u)),
                Vector2::new(theta.cos(), theta.sin()),
            );
            (d2.perp(&ut), d2.dot(&ut), pn, p)
        };
        const SCAN: usize = 7200;
        let step = std::f64::consts::TAU / SCAN as f64;
        let mut roots = Vec::new();
        for k in 0..SCAN {
            let (a, b) = (k as f64 * step, (k + 1) as f64 * step);
            let (fa, _, _, _) = at(a);
            let (fb, _, _, _) = at(b);
            if fa.signum() == fb.signum() {
                continue;
            }
            let (mut lo, mut hi, mut flo) = (a, b, fa);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                let (fm, _, _, _) = at(mid);
                if fm.signum() == flo.signum() {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            let (_, along, pn, p) = at(0.5 * (lo + hi));
            if along > 0.0 && pn > 0.0 {
                roots.push(p);
            }
        }
        assert_eq!(roots.len(), 1, "slip roots: {roots:?}");
        roots[0]
    }

    /// A rigid body before the impact: mass, world inverse inertia, c.g.
    /// velocity and angular velocity.
    pub struct Rigid {
        pub mass: f64,
        pub i_inv: Matrix3<f64>,
        pub v: Vector3<f64>,
        pub omega: Vector3<f64>,
    }

    /// The plane struck: normal, in-plane axes, friction coefficient.
    pub struct Plane {
        pub n: Vector3<f64>,
        pub t: [Vector3<f64>; 2],
        pub mu: f64,
    }

    /// The contacts' impulses.
    pub fn impulses(body: &Rigid, contacts: &[Contact], plane: &Plane) -> Vec<Vector3<f64>> {
        let w = |i: usize, j: usize| {
            Matrix3::identity() / body.mass
                - skew(&contacts[i].r) * body.i_inv * skew(&contacts[j].r)
        };
        let u0: Vec<Vector3<f64>> = contacts
            .iter()
            .map(|c| body.v + body.omega.cross(&c.r))
            .collect();
        let mut p = vec![Vector3::zeros(); contacts.len()];
        for _ in 0..100_000 {
            let mut change: f64 = 0.0;
            for i in 0..contacts.len() {
                let mut c = u0[i];
                for (j, pj) in p.iter().enumerate() {
                    if j != i {
                        c += w(i, j) * pj;
                    }
                }
                let next = single(&w(i, i), &c, &plane.n, &plane.t, plane.mu);
                change = change.max((next - p[i]).norm());
                p[i] = next;
            }
            if change < 1e-12 * p.iter().map(|x| x.norm()).sum::<f64>() {
                return p;
            }
        }
        panic!("the reference Gauss–Seidel did not converge");
    }
}

/// Two pads striking a 25 deg slope together while the lander slides
/// obliquely (friction 1.0, legs locked by a strut friction far above any
/// load, level lander so that the two uphill pads touch first): the landing
/// runs without a numerical failure, and the engine's pitch rate 5 ms after
/// touchdown (the impact over) is the impulse-level Coulomb reference's
/// post-impact pitch rate within 5 %.
///
/// The support is statically indeterminate once both pads hold (two
/// locked tripods: one internal force moves nothing), and the anchored
/// pads' rows disagree by round-off with the body's rigid geometry; the
/// friction solve chooses the least-ground-impulse internal forces and the
/// held rows' least-squares solution (`landing::internal_forces`). Before
/// it, the impact's internal force stayed in the warm start, the pads
/// left their cones at a hundredth of the impact's normal load, and the
/// landing failed as `energy_balance` or `strut_friction`.
///
/// Held at the lander's step, at half and at a quarter of it. At the
/// quarter step (1.25e-4 s) the impact's impulse in one step exceeds the
/// struts' friction caps `F dt` (1250 N s), one pad strikes before its
/// step finds the ground and touches it within the friction sweeps, and
/// the rigid impact is shared between steps: this failed as
/// `strut_friction` while the touch row's friction could only slip
/// opposite the pad's slip at the start of the sweeps and the held rows'
/// direct solve knew only the struts (it left 22 m/s on a held strut).
/// The touch rows now stick within the cone or slide on it, and are solved
/// with the held struts at once (`landing::internal_forces::solve_held`).
#[test]
fn two_pads_striking_a_slope_obliquely_match_the_impulse_level_reference() {
    for dt in ["5e-4", "2.5e-4", "1.25e-4"] {
        two_pads_at(&format!("simulation.dt_s={dt}"));
    }
}

fn two_pads_at(step: &str) {
    use nalgebra::Vector3;
    let m = telescoping(&[
        "terrain.slope_deg=25",
        "soil.friction_coefficient=1.0",
        "gear.leg.main_strut.friction_n=1.0e7",
        "gear.leg.drag_strut.friction_n=1.0e7",
        "touchdown.horizontal_velocity_mps=1.0",
        "touchdown.velocity_azimuth_deg=45",
        step,
    ]);
    let r = simulate(&m, None);
    assert_ne!(
        r.outcome,
        envelope::landing::outcome::Outcome::NumericalFailure,
        "{step}: {:?}",
        r.failure_stage
    );
    let s0 = initial_state(&m);
    let rot = s0.q.to_rotation_matrix().into_inner();
    let origin = s0.pos - rot * s0.props.cg_m;
    let n = m.terrain.normal();
    let t = [m.terrain.downhill(), n.cross(&m.terrain.downhill())];
    let world: Vec<Vector3<f64>> = s0.pads.iter().map(|p| origin + rot * p.rel_b).collect();
    let lowest = world.iter().map(|p| n.dot(p)).fold(f64::INFINITY, f64::min);
    let contacts: Vec<two_pad::Contact> = world
        .iter()
        .filter(|p| n.dot(p) < lowest + 1e-9)
        .map(|p| two_pad::Contact { r: p - s0.pos })
        .collect();
    assert_eq!(contacts.len(), 2, "two pads strike together");
    let i_inv = rot * s0.props.inertia_inv * rot.transpose();
    let omega0 = i_inv * s0.h;
    let mass = s0.props.mass_kg;
    let p = two_pad::impulses(
        &two_pad::Rigid {
            mass,
            i_inv,
            v: s0.vel,
            omega: omega0,
        },
        &contacts,
        &two_pad::Plane { n, t, mu: 1.0 },
    );
    // The reference is plastic and on the cone: no contact approaches.
    let torque: Vector3<f64> = contacts.iter().zip(&p).map(|(c, p)| c.r.cross(p)).sum();
    let (v1, w1) = (
        s0.vel + p.iter().sum::<Vector3<f64>>() / mass,
        omega0 + i_inv * torque,
    );
    for (c, p) in contacts.iter().zip(&p) {
        let pn = n.dot(p);
        assert!(n.dot(&(v1 + w1.cross(&c.r))) > -1e-9);
        assert!((p - n * pn).norm() <= pn * (1.0 + 1e-9));
    }
    let pitch_ref = t[1].dot(&w1);
    let mut pitch = 0.0;
    drive(&m, 0.005, |_, s, _| {
        let rot = s.q.to_rotation_matrix().into_inner();
        pitch = t[1].dot(&(rot * (s.props.inertia_inv * (rot.transpose() * s.h))));
    });
    assert!(
        (pitch - pitch_ref).abs() < 0.05 * pitch_ref.abs(),
        "{step}: pitch rate {} deg/s, reference {} deg/s",
        pitch.to_degrees(),
        pitch_ref.to_degrees()
    );
}

/// Pads sliding on rocks stay on them. On rigid ground (a rock, rigid
/// soil) no pad may end a step passing into it by more than
/// 10 µm, or the landing is a `contact_set` numerical failure: a free pad
/// that the strut friction pushes into a rock is held at its surface by
/// the ground's normal impulse. Before that impulse, 20 of the first 200
/// landings of a 2000-landing `configs/mars.toml` campaign sank a sliding
/// pad into a rock,
/// 0.26 mm a step at the median and up to 3 mm.
#[test]
fn pads_sliding_on_rocks_do_not_sink_into_them() {
    let doc = Document::load(&common::config_path("mars")).unwrap();
    let c = common::campaign(doc, 2000, None);
    let mut on_rocks = 0;
    for i in 0..200 {
        let (model, _) = c.case_model(i);
        let r = simulate(&model.unwrap(), None);
        assert_ne!(
            r.failure_stage,
            Some(envelope::landing::outcome::FailureStage::ContactSet),
            "case {i}"
        );
        on_rocks += usize::from(r.rocks_met > 0);
    }
    assert!(on_rocks > 20, "{on_rocks} landings met rocks");
}

/// A free pad that the strut friction pushes onto rigid ground touches it:
/// the ground's impulse on it is a row of the friction sweeps (`λ ≥ 0`
/// along the normal and the friction opposite its slip, complementary to
/// its gap). Before, the contact set switched such a pad between free (the
/// friction pushed it 13 µm into a rock) and held with the sliding
/// response (the ground had to pull, −0.064 N s), and these three landings
/// of the default 8000-landing `configs/mars.toml` campaign, the only
/// numerical failures in it, ended as `contact_set` failures. Now they
/// keep the energy balance within 0.5 %.
#[test]
fn a_free_pad_pushed_onto_a_rock_touches_it() {
    let doc = Document::load(&common::config_path("mars")).unwrap();
    let c = common::campaign(doc, 8000, None);
    for i in [3065, 4066, 6787] {
        let (model, _) = c.case_model(i);
        let r = simulate(&model.unwrap(), None);
        assert_eq!(r.failure_stage, None, "case {i}");
        assert!(r.rocks_met > 0, "case {i}");
        assert!(
            r.energy_error_fraction < 0.005,
            "case {i}: {}",
            r.energy_error_fraction
        );
    }
}
