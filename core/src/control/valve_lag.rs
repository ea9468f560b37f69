//! The valves as the law's designer models them: the commands sent and not yet acting (the dead
//! time, whole periods) and the valve's first-order lag behind the command that acts. The force
//! prediction ([`crate::control::prediction`]) and the supply estimate
//! ([`crate::control::supply_estimate`]) both need the valve output the commands make.

use std::collections::VecDeque;

use crate::control::prediction::PredictionSpec;
use crate::control::safe_command;

#[derive(Debug, Clone, PartialEq)]
pub struct CommandsInFlight {
    period_s: f64,
    /// e^(-Ts/τ): how much of the valve's lag is left after a period (0 without lag).
    decay: f64,
    /// ∫ over a period of the valve's output, per unit of (start - input): τ (1 - e^(-Ts/τ)), s.
    carry_s: f64,
    /// Commands sent and not yet acting, newest first, V (u, not u1/u2).
    in_flight_v: VecDeque<f64>,
    /// The modelled valve output now, V.
    valve_v: f64,
}

impl CommandsInFlight {
    pub fn new(dead_time_cycles: usize, valve_time_constant_s: f64, period_s: f64) -> CommandsInFlight {
        let lag = PredictionSpec { dead_time_cycles, valve_time_constant_s, period_s };
        CommandsInFlight {
            period_s,
            decay: lag.lag_decay(),
            carry_s: lag.lag_carry_s(),
            in_flight_v: VecDeque::from(vec![0.0; dead_time_cycles]),
            valve_v: 0.0,
        }
    }

    /// The modelled valve output now, V.
    pub fn valve_v(&self) -> f64 {
        self.valve_v
    }

    /// The commands in flight, the next to act first, V.
    pub fn next_first(&self) -> impl Iterator<Item = f64> + '_ {
        self.in_flight_v.iter().rev().copied()
    }

    /// ∫ of the valve's output over a period that starts at `valve_v` with `u_v` acting, V s.
    pub fn period_integral_v_s(&self, valve_v: f64, u_v: f64) -> f64 {
        self.period_s * u_v + (valve_v - u_v) * self.carry_s
    }

    /// The valve's output a period after `valve_v` with `u_v` acting, V.
    pub fn after_period_v(&self, valve_v: f64, u_v: f64) -> f64 {
        u_v + (valve_v - u_v) * self.decay
    }

    /// Records the command sent this cycle; the oldest in flight acts over the coming period.
    /// Returns the valve's mean output over that period, V.
    pub fn record(&mut self, u_v: f64) -> f64 {
        // The law applies `safe_command` before recording; a caller that does not gets the same rule.
        let u_v = if safe_command::is_finite(u_v) { u_v } else { safe_command::SAFE_U_V };
        self.in_flight_v.push_front(u_v);
        let acting = self.in_flight_v.pop_back().unwrap_or(u_v);
        let mean_v = self.period_integral_v_s(self.valve_v, acting) / self.period_s;
        self.valve_v = self.after_period_v(self.valve_v, acting);
        mean_v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_reaches_the_valve_after_the_dead_time_through_the_lag() {
        let mut c = CommandsInFlight::new(2, 0.003, 1e-3);
        assert_eq!((c.record(1.0), c.record(1.0)), (0.0, 0.0));
        let mean = c.record(1.0);
        let expected_mean = (1e-3 - 0.003 * (1.0 - (-1e-3f64 / 0.003).exp())) / 1e-3;
        assert!((mean - expected_mean).abs() < 1e-12, "{mean} vs {expected_mean}");
        assert!((c.valve_v() - (1.0 - (-1e-3f64 / 0.003).exp())).abs() < 1e-12);
        assert!(c.record(f64::NAN).is_finite());
    }
}
