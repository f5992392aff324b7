//! Flexible center body: whole landings with normal modes superposed on the
//! rigid-body motion (`configs/mars-flexible.toml`). The single-mode closed
//! forms (frequency, amplitude `Fφ/ω²`, decay `ζω`) are unit tests in
//! `src/flexible.rs`.

mod common;

use common::model;
use envelope::config::Document;
use envelope::io::timeseries::Recorder;
use envelope::landing::outcome::LandingResult;
use envelope::landing::simulate;

const CASES: [&[&str]; 2] = [
    &["touchdown.vertical_velocity_mps=3.0"],
    &[
        "touchdown.horizontal_velocity_mps=1.0",
        "touchdown.pitch_deg=5",
        "terrain.slope_deg=6",
    ],
];

fn max_stroke(r: &LandingResult) -> f64 {
    r.struts
        .iter()
        .flat_map(|l| l.iter().map(|s| s.max_compression_m))
        .fold(0.0, f64::max)
}

/// The `mars-flexible` landing `case` with its modes switched off.
fn rigid_landing(case: &[&str]) -> LandingResult {
    simulate(
        &model(
            "mars-flexible",
            &[case, &["body.flexible.enabled=false"]].concat(),
        ),
        None,
    )
}

#[test]
fn energy_balance_closes_with_modes_active() {
    for case in CASES {
        let m = model("mars-flexible", case);
        let mut rec = Recorder::for_model(&m);
        let r = simulate(&m, Some(&mut rec));
        let residual = r.energy.residual(r.initial_kinetic_j);
        assert!(
            residual.abs() < 0.005 * r.initial_kinetic_j,
            "{case:?}: residual {residual} J of {} J",
            r.initial_kinetic_j
        );
        assert!(r.energy_error_fraction < 0.005, "{case:?}");
        // The modes were excited and damped.
        assert!(r.energy.modal_damping_j > 0.1, "{case:?}: {:?}", r.energy);
        let q = rec.column("mode1_q").unwrap();
        assert!(q.iter().any(|v| v.abs() > 1e-4), "{case:?}");
    }
}

#[test]
fn stiff_modes_converge_to_the_rigid_landing() {
    for case in CASES {
        let rigid = rigid_landing(case);
        let mut sets: Vec<String> = case.iter().map(|s| s.to_string()).collect();
        for (i, f) in [34.6, 48.2, 101.0].iter().enumerate() {
            sets.push(format!(
                "body.flexible.modes.{i}.frequency_hz={}",
                f * 100.0
            ));
        }
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let stiff = simulate(&model("mars-flexible", &sets), None);
        let soft = simulate(&model("mars-flexible", case), None);
        let close = |a: f64, b: f64| (a - b).abs() <= 0.01 * b.abs();
        assert!(
            close(max_stroke(&stiff), max_stroke(&rigid)),
            "{case:?}: stroke {} vs {}",
            max_stroke(&stiff),
            max_stroke(&rigid)
        );
        assert!(
            close(stiff.peak_cg_accel_g, rigid.peak_cg_accel_g),
            "{case:?}: {} vs {} g",
            stiff.peak_cg_accel_g,
            rigid.peak_cg_accel_g
        );
        let acc = |r: &LandingResult| r.output_points[0].peak_accel_g;
        assert!(close(acc(&stiff), acc(&rigid)), "{case:?}");
        // The real modes do change the accelerometer's reading.
        assert!(
            (acc(&soft) - acc(&rigid)).abs() > 0.02 * acc(&rigid),
            "{case:?}: flexible {} vs rigid {}",
            acc(&soft),
            acc(&rigid)
        );
    }
}

#[test]
fn zero_mode_shapes_give_exactly_the_rigid_result() {
    for case in CASES {
        let mut flex = model("mars-flexible", case);
        for m in &mut flex.lander.flexible.as_mut().unwrap().modes {
            m.main.iter_mut().for_each(|v| v.fill(0.0));
            m.drag.iter_mut().flatten().for_each(|v| v.fill(0.0));
            m.outputs.iter_mut().for_each(|v| v.fill(0.0));
        }
        let mut rigid = flex.clone();
        rigid.lander.flexible = None;
        let a = serde_json::to_value(simulate(&flex, None)).unwrap();
        let b = serde_json::to_value(simulate(&rigid, None)).unwrap();
        assert_eq!(a, b, "{case:?}");
    }
}

#[test]
fn output_point_at_the_cg_of_a_rigid_body_reads_the_cg_acceleration() {
    // Rigid body: the specific force at the c.g. is the c.g. acceleration;
    // a point off the c.g. adds the rotational terms.
    let m = model(
        "mars",
        &[
            "touchdown.horizontal_velocity_mps=1.0",
            "touchdown.pitch_deg=5",
            "body.output_points=[{name=\"at_cg\", position_m=[0.0, 0.0, 0.4]}, \
             {name=\"rim\", position_m=[0.7, 0.0, 0.0], over_g=true}]",
        ],
    );
    let r = simulate(&m, None);
    // The body's c.g. is within 9 mm of the composite c.g. (attached pads
    // move it), so the readings agree to the small rotational terms.
    let p = &r.output_points[0];
    assert!((p.peak_normal_accel_g - r.peak_normal_accel_g).abs() < 0.02 * r.peak_normal_accel_g);
    assert!(
        (p.peak_lateral_accel_g - r.peak_lateral_accel_g).abs() < 0.03 * r.peak_lateral_accel_g,
        "{} vs {}",
        p.peak_lateral_accel_g,
        r.peak_lateral_accel_g
    );
    assert!((r.output_points[1].peak_accel_g - r.peak_cg_accel_g).abs() > 1e-3);
    // over_g is judged at the rim only when asked: a normal limit between
    // the c.g.'s peak and the rim's trips it there and nowhere else.
    let (cg, rim) = (
        r.peak_normal_accel_g,
        r.output_points[1].peak_normal_accel_g,
    );
    assert!(rim > 1.01 * cg, "rim {rim} g, c.g. {cg} g");
    let limit = format!("limits.max_normal_accel_g={}", 0.5 * (cg + rim));
    let with = |judge: bool| {
        let points = format!(
            "body.output_points=[{{name=\"rim\", position_m=[0.7, 0.0, 0.0], over_g={judge}}}]"
        );
        simulate(
            &model(
                "mars",
                &[
                    "touchdown.horizontal_velocity_mps=1.0",
                    "touchdown.pitch_deg=5",
                    "limits.max_lateral_accel_g=100",
                    &limit,
                    &points,
                ],
            ),
            None,
        )
        .flags[envelope::landing::outcome::Outcome::OverG]
    };
    assert!(with(true));
    assert!(!with(false));
}

#[test]
fn campaign_rows_are_deterministic_with_modes_on() {
    let mut doc = Document::load(&common::config_path("mars-flexible")).unwrap();
    doc.apply_sets(&[
        "simulation.max_time_s=1.0".to_string(),
        "campaign.chunk_size=5".to_string(),
    ])
    .unwrap();
    let c = common::campaign(doc, 12, Some(3));
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: usize| {
        common::run_campaign(&c, &dir.path().join(format!("t{threads}")), threads).1
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    let schema = one[0].schema();
    for col in [
        "body.flexible.modes.0.frequency_hz",
        "cg_accelerometer_peak_accel_g",
    ] {
        assert!(schema.field_with_name(col).is_ok(), "{col}");
    }
}

/// `configs/mars-flexible.toml` is `configs/mars.toml` with a flexible
/// body: its modes switched off, it lands exactly as `mars` does (it was a
/// stale copy of an older lander, with other crush loads and pads, while
/// its header said so).
#[test]
fn the_flexible_config_is_the_mars_lander_with_modes() {
    for case in CASES {
        let rigid = rigid_landing(case);
        let mars = simulate(&model("mars", case), None);
        assert_eq!(rigid.outcome, mars.outcome, "{case:?}");
        assert_eq!(rigid.steps, mars.steps, "{case:?}");
        for (a, b, what) in [
            (
                rigid.max_stroke_fraction,
                mars.max_stroke_fraction,
                "stroke",
            ),
            (rigid.peak_cg_accel_g, mars.peak_cg_accel_g, "peak g"),
            (rigid.settle_time_s, mars.settle_time_s, "settle time"),
            (
                rigid.min_body_clearance_m,
                mars.min_body_clearance_m,
                "clearance",
            ),
        ] {
            assert_eq!(a.to_bits(), b.to_bits(), "{case:?}: {what} {a} vs {b}");
        }
    }
}

/// A strut that friction holds holds its whole stroke rate, the modes'
/// share at its attach points included. When the friction solve held only
/// the rigid body's share, the resting lander's "held" struts stroked with
/// its first mode and their friction pumped it: case 124 of the shipped
/// campaign kept mode 1 vibrating at a constant amplitude (3.7e-3 peak to
/// peak) with the energy residual drifting by -0.6 J/s, and never settled,
/// at any step down to 0.125 ms (29 of the campaign's 4000 landings).
#[test]
fn struts_held_by_friction_do_not_pump_the_modes() {
    use envelope::campaign::{Campaign, Overrides};
    use envelope::landing::outcome::Outcome;
    let doc = Document::load(&common::config_path("mars-flexible")).unwrap();
    let campaign = Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides::default(),
    )
    .unwrap();
    let m = campaign.case_model(124).0.unwrap();
    let mut rec = Recorder::for_model(&m);
    let r = simulate(&m, Some(&mut rec));
    assert_eq!(
        r.outcome,
        Outcome::Stable,
        "settle time {}",
        r.settle_time_s
    );
    // At rest: the mode still, the energy balance steady.
    let (t, q, residual) = (
        rec.column("time_s").unwrap(),
        rec.column("mode0_q").unwrap(),
        rec.column("energy_residual_j").unwrap(),
    );
    let rest = t.iter().position(|&x| x >= r.settle_time_s).unwrap();
    let end = t[t.len() - 1];
    let last = t.iter().position(|&x| x >= end - 0.1).unwrap();
    let q = &q[last..];
    let span =
        q.iter().cloned().fold(f64::MIN, f64::max) - q.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!("mode 1 moves {span:.2e} over the last 0.1 s");
    assert!(span < 1e-4, "mode 1 moves {span:.2e} over the last 0.1 s");
    let drift = (residual[residual.len() - 1] - residual[rest]) / (end - t[rest]);
    eprintln!("energy residual drifts {drift:.2e} J/s at rest");
    assert!(
        drift.abs() < 0.05,
        "energy residual drifts {drift:.3} J/s at rest"
    );
}
