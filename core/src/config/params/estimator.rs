//! The velocity estimator (`auto` resolved, the Kalman tuning defaulted from the sensors) and the
//! friction observer's bound, which the Kalman filter's friction model shares.

use crate::config::validate::{non_negative, positive};
use super::{ParamError, Period, SensorModel};
use crate::config::{Config, EstimatorChoice, GainDefaults, ObserverVelocityChoice};
use crate::model::friction::LugreModel;


/// Tuning of the Kalman filter (`crate::estimation::kalman`), with units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanTuning {
    /// Standard deviation of the position measurement, m.
    pub position_noise_m: f64,
    /// Spectral density of unmodelled acceleration, m/s² per sqrt(Hz).
    pub accel_noise_m_s2: f64,
    /// Spectral density of the disturbance's rate of change, N/s per sqrt(Hz).
    pub disturbance_rate_n_per_s: f64,
}

/// Which estimator runs, resolved from `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorKind {
    Measured,
    Differentiator,
    Kalman,
}

impl std::fmt::Display for EstimatorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EstimatorKind::Measured => "measured",
            EstimatorKind::Differentiator => "differentiator",
            EstimatorKind::Kalman => "kalman",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSetup {
    pub kind: EstimatorKind,
    pub cutoff_hz: f64,
    pub kalman: KalmanTuning,
    /// Some: the Kalman filter takes this LuGre model's friction (on its own velocity estimate,
    /// bounded like the observer's F̂) as a known force, so its d only carries the model error.
    pub kalman_friction: Option<KalmanFriction>,
    /// Some(range, kg): the Kalman filter runs the mass it estimates online within this range
    /// (`controller.adapt_mass`, [`crate::estimation::mass_estimate`]).
    pub mass_range_kg: Option<[f64; 2]>,
    /// Some(noise, m/s per sqrt(Hz)): the Kalman filter carries the friction model's bristle
    /// state (`estimator.kalman_bristle_state`, [`crate::estimation::lugre_kalman`]); only with
    /// the Kalman estimator and its friction model.
    pub bristle_noise_m_s: Option<f64>,
}

impl EstimatorSetup {
    /// F_st and F_cl are scaled online (`controller.adapt_friction`).
    pub fn adapts_friction(&self) -> bool {
        self.kalman_friction.is_some_and(|f| f.scale_range.is_some())
    }
}

/// The friction model inside the Kalman filter (`estimator.kalman_friction_model`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KalmanFriction {
    pub model: LugreModel,
    /// |F| bound, N: the observer's `friction_bound_n`.
    pub bound_n: f64,
    /// Some(range): F_st and F_cl are scaled online within this range
    /// (`controller.adapt_friction`, [`crate::estimation::friction_scale`]).
    pub scale_range: Option<[f64; 2]>,
}

/// The friction observer's settings besides τz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverSetup {
    /// |F̂| is clamped here and ŵ stops integrating outward beyond it, N (infinite: no bound).
    pub friction_bound_n: f64,
    /// `observer.tau_z_per_s` when set, 1/s (None: designed, or the profile's).
    pub explicit_tau_z_per_s: Option<f64>,
    /// The velocity the observer runs on (`observer.velocity`).
    pub velocity: ObserverVelocity,
}

/// `observer.velocity` with its band, validated; what it does is in
/// [`crate::control::observer_velocity`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObserverVelocity {
    /// x̂2, the estimator's velocity: the paper's observer.
    Estimate,
    /// ẋ1d + e · e² / (e² + b²) with e = x̂2 − ẋ1d: the reference's velocity while |e| ≪ b, the
    /// estimate's once |e| ≫ b. `band_m_s` is b, m/s, > 0.
    Blend { band_m_s: f64 },
    /// ẋ1d, the reference's velocity, whatever the piston does.
    Desired,
    /// ẋ1d where the friction map is flat at both velocities, x̂2 where it is not:
    /// x̂2 + λ (ẋ1d − x̂2), λ = exp(−(S(ẋ1d) + S(x̂2)) / `force_n`) when both have the same sign
    /// (0 otherwise), S(v) the Stribeck part of the map, (F_st − F_cl) exp(−(|v|/v_s)^n), N.
    /// `force_n` > 0, N.
    BeyondStribeck { force_n: f64 },
}

pub(super) fn observer(config: &Config) -> Result<ObserverSetup, ParamError> {
    let o = &config.observer;
    let f = &config.friction;
    let physical = f.extend.static_force_n.max(f.retract.static_force_n)
        + f.extend.viscous_n_s_per_m.max(f.retract.viscous_n_s_per_m) * config.controller.alpha1_m_s;
    let friction_bound_n = match o.friction_bound_n {
        Some(v) => positive("observer.friction_bound_n", v)?,
        // The paper's and our first profile keep the unbounded observer, to show what it does.
        None => GainDefaults::of(config.controller.profile).friction_bound_factor.map_or(f64::INFINITY, |k| k * physical),
    };
    let explicit_tau_z_per_s = o.tau_z_per_s.map(|v| non_negative("observer.tau_z_per_s", v)).transpose()?;
    let velocity = match o.velocity.unwrap_or(GainDefaults::of(config.controller.profile).observer_velocity) {
        ObserverVelocityChoice::Estimate => ObserverVelocity::Estimate,
        ObserverVelocityChoice::Blend => ObserverVelocity::Blend { band_m_s: positive("observer.velocity_blend_m_s", o.velocity_blend_m_s)? },
        ObserverVelocityChoice::Desired => ObserverVelocity::Desired,
        ObserverVelocityChoice::BeyondStribeck => ObserverVelocity::BeyondStribeck { force_n: positive("observer.velocity_stribeck_n", o.velocity_stribeck_n)? },
    };
    Ok(ObserverSetup { friction_bound_n, explicit_tau_z_per_s, velocity })
}

pub(super) fn estimator(
    config: &Config,
    sensors: &SensorModel,
    period: Period,
    friction: &LugreModel,
    observer: &ObserverSetup,
) -> Result<EstimatorSetup, ParamError> {
    let e = &config.estimator;
    let nyquist_margin = 0.45 / period.s;
    let cutoff_hz = positive("estimator.cutoff_hz", e.cutoff_hz)?;
    if cutoff_hz >= nyquist_margin {
        return Err(ParamError::new("estimator.cutoff_hz", cutoff_hz, format!("must be < 0.45 / Ts = {nyquist_margin:.1} Hz")));
    }
    let kind = match e.kind {
        EstimatorChoice::Auto if sensors.velocity_measured => EstimatorKind::Measured,
        EstimatorChoice::Auto if GainDefaults::of(config.controller.profile).kalman_estimator => EstimatorKind::Kalman,
        EstimatorChoice::Auto | EstimatorChoice::Differentiator => EstimatorKind::Differentiator,
        EstimatorChoice::Measured if sensors.velocity_measured => EstimatorKind::Measured,
        EstimatorChoice::Kalman => EstimatorKind::Kalman,
        EstimatorChoice::Measured => {
            return Err(ParamError::new(
                "estimator.kind",
                "\"measured\"",
                "needs a velocity measurement, and sensors.velocity_measured is false (the rig profile has none): use \"differentiator\"",
            ))
        }
    };
    let [adc_min_m, adc_max_m] = sensors.position_adc_m;
    let adc_step_m = if sensors.adc_bits == 0 { 0.0 } else { (adc_max_m - adc_min_m) / ((1u64 << sensors.adc_bits) - 1) as f64 };
    let sensor_noise_m = (sensors.position_noise_m.powi(2) + adc_step_m.powi(2) / 12.0).sqrt().max(1e-6);
    let with_friction = e.kalman_friction_model.unwrap_or(GainDefaults::of(config.controller.profile).kalman_friction_model);
    let kalman_friction = with_friction.then_some(KalmanFriction { model: *friction, bound_n: observer.friction_bound_n, scale_range: None });
    let with_bristle = match e.kalman_bristle_state {
        Some(true) if !with_friction => {
            return Err(ParamError::new(
                "estimator.kalman_bristle_state",
                "true",
                "needs the filter's friction model: set estimator.kalman_friction_model = true (or leave it to the profile auto)",
            ))
        }
        Some(on) => on,
        None => with_friction && GainDefaults::of(config.controller.profile).kalman_bristle_state,
    };
    let bristle_noise_m_s = positive("estimator.kalman_bristle_noise_m_s", e.kalman_bristle_noise_m_s)?;
    let bristle_noise_m_s = (with_bristle && kind == EstimatorKind::Kalman).then_some(bristle_noise_m_s);
    // With the friction model d is only the model error and the force is known to the pressure
    // noise; without, d is all the friction and must move as fast as it does at a reversal.
    // With the bristle state the model's friction follows the measured motion, so the filter
    // can trust its model more: a slower d̂ and less unmodelled acceleration measured best on
    // the slow moves (a 2 mm/s trapezoid 1.0 mm against 1.5-5 mm for 3× either).
    let (accel_default, disturbance_default) = match (with_friction, bristle_noise_m_s.is_some()) {
        (true, true) => (0.003, 1.0),
        (true, false) => (0.03, 3.0),
        (false, _) => (1.0, 300.0),
    };
    let kalman = KalmanTuning {
        position_noise_m: match e.kalman_position_noise_m {
            Some(v) => positive("estimator.kalman_position_noise_m", v)?,
            None => sensor_noise_m,
        },
        accel_noise_m_s2: positive("estimator.kalman_accel_noise_m_s2", e.kalman_accel_noise_m_s2.unwrap_or(accel_default))?,
        disturbance_rate_n_per_s: positive(
            "estimator.kalman_disturbance_rate_n_per_s",
            e.kalman_disturbance_rate_n_per_s.unwrap_or(disturbance_default),
        )?,
    };
    Ok(EstimatorSetup { kind, cutoff_hz, kalman, kalman_friction, mass_range_kg: None, bristle_noise_m_s })
}
