//! The simulated board's own config: which plant it simulates and which fault it injects.
//!
//! A simulated board is loaded into the DAQ bridge like the vendor library, so it cannot take
//! arguments: it reads the TOML file named by the environment variable [`CONFIG_ENV`] when it is
//! opened (no variable: the defaults below).
//!
//! ```toml
//! config = "deploy/examples/sim-comedi.toml"  # the pneuservo config whose plant it simulates
//!                                             # ([rig], [friction], [truth], [sensors], [plant], [timing]);
//!                                             # default: the built-in defaults with sensors.profile = "rig"
//! device = "/dev/comedi0"                     # the device it answers to (default per board)
//! power_on_v = [2.5, 2.5]                     # the analog outputs before the first write, V
//!                                             # (a real board: 0 V, or what it last held)
//! io_log = "/tmp/board.log"                   # appends one line per call: `t_ns open|read|write
//!                                             # channel volts AO0 AO1` (t from the open; the
//!                                             # outputs as written after the call); default none
//! [fault]
//! kind = "none"        # "none", "stuck" (an input reads a constant), "read_error" (reads fail,
//!                      # writes work), "vanish" (the board is gone: every call fails)
//! after_s = 1.0        # seconds after the board is opened
//! channel = 0          # stuck: the analog input channel
//! stuck_v = 10.0       # stuck: the voltage it reads
//! ```

use std::path::PathBuf;

use pneuservo_core::config::{Config, SensorProfile};
use pneuservo_core::config::params::Params;
use pneuservo_core::config::resolve::{self, ConfigOrigin};
use serde::Deserialize;

/// The environment variable naming the simulated board's config file.
pub const CONFIG_ENV: &str = "PNEUSERVO_SIM_BOARD";

/// The injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    #[default]
    None,
    /// An analog input reads `stuck_v` from `after_s` on (a stuck or disconnected sensor).
    Stuck,
    /// Reads fail from `after_s` on; the outputs still answer.
    ReadError,
    /// The board disappears at `after_s` (USB unplugged): every call fails.
    Vanish,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    pub kind: FaultKind,
    pub after_s: f64,
    pub channel: u32,
    pub stuck_v: f64,
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig { kind: FaultKind::None, after_s: 1.0, channel: 0, stuck_v: 10.0 }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SimBoardConfig {
    pub config: Option<PathBuf>,
    pub device: Option<String>,
    pub power_on_v: Option<[f64; 2]>,
    pub io_log: Option<PathBuf>,
    pub fault: FaultConfig,
}

/// What the simulated board needs, loaded and validated.
#[derive(Debug, Clone)]
pub struct SimBoardSetup {
    pub params: Params,
    pub device: Option<String>,
    /// The analog outputs before the first write, V.
    pub power_on_v: [f64; 2],
    /// Where every board call is logged (none: nowhere).
    pub io_log: Option<PathBuf>,
    pub fault: FaultConfig,
}

/// A config that cannot be read: the text says which file and why.
#[derive(Debug, Clone, thiserror::Error)]
#[error("simulated board ({CONFIG_ENV}): {0}")]
pub struct SimConfigError(pub String);

/// The simulated plant's parameters, through core's one config resolver (this library cannot
/// reach `pneuservo_runtime`, which needs the IPC layer, so it reads the file itself).
fn plant_params(path: Option<&PathBuf>) -> Result<Params, SimConfigError> {
    let text = match path {
        Some(p) => Some(std::fs::read_to_string(p).map_err(|e| SimConfigError(format!("cannot read {}: {e}", p.display())))?),
        None => None,
    };
    let name = path.map(|p| p.display().to_string()).unwrap_or_default();
    let (origin, flags): (ConfigOrigin<'_>, fn(&mut Config)) = match &text {
        Some(text) => (ConfigOrigin::File { name: &name, text }, |_| {}),
        // A simulated board is a rig: its sensors are the rig's unless a file says otherwise.
        None => (ConfigOrigin::Defaults, |c| c.sensors.profile = SensorProfile::Rig),
    };
    Ok(resolve::resolve(origin, flags, &[]).map_err(|e| SimConfigError(e.to_string()))?.params)
}

impl SimBoardSetup {
    /// Reads the config named by [`CONFIG_ENV`] (none: the defaults).
    pub fn from_env() -> Result<SimBoardSetup, SimConfigError> {
        let board = match std::env::var_os(CONFIG_ENV) {
            Some(path) if !path.is_empty() => {
                let path = PathBuf::from(path);
                let text = std::fs::read_to_string(&path).map_err(|e| SimConfigError(format!("cannot read {}: {e}", path.display())))?;
                toml::from_str::<SimBoardConfig>(&text).map_err(|e| SimConfigError(format!("{}: {e}", path.display())))?
            }
            _ => SimBoardConfig::default(),
        };
        let power_on_v = board.power_on_v.unwrap_or([pneuservo_core::model::gas::VALVE_NEUTRAL_V; 2]);
        Ok(SimBoardSetup { params: plant_params(board.config.as_ref())?, device: board.device, power_on_v, io_log: board.io_log, fault: board.fault })
    }
}
