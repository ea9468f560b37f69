//! Following `pneuservo/operator/change`: a live parameter change (`pneuservo set`) is checked by
//! every follower against the config it runs (`pneuservo_core::config::live::apply`: the file's
//! rules, `Params::new`, nothing a restart needs changed), answered on
//! `pneuservo/operator/change_ack`, and put in force at its announced cycle, so every process
//! switches in the same cycle.

use pneuservo_core::config::live::{self, ChangeDocument};
use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;

use pneuservo_interfaces::ports::{self, PortError, Ports, Publisher, Subscriber};
use pneuservo_interfaces::samples::{CycleHeader, TrajectoryAck};
use pneuservo_interfaces::topics::{Role, CHANGE_ACK, OPERATOR_CHANGE};
use pneuservo_interfaces::OperatorChange;

use crate::trajectory::Verdict;

/// A change accepted and not yet in force.
#[derive(Debug, Clone, PartialEq)]
struct Pending {
    generation: u64,
    start_seq: u64,
    config: Config,
    params: Params,
}

/// The change in force and those accepted for later cycles, with no IPC: what a stage or the
/// clock master asks each cycle, and what a test builds by hand.
#[derive(Debug, Clone)]
pub struct ChangeSchedule {
    config: Config,
    params: Params,
    in_force: u64,
    pending: Vec<Pending>,
    /// The text of the newest generation accepted: the same generation with another text is a
    /// second publisher's, not a history replayed.
    newest_text: String,
    rejected: u64,
}

impl ChangeSchedule {
    /// The schedule of a process that runs `config`, validated and designed as `params`.
    pub fn new(config: Config, params: Params) -> ChangeSchedule {
        ChangeSchedule { config, params, in_force: 0, pending: Vec::new(), newest_text: String::new(), rejected: 0 }
    }

    /// The newest change accepted (0: none), in force or pending.
    pub fn newest(&self) -> u64 {
        self.pending.last().map_or(self.in_force, |p| p.generation)
    }

    /// The config and parameters the next change is checked against: the newest accepted.
    fn newest_config(&self) -> (&Config, &Params) {
        self.pending.last().map_or((&self.config, &self.params), |p| (&p.config, &p.params))
    }

    /// Takes in one published change: a generation not newer than the newest accepted is
    /// ignored (quietly if it is one accepted: a history replayed), a change that does not pass
    /// is rejected with its key and reason in the log.
    pub fn take(&mut self, msg: &OperatorChange) -> Verdict {
        let (generation, start_seq) = (msg.generation, msg.header.seq);
        let newest = self.newest();
        if generation <= newest {
            if generation == newest && msg.text_str() == self.newest_text {
                tracing::debug!(generation, start_seq, "change again: already held");
                return Verdict::Already;
            }
            self.rejected += 1;
            tracing::warn!(generation, start_seq, newest, "ignored change: generation {generation} is not newer than generation {newest} (another `pneuservo set` came first)");
            return Verdict::StaleGeneration { in_force: newest };
        }
        let doc = match ChangeDocument::from_toml_str(msg.text_str()) {
            Ok(doc) => doc,
            Err(e) => {
                self.rejected += 1;
                tracing::error!(generation, start_seq, "rejected change: {e}");
                return Verdict::Invalid;
            }
        };
        let (config, params) = self.newest_config();
        match live::apply(config, params, &doc) {
            Ok((config, params)) => {
                tracing::info!(generation, start_seq, keys = ?doc.keys(), "change accepted");
                self.pending.retain(|p| p.start_seq < start_seq);
                self.pending.push(Pending { generation, start_seq, config, params });
                self.newest_text = msg.text_str().to_string();
                Verdict::Accepted
            }
            Err(e) => {
                self.rejected += 1;
                tracing::error!(generation, start_seq, "rejected change: {e}");
                Verdict::Invalid
            }
        }
    }

    /// Puts in force every change due by cycle `k`; the new config and parameters if any was.
    pub fn due(&mut self, k: u64) -> Option<(&Config, &Params)> {
        let n = self.pending.iter().take_while(|p| p.start_seq <= k).count();
        let last = self.pending.drain(..n).last()?;
        tracing::info!(generation = last.generation, seq = k, start_seq = last.start_seq, "change in force");
        (self.config, self.params, self.in_force) = (last.config, last.params, last.generation);
        Some((&self.config, &self.params))
    }

    /// The generation in force (0: the run's first config).
    pub fn in_force(&self) -> u64 {
        self.in_force
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Ignored and rejected changes.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// A [`ChangeSchedule`] fed from `operator/change`, answering each change on
/// `operator/change_ack`.
#[derive(Debug)]
pub struct ChangeFollower {
    subscriber: Subscriber<OperatorChange>,
    acks: Publisher<TrajectoryAck>,
    role: Role,
    schedule: ChangeSchedule,
}

impl ChangeFollower {
    /// Subscribes `role` to the changes and announces it on the acknowledgements.
    pub fn new(ports: &Ports, role: Role, config: Config, params: Params) -> Result<ChangeFollower, PortError> {
        let subscriber = ports.subscriber(&OPERATOR_CHANGE, 4)?;
        let acks = ports.publisher(&CHANGE_ACK)?;
        let follower = ChangeFollower { subscriber, acks, role, schedule: ChangeSchedule::new(config, params) };
        follower.answer(&TrajectoryAck { role: role as u32, ..TrajectoryAck::default() });
        Ok(follower)
    }

    /// Takes in newly published changes, answering each.
    pub fn poll(&mut self) {
        while let Ok(Some(sample)) = self.subscriber.receive() {
            let msg = *sample.payload();
            drop(sample);
            let verdict = self.schedule.take(&msg);
            self.answer(&TrajectoryAck {
                header: CycleHeader { seq: msg.header.seq, t_ns: msg.header.t_ns },
                generation: msg.generation,
                in_force: self.schedule.newest(),
                role: self.role as u32,
                verdict: verdict.code().into(),
            });
        }
        ports::update_connections(&self.acks);
    }

    fn answer(&self, ack: &TrajectoryAck) {
        // An answer that cannot go out costs `pneuservo set` its confirmation, not the loop.
        if let Err(e) = self.acks.send_copy(*ack) {
            tracing::warn!(generation = ack.generation, "cannot publish the change acknowledgement: {e:?}");
        }
    }

    pub fn due(&mut self, k: u64) -> Option<(&Config, &Params)> {
        self.schedule.due(k)
    }

    pub fn schedule(&self) -> &ChangeSchedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_core::config::live::layer_of;

    fn change(config: &Config, sets: &[&str], generation: u64, start_seq: u64) -> OperatorChange {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let layer = layer_of(config, &sets).expect("live keys");
        let (_, validated) = live::check(config, &Params::designed(config).expect("valid"), &layer).expect("valid");
        let design = pneuservo_core::design::resolve(&validated);
        let text = ChangeDocument { layer, design }.to_toml_string();
        OperatorChange::new(&text, generation, start_seq, 1_000_000).expect("fits")
    }

    #[test]
    fn a_change_is_in_force_from_its_cycle_and_a_stale_or_bad_one_is_refused() {
        let config = Config::default();
        let mut s = ChangeSchedule::new(config.clone(), Params::designed(&config).expect("valid"));
        let tau = change(&config, &["observer.tau_z_per_s=20"], 1, 100);
        assert_eq!(s.take(&tau), Verdict::Accepted);
        assert_eq!(s.take(&tau), Verdict::Already);
        assert_eq!((s.newest(), s.in_force()), (1, 0));
        assert!(s.due(99).is_none());
        let (_, params) = s.due(100).expect("due at its cycle");
        assert_eq!(params.tau_z_per_s, 20.0);
        assert!(s.due(101).is_none(), "once");
        // A second `pneuservo set` that read the same generation: not taken.
        assert_eq!(s.take(&change(&config, &["controller.kind=mss"], 1, 200)), Verdict::StaleGeneration { in_force: 1 });
        let bad = OperatorChange::new("[layer.rig]\nmass_kg = 1.0\n[design]\ntau_z_per_s = 1.0\n", 2, 200, 1).expect("fits");
        assert_eq!(s.take(&bad), Verdict::Invalid);
        assert_eq!(s.take(&OperatorChange::new("not toml [", 2, 200, 1).expect("fits")), Verdict::Invalid);
        assert_eq!((s.rejected(), s.params().tau_z_per_s), (3, 20.0), "the running parameters untouched");
        // Checked against the newest accepted: generation 2 keeps generation 1's τz.
        let config_1 = config.with_override("observer.tau_z_per_s=20").expect("valid");
        assert_eq!(s.take(&change(&config_1, &["controller.kind=mss"], 2, 300)), Verdict::Accepted);
        let (config_2, params_2) = s.due(350).expect("due");
        assert_eq!((config_2.observer.tau_z_per_s, params_2.tau_z_per_s), (Some(20.0), 20.0));
        assert_eq!(s.in_force(), 2);
    }
}
