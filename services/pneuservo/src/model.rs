//! Turning the model flags and the config file into validated parameters.

use std::path::Path;

use anyhow::{bail, Result};
use pneuservo_core::config::{Config, ControllerKind, EstimatorChoice, GainProfile, SensorProfile};
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use pneuservo_runtime::config_file::{self, LoadedConfig};

use crate::cli::{ControllerArg, EstimatorArg, ModelArgs, ProfileArg, SensorsArg, SetupArgs};

/// Everything a run needs, resolved and checked.
#[derive(Debug, Clone)]
pub struct Model {
    pub config: Config,
    pub params: Params,
    pub trajectory: Trajectory,
    pub duration_s: f64,
}

/// Prints a warning on stderr for each valid but implausible value (a slip of unit, swapped areas).
pub fn warn_implausible(config: &Config) -> usize {
    let found = pneuservo_core::config::params::implausible(config);
    for i in &found {
        eprintln!("pneuservo: warning: {i}");
    }
    found.len()
}

impl Model {
    /// A resolved config with a step to mid-stroke and its default length, for the commands
    /// that check a config without a run (`config check`).
    pub fn of_config(config: Config, params: Params) -> Result<Model> {
        let trajectory = Trajectory::parse(&format!("step:{}", params.rig.stroke_m / 2.0))?;
        let duration_s = trajectory.default_duration_s();
        Ok(Model { config, params, trajectory, duration_s })
    }
}

/// The config file (or the defaults) with `--set KEY=VALUE` overrides on top, validated, through
/// the one resolver; errors name the file (or the argument), the key and the value.
pub fn load(path: Option<&Path>, set: &[String]) -> Result<LoadedConfig> {
    Ok(config_file::load(path, set)?)
}

/// Applies the flags on top of the config file (or the defaults), then `--set` on top of both.
pub fn resolve(args: &ModelArgs) -> Result<Model> {
    let LoadedConfig { config, params, .. } = resolve_config(&args.setup, args.controller)?;
    let trajectory = Trajectory::parse(&args.trajectory)?;
    trajectory.check_stroke(params.rig.stroke_m)?;
    let duration_s = match args.duration {
        Some(d) if !(d.is_finite() && d > 0.0 && d <= 86_400.0) => {
            bail!("invalid --duration {d}: must be > 0 and <= 86400 s")
        }
        Some(d) => d,
        None => trajectory.default_duration_s(),
    };
    Ok(Model { config, params, trajectory, duration_s })
}

/// The config file (or the defaults), the dedicated flags and the controller on top, then
/// `--set` on top of all (the most specific), validated.
pub fn resolve_config(args: &SetupArgs, controller: Option<ControllerArg>) -> Result<LoadedConfig> {
    Ok(config_file::load_layers(&args.config, |config| apply_flags(args, controller, config), &args.set)?)
}

/// The dedicated flags (`--controller`, `--profile`, `--sensors`, `--estimator`, `--period-us`).
fn apply_flags(args: &SetupArgs, controller: Option<ControllerArg>, config: &mut Config) {
    if let Some(c) = controller {
        config.controller.kind = match c {
            ControllerArg::Mss => ControllerKind::Mss,
            ControllerArg::Lugre => ControllerKind::Lugre,
        };
    }
    if let Some(p) = args.profile {
        config.controller.profile = match p {
            ProfileArg::Auto => GainProfile::Auto,
            ProfileArg::Tuned => GainProfile::Tuned,
            ProfileArg::Paper => GainProfile::Paper,
        };
    }
    if let Some(s) = args.sensors {
        config.sensors.profile = match s {
            SensorsArg::Paper => SensorProfile::Paper,
            SensorsArg::Rig => SensorProfile::Rig,
        };
    }
    if let Some(e) = args.estimator {
        config.estimator.kind = match e {
            EstimatorArg::Measured => EstimatorChoice::Measured,
            EstimatorArg::Differentiator => EstimatorChoice::Differentiator,
            EstimatorArg::Kalman => EstimatorChoice::Kalman,
        };
    }
    if let Some(us) = args.period_us {
        config.timing.period_us = us;
    }
}
