//! One landing: `simulate(&Model, observer) -> LandingResult`.
//!
//! A step is a fixed list of stages, each `inputs ⇒ outputs`, numbered
//! as their docs in [`stages`] number them:
//!
//! 0. `body_frame`: (q, h) ⇒ rotation, angular velocity, reference point;
//! 1. `contact_transitions`: pad penetration ⇒ which pads are attached,
//!    composite mass properties (momentum-conserving re-basing; a pad
//!    re-attaching is a plastic impact whose loss is booked as damping);
//! 2. `body_kinematics`: body frame ⇒ thrust, attach and pad points;
//! 3. `strut_loads`: leg points ⇒ strokes, rates, strut loads, leg forces;
//! 4. `pad_steps` (`pad_step.rs`): strut loads and slopes, pad points ⇒
//!    each free pad's implicit step on the ground (`physics::footpad`):
//!    end-of-step pad velocity, ground forces, the strut loads pad and
//!    body receive;
//! 5. `body_velocity`: every load but the strut friction ⇒ the body's
//!    end-of-step velocity and angular momentum;
//! 6. `friction_locks` (`friction.rs`): the struts' exact Coulomb
//!    friction with the pads' linear response; stages 4 to 6 repeat in
//!    rounds until the pads' steps and the friction agree;
//! 7. `integrate`: the solved velocities ⇒ positions (semi-implicit
//!    Euler);
//! 8. the [`monitor`]: state ⇒ energy balance, extremes, flags, margins,
//!    verdict.
//!
//! Guards between the stages end the landing as `numerical_failure`
//! (naming the stage) rather than let a non-finite value spread. Nothing in
//! the step allocates: per-leg scratch lives in [`Workspace`], sized once
//! and reusable across landings ([`Workspace::reset`]).

/// Slack, s, when a step's time reaches the next record time: a sum of
/// steps falls short of it by round-off.
const RECORD_TIME_SLACK_S: f64 = 1e-12;

pub mod fault;
mod friction;
mod internal_forces;
pub mod interrupt;
pub mod joint;
pub mod monitor;
pub mod outcome;
mod pad_step;
pub mod stages;
pub mod state;

pub use monitor::{MonitorView, G0};
pub use stages::{ATTACH_SPEED_MPS, LIFT_GAP_M};
pub use state::{initial_state, yaw_pitch_roll, LandingState, LegScratch, Pad, Workspace};

use crate::landing::outcome::{Energy, FailureStage, LandingResult};
use crate::model::Model;
use monitor::Monitor;

/// Something that watches a landing step by step (the time-history
/// recorder). Called at `simulation.record_interval_s`.
pub trait Observer {
    /// One sample of the state after the load stages.
    fn sample(&mut self, model: &Model, s: &LandingState, ws: &Workspace, view: &MonitorView);
}

/// Advance one step without monitoring (for tests and tools that drive the
/// state themselves).
pub fn step(model: &Model, s: &mut LandingState, ws: &mut Workspace) {
    // A failed pad solve leaves the pads' previous end-of-step velocities.
    let _ = stages::forces(model, s, ws, &mut Energy::default(), None);
    stages::integrate(model, s, ws);
}

/// Simulate one landing of `model`; report to `observer` if given.
pub fn simulate(model: &Model, observer: Option<&mut dyn Observer>) -> LandingResult {
    let mut ws = Workspace::for_model(model);
    let mut state = initial_state(model);
    run(model, &mut state, &mut ws, observer)
}

/// Simulate one landing of `model` in a reused workspace.
pub fn simulate_in(model: &Model, ws: &mut Workspace) -> LandingResult {
    ws.reset(model);
    let mut state = initial_state(model);
    run(model, &mut state, ws, None)
}

/// Simulate from a given state with a given workspace.
pub fn run(
    model: &Model,
    s: &mut LandingState,
    ws: &mut Workspace,
    mut observer: Option<&mut dyn Observer>,
) -> LandingResult {
    let surface = ws.surface;
    let mut mon = Monitor::new(model, s);
    mon.exact_clearance = observer.is_some();
    let max_steps = (model.sim.max_time_s / model.sim.dt_s).ceil() as u64;
    let mut steps = 0;
    let mut next_record = 0.0;
    let mut interrupted = false;
    let forced = fault::diverges(model.touchdown.horizontal_velocity_mps);
    if forced {
        mon.numerical_failure(FailureStage::Integrate, s.t);
    }
    while !forced && steps < max_steps {
        if steps % interrupt::CHECK_STEPS == 0 && interrupt::raised() {
            interrupted = true;
            break;
        }
        let solved = stages::forces(model, s, ws, &mut mon.energy, Some(&mut mon.struts));
        mon.book_work(ws, model.sim.dt_s);
        if let Err(stage) = solved {
            mon.numerical_failure(stage, s.t);
            break;
        }
        if let Some(stage) = stages::check_loads(ws) {
            mon.numerical_failure(stage, s.t);
            break;
        }
        let done = mon.observe(model, s, ws, &surface);
        if let Some(obs) = observer.as_deref_mut() {
            if s.t + RECORD_TIME_SLACK_S >= next_record {
                obs.sample(model, s, ws, &mon.view());
                next_record += model.sim.record_interval_s;
            }
        }
        if done {
            break;
        }
        stages::integrate(model, s, ws);
        steps += 1;
        if !stages::check_state(s) {
            mon.numerical_failure(FailureStage::Integrate, s.t);
            break;
        }
    }
    let mut result = mon.finish(model, s, steps);
    result.interrupted = interrupted;
    result
}
