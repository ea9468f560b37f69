//! pneuservo-study: the paper study, offline on the core's step functions. `pneuservo reproduce`
//! (the paper's scenarios, the report and its figures, the rig sections, the robustness over the uncertainty box and the drift runs, the
//! friction identification's section), `pneuservo tune` (the gain search) and the plots of
//! `identify friction` and `log compare` call it; none of it runs in the process set.

pub mod adaptation_argument;
pub mod box_section;
pub mod compare_plot;
pub mod drift_section;
pub mod figures;
pub mod friction_section;
pub mod identification;
pub mod identify_plot;
pub mod observer_velocity_section;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod rig_study;
pub mod robustness;
pub mod seeds;
pub mod tune;
