//! LuGre friction (Eqs. 7-9) and the LuGre friction observer (Eqs. 25-26).

/// One direction's static LuGre parameters (validated).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LugreSet {
    /// F_st, N.
    pub static_force_n: f64,
    /// F_cl, N.
    pub coulomb_force_n: f64,
    /// v_s, m/s.
    pub stribeck_velocity_m_s: f64,
    /// n.
    pub stribeck_exponent: f64,
    /// σ2, N s/m.
    pub viscous_n_s_per_m: f64,
}

/// The LuGre model with direction-dependent static parameters: the extend set for v >= 0,
/// the retract set for v < 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LugreModel {
    /// σ0, N/m.
    pub sigma0_n_per_m: f64,
    /// σ1, N s/m.
    pub sigma1_n_s_per_m: f64,
    pub extend: LugreSet,
    pub retract: LugreSet,
}

impl LugreModel {
    pub fn new(sigma0_n_per_m: f64, sigma1_n_s_per_m: f64, extend: LugreSet, retract: LugreSet) -> LugreModel {
        LugreModel { sigma0_n_per_m, sigma1_n_s_per_m, extend, retract }
    }

    pub fn set(&self, v_m_s: f64) -> &LugreSet {
        if v_m_s >= 0.0 {
            &self.extend
        } else {
            &self.retract
        }
    }

    /// The model with F_st and F_cl of both directions × `scale` (σ0, σ1, v_s, n and σ2 kept).
    pub fn with_static_map_scaled(&self, scale: f64) -> LugreModel {
        let mut scaled = *self;
        for set in [&mut scaled.extend, &mut scaled.retract] {
            set.static_force_n *= scale;
            set.coulomb_force_n *= scale;
        }
        scaled
    }

    /// The larger break-away force of the two directions, N.
    pub fn max_static_force_n(&self) -> f64 {
        self.extend.static_force_n.max(self.retract.static_force_n)
    }

    /// Stribeck curve q(v) = F_cl + (F_st - F_cl) exp(-|v/v_s|^n), N.
    pub fn stribeck_n(&self, v_m_s: f64) -> f64 {
        let s = self.set(v_m_s);
        s.coulomb_force_n + (s.static_force_n - s.coulomb_force_n) * self.stribeck_shape(v_m_s).decay
    }

    /// The part of q(v) that does not depend on F_st and F_cl, so a scaled map
    /// ([`Self::with_static_map_scaled`]) keeps it.
    pub fn stribeck_shape(&self, v_m_s: f64) -> StribeckShape {
        let s = self.set(v_m_s);
        let ratio_pow = (v_m_s / s.stribeck_velocity_m_s).abs().powf(s.stribeck_exponent);
        StribeckShape { ratio_pow, decay: (-ratio_pow).exp() }
    }

    /// q(v) (to the bit as [`Self::stribeck_n`]) and its slope dq/dv on v's branch (0 at v = 0,
    /// where the two directions' branches meet), N and N s/m, from the shape at the same v.
    pub fn stribeck_from_shape(&self, v_m_s: f64, shape: StribeckShape) -> (f64, f64) {
        let s = self.set(v_m_s);
        let excess_n = (s.static_force_n - s.coulomb_force_n) * shape.decay;
        // d/dv |v/v_s|^n = n |v/v_s|^n / v.
        let slope = if v_m_s == 0.0 { 0.0 } else { -excess_n * s.stribeck_exponent * shape.ratio_pow / v_m_s };
        (s.coulomb_force_n + excess_n, slope)
    }

    /// Both directions have the same v_s and n as `other`: their shapes agree at every v.
    pub fn same_stribeck_shape(&self, other: &LugreModel) -> bool {
        let shape = |s: &LugreSet| (s.stribeck_velocity_m_s, s.stribeck_exponent);
        shape(&self.extend) == shape(&other.extend) && shape(&self.retract) == shape(&other.retract)
    }

    /// Bristle dynamics ẇ = v - σ0 |v| w / q(v), m/s.
    pub fn bristle_rate_m_s(&self, v_m_s: f64, w_m: f64) -> f64 {
        v_m_s - self.sigma0_n_per_m * v_m_s.abs() * w_m / self.stribeck_n(v_m_s)
    }

    /// F = σ0 w + σ1 ẇ + σ2 v, N.
    pub fn force_n(&self, v_m_s: f64, w_m: f64, w_rate_m_s: f64) -> f64 {
        self.sigma0_n_per_m * w_m + self.sigma1_n_s_per_m * w_rate_m_s + self.set(v_m_s).viscous_n_s_per_m * v_m_s
    }

    /// Steady-state friction at constant velocity: sign(v) q(v) + σ2 v, N.
    pub fn steady_force_n(&self, v_m_s: f64) -> f64 {
        v_m_s.signum() * self.stribeck_n(v_m_s) + self.set(v_m_s).viscous_n_s_per_m * v_m_s
    }
}

/// |v/v_s|^n and exp(−|v/v_s|^n) at a velocity, on its direction's branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StribeckShape {
    pub ratio_pow: f64,
    pub decay: f64,
}

/// What the observer reports in a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionEstimate {
    /// F̂, N.
    pub friction_hat_n: f64,
    /// ŵ used for F̂ (carried in from the previous cycle), m.
    pub bristle_hat_m: f64,
    /// dŵ/dt, m/s.
    pub bristle_rate_hat_m_s: f64,
    /// q(x2), N.
    pub stribeck_n: f64,
}

/// φ in ŵ⁺ = ŵ + φ (drive - a ŵ), the exact step over `ts_s` with drive and decay `a` frozen:
/// φ = (1 - e^(-a Ts))/a, which tends to Ts (plain Euler, exact for a = 0) as a → 0 without
/// dividing by a. The observer and its linearisation ([`crate::design::sampled_loop`]) both use it.
pub fn bristle_step_s(decay_per_s: f64, ts_s: f64) -> f64 {
    let a_ts = decay_per_s * ts_s;
    if a_ts > 1e-12 {
        -(-a_ts).exp_m1() / decay_per_s
    } else {
        ts_s
    }
}

/// dφ/da of [`bristle_step_s`], s² (−Ts²/2 at a = 0): (Ts e^(−a Ts) − φ)/a, with e^(−a Ts) = 1 − aφ,
/// and its series where that difference would cancel.
pub fn bristle_step_slope_s2(decay_per_s: f64, ts_s: f64, phi_s: f64) -> f64 {
    let a_ts = decay_per_s * ts_s;
    if a_ts > 1e-4 {
        (ts_s * (1.0 - decay_per_s * phi_s) - phi_s) / decay_per_s
    } else {
        ts_s * ts_s * (-0.5 + a_ts / 3.0)
    }
}

/// The LuGre observer of Eq. (26): dŵ/dt = x2 - σ0 |x2| ŵ / q(x2) - τz s1.
#[derive(Debug, Clone, PartialEq)]
pub struct LugreObserver {
    model: LugreModel,
    tau_z_per_s: f64,
    bristle_hat_m: f64,
    /// |F̂| never exceeds this, N (infinite: unbounded, as the paper's observer).
    friction_bound_n: f64,
}

impl LugreObserver {
    pub fn new(model: LugreModel, tau_z_per_s: f64) -> LugreObserver {
        LugreObserver { model, tau_z_per_s, bristle_hat_m: 0.0, friction_bound_n: f64::INFINITY }
    }

    /// Anti-windup: F̂ is clamped to ±`friction_bound_n` and ŵ to ±`friction_bound_n`/σ0, so
    /// the τz s1 term cannot wind ŵ up while the loop cannot follow (saturated valves, a stuck
    /// piston). A bound below the physical friction would be a model error; it is a config key.
    pub fn with_bound(mut self, friction_bound_n: f64) -> LugreObserver {
        self.friction_bound_n = friction_bound_n;
        self
    }

    pub fn bristle_hat_m(&self) -> f64 {
        self.bristle_hat_m
    }

    pub fn model(&self) -> &LugreModel {
        &self.model
    }

    /// Runs on another model from now on, its state ŵ kept (a scaled static map).
    pub fn set_model(&mut self, model: LugreModel) {
        self.model = model;
    }

    /// The observer with its state ŵ carried over from another (a live change of τz or the
    /// bound keeps what the observer has learnt).
    pub fn with_bristle_hat_m(mut self, bristle_hat_m: f64) -> LugreObserver {
        self.bristle_hat_m = bristle_hat_m;
        self
    }

    /// One cycle: F̂_k from ŵ_k, x2_k and s1_k, then ŵ_{k+1} for the next cycle, integrated
    /// exactly with x2 and s1 frozen over the period (forward Euler is unstable above
    /// |x2| ≈ 1.2 m/s at Ts = 1.16 ms).
    pub fn step(&mut self, x2_m_s: f64, s1_m: f64, ts_s: f64) -> FrictionEstimate {
        let q = self.model.stribeck_n(x2_m_s);
        self.step_on_curve(x2_m_s, s1_m, ts_s, q)
    }

    /// [`Self::step`] with the Stribeck shape at `x2_m_s` already known (from a model of the same
    /// v_s and n, [`LugreModel::same_stribeck_shape`]): the same result to the bit, without the
    /// `powf` and `exp` of the curve, which are most of a step's cost.
    pub fn step_with_shape(&mut self, x2_m_s: f64, s1_m: f64, ts_s: f64, shape: StribeckShape) -> FrictionEstimate {
        let (q, _) = self.model.stribeck_from_shape(x2_m_s, shape);
        self.step_on_curve(x2_m_s, s1_m, ts_s, q)
    }

    /// The step with q(x2) given, N.
    fn step_on_curve(&mut self, x2_m_s: f64, s1_m: f64, ts_s: f64, q: f64) -> FrictionEstimate {
        let m = &self.model;
        let w = self.bristle_hat_m;
        let decay_per_s = m.sigma0_n_per_m * x2_m_s.abs() / q;
        let drive_m_s = x2_m_s - self.tau_z_per_s * s1_m;
        let rate = drive_m_s - decay_per_s * w;
        let bound = self.friction_bound_n;
        let estimate = FrictionEstimate {
            friction_hat_n: m.force_n(x2_m_s, w, rate).clamp(-bound, bound),
            bristle_hat_m: w,
            bristle_rate_hat_m_s: rate,
            stribeck_n: q,
        };
        // ŵ⁺ = ŵ∞ + (ŵ - ŵ∞) e^(-a Ts), written as ŵ + φ (drive - a ŵ).
        let phi = bristle_step_s(decay_per_s, ts_s);
        let w_bound = bound / m.sigma0_n_per_m;
        let next = (w + phi * rate).clamp(-w_bound, w_bound);
        // A non-finite input must not poison every later cycle.
        self.bristle_hat_m = if next.is_finite() { next } else { 0.0 };
        estimate
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::params::Params;

    fn model() -> LugreModel {
        Params::designed(&Config::default()).expect("defaults").friction
    }

    /// Integrates the plant's bristle state at constant v with small Euler steps for 30 time
    /// constants of the bristle mode.
    fn settle(m: &LugreModel, v: f64) -> f64 {
        let rate_per_s = m.sigma0_n_per_m * v.abs() / m.stribeck_n(v);
        let h = 0.01 / rate_per_s;
        let mut w = 0.0;
        for _ in 0..3000 {
            w += h * m.bristle_rate_m_s(v, w);
        }
        m.force_n(v, w, m.bristle_rate_m_s(v, w))
    }

    #[test]
    fn constant_velocity_settles_to_the_steady_curve_in_both_directions() {
        let m = model();
        for v in [0.002, 0.01, 0.05, 0.3, -0.002, -0.015, -0.05, -0.3] {
            let f = settle(&m, v);
            let expected = v.signum() * m.stribeck_n(v) + m.set(v).viscous_n_s_per_m * v;
            assert!((f - expected).abs() < 1e-6 * expected.abs().max(1.0), "v = {v}: {f} vs {expected}");
            assert_eq!(expected, m.steady_force_n(v));
        }
        // The two sets differ: extend breaks away at 30 N, retract at 25 N.
        assert!((m.stribeck_n(1e-9) - 30.0).abs() < 1e-6);
        assert!((m.stribeck_n(-1e-9) - 25.0).abs() < 1e-6);
        assert!((m.stribeck_n(10.0) - 5.6).abs() < 1e-6);
        assert!((m.stribeck_n(-10.0) - 5.8).abs() < 1e-6);
    }

    #[test]
    fn tiny_motions_see_a_spring_of_stiffness_sigma0() {
        let m = model();
        // Move by 1 µm (far below F_st/σ0 = 3.75 mm) and back: friction follows σ0 x.
        let (mut w, mut x) = (0.0f64, 0.0f64);
        let v = 1e-4;
        let h = 1e-6;
        for _ in 0..10_000 {
            w += h * m.bristle_rate_m_s(v, w);
            x += h * v;
        }
        let f = m.force_n(0.0, w, 0.0);
        let stiffness = f / x;
        assert!((stiffness / m.sigma0_n_per_m - 1.0).abs() < 0.01, "stiffness {stiffness}");
    }

    /// Fine-step RK4 of Eq. (26) over one period at frozen x2, s1.
    fn fine_update(m: &LugreModel, tau_z: f64, w0: f64, x2: f64, s1: f64, ts: f64) -> f64 {
        let f = |w: f64| x2 - m.sigma0_n_per_m * x2.abs() * w / m.stribeck_n(x2) - tau_z * s1;
        let n = 10_000;
        let h = ts / f64::from(n);
        let mut w = w0;
        for _ in 0..n {
            let k1 = f(w);
            let k2 = f(w + 0.5 * h * k1);
            let k3 = f(w + 0.5 * h * k2);
            let k4 = f(w + h * k3);
            w += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        w
    }

    #[test]
    fn observer_update_matches_fine_integration_up_to_2_m_s() {
        let m = model();
        let ts = 1.16e-3;
        for x2 in [0.0, 1e-4, 0.01, -0.02, 0.5, -1.0, 1.5, 2.0, -2.0] {
            for s1 in [0.0, 1e-3, -5e-3] {
                for w0 in [0.0, 2e-3, -3e-3] {
                    let mut obs = LugreObserver::new(m, 5000.0);
                    obs.bristle_hat_m = w0;
                    obs.step(x2, s1, ts);
                    let fine = fine_update(&m, 5000.0, w0, x2, s1, ts);
                    let scale = fine.abs().max(1e-6);
                    assert!((obs.bristle_hat_m - fine).abs() < 1e-9 * scale.max(1.0) + 1e-12, "x2 {x2} s1 {s1} w0 {w0}: {} vs {fine}", obs.bristle_hat_m);
                }
            }
        }
    }

    #[test]
    fn observer_stays_bounded_where_forward_euler_diverges() {
        let m = model();
        let ts = 1.16e-3;
        let x2 = 2.0;
        let mut obs = LugreObserver::new(m, 50.0);
        let mut euler = 0.0f64;
        for _ in 0..200 {
            obs.step(x2, 0.0, ts);
            let q = m.stribeck_n(x2);
            euler += ts * (x2 - m.sigma0_n_per_m * x2.abs() * euler / q);
        }
        let w_ss = m.stribeck_n(x2) / m.sigma0_n_per_m;
        assert!((obs.bristle_hat_m() - w_ss).abs() < 1e-9, "{} vs {w_ss}", obs.bristle_hat_m());
        assert!(euler.abs() > 1e3 * w_ss || !euler.is_finite(), "Euler should diverge here: {euler}");
    }

    #[test]
    fn a_bounded_observer_never_winds_up() {
        let m = model();
        let bound = 110.0;
        let mut bounded = LugreObserver::new(m, 5000.0).with_bound(bound);
        let mut free = LugreObserver::new(m, 5000.0);
        let (mut max_bounded, mut max_free) = (0.0f64, 0.0f64);
        // A piston stuck 5 mm short of its reference: τz s1 integrates without end.
        for _ in 0..5000 {
            max_bounded = max_bounded.max(bounded.step(0.0, -5e-3, 1.16e-3).friction_hat_n.abs());
            max_free = max_free.max(free.step(0.0, -5e-3, 1.16e-3).friction_hat_n.abs());
        }
        assert!(max_free > 10.0 * bound, "the unbounded one winds up: {max_free}");
        assert!(max_bounded <= bound, "{max_bounded}");
        assert!(bounded.bristle_hat_m() * m.sigma0_n_per_m <= bound * (1.0 + 1e-12));
        // And it unwinds at once when the error reverses: no stored excess.
        let back = bounded.step(0.0, 5e-3, 1.16e-3);
        assert!(back.bristle_rate_hat_m_s < 0.0);
        let after = bounded.step(0.0, 5e-3, 1.16e-3).friction_hat_n;
        assert!(after < bound, "{after}");
    }

    #[test]
    fn observer_uses_the_carried_in_state_for_this_cycle() {
        let m = model();
        let mut obs = LugreObserver::new(m, 50.0);
        let first = obs.step(0.1, 0.0, 1e-3);
        assert_eq!(first.bristle_hat_m, 0.0);
        assert_eq!(first.friction_hat_n, m.sigma1_n_s_per_m * 0.1 + 25.0 * 0.1);
        let second = obs.step(0.1, 0.0, 1e-3);
        assert!(second.bristle_hat_m > 0.0);
    }
}
