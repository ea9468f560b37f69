//! pneuservo-runtime: what every service process shares, joining `core` and `interfaces`.
//!
//! * [`convert`]: bit-exact conversions between `core` values and samples;
//! * [`trajectory`]: following the operator/trajectory topic;
//! * [`live_change`]: following the operator/change topic (`pneuservo set`), in force at its cycle;
//! * [`clock`]: the clock-master loop of the plant simulator and the DAQ bridge ([`latency`]: its statistics);
//! * [`cli`]: the arguments every service takes (`--config`, `--set`, `--domain`, ...);
//! * [`config_file`]: reading a config file for core's one resolver, then the design step ([`resolved_file`]: the design a launcher resolved once);
//! * [`file_access`]: the mode and group of the files a service writes (the logs);
//! * [`stop`]: the token that stops a loop; [`signals`]: SIGTERM/SIGINT setting it, and the monotonic clock;
//! * [`staleness`]: when a sample is too old to act on, for the whole chain;
//! * [`wait`]: waiting for a stage's periodic input;
//! * [`stage`]: the [`stage::Stage`] trait of the per-cycle stages and [`stage::run_stage`], their loop.

pub mod cli;
pub mod config_file;
pub mod clock;
pub mod convert;
pub mod file_access;
pub mod latency;
pub mod live_change;
pub mod realtime;
pub mod resolved_file;
pub mod same_file;
pub mod signals;
pub mod staleness;
pub mod stage;
pub mod stop;
pub mod trajectory;
pub mod wait;
