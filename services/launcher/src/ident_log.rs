//! A logged run → the samples friction identification needs: the measurements of each cycle
//! (raw position and pressures, as the board read them) joined by seq with the reference the
//! controller followed in that cycle.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context};
use pneuservo_core::identify::IdentSample;
use pneuservo_core::params::Params;
use pneuservo_logger::{Log, LogEnd, Record};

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

/// Reads `path` and joins measurements with references by seq.
pub fn ident_run(path: &Path) -> anyhow::Result<IdentRun> {
    let log = Log::read(path).with_context(|| format!("cannot read the run log {}", path.display()))?;
    let params = crate::export::params_of(&log).with_context(|| format!("{}", path.display()))?;
    let mut measurements = BTreeMap::new();
    let mut references = BTreeMap::new();
    let mut trajectories = Vec::new();
    for r in &log.records {
        match r {
            Record::Measurement(m) => {
                measurements.insert(m.header.seq, (m.position_m, m.p1_pa, m.p2_pa));
            }
            Record::Trace(t) => {
                references.insert(t.header.seq, (t.x1d_m, t.x1d_dot_m_s, t.x1d_ddot_m_s2));
            }
            Record::Trajectory(t) => trajectories.push(t.spec.clone()),
            _ => {}
        }
    }
    if measurements.is_empty() || references.is_empty() {
        bail!(
            "{}: no cycles with both a measurement and a controller trace ({} measurements, {} traces): not a run of the process set with a logger",
            path.display(),
            measurements.len(),
            references.len()
        );
    }
    let samples = measurements
        .iter()
        .filter_map(|(seq, &(x, p1, p2))| {
            let &(x_ref, v_ref, a_ref) = references.get(seq)?;
            Some(IdentSample { t_s: params.period.cycle_time_s(*seq), x_m: x, p1_pa: p1, p2_pa: p2, x_ref_m: x_ref, v_ref_m_s: v_ref, a_ref_m_s2: a_ref })
        })
        .collect();
    let damaged = match &log.end {
        LogEnd::Clean => None,
        LogEnd::Truncated { offset, bytes } => Some(format!("the log ends in a truncated record ({bytes} bytes at offset {offset})")),
        LogEnd::Corrupt { offset, why } => Some(format!("the log is damaged at offset {offset} ({why})")),
    };
    Ok(IdentRun { params, samples, trajectories, damaged })
}
