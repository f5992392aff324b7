//! Mass properties of the composite rigid body: the center body plus every
//! footpad that is currently attached to it.

use nalgebra::{Matrix3, Vector3};

use super::lander::Lander;

/// Mass properties in body axes.
#[derive(Debug, Clone, Copy)]
pub struct MassProps {
    /// Mass, kg.
    pub mass_kg: f64,
    /// C.g. from the body reference point, m.
    pub cg_m: Vector3<f64>,
    /// Inertia about the c.g., kg·m².
    pub inertia: Matrix3<f64>,
    /// Its inverse.
    pub inertia_inv: Matrix3<f64>,
}

/// Inertia of a point mass `m` at offset `r` (parallel-axis term).
pub fn point_inertia(m: f64, r: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m
}

/// Center body plus point masses `pad_mass` at each of `pads` (body axes,
/// from the reference point).
pub fn composite<'a>(
    lander: &Lander,
    pads: impl Iterator<Item = &'a Vector3<f64>> + Clone,
) -> MassProps {
    let mb = lander.body_mass_kg;
    let mp = lander.pad_mass_kg;
    let mut mass = mb;
    let mut first = lander.body_cg_m * mb;
    for p in pads.clone() {
        mass += mp;
        first += p * mp;
    }
    let cg = first / mass;
    let mut inertia = lander.body_inertia + point_inertia(mb, &(lander.body_cg_m - cg));
    for p in pads {
        inertia += point_inertia(mp, &(p - cg));
    }
    let inertia_inv = inertia.try_inverse().unwrap_or_else(Matrix3::zeros);
    MassProps {
        mass_kg: mass,
        cg_m: cg,
        inertia,
        inertia_inv,
    }
}
