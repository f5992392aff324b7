//! The model: everything one landing needs, validated and immutable
//! (built once by `config`, shared read-only by every landing; radians and
//! SI inside). It imports only [`crate::physics`].

use nalgebra::{UnitQuaternion, Vector3};

use crate::physics::soil::Soil;

/// Key mixed into the master seed for the rock generator (the sampler's
/// streams stay its own).
const ROCK_STREAM_KEY: u64 = 0x7e44_a15a_3d0c_6b1f;

/// Key mixed into the master seed for the crater generator.
const CRATER_STREAM_KEY: u64 = 0x3c8f_0d29_b6e1_47a5;

/// Most legs a lander may have (fixed-size per-leg scratch).
pub const MAX_LEGS: usize = 8;

pub use crate::physics::clearance::MAX_CLEARANCE_POINTS;

/// Everything one landing needs.
#[derive(Debug, Clone)]
pub struct Model {
    /// Config name.
    pub name: String,
    /// The lander.
    pub lander: Lander,
    /// Soil under each pad (one per leg, in the legs' order).
    pub soils: Vec<Soil>,
    /// Terrain plane and its rocks (the explicit ones, and once placed by
    /// [`Model::place_features`], the sampled ones).
    pub terrain: Terrain,
    /// The site's rock population, sampled per landing.
    pub rock_population: Option<RockPopulation>,
    /// The site's crater population, sampled per landing.
    pub crater_population: Option<CraterPopulation>,
    /// Touchdown state.
    pub touchdown: Touchdown,
    /// Residual thrust.
    pub thrust: Thrust,
    /// Failure limits.
    pub limits: Limits,
    /// Integrator and stopping rules.
    pub sim: SimOptions,
    /// Local gravity, m/s².
    pub gravity_mps2: f64,
}

pub use crate::physics::lander::{Junction, Lander, Leg, PadDynamics};
pub use crate::physics::terrain::craters::CraterPopulation;
pub use crate::physics::terrain::rocks::RockPopulation;
pub use crate::physics::terrain::Terrain;

/// Attitude reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttitudeReference {
    /// Angles from the vertical (gravity) frame.
    Vertical,
    /// Angles from the surface frame (z along the slope normal).
    Surface,
}

/// Touchdown state (radians inside).
#[derive(Debug, Clone, Copy)]
pub struct Touchdown {
    /// Downward vertical velocity, m/s.
    pub vertical_velocity_mps: f64,
    /// Horizontal speed, m/s.
    pub horizontal_velocity_mps: f64,
    /// Azimuth of the horizontal velocity, rad.
    pub velocity_azimuth_rad: f64,
    /// Yaw, pitch, roll (Z-Y-X), rad.
    pub yaw_pitch_roll_rad: [f64; 3],
    /// Body rates (roll, pitch, yaw) about body x, y, z, rad/s.
    pub body_rates_radps: Vector3<f64>,
    /// Attitude reference.
    pub reference: AttitudeReference,
}

/// Residual thrust along body +z through the body c.g.
#[derive(Debug, Clone, Copy, Default)]
pub struct Thrust {
    /// Thrust at touchdown, N.
    pub force_n: f64,
    /// Shutdown delay, s.
    pub shutdown_delay_s: f64,
    /// Decay time, s.
    pub decay_time_s: f64,
}

impl Thrust {
    /// Thrust at time `t`, N.
    pub fn at(&self, t: f64) -> f64 {
        if self.force_n == 0.0 || t < self.shutdown_delay_s {
            self.force_n
        } else if self.decay_time_s > 0.0 {
            self.force_n * (-(t - self.shutdown_delay_s) / self.decay_time_s).exp()
        } else {
            0.0
        }
    }
}

/// Failure limits.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Normal over-g limit, g (infinite: none).
    pub max_normal_accel_g: f64,
    /// Lateral over-g limit, g.
    pub max_lateral_accel_g: f64,
    /// Largest net slide of the lander after first contact, m.
    pub max_slide_m: f64,
}

/// Integrator and stopping rules.
#[derive(Debug, Clone, Copy)]
pub struct SimOptions {
    /// Step, s.
    pub dt_s: f64,
    /// Longest simulated time, s.
    pub max_time_s: f64,
    /// Acceleration filter cutoff, Hz (0: off).
    pub accel_filter_hz: f64,
    /// Settle hold time, s.
    pub settle_hold_s: f64,
    /// Settle speed, m/s.
    pub settle_speed_mps: f64,
    /// Settle rate, rad/s.
    pub settle_rate_radps: f64,
    /// Rotation past a pivot edge that decides a tip-over, rad.
    pub tip_confirm_rad: f64,
    /// Largest energy residual as a fraction of the energy scale.
    pub max_energy_error_fraction: f64,
    /// Time-history interval, s.
    pub record_interval_s: f64,
}

impl Model {
    /// Add the sampled rocks and craters of landing `index` of a campaign
    /// with master `seed` (ChaCha8 generators of their own, keyed by both,
    /// so that the features depend on (seed, index) alone).
    pub fn place_features(&mut self, seed: u64, index: u64) {
        use rand::SeedableRng;
        let rng = |key: u64| {
            let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(seed ^ key);
            rng.set_stream(index);
            rng
        };
        if let Some(pop) = self.rock_population {
            self.terrain
                .rocks
                .extend(pop.sample(&mut rng(ROCK_STREAM_KEY)));
            self.terrain.index_rocks();
        }
        if let Some(pop) = self.crater_population {
            self.terrain
                .craters
                .extend(pop.sample(&mut rng(CRATER_STREAM_KEY)));
        }
    }

    /// The soil under pad `i`.
    pub fn soil(&self, i: usize) -> &Soil {
        &self.soils[i]
    }
}

/// The body's attitude at touchdown: the configured yaw, pitch and roll
/// (Z-Y-X) from the vertical frame, or from the surface frame (z along the
/// terrain's unit `normal`).
pub fn initial_attitude(touchdown: &Touchdown, normal: &Vector3<f64>) -> UnitQuaternion<f64> {
    let [yaw, pitch, roll] = touchdown.yaw_pitch_roll_rad;
    let ypr = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll);
    match touchdown.reference {
        AttitudeReference::Vertical => ypr,
        AttitudeReference::Surface => {
            let r = UnitQuaternion::rotation_between(&Vector3::z(), normal)
                .unwrap_or_else(UnitQuaternion::identity);
            r * ypr
        }
    }
}
