//! The laws (bottom floor): strut load-stroke, soil, gear kinematics, the
//! footpad's implicit step on the ground, mass
//! properties, the flexible body's modes, support-polygon stability, the
//! acceleration filter, the explicit-stability limit of the step, and the
//! lander parameters they act on. Plain functions of plain data; nothing
//! here knows about configs, files or campaigns.

pub mod bearing;
pub mod body;
pub mod clearance;
pub mod filter;
pub mod flexible;
pub mod footpad;
pub mod gear;
pub mod lander;
pub mod pad_shape;
pub mod soil;
pub mod stability;
pub mod step_limit;
pub mod strut;
pub mod terrain;
