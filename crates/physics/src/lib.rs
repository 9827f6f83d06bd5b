//! rpod-physics: relative orbital motion for rendezvous and proximity operations. Vectors, constants,
//! frames, orbital elements, exact two-body propagation, force models, a numerical integrator (and a
//! target and chaser propagated through it), CW guidance, the other linear models
//! (Schweighart–Sedwick, Yamanaka–Ankersen), Lambert's problem, and the maneuvers flown over them.

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
#![warn(clippy::too_many_lines)]

pub mod consts;
pub mod cw;
pub mod elements;
pub mod forces;
pub mod frames;
pub mod kepler;
pub mod lambert;
pub mod linear;
pub mod maneuver;
pub mod models;
pub mod ode;
pub mod pair;
pub mod vec3;

pub use frames::{HillFrame, HillState, InertialState};
pub use vec3::Vec3;
