//! Online estimate of the supply pressure p̂_s (`controller.adapt_supply`): the input gain
//! B(x, p, sign u) of Eq. (15) is the model's with p̂_s in place of the configured supply.
//!
//! Why the supply: a supply above the model's raises the true B above the law's, most near a
//! chamber pressure close to the model's supply where β(p/p_s) falls to zero; that is the
//! direction the delay-limited loop cannot tolerate (docs/delay-aware-design.md). The pressures
//! are measured, so the charging flow tells the supply: over a window of cycles the measured
//! change of each chamber's pressure is compared with the change the valve model predicts at
//! p̂_s along the measured motion,
//!
//!   e_i = p_i(end) − p_i(start) − Σ Ts k/V_i (R T ṁ_i(v_valve, p_i; p̂_s) ∓ p_i A_i Δx/Ts),
//!
//! and p̂_s follows a scalar recursive least-squares step on e with the sensitivity
//! S_i = ∂(predicted change)/∂p_s (only a charging chamber has one):
//! P⁻¹ ← λ P⁻¹ + Σ S_i², p̂_s ← p̂_s + Σ S_i e_i / P⁻¹. The sums telescope the pressure noise to
//! two samples per window. Against noise and drift: a window without enough charging (Σ S² below
//! [`MIN_SENSITIVITY_SQ`]) changes nothing (a dead zone), a step is limited to [`MAX_STEP_PA`],
//! and p̂_s is projected onto `[design.uncertainty]`'s supply range. λ forgets in about
//! [`MEMORY_S`], so a supply that sags is followed.
//!
//! The valve is modelled as the law's designer knows it: the model's dead time and first-order
//! lag, driven by the commands this controller sent. A plant whose valve differs (gain, lag)
//! shows up as an effective supply: p̂_s is an input-gain estimate in the supply's units, and
//! θ_B = B(p̂_s) / B(p_s) is what the trace calls the input-gain scale.

use crate::control::input_gain::InputGain;
use crate::control::valve_lag::CommandsInFlight;
use crate::model::gas::{valve_pair_v, Gas, Valve, VALVE_NEUTRAL_V};
use crate::config::params::{Rig, SupplyAdaptationSpec};

/// Cycles per estimation window (about 35 ms at the default period): long enough for the
/// pressure noise to be small against a charge, short against the loop's time constant.
pub const WINDOW_CYCLES: usize = 30;
/// Windows whose charging sensitivity Σ S² is below this change nothing (dead zone), Pa²/Pa².
pub const MIN_SENSITIVITY_SQ: f64 = 1e-5;
/// The largest change of p̂_s in one window, Pa.
pub const MAX_STEP_PA: f64 = 20_000.0;
/// The estimator's memory (forgetting factor λ = 1 − window / memory), s: about fifteen windows.
/// The fit is nonlinear (β of p/p_s), so a long memory holds on to windows judged at a wrong
/// p̂_s: with 1 s a 5 → 8 bar start took 3.5 s at 0.5 Hz, with 0.5 s about 2 s; 0.3 s is faster
/// still but lets the pressure noise into p̂_s on a slow sine (+30 % peak error on a plant with
/// friction 40 N).
pub const MEMORY_S: f64 = 0.5;
/// The prior's weight in P⁻¹ at the start, (Pa/Pa)²: worth about ten windows of a hard charge.
const PRIOR_INFORMATION: f64 = 0.002;
/// The step of the secant sensitivity ∂ṁ/∂p_s, × p̂_s: wide enough to see a supply above a
/// chamber pressure that p̂_s says cannot be reached (β = 0 there).
const SENSITIVITY_STEP: f64 = 0.05;
/// A chamber that charged by more than this over a window while above p̂_s proves the supply
/// higher, Pa (about ten times the noise of a window's telescoped change).
const PROOF_RISE_PA: f64 = 3_000.0;

/// The relative band around a measured supply that p̂_s is kept in. The measurement moves the
/// estimate to the right supply at once (at 8 bar the 0.5 Hz sine tracked 0.55 mm instead of the
/// 1.47 of the estimate's slow climb from 5 bar), but p̂_s is also the valve's gain: with the
/// valve 30 % stronger than the model's the estimate settles at 6 bar on a 5 bar supply, and a
/// band of 5 % or 10 % made that plant's 0.5 Hz sine 3.9 / 3.5 mm instead of 2.9 (rig stand-in,
/// 6 seeds).
pub const MEASURED_BAND: f64 = 0.2;

/// What the estimate is at a cycle, for the trace.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SupplyEstimate {
    /// p̂_s, Pa absolute.
    pub supply_hat_pa: f64,
    /// Windows that changed p̂_s so far.
    pub updates: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Measured {
    x_m: f64,
    p_pa: [f64; 2],
}

#[derive(Debug, Clone, PartialEq)]
pub struct SupplyEstimator {
    spec: SupplyAdaptationSpec,
    gas: Gas,
    valve: Valve,
    area_m2: [f64; 2],
    /// The chambers' geometry (their volumes).
    chambers: InputGain,
    supply_hat_pa: f64,
    information: f64,
    forgetting: f64,
    updates: u64,
    valves: CommandsInFlight,
    /// The modelled valve output's (u) mean over the period that is running, V.
    period_mean_u_v: f64,
    last: Option<Measured>,
    window_start: Option<Measured>,
    window_cycles: usize,
    predicted_pa: [f64; 2],
    sensitivity: [f64; 2],
    /// The range p̂_s is projected onto: the box's supply range, or the band around a measured
    /// supply ([`SupplyEstimator::measured`]), Pa absolute.
    range_pa: [f64; 2],
}

impl SupplyEstimator {
    pub fn new(rig: &Rig, spec: SupplyAdaptationSpec) -> SupplyEstimator {
        let window_s = WINDOW_CYCLES as f64 * spec.period_s;
        SupplyEstimator {
            spec,
            gas: rig.gas,
            valve: Valve {
                charge_gain_m2_per_v: rig.valve_charge_gain_m2_per_v,
                vent_gain_m2_per_v: rig.valve_vent_gain_m2_per_v,
                supply_pa: rig.supply_pressure_pa,
                atmosphere_pa: rig.atmosphere_pa,
            },
            area_m2: [rig.area1_m2, rig.area2_m2],
            chambers: InputGain::new(rig),
            supply_hat_pa: rig.supply_pressure_pa.clamp(spec.supply_range_pa[0], spec.supply_range_pa[1]),
            information: PRIOR_INFORMATION,
            forgetting: (1.0 - window_s / MEMORY_S).clamp(0.5, 1.0),
            updates: 0,
            valves: CommandsInFlight::new(spec.dead_time_cycles, spec.valve_time_constant_s, spec.period_s),
            period_mean_u_v: 0.0,
            last: None,
            window_start: None,
            window_cycles: 0,
            predicted_pa: [0.0; 2],
            sensitivity: [0.0; 2],
            range_pa: spec.supply_range_pa,
        }
    }

    /// Every cycle, before [`SupplyEstimator::observe`]: the measured supply, if there is a usable
    /// one. A measurement leaves the estimate only the band of [`MEASURED_BAND`] around it: what
    /// the estimate still finds there is the valve's and the model's difference, in the supply's
    /// units.
    pub fn measured(&mut self, supply_pa: Option<f64>) {
        self.range_pa = match supply_pa {
            Some(p) => [p * (1.0 - MEASURED_BAND), p * (1.0 + MEASURED_BAND)],
            None => self.spec.supply_range_pa,
        };
        self.supply_hat_pa = self.supply_hat_pa.clamp(self.range_pa[0], self.range_pa[1]);
    }

    pub fn estimate(&self) -> SupplyEstimate {
        SupplyEstimate { supply_hat_pa: self.supply_hat_pa, updates: self.updates }
    }

    /// k R T ṁ / V, Pa/s: a chamber's pressure rate from the valve's flow at supply `ps`.
    fn flow_rate_pa_s(&self, valve_v: f64, p_pa: f64, volume_m3: f64, ps: f64) -> f64 {
        let valve = Valve { supply_pa: ps, ..self.valve };
        self.gas.heat_ratio * self.gas.rt_j_per_kg * valve.mass_flow_kg_s(&self.gas, valve_v, p_pa) / volume_m3
    }

    /// Every cycle, before the law: this cycle's measured position and pressures.
    pub fn observe(&mut self, x_m: f64, p1_pa: f64, p2_pa: f64) {
        if !(x_m.is_finite() && p1_pa.is_finite() && p2_pa.is_finite()) {
            // A bad reading ends the window without a verdict.
            self.last = None;
            self.window_start = None;
            return;
        }
        let now = Measured { x_m, p_pa: [p1_pa, p2_pa] };
        if let Some(last) = self.last {
            self.accumulate(&last, &now);
        }
        let window_full = self.window_cycles >= WINDOW_CYCLES;
        if window_full {
            self.close_window(&now);
        }
        if window_full || self.window_start.is_none() {
            self.window_start = Some(now);
            self.window_cycles = 0;
            self.predicted_pa = [0.0; 2];
            self.sensitivity = [0.0; 2];
        }
        self.last = Some(now);
    }

    /// The period from `last` to `now`, with the valve output the model says it had.
    fn accumulate(&mut self, last: &Measured, now: &Measured) {
        let ts = self.spec.period_s;
        let k = self.gas.heat_ratio;
        let x_mid = 0.5 * (last.x_m + now.x_m);
        let dx = now.x_m - last.x_m;
        let valve_v = valve_pair_v(self.period_mean_u_v);
        let (v1, v2) = self.chambers.volumes_m3(x_mid);
        for (chamber, volume) in [(0, v1), (1, v2)] {
            let p_mid = 0.5 * (last.p_pa[chamber] + now.p_pa[chamber]);
            // Chamber 1 shrinks as x falls, chamber 2 as x rises.
            let compression = if chamber == 0 { -k * p_mid * self.area_m2[0] * dx / volume } else { k * p_mid * self.area_m2[1] * dx / volume };
            let flow = self.flow_rate_pa_s(valve_v[chamber], p_mid, volume, self.supply_hat_pa);
            let step_pa = SENSITIVITY_STEP * self.supply_hat_pa;
            // A venting valve's flow does not depend on the supply: no second evaluation.
            let venting = valve_v[chamber] < VALVE_NEUTRAL_V;
            let flow_up = if venting { flow } else { self.flow_rate_pa_s(valve_v[chamber], p_mid, volume, self.supply_hat_pa + step_pa) };
            self.predicted_pa[chamber] += compression + ts * flow;
            self.sensitivity[chamber] += ts * (flow_up - flow) / step_pa;
        }
        self.window_cycles += 1;
    }

    fn close_window(&mut self, now: &Measured) {
        let Some(start) = self.window_start else { return };
        let mut info = 0.0;
        let mut correlation = 0.0;
        let [lo, hi] = self.range_pa;
        for chamber in 0..2 {
            let error = now.p_pa[chamber] - start.p_pa[chamber] - self.predicted_pa[chamber];
            // A chamber cannot be charged above the supply: one that rose beyond p̂_s while its
            // valve charged sets a floor at once (the least squares would need many windows,
            // since the model's flow is zero there).
            let charged_above = self.sensitivity[chamber] > 0.0 && error > PROOF_RISE_PA && now.p_pa[chamber] > self.supply_hat_pa;
            if charged_above {
                self.supply_hat_pa = (now.p_pa[chamber] * (1.0 + SENSITIVITY_STEP)).clamp(lo, hi);
            }
            info += self.sensitivity[chamber] * self.sensitivity[chamber];
            correlation += self.sensitivity[chamber] * error;
        }
        if !(info.is_finite() && correlation.is_finite()) || info < MIN_SENSITIVITY_SQ {
            return;
        }
        self.information = self.forgetting * self.information + info;
        let step = (correlation / self.information).clamp(-MAX_STEP_PA, MAX_STEP_PA);
        self.supply_hat_pa = (self.supply_hat_pa + step).clamp(lo, hi);
        self.updates += 1;
    }

    /// Every cycle, after the law: the command sent, which acts after the dead time.
    pub fn record(&mut self, u_v: f64) {
        self.period_mean_u_v = self.valves.record(u_v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::Params;
    use crate::config::Config;
    use crate::simulation::plant::CylinderModel;
    use crate::model::plant_state::PlantState;

    fn spec(p: &Params) -> SupplyAdaptationSpec {
        SupplyAdaptationSpec { dead_time_cycles: 0, valve_time_constant_s: 0.0, period_s: p.period.s, supply_range_pa: [3e5, 8e5] }
    }

    /// A chamber charged and vented through a valve at `true_supply`, the estimator told 5 bar.
    fn run(true_supply: f64) -> f64 {
        let p = Params::new(&Config::default()).expect("defaults");
        let mut truth_rig = p.rig.clone();
        truth_rig.supply_pressure_pa = true_supply;
        let plant = CylinderModel::new(truth_rig, p.friction);
        let ts = p.period.s;
        let mut est = SupplyEstimator::new(&p.rig, spec(&p));
        let mut s = PlantState { x_m: 0.15, v_m_s: 0.0, p1_pa: 1.5e5, p2_pa: 1.5e5, w_m: 0.0 };
        for k in 0..20_000u32 {
            est.observe(s.x_m, s.p1_pa, s.p2_pa);
            // A slow square wave of ±0.6 V: each chamber charges half the time.
            let u = if (k / 300) % 2 == 0 { 0.6 } else { -0.6 };
            est.record(u);
            for _ in 0..4 {
                s = plant.rk4_step(&s, valve_pair_v(u), ts / 4.0);
            }
        }
        est.estimate().supply_hat_pa
    }

    #[test]
    fn it_finds_a_supply_above_and_below_the_model() {
        for truth in [7e5, 4e5, 5e5] {
            let got = run(truth);
            assert!((got / truth - 1.0).abs() < 0.03, "truth {truth}: p̂_s {got}");
        }
    }

    #[test]
    fn without_charging_it_keeps_the_model() {
        let p = Params::new(&Config::default()).expect("defaults");
        let mut est = SupplyEstimator::new(&p.rig, spec(&p));
        for _ in 0..5_000 {
            est.observe(0.15, 2e5 + 300.0, 2e5 - 300.0);
            est.record(0.0);
        }
        assert_eq!(est.estimate(), SupplyEstimate { supply_hat_pa: p.rig.supply_pressure_pa, updates: 0 });
        est.observe(f64::NAN, 2e5, 2e5);
        est.record(f64::NAN);
        assert!(est.estimate().supply_hat_pa.is_finite());
    }

    #[test]
    fn a_measured_supply_keeps_the_estimate_in_its_band_and_none_gives_the_box_back() {
        let p = Params::new(&Config::default()).expect("defaults");
        let mut est = SupplyEstimator::new(&p.rig, spec(&p));
        est.measured(Some(7.5e5));
        assert_eq!(est.estimate().supply_hat_pa, 7.5e5 * (1.0 - MEASURED_BAND));
        est.measured(None);
        assert_eq!(est.estimate().supply_hat_pa, 7.5e5 * (1.0 - MEASURED_BAND), "no measurement: the estimate stays where it was");
        assert_eq!(est.range_pa, [3e5, 8e5]);
        est.measured(Some(3e5));
        assert_eq!(est.estimate().supply_hat_pa, 3e5 * (1.0 + MEASURED_BAND));
    }
}
