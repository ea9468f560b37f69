//! The MSS controller as a [`Stage`]. Per cycle k: the newest state estimate (one older than the
//! newest measurement is stale and never commanded from), the reference at t =
//! `Period::cycle_time_s(k)`, for `lugre` the observer's friction estimate of the very same seq
//! (the runtime's side input; missing or late: plain MSS for this cycle, and the mode says so),
//! then `ControlLaw::step` (MSS, or the force loop of a break-away test), rebuilt by
//! `control::law::law_for` whenever the trajectory's generation changes. A non-finite command is
//! never published: the law replaces it by neutral. A live change (`pneuservo set`: gains,
//! kind, `u_limit_v`) rebuilds the law in the cycle it is in force and switches bumplessly
//! (`control::bumpless`): the new law starts from the last command, the offset fades out.

use pneuservo_core::control::bumpless::Bumpless;
use pneuservo_core::control::law::{law_for, ControlLaw};
use pneuservo_core::config::Config;
use pneuservo_core::config::ControllerKind;
use pneuservo_core::model::friction::FrictionEstimate;
use pneuservo_core::config::params::Params;
use pneuservo_interfaces::samples::{CommandFlags, CommandMode};
use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, OBSERVER_FRICTION};
use pneuservo_interfaces::{ControllerTrace, EstimatorState, ObserverFriction, Role, Topic, ValveCommand};
use pneuservo_runtime::convert::{ControllerTraceExt, EstimatorStateExt, ObserverFrictionExt, ValveCommandExt};
use pneuservo_runtime::stage::{Cycle, InputPolicy, SideWait, Skip, Stage, StepOutput};
use pneuservo_runtime::staleness::{self, Freshness};

use crate::ControllerOptions;

/// What only the controller counts; the runtime counts the rest.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct ControlCounters {
    pub fallback_cycles: u64,
    pub non_finite: u64,
}

#[derive(Debug)]
pub struct ControllerStage {
    params: Params,
    opts: ControllerOptions,
    lugre: bool,
    /// The law of the trajectory generation it was designed for.
    law: Option<(u64, ControlLaw)>,
    last_commanded: Option<u64>,
    counters: ControlCounters,
    /// The config it runs, when it follows the live changes.
    config: Option<Config>,
    /// A live change is in force: the next command starts the bumpless transfer.
    switching: bool,
    /// The fading offset of the last switch.
    bumpless: Option<Bumpless>,
    /// The command last published, V.
    last_u_v: Option<f64>,
}

impl ControllerStage {
    pub fn new(params: &Params, opts: &ControllerOptions) -> ControllerStage {
        ControllerStage {
            params: params.clone(),
            opts: opts.clone(),
            lugre: params.controller.kind == ControllerKind::Lugre,
            law: None,
            last_commanded: None,
            counters: ControlCounters::default(),
            config: None,
            switching: false,
            bumpless: None,
            last_u_v: None,
        }
    }

    /// The stage following the live changes of `config` (what `params` were resolved from).
    pub fn following(mut self, config: &Config) -> ControllerStage {
        self.config = Some(config.clone());
        self
    }

    pub fn counters(&self) -> ControlCounters {
        self.counters
    }

    /// A newer cycle has begun (the chain's rule, [`staleness`]), or this one was commanded
    /// already.
    fn is_stale(&self, cycle: &Cycle<'_>) -> bool {
        let seq = cycle.header.seq;
        cycle.newest_measurement.is_some_and(|n| staleness::freshness(seq, n) == Freshness::Stale) || self.last_commanded == Some(seq)
    }

    /// The friction estimate the law uses and the mode it runs in.
    fn friction(&mut self, seq: u64, side: Option<&ObserverFriction>) -> (FrictionEstimate, CommandMode) {
        if !self.lugre {
            return (FrictionEstimate::default(), CommandMode::Mss);
        }
        match side {
            Some(f) => (f.estimate(), CommandMode::Lugre),
            None => {
                self.counters.fallback_cycles += 1;
                let fallback_cycles = self.counters.fallback_cycles;
                if fallback_cycles == 1 || fallback_cycles % 1000 == 0 {
                    tracing::warn!(seq, fallback_cycles, "no friction estimate for this cycle: plain MSS");
                }
                (FrictionEstimate::default(), CommandMode::LugreFallbackMss)
            }
        }
    }
}

impl Stage for ControllerStage {
    type Input = EstimatorState;
    type Output = ValveCommand;
    type Trace = ControllerTrace;
    type Side = ObserverFriction;
    const ROLE: Role = Role::Controller;
    const INPUT: Topic<EstimatorState> = ESTIMATOR_STATE;
    const OUTPUT: Topic<ValveCommand> = CONTROLLER_COMMAND;
    const TRACE: Option<Topic<ControllerTrace>> = Some(CONTROLLER_TRACE);
    const SIDE: Option<Topic<ObserverFriction>> = Some(OBSERVER_FRICTION);
    const INPUT_POLICY: InputPolicy = InputPolicy::Newest;
    const FOLLOWS_TRAJECTORY: bool = true;
    const WATCHES_MEASUREMENT: bool = true;

    /// `lugre` waits for the friction estimate of the cycle (in lockstep as long as the observer
    /// runs). Plain MSS does not use it, but in lockstep waits for it all the same: else the
    /// chain outruns the observer, whose input queue overflows (its estimates lose cycles, and
    /// the log's record count depends on timing).
    fn side_wait(&self, cycle: &Cycle<'_>, _: &EstimatorState) -> Option<SideWait> {
        if self.is_stale(cycle) || cycle.trajectory.active_at(cycle.header.seq).is_none() {
            return None;
        }
        match (self.lugre, self.opts.lockstep) {
            (_, true) => Some(SideWait::WhilePublished),
            (true, false) => Some(SideWait::For(self.opts.friction_wait)),
            (false, false) => None,
        }
    }

    fn step(&mut self, cycle: &Cycle<'_>, state: &EstimatorState, side: Option<&ObserverFriction>) -> StepOutput<ValveCommand, ControllerTrace> {
        let seq = cycle.header.seq;
        if self.is_stale(cycle) {
            return StepOutput::Skip(Skip::Stale);
        }
        let Some((reference, active)) = cycle.trajectory.reference_at(seq) else {
            return StepOutput::Skip(Skip::NoReference);
        };
        let generation = active.generation;
        let (friction, mode) = self.friction(seq, side);
        let law = match self.law.take() {
            Some((g, law)) if g == generation => law,
            _ => law_for(&self.params, &active.trajectory),
        };
        let (_, law) = self.law.insert((generation, law));
        // The trajectory's own time, as `reference_at` evaluates it: it selects a break-away test.
        let t_s = self.params.period.cycle_time_s(seq - active.start_seq);
        let mut control = law.step(t_s, &reference, &state.estimate(), &friction);
        if std::mem::take(&mut self.switching) {
            self.bumpless = self.last_u_v.map(|last_u_v| Bumpless::start(last_u_v, &control, self.params.period.s));
        }
        if let Some(b) = self.bumpless.as_mut() {
            b.apply(&mut control, self.params.controller.u_limit_v);
            if b.done() {
                self.bumpless = None;
            }
        }
        if !control.non_finite {
            self.last_u_v = Some(control.u_v);
        }
        let mode = if control.force_test { CommandMode::ForceTest } else { mode };
        // The law is this process's one guard before the valves: a non-finite u comes out as 0,
        // flagged.
        let command = ValveCommand::from_control(cycle.header, &control, mode);
        if command.flags.contains(CommandFlags::NON_FINITE) {
            self.counters.non_finite += 1;
            let non_finite = self.counters.non_finite;
            if non_finite == 1 || non_finite % 1000 == 0 {
                tracing::warn!(seq, non_finite, "non-finite control input: neutral command");
            }
        }
        let trace = ControllerTrace::from_control(cycle.header, &reference, &control, friction.friction_hat_n, mode, generation as u32);
        self.last_commanded = Some(seq);
        StepOutput::Publish { output: command, trace: Some(trace) }
    }

    /// A new run: the law's memory (the dead-time predictor) belongs to the old one.
    fn reset(&mut self) {
        self.law = None;
        self.last_commanded = None;
        self.switching = false;
        self.bumpless = None;
        self.last_u_v = None;
    }

    fn live_config(&self) -> Option<&Config> {
        self.config.as_ref()
    }

    /// The new parameters from cycle `seq`: the law is rebuilt in that cycle's step, which
    /// starts the bumpless transfer from the last command.
    fn retune(&mut self, config: &Config, params: &Params, seq: u64) {
        tracing::info!(seq, kind = ?params.controller.kind, profile = ?params.controller.profile, u_limit_v = params.controller.u_limit_v, "controller retuned");
        self.law = None;
        self.switching = true;
        self.params = params.clone();
        self.lugre = params.controller.kind == ControllerKind::Lugre;
        self.config = Some(config.clone());
    }

    fn started(&self, domain: &str) {
        tracing::info!(kind = ?self.params.controller.kind, lockstep = self.opts.lockstep, domain, "controller up");
    }
}

#[cfg(test)]
mod tests;
