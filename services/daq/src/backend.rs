//! A board as a clock backend: reads each cycle, writes each command, and turns board and sensor
//! failures into a [`BackendFault`] so the clock master puts the valves into the safe state.

use pneuservo_core::simulation::plant::PlantTruth;
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_runtime::clock::{BackendFault, ClockBackend};

use crate::board::{BoardError, BoardReading, DaqBoard};

/// Why the run must end in error.
#[derive(Debug)]
pub enum Failure {
    /// A read or write failed, or the board vanished.
    Board(BoardError),
    /// An input stayed outside its calibrated range.
    Sensor(String),
}

#[derive(Debug)]
pub struct BoardBackend {
    pub board: DaqBoard,
    /// Consecutive out-of-range cycles that put the valves into the safe state.
    max_out_of_range: u32,
    out_of_range: [u32; 3],
    /// The supply channel read in range last cycle (an out-of-range supply is not a failure:
    /// the law runs on the supply's estimate meanwhile).
    supply_in_range: bool,
    failure: Option<Failure>,
}

const NAN_READING: SensorReading = SensorReading { position_m: f64::NAN, p1_pa: f64::NAN, p2_pa: f64::NAN, velocity_m_s: f64::NAN, supply_pa: f64::NAN };

impl BoardBackend {
    pub fn new(board: DaqBoard, max_out_of_range: u32) -> BoardBackend {
        BoardBackend { board, max_out_of_range, out_of_range: [0; 3], supply_in_range: true, failure: None }
    }

    /// Says once when the supply channel leaves its range, and once when it is back.
    fn check_supply(&mut self, r: &BoardReading) {
        let (Some(s), Some(c)) = (r.supply, self.board.supply()) else { return };
        if s.in_range == self.supply_in_range {
            return;
        }
        self.supply_in_range = s.in_range;
        if s.in_range {
            tracing::info!("{}: reads {:.0} Pa again: B runs on the measured supply", c.role.key(), s.pa);
        } else {
            tracing::warn!(
                "{}: reads {:.0} Pa ({:.4} V, code {} of {}) outside [{}, {}] Pa or at a rail: B runs on the supply's estimate (or rig.supply_pressure_pa) until it reads in range",
                c.role.key(),
                s.pa,
                s.raw.volts,
                s.raw.code,
                s.raw.maxdata,
                c.valid_min,
                c.valid_max
            );
        }
    }

    pub fn failure(self) -> Option<Failure> {
        self.failure
    }

    fn board_failed(&mut self, e: BoardError) {
        tracing::error!("{e}");
        if !matches!(self.failure, Some(Failure::Board(_))) {
            self.failure = Some(Failure::Board(e));
        }
    }

    /// Counts consecutive out-of-range readings per input; the first input out of range for
    /// `max_out_of_range` cycles is a sensor failure.
    fn check_ranges(&mut self, r: &BoardReading) {
        for (i, ok) in r.in_range.iter().enumerate() {
            self.out_of_range[i] = if *ok { 0 } else { self.out_of_range[i] + 1 };
            if self.out_of_range[i] >= self.max_out_of_range && self.failure.is_none() {
                let c = &self.board.inputs()[i];
                let units = [r.sensors.position_m, r.sensors.p1_pa, r.sensors.p2_pa][i];
                let raw = r.raw[i];
                let text = format!(
                    "{}: the sensor reads {units:.6} {} ({:.4} V, code {} of {}) outside [{}, {}] {} or at a rail for {} cycles: a stuck or disconnected sensor",
                    c.role.key(),
                    c.role.unit(),
                    raw.volts,
                    raw.code,
                    raw.maxdata,
                    c.valid_min,
                    c.valid_max,
                    c.role.unit(),
                    self.out_of_range[i]
                );
                tracing::error!("{text}");
                self.failure = Some(Failure::Sensor(text));
            }
        }
    }
}

impl ClockBackend for BoardBackend {
    fn simulated(&self) -> bool {
        false
    }

    fn sample(&mut self) -> (SensorReading, Option<PlantTruth>) {
        if matches!(self.failure, Some(Failure::Board(_))) {
            return (NAN_READING, None);
        }
        match self.board.read() {
            Ok(r) => {
                self.check_ranges(&r);
                self.check_supply(&r);
                (r.sensors, None)
            }
            Err(e) => {
                self.board_failed(e);
                (NAN_READING, None)
            }
        }
    }

    fn apply(&mut self, u1_v: f64, u2_v: f64, _ts_s: f64) {
        if let Err(e) = self.board.write(u1_v, u2_v) {
            self.board_failed(e);
        }
    }

    fn fault(&self) -> Option<BackendFault> {
        match self.failure {
            None => None,
            Some(Failure::Sensor(_)) => Some(BackendFault::HoldSafe),
            Some(Failure::Board(_)) => Some(BackendFault::Fatal),
        }
    }
}
