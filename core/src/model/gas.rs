//! Compressible flow through a valve orifice (docs/design.md §3, Eqs. 2-3).

/// Air as an ideal gas, with the constants the flow equations need precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gas {
    /// Ratio of specific heats k.
    pub heat_ratio: f64,
    /// R, J/(kg K).
    pub gas_constant_j_per_kg_k: f64,
    /// T, K.
    pub temperature_k: f64,
    /// R T, J/kg.
    pub rt_j_per_kg: f64,
    /// sqrt(k / (R T)), s/m.
    pub sqrt_k_over_rt: f64,
    /// sqrt(k R T), m/s.
    pub sqrt_krt: f64,
    /// Critical pressure ratio c = (2/(k+1))^(k/(k-1)).
    pub critical_ratio: f64,
    /// β at the critical ratio: the choked value (0.578 for k = 1.3997).
    pub choked_beta: f64,
    inv_k: f64,
    beta_scale: f64,
}

impl Gas {
    /// `heat_ratio` must be > 1; validated by [`crate::config::params::Params::new`].
    pub fn new(heat_ratio: f64, gas_constant_j_per_kg_k: f64, temperature_k: f64) -> Gas {
        let k = heat_ratio;
        let critical_ratio = (2.0 / (k + 1.0)).powf(k / (k - 1.0));
        let mut gas = Gas {
            heat_ratio: k,
            gas_constant_j_per_kg_k,
            temperature_k,
            rt_j_per_kg: gas_constant_j_per_kg_k * temperature_k,
            sqrt_k_over_rt: (k / (gas_constant_j_per_kg_k * temperature_k)).sqrt(),
            sqrt_krt: (k * gas_constant_j_per_kg_k * temperature_k).sqrt(),
            critical_ratio,
            choked_beta: 0.0,
            inv_k: 1.0 / k,
            beta_scale: (2.0 / (k - 1.0)).sqrt(),
        };
        gas.choked_beta = gas.unchoked_beta(critical_ratio);
        gas
    }

    /// sqrt(2/(k-1)) r^((k+1)/(2k)) sqrt(r^((1-k)/k) - 1), rewritten with one `powf`:
    /// with e = r^(1/k) it equals sqrt(2/(k-1)) sqrt(e (e - r)).
    fn unchoked_beta(&self, r: f64) -> f64 {
        let e = r.powf(self.inv_k);
        self.beta_scale * (e * (e - r)).max(0.0).sqrt()
    }

    /// Flow function β of the pressure ratio r = p_down / p_up.
    pub fn beta(&self, r: f64) -> f64 {
        if r >= 1.0 {
            0.0
        } else if r >= self.critical_ratio {
            self.unchoked_beta(r)
        } else {
            self.choked_beta
        }
    }
}

/// The valve pair's common characteristic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    pub charge_gain_m2_per_v: f64,
    pub vent_gain_m2_per_v: f64,
    pub supply_pa: f64,
    pub atmosphere_pa: f64,
}

/// Valve command at which all ports are closed, V.
pub const VALVE_NEUTRAL_V: f64 = 2.5;

/// The two valve commands of one control input u: [2.5 + u, 2.5 − u], V (valve 1 charges
/// chamber 1 while valve 2 vents chamber 2). The one place the pair is derived, by the law and by
/// whatever applies a command that carries u alone.
pub fn valve_pair_v(u_v: f64) -> [f64; 2] {
    [VALVE_NEUTRAL_V + u_v, VALVE_NEUTRAL_V - u_v]
}

impl Valve {
    /// Mass flow into a chamber at pressure `p_pa` for command `u_v` (0-5 V), kg/s.
    /// Charging (u >= 2.5) from the supply, venting (u < 2.5) to the atmosphere (negative).
    pub fn mass_flow_kg_s(&self, gas: &Gas, u_v: f64, p_pa: f64) -> f64 {
        let opening = u_v - VALVE_NEUTRAL_V;
        if opening >= 0.0 {
            gas.beta(p_pa / self.supply_pa) * self.supply_pa * gas.sqrt_k_over_rt * self.charge_gain_m2_per_v * opening
        } else {
            gas.beta(self.atmosphere_pa / p_pa) * p_pa * gas.sqrt_k_over_rt * self.vent_gain_m2_per_v * opening
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn air() -> Gas {
        Gas::new(1.3997, 287.0, 295.0)
    }

    /// The formula exactly as printed, for comparison with the rewritten one.
    fn beta_literal(k: f64, r: f64) -> f64 {
        (2.0 / (k - 1.0)).sqrt() * r.powf((k + 1.0) / (2.0 * k)) * (r.powf((1.0 - k) / k) - 1.0).sqrt()
    }

    #[test]
    fn beta_is_zero_without_a_pressure_drop() {
        let g = air();
        assert_eq!(g.beta(1.0), 0.0);
        assert_eq!(g.beta(1.3), 0.0);
    }

    #[test]
    fn beta_matches_the_printed_formula() {
        let g = air();
        for i in 0..=100 {
            let r = g.critical_ratio + (1.0 - g.critical_ratio) * f64::from(i) / 100.0;
            let lit = beta_literal(1.3997, r);
            assert!((g.beta(r) - lit).abs() < 1e-12, "r = {r}: {} vs {lit}", g.beta(r));
        }
    }

    #[test]
    fn beta_is_continuous_at_the_critical_ratio_and_choked_below() {
        let g = air();
        assert!((g.critical_ratio - 0.5283).abs() < 1e-3, "{}", g.critical_ratio);
        assert!((g.choked_beta - 0.578).abs() < 1e-3, "{}", g.choked_beta);
        let c = g.critical_ratio;
        assert!((g.beta(c * (1.0 + 1e-9)) - g.beta(c * (1.0 - 1e-9))).abs() < 1e-9);
        assert_eq!(g.beta(0.1), g.choked_beta);
        assert_eq!(g.beta(0.0), g.choked_beta);
        // β rises monotonically from 1 down to c.
        let mut last = 0.0;
        for i in (0..100).rev() {
            let r = c + (1.0 - c) * f64::from(i) / 100.0;
            let b = g.beta(r);
            assert!(b >= last, "β not monotone at r = {r}");
            last = b;
        }
    }

    #[test]
    fn charging_flows_in_and_venting_flows_out() {
        let g = air();
        let v = Valve { charge_gain_m2_per_v: 5e-7, vent_gain_m2_per_v: 6e-7, supply_pa: 5e5, atmosphere_pa: 1e5 };
        assert!(v.mass_flow_kg_s(&g, 4.0, 2e5) > 0.0);
        assert!(v.mass_flow_kg_s(&g, 1.0, 2e5) < 0.0);
        assert_eq!(v.mass_flow_kg_s(&g, 2.5, 2e5), 0.0);
        // No flow into a chamber already at supply, none out of one at atmosphere.
        assert_eq!(v.mass_flow_kg_s(&g, 5.0, 5e5), 0.0);
        assert_eq!(v.mass_flow_kg_s(&g, 0.0, 1e5), 0.0);
        // Choked charging from atmosphere: flow = β_choked p_s sqrt(k/RT) H (u - 2.5).
        let choked = g.choked_beta * 5e5 * (1.3997f64 / (287.0 * 295.0)).sqrt() * 5e-7 * 2.5;
        assert!((v.mass_flow_kg_s(&g, 5.0, 1e5) / choked - 1.0).abs() < 1e-12);
    }
}
