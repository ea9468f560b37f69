//! The `[daq]` section: which DAQ backend drives the rig, and the channel map with each
//! channel's input range and linear calibration. [`DaqSetup::new`] validates it once; errors name
//! the key and what is allowed. What a board actually offers (its channels and ranges) is checked
//! when the board is opened, by the DAQ bridge.

use serde::{Deserialize, Serialize};

use crate::config::validate::ParamError;

/// The DAQ backend of the DAQ bridge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DaqBackend {
    /// No board configured: `--plant daq` refuses to start.
    None,
    /// libcomedi, Linux's DAQ framework (Advantech PCI-1710/1711/1713, NI M/X-series, ...).
    Comedi,
    /// Advantech DAQNavi (`libbiodaq.so`, e.g. the USB-4711A).
    Daqnavi,
}

impl DaqBackend {
    pub const ALLOWED: &'static str = "\"none\", \"comedi\" or \"daqnavi\"";

    pub fn name(self) -> &'static str {
        match self {
            DaqBackend::None => "none",
            DaqBackend::Comedi => "comedi",
            DaqBackend::Daqnavi => "daqnavi",
        }
    }

    /// The vendor library loaded when `daq.library` is not set, and the Debian package (or
    /// vendor download) that provides it.
    pub fn default_library(self) -> (&'static str, &'static str) {
        match self {
            DaqBackend::None => ("", ""),
            DaqBackend::Comedi => ("libcomedi.so.0", "Debian/Ubuntu package libcomedi0"),
            DaqBackend::Daqnavi => ("libbiodaq.so", "Advantech's DAQNavi for Linux (the libbiodaq package of its driver download)"),
        }
    }

    /// The device opened when `daq.device` is not set.
    pub fn default_device(self) -> &'static str {
        match self {
            DaqBackend::None => "",
            DaqBackend::Comedi => "/dev/comedi0",
            DaqBackend::Daqnavi => "USB-4711A,BID#0",
        }
    }
}

/// One analog channel: where it is on the board, its range, and its calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelConfig {
    /// comedi: the subdevice (default: the board's first analog input/output subdevice).
    /// daqnavi: not used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub subdevice: Option<u32>,
    /// Channel number on the subdevice (comedi) or the device's channel index (daqnavi).
    pub channel: u32,
    /// Input or output range, V: [min, max]; the board must offer exactly this range.
    pub range_v: [f64; 2],
    /// Inputs: units per volt (m/V, Pa/V). Outputs: output volts per valve volt.
    pub gain: f64,
    /// Inputs: units at 0 V (m, Pa absolute). Outputs: output volts at a 0 V valve command.
    pub offset: f64,
}

/// `[daq]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DaqConfig {
    pub backend: DaqBackend,
    /// Path or soname of the vendor library (default: per backend). A path with a `/` is taken
    /// as is (relative to the current directory), a bare name is searched like any library.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub library: Option<String>,
    /// comedi: the device file; daqnavi: the device description (default: per backend).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub device: Option<String>,
    /// comedi: read the three inputs with one `comedi_do_insnlist` per cycle instead of three
    /// `comedi_data_read` (one system call instead of three on a real board; the supply, where
    /// configured, is a read of its own).
    pub comedi_insnlist: bool,
    /// Position sensor input: volts to m.
    pub position: ChannelConfig,
    /// Chamber 1 pressure input: volts to Pa absolute.
    pub p1: ChannelConfig,
    /// Chamber 2 pressure input: volts to Pa absolute.
    pub p2: ChannelConfig,
    /// Supply pressure input, volts to Pa absolute (optional, `[daq.supply]`): the law's B then
    /// runs on the measured supply instead of `rig.supply_pressure_pa` or its estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub supply: Option<ChannelConfig>,
    /// Valve 1 output: valve volts (0-5) to output volts.
    pub valve1: ChannelConfig,
    /// Valve 2 output: valve volts (0-5) to output volts.
    pub valve2: ChannelConfig,
    /// A reading outside [min, max] of its channel (in m / Pa) counts as out of range.
    pub position_valid_m: [f64; 2],
    pub pressure_valid_pa: [f64; 2],
}

fn input(channel: u32, gain: f64, offset: f64) -> ChannelConfig {
    ChannelConfig { subdevice: None, channel, range_v: [-10.0, 10.0], gain, offset }
}

fn output(channel: u32) -> ChannelConfig {
    ChannelConfig { subdevice: None, channel, range_v: [0.0, 5.0], gain: 1.0, offset: 0.0 }
}

impl Default for DaqConfig {
    /// A PCI-1711 / USB-4711A wiring: position 0-10 V over 0-0.3 m on AI0, pressures 0-10 V
    /// over 0-10 bar gauge on AI1/AI2, valves on AO0/AO1 at 0-5 V.
    fn default() -> Self {
        DaqConfig {
            backend: DaqBackend::None,
            library: None,
            device: None,
            comedi_insnlist: false,
            position: input(0, 0.03, 0.0),
            p1: input(1, 1.0e5, 1.0e5),
            p2: input(2, 1.0e5, 1.0e5),
            supply: None,
            valve1: output(0),
            valve2: output(1),
            position_valid_m: [-0.005, 0.305],
            pressure_valid_pa: [0.5e5, 11.0e5],
        }
    }
}

/// Which of the channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelRole {
    Position,
    P1,
    P2,
    /// The optional fourth input.
    Supply,
    Valve1,
    Valve2,
}

impl ChannelRole {
    /// The config key of the channel, e.g. `daq.p1`.
    pub fn key(self) -> &'static str {
        match self {
            ChannelRole::Position => "daq.position",
            ChannelRole::P1 => "daq.p1",
            ChannelRole::P2 => "daq.p2",
            ChannelRole::Supply => "daq.supply",
            ChannelRole::Valve1 => "daq.valve1",
            ChannelRole::Valve2 => "daq.valve2",
        }
    }

    /// An analog input (the valves are the outputs).
    pub fn is_input(self) -> bool {
        !matches!(self, ChannelRole::Valve1 | ChannelRole::Valve2)
    }

    pub fn unit(self) -> &'static str {
        match self {
            ChannelRole::Position => "m",
            ChannelRole::P1 | ChannelRole::P2 | ChannelRole::Supply => "Pa",
            ChannelRole::Valve1 | ChannelRole::Valve2 => "V",
        }
    }
}

/// A validated channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Channel {
    pub role: ChannelRole,
    pub subdevice: Option<u32>,
    pub channel: u32,
    pub range_min_v: f64,
    pub range_max_v: f64,
    pub gain: f64,
    pub offset: f64,
    /// Engineering values outside [valid_min, valid_max] are out of range (inputs only).
    pub valid_min: f64,
    pub valid_max: f64,
}

impl Channel {
    /// Input volts to units (m, Pa absolute); output: valve volts to output volts.
    pub fn to_units(&self, volts: f64) -> f64 {
        self.gain * volts + self.offset
    }

    /// Units to volts (the inverse of [`Channel::to_units`]).
    pub fn to_volts(&self, units: f64) -> f64 {
        (units - self.offset) / self.gain
    }

    pub fn in_valid_range(&self, units: f64) -> bool {
        units.is_finite() && units >= self.valid_min && units <= self.valid_max
    }
}

/// `[daq]` validated.
#[derive(Debug, Clone, PartialEq)]
pub struct DaqSetup {
    pub backend: DaqBackend,
    pub library: String,
    pub device: String,
    pub comedi_insnlist: bool,
    pub inputs: [Channel; 3],
    /// The supply pressure input, if the rig has one.
    pub supply: Option<Channel>,
    pub outputs: [Channel; 2],
}

fn finite_pair(key: &str, v: [f64; 2]) -> Result<[f64; 2], ParamError> {
    if v.iter().all(|x| x.is_finite()) && v[0] < v[1] {
        Ok(v)
    } else {
        Err(ParamError::new(key, format!("[{}, {}]", v[0], v[1]), "must be [min, max] with finite min < max"))
    }
}

fn channel(role: ChannelRole, c: &ChannelConfig, valid: [f64; 2]) -> Result<Channel, ParamError> {
    let key = |k: &str| format!("{}.{k}", role.key());
    let range = finite_pair(&key("range_v"), c.range_v)?;
    if !(c.gain.is_finite() && c.gain != 0.0) {
        return Err(ParamError::new(&key("gain"), c.gain, "must be a finite number other than 0"));
    }
    if !c.offset.is_finite() {
        return Err(ParamError::new(&key("offset"), c.offset, "must be a finite number"));
    }
    Ok(Channel {
        role,
        subdevice: c.subdevice,
        channel: c.channel,
        range_min_v: range[0],
        range_max_v: range[1],
        gain: c.gain,
        offset: c.offset,
        valid_min: valid[0],
        valid_max: valid[1],
    })
}

/// Refuses two channels of one kind (inputs, or outputs) on the same board channel: both valves
/// on one output, or a pressure read from the position input, passes every other check and
/// only shows when the piston moves. A `subdevice` left out is the backend's first one of that
/// kind, so it equals only another left-out one.
fn distinct_channels(channels: &[Channel]) -> Result<(), ParamError> {
    for (i, a) in channels.iter().enumerate() {
        for b in &channels[..i] {
            if a.subdevice == b.subdevice && a.channel == b.channel {
                let kind = if a.role.is_input() { "analog input" } else { "analog output" };
                let subdevice = a.subdevice.map(|s| format!(" on subdevice {s}")).unwrap_or_default();
                return Err(ParamError::new(
                    &format!("{}.channel", a.role.key()),
                    a.channel,
                    format!(
                        "{kind} channel {}{subdevice} is already {}.channel: each of {} needs a channel of its own",
                        a.channel,
                        b.role.key(),
                        channels.iter().map(|c| c.role.key()).collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl DaqSetup {
    pub fn new(d: &DaqConfig) -> Result<DaqSetup, ParamError> {
        let position_valid = finite_pair("daq.position_valid_m", d.position_valid_m)?;
        let pressure_valid = finite_pair("daq.pressure_valid_pa", d.pressure_valid_pa)?;
        let inputs = [
            channel(ChannelRole::Position, &d.position, position_valid)?,
            channel(ChannelRole::P1, &d.p1, pressure_valid)?,
            channel(ChannelRole::P2, &d.p2, pressure_valid)?,
        ];
        let supply = d.supply.as_ref().map(|c| channel(ChannelRole::Supply, c, pressure_valid)).transpose()?;
        let no_limit = [f64::NEG_INFINITY, f64::INFINITY];
        let outputs = [channel(ChannelRole::Valve1, &d.valve1, no_limit)?, channel(ChannelRole::Valve2, &d.valve2, no_limit)?];
        let pick = |v: &Option<String>, default: &str, key: &str| -> Result<String, ParamError> {
            match v {
                Some(s) if s.trim().is_empty() => Err(ParamError::new(key, "\"\"", "must not be empty (leave it out for the backend's default)")),
                Some(s) => Ok(s.clone()),
                None => Ok(default.to_string()),
            }
        };
        distinct_channels(&inputs.iter().chain(&supply).copied().collect::<Vec<_>>())?;
        distinct_channels(&outputs)?;
        let (library, _) = d.backend.default_library();
        Ok(DaqSetup {
            backend: d.backend,
            library: pick(&d.library, library, "daq.library")?,
            device: pick(&d.device, d.backend.default_device(), "daq.device")?,
            comedi_insnlist: d.comedi_insnlist,
            inputs,
            supply,
            outputs,
        })
    }

    /// The channels, inputs first (the supply after the chambers).
    pub fn channels(&self) -> impl Iterator<Item = &Channel> {
        self.inputs.iter().chain(&self.supply).chain(self.outputs.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_convert_both_ways() {
        let s = DaqSetup::new(&DaqConfig::default()).expect("valid");
        assert_eq!(s.backend, DaqBackend::None);
        let p = s.inputs[0];
        assert!((p.to_units(10.0) - 0.3).abs() < 1e-12);
        assert!((p.to_volts(0.15) - 5.0).abs() < 1e-12);
        let p1 = s.inputs[1];
        assert_eq!(p1.to_units(0.0), 1.0e5);
        assert!(p1.in_valid_range(2.0e5) && !p1.in_valid_range(0.0) && !p1.in_valid_range(f64::NAN));
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut c = DaqConfig::default();
        c.p2.gain = 0.0;
        assert_eq!(DaqSetup::new(&c).expect_err("gain 0").key, "daq.p2.gain");
        let mut c = DaqConfig::default();
        c.valve1.range_v = [5.0, 0.0];
        assert_eq!(DaqSetup::new(&c).expect_err("range").key, "daq.valve1.range_v");
        let mut c = DaqConfig::default();
        c.device = Some(" ".into());
        assert_eq!(DaqSetup::new(&c).expect_err("device").key, "daq.device");
    }

    #[test]
    fn a_supply_channel_is_optional_checked_like_the_others_and_needs_its_own_input() {
        assert_eq!(DaqSetup::new(&DaqConfig::default()).expect("defaults").supply, None);
        let mut c = DaqConfig::default();
        c.supply = Some(input(3, 1.0e5, 1.0e5));
        let s = DaqSetup::new(&c).expect("a supply on AI3");
        let supply = s.supply.expect("supply");
        assert_eq!((supply.role, supply.channel, supply.to_units(6.0)), (ChannelRole::Supply, 3, 7.0e5));
        assert_eq!(s.channels().count(), 6);
        c.supply = Some(input(2, 1.0e5, 1.0e5));
        let e = DaqSetup::new(&c).expect_err("the supply on p2's input");
        assert_eq!(e.key, "daq.supply.channel");
        assert!(e.allowed.contains("daq.p2.channel"), "{e}");
        c.supply = Some(input(3, f64::NAN, 1.0e5));
        assert_eq!(DaqSetup::new(&c).expect_err("gain NaN").key, "daq.supply.gain");
        let parsed: DaqConfig = toml::from_str("[supply]\nchannel = 3\nrange_v = [-10.0, 10.0]\ngain = 1e5\noffset = 1e5\n").expect("a [daq.supply] table");
        assert_eq!(parsed.supply, Some(input(3, 1.0e5, 1.0e5)));
    }

    #[test]
    fn two_channels_of_one_kind_on_one_board_channel_are_refused_naming_both() {
        let mut c = DaqConfig::default();
        c.valve2.channel = 0;
        let e = DaqSetup::new(&c).expect_err("both valves on AO0");
        assert_eq!((e.key.as_str(), e.value.as_str()), ("daq.valve2.channel", "0"));
        assert!(e.allowed.contains("daq.valve1.channel") && e.allowed.contains("analog output channel 0"), "{e}");
        let mut c = DaqConfig::default();
        c.p1.channel = 0;
        let e = DaqSetup::new(&c).expect_err("p1 on the position input");
        assert_eq!(e.key, "daq.p1.channel");
        assert!(e.allowed.contains("daq.position.channel") && e.allowed.contains("analog input channel 0"), "{e}");
        // The same number on another subdevice, or an input and an output of one number, is fine.
        let mut c = DaqConfig::default();
        c.p1.channel = 0;
        c.p1.subdevice = Some(2);
        DaqSetup::new(&c).expect("another subdevice");
        let mut c = DaqConfig::default();
        c.valve1.channel = 2;
        c.valve2.channel = 0;
        DaqSetup::new(&c).expect("AO2 and AO0 next to AI0..AI2");
    }

    #[test]
    fn per_backend_defaults() {
        let c = DaqConfig { backend: DaqBackend::Comedi, ..DaqConfig::default() };
        let s = DaqSetup::new(&c).expect("valid");
        assert_eq!((s.library.as_str(), s.device.as_str()), ("libcomedi.so.0", "/dev/comedi0"));
    }
}
