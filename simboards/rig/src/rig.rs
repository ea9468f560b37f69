//! The simulated rig: `core`'s plant integrated up to CLOCK_MONOTONIC at every board call, its
//! transducers (volts at the board's analog inputs), the valves on the analog outputs with their
//! dead time, and the injected faults.
//!
//! Wiring (the default `[daq]` channel map): AI0 position, 0-10 V over 0-0.3 m; AI1/AI2 chamber
//! pressures, 0-10 V over 0-10 bar gauge; AI3 the supply pressure, the same transducer (for a
//! `[daq.supply]` on channel 3); AO0/AO1 valves 1 and 2, valve volts = output volts. Other
//! inputs read 0 V (plus noise).

use std::collections::VecDeque;

use pneuservo_core::config::params::Params;
use pneuservo_core::simulation::plant::Plant;

use crate::config::{FaultConfig, FaultKind, SimBoardSetup};

/// Position transducer, m per V.
pub const POSITION_M_PER_V: f64 = 0.03;
/// Pressure transducers, Pa (gauge) per V.
pub const PRESSURE_PA_PER_V: f64 = 1.0e5;

/// Why a board call failed, as errno values (what comedilib reports; DAQNavi maps them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RigError {
    /// The board is gone (ENODEV).
    Vanished,
    /// A read failed (EIO).
    ReadFailed,
}

impl RigError {
    pub fn errno(self) -> i32 {
        match self {
            RigError::Vanished => libc::ENODEV,
            RigError::ReadFailed => libc::EIO,
        }
    }
}

/// CLOCK_MONOTONIC, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    unsafe {
        libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    }
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[derive(Debug)]
pub struct SimRig {
    plant: Plant,
    atmosphere_pa: f64,
    max_step_s: f64,
    dead_time_ns: u64,
    opened_ns: u64,
    last_ns: u64,
    /// The output voltages as written, V.
    outputs_v: [f64; 2],
    /// The voltages acting at the valves (after the dead time), V.
    valves_v: [f64; 2],
    /// Writes waiting out the dead time: (time they act, AO channel, volts).
    pending: VecDeque<(u64, usize, f64)>,
    fault: FaultConfig,
    /// Every call, one line each (tests read what the outputs were when).
    io_log: Option<std::fs::File>,
}

impl SimRig {
    pub fn new(setup: &SimBoardSetup) -> SimRig {
        let mut params: Params = setup.params.clone();
        // The board quantizes and delays itself: the plant's own converters and dead-time queue
        // are per control period, and this plant runs on the clock.
        // The plant's own sensors: the model's with [truth.sensors] on top.
        let dead_time_ns = u64::from(params.truth.sensors.valve_dead_time_cycles) * params.period.ns;
        params.truth.sensors.adc_bits = 0;
        params.truth.sensors.dac_bits = 0;
        params.truth.sensors.valve_dead_time_cycles = 0;
        // The supply transducer on AI3 is wired whether or not a config reads it.
        params.truth.sensors.supply_measured = true;
        let now = monotonic_ns();
        let io_log = setup.io_log.as_ref().and_then(|p| std::fs::OpenOptions::new().create(true).append(true).open(p).ok());
        let mut rig = SimRig {
            plant: Plant::new(&params),
            atmosphere_pa: params.truth.rig.atmosphere_pa,
            max_step_s: params.period.s / f64::from(params.plant.substeps),
            dead_time_ns,
            opened_ns: now,
            last_ns: now,
            outputs_v: setup.power_on_v,
            valves_v: setup.power_on_v,
            pending: VecDeque::new(),
            fault: setup.fault.clone(),
            io_log,
        };
        rig.log(now, "open", 0, f64::NAN);
        rig
    }

    /// Appends `t_ns op channel volts AO0 AO1` to the io log, if there is one (one write per
    /// line, unbuffered: the bridge may exit without closing the board).
    fn log(&mut self, now_ns: u64, op: &str, channel: u32, volts: f64) {
        if let Some(f) = self.io_log.as_mut() {
            use std::io::Write;
            let line = format!("{} {op} {channel} {volts} {} {}\n", now_ns.saturating_sub(self.opened_ns), self.outputs_v[0], self.outputs_v[1]);
            let _ = f.write_all(line.as_bytes());
        }
    }

    /// Integrates the plant up to `now_ns`, applying the writes whose dead time is over on the way.
    fn advance_to(&mut self, now_ns: u64) {
        while let Some(&(at, ch, v)) = self.pending.front() {
            if at > now_ns {
                break;
            }
            self.integrate_until(at);
            self.valves_v[ch] = v;
            self.pending.pop_front();
        }
        self.integrate_until(now_ns);
    }

    fn integrate_until(&mut self, t_ns: u64) {
        if t_ns > self.last_ns {
            let dt_s = (t_ns - self.last_ns) as f64 * 1e-9;
            self.plant.integrate(self.valves_v, dt_s, self.max_step_s);
            self.last_ns = t_ns;
        }
    }

    fn fault_active(&self, kind: FaultKind, now_ns: u64) -> bool {
        self.fault.kind == kind && now_ns.saturating_sub(self.opened_ns) as f64 * 1e-9 >= self.fault.after_s
    }

    /// Fails every call once the board has vanished.
    pub fn check_present(&self) -> Result<(), RigError> {
        if self.fault_active(FaultKind::Vanish, monotonic_ns()) {
            Err(RigError::Vanished)
        } else {
            Ok(())
        }
    }

    /// The voltage at analog input `channel` now.
    pub fn read_input_v(&mut self, channel: u32) -> Result<f64, RigError> {
        let now = monotonic_ns();
        self.check_present()?;
        if self.fault_active(FaultKind::ReadError, now) {
            return Err(RigError::ReadFailed);
        }
        self.advance_to(now);
        if channel == self.fault.channel && self.fault_active(FaultKind::Stuck, now) {
            return Ok(self.fault.stuck_v);
        }
        let reading = self.plant.measure();
        let volts = match channel {
            0 => reading.position_m / POSITION_M_PER_V,
            1 => (reading.p1_pa - self.atmosphere_pa) / PRESSURE_PA_PER_V,
            2 => (reading.p2_pa - self.atmosphere_pa) / PRESSURE_PA_PER_V,
            3 => (reading.supply_pa - self.atmosphere_pa) / PRESSURE_PA_PER_V,
            _ => 0.0,
        };
        self.log(now, "read", channel, volts);
        Ok(volts)
    }

    /// Sets analog output `channel` (0 or 1: the valves; others go nowhere) to `volts`.
    pub fn write_output_v(&mut self, channel: u32, volts: f64) -> Result<(), RigError> {
        let now = monotonic_ns();
        self.check_present()?;
        self.advance_to(now);
        if let Some(slot) = self.outputs_v.get_mut(channel as usize) {
            *slot = volts;
            self.pending.push_back((now + self.dead_time_ns, channel as usize, volts));
        }
        self.log(now, "write", channel, volts);
        Ok(())
    }

    /// The output voltages as last written, V.
    pub fn outputs_v(&self) -> [f64; 2] {
        self.outputs_v
    }
}

/// Quantizes `volts` to the code of an ideal converter with codes 0..=maxdata over [min, max].
pub fn to_code(volts: f64, min_v: f64, max_v: f64, maxdata: u32) -> u32 {
    let code = ((volts - min_v) / (max_v - min_v) * f64::from(maxdata)).round();
    if code.is_nan() {
        0
    } else {
        code.clamp(0.0, f64::from(maxdata)) as u32
    }
}

/// The voltage of a converter code.
pub fn from_code(code: u32, min_v: f64, max_v: f64, maxdata: u32) -> f64 {
    min_v + f64::from(code.min(maxdata)) / f64::from(maxdata) * (max_v - min_v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig(fault: FaultConfig) -> SimRig {
        let mut setup = SimBoardSetup::from_env().expect("defaults");
        setup.fault = fault;
        SimRig::new(&setup)
    }

    #[test]
    fn codes_round_trip_within_half_a_step() {
        let lsb = 20.0 / 4095.0;
        for v in [-10.0, -3.3, 0.0, 4.99, 10.0] {
            let back = from_code(to_code(v, -10.0, 10.0, 4095), -10.0, 10.0, 4095);
            assert!((back - v).abs() <= lsb / 2.0 + 1e-12, "{v} -> {back}");
        }
        assert_eq!(to_code(12.0, -10.0, 10.0, 4095), 4095);
        assert_eq!(to_code(f64::NAN, -10.0, 10.0, 4095), 0);
    }

    #[test]
    fn charging_valve_1_extends_the_piston_in_real_time() {
        let mut r = rig(FaultConfig::default());
        r.write_output_v(0, 5.0).expect("write");
        r.write_output_v(1, 0.0).expect("write");
        let x0 = r.read_input_v(0).expect("read") * POSITION_M_PER_V;
        std::thread::sleep(std::time::Duration::from_millis(300));
        let x1 = r.read_input_v(0).expect("read") * POSITION_M_PER_V;
        assert!(x1 > x0 + 0.01, "the piston should have moved out: {x0} -> {x1}");
    }

    #[test]
    fn the_outputs_start_at_their_power_on_value_and_every_call_is_logged() {
        let log = std::env::temp_dir().join(format!("pneuservo-simrig-io-{}.log", std::process::id()));
        let _ = std::fs::remove_file(&log);
        let mut setup = SimBoardSetup::from_env().expect("defaults");
        setup.power_on_v = [5.0, 0.0];
        setup.io_log = Some(log.clone());
        let mut r = SimRig::new(&setup);
        assert_eq!(r.outputs_v(), [5.0, 0.0]);
        r.read_input_v(0).expect("read");
        r.write_output_v(1, 2.5).expect("write");
        let text = std::fs::read_to_string(&log).expect("io log");
        let ops: Vec<Vec<&str>> = text.lines().map(|l| l.split_whitespace().skip(1).collect()).collect();
        assert_eq!(ops[0], ["open", "0", "NaN", "5", "0"]);
        assert_eq!(ops[1][..2], ["read", "0"]);
        assert_eq!(ops[2], ["write", "1", "2.5", "5", "2.5"]);
        let _ = std::fs::remove_file(&log);
    }

    #[test]
    fn faults_start_after_their_time() {
        let mut r = rig(FaultConfig { kind: FaultKind::Vanish, after_s: 0.0, ..FaultConfig::default() });
        assert_eq!(r.read_input_v(0), Err(RigError::Vanished));
        assert_eq!(r.write_output_v(0, 2.5), Err(RigError::Vanished));
        let mut r = rig(FaultConfig { kind: FaultKind::ReadError, after_s: 0.0, ..FaultConfig::default() });
        assert_eq!(r.read_input_v(1), Err(RigError::ReadFailed));
        assert_eq!(r.write_output_v(0, 2.5), Ok(()));
        let mut r = rig(FaultConfig { kind: FaultKind::Stuck, after_s: 0.0, channel: 2, stuck_v: 9.5 });
        assert_eq!(r.read_input_v(2), Ok(9.5));
        assert!(r.read_input_v(1).expect("p1") < 1.0);
    }

    #[test]
    fn input_3_reads_the_plants_supply_through_a_pressure_transducer() {
        let mut r = rig(FaultConfig::default());
        let expected_v = (r.plant.model().rig.supply_pressure_pa - r.atmosphere_pa) / PRESSURE_PA_PER_V;
        let v = r.read_input_v(3).expect("read");
        assert!(expected_v > 1.0 && (v - expected_v).abs() < 0.05, "{v} V, expected {expected_v} V");
    }
}
