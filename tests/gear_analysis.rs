//! Large-Displacement Gear Analysis: closed forms and invariants of the
//! static finite-element solution, and the paper's Fig. 6 behaviour of the
//! 1/6-scale LM cantilever gear.

mod common;

use nalgebra::{Matrix3, Vector3};

use envelope::config::Document;
use envelope::gear_analysis::solver::{Controls, Member, Node, Structure};
use envelope::gear_analysis::{Analysis, Case};
use envelope::physics::strut::StrutLaw;

fn lm(sets: &[&str]) -> Analysis {
    let mut doc = Document::load(&common::config_path("lm-cantilever-gear")).unwrap();
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    doc.apply_sets(&sets).unwrap();
    Analysis::from_document(&doc).unwrap_or_else(|e| panic!("{e}"))
}

fn case(angle: f64, mu: f64) -> Case {
    Case {
        surface_azimuth_deg: 180.0,
        surface_angle_deg: angle,
        friction_coefficient: mu,
    }
}

/// A symmetric inverted tripod, main strut in the x–z plane, drag struts at
/// ±y.
const TRIPOD: &str = r#"
[gear]
kind = "inverted_tripod"
[gear.leg]
main_upper_attach_m = [0.4, 0.0, 0.5]
drag_upper_attach_m = [0.3, 0.35, -0.05]
footpad_m = [0.8, 0.0, -0.3]
[gear.leg.main_strut]
stiffness_n_per_m = 1e6
compression_stages = [{ crush_load_n = 800.0, end_stroke_m = 0.15 }]
stroke_compression_m = 0.15
stroke_extension_m = 0.01
[gear.leg.drag_strut]
stiffness_n_per_m = 1e6
compression_stages = [{ crush_load_n = 500.0, end_stroke_m = 0.05 }]
tension_stages = [{ crush_load_n = 500.0, end_stroke_m = 0.05 }]
stroke_compression_m = 0.05
stroke_extension_m = 0.05
[gear_analysis]
surface_angles_deg = [0.0]
friction_coefficients = [0.3, 2.0]
step_m = 0.001
"#;

#[test]
fn two_bar_shallow_truss_follows_the_closed_form_through_snap_through() {
    // Von Mises truss: bars from (±a, 0, 0) to the apex (0, 0, h), axial
    // stiffness k = EA/L₀. The apex pushed down by v: l = √(a² + (h − v)²),
    // bar load F = k (L₀ − l), vertical force P = 2 F (h − v)/l. It rises,
    // peaks, descends through zero at v = h (bars flat) and is negative
    // (the apex pulled back) until v = 2h.
    let (a, h, k): (f64, f64, f64) = (1.0, 0.1, 1e5);
    let l0: f64 = (a * a + h * h).sqrt();
    let held = |x: f64| Node {
        x0: Vector3::new(x, 0.0, 0.0),
        frame: Matrix3::identity(),
        held: [true; 3],
    };
    // Pushed along n = −z; in-plane coordinates x and −y, y held.
    let frame = Matrix3::from_columns(&[Vector3::x(), -Vector3::y(), -Vector3::z()]);
    let apex = Node {
        x0: Vector3::new(0.0, 0.0, h),
        frame,
        held: [false, true, false],
    };
    let bar = |i: usize, name: &str| Member {
        name: name.into(),
        nodes: [i, 2],
        law: StrutLaw::elastic(k),
        length_m: l0,
        bending: None,
    };
    let st = Structure {
        nodes: vec![held(-a), held(a), apex],
        directors: Vec::new(),
        members: vec![bar(0, "left"), bar(1, "right")],
        pad: 2,
        pad_crush: None,
        friction: 0.0,
    };
    let controls = Controls {
        tolerance_n: 1e-8,
        max_iterations: 30,
    };
    let closed = |v: f64| {
        let l = (a * a + (h - v) * (h - v)).sqrt();
        2.0 * k * (l0 - l) * (h - v) / l
    };
    let peak = closed(h * (1.0 - 1.0 / 3f64.sqrt()));
    let mut s = st.initial_state();
    let (mut worst, mut saw_descent, mut saw_negative) = (0.0f64, false, false);
    let mut last = 0.0;
    for _ in 0..200 {
        let step = st.step(&s, h / 100.0, &controls).expect("converges");
        let v = step.state.d;
        let p = step.response.normal_n;
        worst = worst.max((p - closed(v)).abs() / peak);
        saw_descent |= p < last && p > 0.0;
        saw_negative |= p < -0.5 * peak;
        last = p;
        // The frictionless apex is free sideways and stays on the axis.
        assert!(matches!(
            step.state.contact,
            envelope::gear_analysis::solver::Contact::Slide(_)
        ));
        assert!(step.state.x[2].x.abs() < 1e-9);
        s = step.state;
    }
    assert!((s.d - 2.0 * h).abs() < 1e-9);
    assert!(saw_descent && saw_negative);
    assert!(worst < 0.01, "largest error {:.3e} of the peak", worst);
}

#[test]
fn unbalance_falls_monotonically_on_smooth_steps() {
    // Elastic members (smooth), sliding pad: every step's unbalance after the
    // incremental-stiffness predictor and each iteration decreases.
    let mut a = lm(&[]);
    a.controls.tolerance_n = 1e-9;
    let mut st = a.structure(&case(10.0, 0.1));
    for m in &mut st.members {
        m.law = StrutLaw::elastic(m.law.stiffness_n_per_m);
    }
    let mut s = st.initial_state();
    let mut slid = false;
    let mut iterated = 0;
    for _ in 0..40 {
        let step = st.step(&s, a.step_m, &a.controls).expect("converges");
        let u = &step.unbalance_n;
        for w in u.windows(2) {
            assert!(w[1] < w[0], "unbalance not decreasing: {u:?}");
        }
        if u.len() > 2 {
            iterated += 1;
        }
        slid |= matches!(
            step.state.contact,
            envelope::gear_analysis::solver::Contact::Slide(_)
        );
        s = step.state;
    }
    assert!(slid, "the pad should slide at mu = 0.1");
    assert!(iterated > 10, "steps should need iterations: {iterated}");
}

fn energy_error(a: &Analysis, c: &Case) -> f64 {
    let r = a.run_case(c);
    assert_eq!(r.capability.status, "stroke_limit");
    let h = r.history.last().unwrap();
    let parts = h.strut_energy_j + h.friction_energy_j + h.footpad_crush_energy_j;
    (h.energy_j - parts).abs() / h.energy_j
}

#[test]
fn surface_work_equals_member_friction_and_pad_energy() {
    // Sliding and crushing: plastic + elastic + bending + friction work.
    let a = lm(&[]);
    let c = case(10.0, 0.4);
    let r = a.run_case(&c);
    assert!(r.capability.footpad_slid && r.capability.friction_energy_j > 1.0);
    let e = energy_error(&a, &c);
    assert!(e < 0.005, "energy error {e}");
    // With a crushable footpad as well.
    let crush = lm(&["gear_analysis.footpad_crush={stiffness_n_per_m=2e5, \
         compression_stages=[{crush_load_n=450.0, end_stroke_m=0.02}], \
         stroke_compression_m=0.02, stroke_extension_m=0.001}"]);
    let r = crush.run_case(&c);
    assert!(r.capability.footpad_crush_energy_j > 0.5 * 450.0 * 0.02 * 0.1);
    let e = energy_error(&crush, &c);
    assert!(e < 0.005, "energy error with footpad crush {e}");
}

#[test]
fn capability_is_independent_of_step_size() {
    for (angle, mu) in [(10.0, 0.4), (25.0, 0.8)] {
        let coarse = lm(&["gear_analysis.step_m=0.001"]).run_case(&case(angle, mu));
        let fine = lm(&["gear_analysis.step_m=0.00025"]).run_case(&case(angle, mu));
        let (ec, ef) = (coarse.capability.max_energy_j, fine.capability.max_energy_j);
        assert!(
            (ec - ef).abs() < 0.01 * ef,
            "{angle} deg, mu {mu}: {ec} J at 1 mm, {ef} J at 0.25 mm"
        );
        assert_eq!(
            coarse.capability.limiting_member,
            fine.capability.limiting_member
        );
    }
}

#[test]
fn symmetric_tripod_pushed_straight_up_strokes_both_drag_struts_equally() {
    let doc = Document::parse(TRIPOD, "tripod").unwrap();
    let a = Analysis::from_document(&doc).unwrap();
    assert_eq!(a.members, ["main", "drag_a", "drag_b"]);
    let mut most = 0.0f64;
    for r in a.run() {
        let mut drag_stroked = 0.0f64;
        for h in &r.history {
            let (sa, sb) = (h.stroke_m[1], h.stroke_m[2]);
            assert!((sa - sb).abs() <= 1e-9 * sa.abs().max(1e-6), "{sa} vs {sb}");
            assert!((h.load_n[1] - h.load_n[2]).abs() <= 1e-6 * h.load_n[1].abs().max(1.0));
            drag_stroked = drag_stroked.max(sa.abs());
        }
        assert!(drag_stroked > 1e-5, "drag struts should stroke");
        most = most.max(drag_stroked);
        assert_eq!(r.capability.status, "stroke_limit");
    }
    // The sticking pad crushes them.
    assert!(most > 1e-3, "drag struts should crush: {most}");
}

#[test]
fn lm_gear_capability_is_least_between_20_and_30_deg_and_high_friction_holds() {
    let a = lm(&[]);
    let results = a.run();
    for mu in [0.4, 0.8] {
        let curve: Vec<(f64, f64)> = results
            .iter()
            .map(|r| &r.capability)
            .filter(|c| c.case.friction_coefficient == mu)
            .map(|c| (c.case.surface_angle_deg, c.max_energy_j))
            .collect();
        let least = curve.iter().min_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
        assert!(
            (20.0..=30.0).contains(&least.0),
            "mu {mu}: least at {} deg: {curve:?}",
            least.0
        );
        // At the minimum the main strut runs out first.
        let at = results
            .iter()
            .find(|r| {
                r.capability.case.friction_coefficient == mu
                    && r.capability.case.surface_angle_deg == least.0
            })
            .unwrap();
        assert_eq!(at.capability.limiting_member, "main_lower");
    }
    for r in &results {
        let c = &r.capability;
        if c.case.friction_coefficient >= 0.8 {
            assert!(!c.footpad_slid, "slid at {} deg", c.case.surface_angle_deg);
        }
    }
    assert!(results
        .iter()
        .any(|r| r.capability.case.friction_coefficient < 0.8 && r.capability.footpad_slid));
}

#[test]
fn gear_command_writes_tables_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::envelope_bin()
        .args(["gear", "--config"])
        .arg(common::config_path("lm-cantilever-gear"))
        .args([
            "--set",
            "gear_analysis.surface_angles_deg=[0.0, 25.0]",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "gear_history.parquet",
        "gear_capability.parquet",
        "gear_capability.svg",
        "gear_load_stroke_mu0p4.svg",
        "gear_load_stroke_mu0p8.svg",
    ] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    let file = std::fs::File::open(dir.path().join("gear_capability.parquet")).unwrap();
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .unwrap()
        .build()
        .unwrap();
    let batch = reader.map(|b| b.unwrap()).next().unwrap();
    assert_eq!(batch.num_rows(), 4);
    for col in [
        "surface_angle_deg",
        "friction_coefficient",
        "max_energy_j",
        "limiting_member",
        "footpad_slid",
    ] {
        assert!(batch.schema().field_with_name(col).is_ok(), "{col}");
    }
    let file = std::fs::File::open(dir.path().join("gear_history.parquet")).unwrap();
    let builder =
        parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let names: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    for col in [
        "surface_displacement_m",
        "normal_force_n",
        "friction_force_n",
        "main_lower_load_n",
        "drag_b_stroke_m",
        "pad_slide_m",
        "energy_j",
        "iterations",
    ] {
        assert!(names.iter().any(|n| n == col), "{col} in {names:?}");
    }
}

#[test]
fn gear_config_errors_name_the_key() {
    let run = |sets: &[&str]| {
        let out = common::envelope_bin()
            .args(["gear", "--config"])
            .arg(common::config_path("lm-cantilever-gear"))
            .args(sets.iter().flat_map(|s| ["--set", s]))
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["gear_analysis.step_m=-1"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("gear_analysis.step_m"), "{err}");
    let (code, err) = run(&["gear_analysis.friction_coeficients=[0.5]"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("friction_coeficients"), "{err}");
    // A lander config without the block says what to add.
    let out = common::envelope_bin()
        .args(["gear", "--config"])
        .arg(common::config_path("mars"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("[gear_analysis]"), "{err}");
}
