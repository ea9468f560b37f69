//! The force loop of the break-away tests: u = (Ḟ_d + k_F (F_d - x3) - P(x, p1, p2, v̂)) /
//! B(x, p1, p2, sign), with the input gain functions of the MSS law and no position feedback.
//!
//! Why not the position loop: under plain MSS the delay-limited loop is a soft spring whose
//! noise dithers the piston at 3-35 mm/s, which relaxes the bristles and lowers the break-away;
//! a slow loop on the measured force leaves 0.05-0.2 mm/s. v̂ is a position difference over
//! [`VELOCITY_WINDOW_S`] (the Kalman filter's velocity carries its model's friction).
//!
//! A ramp ends at the slip (|v̂| over [`SLIP_VELOCITY_M_S`], or [`SLIP_TRAVEL_M`] from where the
//! test began, or the piston within [`STROKE_MARGIN_M`] of an end): from then on F_d = 0 until
//! the test's slot ends. The latch is the loop's only memory besides the position window.

use std::collections::VecDeque;

use crate::control::input_gain::InputGain;
use crate::control::safe_command::{self, CommandLimit};
use crate::control::ControlOutput;
use crate::estimation::estimator::StateEstimate;
use crate::trajectory::breakaway_plan::ForceTest;
use crate::model::gas::VALVE_NEUTRAL_V;
use crate::config::params::Rig;
use crate::trajectory::ReferenceSample;

/// k_F, 1/s.
pub const FORCE_GAIN_PER_S: f64 = 10.0;
/// The window of the position difference v̂, s.
pub const VELOCITY_WINDOW_S: f64 = 0.06;
/// A ramp slips when |v̂| exceeds this, m/s ...
pub const SLIP_VELOCITY_M_S: f64 = 0.03;
/// ... or the piston has moved this far from where the test began, m ...
pub const SLIP_TRAVEL_M: f64 = 0.02;
/// ... or it is this close to an end of the stroke, m.
pub const STROKE_MARGIN_M: f64 = 0.02;

/// What the force loop produced in a cycle, besides the command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceStep {
    pub control: ControlOutput,
    /// The ramp has slipped (F_d = 0 for the rest of the test).
    pub slipped: bool,
    /// v̂, m/s.
    pub velocity_m_s: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ForceLoop {
    input_gain: InputGain,
    /// The model's mass (the trace's M; this loop has no inertial term), kg.
    mass_kg: f64,
    stroke_m: f64,
    u_limit_v: f64,
    period_s: f64,
    window: VecDeque<f64>,
    window_len: usize,
    /// (test index, position where it began, slipped).
    test: Option<(usize, f64, bool)>,
}

impl ForceLoop {
    pub fn new(rig: &Rig, u_limit_v: f64, period_s: f64) -> ForceLoop {
        let window_len = (VELOCITY_WINDOW_S / period_s).round().max(1.0) as usize;
        ForceLoop { input_gain: InputGain::new(rig), mass_kg: rig.mass_kg, stroke_m: rig.stroke_m, u_limit_v, period_s, window: VecDeque::with_capacity(window_len + 1), window_len, test: None }
    }

    /// Every cycle, in force tests or not: the position window of v̂.
    pub fn observe(&mut self, x1_m: f64) {
        if self.window.len() > self.window_len {
            self.window.pop_front();
        }
        self.window.push_back(x1_m);
    }

    /// v̂ over the window (0 until it is full), m/s.
    pub fn velocity_m_s(&self) -> f64 {
        match (self.window.front(), self.window.back()) {
            (Some(a), Some(b)) if self.window.len() > self.window_len => (b - a) / (self.window_len as f64 * self.period_s),
            _ => 0.0,
        }
    }

    pub fn step(&mut self, test: &ForceTest, r: &ReferenceSample, x: &StateEstimate) -> ForceStep {
        let v_hat = self.velocity_m_s();
        let (_, start_m, slipped) = match self.test {
            Some(t) if t.0 == test.index => t,
            _ => (test.index, x.x1_m, false),
        };
        let near_end = x.x1_m < STROKE_MARGIN_M || x.x1_m > self.stroke_m - STROKE_MARGIN_M;
        let (demand, _) = test.demand();
        let slipped = slipped || (demand != 0.0 && (v_hat.abs() > SLIP_VELOCITY_M_S || (x.x1_m - start_m).abs() > SLIP_TRAVEL_M)) || near_end;
        self.test = Some((test.index, start_m, slipped));
        let (f_d, f_d_rate) = if slipped { (0.0, 0.0) } else { test.demand() };
        let p_term = self.input_gain.pneumatic_term_n_per_s(x.x1_m, x.p1_pa, x.p2_pa, v_hat);
        let s3 = x.x3_n - f_d;
        let numerator = f_d_rate - FORCE_GAIN_PER_S * s3 - p_term;
        let gain = self.input_gain.n_per_s_v(x.x1_m, x.p1_pa, x.p2_pa, numerator > 0.0);
        let u_unsat = numerator / gain;
        let non_finite = !safe_command::is_finite(u_unsat);
        let u = CommandLimit::symmetric(self.u_limit_v).apply(u_unsat);
        let control = ControlOutput {
            s1_m: crate::control::position_surface_m(x.x1_m, r),
            s2_m_s: x.x2_m_s - r.v_m_s,
            s3_n: s3,
            x2d_m_s: r.v_m_s,
            x2d_dot_m_s2: r.a_m_s2,
            x3d_n: f_d,
            x3d1_dot_n_per_s: f_d_rate,
            p_term_n_per_s: p_term,
            input_gain_n_per_s_v: gain,
            supply_hat_pa: self.input_gain.supply_pa(),
            mass_hat_kg: self.mass_kg,
            u_unsat_v: u_unsat,
            u_v: u,
            u1_v: VALVE_NEUTRAL_V + u,
            u2_v: VALVE_NEUTRAL_V - u,
            saturated: !non_finite && u_unsat.abs() > self.u_limit_v,
            non_finite,
            force_test: true,
        };
        ForceStep { control, slipped, velocity_m_s: v_hat }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::Params;
    use crate::config::Config;

    fn test_at(t_in_s: f64) -> ForceTest {
        ForceTest { index: 0, sign: 1.0, rate_n_s: 10.0, force_bound_n: 40.0, t_in_s }
    }

    #[test]
    fn it_pushes_toward_the_demand_and_stops_at_a_slip() {
        let rig = Params::new(&Config::default()).expect("defaults").rig;
        let mut fl = ForceLoop::new(&rig, 2.5, 1e-3);
        let r = ReferenceSample { x_m: 0.15, ..Default::default() };
        let at_rest = StateEstimate { x1_m: 0.15, x2_m_s: 0.0, x3_n: 0.0, p1_pa: 3e5, p2_pa: 3e5, disturbance_hat_n: 0.0, friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f64::NAN, filter_friction: None };
        for _ in 0..100 {
            fl.observe(0.15);
        }
        let s = fl.step(&test_at(2.0), &r, &at_rest);
        assert!(!s.slipped && s.control.x3d_n == 10.0 && s.control.u_v > 0.0 && s.control.force_test, "{s:?}");
        // Above the demand it vents chamber 1.
        let above = fl.step(&test_at(2.0), &r, &StateEstimate { x3_n: 20.0, ..at_rest });
        assert!(above.control.u_v < 0.0);
        // The piston runs away: 30 mm/s over the window is a slip, and F_d stays 0 afterwards.
        for k in 0..=60 {
            fl.observe(0.15 + 1e-3 * f64::from(k) * 0.04);
        }
        let slip = fl.step(&test_at(2.1), &r, &at_rest);
        assert!(slip.slipped && slip.control.x3d_n == 0.0 && slip.velocity_m_s > 0.03, "{slip:?}");
        let later = fl.step(&test_at(2.5), &r, &at_rest);
        assert!(later.slipped && later.control.x3d_n == 0.0);
        // The next test starts afresh.
        for _ in 0..100 {
            fl.observe(0.15);
        }
        let next = fl.step(&ForceTest { index: 1, ..test_at(2.0) }, &r, &at_rest);
        assert!(!next.slipped && next.control.x3d_n == 10.0);
    }

    #[test]
    fn non_finite_inputs_give_a_neutral_command() {
        let rig = Params::new(&Config::default()).expect("defaults").rig;
        let mut fl = ForceLoop::new(&rig, 2.5, 1e-3);
        let r = ReferenceSample { x_m: 0.15, ..Default::default() };
        let x = StateEstimate { x1_m: 0.15, x2_m_s: 0.0, x3_n: f64::NAN, p1_pa: 3e5, p2_pa: 3e5, disturbance_hat_n: 0.0, friction_scale_hat: 1.0, mass_hat_kg: 0.0, supply_pa: f64::NAN, filter_friction: None };
        let s = fl.step(&test_at(2.0), &r, &x);
        assert!(s.control.non_finite && s.control.u_v == 0.0, "{s:?}");
    }
}
