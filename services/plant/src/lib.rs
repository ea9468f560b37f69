//! The plant simulator process: the simulated cylinder as a backend of the clock-master loop it
//! shares with the DAQ bridge ([`pneuservo_runtime::clock`]).
//!
//! The clock master publishes one `Measurement` per period and applies that cycle's
//! `ValveCommand` (docs/design.md §6):
//! * **lockstep** (simulator only): after measurement k it waits for the command of cycle k, then
//!   integrates to k + 1; no wall-clock pacing, so the run is deterministic and bit-identical to
//!   the offline simulation (the very same `Plant::truth`, `Plant::measure`, `Plant::advance`
//!   calls in the same order as `ClosedLoop::step`);
//! * **real time**: cycle k starts at t0 + k Ts on CLOCK_MONOTONIC. A command that has not
//!   arrived by the end of its cycle is counted as missed and the last one is held; after
//!   `safety.max_missed_cycles` consecutive misses the valves go to `safety.safe_state` and
//!   `io/status` says so. A command with any other seq is late and ignored.
//!
//! The latency from publishing measurement k to the arrival of command k is measured every cycle
//! and carried in `io/status` (per cycle, and running p50/p99/max).

pub use pneuservo_runtime::clock::{run_clock_master, ClockBackend, ClockOptions, ClockReport};

use pneuservo_core::config::params::Params;
use pneuservo_core::simulation::plant::{Plant, PlantTruth};
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_interfaces::{Ports, Role};
use pneuservo_runtime::stop::Stop;

/// The simulated cylinder as a clock backend.
#[derive(Debug)]
pub struct SimBackend {
    plant: Plant,
}

impl SimBackend {
    pub fn new(params: &Params) -> SimBackend {
        SimBackend { plant: Plant::new(params) }
    }
}

impl ClockBackend for SimBackend {
    fn simulated(&self) -> bool {
        true
    }

    fn sample(&mut self) -> (SensorReading, Option<PlantTruth>) {
        // The order of ClosedLoop::step: truth, then the sensors.
        let truth = self.plant.truth();
        let reading = self.plant.measure();
        (reading, Some(truth))
    }

    fn apply(&mut self, u1_v: f64, u2_v: f64, ts_s: f64) {
        self.plant.advance(u1_v, u2_v, ts_s);
    }
}

/// Runs the plant simulator until `stop` is set (by SIGTERM/SIGINT in the service).
pub fn run(params: &Params, opts: &ClockOptions, domain: &str, iceoryx2_config: Option<&std::path::Path>, stop: &Stop) -> anyhow::Result<ClockReport> {
    pneuservo_runtime::realtime::apply(&params.realtime, pneuservo_core::config::realtime::ChainStage::Clock)?;
    let ports = Ports::new(domain, Role::Plant.name(), iceoryx2_config)?;
    let mut backend = SimBackend::new(params);
    run_clock_master(&mut backend, params, opts, &ports, Role::Plant, stop)
}
