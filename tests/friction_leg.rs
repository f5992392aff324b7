//! The friction-leg lander (`configs/friction-leg.toml`, issue 40): four
//! cantilever legs whose main struts lock by 8 kN of Coulomb friction on
//! rigid ground, a statically indeterminate support the staggered solve
//! failed on (every 30 deg landing ended in `numerical_failure`). The step
//! now solves pad contact and strut friction jointly (`landing::joint`).

mod common;

use envelope::landing::outcome::Outcome;
use envelope::landing::{self, initial_state, simulate, Workspace};

/// The 30 deg slope, two legs downhill, at 0, 0.5, 1 and 1.5 m/s downhill:
/// every landing decided (no numerical failure) at steps 1e-4 and 5e-5 s,
/// and the tip-over verdict the same at both wherever its margin lies
/// beyond 0.02 at both. (The outcome is not: at 0 and 0.5 m/s the 1e-4 s
/// landing is flagged `over_g` at its touchdown step, the 5e-5 s one is
/// not. The drag struts' mode, 1e9 N/m on a 5 kg pad, has a 0.44 ms
/// period, four steps of 1e-4 s: the touchdown's acceleration spike is not
/// resolved at that step, and the over-g margin moves from −0.115 to
/// +0.298. Held here as that: a disagreement in over-g is a flag at the
/// touchdown step of the coarser landing.)
#[test]
fn thirty_degrees_two_legs_downhill_are_decided_at_both_steps() {
    for vh in [0.0, 0.5, 1.0, 1.5] {
        let landings: Vec<_> = ["1e-4", "5e-5"]
            .iter()
            .map(|dt| {
                let sets = [
                    "terrain.slope_deg=30".to_string(),
                    format!("touchdown.horizontal_velocity_mps={vh}"),
                    format!("simulation.dt_s={dt}"),
                    "simulation.max_time_s=2".to_string(),
                ];
                let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
                let model = common::model("friction-leg", &sets);
                let r = simulate(&model, None);
                assert_ne!(
                    r.outcome,
                    Outcome::NumericalFailure,
                    "{vh} m/s at dt {dt}: {:?} at {} s",
                    r.failure_stage,
                    r.simulated_time_s
                );
                (r, model.sim.dt_s)
            })
            .collect();
        let margin = |k: usize, m: Outcome| landings[k].0.margins.0[m];
        let tip = [margin(0, Outcome::TipOver), margin(1, Outcome::TipOver)];
        if tip.iter().all(|m| m.is_some_and(|m| m.abs() > 0.02)) {
            assert_eq!(
                landings[0].0.flags[Outcome::TipOver],
                landings[1].0.flags[Outcome::TipOver],
                "{vh} m/s: tip-over margins {tip:?}"
            );
        }
        if landings[0].0.outcome != landings[1].0.outcome {
            let coarse = &landings[0];
            assert!(
                coarse.0.outcome == Outcome::OverG
                    && coarse.0.first_failure_time_s < 2.0 * coarse.1,
                "{vh} m/s: {:?} at 1e-4 s (first flag at {} s), {:?} at 5e-5 s",
                coarse.0.outcome,
                coarse.0.first_failure_time_s,
                landings[1].0.outcome
            );
        }
    }
}

/// Four locked legs at rest on a 10 deg slope (set down square to it at
/// 0.2 m/s, so that the four pads touch at once and the legs lock at one
/// stroke): after the landing has come to rest, every step's joint solve
/// converges to its tolerance, the four pads carry load and the body and
/// every pad creep below 1e-6 m/s. (Dropped upright at 1 m/s, the legs
/// lock at different strokes and the lander comes to rest on three pads,
/// as a stool with uneven legs does.)
#[test]
fn four_locked_legs_rest_on_a_ten_degree_slope() {
    let model = common::model(
        "friction-leg",
        &[
            "terrain.slope_deg=10",
            "touchdown.vertical_velocity_mps=0.2",
            "touchdown.attitude_relative_to=surface",
            "soil.friction_coefficient=1.0",
        ],
    );
    let mut s = initial_state(&model);
    let mut ws = Workspace::for_model(&model);
    let dt = model.sim.dt_s;
    let mut worst_creep = 0.0_f64;
    let mut worst_residual = 0.0_f64;
    for k in 0..(2.0 / dt) as usize {
        landing::step(&model, &mut s, &mut ws);
        if k as f64 * dt < 1.5 {
            continue;
        }
        let report = ws.joint_report;
        assert!(report.rounds >= 1, "the joint solve ran");
        worst_residual = worst_residual.max(report.residual_mps);
        worst_creep = worst_creep.max(s.vel.norm());
        for p in s.pads.iter().filter(|p| !p.attached) {
            worst_creep = worst_creep.max(p.vel.norm());
        }
    }
    assert!(
        worst_residual <= envelope::landing::joint::TOLERANCE_MPS,
        "residual {worst_residual:e} m/s"
    );
    assert!(worst_creep < 1e-6, "creep {worst_creep:e} m/s");
    assert!(
        s.pads.iter().all(|p| !p.attached),
        "every pad on the ground"
    );
}

/// The symmetric vertical drop on level rigid ground, frictionless and at
/// friction 1.0 (drag struts at 1e10 N/m, whose elastic rebound is about
/// 1.4 % of the impact speed): no numerical failure, the four pads'
/// normal loads identical at every step, at rest at the end, and each
/// pad's contact changing at most three times (its touchdown, and the
/// flight of the gear's elastic rebound, tens of micrometres).
/// "Identical" is to 1e-4 of the largest load: the four held legs on the
/// ground have a self-stress mode (diagonal pairs loaded up and down, no
/// net force or moment on the body) that the momentum balance does not
/// see, pinned only by the near-rigid rows' compliance; the solve's
/// tolerance leaves it at about 1e-5 of the load (1.4e-5 measured, 575.209
/// against 575.201 N, where the two diagonals' cone rounds took different
/// paths to the same tolerance).
#[test]
fn the_symmetric_drop_keeps_four_identical_pads() {
    for mu in ["0", "1.0"] {
        let friction = format!("soil.friction_coefficient={mu}");
        let model = common::model(
            "friction-leg",
            &[
                &friction,
                "gear.leg.drag_strut.stiffness_n_per_m=1e10",
                "limits.max_normal_accel_g=100",
                "limits.max_lateral_accel_g=100",
            ],
        );
        let mut s = initial_state(&model);
        let mut ws = Workspace::for_model(&model);
        let mut changes = [0u32; 4];
        let mut contact = [false; 4];
        for _ in 0..(1.0 / model.sim.dt_s) as usize {
            landing::step(&model, &mut s, &mut ws);
            let loads: Vec<f64> = ws
                .legs
                .iter()
                .map(|l| if l.active { l.soil_normal_n } else { 0.0 })
                .collect();
            let scale = loads.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
            for k in 1..4 {
                assert!(
                    (loads[k] - loads[0]).abs() <= 1e-4 * scale,
                    "mu {mu}, t {:.4}: pad loads {loads:?}",
                    s.t
                );
            }
            for k in 0..4 {
                let on = loads[k] > 0.0;
                if on != contact[k] {
                    contact[k] = on;
                    changes[k] += 1;
                }
            }
        }
        assert!(
            changes.iter().all(|c| *c >= 1 && *c <= 3),
            "mu {mu}: {changes:?}"
        );
        assert!(s.vel.norm() < 1e-6, "mu {mu}: body at {} m/s", s.vel.norm());
        let r = simulate(&model, None);
        assert_ne!(r.outcome, Outcome::NumericalFailure, "mu {mu}");
    }
}

/// The symmetric vertical drop on frictionless level rigid ground against
/// its one-degree-of-freedom reference.
///
/// With the drag struts (nearly) rigid, each cantilever leg's outer
/// cylinder is fixed to the body and its pad slides along the main
/// strut's axis `â` (leg axes, from the upper attach (0.8, 0, 0.25) to the
/// pad (1.5, 0, −1.0): `â = (0.7, 0, −1.25)/1.4327`). On frictionless
/// ground the drop stays symmetric, every pad stays on the ground and the
/// one coordinate is the main strut's stroke `s`: the body descends at
/// `ż = −|â_z| ṡ`, each pad slides inward at `â_r ṡ`. Kinetic energy
/// `½ m_e ṡ²` with `m_e = M â_z² + 4 m_p â_r²` (`M` the 600 kg body, `m_p`
/// the 5 kg pads); the body's weight works through `ż`, the pads' does
/// not (they stay on the ground). So, while the strut slides,
///
/// `m_e s̈ = M g |â_z| − 4 (k s + c ṡ + F)`,
///
/// and it locks where `ṡ` reaches zero with `|M g |â_z| − 4 k s| ≤ 4 F`.
/// The touchdown is a plastic impact with the ground (Carnot: the
/// pre-impact velocity projected on the admissible motions in the
/// kinetic-energy metric): `ṡ₀ = M |â_z| v₀ / m_e`. Integrated here by RK4
/// at 1 µs; the landing's main strut stroke must follow it within 1 % up
/// to the lock, the lock within 1 ms, the four pads identical and no
/// numerical failure.
#[test]
fn the_frictionless_drop_follows_its_one_dof_reference() {
    let model = common::model(
        "friction-leg",
        &[
            "soil.friction_coefficient=0",
            "gear.leg.drag_strut.stiffness_n_per_m=1e10",
            "limits.max_normal_accel_g=100",
            "limits.max_lateral_accel_g=100",
        ],
    );
    let (big_m, mp, g, v0) = (600.0, 5.0, 3.711, 2.4);
    let (k, c, f) = (2.0e5, 1000.0, 8000.0);
    let len = (0.7f64 * 0.7 + 1.25 * 1.25).sqrt();
    let (ar, az) = (0.7 / len, 1.25 / len);
    let me = big_m * az * az + 4.0 * mp * ar * ar;
    let accel = |s: f64, v: f64| (big_m * g * az - 4.0 * (k * s + c * v + f)) / me;
    // The reference: stroke history until the lock.
    let h = 1e-6;
    let (mut s, mut v, mut t) = (0.0, big_m * az * v0 / me, 0.0);
    let mut reference = vec![(0.0, 0.0)];
    while v > 0.0 {
        let k1 = (v, accel(s, v));
        let k2 = (
            v + 0.5 * h * k1.1,
            accel(s + 0.5 * h * k1.0, v + 0.5 * h * k1.1),
        );
        let k3 = (
            v + 0.5 * h * k2.1,
            accel(s + 0.5 * h * k2.0, v + 0.5 * h * k2.1),
        );
        let k4 = (v + h * k3.1, accel(s + h * k3.0, v + h * k3.1));
        s += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        v += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        t += h;
        reference.push((t, s));
    }
    let (lock_ref, stroke_ref) = (t, s);
    assert!(
        (big_m * g * az - 4.0 * k * s).abs() <= 4.0 * f,
        "the reference holds at its lock"
    );
    // The landing.
    let mut state = initial_state(&model);
    let mut ws = Workspace::for_model(&model);
    let dt = model.sim.dt_s;
    let mut lock = None;
    let mut worst = 0.0_f64;
    for _ in 0..(0.2 / dt) as usize {
        landing::step(&model, &mut state, &mut ws);
        let strokes: Vec<f64> = ws.legs.iter().map(|l| l.kin.stroke_m[0]).collect();
        for k in 1..4 {
            assert!(
                (strokes[k] - strokes[0]).abs() <= 1e-9,
                "t {}: {strokes:?}",
                state.t
            );
        }
        let l = &ws.legs[0];
        if !l.active {
            continue;
        }
        let (time, stroke) = (state.t - dt, l.kin.stroke_m[0]);
        if lock.is_none() && time > 0.0 && l.kin.rate_mps[0].abs() < 1e-4 {
            lock = Some(time);
        }
        if lock.is_none() && time < lock_ref {
            let at = reference[((time / h).round() as usize).min(reference.len() - 1)].1;
            if at > 0.05 * stroke_ref {
                worst = worst.max((stroke - at).abs() / at);
            }
        }
    }
    let lock = lock.expect("the struts lock");
    assert!(
        (lock - lock_ref).abs() < 1e-3,
        "lock at {lock:.4} s, reference {lock_ref:.4} s (stroke {stroke_ref:.4} m)"
    );
    assert!(
        worst < 0.01,
        "stroke off its reference by {:.2} %",
        100.0 * worst
    );
    let r = simulate(&model, None);
    assert_ne!(r.outcome, Outcome::NumericalFailure);
}

/// Case 225 of the design campaign (seed 1): a pad slipping downhill on
/// 20 deg at friction 0.68, whose cone bound's rounds alternated sides of
/// its root. The rounds' Illinois rule halved the kept end's residual at
/// every replacement, so that alternating rounds gained only a factor 2
/// each and the solve ran out of rounds at 1.016 s (`numerical_failure`,
/// stage `contact_solve`); halved only where the same end is replaced
/// twice running, the secant converges superlinearly. The landing is
/// decided, and no step's solve takes more than two-thirds of the rounds
/// allowed (30 of 60 measured, where a bracket closes on a jump of the
/// round map).
#[test]
fn a_slipping_pad_s_cone_bound_converges_in_few_rounds() {
    let model = common::model(
        "friction-leg",
        &[
            "soil.friction_coefficient=0.6825395477020002",
            "terrain.downhill_azimuth_deg=30.014262287252063",
            "terrain.slope_deg=20.118506659647995",
            "touchdown.horizontal_velocity_mps=1.9216780185161737",
            "touchdown.velocity_azimuth_deg=233.1070950265192",
            "touchdown.vertical_velocity_mps=2.939126745978226",
        ],
    );
    let r = simulate(&model, None);
    assert_ne!(
        r.outcome,
        Outcome::NumericalFailure,
        "{:?} at {} s",
        r.failure_stage,
        r.simulated_time_s
    );
    let mut s = initial_state(&model);
    let mut ws = Workspace::for_model(&model);
    let mut most = 0;
    for _ in 0..(1.1 / model.sim.dt_s) as usize {
        landing::step(&model, &mut s, &mut ws);
        most = most.max(ws.joint_report.rounds);
    }
    assert!(
        most <= 2 * envelope::landing::joint::MAX_BOUND_ROUNDS / 3,
        "{most} rounds"
    );
}

/// `contact_chatter` against the time history recorded at every step: per
/// pad, the changes of `pad{i}_in_contact` less its touchdown, less two
/// for every time off the ground in which its height (`pad{i}_z_m` on
/// this level ground at z = 0) rose above 1 mm, less one for a last
/// lift-off above 1 mm. On the nominal drop (legs locked at once, the
/// gear's elastic rebound lifts each pad 0.17 mm: chatter by that
/// definition) and with the struts' friction off (the lander bounces on
/// its springs: flights above 1 mm, which are not chatter).
#[test]
fn contact_chatter_counts_what_is_neither_a_touchdown_nor_a_flight() {
    let mut flights_seen = 0;
    for friction in ["8000", "0"] {
        let dt = common::model("friction-leg", &[]).sim.dt_s;
        let m = common::model(
            "friction-leg",
            &[
                &format!("gear.leg.main_strut.friction_n={friction}"),
                &format!("simulation.record_interval_s={dt:e}"),
            ],
        );
        let mut rec = envelope::io::timeseries::Recorder::for_model(&m);
        let r = simulate(&m, Some(&mut rec));
        let mut total = 0;
        for (i, pad) in r.pads.iter().enumerate() {
            let on = rec.column(&format!("pad{i}_in_contact")).unwrap();
            let z = rec.column(&format!("pad{i}_z_m")).unwrap();
            let (mut changes, mut flights, mut was, mut high) = (0u64, 0u64, false, 0.0_f64);
            let mut touched = false;
            for (k, &c) in on.iter().enumerate() {
                let now = c > 0.5;
                if now != was {
                    changes += 1;
                    if now && touched && high > 1e-3 {
                        flights += 1;
                    }
                    touched |= now;
                    high = 0.0;
                    was = now;
                }
                if !now && touched {
                    high = high.max(z[k]);
                }
            }
            let last = u64::from(!was && touched && high > 1e-3);
            let chatter = changes - u64::from(touched) - 2 * flights - last;
            assert_eq!(pad.contact_changes, changes, "{friction} N, pad {i}");
            assert_eq!(pad.flights, flights, "{friction} N, pad {i}");
            assert_eq!(pad.chatter, chatter, "{friction} N, pad {i}");
            total += chatter;
            flights_seen += flights;
        }
        assert_eq!(r.contact_chatter, total, "{friction} N");
    }
    assert!(flights_seen > 0, "a bouncing landing flies");
}
