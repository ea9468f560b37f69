//! pneuservo-simrig: the simulated rig behind the simulated DAQ boards (`pneuservo-sim-comedi`,
//! `pneuservo-sim-daqnavi`). Each board crate is a `cdylib` exporting its vendor library's C
//! symbols and keeps one [`SimRig`] per opened device: `core`'s plant, integrated up to
//! CLOCK_MONOTONIC at every call, so the DAQ bridge runs against it in real time exactly as
//! against hardware.

pub mod config;
pub mod rig;

pub use config::{FaultConfig, FaultKind, SimBoardSetup, SimConfigError, CONFIG_ENV};
pub use rig::{from_code, monotonic_ns, to_code, RigError, SimRig};
