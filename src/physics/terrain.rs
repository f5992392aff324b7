//! The terrain: a plane through the world origin with a slope and a
//! downhill direction.

use nalgebra::Vector3;

/// Terrain plane through the world origin.
#[derive(Debug, Clone, Copy)]
pub struct Terrain {
    /// Slope, rad.
    pub slope_rad: f64,
    /// Downhill azimuth in the reference frame, rad.
    pub downhill_azimuth_rad: f64,
}

impl Terrain {
    /// Unit surface normal (world): tilted towards downhill.
    pub fn normal(&self) -> Vector3<f64> {
        let (s, c) = self.slope_rad.sin_cos();
        Vector3::new(
            s * self.downhill_azimuth_rad.cos(),
            s * self.downhill_azimuth_rad.sin(),
            c,
        )
    }

    /// Unit downhill direction in the surface plane (world).
    pub fn downhill(&self) -> Vector3<f64> {
        let (s, c) = self.slope_rad.sin_cos();
        Vector3::new(
            c * self.downhill_azimuth_rad.cos(),
            c * self.downhill_azimuth_rad.sin(),
            -s,
        )
    }
}
