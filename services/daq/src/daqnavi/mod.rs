//! The `daqnavi` backend: Advantech DAQNavi for Linux (`libbiodaq.so`), an instant AI and an
//! instant AO control on the device named by its description (e.g. `USB-4711A,BID#0`, the
//! paper's card), one scaled read per input and one scaled write per output each cycle.

mod ffi;

use std::rc::Rc;

use pneuservo_core::config::daq::{Channel, DaqBackend, DaqSetup};

use crate::board::{code_of, AnalogIo, BoardError, RawSample};

const BACKEND: &str = "daqnavi";

/// DAQNavi's `ValueRange` values of the voltage ranges, with their limits in V.
const VALUE_RANGES: [(i32, f64, f64); 13] = [
    (0, -15.0, 15.0),
    (1, -10.0, 10.0),
    (2, -5.0, 5.0),
    (3, -2.5, 2.5),
    (4, -1.25, 1.25),
    (5, -1.0, 1.0),
    (6, 0.0, 15.0),
    (7, 0.0, 10.0),
    (8, 0.0, 5.0),
    (9, 0.0, 2.5),
    (10, 0.0, 1.25),
    (11, 0.0, 1.0),
    (12, -0.625, 0.625),
];

/// A channel resolved on the device.
#[derive(Debug, Clone, Copy)]
struct Resolved {
    key: &'static str,
    channel: i32,
    min_v: f64,
    max_v: f64,
}

#[derive(Debug)]
pub struct DaqNaviIo {
    ai: ffi::Ctrl,
    ao: ffi::Ctrl,
    device: String,
    library: String,
    ai_maxdata: u32,
    inputs: [Resolved; 3],
    /// Input 3, `[daq.supply]`.
    supply: Option<Resolved>,
    outputs: [Resolved; 2],
}

fn resolve(ctrl: &ffi::Ctrl, c: &Channel) -> Result<Resolved, BoardError> {
    let key = c.role.key();
    let err = |k: &str, value: String, text: String| BoardError::Channel { key: format!("{key}.{k}"), value: Some(value), text };
    let n = ctrl.channel_count();
    if c.channel as i64 >= i64::from(n) {
        return Err(err("channel", c.channel.to_string(), format!("not on the device: it has channels 0 to {} (allowed: 0 to {})", n - 1, n - 1)));
    }
    let Some(&(value_range, min_v, max_v)) = VALUE_RANGES.iter().find(|(_, lo, hi)| (lo - c.range_min_v).abs() < 1e-6 && (hi - c.range_max_v).abs() < 1e-6) else {
        let known: Vec<String> = VALUE_RANGES.iter().map(|(_, lo, hi)| format!("[{lo}, {hi}]")).collect();
        return Err(err("range_v", format!("[{}, {}] V", c.range_min_v, c.range_max_v), format!("no DAQNavi voltage range (allowed: {})", known.join(", "))));
    };
    ctrl.set_value_range(c.channel as i32, value_range).map_err(|e| err("range_v", format!("[{min_v}, {max_v}] V"), format!("the device refuses it: {e}")))?;
    Ok(Resolved { key, channel: c.channel as i32, min_v, max_v })
}

impl DaqNaviIo {
    pub fn open(setup: &DaqSetup) -> Result<DaqNaviIo, BoardError> {
        let library = setup.library.clone();
        let lib = Rc::new(ffi::DaqNavi::load(&library).map_err(|e| BoardError::from_load(DaqBackend::Daqnavi, &library, e))?);
        let device_error = |text: String| BoardError::Device { backend: BACKEND, device: setup.device.clone(), text };
        let ai = lib.create(true).ok_or_else(|| device_error("cannot create an instant AI control".into()))?;
        ai.select_device(&setup.device).map_err(device_error)?;
        let ao = lib.create(false).ok_or_else(|| device_error("cannot create an instant AO control".into()))?;
        ao.select_device(&setup.device).map_err(device_error)?;
        let [p, p1, p2] = &setup.inputs;
        let inputs = [resolve(&ai, p)?, resolve(&ai, p1)?, resolve(&ai, p2)?];
        let supply = setup.supply.as_ref().map(|s| resolve(&ai, s)).transpose()?;
        let [v1, v2] = &setup.outputs;
        let outputs = [resolve(&ao, v1)?, resolve(&ao, v2)?];
        let bits = ai.resolution_bits().clamp(1, 24) as u32;
        Ok(DaqNaviIo { ai, ao, device: setup.device.clone(), library, ai_maxdata: (1u32 << bits) - 1, inputs, supply, outputs })
    }

    fn io_error(&self, op: String, text: String) -> BoardError {
        BoardError::Io { backend: BACKEND, device: self.device.clone(), op, text }
    }
}

impl AnalogIo for DaqNaviIo {
    fn describe(&self) -> String {
        format!("daqnavi {} via {}", self.device, self.library)
    }

    fn read_input(&mut self, index: usize) -> Result<RawSample, BoardError> {
        let r = crate::board::input_of(&self.inputs, self.supply, index)?;
        let volts = self.ai.read_scaled(r.channel).map_err(|t| self.io_error(format!("InstantAiCtrl_ReadAny of {}", r.key), t))?;
        // DAQNavi scales itself; the code is the one the converter had for this voltage.
        let code = code_of(volts, r.min_v, r.max_v, self.ai_maxdata);
        Ok(RawSample { volts, code, maxdata: self.ai_maxdata })
    }

    fn write_output(&mut self, index: usize, volts: f64) -> Result<(), BoardError> {
        let r = self.outputs[index.min(1)];
        self.ao.write_scaled(r.channel, volts.clamp(r.min_v, r.max_v)).map_err(|t| self.io_error(format!("InstantAoCtrl_WriteAny of {}", r.key), t))
    }
}
