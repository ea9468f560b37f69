//! The DAQ bridge process: the rig's clock master.
//!
//! It runs the very loop and safety logic of the plant simulator
//! ([`pneuservo_plant::run_clock_master`]) around a [`DaqBoard`] backend. No hardware backend
//! exists yet, so it refuses to start with a clear message when no board is configured (or an
//! unknown one is named).

use pneuservo_core::params::Params;
use pneuservo_core::plant::PlantTruth;
use pneuservo_core::sensor::SensorReading;
use pneuservo_interfaces::{Ports, Role};
use pneuservo_plant::{run_clock_master, ClockBackend, ClockOptions, ClockReport};

/// A DAQ board: reads position and pressures, writes the two valve voltages.
pub trait DaqBoard {
    fn name(&self) -> &str;
    /// Reads the sensors now (velocity NaN if the rig has no velocity sensor).
    fn read(&mut self) -> anyhow::Result<SensorReading>;
    /// Sets the valve voltages, V (0-5), held until the next write.
    fn write(&mut self, u1_v: f64, u2_v: f64) -> anyhow::Result<()>;
}

/// The hardware backends this build knows (none yet).
pub const KNOWN_BOARDS: &[&str] = &[];

/// Opens the board named on the command line.
pub fn open_board(board: Option<&str>) -> anyhow::Result<Box<dyn DaqBoard>> {
    match board.filter(|b| !b.trim().is_empty()) {
        None => anyhow::bail!(
            "no DAQ board configured: pass --board NAME. This build has no hardware backend yet ({}); \
             to run the set without a rig use the plant simulator (`pneuservo up --plant sim`)",
            if KNOWN_BOARDS.is_empty() { "known boards: none".to_string() } else { format!("known boards: {}", KNOWN_BOARDS.join(", ")) }
        ),
        Some(name) => anyhow::bail!(
            "unknown DAQ board `{name}`: this build has no hardware backend yet; \
             to run the set without a rig use the plant simulator (`pneuservo up --plant sim`)"
        ),
    }
}

/// A board as a clock backend. A read failure is fatal (the loop cannot continue blind); the
/// valves are written at once when a command arrives.
struct BoardBackend {
    board: Box<dyn DaqBoard>,
    failed: Option<anyhow::Error>,
}

impl ClockBackend for BoardBackend {
    fn simulated(&self) -> bool {
        false
    }

    fn sample(&mut self) -> (SensorReading, Option<PlantTruth>) {
        match self.board.read() {
            Ok(r) => (r, None),
            Err(e) => {
                tracing::error!("DAQ read failed: {e:#}");
                self.failed.get_or_insert(e);
                pneuservo_runtime::signals::request_shutdown();
                (SensorReading { position_m: f64::NAN, p1_pa: f64::NAN, p2_pa: f64::NAN, velocity_m_s: f64::NAN }, None)
            }
        }
    }

    fn apply(&mut self, u1_v: f64, u2_v: f64, _ts_s: f64) {
        let clean = |u: f64| if u.is_finite() { u.clamp(0.0, 5.0) } else { 2.5 };
        if let Err(e) = self.board.write(clean(u1_v), clean(u2_v)) {
            tracing::error!("DAQ write failed: {e:#}");
            self.failed.get_or_insert(e);
            pneuservo_runtime::signals::request_shutdown();
        }
    }
}

/// Runs the DAQ bridge until SIGTERM/SIGINT.
pub fn run(params: &Params, board: Option<&str>, opts: &ClockOptions, domain: &str, iceoryx2_config: Option<&std::path::Path>) -> anyhow::Result<ClockReport> {
    let board = open_board(board)?;
    tracing::info!(board = board.name(), "DAQ board open");
    let ports = Ports::new(domain, Role::Daq.name(), iceoryx2_config)?;
    let mut backend = BoardBackend { board, failed: None };
    let report = run_clock_master(&mut backend, params, opts, &ports, Role::Daq)?;
    // Leave the valves in the safe state.
    let (u1, u2) = pneuservo_plant::clock::safe_voltages(params.safety.safe_state);
    let _ = backend.board.write(u1, u2);
    match backend.failed {
        Some(e) => Err(e.context("DAQ board failed")),
        None => Ok(report),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn refuses_without_a_board() {
        let e = super::open_board(None).err().expect("refused").to_string();
        assert!(e.contains("no DAQ board configured"), "{e}");
        let e = super::open_board(Some("ni6009")).err().expect("refused").to_string();
        assert!(e.contains("unknown DAQ board `ni6009`"), "{e}");
    }
}
