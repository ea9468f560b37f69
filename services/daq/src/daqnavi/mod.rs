//! The `daqnavi` backend (placeholder while it is written).

use pneuservo_core::daq::DaqSetup;

use crate::board::{AnalogIo, BoardError, RawSample};

#[derive(Debug)]
pub struct DaqNaviIo;

impl DaqNaviIo {
    pub fn open(_setup: &DaqSetup) -> Result<DaqNaviIo, BoardError> {
        Err(BoardError::Channel { key: "daq.backend".into(), text: "daqnavi: not yet".into() })
    }
}

impl AnalogIo for DaqNaviIo {
    fn describe(&self) -> String {
        String::new()
    }
    fn read_input(&mut self, _index: usize) -> Result<RawSample, BoardError> {
        unreachable!()
    }
    fn write_output(&mut self, _index: usize, _volts: f64) -> Result<(), BoardError> {
        unreachable!()
    }
}
