//! The model flags (`sim`, `up`, `design`, `experiment`): each overrides the config file, and
//! `--set` overrides both.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

/// The model flags shared by `sim` and `up`; each overrides the config file, and `--set`
/// overrides both.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Controller: plain MSS or MSS with the LuGre friction compensator [config: controller.kind, default lugre].
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Reference: step:X[,RAMP_S[,FROM]] | steps:X1,X2,...[@DWELL_S] | sine:X0,A,F | trapezoid:X0,X1,V[,DWELL_S] | friction:X0,X1,PASSES@V1,V2,... (metres, seconds, hertz, m/s).
    #[arg(long, default_value = "step:0.25")]
    pub trajectory: String,
    /// Run length, s [default: steps 3 s, sines three periods and at least 6 s].
    #[arg(long, allow_hyphen_values = true)]
    pub duration: Option<f64>,
    #[command(flatten)]
    pub setup: SetupArgs,
}

/// The model flags other than the controller and the reference.
#[derive(Debug, Clone, Args)]
pub struct SetupArgs {
    /// Gain profile [config: controller.profile, default auto].
    #[arg(long, value_enum)]
    pub profile: Option<ProfileArg>,
    /// Sensor realism [config: sensors.profile, default paper].
    #[arg(long, value_enum)]
    pub sensors: Option<SensorsArg>,
    /// State estimator [default: measured where a velocity is measured, else kalman (auto profile) or differentiator].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorArg>,
    /// Control period, µs [config: timing.period_us, default 1160].
    #[arg(long)]
    pub period_us: Option<u32>,
    /// Configuration file (TOML); see `pneuservo config default`. Repeatable: each file is
    /// layered over the ones before (later wins), e.g. the rig's file, then an identified
    /// `friction.toml`, then a tuned fragment; a file may hold only part of a section.
    #[arg(long)]
    pub config: Vec<PathBuf>,
    /// Set any config key, KEY=VALUE, e.g. truth.rig.mass_kg=1.0 or sensors.valve_time_constant_s=0.005
    /// (repeatable, later wins; a bare word is a string). Applied after the config file and the
    /// flags above, so it is the most specific; checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    Mss,
    Lugre,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProfileArg {
    /// Rates from the loop's delays, stable with margin over the stroke (the default).
    Auto,
    Tuned,
    Paper,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SensorsArg {
    Paper,
    Rig,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    Measured,
    Differentiator,
    /// Kalman filter on [x, v, d] driven by the measured force (ours).
    Kalman,
}
