//! The simulated sensors' and valves' realism.

use serde::{Deserialize, Serialize};

/// Which realism the simulated sensors and valves have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorProfile {
    /// Ideal: exact position, pressures and velocity, ideal valves.
    Paper,
    /// Our stand-in for the experiment: no velocity sensor, 12-bit ADC/DAC, noise, valve lag and dead time.
    Rig,
}

/// Sensor and valve realism. Unset keys take the value of `profile`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    pub profile: SensorProfile,
    /// Whether a velocity is measured (the simulator reports the true one). paper: true, rig: false.
    pub velocity_measured: Option<bool>,
    /// Whether the supply pressure is read too, as a `[daq] supply` channel reads it (through
    /// the pressure ADC, its noise and offset); the law's B then runs on it. Default: whether
    /// `[daq]` names a board with a `supply` channel.
    pub supply_measured: Option<bool>,
    /// Valve first-order lag time constant, s (0 = none). paper: 0, rig: 0.003.
    pub valve_time_constant_s: Option<f64>,
    /// Valve dead time, s, rounded to whole periods (0 = none). paper: 0, rig: 0.00116.
    pub valve_dead_time_s: Option<f64>,
    /// ADC resolution, bits (0 = ideal). paper: 0, rig: 12.
    pub adc_bits: Option<u32>,
    /// DAC resolution over 0-5 V, bits (0 = ideal). paper: 0, rig: 12.
    pub dac_bits: Option<u32>,
    /// Full scale of the simulated position ADC, m (range 0 to this). With a `[daq]` board
    /// configured, the position channel's range through its calibration instead.
    pub position_range_m: f64,
    /// Full scale of the simulated pressure ADCs, Pa gauge (range 0 to this). With a `[daq]`
    /// board configured, the pressure channel's range through its calibration instead.
    pub pressure_range_gauge_pa: f64,
    /// Standard deviation of the position noise, m. paper: 0, rig: 2e-5.
    pub position_noise_m: Option<f64>,
    /// Standard deviation of the pressure noise, Pa. paper: 0, rig: 300.
    pub pressure_noise_pa: Option<f64>,
    /// Constant position offset, m. paper: 0, rig: 0.
    pub position_offset_m: Option<f64>,
    /// Constant pressure offset on both sensors, Pa. paper: 0, rig: 0.
    pub pressure_offset_pa: Option<f64>,
    /// Seed of the noise generator (runs are reproducible).
    pub seed: u64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            profile: SensorProfile::Paper,
            velocity_measured: None,
            supply_measured: None,
            valve_time_constant_s: None,
            valve_dead_time_s: None,
            adc_bits: None,
            dac_bits: None,
            position_range_m: 0.3,
            pressure_range_gauge_pa: 1.0e6,
            position_noise_m: None,
            pressure_noise_pa: None,
            position_offset_m: None,
            pressure_offset_pa: None,
            seed: 1,
        }
    }
}
