//! One integration-test crate (one link), in modules by subject. Every number asserted comes from
//! outside the code: published cases (docs/reference-cases.md), closed forms, conservation laws,
//! scaling laws, or an independent method.

#![warn(clippy::too_many_lines)]

mod analysis;
mod budget;
mod cli;
mod common;
mod durability;
mod far;
mod filtering;
mod forces;
mod guidance;
mod input;
mod lanes;
mod maneuvers;
mod nav;
mod physics;
mod safety;
mod sampling;
mod schema;
mod signoff;
mod stopping;
mod sweep;
mod truths;
mod watched;
