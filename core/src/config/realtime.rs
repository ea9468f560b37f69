//! The `[realtime]` section: how the stages of the chain ask the kernel for real-time treatment.
//!
//! By default (`scheduling = "auto"`) the clock master and the three stages of the chain run
//! SCHED_FIFO where the kernel allows it, the clock master one step above the stages, and the
//! logger and the viewer bridge stay on the normal scheduler, below the chain. Measured on the
//! reference 2-core VM (docs/timing.md, "Scheduling"): with blocking waits FIFO held the loop
//! both quiet and with a CPU hog on both cores, where the normal scheduler missed hundreds of
//! cycles under load.

use serde::{Deserialize, Serialize};

use crate::config::validate::ParamError;

/// Which scheduler the chain asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scheduling {
    /// SCHED_FIFO where allowed (root, CAP_SYS_NICE, or RLIMIT_RTPRIO at least the priority;
    /// a lower limit lowers the priorities to it); else the normal scheduler, with a warning.
    #[default]
    Auto,
    /// SCHED_FIFO, and a service the kernel refuses it stops with an error.
    Fifo,
    /// The normal scheduler (what the process inherited is left alone).
    Normal,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealtimeConfig {
    /// "auto", "fifo" or "normal"; default "auto".
    pub scheduling: Scheduling,
    /// SCHED_FIFO priority of the clock master (plant simulator or DAQ bridge), 1 to 99, or 0 for
    /// the normal scheduler; default 20.
    pub clock_priority: u32,
    /// SCHED_FIFO priority of the state estimator, 0 to 99; default 19.
    pub estimator_priority: u32,
    /// SCHED_FIFO priority of the friction observer, 0 to 99; default 19.
    pub observer_priority: u32,
    /// SCHED_FIFO priority of the MSS controller, 0 to 99; default 19.
    pub controller_priority: u32,
    /// CPUs the clock master may run on (empty: any), e.g. [1] for a core given by isolcpus=1.
    pub cpu_affinity: Vec<u32>,
    /// Lock the clock master's pages in memory (mlockall), so the loop never waits for a
    /// page-in. Needs LimitMEMLOCK. Default false.
    pub mlockall: bool,
}

impl Default for RealtimeConfig {
    fn default() -> Self {
        RealtimeConfig {
            scheduling: Scheduling::Auto,
            clock_priority: 20,
            estimator_priority: 19,
            observer_priority: 19,
            controller_priority: 19,
            cpu_affinity: Vec::new(),
            mlockall: false,
        }
    }
}

/// A stage of the chain, as far as scheduling goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainStage {
    Clock,
    Estimator,
    Observer,
    Controller,
}

/// `[realtime]` validated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RealtimeSetup {
    pub scheduling: Scheduling,
    clock_priority: u32,
    estimator_priority: u32,
    observer_priority: u32,
    controller_priority: u32,
    pub cpu_affinity: Vec<u32>,
    pub mlockall: bool,
}

impl Default for RealtimeSetup {
    fn default() -> Self {
        RealtimeSetup::new(&RealtimeConfig::default()).expect("the default [realtime] is valid")
    }
}

impl RealtimeSetup {
    pub fn new(c: &RealtimeConfig) -> Result<RealtimeSetup, ParamError> {
        for (key, value) in [
            ("realtime.clock_priority", c.clock_priority),
            ("realtime.estimator_priority", c.estimator_priority),
            ("realtime.observer_priority", c.observer_priority),
            ("realtime.controller_priority", c.controller_priority),
        ] {
            if value > 99 {
                return Err(ParamError::new(key, value, "must be 0 (the normal scheduler) or a SCHED_FIFO priority 1 to 99"));
            }
        }
        if let Some(cpu) = c.cpu_affinity.iter().find(|c| **c >= 1024) {
            return Err(ParamError::new("realtime.cpu_affinity", cpu, "CPU numbers must be below 1024"));
        }
        Ok(RealtimeSetup {
            scheduling: c.scheduling,
            clock_priority: c.clock_priority,
            estimator_priority: c.estimator_priority,
            observer_priority: c.observer_priority,
            controller_priority: c.controller_priority,
            cpu_affinity: c.cpu_affinity.clone(),
            mlockall: c.mlockall,
        })
    }

    /// The SCHED_FIFO priority `stage` asks for and the key it comes from; None: the normal
    /// scheduler (`scheduling = "normal"` or a priority of 0).
    pub fn fifo_priority(&self, stage: ChainStage) -> Option<(u32, &'static str)> {
        let (priority, key) = match stage {
            ChainStage::Clock => (self.clock_priority, "realtime.clock_priority"),
            ChainStage::Estimator => (self.estimator_priority, "realtime.estimator_priority"),
            ChainStage::Observer => (self.observer_priority, "realtime.observer_priority"),
            ChainStage::Controller => (self.controller_priority, "realtime.controller_priority"),
        };
        (self.scheduling != Scheduling::Normal && priority > 0).then_some((priority, key))
    }

    /// The highest priority of the chain (what RLIMIT_RTPRIO must allow).
    pub fn highest_priority(&self) -> u32 {
        self.clock_priority.max(self.estimator_priority).max(self.observer_priority).max(self.controller_priority)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifo_where_allowed_by_default_with_the_clock_master_above_the_stages() {
        let setup = RealtimeSetup::default();
        assert_eq!(setup.scheduling, Scheduling::Auto);
        let clock = setup.fifo_priority(ChainStage::Clock).expect("fifo").0;
        for stage in [ChainStage::Estimator, ChainStage::Observer, ChainStage::Controller] {
            assert!(setup.fifo_priority(stage).expect("fifo").0 < clock);
        }
        assert_eq!(setup.highest_priority(), clock);
    }

    #[test]
    fn normal_or_a_zero_priority_means_the_normal_scheduler() {
        let normal = RealtimeSetup::new(&RealtimeConfig { scheduling: Scheduling::Normal, ..RealtimeConfig::default() }).expect("valid");
        assert_eq!(normal.fifo_priority(ChainStage::Clock), None);
        let off = RealtimeSetup::new(&RealtimeConfig { observer_priority: 0, ..RealtimeConfig::default() }).expect("valid");
        assert_eq!(off.fifo_priority(ChainStage::Observer), None);
        assert!(off.fifo_priority(ChainStage::Controller).is_some());
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = RealtimeSetup::new(&RealtimeConfig { estimator_priority: 120, ..RealtimeConfig::default() }).expect_err("too high");
        assert_eq!(e.key, "realtime.estimator_priority");
        let e = RealtimeSetup::new(&RealtimeConfig { cpu_affinity: vec![4096], ..RealtimeConfig::default() }).expect_err("too high");
        assert_eq!(e.key, "realtime.cpu_affinity");
    }
}
