//! The identification cycle's two experiments and what joins them: stage 1 (fast passes under
//! plain MSS, then the break-away ramps) is fitted on its own; its friction goes into the model
//! of stage 2 (compensated passes under MSS + LuGre); the final fit takes both runs. The specs
//! and configs are pure; `run_cycle_offline` runs both stages with the offline loop (the process
//! set runs the same steps, `pneuservo experiment friction`).

use crate::config::params::Params;
use crate::config::Config;
use crate::trajectory::breakaway_plan::{DEFAULT_RATES_N_S, FORCE_BOUND_FACTOR};
use crate::identification::friction_experiment::{compensated_speeds_m_s, default_speeds_m_s, experiment_controller, ExperimentStage};
use crate::identification::{identify_friction, FrictionIdentification, IdentSample, IdentifyError, PistonForce};
use crate::simulation::closed_loop::simulate;
use crate::trajectory::Trajectory;

/// Where the passes run and how many per speed.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleLayout {
    pub from_m: f64,
    pub to_m: f64,
    pub passes: u32,
    pub fast_speeds_m_s: Vec<f64>,
    pub compensated_speeds_m_s: Vec<f64>,
    pub rates_n_s: Vec<f64>,
}

impl Default for CycleLayout {
    fn default() -> CycleLayout {
        CycleLayout {
            from_m: 0.05,
            to_m: 0.25,
            passes: 2,
            fast_speeds_m_s: default_speeds_m_s(),
            compensated_speeds_m_s: compensated_speeds_m_s(),
            rates_n_s: DEFAULT_RATES_N_S.to_vec(),
        }
    }
}

fn list(values: &[f64]) -> String {
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(",")
}

impl CycleLayout {
    /// Stage 1's spec; the force bound is [`FORCE_BOUND_FACTOR`] times the model's larger F_st.
    pub fn stage1_spec(&self, params: &Params) -> String {
        let bound = (FORCE_BOUND_FACTOR * params.friction.max_static_force_n()).round();
        format!("friction:{},{},{}@{}/{bound}@{}", self.from_m, self.to_m, self.passes, list(&self.fast_speeds_m_s), list(&self.rates_n_s))
    }

    pub fn stage2_spec(&self) -> String {
        format!("friction:{},{},{}@{}", self.from_m, self.to_m, self.passes, list(&self.compensated_speeds_m_s))
    }
}

/// Stage 1's config: the user's with the experiment's controller.
pub fn stage1_config(config: &Config) -> Config {
    let mut c = config.clone();
    experiment_controller(&mut c, ExperimentStage::PassesAndRamps);
    c
}

/// Stage 2's config: the user's with stage 1's friction in the model, under MSS + LuGre.
pub fn stage2_config(config: &Config, stage1: &FrictionIdentification) -> Config {
    let mut c = config.clone();
    c.friction = stage1.to_config(&config.friction);
    experiment_controller(&mut c, ExperimentStage::CompensatedPasses);
    c
}

/// What the offline cycle produced.
#[derive(Debug, Clone)]
pub struct CycleReport {
    pub stage1: FrictionIdentification,
    pub identification: FrictionIdentification,
    /// Seconds of experiment of each stage.
    pub durations_s: [f64; 2],
}

/// An error of the offline cycle.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleError {
    #[error("stage {stage}: {why}")]
    Run { stage: u8, why: String },
    #[error("stage {stage}: {source}")]
    Identify { stage: u8, source: IdentifyError },
}

fn run_stage(config: &Config, spec: &str, stage: u8) -> Result<(Params, Vec<IdentSample>, f64), CycleError> {
    let why = |e: String| CycleError::Run { stage, why: e };
    let params = Params::designed(config).map_err(|e| why(e.to_string()))?;
    let trajectory = Trajectory::parse(spec).map_err(|e| why(e.to_string()))?;
    let run = simulate(&params, &trajectory, None).map_err(|e| why(e.to_string()))?;
    Ok((params, run.records.iter().map(IdentSample::from_record).collect(), trajectory.default_duration_s()))
}

/// Both stages and both fits with the offline loop, on `config` (its truth is the plant).
pub fn run_cycle_offline(config: &Config) -> Result<CycleReport, CycleError> {
    let layout = CycleLayout::default();
    let c1 = stage1_config(config);
    let p = Params::new(&c1).map_err(|e| CycleError::Run { stage: 1, why: e.to_string() })?;
    let (params, mut samples, d1) = run_stage(&c1, &layout.stage1_spec(&p), 1)?;
    let piston = PistonForce::new(&params.rig);
    let stage1 = identify_friction(&samples, &piston, &params.friction).map_err(|source| CycleError::Identify { stage: 1, source })?;
    let (_, second, d2) = run_stage(&stage2_config(config, &stage1), &layout.stage2_spec(), 2)?;
    samples.extend(second);
    let identification = identify_friction(&samples, &piston, &params.friction).map_err(|source| CycleError::Identify { stage: 2, source })?;
    Ok(CycleReport { stage1, identification, durations_s: [d1, d2] })
}
