//! The control period, the one time base every process and the simulation count cycles in.

/// The control period, exact in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    pub ns: u64,
    pub s: f64,
}

impl Period {
    pub fn from_us(us: u32) -> Period {
        Period { ns: u64::from(us) * 1000, s: f64::from(us) * 1e-6 }
    }

    /// Cycle time of cycle `k` in seconds: the one definition used by every process.
    pub fn cycle_time_s(&self, k: u64) -> f64 {
        k as f64 * self.s
    }

    pub fn cycle_time_ns(&self, k: u64) -> u64 {
        k * self.ns
    }
}
