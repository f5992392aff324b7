//! The modified incremental-stiffness method (paper, Fig. 5) for a gear
//! pushed by a landing surface, with footpad friction and optional footpad
//! crush.
//!
//! Generalized coordinates: three translations per node, in the node's own
//! frame (the footpad's is the surface frame `[t₁ t₂ n]`, so its normal
//! coordinate `w` and in-plane coordinates `u` can be held or freed
//! separately), two rotations per director ([`super::element`]), and the
//! surface position `d` along its normal, always prescribed.
//!
//! A step moves the surface from `d` to `d + Δd`:
//!
//! 1. *incremental stiffness* (point A): with the tangent `K` at the start
//!    of the step, the free coordinates move by
//!    `Δq_f = K_ff⁻¹ (r_f − K_fp Δq_p)`, `r = f_ext − f_int`;
//! 2. *unbalance iterations* (points B, C, …): at the new geometry the
//!    unbalance `r_f` is applied to the tangent there, `Δq_f = K_ff⁻¹ r_f`,
//!    until `|r_f|` is below the tolerance.
//!
//! Footpad friction is decided iteratively within the step: a sticking pad
//! holds `u`; if the tangential reaction then exceeds `μ N`, the step is
//! redone with `u` free under the friction force `−μ N ŝ`, `ŝ` the sliding
//! direction (first the direction the reaction pushes, then the direction
//! the pad actually slid, until they agree); a sliding pad that would move
//! against `ŝ` sticks again. `N` depends on the geometry, so the friction
//! force's derivative `−μ ŝ ∂N/∂q` is part of the tangent.
//!
//! Without footpad crush the pad's normal coordinate is held at `w = d`;
//! with it, `w` is free and the pad honeycomb is a spring between `w` and
//! `d` (stroke `d − w`).

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x2, Vector2, Vector3};

use super::element::{self, Axial};
use crate::physics::strut::{StrutLaw, StrutState};

/// Relative slack, dimensionless, and absolute slack, N, of the friction
/// limit a sticking pad's force may reach before it slides (round-off).
const STICK_ROUND_OFF: f64 = 1e-9;
const STICK_ROUND_OFF_N: f64 = 1e-12;

/// A member of the gear.
#[derive(Debug, Clone)]
pub struct Member {
    /// Column-name stem, e.g. `main_lower`, `drag_1`.
    pub name: String,
    /// End nodes.
    pub nodes: [usize; 2],
    /// Axial load-stroke law (the dynamics' [`StrutLaw`]).
    pub law: StrutLaw,
    /// Unstroked length, m.
    pub length_m: f64,
    /// Bending, for the cantilever's main-strut elements.
    pub bending: Option<MemberBending>,
}

/// Bending of a main-strut element that is rigidly joined at a director.
#[derive(Debug, Clone, Copy)]
pub struct MemberBending {
    /// `3EI/L₀`, N·m.
    pub k_n_m: f64,
    /// Director index.
    pub director: usize,
    /// Which end (0 or 1) is the director's node.
    pub junction_end: usize,
    /// +1 if the director points from the junction to the far end, −1 if
    /// it points the other way.
    pub sign: f64,
}

/// A node.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    /// Reference position, m.
    pub x0: Vector3<f64>,
    /// Coordinate directions (columns), orthonormal.
    pub frame: Matrix3<f64>,
    /// Coordinates held fixed.
    pub held: [bool; 3],
}

/// A director: the strut tangent at a rigid joint.
#[derive(Debug, Clone, Copy)]
pub struct Director {
    /// Initial direction (unit).
    pub t0: Vector3<f64>,
}

/// The gear as a structure pushed at one node by the surface.
#[derive(Debug, Clone)]
pub struct Structure {
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Directors.
    pub directors: Vec<Director>,
    /// Members.
    pub members: Vec<Member>,
    /// The footpad node (its frame is the surface frame `[t₁ t₂ n]`).
    pub pad: usize,
    /// Footpad honeycomb between the pad and the surface, if any.
    pub pad_crush: Option<StrutLaw>,
    /// Surface friction coefficient.
    pub friction: f64,
}

/// Solver controls.
#[derive(Debug, Clone, Copy)]
pub struct Controls {
    /// Unbalance tolerance, N (N·m on rotations).
    pub tolerance_n: f64,
    /// Most unbalance iterations per step.
    pub max_iterations: usize,
}

/// Footpad contact status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// Held in the surface plane.
    Stick,
    /// Sliding along the unit in-plane direction (surface coordinates).
    Slide(Vector2<f64>),
}

/// Everything that defines the gear's state between steps.
#[derive(Debug, Clone)]
pub struct State {
    /// Node positions, m.
    pub x: Vec<Vector3<f64>>,
    /// Directors.
    pub t: Vec<Vector3<f64>>,
    /// Director tangent bases.
    pub b: Vec<Matrix3x2<f64>>,
    /// Surface position along its normal, m.
    pub d: f64,
    /// Committed plastic memory of each member.
    pub struts: Vec<StrutState>,
    /// Committed memory of the footpad honeycomb.
    pub crush: StrutState,
    /// Contact status.
    pub contact: Contact,
}

/// The gear's loads and deformations at a converged state.
#[derive(Debug, Clone, Default)]
pub struct Response {
    /// Member strokes, m (compression positive).
    pub stroke_m: Vec<f64>,
    /// Member loads, N (compression positive).
    pub load_n: Vec<f64>,
    /// Force the surface applies along its normal, N.
    pub normal_n: f64,
    /// Tangential force the surface applies (surface coordinates), N.
    pub tangential_n: Vector2<f64>,
    /// Footpad crush stroke, m.
    pub crush_stroke_m: f64,
    /// Elastic energy stored in bending, J.
    pub bending_energy_j: f64,
    /// Pad position in the surface plane from its start, m.
    pub pad_u_m: Vector2<f64>,
}

/// One converged step.
#[derive(Debug, Clone)]
pub struct Step {
    /// State at the end of the step.
    pub state: State,
    /// Loads at the end of the step.
    pub response: Response,
    /// Unbalance norm after the incremental-stiffness predictor and after
    /// each iteration (of the last friction pass), N.
    pub unbalance_n: Vec<f64>,
    /// Unbalance iterations, all friction passes.
    pub iterations: usize,
}

/// Why a step could not be taken.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The tangent stiffness of the free coordinates is singular.
    Singular,
    /// The unbalance did not fall below the tolerance.
    NoConvergence(f64),
}

/// Internal forces and tangent at a trial geometry.
struct Eval {
    f: DVector<f64>,
    k: DMatrix<f64>,
    /// Normal force and its gradient.
    normal: f64,
    dnormal: DVector<f64>,
    tangential: Vector2<f64>,
    axial: Vec<Axial>,
    trial: Vec<StrutState>,
    crush_trial: StrutState,
    crush_stroke: f64,
    bending_energy: f64,
}

impl Structure {
    /// Number of generalized coordinates.
    pub fn dofs(&self) -> usize {
        3 * self.nodes.len() + 2 * self.directors.len() + 1
    }

    fn dir_index(&self, k: usize) -> usize {
        3 * self.nodes.len() + 2 * k
    }

    fn d_index(&self) -> usize {
        self.dofs() - 1
    }

    /// Index of the pad's normal coordinate.
    fn w_index(&self) -> usize {
        3 * self.pad + 2
    }

    /// The unloaded state, the pad touching the surface.
    pub fn initial_state(&self) -> State {
        let t: Vec<Vector3<f64>> = self.directors.iter().map(|d| d.t0).collect();
        State {
            x: self.nodes.iter().map(|n| n.x0).collect(),
            b: t.iter()
                .map(|t| element::tangent_basis(t, &Vector3::x()))
                .collect(),
            t,
            d: 0.0,
            struts: vec![StrutState::default(); self.members.len()],
            crush: StrutState::default(),
            contact: Contact::Stick,
        }
    }

    /// The surface normal (third column of the pad frame).
    pub fn normal(&self) -> Vector3<f64> {
        self.nodes[self.pad].frame.column(2).into_owned()
    }

    /// Internal forces, tangent stiffness and member responses at state
    /// `s`.
    fn evaluate(&self, s: &State) -> Eval {
        let nn = self.nodes.len();
        let n = self.dofs();
        let mut fw = DVector::zeros(n);
        let mut kw = DMatrix::zeros(n, n);
        let mut axial = Vec::with_capacity(self.members.len());
        let mut trial = s.struts.clone();
        let mut bending_energy = 0.0;
        for (m, mem) in self.members.iter().enumerate() {
            let [i, j] = mem.nodes;
            let a = element::axial(
                &mem.law,
                &s.struts[m],
                &mut trial[m],
                mem.length_m,
                &s.x[i],
                &s.x[j],
            );
            add_pair(&mut fw, &mut kw, 3 * i, 3 * j, &a.force_j, &a.stiffness);
            axial.push(a);
            if let Some(bd) = mem.bending {
                let (jn, far) = if bd.junction_end == 0 { (i, j) } else { (j, i) };
                let t = s.t[bd.director] * bd.sign;
                let b = s.b[bd.director] * bd.sign;
                let r = element::bending(bd.k_n_m, &t, &b, &s.x[jn], &s.x[far]);
                bending_energy += r.energy_j;
                add_pair(&mut fw, &mut kw, 3 * jn, 3 * far, &r.force_far, &r.k_dd);
                let di = self.dir_index(bd.director);
                for (node, sign) in [(far, 1.0), (jn, -1.0)] {
                    let block = r.k_dphi * sign;
                    for a in 0..3 {
                        for c in 0..2 {
                            kw[(3 * node + a, di + c)] += block[(a, c)];
                            kw[(di + c, 3 * node + a)] += block[(a, c)];
                        }
                    }
                }
                for c in 0..2 {
                    fw[di + c] += r.moment[c];
                    kw[(di + c, di + c)] += r.k_phiphi;
                }
            }
        }
        // World translations ⇒ node-frame coordinates: q_world = G q.
        let mut g = DMatrix::identity(n, n);
        for (i, node) in self.nodes.iter().enumerate() {
            g.view_mut((3 * i, 3 * i), (3, 3)).copy_from(&node.frame);
        }
        let mut f = g.transpose() * fw;
        let mut k = g.transpose() * kw * &g;
        debug_assert_eq!(f.len(), 3 * nn + 2 * self.directors.len() + 1);
        let (w, di) = (self.w_index(), self.d_index());
        let mut dnormal = k.row(w).transpose();
        let mut normal = f[w];
        let tangential = Vector2::new(f[3 * self.pad], f[3 * self.pad + 1]);
        let mut crush_trial = s.crush;
        let mut crush_stroke = 0.0;
        if let Some(law) = &self.pad_crush {
            // Honeycomb spring between w and d: stroke c = d − w pushes the
            // pad along +n with F(c).
            let pad_w = self.nodes[self.pad]
                .frame
                .column(2)
                .dot(&(s.x[self.pad] - self.nodes[self.pad].x0));
            crush_stroke = s.d - pad_w;
            let (fc, kc) = law.law_load_tangent(&mut crush_trial, crush_stroke);
            f[w] -= fc;
            f[di] += fc;
            k[(w, w)] += kc;
            k[(di, di)] += kc;
            k[(w, di)] -= kc;
            k[(di, w)] -= kc;
            normal = fc;
            dnormal.fill(0.0);
            dnormal[di] = kc;
            dnormal[w] = -kc;
        }
        Eval {
            f,
            k,
            normal,
            dnormal,
            tangential,
            axial,
            trial,
            crush_trial,
            crush_stroke,
            bending_energy,
        }
    }

    /// Least eigenvalue of the symmetric part of the free tangent at a
    /// state, for the contact status a step from it would start with
    /// (sliding if the pad is within 0.1 % of the friction limit): negative
    /// means the
    /// gear has no stable static equilibrium nearby (it collapses).
    pub fn least_stiffness(&self, s: &State) -> f64 {
        let e = self.evaluate(s);
        let t = e.tangential;
        let near_limit = t.norm() >= self.friction * e.normal.max(0.0) * (1.0 - 1e-3);
        let contact = if near_limit && t.norm() > 0.0 {
            Contact::Slide(-t / t.norm())
        } else {
            s.contact
        };
        let (_, k) = self.residual(&e, contact);
        let held = self.held(contact);
        let free: Vec<usize> = (0..held.len()).filter(|&i| !held[i]).collect();
        if free.is_empty() {
            return f64::INFINITY;
        }
        let kff = k.select_rows(&free).select_columns(&free);
        let sym = (&kff + kff.transpose()) * 0.5;
        sym.symmetric_eigenvalues().min()
    }

    /// Held coordinates for a contact status.
    fn held(&self, contact: Contact) -> Vec<bool> {
        let mut held = vec![false; self.dofs()];
        for (i, node) in self.nodes.iter().enumerate() {
            for a in 0..3 {
                held[3 * i + a] = node.held[a];
            }
        }
        let p = 3 * self.pad;
        if contact == Contact::Stick {
            held[p] = true;
            held[p + 1] = true;
        }
        held[p + 2] = self.pad_crush.is_none() || self.nodes[self.pad].held[2];
        held[self.d_index()] = true;
        held
    }

    /// Residual `f_ext − f_int` and effective tangent for a status.
    fn residual(&self, e: &Eval, contact: Contact) -> (DVector<f64>, DMatrix<f64>) {
        let mut r = -e.f.clone();
        let mut k = e.k.clone();
        if let Contact::Slide(dir) = contact {
            let p = 3 * self.pad;
            let mu = self.friction;
            let n = e.normal.max(0.0);
            for a in 0..2 {
                r[p + a] -= mu * n * dir[a];
                if e.normal > 0.0 {
                    for c in 0..k.ncols() {
                        k[(p + a, c)] += mu * dir[a] * e.dnormal[c];
                    }
                }
            }
        }
        (r, k)
    }

    /// Move the state by generalized increments.
    fn apply(&self, s: &mut State, dq: &DVector<f64>) {
        for (i, node) in self.nodes.iter().enumerate() {
            let dl = Vector3::new(dq[3 * i], dq[3 * i + 1], dq[3 * i + 2]);
            s.x[i] += node.frame * dl;
        }
        for k in 0..self.directors.len() {
            let di = self.dir_index(k);
            let phi = Vector2::new(dq[di], dq[di + 1]);
            let t = element::rotate(&s.t[k], &s.b[k], &phi);
            s.b[k] = element::tangent_basis(&t, &s.b[k].column(0).into_owned());
            s.t[k] = t;
        }
        s.d += dq[self.d_index()];
    }

    fn response(&self, s: &State, e: &Eval) -> Response {
        let pad = &self.nodes[self.pad];
        let rel = pad.frame.transpose() * (s.x[self.pad] - pad.x0);
        let tangential = match s.contact {
            Contact::Stick => e.tangential,
            Contact::Slide(dir) => -dir * (self.friction * e.normal.max(0.0)),
        };
        Response {
            stroke_m: e.axial.iter().map(|a| a.stroke_m).collect(),
            load_n: e.axial.iter().map(|a| a.load_n).collect(),
            normal_n: e.normal,
            tangential_n: tangential,
            crush_stroke_m: e.crush_stroke,
            bending_energy_j: e.bending_energy,
            pad_u_m: Vector2::new(rel.x, rel.y),
        }
    }

    /// One Fig. 5 step at a fixed contact status.
    fn solve(
        &self,
        start: &State,
        dd: f64,
        contact: Contact,
        c: &Controls,
    ) -> Result<(State, Eval, Vec<f64>, usize), StepError> {
        let held = self.held(contact);
        let free: Vec<usize> = (0..held.len()).filter(|&i| !held[i]).collect();
        let fixed: Vec<usize> = (0..held.len()).filter(|&i| held[i]).collect();
        let mut s = start.clone();
        s.contact = contact;
        let mut dq_p = DVector::zeros(fixed.len());
        for (k, &i) in fixed.iter().enumerate() {
            if i == self.d_index() || (i == self.w_index() && self.pad_crush.is_none()) {
                dq_p[k] = dd;
            }
        }
        // Incremental-stiffness predictor with the start tangent.
        let e0 = self.evaluate(&s);
        let (r0, k0) = self.residual(&e0, contact);
        let mut dq = DVector::zeros(held.len());
        for (k, &i) in fixed.iter().enumerate() {
            dq[i] = dq_p[k];
        }
        if !free.is_empty() {
            let kff = k0.select_rows(&free).select_columns(&free);
            let kfp = k0.select_rows(&free).select_columns(&fixed);
            let rhs = r0.select_rows(&free) - kfp * &dq_p;
            let x = kff.lu().solve(&rhs).ok_or(StepError::Singular)?;
            for (k, &i) in free.iter().enumerate() {
                dq[i] = x[k];
            }
        }
        self.apply(&mut s, &dq);
        // Unbalance iterations.
        let mut history = Vec::new();
        let mut iterations = 0;
        loop {
            let e = self.evaluate(&s);
            let (r, k) = self.residual(&e, contact);
            let rf = r.select_rows(&free);
            let norm = rf.norm();
            if !norm.is_finite() {
                return Err(StepError::NoConvergence(norm));
            }
            history.push(norm);
            if norm <= c.tolerance_n {
                return Ok((s, e, history, iterations));
            }
            if iterations >= c.max_iterations {
                return Err(StepError::NoConvergence(norm));
            }
            let kff = k.select_rows(&free).select_columns(&free);
            let x = kff.lu().solve(&rf).ok_or(StepError::Singular)?;
            let mut dq = DVector::zeros(held.len());
            for (k, &i) in free.iter().enumerate() {
                dq[i] = x[k];
            }
            self.apply(&mut s, &dq);
            iterations += 1;
        }
    }

    /// Advance the surface by `dd`, deciding stick or slide within the
    /// step; commits the plastic memory of the converged state.
    pub fn step(&self, start: &State, dd: f64, c: &Controls) -> Result<Step, StepError> {
        let mut contact = start.contact;
        if self.friction == 0.0 {
            // A frictionless surface never holds the pad.
            contact = Contact::Slide(Vector2::x());
        }
        let mut iterations = 0;
        let mut tried_stick_after_slide = false;
        for _pass in 0..12 {
            let (mut s, e, history, it) = self.solve(start, dd, contact, c)?;
            iterations += it;
            let next = match contact {
                _ if self.friction == 0.0 => None,
                Contact::Stick => {
                    let limit = self.friction * e.normal.max(0.0);
                    let t = e.tangential;
                    if t.norm() > limit * (1.0 + STICK_ROUND_OFF) + STICK_ROUND_OFF_N {
                        Some(Contact::Slide(-t / t.norm()))
                    } else {
                        None
                    }
                }
                Contact::Slide(dir) => {
                    let pad = &self.nodes[self.pad];
                    let du = pad.frame.transpose() * (s.x[self.pad] - start.x[self.pad]);
                    let du = Vector2::new(du.x, du.y);
                    if du.dot(&dir) <= 0.0 && !tried_stick_after_slide {
                        tried_stick_after_slide = true;
                        Some(Contact::Stick)
                    } else if du.norm() > 1e-14 && (du / du.norm() - dir).norm() > 1e-7 {
                        Some(Contact::Slide(du / du.norm()))
                    } else {
                        None
                    }
                }
            };
            match next {
                Some(n) => contact = n,
                None => {
                    s.struts.clone_from(&e.trial);
                    s.crush = e.crush_trial;
                    s.contact = contact;
                    let response = self.response(&s, &e);
                    return Ok(Step {
                        state: s,
                        response,
                        unbalance_n: history,
                        iterations,
                    });
                }
            }
        }
        Err(StepError::NoConvergence(f64::NAN))
    }
}

/// Add an element between coordinate blocks `a` and `b` whose far end `b`
/// receives `fb` (and `a` receives `−fb`) with stiffness block `kb`.
fn add_pair(
    f: &mut DVector<f64>,
    k: &mut DMatrix<f64>,
    a: usize,
    b: usize,
    fb: &Vector3<f64>,
    kb: &Matrix3<f64>,
) {
    for r in 0..3 {
        f[b + r] += fb[r];
        f[a + r] -= fb[r];
        for c in 0..3 {
            k[(a + r, a + c)] += kb[(r, c)];
            k[(b + r, b + c)] += kb[(r, c)];
            k[(a + r, b + c)] -= kb[(r, c)];
            k[(b + r, a + c)] -= kb[(r, c)];
        }
    }
}
