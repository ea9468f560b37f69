//! State estimators: measured position and pressures → x1, x2, x3 = p1 A1 - p2 A2.

use crate::model::friction::{LugreObserver, StribeckShape};
use crate::estimation::friction_scale::{FrictionScaleEstimator, MIN_SPEED_M_S};
use crate::estimation::kalman::KalmanVelocity;
use crate::estimation::lugre_kalman::{LugreKalman, LugreKalmanEstimate};
use crate::estimation::mass_estimate::MassEstimator;
use crate::config::params::{EstimatorKind, EstimatorSetup, Rig};
use crate::model::sensor::SensorReading;

/// The controller's view of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateEstimate {
    /// x1: position, m.
    pub x1_m: f64,
    /// x2: velocity, m/s.
    pub x2_m_s: f64,
    /// x3 = p1 A1 - p2 A2: pneumatic force, N.
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    /// The Kalman filter's disturbance d̂ (M v̇ = x3 - F_model - d: friction, or with the filter's
    /// friction model only that model's error), N; 0 from the other estimators.
    pub disturbance_hat_n: f64,
    /// θ̂_F: the scale of F_st and F_cl the friction models run with (1: the model's).
    pub friction_scale_hat: f64,
    /// M̂: the mass estimated online with `controller.adapt_mass`, which the law runs, kg (the
    /// model's when not estimated; 0 in a default estimate: none).
    pub mass_hat_kg: f64,
    /// The measured supply pressure, Pa absolute; NaN where none is measured.
    pub supply_pa: f64,
    /// The bristle-state filter's friction (`estimator.kalman_bristle_state`), which the
    /// compensator takes where the map is steep; None without that filter.
    pub filter_friction: Option<FilterFriction>,
}

/// The friction of the estimator's bristle-state filter at its estimate, before this cycle's
/// θ̂_F and M̂ are applied to it (they act from the next cycle on). Two are equal when their
/// values are: the cached shape is not compared.
#[derive(Debug, Clone, Copy)]
pub struct FilterFriction {
    /// F_fr(v̂, ŵ), N.
    pub friction_n: f64,
    /// ŵ, m.
    pub bristle_m: f64,
    /// dŵ/dt, m/s.
    pub bristle_rate_m_s: f64,
    /// The Stribeck shape of the filter's model at v̂, as the estimator evaluated it: a cache the
    /// compensator reuses in the offline loop. It does not travel in a sample (None after one),
    /// and where it is None the compensator evaluates the curve itself, to the same bits.
    pub shape_at_velocity: Option<StribeckShape>,
}

impl PartialEq for FilterFriction {
    fn eq(&self, other: &FilterFriction) -> bool {
        self.friction_n == other.friction_n && self.bristle_m == other.bristle_m && self.bristle_rate_m_s == other.bristle_rate_m_s
    }
}

impl FilterFriction {
    /// The three values as they travel in a sample (NaN: no filter), and back: None unless
    /// F_fr is finite, in the offline loop as after a sample, so the two take the same path.
    pub fn to_fields(filter: Option<FilterFriction>) -> [f64; 3] {
        filter.map_or([f64::NAN; 3], |f| [f.friction_n, f.bristle_m, f.bristle_rate_m_s])
    }

    pub fn from_fields([friction_n, bristle_m, bristle_rate_m_s]: [f64; 3]) -> Option<FilterFriction> {
        friction_n.is_finite().then_some(FilterFriction { friction_n, bristle_m, bristle_rate_m_s, shape_at_velocity: None })
    }
}

impl Default for StateEstimate {
    fn default() -> StateEstimate {
        StateEstimate {
            x1_m: 0.0,
            x2_m_s: 0.0,
            x3_n: 0.0,
            p1_pa: 0.0,
            p2_pa: 0.0,
            disturbance_hat_n: 0.0,
            friction_scale_hat: 1.0,
            mass_hat_kg: 0.0,
            supply_pa: f64::NAN,
            filter_friction: None,
        }
    }
}

/// A causal 2nd-order Butterworth low-pass, bilinear transform with the cut-off prewarped.
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth2 {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    x_prev: [f64; 2],
    y_prev: [f64; 2],
}

impl Butterworth2 {
    pub fn new(cutoff_hz: f64, ts_s: f64) -> Butterworth2 {
        let k = (std::f64::consts::PI * cutoff_hz * ts_s).tan();
        let sqrt2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + sqrt2 * k + k * k);
        let b0 = k * k * norm;
        Butterworth2 {
            b0,
            b1: 2.0 * b0,
            b2: b0,
            a1: 2.0 * (k * k - 1.0) * norm,
            a2: (1.0 - sqrt2 * k + k * k) * norm,
            x_prev: [0.0; 2],
            y_prev: [0.0; 2],
        }
    }

    /// ([b0, b1, b2], [a1, a2]) of y_k = b0 x_k + b1 x_k-1 + b2 x_k-2 - a1 y_k-1 - a2 y_k-2.
    pub fn coefficients(&self) -> ([f64; 3], [f64; 2]) {
        ([self.b0, self.b1, self.b2], [self.a1, self.a2])
    }

    pub fn filter(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.b1 * self.x_prev[0] + self.b2 * self.x_prev[1]
            - self.a1 * self.y_prev[0]
            - self.a2 * self.y_prev[1];
        self.x_prev = [x, self.x_prev[0]];
        self.y_prev = [y, self.y_prev[0]];
        y
    }
}

/// A measured position this close to a stroke end is at the end stop, m (a few ADC steps and
/// the noise of the rig profile's position channel).
pub const END_STOP_MARGIN_M: f64 = 2e-4;
/// Within this distance of a stroke end the friction scale is not fitted, m: the stop's
/// reaction and the impact are in d̂ there, and they are not friction.
pub const SCALE_FIT_END_CLEARANCE_M: f64 = 2e-3;

/// `x_m` is farther than [`SCALE_FIT_END_CLEARANCE_M`] from both ends of a `stroke_m` stroke.
fn clear_of_the_ends_at(x_m: f64, stroke_m: f64) -> bool {
    x_m > SCALE_FIT_END_CLEARANCE_M && x_m < stroke_m - SCALE_FIT_END_CLEARANCE_M
}

/// The Kalman filter takes a new mass when the one it should run has moved this far (relative).
pub const MASS_STEP: f64 = 0.02;
/// The filter follows M̂ only above the model's mass × (1 + this), by the excess: up to there the
/// model's filter holds the loop and d̂ takes the difference, beyond it a filter with the
/// model's mass predicts far too much acceleration (a 5 kg plant: 2.5 mm, 15 % saturated). With
/// 0.25 the start's violent approach lifted M̂ over the band for a moment on the model itself,
/// and the filter it ran then made the 0.1 Hz sine 0.72 mm instead of 0.57.
pub const FILTER_MASS_BAND: f64 = 1.0;

/// The bristle-state filter of `setup`, if it asks for one (the Kalman estimator with its
/// friction model and `estimator.kalman_bristle_state`).
fn bristle_filter(setup: &EstimatorSetup, mass_kg: f64, ts_s: f64) -> Option<LugreKalman> {
    match (setup.kind, setup.kalman_friction, setup.bristle_noise_m_s) {
        (EstimatorKind::Kalman, Some(friction), Some(noise)) => {
            Some(LugreKalman::new(friction.model, &setup.kalman, noise, mass_kg, ts_s).with_bound(friction.bound_n))
        }
        _ => None,
    }
}

/// The mass the Kalman filter runs for the estimate `mass_hat_kg`, kg.
pub fn filter_mass_for(mass_hat_kg: f64, model_mass_kg: f64) -> f64 {
    if mass_hat_kg.is_finite() {
        model_mass_kg.max(mass_hat_kg - FILTER_MASS_BAND * model_mass_kg)
    } else {
        model_mass_kg
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    kind: EstimatorKind,
    area1_m2: f64,
    area2_m2: f64,
    stroke_m: f64,
    low_pass: Butterworth2,
    kalman: KalmanVelocity,
    /// The Kalman filter's friction model: a LuGre observer with τz = 0 on the filter's velocity.
    kalman_friction: Option<LugreObserver>,
    /// Some: F_st and F_cl are scaled online; with the unscaled model the fit measures against.
    friction_scale: Option<(FrictionScaleEstimator, LugreObserver)>,
    /// Some: the filter runs the mass it estimates ([`filter_mass_for`]).
    mass: Option<MassEstimator>,
    model_mass_kg: f64,
    last_position_m: Option<f64>,
    /// The period the filters were discretised for, s: every step is one of these.
    ts_s: f64,
    /// Some: the Kalman filter carries the bristle state (`estimator.kalman_bristle_state`) and
    /// runs instead of `kalman` and `kalman_friction`.
    bristle_filter: Option<LugreKalman>,
}

impl Estimator {
    /// An estimator stepped every `ts_s` seconds (its filters are discretised for that period).
    pub fn new(setup: &EstimatorSetup, rig: &Rig, ts_s: f64) -> Estimator {
        Estimator {
            kind: setup.kind,
            area1_m2: rig.area1_m2,
            area2_m2: rig.area2_m2,
            stroke_m: rig.stroke_m,
            low_pass: Butterworth2::new(setup.cutoff_hz, ts_s),
            kalman: KalmanVelocity::new(&setup.kalman, rig.mass_kg, ts_s),
            kalman_friction: setup.kalman_friction.map(|f| LugreObserver::new(f.model, 0.0).with_bound(f.bound_n)),
            friction_scale: setup.kalman_friction.and_then(|f| {
                f.scale_range.map(|range| (FrictionScaleEstimator::new(range, ts_s), LugreObserver::new(f.model, 0.0).with_bound(f.bound_n)))
            }),
            mass: setup.mass_range_kg.filter(|_| setup.kind == EstimatorKind::Kalman).map(|range| MassEstimator::new(rig.mass_kg, range, ts_s)),
            model_mass_kg: rig.mass_kg,
            last_position_m: None,
            ts_s,
            bristle_filter: bristle_filter(setup, rig.mass_kg, ts_s),
        }
    }

    pub fn kind(&self) -> EstimatorKind {
        self.kind
    }

    /// A cycle of the bristle-state filter and the fits that ride on its d̂; returns its
    /// estimate (None without the filter).
    fn step_bristle_filter(
        &mut self,
        position_m: f64,
        x3_n: f64,
        reference_velocity_m_s: f64,
        friction_scale_hat: &mut f64,
        mass_hat_kg: &mut f64,
    ) -> Option<LugreKalmanEstimate> {
        let ts_s = self.ts_s;
        let filter = self.bristle_filter.as_mut()?;
        let last_velocity_m_s = filter.velocity_m_s();
        // The filter's model is the unscaled one with its map scaled: the two share the shape.
        let last_shape = filter.stribeck_shape_at_velocity();
        let estimate = filter.step(position_m, x3_n);
        let clear_of_the_ends = clear_of_the_ends_at(position_m, self.stroke_m);
        if let Some((fit, unscaled)) = self.friction_scale.as_mut() {
            let viscous = |model: &crate::model::friction::LugreModel, v: f64| model.set(v).viscous_n_s_per_m * v;
            let unscaled_estimate = match last_shape.filter(|_| unscaled.model().same_stribeck_shape(filter.model())) {
                Some(shape) => unscaled.step_with_shape(last_velocity_m_s, 0.0, ts_s, shape),
                None => unscaled.step(last_velocity_m_s, 0.0, ts_s),
            };
            let model_n = unscaled_estimate.friction_hat_n - viscous(unscaled.model(), last_velocity_m_s);
            let scaled_n = estimate.friction_n - viscous(filter.model(), estimate.velocity_m_s);
            // A slow move's break-away is the Stribeck transient, not a scale: with the
            // filter's slower d̂ a fit on it took θ̂_F to 0.5 on a 1 mm/s trapezoid.
            let slow_move = reference_velocity_m_s != 0.0 && reference_velocity_m_s.abs() < MIN_SPEED_M_S;
            let fit_velocity_m_s = if clear_of_the_ends && !slow_move { last_velocity_m_s } else { 0.0 };
            *friction_scale_hat = fit.step(fit_velocity_m_s, model_n, scaled_n, estimate.disturbance_n);
            filter.set_model(unscaled.model().with_static_map_scaled(*friction_scale_hat));
        }
        if let Some(mass) = self.mass.as_mut() {
            *mass_hat_kg = mass.step(estimate.velocity_m_s, reference_velocity_m_s, estimate.disturbance_n, filter.mass_kg(), clear_of_the_ends);
            filter.set_mass(filter_mass_for(*mass_hat_kg, self.model_mass_kg));
        }
        Some(estimate)
    }

    /// One cycle (one period after the last) on that cycle's reading.
    /// `reference_velocity_m_s`: the reference's velocity this cycle (0 before a trajectory and
    /// for a step), which gates the mass fit.
    pub fn step(&mut self, reading: &SensorReading, reference_velocity_m_s: f64) -> StateEstimate {
        let ts_s = self.ts_s;
        let x3_n = reading.p1_pa * self.area1_m2 - reading.p2_pa * self.area2_m2;
        let mut disturbance_hat_n = 0.0;
        let mut friction_scale_hat = 1.0;
        let mut mass_hat_kg = self.model_mass_kg;
        let mut filter_friction = None;
        let velocity = match self.kind {
            EstimatorKind::Measured => reading.velocity_m_s,
            EstimatorKind::Differentiator => {
                // The first cycle has no previous sample: call it at rest.
                let raw = self.last_position_m.map_or(0.0, |last| (reading.position_m - last) / ts_s);
                self.low_pass.filter(raw)
            }
            EstimatorKind::Kalman => match self.step_bristle_filter(reading.position_m, x3_n, reference_velocity_m_s, &mut friction_scale_hat, &mut mass_hat_kg) {
                Some(filtered) => {
                    disturbance_hat_n = filtered.disturbance_n;
                    let shape_at_velocity = self.bristle_filter.as_ref().and_then(LugreKalman::stribeck_shape_at_velocity);
                    filter_friction = FilterFriction::from_fields([filtered.friction_n, filtered.bristle_m, filtered.bristle_rate_m_s])
                        .map(|f| FilterFriction { shape_at_velocity, ..f });
                    filtered.velocity_m_s
                }
                // Without the bristle state: the linear filter, its friction model run on its v̂.
                None => {
                    // The friction of the last velocity estimate: the filter's prediction needs the
                    // force over the coming period before it has this cycle's velocity.
                    let last_velocity_m_s = self.kalman.velocity_m_s();
                    let friction_n = match self.kalman_friction.as_mut() {
                        Some(model) => model.step(last_velocity_m_s, 0.0, ts_s).friction_hat_n,
                        None => 0.0,
                    };
                    let x = reading.position_m;
                    let mut force_n = x3_n - friction_n;
                    // At an end stop the stop carries whatever pushes into it. Left in, d̂ would read
                    // the stop's reaction as a disturbance, the law would compensate it by pushing
                    // harder into the stop, and a target near an end would be a limit cycle.
                    if (x <= END_STOP_MARGIN_M && force_n < 0.0) || (x >= self.stroke_m - END_STOP_MARGIN_M && force_n > 0.0) {
                        force_n = 0.0;
                    }
                    let kalman = self.kalman.step(x, force_n);
                    disturbance_hat_n = kalman.disturbance_n;
                    let clear_of_the_ends = clear_of_the_ends_at(x, self.stroke_m);
                    if let (Some((estimate, unscaled)), Some(scaled)) = (self.friction_scale.as_mut(), self.kalman_friction.as_mut()) {
                        // σ2 v is not scaled: the fit sees the part that is.
                        let viscous_n = unscaled.model().set(last_velocity_m_s).viscous_n_s_per_m * last_velocity_m_s;
                        let model_n = unscaled.step(last_velocity_m_s, 0.0, ts_s).friction_hat_n - viscous_n;
                        // Near an end the fit only keeps its lags running (a zero speed is its dead zone).
                        let fit_velocity_m_s = if clear_of_the_ends { last_velocity_m_s } else { 0.0 };
                        friction_scale_hat = estimate.step(fit_velocity_m_s, model_n, friction_n - viscous_n, disturbance_hat_n);
                        // The next cycle's prediction runs on the scaled map; ŵ is kept.
                        scaled.set_model(unscaled.model().with_static_map_scaled(friction_scale_hat));
                    }
                    if let Some(mass) = self.mass.as_mut() {
                        let filter_mass_kg = self.kalman.mass_kg();
                        mass_hat_kg = mass.step(kalman.velocity_m_s, reference_velocity_m_s, disturbance_hat_n, filter_mass_kg, clear_of_the_ends);
                        let wanted_kg = filter_mass_for(mass_hat_kg, self.model_mass_kg);
                        // The gain is solved again for a new mass: only when it moved by a step.
                        if (wanted_kg / filter_mass_kg - 1.0).abs() > MASS_STEP || (wanted_kg == self.model_mass_kg && filter_mass_kg != wanted_kg) {
                            self.kalman.set_mass(wanted_kg);
                        }
                    }
                    kalman.velocity_m_s
                }
            },
        };
        self.last_position_m = Some(reading.position_m);
        StateEstimate {
            x1_m: reading.position_m,
            x2_m_s: velocity,
            x3_n,
            p1_pa: reading.p1_pa,
            p2_pa: reading.p2_pa,
            disturbance_hat_n,
            friction_scale_hat,
            mass_hat_kg,
            supply_pa: reading.supply_pa,
            filter_friction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_bristle_state_filter_reports_its_friction() {
        use crate::config::{params::Params, Config};
        let estimate_with = |sets: &[&str]| {
            let config = Config::default().with_overrides(&sets.iter().map(|s| s.to_string()).collect::<Vec<_>>()).expect("sets");
            let p = Params::designed(&config).expect("valid");
            let mut e = Estimator::new(&p.estimator, &p.rig, p.period.s);
            let reading = SensorReading { position_m: 0.1, p1_pa: 3e5, p2_pa: 2.5e5, velocity_m_s: f64::NAN, supply_pa: f64::NAN };
            (0..20).map(|_| e.step(&reading, 0.0)).last().expect("cycles")
        };
        let filtered = estimate_with(&["sensors.profile=rig"]).filter_friction.expect("auto on the rig runs the filter");
        assert!(filtered.friction_n.is_finite() && filtered.bristle_m.is_finite() && filtered.bristle_rate_m_s.is_finite(), "{filtered:?}");
        assert_eq!(estimate_with(&["sensors.profile=rig", "estimator.kalman_bristle_state=false"]).filter_friction, None);
        assert_eq!(estimate_with(&[]).filter_friction, None, "ideal sensors: the measured velocity");
        // A non-finite F_fr travels as no filter at all, in a sample as in the offline loop.
        assert!(filtered.shape_at_velocity.is_some(), "the offline loop keeps the filter's curve at v̂");
        let travelled = FilterFriction::from_fields(FilterFriction::to_fields(Some(filtered))).expect("finite");
        assert!(travelled.shape_at_velocity.is_none(), "a sample does not carry the cache");
        assert_eq!(travelled, filtered, "the values travel; the cache is not compared");
        assert_eq!(FilterFriction::from_fields([f64::NAN, 1e-5, 0.0]), None);
    }

    #[test]
    fn the_filter_follows_the_mass_estimate_only_beyond_its_band() {
        assert_eq!(filter_mass_for(0.3, 0.5), 0.5);
        assert_eq!(filter_mass_for(0.9, 0.5), 0.5);
        assert_eq!(filter_mass_for(5.0, 0.5), 4.5);
        assert_eq!(filter_mass_for(f64::NAN, 0.5), 0.5);
    }

    #[test]
    fn butterworth_has_unit_dc_gain_and_minus_3_db_at_cutoff() {
        let ts = 1.16e-3;
        let mut f = Butterworth2::new(30.0, ts);
        let mut y = 0.0;
        for _ in 0..2000 {
            y = f.filter(1.0);
        }
        assert!((y - 1.0).abs() < 1e-12);
        // Steady-state amplitude of a 30 Hz sine.
        let mut f = Butterworth2::new(30.0, ts);
        let mut peak = 0.0f64;
        for k in 0..20_000 {
            let t = f64::from(k) * ts;
            let y = f.filter((std::f64::consts::TAU * 30.0 * t).sin());
            if k > 10_000 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01, "gain at cut-off {peak}");
    }

    #[test]
    fn differentiator_tracks_a_ramp() {
        let rig = crate::config::params::Params::designed(&crate::config::Config::default()).expect("defaults").rig;
        let mut setup = crate::config::params::Params::designed(&crate::config::Config::default()).expect("defaults").estimator;
        setup.kind = EstimatorKind::Differentiator;
        let ts = 1.16e-3;
        let mut e = Estimator::new(&setup, &rig, ts);
        let mut v = 0.0;
        for k in 0..1000 {
            let r = SensorReading { position_m: 0.2 * f64::from(k) * ts, p1_pa: 2e5, p2_pa: 1e5, velocity_m_s: f64::NAN, supply_pa: f64::NAN };
            v = e.step(&r, 0.0).x2_m_s;
        }
        assert!((v - 0.2).abs() < 1e-9, "{v}");
    }
}
