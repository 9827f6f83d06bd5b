//! rpod-physics: relative orbital motion for rendezvous and proximity operations, usable on its own.
//!
//! - [`cw`]: the Clohessy–Wiltshire state-transition matrix and its targeting ([`cw::CwTransfer`]);
//!   [`linear`]: Schweighart–Sedwick's J2-linearized model and Yamanaka–Ankersen's eccentric one.
//! - [`kepler`]: exact two-body coasts of any conic (universal variables), with their Jacobian.
//! - [`lambert`]: Lambert's problem (Izzo's solver), prograde about a given pole.
//! - [`forces`], [`ode`], [`pair`]: point-mass, J2 and zonal (J2 … J6) gravity and drag, a
//!   Dormand–Prince 8(5,3) integrator, and a target and chaser integrated together through them;
//!   [`far`]: the Sun and the Moon (third bodies, an analytic ephemeris) and radiation pressure.
//! - [`frames`]: inertial and Hill (radial, along-track, cross-track) states, typed apart, and the
//!   frames between them; [`elements`]: classical orbital elements.
//! - [`maneuver`]: the plans a chaser flies (NMC, forced circle, CW and straight-line intercepts),
//!   the worlds they are flown in, the errors they meet, and the guidance that aims each burn;
//!   [`models`]: the names of those choices.
//!
//! Units are km, s and km/s throughout; a name carries its unit (`dt_s`, `rho_km`, `v_kmps`).
//!
//! A CW transfer, checked against the natural motion circumnavigation's closed form: from
//! (b, 0, 0) the chaser reaches (b cos nt, −2b sin nt, 0) leaving at ẏ = −2 n b.
//!
//! ```
//! use rpod_physics::consts::{mean_motion_rad_s, orbit_radius_km};
//! use rpod_physics::cw::CwTransfer;
//! use rpod_physics::Vec3;
//!
//! let n = mean_motion_rad_s(orbit_radius_km(2000.0));
//! let (b, t) = (1.0, 900.0); // km, s
//! let transfer = CwTransfer::new(n, t).unwrap();
//! let aim = Vec3::new(b * (n * t).cos(), -2.0 * b * (n * t).sin(), 0.0);
//! let v0 = transfer.departure_velocity(Vec3::new(b, 0.0, 0.0), aim).unwrap();
//! assert!((v0 - Vec3::new(0.0, -2.0 * n * b, 0.0)).norm() < 1e-12);
//! ```
//!
//! A Kepler coast, Vallado's Example 2-4 (40 minutes from the given state), to its printed digits:
//!
//! ```
//! use rpod_physics::consts::MU_EARTH_KM3_S2;
//! use rpod_physics::{kepler, InertialState, Vec3};
//!
//! let s0 = InertialState::new(
//!     Vec3::new(1131.340, -2282.343, 6672.423),
//!     Vec3::new(-5.64305, 4.30333, 2.42879),
//! );
//! let s = kepler::propagate(MU_EARTH_KM3_S2, &s0, 2400.0).unwrap();
//! assert!((s.r_km - Vec3::new(-4219.7527, 4363.0292, -3958.7666)).norm() < 1e-4);
//! assert!((s.v_kmps - Vec3::new(3.689866, -1.916735, -6.112511)).norm() < 1e-6);
//! ```
//!
//! A Lambert solve, Vallado's Example 7-5 (76 minutes between the two positions):
//!
//! ```
//! use rpod_physics::consts::MU_EARTH_KM3_S2;
//! use rpod_physics::{lambert, Vec3};
//!
//! let (r1, r2) = (
//!     Vec3::new(15945.34, 0.0, 0.0),
//!     Vec3::new(12214.83899, 10249.46731, 0.0),
//! );
//! let pole = Vec3::new(0.0, 0.0, 1.0);
//! let v1 = lambert::departure_velocity(
//!     MU_EARTH_KM3_S2, r1, r2, 76.0 * 60.0, pole, f64::INFINITY, Vec3::ZERO,
//! )
//! .unwrap();
//! assert!((v1 - Vec3::new(2.058913, 2.915965, 0.0)).norm() < 1e-5);
//! ```
//!
//! A J2 leg of a target and a chaser 1 km above it, checked against what J2 conserves: an axially
//! symmetric, steady field keeps each body's energy v²/2 − U(r) (U the whole field's potential,
//! μ/r and the zonal part, of which the acceleration is the gradient) and the polar component of
//! its angular momentum.
//!
//! ```
//! use rpod_physics::consts::{MU_EARTH_KM3_S2, orbit_radius_km};
//! use rpod_physics::forces::{Body, ForceModel, GravityModel, Zonal};
//! use rpod_physics::pair::{Pair, PairState};
//! use rpod_physics::{InertialState, Vec3};
//!
//! let r = orbit_radius_km(400.0);
//! let v = (MU_EARTH_KM3_S2 / r).sqrt();
//! let (c, s) = (51.6f64.to_radians().cos(), 51.6f64.to_radians().sin());
//! let target = InertialState::new(Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, v * c, v * s));
//! let body = Body { ballistic_m2_kg: 0.01, srp_m2_kg: 0.0 };
//! let pair = Pair::earth(ForceModel::earth(GravityModel::J2, false), body, body);
//! let start = PairState { target, offset_r_km: Vec3::new(1.0, 0.0, 0.0), ..Default::default() };
//! let end = pair.propagate(&start, 1500.0).unwrap();
//! let j2 = Zonal::earth_j2();
//! let energy = |s: &InertialState| {
//!     0.5 * s.v_kmps.norm2() - MU_EARTH_KM3_S2 / s.r_km.norm() - j2.potential(s.r_km)
//! };
//! for (a, b) in [(start.target, end.target), (start.chaser(), end.chaser())] {
//!     // To the integrator's tolerance (with the zonal term's sign reversed it is off by 3e-3).
//!     assert!(((energy(&b) - energy(&a)) / energy(&a)).abs() < 1e-9);
//!     let hz = |s: &InertialState| s.angular_momentum().z;
//!     assert!(((hz(&b) - hz(&a)) / hz(&a)).abs() < 1e-9);
//! }
//! ```
//!
//! A frame conversion: a chaser 1 km above a circular target, turning with it, is at rest at
//! (1, 0, 0) km in the target's Hill frame.
//!
//! ```
//! use rpod_physics::consts::{MU_EARTH_KM3_S2, orbit_radius_km};
//! use rpod_physics::{HillFrame, InertialState, Vec3};
//!
//! let r = orbit_radius_km(500.0);
//! let n = (MU_EARTH_KM3_S2 / r.powi(3)).sqrt();
//! let target = InertialState::new(Vec3::new(r, 0.0, 0.0), Vec3::new(0.0, n * r, 0.0));
//! let chaser = InertialState::new(Vec3::new(r + 1.0, 0.0, 0.0), Vec3::new(0.0, n * (r + 1.0), 0.0));
//! let hill = HillFrame::of_target(target).to_hill(&chaser);
//! assert!((hill.rho_km - Vec3::new(1.0, 0.0, 0.0)).norm() < 1e-9);
//! assert!(hill.rhodot_kmps.norm() < 1e-12);
//! ```

// `!(x > 0.0)` is how this crate says "not positive, or NaN": the negation is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]
#![warn(clippy::too_many_lines)]

pub mod consts;
pub mod cw;
pub mod elements;
pub mod far;
pub mod forces;
pub mod frames;
pub mod kepler;
pub mod lambert;
pub mod linear;
pub mod maneuver;
pub mod models;
pub mod nav;
pub mod ode;
pub mod pair;
pub mod simd;
pub mod vec3;

pub use frames::{HillFrame, HillState, InertialState};
pub use vec3::Vec3;

/// The README's example, run as a test.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeExample;
