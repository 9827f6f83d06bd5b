//! Physics: vectors, constants, frames, orbital elements, exact two-body propagation, force models, a
//! numerical integrator (and a target and chaser propagated through it), CW guidance, the other linear
//! models (Schweighart–Sedwick, Yamanaka–Ankersen) and Lambert's problem.

pub mod consts;
pub mod cw;
pub mod elements;
pub mod forces;
pub mod frames;
pub mod kepler;
pub mod lambert;
pub mod linear;
pub mod ode;
pub mod pair;
pub mod vec3;

pub use frames::{HillFrame, HillState, InertialState};
pub use vec3::Vec3;
