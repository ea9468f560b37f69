//! Latency statistics with a fixed 1 µs histogram: O(1) per sample, no allocation in the loop.

/// Histogram bins (1 µs each); longer latencies go into the last bin (max is exact).
const BINS: usize = 20_000;

#[derive(Debug, Clone)]
pub struct LatencyStats {
    bins: Vec<u32>,
    count: u64,
    max_ns: u64,
}

impl Default for LatencyStats {
    fn default() -> Self {
        LatencyStats { bins: vec![0; BINS], count: 0, max_ns: 0 }
    }
}

impl LatencyStats {
    pub fn record(&mut self, ns: u64) {
        let bin = ((ns / 1000) as usize).min(BINS - 1);
        self.bins[bin] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// The q-quantile (0..=1), ns, to 1 µs (upper edge of its bin, capped at the max).
    pub fn quantile_ns(&self, q: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (i, n) in self.bins.iter().enumerate() {
            seen += u64::from(*n);
            if seen >= rank {
                return ((i as u64 + 1) * 1000).min(self.max_ns);
            }
        }
        self.max_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_distribution() {
        let mut s = LatencyStats::default();
        for us in 1..=1000u64 {
            s.record(us * 1000 - 500);
        }
        assert_eq!(s.quantile_ns(0.5), 500_000);
        assert_eq!(s.quantile_ns(0.99), 990_000);
        assert_eq!(s.max_ns(), 999_500);
        assert_eq!(s.quantile_ns(1.0), 999_500);
    }
}
