//! The DAQ bridge process: the rig's clock master.
//!
//! It runs the loop and safety logic shared with the plant simulator
//! ([`pneuservo_runtime::clock::run_clock_master`]) around a board opened from `[daq]`: the
//! `comedi` backend (libcomedi) or the `daqnavi` backend (Advantech libbiodaq), each loading its
//! vendor library at run time. The valves are set to the safe state as soon as the board is
//! open, before anything else, and stay there until the first command. A board error ends the
//! run with the valves safe (if the board
//! still answers) and the board's own text; an input outside its calibrated range for
//! `safety.max_missed_cycles` cycles holds the valves safe until the run ends, then fails it.

pub mod backend;
pub mod board;
pub mod comedi;
pub mod daqnavi;
pub mod open;
pub mod polarity;
pub mod rig_check;

pub use backend::{BoardBackend, Failure};
pub use board::{AnalogIo, BoardError, BoardReading, DaqBoard, RawSample};
pub use open::open_board;

use pneuservo_core::config::params::Params;
use pneuservo_interfaces::{Ports, Role};
use pneuservo_runtime::clock::{run_clock_master, safe_voltages, ClockOptions, ClockReport};
use pneuservo_runtime::stop::Stop;

/// Runs the DAQ bridge until SIGTERM/SIGINT (or its cycles are done), then leaves the valves in
/// the safe state.
pub fn run(params: &Params, opts: &ClockOptions, domain: &str, iceoryx2_config: Option<&std::path::Path>, stop: &Stop) -> anyhow::Result<ClockReport> {
    // The board first: a missing library or device fails at once, before any IPC.
    let mut board = open_board(&params.daq)?;
    // The outputs hold their power-on or last value until written: the safe state right away,
    // held until the first command arrives (the clock master starts from it, too).
    let (u1, u2) = safe_voltages(params.safety.safe_state);
    board.write(u1, u2).map_err(|e| anyhow::anyhow!("cannot set the valves to the safe state after opening the board: {e}"))?;
    tracing::info!(board = board.describe(), u1_v = u1, u2_v = u2, "DAQ board open, valves in the safe state");
    pneuservo_runtime::realtime::apply(&params.realtime, pneuservo_core::config::realtime::ChainStage::Clock)?;
    let ports = Ports::new(domain, Role::Daq.name(), iceoryx2_config)?;
    let mut backend = BoardBackend::new(board, params.safety.max_missed_cycles);
    let result = run_clock_master(&mut backend, params, opts, &ports, Role::Daq, stop);
    let (u1, u2) = safe_voltages(params.safety.safe_state);
    let safe = backend.board.write(u1, u2);
    let report = result?;
    match backend.failure() {
        Some(Failure::Board(e)) => {
            let valves = match safe {
                Ok(()) => "the valves are in the safe state".to_string(),
                Err(w) => format!("the valves could not be set safe: {w}"),
            };
            Err(anyhow::anyhow!("DAQ board failed after {} cycles: {e}; {valves}", report.cycles))
        }
        Some(Failure::Sensor(text)) => Err(anyhow::anyhow!("sensor failure, the valves were held in the safe state: {text}")),
        None => {
            safe.map_err(|e| anyhow::anyhow!("cannot leave the valves in the safe state: {e}"))?;
            Ok(report)
        }
    }
}
