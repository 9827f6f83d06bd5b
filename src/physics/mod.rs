//! Physics: vectors, constants, frames, exact two-body propagation, a numerical integrator and CW guidance.

pub mod consts;
pub mod cw;
pub mod frames;
pub mod kepler;
pub mod ode;
pub mod vec3;

pub use frames::{HillFrame, HillState, InertialState};
pub use vec3::Vec3;
