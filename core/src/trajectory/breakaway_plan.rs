//! The schedule of the force-controlled break-away ramps (stage 1b of the friction experiment):
//! for each rate, a re-centring of the piston by the position loop, then one test per direction
//! (extend first). A test holds F_d = 0, ramps F_d = ±r t up to the force bound, then holds
//! F_d = 0 again. The schedule is a function of time alone, so every process evaluates the same
//! one; the slip that ends a ramp early is the force loop's business (`force_loop`).
//!
//! Why ramps: in LuGre the break-away force falls with the rate at which the force is applied
//! (Ruderman 2017), and that dependence carries v_s and n, which constant-velocity passes cannot
//! reach on a rig whose position loop is too soft to slide on the falling Stribeck branch.

/// Default ramp rates, N/s: each but the slowest twice (the slowest alone is 40 % of the
/// plan's time), the second round descending. With one test per rate and direction the
/// force sensors' noise moved v_s and n by up to 11 % between noise seeds, and the tracking
/// with the identified set by up to +24 % in peak; with these, by 6 % and +11 %.
pub const DEFAULT_RATES_N_S: [f64; 9] = [2.0, 4.0, 8.0, 16.0, 32.0, 32.0, 16.0, 8.0, 4.0];
/// Hold at F_d = 0 before a ramp (the bristles relax to the rest force), s.
pub const TEST_HOLD_S: f64 = 1.0;
/// Hold at F_d = 0 after the ramp's window (the piston stops), s.
pub const TEST_AFTER_S: f64 = 1.0;
/// The position loop brings the piston to the centre before each rate, s.
pub const RECENTRE_S: f64 = 2.0;
/// The default force bound is this multiple of the model's larger F_st.
pub const FORCE_BOUND_FACTOR: f64 = 1.5;

/// One break-away test at time t of the experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTest {
    /// Index of the test in the schedule.
    pub index: usize,
    /// +1 extend, -1 retract.
    pub sign: f64,
    /// |Ḟ_d| during the ramp, N/s.
    pub rate_n_s: f64,
    /// The ramp stops (and F_d returns to 0) at this |F_d|, N.
    pub force_bound_n: f64,
    /// Time since the test began, s.
    pub t_in_s: f64,
}

impl ForceTest {
    /// Length of the ramp's window, s.
    pub fn ramp_s(&self) -> f64 {
        self.force_bound_n / self.rate_n_s
    }

    /// (F_d, Ḟ_d) of the schedule (before any slip), N and N/s.
    pub fn demand(&self) -> (f64, f64) {
        let t = self.t_in_s - TEST_HOLD_S;
        if t <= 0.0 || t >= self.ramp_s() {
            (0.0, 0.0)
        } else {
            (self.sign * self.rate_n_s * t, self.sign * self.rate_n_s)
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct BreakawayPlan {
    /// Where the tests start (the position loop re-centres here), m.
    pub centre_m: f64,
    pub force_bound_n: f64,
    pub rates_n_s: Vec<f64>,
}

/// What the plan does at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlanPhase {
    /// The position loop holds the centre.
    Recentre,
    Test(ForceTest),
}

impl BreakawayPlan {
    pub fn new(centre_m: f64, force_bound_n: f64, rates_n_s: Vec<f64>) -> Result<BreakawayPlan, String> {
        if !(force_bound_n.is_finite() && force_bound_n > 0.0) {
            return Err(format!("force bound {force_bound_n} N must be > 0"));
        }
        if rates_n_s.is_empty() {
            return Err("no ramp rates after the force bound".into());
        }
        if let Some(r) = rates_n_s.iter().find(|r| !(r.is_finite() && **r > 0.0 && **r <= 1000.0)) {
            return Err(format!("ramp rate {r} N/s must be > 0 and <= 1000"));
        }
        Ok(BreakawayPlan { centre_m, force_bound_n, rates_n_s })
    }

    fn test_s(&self, rate: f64) -> f64 {
        TEST_HOLD_S + self.force_bound_n / rate + TEST_AFTER_S
    }

    fn rate_block_s(&self, rate: f64) -> f64 {
        RECENTRE_S + 2.0 * self.test_s(rate)
    }

    pub fn duration_s(&self) -> f64 {
        self.rates_n_s.iter().map(|&r| self.rate_block_s(r)).sum::<f64>() + RECENTRE_S
    }

    /// Number of tests.
    pub fn tests(&self) -> usize {
        2 * self.rates_n_s.len()
    }

    /// The phase `t_s` after the plan began (past its end: re-centre).
    pub fn phase(&self, t_s: f64) -> PlanPhase {
        let mut t = t_s;
        for (i, &rate) in self.rates_n_s.iter().enumerate() {
            let block = self.rate_block_s(rate);
            if t < block {
                let t = t - RECENTRE_S;
                if t < 0.0 {
                    return PlanPhase::Recentre;
                }
                let test = self.test_s(rate);
                let second = t >= test;
                return PlanPhase::Test(ForceTest {
                    index: 2 * i + usize::from(second),
                    sign: if second { -1.0 } else { 1.0 },
                    rate_n_s: rate,
                    force_bound_n: self.force_bound_n,
                    t_in_s: if second { t - test } else { t },
                });
            }
            t -= block;
        }
        PlanPhase::Recentre
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_rate_recentres_then_tests_both_directions() {
        let p = BreakawayPlan::new(0.15, 40.0, vec![4.0, 8.0]).expect("valid");
        assert_eq!(p.phase(1.0), PlanPhase::Recentre);
        let PlanPhase::Test(t) = p.phase(RECENTRE_S + TEST_HOLD_S + 2.5) else { panic!("a test") };
        assert_eq!((t.index, t.sign, t.rate_n_s), (0, 1.0, 4.0));
        assert!((t.demand().0 - 10.0).abs() < 1e-9 && t.demand().1 == 4.0);
        let test = TEST_HOLD_S + 10.0 + TEST_AFTER_S;
        let PlanPhase::Test(t) = p.phase(RECENTRE_S + test + TEST_HOLD_S + 1.0) else { panic!("a test") };
        assert_eq!((t.index, t.sign), (1, -1.0));
        assert!((t.demand().0 + 4.0).abs() < 1e-9);
        // After the ramp's window the demand is back at zero.
        let PlanPhase::Test(t) = p.phase(RECENTRE_S + test + TEST_HOLD_S + 10.5) else { panic!("a test") };
        assert_eq!(t.demand(), (0.0, 0.0));
        let second = RECENTRE_S + 2.0 * test;
        assert_eq!(p.phase(second + 1.0), PlanPhase::Recentre);
        let PlanPhase::Test(t) = p.phase(second + RECENTRE_S + 0.5) else { panic!("a test") };
        assert_eq!((t.index, t.rate_n_s), (2, 8.0));
        assert_eq!(p.phase(p.duration_s() + 1.0), PlanPhase::Recentre);
        assert_eq!(p.tests(), 4);
    }

    #[test]
    fn bad_numbers_are_named() {
        assert!(BreakawayPlan::new(0.15, 0.0, vec![2.0]).expect_err("bound").contains("force bound 0 N"));
        assert!(BreakawayPlan::new(0.15, 40.0, vec![]).expect_err("none").contains("no ramp rates"));
        assert!(BreakawayPlan::new(0.15, 40.0, vec![2.0, -1.0]).expect_err("neg").contains("ramp rate -1 N/s"));
    }
}
