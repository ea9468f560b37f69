//! A logged run → the samples friction identification needs: the measurements of each cycle
//! (raw position and pressures, as the board read them) joined by seq with the reference the
//! controller followed in that cycle, and in a break-away test its force demand F_d (the
//! trace's x3d in the `FORCE_TEST` mode).

use std::path::Path;

use anyhow::{bail, Context};
use pneuservo_core::identification::IdentSample;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::samples::CommandMode;
use pneuservo_runlog::{Log, LogEnd, Record};

/// One run's samples with the parameters it ran with.
#[derive(Debug, Clone)]
pub struct IdentRun {
    pub params: Params,
    pub samples: Vec<IdentSample>,
    /// The trajectories the run followed (their specs).
    pub trajectories: Vec<String>,
    /// Set if the log ends early (a truncated or damaged record); the samples before it are kept.
    pub damaged: Option<String>,
}

/// Reads `path`: the cycles that have both a measurement and a controller trace.
pub fn ident_run(path: &Path) -> anyhow::Result<IdentRun> {
    let log = Log::read(path).with_context(|| format!("cannot read the run log {}", path.display()))?;
    let params = crate::export::params_of(&log).with_context(|| format!("{}", path.display()))?;
    let trajectories = log.records.iter().filter_map(|r| if let Record::Trajectory(t) = r { Some(t.spec.clone()) } else { None }).collect();
    let (mut measurements, mut references) = (0, 0);
    let mut samples = Vec::new();
    for cycle in log.cycles() {
        measurements += usize::from(cycle.measurement.is_some());
        references += usize::from(cycle.trace.is_some());
        if let (Some(m), Some(t)) = (cycle.measurement, cycle.trace) {
            samples.push(IdentSample {
                t_s: params.period.cycle_time_s(cycle.seq),
                x_m: m.position_m,
                p1_pa: m.p1_pa,
                p2_pa: m.p2_pa,
                x_ref_m: t.x1d_m,
                v_ref_m_s: t.x1d_dot_m_s,
                a_ref_m_s2: t.x1d_ddot_m_s2,
                force_test: t.mode == u32::from(CommandMode::ForceTest),
                force_demand_n: if t.mode == u32::from(CommandMode::ForceTest) { t.x3d_n } else { 0.0 },
            });
        }
    }
    if measurements == 0 || references == 0 {
        bail!(
            "{}: no cycles with both a measurement and a controller trace ({measurements} measurements, {references} traces): not a run of the process set with a logger",
            path.display(),
        );
    }
    let damaged = (log.end != LogEnd::Clean).then(|| log.end.to_string());
    Ok(IdentRun { params, samples, trajectories, damaged })
}
