//! The simulated sensors and valves, with the sensor profile's defaults resolved.

use super::validate::{finite, non_negative, positive, within};
use super::{ParamError, Period};
use crate::config::{Config, SensorProfile};
use crate::daq::{ChannelRole, DaqBackend};

/// Realism of simulated sensors and valves, with the profile resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    pub profile: SensorProfile,
    pub velocity_measured: bool,
    pub valve_time_constant_s: f64,
    /// Dead time in whole control periods.
    pub valve_dead_time_cycles: u32,
    pub adc_bits: u32,
    pub dac_bits: u32,
    /// What the position ADC converts, m, [min, max]: with a `[daq]` board configured, the
    /// position channel's input range through its calibration (a ±10 V input wired 0-10 V uses
    /// half the codes, and a simulation of that config should too); else
    /// [0, sensors.position_range_m].
    pub position_adc_m: [f64; 2],
    /// The same for both pressure ADCs, Pa gauge (the board's absolute range less the rig's
    /// atmosphere); else [0, sensors.pressure_range_gauge_pa].
    pub pressure_adc_gauge_pa: [f64; 2],
    pub position_noise_m: f64,
    pub pressure_noise_pa: f64,
    pub position_offset_m: f64,
    pub pressure_offset_pa: f64,
    pub seed: u64,
}

/// The span an input converter covers, in the units the simulated sensor converts (see
/// [`SensorModel::position_adc_m`]). `daq` has been validated.
fn adc_span(config: &Config, role: ChannelRole, full_scale: f64, reference: f64) -> [f64; 2] {
    if config.daq.backend == DaqBackend::None {
        return [0.0, full_scale];
    }
    let c = match role {
        ChannelRole::Position => &config.daq.position,
        _ => &config.daq.p1,
    };
    let [a, b] = c.range_v.map(|v| c.offset + c.gain * v - reference);
    [a.min(b), a.max(b)]
}

pub(super) fn sensors(config: &Config, period: Period, atmosphere_pa: f64) -> Result<SensorModel, ParamError> {
    let s = &config.sensors;
    let rig = s.profile == SensorProfile::Rig;
    let pick = |v: Option<f64>, paper: f64, rig_v: f64| v.unwrap_or(if rig { rig_v } else { paper });
    let bits = |key: &str, v: Option<u32>| -> Result<u32, ParamError> {
        let b = v.unwrap_or(if rig { 12 } else { 0 });
        if b > 24 {
            return Err(ParamError::new(key, b, "must be 0 (ideal) or 1 to 24"));
        }
        Ok(b)
    };
    let dead_time_s = within("sensors.valve_dead_time_s", pick(s.valve_dead_time_s, 0.0, 0.00116), 0.0, 1.0)?;
    Ok(SensorModel {
        profile: s.profile,
        velocity_measured: s.velocity_measured.unwrap_or(!rig),
        valve_time_constant_s: within("sensors.valve_time_constant_s", pick(s.valve_time_constant_s, 0.0, 0.003), 0.0, 10.0)?,
        valve_dead_time_cycles: (dead_time_s / period.s).round() as u32,
        adc_bits: bits("sensors.adc_bits", s.adc_bits)?,
        dac_bits: bits("sensors.dac_bits", s.dac_bits)?,
        position_adc_m: adc_span(config, ChannelRole::Position, positive("sensors.position_range_m", s.position_range_m)?, 0.0),
        pressure_adc_gauge_pa: adc_span(config, ChannelRole::P1, positive("sensors.pressure_range_gauge_pa", s.pressure_range_gauge_pa)?, atmosphere_pa),
        position_noise_m: non_negative("sensors.position_noise_m", pick(s.position_noise_m, 0.0, 2e-5))?,
        pressure_noise_pa: non_negative("sensors.pressure_noise_pa", pick(s.pressure_noise_pa, 0.0, 300.0))?,
        position_offset_m: finite("sensors.position_offset_m", pick(s.position_offset_m, 0.0, 0.0))?,
        pressure_offset_pa: finite("sensors.pressure_offset_pa", pick(s.pressure_offset_pa, 0.0, 0.0))?,
        seed: s.seed,
    })
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, SensorProfile};
    use crate::params::Params;

    #[test]
    fn a_configured_board_sets_the_simulated_converters_span() {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        assert_eq!(Params::new(&c).expect("valid").sensors.position_adc_m, [0.0, 0.3]);
        // The default channel map: ±10 V inputs, position 0.03 m/V, pressure 1 bar/V + 1 bar.
        c.daq.backend = crate::daq::DaqBackend::Comedi;
        let p = Params::new(&c).expect("valid");
        assert_eq!(p.sensors.position_adc_m, [-0.3, 0.3]);
        let atm = p.truth.rig.atmosphere_pa;
        assert_eq!(p.sensors.pressure_adc_gauge_pa, [-9.0e5 - atm, 11.0e5 - atm]);
        // A negative calibration gain still gives [min, max].
        c.daq.position.gain = -0.03;
        assert_eq!(Params::new(&c).expect("valid").sensors.position_adc_m, [-0.3, 0.3]);
    }
}
