//! The plant's true state: what the plant integrates and what the sensors read (its own module,
//! so that `sensor` reads it without importing the plant that owns the sensors).

/// The true state of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// Piston position x, m (0 = fully retracted).
    pub x_m: f64,
    /// Piston velocity v, m/s.
    pub v_m_s: f64,
    /// Chamber 1 (cap side) pressure, Pa absolute.
    pub p1_pa: f64,
    /// Chamber 2 (rod side) pressure, Pa absolute.
    pub p2_pa: f64,
    /// LuGre bristle deflection w, m.
    pub w_m: f64,
}
