//! Rough ground (issue: rocks under pads and body, from site statistics):
//! a pad on a rock raises its corner, a rock under the body is a body
//! contact, a pad on a rock's edge slides off, the energy balance holds,
//! and campaigns on sampled rocks stay bit-identical.

mod common;

use envelope::landing::outcome::{LandingResult, Outcome};
use envelope::landing::{initial_state, simulate, step, Workspace};
use envelope::Model;

fn mars(sets: &[&str]) -> Model {
    common::model("mars", sets)
}

/// The `mars` lander on rigid level ground with `feature` under a pad,
/// touching down at 0.1 m/s on struts that do not crush (crush loads
/// raised to 20 and 30 kN: the whole lander comes down on one pad first):
/// its landing, which must settle within the energy balance, and where its
/// pads stand when it has (plane coordinates, level ground: x, y, z).
fn settle_on(feature: &str) -> (Model, LandingResult, Vec<nalgebra::Vector3<f64>>) {
    let features = format!("terrain.features=[{feature}]");
    let m = mars(&[
        "soil.model=rigid",
        "touchdown.vertical_velocity_mps=0.1",
        "gear.leg.main_strut.compression_stages.0.crush_load_n=2e4",
        "gear.leg.main_strut.compression_stages.1.crush_load_n=3e4",
        &features,
    ]);
    let r = simulate(&m, None);
    assert_eq!(r.outcome, Outcome::Stable, "{:?}", r.outcome);
    assert!(
        r.energy_error_fraction < 0.005,
        "{}",
        r.energy_error_fraction
    );
    let mut s = initial_state(&m);
    let mut ws = Workspace::for_model(&m);
    for _ in 0..(r.simulated_time_s / m.sim.dt_s) as usize {
        step(&m, &mut s, &mut ws);
    }
    let pads = (0..m.lander.legs.len()).map(|k| ws.pad_point(k)).collect();
    (m, r, pads)
}

/// The lean of the plane through three pads whose first stands `dz`
/// above the line through the other two, deg.
fn lean_deg(p: &[nalgebra::Vector3<f64>], dz: f64) -> f64 {
    let (a, b, c) = (p[0].xy(), p[1].xy(), p[2].xy());
    let span = ((c - b).perp(&(a - b)) / (c - b).norm()).abs();
    (dz / span).atan().to_degrees()
}

/// A pad that lands on a rock stands on it and raises its corner by the
/// rock's height: the settled lander (see [`settle_on`]) leans by the angle
/// of the plane through its pads with that corner raised by the rock's
/// height under the settled pad, within 0.1 deg; the pad stays on the
/// rock's crown, within 1 cm of its full height h.
#[test]
fn a_pad_on_a_rock_raises_its_corner() {
    // A low, wide cap (1.3 m sphere).
    let h = 0.1;
    let (m, r, p) = settle_on("{kind=\"rock\", under_leg=0, diameter_m=1.0, height_m=0.1}");
    // The landing's terrain record: pad 0 touched first, on the one rock.
    assert_eq!(r.first_contact_pad, Some(0));
    assert_eq!(r.rocks_met, 1);
    assert_eq!(r.tallest_rock_under_pad_m, h);
    assert_eq!(r.tallest_rock_under_body_m, 0.0);
    let raised = m.terrain.rocks[0]
        .top_at(&p[0].xy())
        .expect("pad 0 on the rock");
    assert!((raised - h).abs() < 0.01, "{raised}");
    let expected = lean_deg(&p, raised);
    assert!(
        (r.final_tilt_deg - expected).abs() < 0.1,
        "tilt {} deg, geometry {expected} deg",
        r.final_tilt_deg
    );
}

/// The nominal `mars` landing with the feature `feature(h)` (a TOML
/// inline table) under the body, `h` 5 cm above its least body clearance
/// and 5 cm below it: the first must be a `body_contact`, the second not;
/// returns the second's least clearance, m.
fn body_contact_between(feature: impl Fn(f64) -> String) -> f64 {
    let clear = simulate(&mars(&[]), None).min_body_clearance_m;
    assert!(clear > 0.1, "{clear}");
    let land = |h: f64| {
        let set = format!("terrain.features=[{}]", feature(h));
        simulate(&mars(&[&set]), None)
    };
    let tall = land(clear + 0.05);
    assert_eq!(tall.outcome, Outcome::BodyContact, "{:?}", tall.outcome);
    let short = land(clear - 0.05);
    assert_ne!(short.outcome, Outcome::BodyContact, "{:?}", short.outcome);
    short.min_body_clearance_m
}

/// A rock under the body's centre taller than the body's clearance in the
/// nominal landing is a `body_contact` (found between the clearance
/// points, which all stand clear of it); one 5 cm shorter is not.
#[test]
fn a_rock_under_the_body_is_a_body_contact() {
    let short = body_contact_between(|h| {
        format!(
            "{{kind=\"rock\", position_m=[0.0, 0.0], diameter_m={}, height_m={h}}}",
            2.0 * h
        )
    });
    assert!(short > 0.0 && short < 0.06, "{short}");
}

/// A crater's rim under the body's clearance points is ground the body
/// can strike, with no rock anywhere: a crater centred under the body
/// whose rim crest (radius `D/2`) runs under the clearance points (all
/// 0.839 m from the body's axis) and whose rim ends (at `1.5 D/2` =
/// 1.26 m) inside the pads (1.276 m out, on the plane) makes a
/// `body_contact` when the crest stands 5 cm above the nominal landing's
/// least clearance, and not when it stands 5 cm below it, with the least
/// clearance then measured from the crest.
#[test]
fn a_crater_rim_under_the_body_is_a_body_contact() {
    let short = body_contact_between(|h| crater_under_body(1.678, h));
    assert!(short > 0.0 && short < 0.06, "{short}");
}

/// A crater `d` across centred under the body, its rim crest `h` above
/// the plane and its floor 5 cm below it.
fn crater_under_body(d: f64, h: f64) -> String {
    format!(
        "{{kind=\"crater\", position_m=[0.0, 0.0], diameter_m={d}, depth_m={}, rim_height_m={h}}}",
        h + 0.05
    )
}

/// A crater's rim crest between the clearance points, none of which is
/// over the crater, is found under the body's underside: a crater 1 m
/// across centred under the body (its rim ends 0.75 m out, inside the
/// points' 0.839 m and the pads' 1.276 m, so the landing is the nominal
/// one on the plane) makes a `body_contact` when its crest stands 5 cm
/// above the nominal least clearance, and not 5 cm below it, with the
/// least clearance then measured from the crest.
#[test]
fn a_crater_rim_between_the_clearance_points_is_a_body_contact() {
    let short = body_contact_between(|h| crater_under_body(1.0, h));
    assert!((short - 0.05).abs() < 0.01, "{short}");
}

/// A pad landing on the steep flank of a rock (a hemisphere, the pad over
/// 80 % of its radius out, where the face is steeper than the rock's
/// friction holds) slides off it onto the soil, and the energy balance
/// holds through the rock contact.
#[test]
fn a_pad_on_a_rock_edge_slides_off() {
    let (d, h) = (0.4, 0.2);
    let m = mars(&["touchdown.vertical_velocity_mps=1.0"]);
    let leg = &m.lander.legs[0];
    // Inward of the pad's touchdown point, so that the pad lands on the
    // rock's outer flank (the way a loaded leg pushes its pad).
    let out = nalgebra::Vector2::new(leg.pad_m.x, leg.pad_m.y).normalize() * (0.8 * 0.5 * d);
    let set = format!(
        "terrain.features=[{{kind=\"rock\", position_m=[{}, {}], diameter_m={d}, height_m={h}}}]",
        leg.pad_m.x - out.x,
        leg.pad_m.y - out.y
    );
    let m = mars(&["touchdown.vertical_velocity_mps=1.0", &set]);
    let rock = m.terrain.rocks[0];
    let mut s = initial_state(&m);
    let mut ws = Workspace::for_model(&m);
    let mut touched = false;
    for _ in 0..(2.0 / m.sim.dt_s) as usize {
        step(&m, &mut s, &mut ws);
        touched |= ws.legs[0].on_rock.is_some() && ws.legs[0].soil_normal_n > 0.0;
    }
    assert!(touched, "pad 0 never bore on the rock");
    let n = m.terrain.normal();
    let t1 = m.terrain.downhill();
    let t2 = n.cross(&t1);
    let p = s.pads[0].pos;
    let xy = nalgebra::Vector2::new(t1.dot(&p), t2.dot(&p));
    assert!(
        (xy - rock.xy_m).norm() > 0.5 * d,
        "pad 0 still over the rock: {} m from its centre",
        (xy - rock.xy_m).norm()
    );
    let r = simulate(&m, None);
    assert!(
        r.energy_error_fraction < 0.005,
        "{}",
        r.energy_error_fraction
    );
}

/// A campaign on sampled rocks: every case has its own rocks, drawn from
/// (seed, sample index) alone, so the rows are identical on one thread and
/// on two, and some pads meet rocks.
#[test]
fn sampled_rocks_keep_campaign_rows_identical() {
    let mut doc = envelope::config::Document::load(&common::config_path("mars")).unwrap();
    doc.apply_sets(&[
        "terrain.rocks.abundance=0.2".to_string(),
        "simulation.max_time_s=2.5".to_string(),
    ])
    .unwrap();
    let c = common::campaign(doc, 24, None);
    let dir = tempfile::tempdir().unwrap();
    let (_, one) = common::run_campaign(&c, &dir.path().join("one"), 1);
    let (_, two) = common::run_campaign(&c, &dir.path().join("two"), 2);
    assert_eq!(one, two);
    let met: f64 = common::float_column(&one, "rocks_met").iter().sum();
    assert!(met > 0.0, "no pad met a rock in 24 landings at k = 0.2");
    // Two cases' rocks differ, and a case's are its own on every call.
    let (a, _) = c.case_model(3);
    let (b, _) = c.case_model(4);
    let (a2, _) = c.case_model(3);
    let (a, b, a2) = (a.unwrap(), b.unwrap(), a2.unwrap());
    assert_ne!(a.terrain.rocks, b.terrain.rocks);
    assert_eq!(a.terrain.rocks, a2.terrain.rocks);
}

/// A pad that lands in a crater's bowl (rigid soil here, so that only the
/// geometry counts) settles on the bowl: the lander (see [`settle_on`])
/// leans the other way, by the angle of the plane through its pads with
/// that corner lowered by the bowl's depth under the settled pad, within
/// 0.1 deg, and the energy balance holds on the curved soil.
#[test]
fn a_pad_in_a_crater_lowers_its_corner() {
    let (m, r, p) = settle_on("{kind=\"crater\", under_leg=0, diameter_m=2.0, depth_m=0.1}");
    assert_eq!((r.rocks_met, r.craters_met), (0, 1));
    let (lowered, _) = m.terrain.soil_surface(&p[0].xy());
    assert!(lowered < -0.09, "pad 0 at {lowered} m");
    // Pad 0 rests on the bowl: its height is the surface's there.
    assert!((p[0].z - lowered).abs() < 1e-3, "{} vs {lowered}", p[0].z);
    let expected = lean_deg(&p, -lowered);
    assert!(
        (r.final_tilt_deg - expected).abs() < 0.1,
        "tilt {} deg, geometry {expected} deg",
        r.final_tilt_deg
    );
}
