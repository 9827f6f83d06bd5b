//! One integration-test crate (one link), in modules by subject. Every number asserted comes from
//! outside the code: published cases (docs/reference-cases.md), closed forms, conservation laws,
//! scaling laws, or an independent method.

mod analysis;
mod budget;
mod cli;
mod common;
mod forces;
mod guidance;
mod maneuvers;
mod physics;
mod schema;
mod signoff;
mod stopping;
mod sweep;
mod truths;
