//! The events a log records (the trajectory changes and the live parameter changes of a run), as
//! the Parquet export's metadata and `log compare`'s segments see them, and the run's config at
//! any cycle from its header and its changes.

use anyhow::Context;
use pneuservo_core::config::live::{config_at as replay, ChangeDocument, LoggedChange};
use pneuservo_core::config::params::Period;
use pneuservo_core::config::Config;
use pneuservo_runlog::{Log, Record, TrajectoryRecord};
use serde::Serialize;

/// One logged event, in the form the Parquet export stores (JSON, tagged by `kind`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Event {
    /// A trajectory published to the set (the first at cycle 0, then each `pneuservo trajectory`).
    Trajectory {
        generation: u64,
        /// The cycle it starts at, and that cycle's time from the run's start, s.
        start_seq: u64,
        start_s: f64,
        spec: String,
    },
    /// A live parameter change (`pneuservo set`), in force from `start_seq`.
    Change {
        generation: u64,
        start_seq: u64,
        start_s: f64,
        /// The changed keys and values, `observer.tau_z_per_s = 20.0, ...`.
        set: String,
        /// The change's document: the keys as a config layer and the design resolved for it.
        document: String,
    },
}

/// The events of `log`, in the order the logger wrote them.
pub fn events(log: &Log, period: &Period) -> Vec<Event> {
    log.records
        .iter()
        .filter_map(|record| match record {
            Record::Trajectory(t) => {
                Some(Event::Trajectory { generation: t.generation, start_seq: t.start_seq, start_s: period.cycle_time_s(t.start_seq), spec: t.spec.clone() })
            }
            Record::Change(c) => Some(Event::Change {
                generation: c.generation,
                start_seq: c.start_seq,
                start_s: period.cycle_time_s(c.start_seq),
                set: ChangeDocument::from_toml_str(&c.text).map_or_else(|e| e.to_string(), |doc| doc.summary()),
                document: c.text.clone(),
            }),
            // Listed one by one: a new kind of record must be placed here, as an event or not.
            Record::Measurement(_)
            | Record::Truth(_)
            | Record::State(_)
            | Record::Friction(_)
            | Record::Command(_)
            | Record::Trace(_)
            | Record::Status(_)
            | Record::Stats(_) => None,
        })
        .collect()
}

/// The run's config at cycle `k`: the header's with every live change in force by `k` on top
/// (the services' rule: a generation not newer than one taken is ignored).
pub fn config_at(log: &Log, k: u64) -> anyhow::Result<Config> {
    let first = log.header.resolved()?.config;
    let docs = log
        .records
        .iter()
        .filter_map(|r| if let Record::Change(c) = r { Some(c) } else { None })
        .map(|c| Ok((c.generation, c.start_seq, ChangeDocument::from_toml_str(&c.text).with_context(|| format!("change {} in the log", c.generation))?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let changes: Vec<LoggedChange<'_>> = docs.iter().map(|(generation, start_seq, doc)| LoggedChange { generation: *generation, start_seq: *start_seq, layer: &doc.layer }).collect();
    Ok(replay(&first, &changes, k)?)
}

/// The trajectories the run ran, in the order they start, by the services' rule
/// (`pneuservo_runtime::trajectory`): a generation no newer than one already taken is ignored
/// (one published again, as after a restart, counts once), and a new one replaces those that
/// start at or after its start.
pub fn trajectories(log: &Log) -> Vec<TrajectoryRecord> {
    let mut schedule: Vec<TrajectoryRecord> = Vec::new();
    for record in &log.records {
        if let Record::Trajectory(t) = record {
            if schedule.iter().any(|a| a.generation >= t.generation) {
                continue;
            }
            schedule.retain(|a| a.start_seq < t.start_seq);
            schedule.push(t.clone());
        }
    }
    schedule
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_runlog::{LogEnd, LogHeader};

    #[test]
    fn a_generation_logged_twice_is_one_trajectory_and_each_keeps_its_start() {
        let t = |generation, start_seq, spec: &str| Record::Trajectory(TrajectoryRecord { generation, start_seq, spec: spec.into() });
        let header = LogHeader { format_version: pneuservo_runlog::FORMAT_VERSION, created_unix_ms: 0, domain: "t".into(), config_toml: String::new(), writer: "t".into(), design: None };
        let records = vec![t(1, 0, "step:0.1"), t(2, 500, "step:0.2"), t(2, 500, "step:0.2")];
        let mut log = Log { header, records, end: LogEnd::Clean };
        let specs: Vec<(u64, String)> = trajectories(&log).into_iter().map(|t| (t.start_seq, t.spec)).collect();
        assert_eq!(specs, vec![(0, "step:0.1".to_string()), (500, "step:0.2".to_string())]);
        // A newer one that starts earlier replaces the one that had not started yet.
        log.records.push(t(3, 400, "step:0.3"));
        let generations: Vec<u64> = trajectories(&log).into_iter().map(|t| t.generation).collect();
        assert_eq!(generations, vec![1, 3]);
        let period = Period::from_us(1000);
        let e = events(&log, &period);
        assert_eq!(e.len(), 4, "the events as logged");
        assert_eq!(e[1], Event::Trajectory { generation: 2, start_seq: 500, start_s: period.cycle_time_s(500), spec: "step:0.2".into() });
        let json = serde_json::to_value(&e[1]).expect("json");
        assert_eq!(json["kind"], "trajectory");
    }

    #[test]
    fn the_config_at_a_cycle_is_the_header_s_with_the_changes_in_force() {
        use pneuservo_core::config::live::layer_of;
        use pneuservo_core::config::params::Params;
        use pneuservo_runlog::ChangeRecord;
        let config_toml = "[controller]\nkind = \"lugre\"\n".to_string();
        let header = LogHeader { format_version: pneuservo_runlog::FORMAT_VERSION, created_unix_ms: 0, domain: "t".into(), config_toml, writer: "t".into(), design: None };
        let first = header.resolved().expect("valid").config;
        let change = |config: &Config, set: &str, generation, start_seq| {
            let layer = layer_of(config, &[set.to_string()]).expect("live");
            let (next, _) = pneuservo_core::config::live::check(config, &Params::new(config).expect("valid"), &layer).expect("valid");
            let design = Params::designed(&next).expect("valid").design();
            Record::Change(ChangeRecord { generation, start_seq, text: ChangeDocument { layer, design }.to_toml_string() })
        };
        let tau = first.with_override("observer.tau_z_per_s=20").expect("valid");
        let records = vec![change(&first, "observer.tau_z_per_s=20", 1, 100), change(&tau, "controller.kind=mss", 2, 200)];
        let log = Log { header, records, end: LogEnd::Clean };
        assert_eq!(config_at(&log, 99).expect("replays"), first);
        assert_eq!(config_at(&log, 150).expect("replays"), tau);
        let last = config_at(&log, 200).expect("replays");
        assert_eq!(last, tau.with_override("controller.kind=mss").expect("valid"));
        let e = events(&log, &Period::from_us(1000));
        let Event::Change { generation, start_seq, set, .. } = &e[1] else { panic!("a change: {e:?}") };
        assert_eq!((*generation, *start_seq, set.as_str()), (2, 200, "controller.kind = \"mss\""));
        assert_eq!(serde_json::to_value(&e[1]).expect("json")["kind"], "change");
    }
}
