//! Verdicts an engineer can sign: every landing ends in a decided outcome
//! with a signed margin per failure mode (issue: verdicts and margins).
//!
//! The whole-landing cases run on `soil.model = "rigid"` so that later
//! changes to the plastic soils do not move them.

mod common;

use common::{model, model_unchecked};
use envelope::landing::outcome::Outcome;
use envelope::landing::{self, initial_state, simulate, Workspace};

/// A stiff, hard test surface with the given friction.
fn rigid(mu: f64) -> Vec<String> {
    vec![
        "soil.model=rigid".into(),
        format!("soil.friction_coefficient={mu}"),
    ]
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(|s| s.as_str()).collect()
}

/// The lander of the issue: 28 deg slope, friction 0.4 (< tan 28° = 0.53),
/// it slides downhill, and that is its first failure. It used to be
/// `stable`. (With the exact contact it rocks onto its downhill pad and
/// slides on, its body reaching the slope after the slide is decided.)
#[test]
fn a_lander_sliding_down_a_slope_is_sliding_not_stable() {
    let mut sets = rigid(0.4);
    sets.push("terrain.slope_deg=28".into());
    let r = simulate(&model("mars", &refs(&sets)), None);
    assert_eq!(r.outcome, Outcome::Sliding, "{:?}", r.net_slide_m);
    assert!(r.flags[Outcome::Sliding] && !r.settled);
    assert!(r.net_slide_m > 2.0, "{}", r.net_slide_m);
    let m = r.margins.0[Outcome::Sliding].unwrap();
    assert!((m - (1.0 - r.net_slide_m / 1.0)).abs() < 1e-12);
}

/// Released at rest on a slope 1 deg below its friction angle atan(μ) the
/// lander holds (stick-slip, no creep) and settles; 1 deg above it slides.
#[test]
fn release_at_rest_settles_below_the_friction_angle_and_slides_above() {
    let mu: f64 = 0.5;
    let limit = mu.atan().to_degrees();
    let run = |offset: f64| {
        let mut sets = rigid(mu);
        sets.extend([
            format!("terrain.slope_deg={}", limit + offset),
            "touchdown.vertical_velocity_mps=0".into(),
            "touchdown.attitude_relative_to=surface".into(),
        ]);
        simulate(&model("mars", &refs(&sets)), None)
    };
    let below = run(-1.0);
    assert_eq!(below.outcome, Outcome::Stable);
    assert!(
        below.settled && below.net_slide_m < 0.01,
        "{}",
        below.net_slide_m
    );
    let above = run(1.0);
    assert_eq!(above.outcome, Outcome::Sliding);
    assert!(above.net_slide_m > 1.0);
}

/// Regression: a pad held at rest exactly on its friction cone (force
/// ratio at μ, anchor following the elastic stick spring) was never counted
/// as stuck, so a lander at rest ran to `max_time_s`. Stuck now means a
/// slip speed below the settle speed, whatever the force ratio: released on
/// a slope a hair below its friction angle the lander settles although its
/// pads end on the cone.
#[test]
fn regression_a_pad_at_rest_on_its_friction_cone_is_stuck() {
    let mu: f64 = 0.5;
    let mut sets = rigid(mu);
    sets.extend([
        format!("terrain.slope_deg={}", mu.atan().to_degrees() - 0.05),
        "touchdown.vertical_velocity_mps=0".into(),
        "touchdown.attitude_relative_to=surface".into(),
    ]);
    let m = model("mars", &refs(&sets));
    let mut s = initial_state(&m);
    let mut ws = Workspace::for_model(&m);
    let r = landing::run(&m, &mut s, &mut ws, None);
    assert!(r.settled, "{:?}", r.outcome);
    assert_eq!(r.outcome, Outcome::Stable);
    let on_cone = s.pads.iter().any(|p| p.contact.slipping);
    assert!(
        on_cone,
        "no pad ended on its friction cone: the case tests nothing"
    );
}

/// The planar rigid-pivot case of the physics tests (four legs, between
/// legs downhill, nearly rigid gear, no-slip friction, aligned with a 12 deg
/// slope), started pivoting: at touchdown the lander already rotates about
/// its downhill edge at a pitch rate `q` (the downhill pads at rest, the
/// c.g. moving on its circle about the edge), so the closed form needs no
/// impact model. Rigid pivoting conserves `m g Δh − ½ I q²` (`Δh = r (1 −
/// cos(β₀ − θ))` the c.g. rise to the tipping point, `I = m (k² + r²)` about
/// the edge), and `margin_tip_over` must be that over `E_ref = m g (r − h)`
/// (the energy to tip it from rest on level ground) within 5 % on both
/// sides of the boundary, with its sign agreeing with the physically
/// decided flag. (The old touchdown-impact form of the case bounces off the
/// stiff gear, so its post-impact rate is not the planar impulse value.)
#[test]
fn tip_margin_matches_the_rigid_pivot_energy_on_both_sides() {
    let theta_deg = 12.0;
    let theta = f64::to_radians(theta_deg);
    let m0 = model("mars", &refs(&common::rigid_pivot_sets(theta_deg, 0.0)));
    let pads: Vec<nalgebra::Vector3<f64>> = m0.lander.legs.iter().map(|l| l.pad_m).collect();
    let props = envelope::physics::body::composite(&m0.lander, pads.iter());
    let (mass, g) = (props.mass_kg, m0.gravity_mps2);
    let h = props.cg_m.z - pads[0].z;
    let d = pads[0].x - props.cg_m.x;
    let r = (d * d + h * h).sqrt();
    let k2 = props.inertia[(1, 1)] / mass;
    let beta0 = (d / h).atan();
    let e_ref = mass * g * (r - h);
    assert!(
        (m0.lander.tip_reference_energy_j - e_ref).abs() < 1e-9 * e_ref,
        "{} vs {e_ref}",
        m0.lander.tip_reference_energy_j
    );
    let rise = mass * g * r * (1.0 - (beta0 - theta).cos());
    let closed_form = |q: f64| (rise - 0.5 * mass * (k2 + r * r) * q * q) / e_ref;
    let q_critical = (2.0 * rise / (mass * (k2 + r * r))).sqrt();
    let run = |q: f64| {
        // The c.g. velocity of a rotation q about the edge, in world axes:
        // body (q h, 0, q d) turned by the slope.
        let vx = q * (h * theta.cos() + d * theta.sin());
        let vz = q * (d * theta.cos() - h * theta.sin());
        let mut sets = common::rigid_pivot_sets(theta_deg, -vz);
        sets.extend([
            format!("touchdown.horizontal_velocity_mps={vx}"),
            format!("touchdown.pitch_rate_dps={}", q.to_degrees()),
        ]);
        // The c.g. rises as it pivots: an upward "touchdown", refused as
        // an input, so the model is built unchecked.
        simulate(&model_unchecked("mars", &refs(&sets)), None)
    };
    for factor in [0.5, 0.8, 1.2, 1.5] {
        let q = factor * q_critical;
        let res = run(q);
        let sim = res.margins.0[Outcome::TipOver].unwrap();
        let want = closed_form(q);
        assert_eq!(sim < 0.0, res.flags[Outcome::TipOver], "q {q}: {sim}");
        assert_eq!(want < 0.0, factor > 1.0);
        assert!(
            ((sim - want) / want).abs() < 0.05,
            "q = {factor} x critical: margin {sim:.4} vs closed form {want:.4}"
        );
    }
}

/// The touchdown-impact form of the rigid-pivot case: the margin changes
/// sign where the tip-over flag flips, which lies within 5 % of the planar
/// critical horizontal velocity.
#[test]
fn tip_margin_changes_sign_where_the_landing_tips() {
    let (theta_deg, vv) = (12.0, 0.6);
    let build = |vh: f64| {
        let mut s = common::rigid_pivot_sets(theta_deg, vv);
        s.push(format!("touchdown.horizontal_velocity_mps={vh}"));
        model("mars", &refs(&s))
    };
    let critical = common::planar_critical_velocity(&build(0.0), theta_deg, vv);
    for factor in [0.95, 1.05] {
        let r = simulate(&build(factor * critical), None);
        let m = r.margins.0[Outcome::TipOver].unwrap();
        assert_eq!(r.flags[Outcome::TipOver], factor > 1.0, "{factor}: {m}");
        assert_eq!(m < 0.0, factor > 1.0, "{factor}: {m}");
    }
}

/// The explicit-stability limit is refused above it (naming the step key
/// and the safe step); with the refusal bypassed, 1.2x and 1.5x the limit
/// end as `numerical_failure` (the energy check, never a physical mode:
/// there the unchecked landing would be a false stroke exceedance), and 0.5x keeps the energy balance within 0.5 %. The footpads are
/// implicit, so the limit is the center body's on its gear.
#[test]
fn steps_above_the_stability_limit_are_refused_and_blow_up_honestly() {
    let soft = ["soil.model=rigid", "simulation.accel_filter_hz=0"];
    let limit = envelope::config::check::report(&model("mars", &soft)).step_limit_s;
    let with = |factor: f64| {
        let mut sets: Vec<String> = soft.iter().map(|s| s.to_string()).collect();
        sets.push(format!("simulation.dt_s={}", factor * limit));
        sets
    };
    let mut doc = envelope::config::Document::load(&common::config_path("mars")).unwrap();
    doc.apply_sets(&with(1.02)).unwrap();
    let e = envelope::build_model(&doc).unwrap_err();
    assert_eq!(e.key, "simulation.dt_s");
    assert!(e.message.contains("use dt_s <="), "{e}");
    for factor in [1.2, 1.5] {
        let unstable = simulate(&model_unchecked("mars", &refs(&with(factor))), None);
        assert_eq!(unstable.outcome, Outcome::NumericalFailure, "{factor}");
        assert_eq!(
            unstable.failure_stage,
            Some(envelope::landing::outcome::FailureStage::EnergyBalance)
        );
    }
    let stable = simulate(&model("mars", &refs(&with(0.5))), None);
    assert!(!stable.flags[Outcome::NumericalFailure]);
    assert!(
        stable.energy_error_fraction < 0.005,
        "{}",
        stable.energy_error_fraction
    );
}

/// In a 4000-landing campaign every margin's sign agrees with its mode's
/// flag, `margin_any` is the least margin (null only for numerical
/// failures), and every mode has at least 10 landings within 0.05 of its
/// boundary, so that the agreement is tested where it matters. The g limit
/// and the slide limit are set near the campaign's median peak and median
/// net slide (10 cm: pads that dig into a slope rarely slide a metre) so
/// that over-g and sliding have a boundary in the sample too;
/// `worst.parquet` ranks each mode by its margin.
#[test]
fn campaign_margins_agree_with_flags_at_the_boundary() {
    use arrow::array::{Array, BooleanArray, Float64Array};
    let mut doc = envelope::config::Document::load(&common::config_path("mars")).unwrap();
    doc.apply_sets(&[
        "limits.max_normal_accel_g=3.0".to_string(),
        "limits.max_slide_m=0.1".to_string(),
    ])
    .unwrap();
    let c = common::campaign(doc, 4000, Some(11));
    let dir = tempfile::tempdir().unwrap();
    let (_, batches) = common::run_campaign(&c, dir.path(), 2);
    let float = |name: &str| -> Vec<Option<f64>> {
        batches
            .iter()
            .flat_map(|b| {
                let a = b.column_by_name(name).unwrap();
                let a = a.as_any().downcast_ref::<Float64Array>().unwrap();
                (0..a.len())
                    .map(|i| a.is_valid(i).then(|| a.value(i)))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let flag = |name: &str| -> Vec<bool> {
        batches
            .iter()
            .flat_map(|b| {
                let a = b.column_by_name(name).unwrap();
                let a = a.as_any().downcast_ref::<BooleanArray>().unwrap();
                a.iter().map(|v| v.unwrap()).collect::<Vec<_>>()
            })
            .collect()
    };
    let numeric = flag("numerical_failure");
    let mut least: Vec<Option<f64>> = vec![None; numeric.len()];
    for mode in Outcome::with_margins() {
        let column = mode.margin_column().unwrap();
        let (margins, flags) = (float(column), flag(mode.name()));
        let mut near = 0;
        for (i, (m, f)) in margins.iter().zip(&flags).enumerate() {
            if numeric[i] {
                assert!(
                    m.is_none(),
                    "{column} row {i}: a numerical failure has no margin"
                );
                continue;
            }
            let m = m.unwrap_or_else(|| panic!("{column} row {i} is null"));
            assert_eq!(m < 0.0, *f, "{column} row {i}: margin {m} against flag {f}");
            near += usize::from(m.abs() < 0.05);
            least[i] = Some(least[i].map_or(m, |l: f64| l.min(m)));
        }
        assert!(
            near >= 10,
            "{column}: only {near} landings near the boundary"
        );
    }
    assert_eq!(float("margin_any"), least);
    // worst.parquet: five per mode, worst first, the least margins.
    let agg = envelope::envelope::aggregate(dir.path(), None).unwrap();
    let (_, worst) = common::read_parquet(&agg.worst_path);
    let rows: usize = worst.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 5 * Outcome::with_margins().count());
    for (mode, list) in &agg.worst.lists {
        let column = mode.margin_column().unwrap();
        let mut all: Vec<f64> = float(column).into_iter().flatten().collect();
        all.sort_by(f64::total_cmp);
        let kept: Vec<f64> = list.iter().map(|w| w.margin).collect();
        assert_eq!(kept, all[..5].to_vec(), "{column}");
    }
}

/// `contact_changes` counts every change of every pad's ground contact:
/// recorded at every step, the time history's `pad{i}_in_contact` toggles
/// exactly as often (a bouncing, chattering landing shows a high count).
#[test]
fn contact_changes_count_every_toggle_of_ground_contact() {
    let dt = model("mars", &[]).sim.dt_s;
    let m = model("mars", &[&format!("simulation.record_interval_s={dt:e}")]);
    assert_eq!(m.sim.record_interval_s, m.sim.dt_s);
    let mut rec = envelope::io::timeseries::Recorder::for_model(&m);
    let r = simulate(&m, Some(&mut rec));
    let mut total = 0;
    for (i, pad) in r.pads.iter().enumerate() {
        let c = rec.column(&format!("pad{i}_in_contact")).unwrap();
        let mut toggles = u64::from(c[0] > 0.5);
        toggles += c
            .windows(2)
            .filter(|w| (w[0] > 0.5) != (w[1] > 0.5))
            .count() as u64;
        assert_eq!(pad.contact_changes, toggles, "pad {i}");
        assert!(toggles >= 1, "pad {i} touched");
        total += toggles;
    }
    assert_eq!(r.contact_changes, total);
}
