//! Joins the samples of the topics into one [`ViewerCycle`] per `seq`, for the live bridge and
//! for `log to-rrd` alike, so both recordings hold the same values.

use std::collections::BTreeMap;

use pneuservo_interfaces::samples::NO_LATENCY;
use pneuservo_interfaces::{ControllerTrace, EstimatorState, IoStatus, Measurement, ObserverFriction, PlantTruth, ValveCommand};

use crate::ViewerCycle;

/// Cycles being filled, by `seq`.
#[derive(Debug, Default)]
pub struct CycleAssembler {
    period_ns: u64,
    open: BTreeMap<u64, ViewerCycle>,
    /// Newest `seq` the clock master has reported on io/status.
    newest_status: Option<u64>,
    /// Highest `seq` already handed out: later samples of it are too late and dropped.
    emitted_up_to: Option<u64>,
    late: u64,
}

impl CycleAssembler {
    pub fn new(period_ns: u64) -> CycleAssembler {
        CycleAssembler { period_ns, ..CycleAssembler::default() }
    }

    fn cycle(&mut self, seq: u64) -> Option<&mut ViewerCycle> {
        if self.emitted_up_to.is_some_and(|e| seq <= e) {
            self.late += 1;
            return None;
        }
        let t_ns = seq.saturating_mul(self.period_ns);
        Some(self.open.entry(seq).or_insert_with(|| ViewerCycle::empty(seq, t_ns)))
    }

    pub fn measurement(&mut self, m: &Measurement) {
        if let Some(c) = self.cycle(m.header.seq) {
            c.x_m = m.position_m;
            c.p1_pa = m.p1_pa;
            c.p2_pa = m.p2_pa;
        }
    }

    pub fn truth(&mut self, t: &PlantTruth) {
        if let Some(c) = self.cycle(t.header.seq) {
            c.x_true_m = t.x_m;
            c.v_true_m_s = t.v_m_s;
            c.friction_true_n = t.friction_n;
        }
    }

    pub fn state(&mut self, s: &EstimatorState) {
        if let Some(c) = self.cycle(s.header.seq) {
            c.v_hat_m_s = s.x2_m_s;
        }
    }

    /// The observer's estimate; the controller's trace (what it actually used) wins if both come.
    pub fn friction(&mut self, f: &ObserverFriction) {
        if let Some(c) = self.cycle(f.header.seq) {
            if c.friction_hat_n.is_nan() {
                c.friction_hat_n = f.friction_hat_n;
            }
        }
    }

    pub fn command(&mut self, v: &ValveCommand) {
        if let Some(c) = self.cycle(v.header.seq) {
            c.u_v = v.u_v;
            c.u1_v = v.u1_v;
            c.u2_v = v.u2_v;
        }
    }

    pub fn trace(&mut self, t: &ControllerTrace) {
        if let Some(c) = self.cycle(t.header.seq) {
            c.x_ref_m = t.x1d_m;
            c.friction_hat_n = t.friction_hat_n;
            c.s1_m = t.s1_m;
            c.s2_m_s = t.s2_m_s;
            c.s3_n = t.s3_n;
        }
    }

    pub fn status(&mut self, s: &IoStatus) {
        let seq = s.header.seq;
        self.newest_status = Some(self.newest_status.map_or(seq, |n| n.max(seq)));
        if let Some(c) = self.cycle(seq) {
            c.latency_us = if s.command_latency_ns == NO_LATENCY { f64::NAN } else { s.command_latency_ns as f64 / 1e3 };
            c.missed_cycles = s.missed_cycles;
        }
    }

    /// Cycles that are done: the clock master reports a cycle's status only after its command
    /// came (or its deadline passed), so a cycle `lag` cycles older than the newest status has
    /// all its samples, whatever order the subscribers were drained in.
    pub fn ready(&mut self, lag: u64) -> Vec<ViewerCycle> {
        let Some(newest) = self.newest_status else { return Vec::new() };
        let Some(limit) = newest.checked_sub(lag) else { return Vec::new() };
        let rest = self.open.split_off(&(limit + 1));
        let done = std::mem::replace(&mut self.open, rest);
        self.mark_emitted(&done);
        done.into_values().collect()
    }

    /// Every cycle still open (at the end of a run).
    pub fn drain_all(&mut self) -> Vec<ViewerCycle> {
        let done = std::mem::take(&mut self.open);
        self.mark_emitted(&done);
        done.into_values().collect()
    }

    fn mark_emitted(&mut self, done: &BTreeMap<u64, ViewerCycle>) {
        if let Some((&last, _)) = done.last_key_value() {
            self.emitted_up_to = Some(self.emitted_up_to.map_or(last, |e| e.max(last)));
        }
    }

    /// Cycles being filled.
    pub fn open_cycles(&self) -> usize {
        self.open.len()
    }

    /// Samples that came after their cycle had been handed out.
    pub fn late(&self) -> u64 {
        self.late
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_interfaces::CycleHeader;

    #[test]
    fn joins_by_seq_and_waits_for_the_status_lag() {
        let mut a = CycleAssembler::new(1_000_000);
        for seq in 0..10u64 {
            let header = CycleHeader::new(seq, 1_000_000);
            a.measurement(&Measurement { header, position_m: seq as f64, ..Default::default() });
            a.command(&ValveCommand { header, u_v: 1.0, ..Default::default() });
            a.status(&IoStatus { header, command_latency_ns: 20_000, missed_cycles: 0, ..Default::default() });
        }
        let done = a.ready(2);
        assert_eq!(done.iter().map(|c| c.seq).collect::<Vec<_>>(), (0..=7).collect::<Vec<_>>());
        assert_eq!(done[3].x_m, 3.0);
        assert_eq!(done[3].latency_us, 20.0);
        assert_eq!(done[3].t_ns, 3_000_000);
        // A sample of a cycle already handed out is counted, not reopened.
        a.measurement(&Measurement { header: CycleHeader::new(5, 1_000_000), ..Default::default() });
        assert_eq!(a.late(), 1);
        assert_eq!(a.drain_all().len(), 2);
    }
}
