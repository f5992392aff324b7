//! The two finite elements of the gear analysis, each as its internal
//! (resisting) force and tangent stiffness at the current geometry.
//!
//! **Axial member** (every strut): nodes `i`, `j`, chord `d = xⱼ − xᵢ`,
//! length `l`, unit chord `e`, stroke `s = L₀ − l` (compression positive,
//! as in [`crate::physics::strut`]). With the law's compressive load `F` the tension
//! is `T = −F`, and the force the nodes must receive to hold the member is
//! `f_j = T e = −f_i`. Differentiating with `∂e/∂d = (I − e eᵀ)/l` and
//! `∂T/∂l = dF/ds = k_t`:
//!
//! ```text
//! ∂f_j/∂x_j = k_t e eᵀ  +  (T/l)(I − e eᵀ)  =  [K_e] + [K_g]
//! ```
//!
//! `[K_e]` is the paper's elastic stiffness (zero on a crush plateau),
//! `[K_g]` its geometric stiffness (load, orientation and length): a member
//! pre-loaded in tension `P` resists a lateral push with stiffness `P/L`.
//!
//! **Bending** (cantilever main strut): the two main-strut elements share a
//! director `t`, the strut's tangent at the junction where they are rigidly
//! joined; each element's far end is pinned (upper attach) or a ball joint
//! (footpad), so neither carries torsion and only the director's direction
//! matters (two rotational degrees of freedom). Corotationally, the
//! element's deformation is the angle between `t` and its chord `e` (from the
//! junction to the far end); for a propped cantilever rotated by `θ` at the
//! rigid end the end moment is `3EI/L θ`, so the bending energy is
//! `U = (3EI/L)(1 − t·e) ≈ (3EI/2L) θ²`. With `c = t·e`, `P = I − e eᵀ` and
//! the director rotated by `φ` in its tangent plane (basis `B`,
//! `t(φ) = cos|φ| t + sin|φ| Bφ/|φ|`):
//!
//! ```text
//! ∂U/∂d   = −(k/l) P t             ∂U/∂φ   = −k Bᵀ e
//! ∂²U/∂d² = (k/l²)(t eᵀ + e tᵀ + c (I − 3 e eᵀ))
//! ∂²U/∂d∂φ = −(k/l) P B            ∂²U/∂φ² = k c I₂
//! ```
//!
//! At `t = e` the lateral stiffness of the far end is `k/l² = 3EI/L³`, the
//! propped cantilever's. The axial load of the same element is an axial
//! member on top (its geometric stiffness included).

use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};

use crate::physics::strut::{StrutLaw, StrutState};

/// An axial member at the current geometry.
#[derive(Debug, Clone, Copy)]
pub struct Axial {
    /// Stroke, m (compression positive).
    pub stroke_m: f64,
    /// Compressive load, N.
    pub load_n: f64,
    /// Force the end node `j` must receive, N (`−` of it at `i`).
    pub force_j: Vector3<f64>,
    /// `∂f_j/∂x_j` (= `∂f_i/∂x_i`, = `−∂f_j/∂x_i`), N/m.
    pub stiffness: Matrix3<f64>,
}

/// Evaluate an axial member between `xi` and `xj` of unstroked length `l0`,
/// advancing a copy of its committed plastic memory into `trial`.
pub fn axial(
    law: &StrutLaw,
    committed: &StrutState,
    trial: &mut StrutState,
    l0: f64,
    xi: &Vector3<f64>,
    xj: &Vector3<f64>,
) -> Axial {
    let d = xj - xi;
    let l = d.norm();
    let e = d / l;
    let s = l0 - l;
    *trial = *committed;
    let (f, k_t) = law.law_load_tangent(trial, s);
    let tension = -f;
    let eet = e * e.transpose();
    let stiffness = eet * k_t + (Matrix3::identity() - eet) * (tension / l);
    Axial {
        stroke_m: s,
        load_n: f,
        force_j: e * tension,
        stiffness,
    }
}

/// Bending of one main-strut element at the current geometry.
#[derive(Debug, Clone, Copy)]
pub struct Bending {
    /// Stored bending energy, J.
    pub energy_j: f64,
    /// Force the far node must receive, N (`−` of it at the junction).
    pub force_far: Vector3<f64>,
    /// Generalized moment on the director's two rotations, N·m.
    pub moment: Vector2<f64>,
    /// `∂²U/∂d²`, N/m.
    pub k_dd: Matrix3<f64>,
    /// `∂²U/∂d∂φ`, N/rad.
    pub k_dphi: Matrix3x2<f64>,
    /// `∂²U/∂φ²`, N·m/rad.
    pub k_phiphi: f64,
}

/// Evaluate the bending of an element from the junction `xa` (director `t`,
/// tangent basis `b`) to its far end `xb`; `k = 3EI/L₀`.
pub fn bending(
    k: f64,
    t: &Vector3<f64>,
    b: &Matrix3x2<f64>,
    xa: &Vector3<f64>,
    xb: &Vector3<f64>,
) -> Bending {
    let d = xb - xa;
    let l = d.norm();
    let e = d / l;
    let c = t.dot(&e);
    let p = Matrix3::identity() - e * e.transpose();
    let k_dd = (t * e.transpose()
        + e * t.transpose()
        + (Matrix3::identity() - e * e.transpose() * 3.0) * c)
        * (k / (l * l));
    Bending {
        energy_j: k * (1.0 - c),
        force_far: -(p * t) * (k / l),
        moment: -(b.transpose() * e) * k,
        k_dd,
        k_dphi: -(p * b) * (k / l),
        k_phiphi: k * c,
    }
}

/// An orthonormal basis of the plane normal to `t`, continued from `prev`
/// (its first column kept as close as possible).
pub fn tangent_basis(t: &Vector3<f64>, prev: &Vector3<f64>) -> Matrix3x2<f64> {
    let mut b1 = prev - t * t.dot(prev);
    if b1.norm() < 1e-6 {
        let trial = if t.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        b1 = trial - t * t.dot(&trial);
    }
    let b1 = b1.normalize();
    let b2 = t.cross(&b1);
    Matrix3x2::from_columns(&[b1, b2])
}

/// The director rotated by `phi` in its tangent plane (exponential map).
pub fn rotate(t: &Vector3<f64>, b: &Matrix3x2<f64>, phi: &Vector2<f64>) -> Vector3<f64> {
    let angle = phi.norm();
    if angle < 1e-300 {
        return *t;
    }
    let dir = b * (phi / angle);
    (t * angle.cos() + dir * angle.sin()).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn elastic(k: f64) -> StrutLaw {
        StrutLaw::elastic(k)
    }

    #[test]
    fn preloaded_member_lateral_stiffness_is_p_over_l() {
        // A 2 m member stretched to carry 1 kN of tension, pushed sideways.
        let (k, l0) = (1e6, 2.0);
        let stretch = 1e3 / k;
        let law = elastic(k);
        let xi = Vector3::zeros();
        let xj = Vector3::new(l0 + stretch, 0.0, 0.0);
        let (committed, mut trial) = (StrutState::default(), StrutState::default());
        let m = axial(&law, &committed, &mut trial, l0, &xi, &xj);
        assert!((m.load_n + 1e3).abs() < 1e-6);
        let lateral = m.stiffness[(1, 1)];
        let p_over_l = 1e3 / (l0 + stretch);
        assert!((lateral - p_over_l).abs() < 1e-9 * p_over_l, "{lateral}");
        assert!((m.stiffness[(2, 2)] - p_over_l).abs() < 1e-9 * p_over_l);
        // Axially the elastic slope.
        assert!((m.stiffness[(0, 0)] - k).abs() < 1e-6);
        // The same from the forces: a small sideways move of j turns the
        // tension and gives the lateral restoring force P·w/L.
        let w = 1e-6;
        let moved = axial(
            &law,
            &committed,
            &mut trial,
            l0,
            &xi,
            &(xj + Vector3::new(0.0, w, 0.0)),
        );
        let fd = (moved.force_j.y - m.force_j.y) / w;
        assert!((fd - p_over_l).abs() < 1e-4 * p_over_l, "{fd}");
        // On a crush plateau the elastic part vanishes, the geometric stays.
        let crushing = StrutLaw {
            compression: vec![crate::physics::strut::Stage {
                crush_load_n: 500.0,
                end_stroke_m: 0.5,
            }],
            ..elastic(k)
        };
        let xj = Vector3::new(l0 - 0.01, 0.0, 0.0);
        let m = axial(&crushing, &committed, &mut trial, l0, &xi, &xj);
        assert!((m.load_n - 500.0).abs() < 1e-9);
        assert!(m.stiffness[(0, 0)].abs() < 1e-12);
        assert!((m.stiffness[(1, 1)] + 500.0 / (l0 - 0.01)).abs() < 1e-9);
    }

    #[test]
    fn bending_derivatives_match_finite_differences() {
        let k = 300.0;
        let t = Vector3::new(0.3, -0.2, 1.0).normalize();
        let b = tangent_basis(&t, &Vector3::x());
        let xa = Vector3::new(0.1, 0.2, -0.1);
        let xb = Vector3::new(0.5, 0.1, 1.4);
        let u = |t: &Vector3<f64>, xb: &Vector3<f64>| bending(k, t, &b, &xa, xb);
        let base = u(&t, &xb);
        let h = 1e-6;
        for a in 0..3 {
            let mut dx = Vector3::zeros();
            dx[a] = h;
            let plus = u(&t, &(xb + dx));
            let minus = u(&t, &(xb - dx));
            // Force = gradient of the energy.
            let grad = (plus.energy_j - minus.energy_j) / (2.0 * h);
            assert!((grad - base.force_far[a]).abs() < 1e-6, "force {a}");
            // Stiffness = gradient of the force.
            let col = (plus.force_far - minus.force_far) / (2.0 * h);
            for r in 0..3 {
                assert!((col[r] - base.k_dd[(r, a)]).abs() < 1e-5, "k_dd {r} {a}");
            }
        }
        for a in 0..2 {
            let mut phi = Vector2::zeros();
            phi[a] = h;
            let tp = rotate(&t, &b, &phi);
            let tm = rotate(&t, &b, &(-phi));
            let plus = u(&tp, &xb);
            let minus = u(&tm, &xb);
            let grad = (plus.energy_j - minus.energy_j) / (2.0 * h);
            assert!((grad - base.moment[a]).abs() < 1e-6, "moment {a}");
            let col = (plus.force_far - minus.force_far) / (2.0 * h);
            for r in 0..3 {
                assert!(
                    (col[r] - base.k_dphi[(r, a)]).abs() < 1e-5,
                    "k_dphi {r} {a}"
                );
            }
            let curv = (plus.energy_j - 2.0 * base.energy_j + minus.energy_j) / (h * h);
            assert!(
                (curv - base.k_phiphi).abs() < 1e-3 * k,
                "k_phiphi {a} {curv}"
            );
        }
    }

    #[test]
    fn propped_cantilever_tip_stiffness() {
        // Director along the chord; a small lateral tip move w stores
        // ½ (3EI/L³) w².
        let (ei, l) = (200.0, 0.5);
        let k = 3.0 * ei / l;
        let t = Vector3::z();
        let b = tangent_basis(&t, &Vector3::x());
        let w = 1e-4;
        let tip = Vector3::new(w, 0.0, l);
        let r = bending(k, &t, &b, &Vector3::zeros(), &tip);
        let expected = 0.5 * 3.0 * ei / l.powi(3) * w * w;
        assert!(
            (r.energy_j - expected).abs() < 1e-6 * expected,
            "{}",
            r.energy_j
        );
    }
}
