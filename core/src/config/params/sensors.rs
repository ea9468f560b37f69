//! The simulated sensors and valves, with the sensor profile's defaults resolved.

use crate::config::validate::{finite, non_negative, positive, within};
use super::{ParamError, Period};
use crate::config::{Config, SensorConfig, SensorDefaults};
use crate::config::daq::{ChannelRole, DaqBackend};
use crate::model::sensor::SensorModel;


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

/// The sensors `s` describes (the model's `[sensors]`, or the plant's: `[sensors]` with
/// `[truth.sensors]` on top), errors naming `section.KEY`; the converters' spans from `config`.
pub(super) fn sensors(section: &str, s: &SensorConfig, config: &Config, period: Period, atmosphere_pa: f64) -> Result<SensorModel, ParamError> {
    let d = SensorDefaults::of(s.profile);
    let key = |leaf: &str| format!("{section}.{leaf}");
    let bits = |key: &str, v: Option<u32>, default: u32| -> Result<u32, ParamError> {
        let b = v.unwrap_or(default);
        if b > 24 {
            return Err(ParamError::new(key, b, "must be 0 (ideal) or 1 to 24"));
        }
        Ok(b)
    };
    let dead_time_s = within(&key("valve_dead_time_s"), s.valve_dead_time_s.unwrap_or(d.valve_dead_time_s), 0.0, 1.0)?;
    Ok(SensorModel {
        velocity_measured: s.velocity_measured.unwrap_or(d.velocity_measured),
        supply_measured: s.supply_measured.unwrap_or(config.daq.backend != DaqBackend::None && config.daq.supply.is_some()),
        valve_time_constant_s: within(&key("valve_time_constant_s"), s.valve_time_constant_s.unwrap_or(d.valve_time_constant_s), 0.0, 10.0)?,
        valve_dead_time_cycles: (dead_time_s / period.s).round() as u32,
        adc_bits: bits(&key("adc_bits"), s.adc_bits, d.adc_bits)?,
        dac_bits: bits(&key("dac_bits"), s.dac_bits, d.dac_bits)?,
        position_adc_m: adc_span(config, ChannelRole::Position, positive("sensors.position_range_m", s.position_range_m)?, 0.0),
        pressure_adc_gauge_pa: adc_span(config, ChannelRole::P1, positive("sensors.pressure_range_gauge_pa", s.pressure_range_gauge_pa)?, atmosphere_pa),
        position_noise_m: non_negative(&key("position_noise_m"), s.position_noise_m.unwrap_or(d.position_noise_m))?,
        pressure_noise_pa: non_negative(&key("pressure_noise_pa"), s.pressure_noise_pa.unwrap_or(d.pressure_noise_pa))?,
        position_offset_m: finite(&key("position_offset_m"), s.position_offset_m.unwrap_or(d.position_offset_m))?,
        pressure_offset_pa: finite(&key("pressure_offset_pa"), s.pressure_offset_pa.unwrap_or(d.pressure_offset_pa))?,
        seed: s.seed,
    })
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, SensorProfile};
    use crate::config::params::Params;

    #[test]
    fn a_configured_board_sets_the_simulated_converters_span() {
        let mut c = Config::default();
        c.sensors.profile = SensorProfile::Rig;
        assert_eq!(Params::designed(&c).expect("valid").sensors.position_adc_m, [0.0, 0.3]);
        // The default channel map: ±10 V inputs, position 0.03 m/V, pressure 1 bar/V + 1 bar.
        c.daq.backend = crate::config::daq::DaqBackend::Comedi;
        let p = Params::designed(&c).expect("valid");
        assert_eq!(p.sensors.position_adc_m, [-0.3, 0.3]);
        let atm = p.truth.rig.atmosphere_pa;
        assert_eq!(p.sensors.pressure_adc_gauge_pa, [-9.0e5 - atm, 11.0e5 - atm]);
        // A negative calibration gain still gives [min, max].
        c.daq.position.gain = -0.03;
        assert_eq!(Params::designed(&c).expect("valid").sensors.position_adc_m, [-0.3, 0.3]);
    }
}
