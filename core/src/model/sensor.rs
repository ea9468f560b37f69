//! Simulated sensors and converters: ADC quantization, noise and offset on the way in,
//! DAC quantization on the way out.

use crate::model::noise::GaussianNoise;
use crate::model::plant_state::PlantState;

/// Realism of simulated sensors and valves, with the profile resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    pub velocity_measured: bool,
    /// Whether the supply pressure is read too (a `[daq] supply` channel), through the pressure
    /// ADC's span, noise and offset.
    pub supply_measured: bool,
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

/// What the DAQ board reads in a cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorReading {
    pub position_m: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    /// NaN where no velocity is measured.
    pub velocity_m_s: f64,
    /// The supply pressure, Pa absolute; NaN where it is not measured.
    pub supply_pa: f64,
}

/// Rounds `value` to the nearest of `2^bits` levels over [0, full_scale], clamped to the range.
/// `bits == 0` is an ideal converter.
pub fn quantize(value: f64, full_scale: f64, bits: u32) -> f64 {
    quantize_span(value, [0.0, full_scale], bits)
}

/// Rounds `value` to the nearest of `2^bits` levels over [min, max], clamped to the span.
pub fn quantize_span(value: f64, [min, max]: [f64; 2], bits: u32) -> f64 {
    if bits == 0 {
        return value;
    }
    let levels = ((1u64 << bits) - 1) as f64;
    let span = max - min;
    let code = ((value - min) / span * levels).round().clamp(0.0, levels);
    code / levels * span + min
}

/// A draw of `noise` scaled to `std` (none drawn for an ideal sensor, `std` 0).
fn noisy(noise: &mut GaussianNoise, std: f64) -> f64 {
    if std > 0.0 {
        std * noise.standard_normal()
    } else {
        0.0
    }
}

/// Full scale of the valve DAC, V.
pub const DAC_FULL_SCALE_V: f64 = 5.0;

#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    model: SensorModel,
    atmosphere_pa: f64,
    noise: GaussianNoise,
    /// The supply sensor's own stream, so the other sensors draw the same noise with the supply
    /// read or not (a comparison of the two then differs by the measurement alone).
    supply_noise: GaussianNoise,
}

/// Mixed into `seed` for the supply sensor's stream (any constant far from small seeds).
const SUPPLY_NOISE_STREAM: u64 = 0x5EED_5A11_u64 << 20;

impl Sensors {
    pub fn new(model: SensorModel, atmosphere_pa: f64) -> Sensors {
        let noise = GaussianNoise::new(model.seed);
        let supply_noise = GaussianNoise::new(model.seed ^ SUPPLY_NOISE_STREAM);
        Sensors { model, atmosphere_pa, noise, supply_noise }
    }

    pub fn model(&self) -> &SensorModel {
        &self.model
    }

    /// Reads the true state, and the plant's supply pressure `supply_pa` (Pa absolute), through
    /// the sensors.
    pub fn read(&mut self, s: &PlantState, supply_pa: f64) -> SensorReading {
        let m = self.model.clone();
        let atmosphere_pa = self.atmosphere_pa;
        let position = s.x_m + m.position_offset_m + noisy(&mut self.noise, m.position_noise_m);
        let gauge1 = s.p1_pa - atmosphere_pa + m.pressure_offset_pa + noisy(&mut self.noise, m.pressure_noise_pa);
        let gauge2 = s.p2_pa - atmosphere_pa + m.pressure_offset_pa + noisy(&mut self.noise, m.pressure_noise_pa);
        let supply_gauge = m.supply_measured.then(|| supply_pa - atmosphere_pa + m.pressure_offset_pa + noisy(&mut self.supply_noise, m.pressure_noise_pa));
        let pressure = |gauge: f64| quantize_span(gauge, m.pressure_adc_gauge_pa, m.adc_bits) + atmosphere_pa;
        SensorReading {
            position_m: quantize_span(position, m.position_adc_m, m.adc_bits),
            p1_pa: pressure(gauge1),
            p2_pa: pressure(gauge2),
            velocity_m_s: if m.velocity_measured { s.v_m_s } else { f64::NAN },
            supply_pa: supply_gauge.map_or(f64::NAN, pressure),
        }
    }

    /// The voltage the DAC actually puts out for a command.
    pub fn dac(&self, u_v: f64) -> f64 {
        quantize(u_v, DAC_FULL_SCALE_V, self.model.dac_bits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantization_is_12_bit_over_the_range() {
        let lsb = 0.3 / 4095.0;
        assert_eq!(quantize(0.1, 0.3, 0), 0.1);
        let q = quantize(0.1, 0.3, 12);
        assert!((q - 0.1).abs() <= lsb / 2.0 + 1e-15);
        assert_eq!(quantize(-0.01, 0.3, 12), 0.0);
        assert_eq!(quantize(0.31, 0.3, 12), 0.3);
        // 2.5 V is code 2047.5: it rounds up, as a real 12-bit DAC is off mid-scale.
        assert_eq!(quantize(2.5, 5.0, 12), 2048.0 / 4095.0 * 5.0);
    }

    #[test]
    fn a_bipolar_board_input_wired_unipolar_has_twice_the_step() {
        // ±10 V at 0.03 m/V: codes every 0.6 m / 4095, half of them below 0 m.
        let span = [-0.3, 0.3];
        let step = 0.6 / 4095.0;
        let q = quantize_span(0.1234, span, 12);
        assert!((q - 0.1234).abs() <= step / 2.0 + 1e-15, "{q}");
        let code = (q + 0.3) / step;
        assert!((code - code.round()).abs() < 1e-9, "{code}");
        assert_eq!(quantize_span(-1.0, span, 12), -0.3);
        assert_eq!(quantize_span(0.1, span, 0), 0.1);
    }

    fn rig_sensors(supply_measured: bool) -> Sensors {
        let model = SensorModel {
            velocity_measured: false,
            supply_measured,
            valve_time_constant_s: 0.0,
            valve_dead_time_cycles: 0,
            adc_bits: 12,
            dac_bits: 12,
            position_adc_m: [0.0, 0.3],
            pressure_adc_gauge_pa: [0.0, 1e6],
            position_noise_m: 2e-5,
            pressure_noise_pa: 300.0,
            position_offset_m: 0.0,
            pressure_offset_pa: 0.0,
            seed: 3,
        };
        Sensors::new(model, 1e5)
    }

    #[test]
    fn the_supply_is_read_through_the_pressure_adc_and_leaves_the_other_readings_as_they_were() {
        let state = PlantState { x_m: 0.1, v_m_s: 0.0, p1_pa: 3e5, p2_pa: 2e5, w_m: 0.0 };
        let (mut with, mut without) = (rig_sensors(true), rig_sensors(false));
        let (a, b) = (with.read(&state, 6e5), without.read(&state, 6e5));
        assert!(b.supply_pa.is_nan());
        assert!((a.supply_pa - 6e5).abs() < 2_000.0, "{}", a.supply_pa);
        // Its noise is a stream of its own: the other readings are the same with it or without.
        assert_eq!((a.position_m, a.p1_pa, a.p2_pa), (b.position_m, b.p1_pa, b.p2_pa));
        for _ in 0..10 {
            let (a, b) = (with.read(&state, 6e5), without.read(&state, 6e5));
            assert_eq!((a.position_m, a.p1_pa, a.p2_pa), (b.position_m, b.p1_pa, b.p2_pa));
        }
        let mut supply = rig_sensors(true);
        let mean = (0..1000).map(|_| supply.read(&state, 6e5).supply_pa).sum::<f64>() / 1000.0;
        assert!((mean - 6e5).abs() < 100.0, "{mean}");
    }
}
