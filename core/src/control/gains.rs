//! Gain design of the MSS controller (Eqs. 16-21, 31-32, 36; the paper's typos corrected as in
//! docs/design.md §4).

use crate::config::{GainDesign, GainProfile};
use crate::model::friction::LugreModel;
use crate::control::input_gain::InputGain;
use crate::config::params::{ControllerSetup, Rig};
use crate::trajectory::TrajectoryBounds;

/// Every designed quantity, so the report can show where the gains come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MssGains {
    /// τ1, m/s.
    pub tau1_m_s: f64,
    /// τ2, N.
    pub tau2_n: f64,
    /// τ3, N/s.
    pub tau3_n_per_s: f64,
    /// B̂, N/(s V).
    pub b_hat_n_per_s_v: f64,
    pub theta1_m: f64,
    pub theta2_m_s: f64,
    pub theta3_n: f64,
    /// B_min, B_max of Eq. (19) with the continuous choked β, N/(s V).
    pub b_min_n_per_s_v: f64,
    pub b_max_n_per_s_v: f64,
    /// λ = sqrt(B_max / B_min).
    pub lambda: f64,
    /// α3 of Eq. (17), N/s.
    pub alpha3_n_per_s: f64,
    /// ẋ3d1max of Eq. (32), N/s.
    pub x3d1_dot_max_n_per_s: f64,
    /// τ3 as the paper's rule gives it, N/s (whatever the profile uses).
    pub tau3_paper_n_per_s: f64,
}

/// Designs the gains for a trajectory with derivative bounds `bounds`.
pub fn design(setup: &ControllerSetup, rig: &Rig, friction: &LugreModel, bounds: &TrajectoryBounds) -> MssGains {
    let (m_min, m_max) = (setup.mass_min_kg, setup.mass_max_kg);
    let gas = &rig.gas;
    let k = gas.heat_ratio;
    let (ps, patm) = (rig.supply_pressure_pa, rig.atmosphere_pa);
    let (a1, a2) = (rig.area1_m2, rig.area2_m2);
    let (v10, v20) = (rig.dead_volume1_m3, rig.dead_volume2_m3);

    let tau1 = setup.theta2_m_s + setup.gamma1_m_s;
    let f_st = friction.max_static_force_n();
    let tau2 = m_max * (setup.theta3_n / m_min + 2.0 * f_st / m_min + setup.gamma2_n_per_kg);
    let alpha3 = k * ps * setup.alpha1_m_s * (a1 * a1 / v10 + a2 * a2 / v20);
    let (r1, r2) = (tau1 / setup.theta1_m, tau2 / setup.theta2_m_s);
    let x2d_dot_max = bounds.max_a_m_s2 + r1 * (setup.alpha1_m_s + bounds.max_v_m_s);
    let x3d1_dot_max = m_max * bounds.max_j_m_s3
        + m_max * r1 * bounds.max_a_m_s2
        + r2 * x2d_dot_max
        + (m_max * r1 + r2) * (ps * a1 - patm * a2) / m_min;
    let input_gain = InputGain::new(rig);
    let (b_min, b_max) = (input_gain.min_n_per_s_v, input_gain.max_n_per_s_v);
    let lambda = (b_max / b_min).sqrt();
    let tau3_paper = ((1.0 + lambda) * alpha3 + (1.0 + lambda) * x3d1_dot_max + setup.gamma3_n_per_s) / lambda;
    let tau3_profile = match setup.profile {
        GainProfile::Paper => tau3_paper,
        GainProfile::Tuned | GainProfile::Auto => 1000.0 * setup.theta3_n,
    };
    // auto: the rates of the delay-aware design (crate::design), the paper's θ kept.
    let auto = match (setup.profile, &setup.auto) {
        (GainProfile::Auto, Some(a)) => Some(a.rates),
        _ => None,
    };
    let tau1 = auto.map_or(tau1, |r| r.r1_per_s * setup.theta1_m);
    let tau2 = auto.map_or(tau2, |r| r.r2_n_s_per_m * setup.theta2_m_s);
    let tau3_profile = auto.map_or(tau3_profile, |r| r.r3_per_s * setup.theta3_n);
    let designed = setup.gain_design == GainDesign::Paper;
    let pick = |explicit: Option<f64>, rule: f64| explicit.unwrap_or(if designed { rule } else { f64::NAN });
    MssGains {
        tau1_m_s: pick(setup.tau1_m_s, tau1),
        tau2_n: pick(setup.tau2_n, tau2),
        tau3_n_per_s: pick(setup.tau3_n_per_s, tau3_profile),
        b_hat_n_per_s_v: pick(setup.b_hat_n_per_s_v, input_gain.geometric_mean_n_per_s_v()),
        theta1_m: setup.theta1_m,
        theta2_m_s: setup.theta2_m_s,
        theta3_n: setup.theta3_n,
        b_min_n_per_s_v: b_min,
        b_max_n_per_s_v: b_max,
        lambda,
        alpha3_n_per_s: alpha3,
        x3d1_dot_max_n_per_s: x3d1_dot_max,
        tau3_paper_n_per_s: tau3_paper,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::params::Params;
    use crate::trajectory::Trajectory;

    #[test]
    fn paper_gains_match_hand_computation() {
        let mut c = Config::default();
        c.controller.profile = GainProfile::Paper;
        let p = Params::designed(&c).expect("valid");
        let t = Trajectory::parse("step:0.25").expect("ok");
        let g = design(&p.controller, &p.rig, &p.friction, &t.bounds());
        assert!((g.tau1_m_s - 0.11).abs() < 1e-12);
        assert!((g.tau2_n - 61.0).abs() < 1e-9);
        assert!((g.b_max_n_per_s_v / 76_590.0 - 1.0).abs() < 2e-3, "{}", g.b_max_n_per_s_v);
        assert!((g.b_min_n_per_s_v / 53.59 - 1.0).abs() < 2e-3, "{}", g.b_min_n_per_s_v);
        assert!((g.lambda - 37.8).abs() < 0.1);
        // τ3/θ3 · Ts ≈ 1500 at 1.16 ms: the command is a sampled relay.
        let ratio = g.tau3_n_per_s / g.theta3_n * 1.16e-3;
        assert!((1300.0..1700.0).contains(&ratio), "{ratio}");
        let mut tuned_config = Config::default();
        tuned_config.controller.profile = GainProfile::Tuned;
        let tuned = design(&Params::designed(&tuned_config).expect("ok").controller, &p.rig, &p.friction, &t.bounds());
        assert_eq!(tuned.tau3_n_per_s, 500.0);
    }
}
