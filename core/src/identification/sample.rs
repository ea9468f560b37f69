//! What identification reads of a run: one cycle's measurements and reference, and the piston's
//! force balance that turns them into a force.

use crate::config::params::Rig;
use crate::simulation::closed_loop::CycleRecord;

/// What identification needs of one cycle: the measurements and the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentSample {
    pub t_s: f64,
    /// Measured position, m.
    pub x_m: f64,
    /// Measured absolute chamber pressures, Pa.
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub x_ref_m: f64,
    pub v_ref_m_s: f64,
    pub a_ref_m_s2: f64,
    /// The force loop of a break-away test ran this cycle.
    pub force_test: bool,
    /// Its demand F_d, N (0 outside the tests).
    pub force_demand_n: f64,
}

impl IdentSample {
    /// From a cycle of the offline simulation: what the sensors read, and the reference.
    pub fn from_record(r: &CycleRecord) -> IdentSample {
        IdentSample {
            t_s: r.t_s,
            x_m: r.reading.position_m,
            p1_pa: r.reading.p1_pa,
            p2_pa: r.reading.p2_pa,
            x_ref_m: r.reference.x_m,
            v_ref_m_s: r.reference.v_m_s,
            a_ref_m_s2: r.reference.a_m_s2,
            force_test: r.control.force_test,
            force_demand_n: if r.control.force_test { r.control.x3d_n } else { 0.0 },
        }
    }
}

/// The piston's force balance, from the model's rig.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PistonForce {
    pub area1_m2: f64,
    pub area2_m2: f64,
    /// The atmosphere on the rod annulus, N (0 unless `rig.rod_atmosphere_force`).
    pub rod_force_n: f64,
    pub mass_kg: f64,
}

impl PistonForce {
    pub fn new(rig: &Rig) -> PistonForce {
        PistonForce { area1_m2: rig.area1_m2, area2_m2: rig.area2_m2, rod_force_n: rig.rod_atmosphere_force_n, mass_kg: rig.mass_kg }
    }

    /// p1 A1 - p2 A2 + F_rod, N.
    pub fn net_force_n(&self, s: &IdentSample) -> f64 {
        s.p1_pa * self.area1_m2 - s.p2_pa * self.area2_m2 + self.rod_force_n
    }
}
