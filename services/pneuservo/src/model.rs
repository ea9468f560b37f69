//! Turning the model flags and the config file into validated parameters.

use std::path::Path;

use anyhow::{bail, Context, Result};
use pneuservo_core::config::{Config, ControllerKind, EstimatorChoice, GainProfile, SensorProfile};
use pneuservo_core::params::Params;
use pneuservo_core::trajectory::Trajectory;

use crate::cli::{ControllerArg, EstimatorArg, ModelArgs, ProfileArg, SensorsArg, SetupArgs};

/// Everything a run needs, resolved and checked.
#[derive(Debug, Clone)]
pub struct Model {
    pub config: Config,
    pub params: Params,
    pub trajectory: Trajectory,
    pub duration_s: f64,
}

/// Reads a config file; errors name the file and the offending key.
pub fn load_config(path: &Path) -> Result<Config> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read config file {}", path.display()))?;
    Config::from_toml_str(&text).with_context(|| format!("invalid config file {}", path.display()))
}

/// The config file, or the defaults without one.
pub fn load_or_default(path: Option<&Path>) -> Result<Config> {
    match path {
        Some(path) => load_config(path),
        None => Ok(Config::default()),
    }
}

/// The config file (or the defaults) with `--set KEY=VALUE` overrides on top, not yet validated.
pub fn load_with_overrides(path: Option<&Path>, set: &[String]) -> Result<Config> {
    apply_overrides(&load_or_default(path)?, set)
}

/// `--set KEY=VALUE` on top of a config; errors name the argument and what is allowed.
pub fn apply_overrides(config: &Config, set: &[String]) -> Result<Config> {
    Ok(config.with_overrides(set)?)
}

/// Applies the flags on top of the config file (or the defaults), then `--set` on top of both.
pub fn resolve(args: &ModelArgs) -> Result<Model> {
    let config = resolve_config(&args.setup, args.controller)?;
    let params = Params::new(&config)?;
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
/// `--set` on top of all, not yet validated.
pub fn resolve_config(args: &SetupArgs, controller: Option<ControllerArg>) -> Result<Config> {
    let mut config = load_or_default(args.config.as_deref())?;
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
    // `--set` is the most specific: after the file and the dedicated flags.
    apply_overrides(&config, &args.set)
}
