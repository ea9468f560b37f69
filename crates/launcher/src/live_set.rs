//! `pneuservo set KEY=VALUE...`: a live parameter change of a running set. The keys are checked
//! here, against the running config, by the rules every process applies
//! (`pneuservo_core::config::live`: live keys only, the file's TOML rules, `Params::new`, nothing a
//! restart needs changed); a refusal names each key and why, and nothing is published. An
//! accepted change, with the design resolved once for it, goes out on `pneuservo/operator/change`
//! with the next generation and a start cycle a lead after the newest one, as a trajectory change
//! does; every follower answers on `pneuservo/operator/change_ack`. From the moment it is
//! published the run's files hold the new config (a stage restarting then runs it). One change at
//! a time per domain ([`crate::change_lock`]): a second operator waits for the first, a request
//! that waits longer than its timeout is refused as rate limited.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use pneuservo_core::config::live::{self, ChangeDocument, Refusal};
use pneuservo_core::config::params::{Params, ResolvedDesign};
use pneuservo_core::config::Config;
use pneuservo_interfaces::ports::{self, Ports};
use pneuservo_interfaces::topics::{Role, CHANGE_ACK, IO_STATUS, OPERATOR_CHANGE};
use pneuservo_interfaces::OperatorChange;
use pneuservo_runtime::resolved_file::ResolvedFile;

use crate::change_lock::ChangeLock;
use crate::operator::{verdicts, wait_for_answers, Seen, DISCOVERY, LINGER, REQUIRED};
use crate::run_files::RunState;

/// What `pneuservo set` did.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveSet {
    pub generation: u64,
    /// The cycle from which the change is in force, in every follower.
    pub start_seq: u64,
    /// The cycle the set was at when we looked.
    pub current_seq: u64,
    /// The changed keys and values.
    pub summary: String,
    pub taken_by: Vec<Role>,
    /// From the start of the command to the last answer, and to the set passing `start_seq`.
    pub answered_after: Duration,
    pub in_force_after: Duration,
}

/// The keys refused; the running set was not touched.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("refused, the running set is not touched:\n{}", .0.iter().map(|r| format!("  {r}")).collect::<Vec<_>>().join("\n"))]
pub struct Refused(pub Vec<Refusal>);

/// The running set's config: from the files of its launcher (`pneuservo up`), else `config_file`
/// (a set started otherwise, e.g. by systemd: its config file, changes made earlier not in it).
struct Running {
    config: Config,
    params: Params,
    generation: u64,
    state: Option<RunState>,
}

fn running(domain: &str, config_file: Option<&Path>) -> anyhow::Result<Running> {
    if let Some(path) = config_file {
        let loaded = pneuservo_runtime::config_file::load(Some(path), &[])?;
        return Ok(Running { config: loaded.config, params: loaded.params, generation: 0, state: None });
    }
    let Some(state) = RunState::find(domain) else {
        bail!("no run of `pneuservo up` in domain `{domain}` on this machine (a set started otherwise: give its --config)");
    };
    let resolved = ResolvedFile::read(&state.resolved)?;
    let params = Params::new(&resolved.config).with_context(|| format!("the run's config {}", state.resolved.display()))?.with_design(&resolved.design);
    Ok(Running { config: resolved.config, params, generation: resolved.change_generation, state: Some(state) })
}

/// The change of `sets` to the running `config`: the document and the new config, or every
/// refusal. The design step runs on a thread of its own at a lower priority while `meanwhile`
/// runs here (joining the set).
/// `cached` gives the design of a config resolved earlier in the run, which skips the step.
pub fn change_document<T>(
    config: &Config,
    params: &Params,
    sets: &[String],
    cached: impl Fn(&Config) -> Option<ResolvedDesign>,
    meanwhile: impl FnOnce() -> T,
) -> Result<(ChangeDocument, Config, T), Refused> {
    let layer = live::layer_of(config, sets).map_err(Refused)?;
    let (next, validated) = live::check(config, params, &layer).map_err(|r| Refused(vec![r]))?;
    if let Some(design) = cached(&next) {
        let other = meanwhile();
        return Ok((ChangeDocument { layer, design }, next, other));
    }
    let (design, other) = std::thread::scope(|s| {
        let design = s.spawn(|| {
            lower_thread_priority();
            pneuservo_core::design::resolve(&validated)
        });
        let other = meanwhile();
        // The design step panicking is a bug of core's, not a refusal: resolve it here instead.
        (design.join().unwrap_or_else(|_| pneuservo_core::design::resolve(&validated)), other)
    });
    Ok((ChangeDocument { layer, design }, next, other))
}

/// Applies `sets` to the set running in `domain`, `lead` after its newest cycle; fails with
/// [`Refused`] for keys that cannot change live or bad values (nothing published), or when a
/// follower does not answer within `timeout`.
pub fn set_live(domain: &str, iceoryx2_config: Option<&Path>, config_file: Option<&Path>, sets: &[String], lead: Duration, timeout: Duration) -> anyhow::Result<LiveSet> {
    let started = Instant::now();
    // One change at a time: the running config read here is the one the change builds on.
    let _one_at_a_time = ChangeLock::acquire(domain, timeout.max(crate::change_lock::WAIT))?;
    let run = running(domain, config_file)?;
    let period = run.params.period;
    let ports = Ports::new(domain, "operator", iceoryx2_config).with_context(|| format!("cannot join domain `{domain}`"))?;
    let status = ports.subscriber(&IO_STATUS, 64)?;
    let acks = ports.subscriber(&CHANGE_ACK, 64)?;
    let publisher = ports.publisher(&OPERATOR_CHANGE)?;
    let wake = ports.wake_notifier(&OPERATOR_CHANGE)?;
    let mut seen = Seen::default();
    let cached = |c: &Config| run.state.as_ref().and_then(|state| state.cached_design(c));
    let (doc, next, ()) = change_document(&run.config, &run.params, sets, cached, || {
        let looking = Instant::now();
        while looking.elapsed() < DISCOVERY.max(timeout / 2) {
            seen.take_status(&status, &acks);
            if seen.current_seq.is_some() && seen.clock().is_some() && REQUIRED.iter().all(|r| seen.acks.contains_key(r)) {
                break;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    })?;
    // The newest cycle once the design is done: the start lies a lead after it.
    seen.take_status(&status, &acks);
    let Some(current_seq) = seen.current_seq else {
        bail!("the set in domain `{domain}` reported no cycle (is it running, and not in lockstep or finished?)");
    };
    let in_force = seen.generation();
    if in_force > run.generation {
        bail!("the set holds change {in_force} but its run files change {}: another `pneuservo set` is under way, try again", run.generation);
    }
    let generation = run.generation + 1;
    let start_seq = current_seq + (lead.as_nanos().div_ceil(u128::from(period.ns)) as u64).max(1);
    let sample = OperatorChange::new(&doc.to_toml_string(), generation, start_seq, period.ns)?;
    publisher.send_copy(sample).map_err(|e| anyhow::anyhow!("publish the change: {e:?}"))?;
    ports::wake(&wake);
    // The run files hold the change from now on: a stage that starts again at any moment from
    // here (one killed just before, whose answer we are about to wait for) runs it, whether it
    // reads them or our history first.
    if let Some(state) = &run.state {
        let params = Params::new(&next)?.with_design(&doc.design);
        let file = ResolvedFile { change_generation: generation, ..ResolvedFile::of(&next, &params) };
        state.rewrite(&file)?;
        state.cache_design(&file);
    }
    let expected = seen.expected(&REQUIRED);
    let answers = wait_for_answers(&acks, generation, &expected, &publisher, timeout);
    let answered_after = started.elapsed();
    let (taken_by, problems) = verdicts(&expected, &answers, timeout);
    if !problems.is_empty() {
        bail!("change {generation} ({}) from cycle {start_seq} was published, but not every process took it: {}", doc.summary(), problems.join("; "));
    }
    // In force once the clock master is past its cycle; the listeners that do not answer (the
    // logger, the viewer bridge) have taken the sample by then.
    let deadline = Instant::now() + lead + LINGER;
    while seen.current_seq.is_some_and(|k| k < start_seq) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(2));
        seen.take_status(&status, &acks);
    }
    let in_force_after = started.elapsed();
    Ok(LiveSet { generation, start_seq, current_seq, summary: doc.summary(), taken_by, answered_after, in_force_after })
}

/// The calling thread's scheduling priority below the loop's (nice 10): the design step must not
/// take a core from the running set; the thread that talks to the set keeps its priority.
pub(crate) fn lower_thread_priority() {
    // SAFETY: gettid and setpriority only read their arguments; the thread id names this thread.
    let rc = unsafe { libc::setpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t, 10) };
    if rc != 0 {
        tracing::debug!("cannot lower the priority: {}", std::io::Error::last_os_error());
    }
}
