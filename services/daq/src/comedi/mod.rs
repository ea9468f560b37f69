//! The `comedi` backend: libcomedi (`libcomedi.so.0`, Debian package `libcomedi0`), one
//! `comedi_data_read` per input and one `comedi_data_write` per output each cycle.

mod ffi;

use pneuservo_core::config::daq::{Channel, DaqBackend, DaqSetup};

use crate::board::{code_of, AnalogIo, BoardError, RawSample};

const BACKEND: &str = "comedi";

/// A channel resolved on the board: subdevice, range index, its volts and maxdata.
#[derive(Debug, Clone, Copy)]
struct Resolved {
    key: &'static str,
    subdevice: u32,
    channel: u32,
    range: u32,
    min_v: f64,
    max_v: f64,
    maxdata: u32,
}

impl Resolved {
    /// The volts of a code (comedi_to_phys for a linear range).
    fn volts(&self, code: u32) -> f64 {
        self.min_v + f64::from(code.min(self.maxdata)) / f64::from(self.maxdata) * (self.max_v - self.min_v)
    }
}

#[derive(Debug)]
pub struct ComediIo {
    device: ffi::Device,
    name: String,
    library: String,
    inputs: [Resolved; 3],
    /// Input 3, `[daq.supply]`: read on its own, after the list of the three.
    supply: Option<Resolved>,
    outputs: [Resolved; 2],
    insnlist: bool,
}

fn channel_error(key: String, value: Option<String>, text: impl Into<String>) -> BoardError {
    BoardError::Channel { key, value, text: text.into() }
}

/// Finds the channel's subdevice, checks its channel number and finds the range index whose
/// limits are `range_v`; errors name the key and what the board offers.
fn resolve(dev: &ffi::Device, c: &Channel, kind: std::ffi::c_int) -> Result<Resolved, BoardError> {
    let key = c.role.key();
    let what = if kind == ffi::SUBD_AI { "analog input" } else { "analog output" };
    let subdevice = match c.subdevice {
        Some(s) => s,
        None => dev
            .find_subdevice_by_type(kind, 0)
            .map_err(|e| channel_error(format!("{key}.subdevice"), None, format!("the board has no {what} subdevice ({e})")))?,
    };
    let given_subdevice = c.subdevice.map(|s| s.to_string());
    let n = dev.n_channels(subdevice).map_err(|e| channel_error(format!("{key}.subdevice"), given_subdevice.clone(), format!("subdevice {subdevice}: {e}")))?;
    if c.channel >= n {
        return Err(channel_error(
            format!("{key}.channel"),
            Some(c.channel.to_string()),
            format!("not on the board: its {what} subdevice {subdevice} has channels 0 to {} (allowed: 0 to {})", n.saturating_sub(1), n.saturating_sub(1)),
        ));
    }
    let n_ranges = dev
        .n_ranges(subdevice, c.channel)
        .map_err(|e| channel_error(format!("{key}.subdevice"), given_subdevice.clone(), format!("subdevice {subdevice} is not {what}: {e}")))?;
    let mut offered = Vec::new();
    for i in 0..n_ranges {
        let r = dev.range(subdevice, c.channel, i).map_err(|e| channel_error(format!("{key}.range_v"), None, e))?;
        if r.unit == ffi::UNIT_VOLT && (r.min - c.range_min_v).abs() < 1e-6 && (r.max - c.range_max_v).abs() < 1e-6 {
            let maxdata = dev.maxdata(subdevice, c.channel).map_err(|e| channel_error(format!("{key}.channel"), Some(c.channel.to_string()), e))?;
            return Ok(Resolved { key, subdevice, channel: c.channel, range: i, min_v: r.min, max_v: r.max, maxdata });
        }
        if r.unit == ffi::UNIT_VOLT {
            offered.push(format!("[{}, {}]", r.min, r.max));
        }
    }
    Err(channel_error(
        format!("{key}.range_v"),
        Some(format!("[{}, {}] V", c.range_min_v, c.range_max_v)),
        format!("not offered: subdevice {subdevice} channel {} offers {} (allowed: one of those)", c.channel, offered.join(", ")),
    ))
}

impl ComediIo {
    pub fn open(setup: &DaqSetup) -> Result<ComediIo, BoardError> {
        let library = setup.library.clone();
        let lib = ffi::Comedi::load(&library).map_err(|e| BoardError::from_load(DaqBackend::Comedi, &library, e))?;
        let device = lib.open(&setup.device).map_err(|(_, text)| BoardError::Device { backend: BACKEND, device: setup.device.clone(), text })?;
        let [p, p1, p2] = &setup.inputs;
        let inputs = [resolve(&device, p, ffi::SUBD_AI)?, resolve(&device, p1, ffi::SUBD_AI)?, resolve(&device, p2, ffi::SUBD_AI)?];
        let supply = setup.supply.as_ref().map(|s| resolve(&device, s, ffi::SUBD_AI)).transpose()?;
        let [v1, v2] = &setup.outputs;
        let outputs = [resolve(&device, v1, ffi::SUBD_AO)?, resolve(&device, v2, ffi::SUBD_AO)?];
        Ok(ComediIo { device, name: setup.device.clone(), library, inputs, supply, outputs, insnlist: setup.comedi_insnlist })
    }

    fn io_error(&self, op: String, text: String) -> BoardError {
        BoardError::Io { backend: BACKEND, device: self.name.clone(), op, text }
    }
}

impl AnalogIo for ComediIo {
    fn describe(&self) -> String {
        format!("comedi {} via {}", self.name, self.library)
    }

    fn read_input(&mut self, index: usize) -> Result<RawSample, BoardError> {
        let r = crate::board::input_of(&self.inputs, self.supply, index)?;
        let code = self.device.data_read(r.subdevice, r.channel, r.range).map_err(|t| self.io_error(format!("comedi_data_read of {}", r.key), t))?;
        Ok(RawSample { volts: r.volts(code), code, maxdata: r.maxdata })
    }

    fn read_inputs(&mut self) -> Result<[RawSample; 3], BoardError> {
        if !self.insnlist {
            return Ok([self.read_input(0)?, self.read_input(1)?, self.read_input(2)?]);
        }
        let codes = self.device.read_list(self.inputs.map(|r| (r.subdevice, r.channel, r.range))).map_err(|t| self.io_error("comedi_do_insnlist of the inputs".into(), t))?;
        Ok(std::array::from_fn(|i| {
            let r = self.inputs[i];
            RawSample { volts: r.volts(codes[i]), code: codes[i], maxdata: r.maxdata }
        }))
    }

    fn write_output(&mut self, index: usize, volts: f64) -> Result<(), BoardError> {
        let r = self.outputs[index.min(1)];
        let code = code_of(volts, r.min_v, r.max_v, r.maxdata);
        self.device.data_write(r.subdevice, r.channel, r.range, code).map_err(|t| self.io_error(format!("comedi_data_write of {}", r.key), t))
    }
}
