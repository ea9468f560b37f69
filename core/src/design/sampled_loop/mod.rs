//! The linearised sampled loop: plant, valve lag, dead time, estimator, observer and MSS law
//! about an operating point, as one matrix z_{k+1} = A z_k whose eigenvalues say whether the
//! loop limit-cycles there.
//!
//! The linearisation holds the pressures (so B and the pneumatic stiffness) at their operating
//! values and regulates to a fixed reference. Friction is linearised in one of two regimes:
//! presliding (the bristles a spring σ0, damping σ1 + σ2) or sliding (bristles decaying at
//! a = σ0 |v| / q(v), plant and observer alike). Each cycle follows the order of
//! [`crate::simulation::closed_loop::ClosedLoop::step`]: measure at t_k, estimate, observe, command, then
//! the plant moves over [t_k, t_k + Ts) under the command that leaves the dead time.
//!
//! What the loop is (rates, operating point, spec) is here; how its matrix is assembled, state
//! by state, is in `builder`.

mod builder;
mod spec;

use nalgebra::DMatrix;

use self::builder::Builder;
pub use self::spec::{LoopSpec, OperatingPoint};

pub use crate::config::params::design::LoopRates;

impl LoopRates {
    /// The rates of designed gains, with the observer gain `tau_z_per_s` (0 for plain MSS).
    pub fn from_gains(g: &crate::control::gains::MssGains, tau_z_per_s: f64) -> LoopRates {
        LoopRates {
            r1_per_s: g.tau1_m_s / g.theta1_m,
            r2_n_s_per_m: g.tau2_n / g.theta2_m_s,
            r3_per_s: g.tau3_n_per_s / g.theta3_n,
            tau_z_per_s,
        }
    }
}

impl LoopSpec {
    /// The closed-loop matrix at `point`, with the plant's B scaled by `gain_scale` (1 = nominal).
    pub fn matrix(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> DMatrix<f64> {
        Builder::new(self, point).matrix(self, rates, point, gain_scale)
    }

    /// Largest |z| of the loop's poles at `point`.
    pub fn pole_radius(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64) -> f64 {
        self.pole_radii(rates, point, gain_scale, 0.0)[0]
    }

    /// [largest |z| of all poles, largest |z| of the poles faster than `fast_per_s`] at `point`:
    /// a pole z is fast when |ln z| / Ts >= `fast_per_s` (a slow real pole near 1, such as the
    /// observer's integral action, is not; an oscillating mode near the unit circle is).
    pub fn pole_radii(&self, rates: &LoopRates, point: &OperatingPoint, gain_scale: f64, fast_per_s: f64) -> [f64; 2] {
        let m = self.matrix(rates, point, gain_scale);
        let (mut all, mut fast) = (0.0f64, 0.0f64);
        for z in m.complex_eigenvalues().iter() {
            let r = z.norm();
            all = all.max(r);
            if z.ln().norm() >= fast_per_s * self.period_s {
                fast = fast.max(r);
            }
        }
        let finite = |r: f64| if r.is_finite() { r } else { f64::INFINITY };
        [finite(all), finite(fast)]
    }
}


#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, SensorProfile};
    use crate::config::params::Params;

    fn spec_of(edit: impl FnOnce(&mut Config)) -> LoopSpec {
        let mut c = Config::default();
        edit(&mut c);
        let p = Params::designed(&c).expect("valid");
        LoopSpec::new(&p, 2028.6)
    }

    fn mid(extending: bool) -> OperatingPoint {
        OperatingPoint { x_m: 0.15, p1_pa: 2.5e5, p2_pa: 2.97e5, extending, bristle_decay_per_s: 0.0 }
    }

    #[test]
    fn a_first_order_force_loop_has_its_pole_where_the_sampled_integrator_puts_it() {
        // Measured velocity, no lag, no dead time, plain MSS, only the force loop acting
        // (r1 = r2 = 0): F_{k+1} - F_k = -Ts r3 F_k... plus the mechanics, whose poles are
        // slower. The force pole is 1 - r3 Ts (the plant's force integrates u exactly).
        let spec = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: 300.0, tau_z_per_s: 0.0 };
        let m = spec.matrix(&rates, &mid(true), 1.0);
        let eig = m.complex_eigenvalues();
        let ts = spec.period_s;
        let expected = 1.0 - 300.0 * ts;
        // With Kp cancelled by the law and the mechanics decoupled from F's own loop, one
        // eigenvalue sits at 1 - r3 Ts to within the coupling through v.
        assert!(eig.iter().any(|z| (z.re - expected).abs() < 0.02 && z.im.abs() < 0.02), "{eig:?} vs {expected}");
    }

    #[test]
    fn the_sampled_integrator_loses_stability_at_a_per_sample_gain_of_two() {
        // Force loop alone with no delay: stable below r3 Ts = 2, unstable above.
        let spec = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let ts = spec.period_s;
        let at = |gain: f64| {
            let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: gain / ts, tau_z_per_s: 0.0 };
            spec.pole_radius(&rates, &mid(true), 1.0)
        };
        assert!(at(1.9) < 1.0, "{}", at(1.9));
        assert!(at(2.1) > 1.0, "{}", at(2.1));
    }

    #[test]
    fn lag_and_dead_time_lower_the_gain_the_loop_tolerates() {
        let ideal = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
        });
        let rig = spec_of(|c| {
            c.controller.kind = crate::config::ControllerKind::Mss;
            c.controller.input_gain = Some(crate::config::InputGainChoice::State);
            c.sensors.profile = SensorProfile::Rig;
            c.sensors.velocity_measured = Some(true);
        });
        let rates = LoopRates { r1_per_s: 0.0, r2_n_s_per_m: 0.0, r3_per_s: 1.0 / ideal.period_s, tau_z_per_s: 0.0 };
        assert!(ideal.pole_radius(&rates, &mid(true), 1.0) < 1.0);
        assert!(rig.pole_radius(&rates, &mid(true), 1.0) > 1.0);
    }
}
