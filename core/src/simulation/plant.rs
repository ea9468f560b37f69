//! The pneumatic cylinder: Eqs. (1)-(9) with direction-dependent LuGre friction, inelastic end
//! stops, valve lag and dead time, integrated by fixed-step RK4 with the period's valve commands
//! held (zero-order hold).

use std::collections::VecDeque;

use crate::model::friction::LugreModel;
use crate::model::gas::{Valve, VALVE_NEUTRAL_V};
use crate::config::drift::{Drift, DriftKey};
use crate::config::params::{Params, Rig};
use crate::control::safe_command::CommandLimit;
use crate::model::sensor::{SensorReading, Sensors};

pub use crate::model::plant_state::PlantState;

impl PlantState {
    fn add_scaled(&self, rate: &PlantState, h: f64) -> PlantState {
        PlantState {
            x_m: self.x_m + h * rate.x_m,
            v_m_s: self.v_m_s + h * rate.v_m_s,
            p1_pa: self.p1_pa + h * rate.p1_pa,
            p2_pa: self.p2_pa + h * rate.p2_pa,
            w_m: self.w_m + h * rate.w_m,
        }
    }
}

/// The true state with the friction force acting in it, as the simulator publishes it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantTruth {
    pub state: PlantState,
    /// F_fr, N.
    pub friction_n: f64,
}

/// The cylinder's equations of motion, without any integration state.
#[derive(Debug, Clone, PartialEq)]
pub struct CylinderModel {
    pub rig: Rig,
    pub friction: LugreModel,
    pub valve: Valve,
}

impl CylinderModel {
    pub fn new(rig: Rig, friction: LugreModel) -> CylinderModel {
        let valve = Valve {
            charge_gain_m2_per_v: rig.valve_charge_gain_m2_per_v,
            vent_gain_m2_per_v: rig.valve_vent_gain_m2_per_v,
            supply_pa: rig.supply_pressure_pa,
            atmosphere_pa: rig.atmosphere_pa,
        };
        CylinderModel { rig, friction, valve }
    }

    /// Chamber volumes V1, V2 at position x (clamped to the stroke), m³.
    pub fn volumes_m3(&self, x_m: f64) -> (f64, f64) {
        let r = &self.rig;
        let x = x_m.clamp(0.0, r.stroke_m);
        (r.dead_volume1_m3 + r.area1_m2 * x, r.dead_volume2_m3 + r.area2_m2 * (r.stroke_m - x))
    }

    /// Time derivative of the state for valve voltages `u_v`, and the friction force in it.
    pub fn derivative(&self, s: &PlantState, u_v: [f64; 2]) -> (PlantState, f64) {
        let r = &self.rig;
        let gas = &r.gas;
        let k = gas.heat_ratio;
        let (v1, v2) = self.volumes_m3(s.x_m);
        let mdot1 = self.valve.mass_flow_kg_s(gas, u_v[0], s.p1_pa);
        let mdot2 = self.valve.mass_flow_kg_s(gas, u_v[1], s.p2_pa);
        let p1_rate = k / v1 * (gas.rt_j_per_kg * mdot1 - s.p1_pa * r.area1_m2 * s.v_m_s);
        let p2_rate = k / v2 * (gas.rt_j_per_kg * mdot2 + s.p2_pa * r.area2_m2 * s.v_m_s);
        let w_rate = self.friction.bristle_rate_m_s(s.v_m_s, s.w_m);
        let friction_n = self.friction.force_n(s.v_m_s, s.w_m, w_rate);
        let force_n = s.p1_pa * r.area1_m2 - s.p2_pa * r.area2_m2 + r.rod_atmosphere_force_n - friction_n;
        let mut accel = force_n / r.mass_kg;
        // Resting on an end stop, a force into the stop moves nothing.
        let on_lower_stop = s.x_m <= 0.0 && s.v_m_s <= 0.0 && accel < 0.0;
        let on_upper_stop = s.x_m >= r.stroke_m && s.v_m_s >= 0.0 && accel > 0.0;
        if on_lower_stop || on_upper_stop {
            accel = 0.0;
        }
        (PlantState { x_m: s.v_m_s, v_m_s: accel, p1_pa: p1_rate, p2_pa: p2_rate, w_m: w_rate }, friction_n)
    }

    /// Friction force at a state, N.
    pub fn friction_n(&self, s: &PlantState) -> f64 {
        let w_rate = self.friction.bristle_rate_m_s(s.v_m_s, s.w_m);
        self.friction.force_n(s.v_m_s, s.w_m, w_rate)
    }

    /// One classical RK4 step of length `h` with the valve voltages held, then the end stops.
    pub fn rk4_step(&self, s: &PlantState, u_v: [f64; 2], h: f64) -> PlantState {
        let (k1, _) = self.derivative(s, u_v);
        let (k2, _) = self.derivative(&s.add_scaled(&k1, 0.5 * h), u_v);
        let (k3, _) = self.derivative(&s.add_scaled(&k2, 0.5 * h), u_v);
        let (k4, _) = self.derivative(&s.add_scaled(&k3, h), u_v);
        let sixth = h / 6.0;
        let mut next = PlantState {
            x_m: s.x_m + sixth * (k1.x_m + 2.0 * k2.x_m + 2.0 * k3.x_m + k4.x_m),
            v_m_s: s.v_m_s + sixth * (k1.v_m_s + 2.0 * k2.v_m_s + 2.0 * k3.v_m_s + k4.v_m_s),
            p1_pa: s.p1_pa + sixth * (k1.p1_pa + 2.0 * k2.p1_pa + 2.0 * k3.p1_pa + k4.p1_pa),
            p2_pa: s.p2_pa + sixth * (k1.p2_pa + 2.0 * k2.p2_pa + 2.0 * k3.p2_pa + k4.p2_pa),
            w_m: s.w_m + sixth * (k1.w_m + 2.0 * k2.w_m + 2.0 * k3.w_m + k4.w_m),
        };
        self.apply_end_stops(&mut next);
        next
    }

    /// Inelastic stops: the position is clamped and a velocity into the stop is zeroed.
    pub fn apply_end_stops(&self, s: &mut PlantState) {
        if s.x_m <= 0.0 {
            s.x_m = 0.0;
            s.v_m_s = s.v_m_s.max(0.0);
        } else if s.x_m >= self.rig.stroke_m {
            s.x_m = self.rig.stroke_m;
            s.v_m_s = s.v_m_s.min(0.0);
        }
    }
}

/// The simulated plant: cylinder, valves with their lag and dead time, and sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    model: CylinderModel,
    sensors: Sensors,
    substeps: u32,
    state: PlantState,
    valve_time_constant_s: f64,
    /// Voltages acting at the valves after lag, V.
    valve_v: [f64; 2],
    /// Commands waiting out the dead time, oldest first.
    dead_time: VecDeque<[f64; 2]>,
    /// `[[truth.drift]]`, applied to `base` at the start of each integration.
    drift: Vec<Drift>,
    /// The plant before any drift.
    base: CylinderModel,
    /// Time integrated so far, s.
    elapsed_s: f64,
}

impl Plant {
    pub fn new(params: &Params) -> Plant {
        // The plant is the truth ([rig], [friction] and [sensors] with [truth] on top), not the model.
        let sensors = &params.truth.sensors;
        let delay = sensors.valve_dead_time_cycles as usize;
        let model = CylinderModel::new(params.truth.rig.clone(), params.truth.friction);
        Plant {
            base: model.clone(),
            model,
            drift: params.truth.drift.clone(),
            elapsed_s: 0.0,
            sensors: Sensors::new(sensors.clone(), params.truth.rig.atmosphere_pa),
            substeps: params.plant.substeps,
            state: params.plant.initial,
            valve_time_constant_s: sensors.valve_time_constant_s,
            valve_v: [VALVE_NEUTRAL_V; 2],
            dead_time: std::iter::repeat_n([VALVE_NEUTRAL_V; 2], delay).collect(),
        }
    }

    /// The plant's values `elapsed_s` into the run: `base` with every drift at that time.
    fn apply_drift(&mut self) {
        if self.drift.is_empty() {
            return;
        }
        // Each key sets its values from the base's, in place (no copy of the model per period);
        // friction scales of several entries multiply.
        let model = &mut self.model;
        let mut friction_scale = 1.0;
        for d in &self.drift {
            let value = d.value_at(self.elapsed_s);
            match d.key {
                DriftKey::SupplyPressurePa => {
                    model.rig.supply_pressure_pa = value;
                    model.valve.supply_pa = value;
                }
                DriftKey::MassKg => model.rig.mass_kg = value,
                DriftKey::FrictionScale => friction_scale *= value,
            }
        }
        model.friction = self.base.friction.with_static_map_scaled(friction_scale);
    }

    pub fn model(&self) -> &CylinderModel {
        &self.model
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    pub fn truth(&self) -> PlantTruth {
        PlantTruth { state: self.state, friction_n: self.model.friction_n(&self.state) }
    }

    /// Reads the sensors at the current state.
    pub fn measure(&mut self) -> SensorReading {
        self.sensors.read(&self.state, self.model.rig.supply_pressure_pa)
    }

    /// Applies the valve commands over one period of `ts_s` seconds. Commands are clamped to the
    /// valves' 0-5 V, and a non-finite one is treated as neutral: it never reaches a valve.
    pub fn advance(&mut self, u1_v: f64, u2_v: f64, ts_s: f64) {
        let valve = CommandLimit::VALVE_V;
        let clean = |u: f64| valve.clamp_finite(u).map_or(valve.safe, |u| self.sensors.dac(u));
        let commanded = [clean(u1_v), clean(u2_v)];
        let applied = if self.dead_time.is_empty() {
            commanded
        } else {
            self.dead_time.push_back(commanded);
            self.dead_time.pop_front().unwrap_or(commanded)
        };
        self.apply_drift();
        self.elapsed_s += ts_s;
        let h = ts_s / f64::from(self.substeps);
        let lag = if self.valve_time_constant_s > 0.0 { -(-h / self.valve_time_constant_s).exp_m1() } else { 1.0 };
        for _ in 0..self.substeps {
            for (v, target) in self.valve_v.iter_mut().zip(applied) {
                *v += lag * (target - *v);
            }
            self.state = self.model.rk4_step(&self.state, self.valve_v, h);
        }
    }

    /// Integrates over `dt_s` seconds with the valves driven toward `valve_v` (through their lag),
    /// in equal RK4 steps of at most `max_step_s`. For a caller that keeps real time itself (a
    /// simulated DAQ board integrating to the clock): no DAC quantization and no dead-time queue
    /// here, the caller applies its own. Non-finite commands are neutral.
    pub fn integrate(&mut self, valve_v: [f64; 2], dt_s: f64, max_step_s: f64) {
        if !(dt_s > 0.0 && dt_s.is_finite() && max_step_s > 0.0) {
            return;
        }
        self.apply_drift();
        self.elapsed_s += dt_s;
        let target = valve_v.map(|u| CommandLimit::VALVE_V.apply(u));
        let steps = (dt_s / max_step_s).ceil().max(1.0);
        let h = dt_s / steps;
        let lag = if self.valve_time_constant_s > 0.0 { -(-h / self.valve_time_constant_s).exp_m1() } else { 1.0 };
        for _ in 0..steps as u64 {
            for (v, t) in self.valve_v.iter_mut().zip(target) {
                *v += lag * (t - *v);
            }
            self.state = self.model.rk4_step(&self.state, self.valve_v, h);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn integrate_matches_advance_without_dead_time_or_dac() {
        let mut a = Plant::new(&params());
        let mut b = a.clone();
        a.advance(4.0, 1.0, 1.16e-3);
        b.integrate([4.0, 1.0], 1.16e-3, 1.16e-3 / 3.9);
        assert_eq!(a.state(), b.state());
    }

    fn params() -> Params {
        Params::designed(&Config::default()).expect("defaults")
    }

    fn model() -> CylinderModel {
        let p = params();
        CylinderModel::new(p.rig, p.friction)
    }

    fn mid_state() -> PlantState {
        PlantState { x_m: 0.15, v_m_s: 0.0, p1_pa: 2.0e5, p2_pa: 2.0e5, w_m: 0.0 }
    }

    #[test]
    fn charging_raises_and_venting_lowers_pressure() {
        let m = model();
        let s = mid_state();
        let (rate, _) = m.derivative(&s, [4.0, 1.0]);
        assert!(rate.p1_pa > 0.0, "charging chamber 1: {}", rate.p1_pa);
        assert!(rate.p2_pa < 0.0, "venting chamber 2: {}", rate.p2_pa);
        let (rate, _) = m.derivative(&s, [1.0, 4.0]);
        assert!(rate.p1_pa < 0.0 && rate.p2_pa > 0.0);
        let (rate, _) = m.derivative(&s, [2.5, 2.5]);
        assert_eq!((rate.p1_pa, rate.p2_pa), (0.0, 0.0));
    }

    #[test]
    fn closed_chambers_are_adiabatic_while_the_piston_moves() {
        // Both valves closed, piston pushed by an initial velocity: p V^k stays constant.
        let m = model();
        let k = m.rig.gas.heat_ratio;
        let mut s = PlantState { x_m: 0.1, v_m_s: 0.3, p1_pa: 3.0e5, p2_pa: 2.0e5, w_m: 0.0 };
        let (v1, v2) = m.volumes_m3(s.x_m);
        let (c1, c2) = (s.p1_pa * v1.powf(k), s.p2_pa * v2.powf(k));
        let mut moved = 0.0f64;
        for _ in 0..20_000 {
            s = m.rk4_step(&s, [2.5, 2.5], 1e-6);
            moved = moved.max((s.x_m - 0.1).abs());
        }
        assert!(moved > 1e-3, "the piston should have moved: {moved}");
        let (v1, v2) = m.volumes_m3(s.x_m);
        assert!((s.p1_pa * v1.powf(k) / c1 - 1.0).abs() < 1e-9);
        assert!((s.p2_pa * v2.powf(k) / c2 - 1.0).abs() < 1e-9);
    }

    #[test]
    fn end_stops_hold() {
        let mut p = Plant::new(&params());
        // Vent chamber 1 and charge chamber 2: pushes into the lower stop.
        for _ in 0..500 {
            p.advance(0.0, 5.0, 1.16e-3);
            assert!(p.state().x_m >= 0.0);
        }
        assert_eq!(p.state().x_m, 0.0);
        assert_eq!(p.state().v_m_s, 0.0);
        // Drive to the upper stop and hold there.
        for _ in 0..2000 {
            p.advance(5.0, 0.0, 1.16e-3);
            assert!(p.state().x_m <= 0.3);
        }
        assert_eq!(p.state().x_m, 0.3);
        assert_eq!(p.state().v_m_s, 0.0);
        assert!(p.state().p1_pa > 4.9e5, "chamber 1 charges to supply: {}", p.state().p1_pa);
    }

    #[test]
    fn non_finite_commands_never_reach_the_valves() {
        // p1 = p2 = p_atm still pushes with (A1 - A2) p_atm = 7.8 N, so compare with a twin
        // plant given the neutral command rather than with the initial state.
        let mut p = Plant::new(&params());
        let mut neutral = p.clone();
        p.advance(f64::NAN, f64::INFINITY, 1.16e-3);
        neutral.advance(2.5, 2.5, 1.16e-3);
        assert_eq!(p.state(), neutral.state());
    }

    #[test]
    fn a_drifting_supply_is_what_the_chambers_charge_to() {
        let toml = "[[truth.drift]]\nkey = \"rig.supply_pressure_pa\"\nto = 700000.0\nstart_s = 1.0\nover_s = 1.0\n";
        let p = Params::designed(&Config::from_toml_str(toml).expect("parses")).expect("valid");
        let mut plant = Plant::new(&p);
        let mut steady = plant.clone();
        steady.drift.clear();
        for _ in 0..(3.0 / 1.16e-3) as usize {
            plant.advance(5.0, 0.0, 1.16e-3);
            steady.advance(5.0, 0.0, 1.16e-3);
        }
        assert!(plant.state().p1_pa > 6.9e5 && steady.state().p1_pa < 5.01e5, "{} {}", plant.state().p1_pa, steady.state().p1_pa);
        assert_eq!(plant.model().rig.supply_pressure_pa, 7e5);
    }

    #[test]
    fn friction_scales_of_several_entries_multiply() {
        let entry = |to: f64, start_s: f64| format!("[[truth.drift]]\nkey = \"friction.scale\"\nto = {to:?}\nstart_s = {start_s:?}\nover_s = 0.0\n");
        let toml = entry(1.5, 0.0) + &entry(2.0, 1.0);
        let p = Params::designed(&Config::from_toml_str(&toml).expect("parses")).expect("valid");
        let mut plant = Plant::new(&p);
        let base = plant.base.friction;
        plant.advance(2.5, 2.5, 0.5);
        // The second entry has not started: it scales by 1, and the first one stands.
        assert_eq!(plant.model().friction, base.with_static_map_scaled(1.5));
        plant.advance(2.5, 2.5, 1.0);
        plant.advance(2.5, 2.5, 1e-3);
        assert_eq!(plant.model().friction, base.with_static_map_scaled(3.0));
    }

    #[test]
    fn dead_time_delays_the_command_by_whole_periods() {
        let mut c = Config::default();
        c.sensors.valve_dead_time_s = Some(2.0 * 1.16e-3);
        let mut p = Plant::new(&Params::designed(&c).expect("valid"));
        let mut neutral = p.clone();
        for _ in 0..2 {
            p.advance(5.0, 2.5, 1.16e-3);
            neutral.advance(2.5, 2.5, 1.16e-3);
        }
        assert_eq!(p.state(), neutral.state(), "nothing arrives during the dead time");
        p.advance(5.0, 2.5, 1.16e-3);
        neutral.advance(2.5, 2.5, 1.16e-3);
        assert!(p.state().p1_pa > neutral.state().p1_pa + 1e3);
    }
}
