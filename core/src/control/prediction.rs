//! Prediction of the pneumatic force over the valves' dead time (`controller.force_prediction`):
//! a Smith predictor on x3. A command sent now acts only after the dead time; until then the
//! commands already sent drive the valves, through their first-order lag. The law can compare
//! x3d with the force those commands will have made instead of the force measured now.

use crate::control::valve_lag::CommandsInFlight;

/// Validated with the controller's parameters; the predictor's own type.
pub use crate::config::params::PredictionSpec;

impl PredictionSpec {
    /// e^(-Ts/τ): how much of the valve's lag is left after a period (0 without lag).
    pub fn lag_decay(&self) -> f64 {
        if self.valve_time_constant_s > 0.0 {
            (-self.period_s / self.valve_time_constant_s).exp()
        } else {
            0.0
        }
    }

    /// ∫ over a period of the valve's output, per unit of (start - input): τ (1 - e^(-Ts/τ)).
    pub fn lag_carry_s(&self) -> f64 {
        self.valve_time_constant_s * (1.0 - self.lag_decay())
    }
}

/// The commands in flight and a model of the valve's output.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcePredictor {
    spec: PredictionSpec,
    valves: CommandsInFlight,
}

impl ForcePredictor {
    pub fn new(spec: PredictionSpec) -> ForcePredictor {
        ForcePredictor { spec, valves: CommandsInFlight::new(spec.dead_time_cycles, spec.valve_time_constant_s, spec.period_s) }
    }

    /// x3 at the time a command sent now starts acting, N: the measured `x3_n` plus what the
    /// commands in flight add through the valve's lag, with P(x, t) (`p_term_n_per_s`) held and
    /// `gain_n_per_s_v(sign)` the input gain for the valve output's sign.
    pub fn predict_n(&self, x3_n: f64, p_term_n_per_s: f64, gain_n_per_s_v: impl Fn(bool) -> f64) -> f64 {
        let ts = self.spec.period_s;
        let mut x3 = x3_n;
        let mut valve = self.valves.valve_v();
        for u in self.valves.next_first() {
            let integral = self.valves.period_integral_v_s(valve, u);
            x3 += ts * p_term_n_per_s + gain_n_per_s_v(integral > 0.0) * integral;
            valve = self.valves.after_period_v(valve, u);
        }
        x3
    }

    /// Records the command sent this cycle; the oldest in flight acts over the coming period.
    pub fn record(&mut self, u_v: f64) {
        self.valves.record(u_v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_dead_time_the_prediction_is_the_measurement() {
        let p = ForcePredictor::new(PredictionSpec { dead_time_cycles: 0, valve_time_constant_s: 0.003, period_s: 1e-3 });
        assert_eq!(p.predict_n(12.0, 500.0, |_| 2000.0), 12.0);
    }

    #[test]
    fn a_command_in_flight_adds_its_force_over_the_dead_time() {
        // No lag, two periods: the two commands in flight act for one period each.
        let spec = PredictionSpec { dead_time_cycles: 2, valve_time_constant_s: 0.0, period_s: 1e-3 };
        let mut p = ForcePredictor::new(spec);
        p.record(0.5);
        p.record(-0.25);
        let predicted = p.predict_n(10.0, 100.0, |up| if up { 2000.0 } else { 1000.0 });
        let expected = 10.0 + 2.0 * 1e-3 * 100.0 + 2000.0 * 0.5e-3 + 1000.0 * -0.25e-3;
        assert!((predicted - expected).abs() < 1e-12, "{predicted} vs {expected}");
    }

    #[test]
    fn the_lag_model_follows_a_step_exactly() {
        let spec = PredictionSpec { dead_time_cycles: 1, valve_time_constant_s: 0.003, period_s: 1e-3 };
        let mut p = ForcePredictor::new(spec);
        for _ in 0..3 {
            p.record(1.0);
        }
        // The step reached the valve two periods ago: 1 - e^(-2 Ts/τ).
        let expected = 1.0 - (-2e-3f64 / 0.003).exp();
        assert!((p.valves.valve_v() - expected).abs() < 1e-12, "{} vs {expected}", p.valves.valve_v());
        // Over the coming period it moves on toward 1: ∫ = Ts - (1 - v) τ (1 - e^(-Ts/τ)).
        let predicted = p.predict_n(0.0, 0.0, |_| 1.0);
        let integral = 1e-3 - (1.0 - expected) * 0.003 * (1.0 - (-1e-3f64 / 0.003).exp());
        assert!((predicted - integral).abs() < 1e-12, "{predicted} vs {integral}");
    }

    #[test]
    fn a_non_finite_command_is_recorded_as_neutral() {
        let mut p = ForcePredictor::new(PredictionSpec { dead_time_cycles: 1, valve_time_constant_s: 0.0, period_s: 1e-3 });
        p.record(f64::NAN);
        assert!(p.predict_n(1.0, 0.0, |_| 1000.0).is_finite());
    }
}
