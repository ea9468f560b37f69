//! The command line of `pneuservo` (DESIGN §7).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Debug, Parser)]
#[command(name = "pneuservo", version, about = "Position control of a pneumatic cylinder: MSS with a LuGre friction compensator")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the whole loop in one process (offline simulation) and print its metrics.
    Sim(SimArgs),
    /// Start the process set (plant simulator or DAQ bridge, estimator, observer, controller,
    /// logger) over iceoryx2, run it, and print the metrics, loop latency and log counts.
    Up(UpArgs),
    /// Change the reference of a running set (`pneuservo up` in the same domain).
    Trajectory(TrajectoryArgs),
    /// Print the designed gains, the worst per-sample loop gain and the stability of the
    /// linearised sampled loop over the stroke: whether a design will limit-cycle, before a run.
    Design(DesignArgs),
    /// Search the auto design's shape (rate ratios, observer integral ratio, gain margin) on the
    /// simulator over a scenario set and a family of plants around the model; write the best as
    /// a TOML fragment for `--config`.
    Tune(TuneArgs),
    /// Run every scenario of the paper for both controllers and write DIR/report.md with PNG figures.
    Reproduce(ReproduceArgs),
    /// Rig bring-up.
    #[command(subcommand)]
    Rig(RigCommand),
    /// Identification experiments through the process set.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Fit model parameters to logged experiment runs.
    #[command(subcommand)]
    Identify(IdentifyCommand),
    /// Logged runs.
    #[command(subcommand)]
    Log(LogCommand),
    /// Configuration helpers.
    #[command(subcommand)]
    Config(ConfigCommand),
}

#[derive(Debug, Subcommand)]
pub enum RigCommand {
    /// With the valves in the safe state: every input's mean, σ, min/max in units and counts with
    /// rail / range / constant flags, and the timer's lateness at the loop period; `--move` adds
    /// a small valve pulse each way to check the polarity. Exits non-zero if anything is flagged.
    Check(RigCheckArgs),
}

#[derive(Debug, Args)]
pub struct RigCheckArgs {
    /// Configuration file (TOML) with the `[daq]` section of the rig.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set any config key, KEY=VALUE (repeatable), checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// How long to read the inputs, s.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// Add a bounded valve pulse in each direction and check that the position moves the expected way.
    #[arg(long = "move")]
    pub move_valves: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum ConfigCommand {
    /// Print the complete default configuration as TOML, every key with its unit.
    Default,
    /// Check a configuration file and print it resolved (every key).
    Check {
        /// The TOML file to check.
        file: PathBuf,
        /// Set any config key on top of the file, KEY=VALUE (repeatable), checked like the file.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// The friction identification experiment under plain MSS: back-and-forth constant-velocity
    /// passes at each speed, then a presliding phase, logged to one run log (then run
    /// `pneuservo identify friction LOG`).
    Friction(ExperimentFrictionArgs),
}

#[derive(Debug, Subcommand)]
pub enum IdentifyCommand {
    /// Fit the LuGre friction to experiment runs and write a `[friction]` section `--config` accepts.
    Friction(IdentifyFrictionArgs),
}

#[derive(Debug, Args)]
pub struct IdentifyFrictionArgs {
    /// Run logs of `pneuservo experiment friction` (`runs/*.pnlog`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// Write the `[friction]` section (TOML) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the static map with error bars and the fitted curves (PNG).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ExperimentFrictionArgs {
    /// Speeds of the passes, m/s, comma-separated [default: 20 log-spaced from 0.002 to 0.4].
    #[arg(long, value_delimiter = ',')]
    pub velocities: Option<Vec<f64>>,
    /// Back-and-forth cycles per speed (each one pass per direction).
    #[arg(long, default_value_t = 2)]
    pub passes: u32,
    /// Start and far end of the passes, m.
    #[arg(long, default_value_t = 0.05)]
    pub from: f64,
    #[arg(long, default_value_t = 0.25)]
    pub to: f64,
    /// The model flags of `up` (the controller is plain MSS).
    #[command(flatten)]
    pub setup: SetupArgs,
    #[command(flatten)]
    pub process: SetArgs,
    /// No progress bar (e.g. in scripts and tests).
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum LogCommand {
    /// Write a logged run as the CSV of `pneuservo sim --csv`.
    Export {
        /// The run's log file (`runs/*.pslog`).
        run: PathBuf,
        /// The CSV file to write.
        #[arg(long)]
        csv: PathBuf,
    },
    /// Turn a logged run into a Rerun recording (.rrd) with the live viewer's entities and layout.
    ToRrd {
        /// The run's log file (`runs/*.pnlog`).
        run: PathBuf,
        /// The .rrd file to write (open it with `rerun FILE`).
        file: PathBuf,
        /// Keep every Nth cycle.
        #[arg(long, default_value_t = 1)]
        decimate: u32,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantArg {
    /// The plant simulator (the default when no rig is attached).
    Sim,
    /// The DAQ bridge on the rig.
    Daq,
}

#[derive(Debug, Args)]
pub struct UpArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub process: SetArgs,
    /// Print one JSON object when the run ends.
    #[arg(long)]
    pub json: bool,
    /// Live viewer: spawn | connect[=URL] | save=FILE | off.
    #[arg(long, default_value = "off")]
    pub viewer: String,
}

/// How and where the process set runs (`up`, `experiment`).
#[derive(Debug, Clone, Args)]
pub struct SetArgs {
    /// Clock master.
    #[arg(long, value_enum, default_value = "sim")]
    pub plant: PlantArg,
    /// Run as fast as the processes allow: the plant waits for each command (simulator only).
    #[arg(long)]
    pub lockstep: bool,
    /// Directory of the run's log file.
    #[arg(long, default_value = "runs")]
    pub log: PathBuf,
    /// iceoryx2 domain (prefix) of the set: runs in different domains never see each other.
    #[arg(long, default_value = "pneuservo")]
    pub domain: String,
    /// iceoryx2 config file passed to every service (e.g. deploy/iceoryx2.toml).
    #[arg(long)]
    pub iceoryx2_config: Option<PathBuf>,
    /// never | on-failure: start a stage (estimator, observer, controller, viewer bridge) that
    /// dies again, up to 3 times; the watchdog holds the valves safe meanwhile.
    #[arg(long, default_value = "never", value_parser = |s: &str| s.parse::<pneuservo_launcher::RestartPolicy>())]
    pub restart: pneuservo_launcher::RestartPolicy,
}

#[derive(Debug, Args)]
pub struct TrajectoryArgs {
    /// The new reference: step:X[,RAMP_S[,FROM]] | steps:X1,X2,...[@DWELL_S] | sine:X0,A,F | trapezoid:X0,X1,V[,DWELL_S].
    pub spec: String,
    /// iceoryx2 domain of the running set.
    #[arg(long, default_value = "pneuservo")]
    pub domain: String,
    /// Configuration file of the running set (for its period and stroke).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Control period of the running set, µs [config: timing.period_us].
    #[arg(long)]
    pub period_us: Option<u32>,
    /// Set any config key of the running set, KEY=VALUE (repeatable); applied last.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start this long after the cycle the set last reported, ms.
    #[arg(long, default_value = "50")]
    pub lead_ms: u64,
    /// iceoryx2 config file.
    #[arg(long)]
    pub iceoryx2_config: Option<PathBuf>,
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
    /// Configuration file (TOML); see `pneuservo config default`.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set any config key, KEY=VALUE, e.g. truth.rig.mass_kg=1.0 or sensors.valve_time_constant_s=0.005
    /// (repeatable, later wins; a bare word is a string). Applied after the config file and the
    /// flags above, so it is the most specific; checked like the file.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Write the trace, one row per cycle.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Print one JSON object with the metrics instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (gains, max_loop_gain, max_pole_radius, stable, ...).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    /// Controller to tune [config: controller.kind, default lugre].
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Sensor realism of the simulated plant [default: rig, the stand-in for a real rig].
    #[arg(long, value_enum, default_value = "rig")]
    pub sensors: SensorsArg,
    /// The model (TOML); the plants of the family are built around it.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set any config key of the model, KEY=VALUE (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Scenarios, separated by `;`.
    #[arg(long, default_value = crate::tune::DEFAULT_SCENARIOS)]
    pub scenarios: String,
    /// Candidate shapes evaluated at most (each runs every scenario on every plant).
    #[arg(long, default_value_t = 80)]
    pub evaluations: usize,
    /// Tune on the model only, without the family of plants around it.
    #[arg(long)]
    pub model_only: bool,
    /// Write the tuned shape as a TOML fragment that `--config` accepts.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object (default_worst_mm, tuned_worst_mm, both shapes, every cell).
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory for report.md and the figures.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Base configuration of every scenario (TOML); each scenario sets its own controller kind,
    /// gain profile, sensor profile and estimator on top.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Set any config key of the base configuration, KEY=VALUE (repeatable), e.g.
    /// truth.rig.mass_kg=1.0; applied after --config, under each scenario's own settings.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}
