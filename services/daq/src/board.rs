//! A board as the DAQ bridge sees it: a backend reads and writes volts on the configured
//! channels ([`AnalogIo`]); [`DaqBoard`] applies the `[daq]` calibration on top, so every backend
//! reports in m and Pa and takes valve volts.

use pneuservo_core::config::daq::{Channel, DaqSetup};
use pneuservo_core::control::safe_command::CommandLimit;
use pneuservo_core::model::sensor::SensorReading;

/// One analog input sample: volts, and the converter code it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawSample {
    pub volts: f64,
    pub code: u32,
    /// The converter's largest code (4095 for 12 bit).
    pub maxdata: u32,
}

impl RawSample {
    /// At the converter's lowest or highest code: the signal may be beyond the range.
    pub fn at_rail(&self) -> bool {
        self.code == 0 || self.code >= self.maxdata
    }
}

/// Why a vendor library could not be loaded: the library itself, or one of its symbols.
#[derive(Debug)]
pub enum LoadError {
    Library(String),
    Symbol(&'static str, String),
}

/// The code of an ideal converter with codes 0..=maxdata over [min_v, max_v] for `volts`.
pub fn code_of(volts: f64, min_v: f64, max_v: f64, maxdata: u32) -> u32 {
    ((volts - min_v) / (max_v - min_v) * f64::from(maxdata)).round().clamp(0.0, f64::from(maxdata)) as u32
}

/// What a backend failed at, with the board's own text.
#[derive(Debug, thiserror::Error)]
pub enum BoardError {
    #[error("{backend} backend: cannot load the library {library} ({detail}); install {package}, or set daq.library to its path")]
    LibraryMissing { backend: &'static str, library: String, package: &'static str, detail: String },
    #[error("{backend} backend: the library {library} has no symbol {symbol} ({detail})")]
    Symbol { backend: &'static str, library: String, symbol: &'static str, detail: String },
    #[error("{backend} backend: cannot open the device {device} (daq.device): {text}")]
    Device { backend: &'static str, device: String, text: String },
    /// A channel the board lacks: `{key} = {value}: {text}`, the text saying what the board
    /// offers (no value where the key was left to its default).
    #[error("{key}{}: {text}", value.as_ref().map(|v| format!(" = {v}")).unwrap_or_default())]
    Channel { key: String, value: Option<String>, text: String },
    /// SIGINT/SIGTERM during a check that moves the valves: it stops and sets them safe.
    #[error("interrupted: the valves were set to the safe state")]
    Interrupted,
    #[error("{backend} board {device}: {op} failed: {text}")]
    Io { backend: &'static str, device: String, op: String, text: String },
}

impl BoardError {
    /// A library that did not load, named with its backend and the package that provides it.
    pub fn from_load(backend: pneuservo_core::config::daq::DaqBackend, library: &str, e: LoadError) -> BoardError {
        let (name, library) = (backend.name(), library.to_string());
        match e {
            LoadError::Library(detail) => BoardError::LibraryMissing { backend: name, library, package: backend.default_library().1, detail },
            LoadError::Symbol(symbol, detail) => BoardError::Symbol { backend: name, library, symbol, detail },
        }
    }
}

/// Input `index` of a backend's resolved channels: 0-2 position, p1, p2, and 3 the supply
/// (an error naming `daq.supply` where the setup has none).
pub fn input_of<R: Copy>(inputs: &[R; 3], supply: Option<R>, index: usize) -> Result<R, BoardError> {
    match index {
        0..=2 => Ok(inputs[index]),
        3 => supply.ok_or_else(|| BoardError::Channel { key: "daq.supply".into(), value: None, text: "not configured: this setup reads no supply pressure".into() }),
        _ => Err(BoardError::Channel { key: format!("input {index}"), value: None, text: "no such input (allowed: 0 to 3)".into() }),
    }
}

/// A backend: volts in and out on the channels of a [`DaqSetup`], by index (inputs: position,
/// p1, p2 and, where configured, the supply; outputs: valve 1, valve 2).
pub trait AnalogIo {
    /// E.g. `comedi /dev/comedi0 via libcomedi.so.0`.
    fn describe(&self) -> String;
    fn read_input(&mut self, index: usize) -> Result<RawSample, BoardError>;
    /// Reads the three inputs (a backend may do it in one call).
    fn read_inputs(&mut self) -> Result<[RawSample; 3], BoardError> {
        Ok([self.read_input(0)?, self.read_input(1)?, self.read_input(2)?])
    }
    /// Writes `volts` (already within the channel's range) to output `index`.
    fn write_output(&mut self, index: usize, volts: f64) -> Result<(), BoardError>;
}

/// The supply input of a reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyInput {
    pub raw: RawSample,
    /// Calibrated, Pa absolute (also when out of range; the reading's `supply_pa` is NaN then).
    pub pa: f64,
    /// Within `daq.pressure_valid_pa` and not at a rail.
    pub in_range: bool,
}

/// A reading of the inputs, calibrated, with the raw samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardReading {
    /// The supply is NaN where there is no supply channel or it reads out of range: the law
    /// then runs on the supply's estimate or the model's, as without the channel.
    pub sensors: SensorReading,
    pub raw: [RawSample; 3],
    /// Per input: within its valid range and not at a rail.
    pub in_range: [bool; 3],
    pub supply: Option<SupplyInput>,
}

impl BoardReading {
    /// Each input's calibrated value with its raw sample: position, p1, p2, and the supply where
    /// there is a channel (its value also when out of range).
    pub fn samples(&self) -> impl Iterator<Item = (f64, RawSample)> + '_ {
        let s = &self.sensors;
        [s.position_m, s.p1_pa, s.p2_pa].into_iter().zip(self.raw).chain(self.supply.map(|supply| (supply.pa, supply.raw)))
    }
}

/// An input's value in its units, and whether it is within its valid range and off the rails.
fn calibrated(c: &Channel, raw: &RawSample) -> (f64, bool) {
    let units = c.to_units(raw.volts);
    (units, c.in_valid_range(units) && !raw.at_rail())
}

/// A backend with the `[daq]` calibration.
pub struct DaqBoard {
    io: Box<dyn AnalogIo>,
    inputs: [Channel; 3],
    supply: Option<Channel>,
    outputs: [Channel; 2],
}

impl std::fmt::Debug for DaqBoard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DaqBoard").field("io", &self.io.describe()).finish()
    }
}

/// The valve command when none is usable, V: both ports closed.
pub use pneuservo_core::model::gas::VALVE_NEUTRAL_V;

impl DaqBoard {
    pub fn new(io: Box<dyn AnalogIo>, setup: &DaqSetup) -> DaqBoard {
        DaqBoard { io, inputs: setup.inputs, supply: setup.supply, outputs: setup.outputs }
    }

    pub fn describe(&self) -> String {
        self.io.describe()
    }

    pub fn inputs(&self) -> &[Channel; 3] {
        &self.inputs
    }

    pub fn supply(&self) -> Option<&Channel> {
        self.supply.as_ref()
    }

    /// Reads position, p1, p2 and the supply where configured, now (velocity NaN: the rig has no
    /// velocity sensor).
    pub fn read(&mut self) -> Result<BoardReading, BoardError> {
        let raw = self.io.read_inputs()?;
        let mut units = [0.0; 3];
        let mut in_range = [false; 3];
        for (i, c) in self.inputs.iter().enumerate() {
            (units[i], in_range[i]) = calibrated(c, &raw[i]);
        }
        let supply = match &self.supply {
            Some(c) => {
                let raw = self.io.read_input(3)?;
                let (pa, in_range) = calibrated(c, &raw);
                Some(SupplyInput { raw, pa, in_range })
            }
            None => None,
        };
        let supply_pa = supply.filter(|s| s.in_range).map_or(f64::NAN, |s| s.pa);
        let sensors = SensorReading { position_m: units[0], p1_pa: units[1], p2_pa: units[2], velocity_m_s: f64::NAN, supply_pa };
        Ok(BoardReading { sensors, raw, in_range, supply })
    }

    /// Sets the valve voltages, V (0-5; a non-finite one is neutral), held until the next write.
    pub fn write(&mut self, u1_v: f64, u2_v: f64) -> Result<(), BoardError> {
        for (i, u) in [u1_v, u2_v].into_iter().enumerate() {
            let valve_v = CommandLimit::VALVE_V.apply(u);
            let c = &self.outputs[i];
            let out_v = c.to_units(valve_v).clamp(c.range_min_v, c.range_max_v);
            self.io.write_output(i, out_v)?;
        }
        Ok(())
    }
}
