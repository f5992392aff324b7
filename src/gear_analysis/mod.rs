//! Large-Displacement Gear Analysis (paper, Figs. 4 to 6): one landing gear,
//! statically, as the landing surface is pushed into it along the surface
//! normal until a member runs out of stroke.
//!
//! * inverted tripod: three pin-ended axial members meeting at the footpad;
//! * cantilever: the main strut as two elements carrying bending and axial
//!   load, rigidly joined at the junction where the pin-ended drag struts
//!   attach; the upper element is elastic, every other member crushes with
//!   the dynamics' own load-stroke law ([`crate::physics::strut`]).
//!
//! The stiffness is `[K] = [K_e] + [K_g]` at the current geometry
//! ([`element`]); each step is solved by the modified incremental-stiffness
//! method with footpad friction decided within the step ([`solver`]). The
//! energy absorbed is the work of the surface's normal force on its
//! displacement (trapezoid per step), which equals the members' plastic and
//! elastic energy, plus the friction dissipated by a sliding pad, plus the
//! footpad honeycomb. The energy when the first member exceeds its allowable
//! stroke (interpolated within the step) is the gear's maximum absorption
//! capability for that surface orientation and friction.
//!
//! Geometry is the config's leg template in leg axes: `x` radially out, `y`
//! tangential, `z` up along the body axis; the gear plane is `x`–`z`. The
//! surface is tilted by `surface_angle` with its downhill direction at
//! `surface_azimuth` from `+x` towards `+y`: normal
//! `n = (sin θ cos ψ, sin θ sin ψ, cos θ)`. At `ψ = 180°` (downhill towards
//! the lander's center: the leg on the uphill side of a slope) the normal
//! swings onto the main strut as `θ` approaches the strut's inclination.

/// Least slide of the pad, m, in one step that marks the case as slid.
const SLID_M: f64 = 1e-9;

/// Slack, m, at which a displacement walk has reached its end (a sum of
/// steps falls short of it by round-off).
const DISPLACEMENT_ROUND_OFF_M: f64 = 1e-12;

pub mod element;
pub mod output;
pub mod settings;
pub mod solver;

pub use settings::RawGearAnalysis;

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::config::model::{Junction, Leg};
use crate::physics::strut::StrutLaw;
use solver::{Contact, Controls, Director, Member, MemberBending, Node, State, Structure};

/// One surface orientation and friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Downhill azimuth in leg axes, deg.
    pub surface_azimuth_deg: f64,
    /// Surface angle, deg.
    pub surface_angle_deg: f64,
    /// Friction coefficient.
    pub friction_coefficient: f64,
}

/// The validated analysis.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Config name.
    pub name: String,
    /// The leg (leg axes).
    pub leg: Leg,
    /// Member names, in column order.
    pub members: Vec<String>,
    /// Every case, azimuth-major, then angle, then friction.
    pub cases: Vec<Case>,
    /// Surface displacement per step, m.
    pub step_m: f64,
    /// Solver controls.
    pub controls: Controls,
    /// Largest surface displacement, m.
    pub max_displacement_m: f64,
    /// Cantilever: upper element's axial stiffness, N/m.
    pub upper_axial_n_per_m: f64,
    /// Cantilever: `[upper, lower]` EI, N·m².
    pub bending_n_m2: [f64; 2],
    /// Footpad honeycomb.
    pub pad_crush: Option<StrutLaw>,
}

/// Most halvings of a step that does not converge.
const MAX_HALVINGS: u32 = 8;

/// At the stroke limit: the energy, the stored (strut, crush) energy, the
/// friction work, the slide, the surface displacement and the normal
/// force.
type AtLimit = (f64, (f64, f64), f64, f64, f64, f64);

/// One case's walk: the last accepted state and response, the running
/// sums, the history, and where the stroke limit was met.
struct Walk {
    state: State,
    prev: solver::Response,
    t: Tally,
    history: Vec<HistoryRow>,
    status: &'static str,
    limiting: String,
    /// At the stroke limit: the energy, the stored (strut, crush) energy,
    /// the friction work, the slide, the surface displacement and the
    /// normal force.
    at_limit: Option<AtLimit>,
}

impl Walk {
    /// Book an accepted step: its energies, the stroke limit if the step
    /// crosses it (interpolated within the step), its history row. Whether
    /// the limit was met.
    fn take(&mut self, a: &Analysis, st: &Structure, step: solver::Step) -> bool {
        let (state, prev, t) = (&self.state, &self.prev, &mut self.t);
        let r = &step.response;
        let dd = step.state.d - state.d;
        let d_energy = 0.5 * (prev.normal_n + r.normal_n) * dd;
        let sliding = matches!(step.state.contact, Contact::Slide(_));
        // A sticking pad does not move in the surface plane.
        let du = if sliding {
            r.pad_u_m - prev.pad_u_m
        } else {
            nalgebra::Vector2::zeros()
        };
        let d_friction = -0.5 * (prev.tangential_n + r.tangential_n).dot(&du);
        // Stroke limit crossed in this step: interpolate to it.
        let mut alpha = f64::INFINITY;
        for (m, mem) in st.members.iter().enumerate() {
            if let Some(x) = crossing(&mem.law, prev.stroke_m[m], r.stroke_m[m]) {
                if x < alpha {
                    alpha = x;
                    self.limiting = mem.name.clone();
                }
            }
        }
        if let Some(law) = &st.pad_crush {
            if let Some(x) = crossing(law, prev.crush_stroke_m, r.crush_stroke_m) {
                if x < alpha {
                    alpha = x;
                    self.limiting = "footpad".into();
                }
            }
        }
        if alpha.is_finite() {
            let work =
                dd * (alpha * prev.normal_n + 0.5 * alpha * alpha * (r.normal_n - prev.normal_n));
            let rest_energy = {
                let (s, c) = a.stored(st, state, prev);
                let (s1, c1) = a.stored(st, &step.state, r);
                (s + alpha * (s1 - s), c + alpha * (c1 - c))
            };
            self.at_limit = Some((
                t.energy + work,
                rest_energy,
                t.friction + alpha * d_friction,
                t.slide + alpha * du.norm(),
                state.d + alpha * dd,
                prev.normal_n + alpha * (r.normal_n - prev.normal_n),
            ));
        }
        t.energy += d_energy;
        t.friction += d_friction;
        t.slide += du.norm();
        t.slid |= sliding && du.norm() > SLID_M;
        t.iterations += step.iterations as u64;
        t.max_iterations = t.max_iterations.max(step.iterations as u64);
        let n = self.history.len() as u64;
        self.history.push(a.row(
            st,
            &step.state,
            r,
            &self.t,
            (n, step.iterations as u64),
            step.unbalance_n.last().copied().unwrap_or(0.0),
            sliding,
        ));
        self.state = step.state;
        self.prev = step.response;
        alpha.is_finite()
    }

    /// The case's result: its history and its capability at the stroke
    /// limit (or where the walk stopped).
    fn finish(self, a: &Analysis, case: &Case, st: &Structure) -> CaseResult {
        let t = &self.t;
        let steps = self.history.len() as u64 - 1;
        let (energy, (strut, crush), friction, slide, d, normal) =
            self.at_limit.unwrap_or_else(|| {
                (
                    t.energy,
                    a.stored(st, &self.state, &self.prev),
                    t.friction,
                    t.slide,
                    self.state.d,
                    self.prev.normal_n,
                )
            });
        CaseResult {
            capability: Capability {
                case: *case,
                max_energy_j: energy,
                strut_energy_j: strut,
                friction_energy_j: friction,
                footpad_crush_energy_j: crush,
                limiting_member: self.limiting,
                footpad_slid: t.slid,
                pad_slide_m: slide,
                surface_displacement_m: d,
                normal_force_n: normal,
                status: self.status.into(),
                steps,
                mean_iterations: t.iterations as f64 / steps.max(1) as f64,
                max_iterations: t.max_iterations,
            },
            history: self.history,
        }
    }
}

impl Analysis {
    /// The surface frame `[t₁ t₂ n]` of a case (columns).
    pub fn surface_frame(case: &Case) -> Matrix3<f64> {
        let (st, ct) = case.surface_angle_deg.to_radians().sin_cos();
        let (sp, cp) = case.surface_azimuth_deg.to_radians().sin_cos();
        let n = Vector3::new(st * cp, st * sp, ct);
        let t1 = Vector3::new(ct * cp, ct * sp, -st);
        let t2 = n.cross(&t1);
        Matrix3::from_columns(&[t1, t2, n])
    }

    /// The structure for one case.
    pub fn structure(&self, case: &Case) -> Structure {
        let leg = &self.leg;
        let fixed = |x0: Vector3<f64>| Node {
            x0,
            frame: Matrix3::identity(),
            held: [true; 3],
        };
        let mut nodes = vec![
            fixed(leg.main_upper_m),
            fixed(leg.drag_upper_m[0]),
            fixed(leg.drag_upper_m[1]),
        ];
        let pad_node = Node {
            x0: leg.pad_m,
            frame: Self::surface_frame(case),
            held: [false; 3],
        };
        let drag = |i: usize, junction: usize| Member {
            name: self.members[self.members.len() - 2 + i].clone(),
            nodes: [1 + i, junction],
            law: leg.struts[1 + i].clone(),
            length_m: leg.lengths_m[1 + i],
            bending: None,
        };
        let (members, directors, pad) = match leg.junction {
            Junction::Pad => {
                nodes.push(pad_node);
                let main = Member {
                    name: self.members[0].clone(),
                    nodes: [0, 3],
                    law: leg.struts[0].clone(),
                    length_m: leg.lengths_m[0],
                    bending: None,
                };
                (vec![main, drag(0, 3), drag(1, 3)], Vec::new(), 3)
            }
            Junction::OnMainStrut(l) => {
                let axis = (leg.pad_m - leg.main_upper_m).normalize();
                nodes.push(Node {
                    x0: leg.main_upper_m + axis * l,
                    frame: Matrix3::identity(),
                    held: [false; 3],
                });
                nodes.push(pad_node);
                let lower_length = leg.lengths_m[0] - l;
                let upper = Member {
                    name: self.members[0].clone(),
                    nodes: [0, 3],
                    law: StrutLaw::elastic(self.upper_axial_n_per_m),
                    length_m: l,
                    bending: Some(MemberBending {
                        k_n_m: 3.0 * self.bending_n_m2[0] / l,
                        director: 0,
                        junction_end: 1,
                        sign: -1.0,
                    }),
                };
                let lower = Member {
                    name: self.members[1].clone(),
                    nodes: [3, 4],
                    law: leg.struts[0].clone(),
                    length_m: lower_length,
                    bending: Some(MemberBending {
                        k_n_m: 3.0 * self.bending_n_m2[1] / lower_length,
                        director: 0,
                        junction_end: 0,
                        sign: 1.0,
                    }),
                };
                (
                    vec![upper, lower, drag(0, 3), drag(1, 3)],
                    vec![Director { t0: axis }],
                    4,
                )
            }
        };
        Structure {
            nodes,
            directors,
            members,
            pad,
            pad_crush: self.pad_crush.clone(),
            friction: case.friction_coefficient,
        }
    }
}

/// One row of `gear_history.parquet`.
#[derive(Debug, Clone)]
pub struct HistoryRow {
    /// Step number (0: untouched).
    pub step: u64,
    /// Surface displacement along its normal, m.
    pub surface_displacement_m: f64,
    /// Normal force of the surface on the pad, N.
    pub normal_force_n: f64,
    /// Tangential (friction) force of the surface on the pad, N.
    pub friction_force_n: f64,
    /// Whether the pad slid in this step.
    pub footpad_sliding: bool,
    /// Pad slide distance so far (path length), m.
    pub pad_slide_m: f64,
    /// Footpad honeycomb stroke, m.
    pub footpad_crush_stroke_m: f64,
    /// Member loads, N (compression positive), in member order.
    pub load_n: Vec<f64>,
    /// Member strokes, m (compression positive).
    pub stroke_m: Vec<f64>,
    /// Energy absorbed so far (surface work), J.
    pub energy_j: f64,
    /// Member energy (plastic + elastic + bending), J.
    pub strut_energy_j: f64,
    /// Friction work dissipated so far, J.
    pub friction_energy_j: f64,
    /// Footpad honeycomb energy, J.
    pub footpad_crush_energy_j: f64,
    /// Unbalance iterations of the step.
    pub iterations: u64,
    /// Unbalance left at convergence, N.
    pub unbalance_n: f64,
}

/// One row of `gear_capability.parquet`.
#[derive(Debug, Clone)]
pub struct Capability {
    /// The case.
    pub case: Case,
    /// Energy absorbed when the first member exceeds its allowable stroke,
    /// J.
    pub max_energy_j: f64,
    /// Of which: members (plastic + elastic + bending), J.
    pub strut_energy_j: f64,
    /// Of which: friction work of the sliding pad, J.
    pub friction_energy_j: f64,
    /// Of which: footpad honeycomb, J.
    pub footpad_crush_energy_j: f64,
    /// The member that ran out of stroke first (`footpad` for the pad
    /// honeycomb, `none` if none did).
    pub limiting_member: String,
    /// Whether the pad slid at any step.
    pub footpad_slid: bool,
    /// Pad slide distance at the limit, m.
    pub pad_slide_m: f64,
    /// Surface displacement at the limit, m.
    pub surface_displacement_m: f64,
    /// Normal force at the limit, N.
    pub normal_force_n: f64,
    /// `stroke_limit`; `unstable` (the tangent stiffness turned negative:
    /// the gear collapses, typically a sliding pad with every crushable
    /// member on its plateau, so no static equilibrium exists beyond);
    /// `max_displacement`; or `no_convergence`.
    pub status: String,
    /// Accepted steps.
    pub steps: u64,
    /// Unbalance iterations per step: mean and most.
    pub mean_iterations: f64,
    /// Most unbalance iterations in a step.
    pub max_iterations: u64,
}

/// A case's history and its capability.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// Per step.
    pub history: Vec<HistoryRow>,
    /// At the limit.
    pub capability: Capability,
}

/// Running sums over the accepted steps of one case.
struct Tally {
    energy: f64,
    friction: f64,
    slide: f64,
    slid: bool,
    iterations: u64,
    max_iterations: u64,
}

impl Analysis {
    /// Push the surface into the gear until a member runs out of stroke
    /// (the paper's Fig. 5 loop): step, halve on no convergence, book the
    /// energies, interpolate to the stroke limit.
    pub fn run_case(&self, case: &Case) -> CaseResult {
        let st = self.structure(case);
        let state = st.initial_state();
        let prev = solver::Response {
            stroke_m: vec![0.0; st.members.len()],
            load_n: vec![0.0; st.members.len()],
            ..Default::default()
        };
        let t = Tally {
            energy: 0.0,
            friction: 0.0,
            slide: 0.0,
            slid: false,
            iterations: 0,
            max_iterations: 0,
        };
        let history = vec![self.row(&st, &state, &prev, &t, (0, 0), 0.0, false)];
        let mut walk = Walk {
            state,
            prev,
            t,
            history,
            status: "max_displacement",
            limiting: "none".to_string(),
            at_limit: None,
        };
        'outer: while walk.state.d < self.max_displacement_m - DISPLACEMENT_ROUND_OFF_M {
            let dd = self.step_m.min(self.max_displacement_m - walk.state.d);
            let mut steps = Vec::new();
            let failed = self.advance(&st, &walk.state, dd, 0, &mut steps).is_err();
            for step in steps {
                if walk.take(self, &st, step) {
                    walk.status = "stroke_limit";
                    break 'outer;
                }
            }
            if failed {
                walk.status = if st.least_stiffness(&walk.state) < 0.0 {
                    "unstable"
                } else {
                    "no_convergence"
                };
                break;
            }
        }
        walk.finish(self, case, &st)
    }

    /// Every case, in parallel (results in case order).
    pub fn run(&self) -> Vec<CaseResult> {
        self.cases.par_iter().map(|c| self.run_case(c)).collect()
    }

    /// Take a step of `dd` from `s`, halving it where the iterations fail;
    /// the converged (sub)steps go to `out` even when a later one fails.
    fn advance(
        &self,
        st: &Structure,
        s: &State,
        dd: f64,
        depth: u32,
        out: &mut Vec<solver::Step>,
    ) -> Result<(), solver::StepError> {
        match st.step(s, dd, &self.controls) {
            Ok(step) => {
                out.push(step);
                Ok(())
            }
            Err(e) if depth >= MAX_HALVINGS => Err(e),
            Err(_) => {
                self.advance(st, s, 0.5 * dd, depth + 1, out)?;
                let mid = out.last().expect("a step was pushed").state.clone();
                self.advance(st, &mid, 0.5 * dd, depth + 1, out)
            }
        }
    }

    /// Member energy (plastic + elastic + bending) and footpad honeycomb
    /// energy at a converged state, J.
    pub fn stored(&self, st: &Structure, s: &State, r: &solver::Response) -> (f64, f64) {
        let mut members = r.bending_energy_j;
        for (m, mem) in st.members.iter().enumerate() {
            members += mem.law.plastic_energy(&s.struts[m])
                + mem.law.stored_energy(&s.struts[m], r.stroke_m[m]);
        }
        let crush = st
            .pad_crush
            .as_ref()
            .map(|law| law.plastic_energy(&s.crush) + law.stored_energy(&s.crush, r.crush_stroke_m))
            .unwrap_or(0.0);
        (members, crush)
    }

    #[allow(clippy::too_many_arguments)]
    fn row(
        &self,
        st: &Structure,
        s: &State,
        r: &solver::Response,
        t: &Tally,
        (step, iterations): (u64, u64),
        unbalance: f64,
        sliding: bool,
    ) -> HistoryRow {
        let (strut, crush) = self.stored(st, s, r);
        HistoryRow {
            step,
            surface_displacement_m: s.d,
            normal_force_n: r.normal_n,
            friction_force_n: r.tangential_n.norm(),
            footpad_sliding: sliding,
            pad_slide_m: t.slide,
            footpad_crush_stroke_m: r.crush_stroke_m,
            load_n: r.load_n.clone(),
            stroke_m: r.stroke_m.clone(),
            energy_j: t.energy,
            strut_energy_j: strut,
            friction_energy_j: t.friction,
            footpad_crush_energy_j: crush,
            iterations,
            unbalance_n: unbalance,
        }
    }
}

/// Fraction of a step from stroke `s0` to `s1` at which the law's available
/// stroke is first exceeded, if it is.
fn crossing(law: &StrutLaw, s0: f64, s1: f64) -> Option<f64> {
    if !law.exceeded(s1) || law.exceeded(s0) {
        return None;
    }
    let limit = if s1 > 0.0 {
        law.stroke_compression_m
    } else {
        -law.stroke_extension_m
    };
    Some(((limit - s0) / (s1 - s0)).clamp(0.0, 1.0))
}
