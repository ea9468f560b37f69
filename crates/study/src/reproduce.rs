//! `pneuservo reproduce`: every scenario of docs/design.md §8, both controllers, both gain profiles and
//! both sensor profiles, run in parallel.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use pneuservo_core::simulation::closed_loop::{simulate, CycleRecord};
use pneuservo_core::config::{Config, ControllerKind, EstimatorChoice, GainProfile, SensorProfile};
use pneuservo_core::control::gains::MssGains;
use pneuservo_core::simulation::metrics::Metrics;
use pneuservo_core::config::params::Params;
use pneuservo_core::trajectory::Trajectory;
use rayon::prelude::*;

/// Which scenario group of docs/design.md §8 a case belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    Step,
    Steps,
    Sine,
    Amplitude,
    Frequency,
}

/// One reference to run.
#[derive(Debug, Clone)]
pub struct Case {
    pub scenario: Scenario,
    pub trajectory: Trajectory,
    /// The swept value: target (m), frequency (Hz) or amplitude (m).
    pub value: f64,
}

/// Gain profile, sensor profile and estimator of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant {
    pub profile: GainProfile,
    pub sensors: SensorProfile,
    pub estimator: EstimatorChoice,
}

impl Variant {
    /// Tuned gains, ideal sensors, measured velocity: the default.
    pub const IDEAL: Variant = Variant { profile: GainProfile::Tuned, sensors: SensorProfile::Paper, estimator: EstimatorChoice::Auto };
    /// The paper's literal gains, ideal sensors.
    pub const LITERAL: Variant = Variant { profile: GainProfile::Paper, sensors: SensorProfile::Paper, estimator: EstimatorChoice::Auto };
    /// Tuned gains on the rig stand-in with the paper's differentiator.
    pub const RIG: Variant = Variant { profile: GainProfile::Tuned, sensors: SensorProfile::Rig, estimator: EstimatorChoice::Differentiator };
    /// The paper's literal gains on the rig stand-in.
    pub const RIG_LITERAL: Variant = Variant { profile: GainProfile::Paper, sensors: SensorProfile::Rig, estimator: EstimatorChoice::Differentiator };
    /// The delay-aware auto design, ideal sensors (the default profile).
    pub const AUTO: Variant = Variant { profile: GainProfile::Auto, sensors: SensorProfile::Paper, estimator: EstimatorChoice::Auto };
    /// The auto design on the rig stand-in, with its default estimator (Kalman).
    pub const RIG_AUTO: Variant = Variant { profile: GainProfile::Auto, sensors: SensorProfile::Rig, estimator: EstimatorChoice::Auto };
    /// Tuned gains on the rig stand-in with our Kalman velocity estimator.
    pub const RIG_KALMAN: Variant = Variant { profile: GainProfile::Tuned, sensors: SensorProfile::Rig, estimator: EstimatorChoice::Kalman };
    pub const ALL: [Variant; 7] =
        [Variant::IDEAL, Variant::LITERAL, Variant::RIG, Variant::RIG_LITERAL, Variant::RIG_KALMAN, Variant::AUTO, Variant::RIG_AUTO];
}

/// Amplitudes of the amplitude sweep (Fig. 13), m.
pub const AMPLITUDES_M: [f64; 10] = [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.1];
/// Frequencies of the frequency sweep (Fig. 14), Hz.
pub const FREQUENCIES_HZ: [f64; 10] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

fn parse(spec: String) -> Trajectory {
    // The specs are built from constants above; a failure is a programming error caught by the tests.
    Trajectory::parse(&spec).unwrap_or_else(|e| panic!("built-in scenario `{spec}`: {e}"))
}

pub fn cases() -> Vec<Case> {
    let mut cases = vec![Case { scenario: Scenario::Step, trajectory: parse("step:0.25".into()), value: 0.25 }];
    for x in [0.01, 0.05, 0.1, 0.2] {
        cases.push(Case { scenario: Scenario::Steps, trajectory: parse(format!("step:{x}")), value: x });
    }
    for f in [0.1, 0.5, 1.0] {
        cases.push(Case { scenario: Scenario::Sine, trajectory: parse(format!("sine:0.15,0.1,{f}")), value: f });
    }
    for a in AMPLITUDES_M {
        cases.push(Case { scenario: Scenario::Amplitude, trajectory: parse(format!("sine:0.15,{a},0.1")), value: a });
    }
    for f in FREQUENCIES_HZ {
        cases.push(Case { scenario: Scenario::Frequency, trajectory: parse(format!("sine:0.15,0.1,{f}")), value: f });
    }
    cases
}

/// A compact trace for the figures: t, reference, true position, u, F̂.
#[derive(Debug, Clone, Copy)]
pub struct TracePoint {
    pub t_s: f64,
    pub x_ref_m: f64,
    pub x_m: f64,
    pub u_v: f64,
    pub friction_hat_n: f64,
}

/// The outcome of one run.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub case: usize,
    pub variant: Variant,
    pub controller: ControllerKind,
    pub metrics: Metrics,
    pub gains: MssGains,
    pub max_abs_friction_hat_n: f64,
    /// Only kept for the runs that are drawn.
    pub trace: Vec<TracePoint>,
}

fn keeps_trace(case: &Case, variant: &Variant) -> bool {
    let figure_case = matches!(case.scenario, Scenario::Step | Scenario::Steps | Scenario::Sine);
    figure_case && (variant.sensors == SensorProfile::Paper || case.scenario == Scenario::Sine)
}

fn run_one(base: &Config, cases: &[Case], case: usize, variant: Variant, controller: ControllerKind, keep_trace: bool) -> Result<Outcome> {
    // The user's base (`--config`, `--set`), with the scenario's own settings on top.
    let mut config = base.clone();
    config.controller.kind = controller;
    config.controller.profile = variant.profile;
    config.sensors.profile = variant.sensors;
    config.estimator.kind = variant.estimator;
    let params = Params::designed(&config)?;
    let c = &cases[case];
    let run = simulate(&params, &c.trajectory, None)?;
    let max_abs_friction_hat_n = run.records.iter().map(|r| r.friction.friction_hat_n.abs()).fold(0.0, f64::max);
    let trace = if keep_trace {
        run.records
            .iter()
            .map(|r: &CycleRecord| TracePoint {
                t_s: r.t_s,
                x_ref_m: r.reference.x_m,
                x_m: r.truth.state.x_m,
                u_v: r.control.u_v,
                friction_hat_n: r.friction.friction_hat_n,
            })
            .collect()
    } else {
        Vec::new()
    };
    Ok(Outcome { case, variant, controller, metrics: run.metrics, gains: run.gains, max_abs_friction_hat_n, trace })
}

/// All runs of the reproduction.
#[derive(Debug)]
pub struct Reproduction {
    pub cases: Vec<Case>,
    pub outcomes: Vec<Outcome>,
    /// Distinct simulations behind the outcomes (a trajectory shared by several scenario
    /// groups, e.g. the 0.1 Hz, 0.1 m sine, is simulated once).
    pub simulated_runs: usize,
    pub wall_s: f64,
    /// Cycles simulated.
    pub cycles: u64,
    pub period_us: u32,
}

impl Reproduction {
    pub fn find(&self, case: usize, variant: Variant, controller: ControllerKind) -> Option<&Outcome> {
        self.outcomes.iter().find(|o| o.case == case && o.variant == variant && o.controller == controller)
    }

    pub fn cases_of(&self, scenario: Scenario) -> impl Iterator<Item = (usize, &Case)> {
        self.cases.iter().enumerate().filter(move |(_, c)| c.scenario == scenario)
    }
}

/// All runs from the default configuration.
pub fn run_all() -> Result<Reproduction> {
    run_all_from(&Config::default())
}

/// All runs, each scenario's config being `base` with the scenario's controller kind, gain
/// profile, sensor profile and estimator on top.
pub fn run_all_from(base: &Config) -> Result<Reproduction> {
    let started = Instant::now();
    let cases = cases();
    // The first case with each trajectory stands for all cases with it.
    let first_with: Vec<usize> = cases.iter().map(|c| cases.iter().position(|o| o.trajectory == c.trajectory).unwrap_or(0)).collect();
    let jobs: Vec<(usize, Variant, ControllerKind)> = (0..cases.len())
        .filter(|&c| first_with[c] == c)
        .flat_map(|c| Variant::ALL.into_iter().flat_map(move |v| [ControllerKind::Mss, ControllerKind::Lugre].map(|k| (c, v, k))))
        .collect();
    let keep = |c: usize, v: &Variant| (0..cases.len()).any(|d| first_with[d] == c && keeps_trace(&cases[d], v));
    let simulated = jobs.par_iter().map(|&(c, v, k)| run_one(base, &cases, c, v, k, keep(c, &v))).collect::<Result<Vec<_>>>()?;
    let cycles = simulated.iter().map(|o| o.metrics.cycles as u64).sum();
    let mut outcomes = Vec::with_capacity(cases.len() * jobs.len() / simulated.len().max(1));
    for (case, &first) in first_with.iter().enumerate() {
        for o in simulated.iter().filter(|o| o.case == first) {
            let trace = if keeps_trace(&cases[case], &o.variant) { o.trace.clone() } else { Vec::new() };
            outcomes.push(Outcome { case, trace, ..o.clone() });
        }
    }
    Ok(Reproduction {
        cases,
        outcomes,
        simulated_runs: simulated.len(),
        wall_s: started.elapsed().as_secs_f64(),
        cycles,
        period_us: base.timing.period_us,
    })
}

/// The sections over the uncertainty box, the drift runs (with their figure in `out`), the
/// stability argument's paragraph and what the friction compensation runs on.
fn robustness_sections(base: &Config, out: &Path) -> Result<String> {
    let over_box = crate::box_section::run(base)?;
    let drift = crate::drift_section::run(base, out)?;
    let designed = Params::designed(&crate::rig_study::rig(base, ControllerKind::Lugre))?;
    let velocity = crate::observer_velocity_section::run(base)?;
    Ok(crate::box_section::markdown(&over_box)
        + &crate::drift_section::markdown(&drift)
        + &crate::adaptation_argument::markdown(&designed)
        + &crate::observer_velocity_section::markdown(&velocity))
}

/// Runs everything from `base` (see [`run_all_from`]) and writes `out/report.md` and the figures.
pub fn run(out: &Path, base: &Config) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let repro = run_all_from(base)?;
    let figures = crate::figures::draw_all(&repro, out)?;
    let robust = robustness_sections(base, out)?;
    let rig_sections = crate::rig_study::markdown(&crate::rig_study::estimator_steps(base)?, &crate::rig_study::fair_comparison(base)?);
    let friction = crate::friction_section::run(base, out)?;
    let report = crate::report::markdown(&repro, &figures, &robust, &rig_sections) + &crate::friction_section::markdown(&friction);
    let path = out.join("report.md");
    std::fs::write(&path, report).with_context(|| format!("cannot write {}", path.display()))?;
    println!(
        "pneuservo reproduce: {} results from {} runs, {} cycles in {:.1} s; wrote {}, {} figures of the scenarios and the identification's {}",
        repro.outcomes.len(),
        repro.simulated_runs,
        repro.cycles,
        repro.wall_s,
        path.display(),
        figures.len(),
        friction.figure.display()
    );
    Ok(())
}
