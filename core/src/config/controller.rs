//! Estimation and control: the estimator, the friction observer and the controller.

use serde::{Deserialize, Serialize};

/// Which state estimator runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EstimatorChoice {
    /// `measured` where a velocity is measured; otherwise `kalman` for the `auto` gain profile
    /// (it measured best on the rig stand-in) and `differentiator` (the paper's) for the others.
    Auto,
    Measured,
    Differentiator,
    /// Kalman filter on [x, v, d] driven by the measured force (ours; not in the paper).
    Kalman,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EstimatorConfig {
    pub kind: EstimatorChoice,
    /// Cut-off of the differentiator's 2nd-order Butterworth low-pass, Hz (below half the sample rate).
    pub cutoff_hz: f64,
    /// Kalman: position measurement noise (1σ), m (default: the sensor noise and ADC step combined, at least 1 µm).
    pub kalman_position_noise_m: Option<f64>,
    /// Kalman: unmodelled acceleration, m/s² per sqrt(Hz) (default 0.003 with the bristle
    /// state, 0.03 with the friction model alone, about twice what the rig stand-in's pressure
    /// noise puts on M v̇; 1.0 without).
    pub kalman_accel_noise_m_s2: Option<f64>,
    /// Kalman: rate of change of the disturbance force, N/s per sqrt(Hz) (default 1 with the
    /// bristle state, 3 with the friction model alone, where d is only the model error; 300
    /// without, where d is all the friction).
    pub kalman_disturbance_rate_n_per_s: Option<f64>,
    /// Kalman: take the LuGre model's friction, on the filter's own velocity, as a known force,
    /// so d carries only the model error. auto: true, tuned/paper: false.
    pub kalman_friction_model: Option<bool>,
    /// Kalman: carry the friction model's bristle state w in the filter (an extended Kalman
    /// filter on [x, v, w, d], `crate::estimation::lugre_kalman`), corrected by the position
    /// like the rest, instead of running the model open-loop on the filter's velocity; the
    /// compensator then runs on that filter's friction below the Stribeck velocity. Needs the
    /// friction model. auto: true with the friction model, tuned/paper: false.
    pub kalman_bristle_state: Option<bool>,
    /// Kalman with the bristle state: the bristle rate's unmodelled part, m/s per sqrt(Hz), > 0.
    pub kalman_bristle_noise_m_s: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            kind: EstimatorChoice::Auto,
            cutoff_hz: 30.0,
            kalman_position_noise_m: None,
            kalman_accel_noise_m_s2: None,
            kalman_disturbance_rate_n_per_s: None,
            kalman_friction_model: None,
            kalman_bristle_state: None,
            kalman_bristle_noise_m_s: 1e-5,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverConfig {
    /// Observer gain τz, 1/s (Eq. 26). auto: designed, tuned: 50, paper: 5000.
    pub tau_z_per_s: Option<f64>,
    /// auto: κ in σ0 τz = κ (τ1/θ1)² τ2/θ2, the observer's integral action tied to the position loop.
    pub auto_integral_ratio: f64,
    /// Bound on |F̂|, N: F̂ is clamped and ŵ stops integrating beyond it (anti-windup).
    /// auto: 2 × (max F_st + max σ2 alpha1_m_s), tuned/paper: none.
    pub friction_bound_n: Option<f64>,
    /// The velocity the observer runs on: the estimate x̂2 (the paper's), the reference's ẋ1d,
    /// or a blend of the two. auto: beyond_stribeck, tuned/paper: estimate.
    pub velocity: Option<ObserverVelocityChoice>,
    /// b of the blend, m/s: the reference's velocity while |x̂2 − ẋ1d| ≪ b, the estimate's
    /// once |x̂2 − ẋ1d| ≫ b.
    pub velocity_blend_m_s: f64,
    /// The Stribeck force of `beyond_stribeck`, N: ẋ1d where the Stribeck part of the map at
    /// ẋ1d and x̂2 together is well below it.
    pub velocity_stribeck_n: f64,
}

impl Default for ObserverConfig {
    fn default() -> Self {
        ObserverConfig { tau_z_per_s: None, auto_integral_ratio: 0.05, friction_bound_n: None, velocity: None, velocity_blend_m_s: 0.001, velocity_stribeck_n: 0.05 }
    }
}

/// `observer.velocity`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObserverVelocityChoice {
    /// x̂2, the estimator's velocity (Eq. 26 as the paper runs it).
    Estimate,
    /// The reference's velocity where the estimate agrees with it within `velocity_blend_m_s`.
    Blend,
    /// ẋ1d, the reference's velocity.
    Desired,
    /// ẋ1d where the friction map is flat at both velocities (beyond its Stribeck part), x̂2
    /// where it is not.
    BeyondStribeck,
}

/// Plain MSS or MSS with the LuGre friction compensator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    Mss,
    Lugre,
}

/// Gain profile: designed for the loop's delays, the paper's literal values, or our first tuning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GainProfile {
    /// Rates chosen from the loop's delays so that the linearised sampled loop is stable with
    /// margin over the whole stroke (`crate::design`); B(x, p, sign u) instead of B̂.
    Auto,
    /// τ3 from Eq. (36) as printed, τz = 5000.
    Paper,
    /// τ3/θ3 = 1000, τz = 50.
    Tuned,
}

/// What the MSS law divides by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputGainChoice {
    /// The constant B̂ = sqrt(B_min B_max) of the paper (Eq. 20).
    Constant,
    /// B(x, p1, p2, sign u) of Eq. (15) from the measured position and pressures.
    State,
}

/// How τ1, τ2, τ3 and B̂ are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GainDesign {
    /// From the paper's design rules (Eqs. 16-21, 31-32, 36); any of tau1/tau2/tau3/b_hat set overrides.
    Paper,
    /// tau1, tau2, tau3 and b_hat all given.
    Explicit,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    pub profile: GainProfile,
    pub gain_design: GainDesign,
    /// Boundary layer of s1, θ1, m.
    pub theta1_m: f64,
    /// Boundary layer of s2, θ2, m/s.
    pub theta2_m_s: f64,
    /// Boundary layer of s3, θ3, N.
    pub theta3_n: f64,
    /// γ1 of τ1 = θ2 + γ1, m/s.
    pub gamma1_m_s: f64,
    /// γ2 of τ2, N/kg.
    pub gamma2_n_per_kg: f64,
    /// γ3 of τ3, N/s.
    pub gamma3_n_per_s: f64,
    /// Bound on the piston velocity α1, m/s.
    pub alpha1_m_s: f64,
    /// Lower bound of the moving mass, kg (default: rig.mass_kg).
    pub mass_min_kg: Option<f64>,
    /// Upper bound of the moving mass, kg (default: rig.mass_kg).
    pub mass_max_kg: Option<f64>,
    /// τ1, m/s (default: designed).
    pub tau1_m_s: Option<f64>,
    /// τ2, N (default: designed).
    pub tau2_n: Option<f64>,
    /// τ3, N/s (default: designed; tuned profile: 1000 θ3).
    pub tau3_n_per_s: Option<f64>,
    /// Nominal input gain B̂, N/(s V) (default: sqrt(B_min B_max)).
    pub b_hat_n_per_s_v: Option<f64>,
    /// Saturation of u, V (u1 = 2.5 + u, u2 = 2.5 - u), in (0, 2.5].
    pub u_limit_v: f64,
    /// Divide by the constant B̂ or by B(x, p, sign u). auto: state, tuned/paper: constant.
    pub input_gain: Option<InputGainChoice>,
    /// Feed the friction estimate's part of ẋ3d forward. auto: true, tuned/paper: false.
    pub friction_feedforward: Option<bool>,
    /// Add the Kalman filter's d̂ (its friction model's error) to F̂. auto: true with kind "lugre", tuned/paper: false.
    pub disturbance_compensation: Option<bool>,
    /// s3 compares x3d with the force predicted over the valves' dead time from the commands
    /// already sent (a Smith predictor) instead of the force measured now.
    pub force_prediction: bool,
    /// λ, in [0, 1]: the law cancels the chambers' compression P(x, p, v) at the velocity
    /// v = λ x̂2 + (1 − λ) x2d (x2d within θ2 of x̂2), the estimate's share against the first
    /// surface's desired velocity. auto: 0.2 with valve lag or dead time, else 1, tuned/paper: 1.
    pub pneumatic_estimate_weight: Option<f64>,
    /// Estimate the supply pressure online from the chamber pressures and use it in B(x, p, sign u)
    /// (the constant B̂ of tuned/paper has no supply in it). auto: true, tuned/paper: false.
    pub adapt_supply: Option<bool>,
    /// Estimate the moving mass online from the Kalman filter's d̂ and use it as the law's M
    /// (needs the Kalman estimator). auto: true, tuned/paper: false.
    pub adapt_mass: Option<bool>,
    /// Estimate the scale of F_st and F_cl online from the Kalman filter's d̂ and run both LuGre
    /// models (the filter's and the observer's) with it (needs the Kalman estimator and its
    /// friction model). auto: true, tuned/paper: false.
    pub adapt_friction: Option<bool>,
    /// auto: (τ2/θ2) / (M τ1/θ1), the velocity loop's rate over the position loop's.
    pub auto_velocity_ratio: f64,
    /// auto: (τ3/θ3) / (τ1/θ1), the force loop's rate over the position loop's.
    pub auto_force_ratio: f64,
    /// auto: gain margin kept over the whole stroke (the loop stays stable with B × g and B / g),
    /// >= 1 (1: none; the default keeps a delay margin instead, see `auto_delay_margin_cycles`).
    pub auto_gain_margin: f64,
    /// auto: the loop stays stable with this many more periods of dead time than the model's.
    pub auto_delay_margin_cycles: u32,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            kind: ControllerKind::Lugre,
            profile: GainProfile::Auto,
            gain_design: GainDesign::Paper,
            theta1_m: 0.002,
            theta2_m_s: 0.1,
            theta3_n: 0.5,
            gamma1_m_s: 0.01,
            gamma2_n_per_kg: 1.0,
            gamma3_n_per_s: 1.0,
            alpha1_m_s: 1.0,
            mass_min_kg: None,
            mass_max_kg: None,
            tau1_m_s: None,
            tau2_n: None,
            tau3_n_per_s: None,
            b_hat_n_per_s_v: None,
            u_limit_v: 2.5,
            input_gain: None,
            friction_feedforward: None,
            disturbance_compensation: None,
            force_prediction: false,
            pneumatic_estimate_weight: None,
            adapt_supply: None,
            adapt_mass: None,
            adapt_friction: None,
            auto_velocity_ratio: 4.0,
            auto_force_ratio: 7.0,
            auto_gain_margin: 1.0,
            auto_delay_margin_cycles: 1,
        }
    }
}
