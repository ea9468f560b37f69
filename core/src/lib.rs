//! pneuservo-core: every equation of the pneumatic servo, as pure step functions.
//!
//! No IPC, no clock, no threads, no file I/O: time is an argument, so the offline simulation
//! ([`closed_loop`]) and the process set call the same functions and produce the same bits.

pub mod closed_loop;
pub mod compensator;
pub mod config;
pub mod control;
pub mod daq;
pub mod design;
pub mod estimator;
pub mod friction;
pub mod friction_experiment;
pub mod gains;
pub mod gas;
pub mod identify;
pub mod input_gain;
pub mod kalman;
pub mod metrics;
pub mod noise;
pub mod overrides;
pub mod params;
pub mod plant;
pub mod plant_state;
pub mod prediction;
pub mod realtime;
pub mod reference;
pub mod safe_command;
pub mod resolve;
pub mod sampled_loop;
pub mod sensor;
pub mod trace;
pub mod trajectory;
pub mod validate;
pub mod trapezoid;
pub mod uncertainty;
