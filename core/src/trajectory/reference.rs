//! What a trajectory hands the loop: the reference with its derivatives at one instant, and
//! their bounds over the whole trajectory (its own module, so that each kind of trajectory,
//! `trapezoid` and `friction_experiment`, produces them without importing `trajectory`).

/// The reference and its derivatives at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// x1d, m.
    pub x_m: f64,
    /// ẋ1d, m/s.
    pub v_m_s: f64,
    /// ẍ1d, m/s².
    pub a_m_s2: f64,
    /// x1d⃛, m/s³.
    pub j_m_s3: f64,
}

/// Bounds of the reference derivatives over the whole trajectory (for the gain design).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajectoryBounds {
    pub max_v_m_s: f64,
    pub max_a_m_s2: f64,
    pub max_j_m_s3: f64,
}
