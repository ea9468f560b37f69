//! pneuservo-core: every equation of the pneumatic servo, as pure step functions.
//!
//! No IPC, no clock, no threads, no file I/O: time is an argument, so the offline simulation
//! ([`simulation::closed_loop`]) and the process set call the same functions and produce the same bits.

pub mod config;
pub mod control;
pub mod design;
pub mod estimation;
pub mod identification;
pub mod model;
pub mod simulation;
pub mod trajectory;
