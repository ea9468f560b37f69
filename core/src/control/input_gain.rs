//! The input gain B of the force dynamics ẋ3 = P(x, t) + B(x, p1, p2, sign u) u (Eq. 15).
//!
//! With u1 = 2.5 + u and u2 = 2.5 - u, a positive u charges chamber 1 from the supply and vents
//! chamber 2; a negative u does the opposite. Each chamber contributes A_i k R T ṁ_i / V_i, so
//! B = k sqrt(kRT) [A1 β1 p_up1 H1 / V1 + A2 β2 p_up2 H2 / V2] with the upstream pressure and the
//! valve gain (charge or vent) of the direction the flow takes.

use crate::config::params::Rig;

/// B_max of Eq. (19) at supply `ps`, N/(s V): areas, dead volumes, valve gains (charge, vent).
fn max_n_per_s_v_of(gas: crate::model::gas::Gas, [a1, a2]: [f64; 2], [v10, v20]: [f64; 2], [h1, h2]: [f64; 2], ps: f64) -> f64 {
    // Written as docs/design.md §4 orders the factors, so the bounds are the same bits as before.
    gas.choked_beta * gas.heat_ratio * gas.sqrt_krt * ps * (h1 * a1 / v10 + h2 * a2 / v20)
}

/// B as a function of the measured state, with its bounds over the whole stroke (Eq. 19).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputGain {
    heat_ratio: f64,
    /// k sqrt(k R T), m/s.
    scale: f64,
    area1_m2: f64,
    area2_m2: f64,
    dead_volume1_m3: f64,
    dead_volume2_m3: f64,
    stroke_m: f64,
    charge_gain_m2_per_v: f64,
    vent_gain_m2_per_v: f64,
    supply_pa: f64,
    atmosphere_pa: f64,
    gas: crate::model::gas::Gas,
    /// B_min of Eq. (19), N/(s V): the smallest value the bounds admit.
    pub min_n_per_s_v: f64,
    /// B_max of Eq. (19), N/(s V).
    pub max_n_per_s_v: f64,
}

impl InputGain {
    pub fn new(rig: &Rig) -> InputGain {
        let gas = rig.gas;
        let k = gas.heat_ratio;
        let (a1, a2) = (rig.area1_m2, rig.area2_m2);
        let (v10, v20, l) = (rig.dead_volume1_m3, rig.dead_volume2_m3, rig.stroke_m);
        let (h1, h2) = (rig.valve_charge_gain_m2_per_v, rig.valve_vent_gain_m2_per_v);
        let (ps, patm) = (rig.supply_pressure_pa, rig.atmosphere_pa);
        let scale = k * gas.sqrt_krt;
        let choked = gas.choked_beta;
        let max_n_per_s_v = max_n_per_s_v_of(gas, [a1, a2], [v10, v20], [h1, h2], ps);
        let min_n_per_s_v = choked * k * gas.sqrt_krt * patm * gas.critical_ratio * (h1 * a1 / (v10 + a1 * l) + h2 * a2 / (v20 + a2 * l));
        InputGain {
            heat_ratio: k,
            scale,
            area1_m2: a1,
            area2_m2: a2,
            dead_volume1_m3: v10,
            dead_volume2_m3: v20,
            stroke_m: l,
            charge_gain_m2_per_v: h1,
            vent_gain_m2_per_v: h2,
            supply_pa: ps,
            atmosphere_pa: patm,
            gas,
            max_n_per_s_v,
            min_n_per_s_v,
        }
    }

    /// The supply pressure B is computed with, Pa absolute.
    pub fn supply_pa(&self) -> f64 {
        self.supply_pa
    }

    /// The atmosphere the chambers vent to, Pa absolute.
    pub fn atmosphere_pa(&self) -> f64 {
        self.atmosphere_pa
    }

    /// The same chambers and valves at another supply (an estimate of it): B and B_max change,
    /// B_min (venting to the atmosphere at the far end) does not.
    pub fn set_supply_pa(&mut self, supply_pa: f64) {
        self.max_n_per_s_v = max_n_per_s_v_of(self.gas, [self.area1_m2, self.area2_m2], [self.dead_volume1_m3, self.dead_volume2_m3],
            [self.charge_gain_m2_per_v, self.vent_gain_m2_per_v], supply_pa);
        self.supply_pa = supply_pa;
    }

    /// B̂ = sqrt(B_min B_max) of Eq. (20), N/(s V).
    pub fn geometric_mean_n_per_s_v(&self) -> f64 {
        (self.min_n_per_s_v * self.max_n_per_s_v).sqrt()
    }

    /// Chamber volumes at a position clamped to the stroke, m³.
    pub fn volumes_m3(&self, x_m: f64) -> (f64, f64) {
        let x = x_m.clamp(0.0, self.stroke_m);
        (self.dead_volume1_m3 + self.area1_m2 * x, self.dead_volume2_m3 + self.area2_m2 * (self.stroke_m - x))
    }

    /// P(x, t) = -k A1² p1 x2 / V1 - k A2² p2 x2 / V2, N/s: the force rate of the chambers'
    /// compression at velocity x2 with the valves closed.
    pub fn pneumatic_term_n_per_s(&self, x_m: f64, p1_pa: f64, p2_pa: f64, x2_m_s: f64) -> f64 {
        let k = self.heat_ratio;
        let (v1, v2) = self.volumes_m3(x_m);
        -k * self.area1_m2 * self.area1_m2 * p1_pa * x2_m_s / v1 - k * self.area2_m2 * self.area2_m2 * p2_pa * x2_m_s / v2
    }

    /// Pneumatic stiffness K_p = k (A1² p1 / V1 + A2² p2 / V2), N/m: P = -K_p x2.
    pub fn pneumatic_stiffness_n_per_m(&self, x_m: f64, p1_pa: f64, p2_pa: f64) -> f64 {
        -self.pneumatic_term_n_per_s(x_m, p1_pa, p2_pa, 1.0)
    }

    /// B(x, p1, p2, sign u) of Eq. (15), N/(s V), for `extending` = (u > 0).
    ///
    /// At a chamber already at supply (charging) or at atmosphere (venting) β is zero; the result
    /// is kept at or above B_min so that dividing by it stays bounded, as Eq. (19) assumes.
    pub fn n_per_s_v(&self, x_m: f64, p1_pa: f64, p2_pa: f64, extending: bool) -> f64 {
        if !(x_m.is_finite() && p1_pa.is_finite() && p2_pa.is_finite()) {
            return self.min_n_per_s_v;
        }
        let (v1, v2) = self.volumes_m3(x_m);
        let (ps, patm) = (self.supply_pa, self.atmosphere_pa);
        let charge = |p: f64| self.gas.beta(p / ps) * ps * self.charge_gain_m2_per_v;
        let vent = |p: f64| if p > 0.0 { self.gas.beta(patm / p) * p * self.vent_gain_m2_per_v } else { 0.0 };
        let (c1, c2) = if extending { (charge(p1_pa), vent(p2_pa)) } else { (vent(p1_pa), charge(p2_pa)) };
        let b = self.scale * (self.area1_m2 * c1 / v1 + self.area2_m2 * c2 / v2);
        if b.is_finite() {
            b.max(self.min_n_per_s_v)
        } else {
            self.min_n_per_s_v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::model::gas::Valve;
    use crate::config::params::Params;

    fn rig() -> Rig {
        Params::designed(&Config::default()).expect("defaults").rig
    }

    /// B from Eq. (15) written out: the change of A1 ṗ1 - A2 ṗ2 per volt at v = 0, from the
    /// valve's mass flow.
    fn b_from_flows(r: &Rig, x: f64, p1: f64, p2: f64, u: f64) -> f64 {
        let valve = Valve {
            charge_gain_m2_per_v: r.valve_charge_gain_m2_per_v,
            vent_gain_m2_per_v: r.valve_vent_gain_m2_per_v,
            supply_pa: r.supply_pressure_pa,
            atmosphere_pa: r.atmosphere_pa,
        };
        let k = r.gas.heat_ratio;
        let v1 = r.dead_volume1_m3 + r.area1_m2 * x;
        let v2 = r.dead_volume2_m3 + r.area2_m2 * (r.stroke_m - x);
        let m1 = valve.mass_flow_kg_s(&r.gas, 2.5 + u, p1);
        let m2 = valve.mass_flow_kg_s(&r.gas, 2.5 - u, p2);
        (r.area1_m2 * k / v1 * r.gas.rt_j_per_kg * m1 - r.area2_m2 * k / v2 * r.gas.rt_j_per_kg * m2) / u
    }

    #[test]
    fn matches_eq_15_in_both_directions_over_the_stroke() {
        let r = rig();
        let g = InputGain::new(&r);
        for x in [0.0, 0.01, 0.1, 0.15, 0.29, 0.3] {
            for (p1, p2) in [(1.2e5, 4.5e5), (3e5, 3e5), (4.5e5, 1.5e5), (2e5, 1.05e5)] {
                for u in [0.7, -0.7] {
                    let expected = b_from_flows(&r, x, p1, p2, u).max(g.min_n_per_s_v);
                    let got = g.n_per_s_v(x, p1, p2, u > 0.0);
                    assert!((got / expected - 1.0).abs() < 1e-12, "x {x} p {p1} {p2} u {u}: {got} vs {expected}");
                }
            }
        }
    }

    #[test]
    fn stays_within_the_bounds_of_eq_19() {
        let r = rig();
        let g = InputGain::new(&r);
        for i in 0..=30 {
            let x = 0.3 * f64::from(i) / 30.0;
            for p1 in [1e5, 2e5, 3.5e5, 5e5] {
                for p2 in [1e5, 2e5, 3.5e5, 5e5] {
                    for ext in [true, false] {
                        let b = g.n_per_s_v(x, p1, p2, ext);
                        assert!(b >= g.min_n_per_s_v && b <= g.max_n_per_s_v * (1.0 + 1e-12), "{b}");
                    }
                }
            }
        }
        // The bounds of Eq. (19) as docs/design.md §4 writes them.
        assert!((g.max_n_per_s_v / 76_685.0 - 1.0).abs() < 1e-3, "{}", g.max_n_per_s_v);
        assert!((g.min_n_per_s_v / 53.66 - 1.0).abs() < 1e-3, "{}", g.min_n_per_s_v);
        assert_eq!(g.n_per_s_v(0.1, f64::NAN, 2e5, true), g.min_n_per_s_v);
    }
}
