//! Conversions between the values of `core` and the samples. Every one is a plain field copy, so
//! a value that crosses a process boundary keeps its bits (the lockstep run is bit-identical to
//! the offline simulation).

use pneuservo_core::control::ControlOutput;
use pneuservo_core::estimation::estimator::{FilterFriction, StateEstimate};
use pneuservo_core::model::friction::FrictionEstimate;
use pneuservo_core::simulation::plant::PlantTruth as CoreTruth;
use pneuservo_core::model::gas::valve_pair_v;
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_core::trajectory::ReferenceSample;

use pneuservo_interfaces::samples::{
    CommandFlags, CommandMode, ControllerTrace, CycleFlags, CycleHeader, EstimatorState, Measurement, ObserverFriction, PlantTruth, ValveCommand,
};

/// A sample built from a `core` value of the same cycle.
pub trait FromCore<T> {
    fn from_core(header: CycleHeader, value: &T) -> Self;
}

/// `Measurement` <-> `SensorReading`.
pub trait MeasurementExt {
    fn from_reading(header: CycleHeader, r: &SensorReading, status: CycleFlags) -> Self;
    fn reading(&self) -> SensorReading;
}

impl MeasurementExt for Measurement {
    fn from_reading(header: CycleHeader, r: &SensorReading, status: CycleFlags) -> Measurement {
        Measurement {
            header,
            position_m: r.position_m,
            p1_pa: r.p1_pa,
            p2_pa: r.p2_pa,
            velocity_m_s: r.velocity_m_s,
            supply_pa: r.supply_pa,
            status,
            reserved: 0,
        }
    }

    fn reading(&self) -> SensorReading {
        SensorReading { position_m: self.position_m, p1_pa: self.p1_pa, p2_pa: self.p2_pa, velocity_m_s: self.velocity_m_s, supply_pa: self.supply_pa }
    }
}

impl FromCore<CoreTruth> for PlantTruth {
    fn from_core(header: CycleHeader, t: &CoreTruth) -> PlantTruth {
        PlantTruth {
            header,
            x_m: t.state.x_m,
            v_m_s: t.state.v_m_s,
            p1_pa: t.state.p1_pa,
            p2_pa: t.state.p2_pa,
            w_m: t.state.w_m,
            friction_n: t.friction_n,
        }
    }
}

impl FromCore<StateEstimate> for EstimatorState {
    fn from_core(header: CycleHeader, e: &StateEstimate) -> EstimatorState {
        let [filter_friction_hat_n, filter_bristle_hat_m, filter_bristle_rate_hat_m_s] = FilterFriction::to_fields(e.filter_friction);
        EstimatorState {
            header,
            x1_m: e.x1_m,
            x2_m_s: e.x2_m_s,
            x3_n: e.x3_n,
            p1_pa: e.p1_pa,
            p2_pa: e.p2_pa,
            disturbance_hat_n: e.disturbance_hat_n,
            friction_scale_hat: e.friction_scale_hat,
            mass_hat_kg: e.mass_hat_kg,
            supply_pa: e.supply_pa,
            filter_friction_hat_n,
            filter_bristle_hat_m,
            filter_bristle_rate_hat_m_s,
            publish_count: 0,
        }
    }
}

/// `EstimatorState` -> `StateEstimate`.
pub trait EstimatorStateExt {
    fn estimate(&self) -> StateEstimate;
}

impl EstimatorStateExt for EstimatorState {
    fn estimate(&self) -> StateEstimate {
        StateEstimate {
            x1_m: self.x1_m,
            x2_m_s: self.x2_m_s,
            x3_n: self.x3_n,
            p1_pa: self.p1_pa,
            p2_pa: self.p2_pa,
            disturbance_hat_n: self.disturbance_hat_n,
            friction_scale_hat: self.friction_scale_hat,
            mass_hat_kg: self.mass_hat_kg,
            supply_pa: self.supply_pa,
            filter_friction: FilterFriction::from_fields([self.filter_friction_hat_n, self.filter_bristle_hat_m, self.filter_bristle_rate_hat_m_s]),
        }
    }
}

impl FromCore<FrictionEstimate> for ObserverFriction {
    fn from_core(header: CycleHeader, f: &FrictionEstimate) -> ObserverFriction {
        ObserverFriction {
            header,
            friction_hat_n: f.friction_hat_n,
            bristle_hat_m: f.bristle_hat_m,
            bristle_rate_hat_m_s: f.bristle_rate_hat_m_s,
            stribeck_n: f.stribeck_n,
            publish_count: 0,
        }
    }
}

/// `ObserverFriction` -> the observer's estimate, as the controller's law takes it.
pub trait ObserverFrictionExt {
    fn estimate(&self) -> FrictionEstimate;
}

impl ObserverFrictionExt for ObserverFriction {
    fn estimate(&self) -> FrictionEstimate {
        FrictionEstimate {
            friction_hat_n: self.friction_hat_n,
            bristle_hat_m: self.bristle_hat_m,
            bristle_rate_hat_m_s: self.bristle_rate_hat_m_s,
            stribeck_n: self.stribeck_n,
        }
    }
}

/// `ControlOutput` -> `ValveCommand`, and the valve pair back from the command's u.
pub trait ValveCommandExt {
    /// The law's u (finite: the law is the controller's one guard against a non-finite command)
    /// and its flags.
    fn from_control(header: CycleHeader, c: &ControlOutput, mode: CommandMode) -> Self;
    /// [u1, u2] = [2.5 + u, 2.5 − u], V: what the clock master applies for this command.
    fn valve_pair_v(&self) -> [f64; 2];
}

impl ValveCommandExt for ValveCommand {
    fn from_control(header: CycleHeader, c: &ControlOutput, mode: CommandMode) -> ValveCommand {
        let mut flags = CommandFlags::empty();
        flags.set(CommandFlags::SATURATED, c.saturated);
        flags.set(CommandFlags::NON_FINITE, c.non_finite);
        ValveCommand { header, u_v: c.u_v, mode: mode.into(), flags, publish_count: 0 }
    }

    fn valve_pair_v(&self) -> [f64; 2] {
        valve_pair_v(self.u_v)
    }
}

/// `ReferenceSample` + `ControlOutput` -> `ControllerTrace`.
pub trait ControllerTraceExt {
    fn from_control(header: CycleHeader, r: &ReferenceSample, c: &ControlOutput, friction_hat_n: f64, mode: CommandMode, trajectory_generation: u32) -> Self;
}

impl ControllerTraceExt for ControllerTrace {
    fn from_control(
        header: CycleHeader,
        r: &ReferenceSample,
        c: &ControlOutput,
        friction_hat_n: f64,
        mode: CommandMode,
        trajectory_generation: u32,
    ) -> ControllerTrace {
        ControllerTrace {
            header,
            x1d_m: r.x_m,
            x1d_dot_m_s: r.v_m_s,
            x1d_ddot_m_s2: r.a_m_s2,
            x1d_dddot_m_s3: r.j_m_s3,
            s1_m: c.s1_m,
            s2_m_s: c.s2_m_s,
            s3_n: c.s3_n,
            x2d_m_s: c.x2d_m_s,
            x2d_dot_m_s2: c.x2d_dot_m_s2,
            x3d_n: c.x3d_n,
            x3d1_dot_n_per_s: c.x3d1_dot_n_per_s,
            p_term_n_per_s: c.p_term_n_per_s,
            u_unsat_v: c.u_unsat_v,
            friction_hat_n,
            supply_hat_pa: c.supply_hat_pa,
            mass_hat_kg: c.mass_hat_kg,
            mode: mode.into(),
            trajectory_generation,
            publish_count: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_command_carries_u_and_the_law_s_flags_and_the_valve_pair_follows_from_u() {
        let control = ControlOutput { u_v: 0.75, u1_v: 3.25, u2_v: 1.75, saturated: true, ..ControlOutput::default() };
        let c = ValveCommand::from_control(CycleHeader::new(3, 1000), &control, CommandMode::Lugre);
        assert_eq!((c.u_v, c.mode(), c.flags), (0.75, Ok(CommandMode::Lugre), CommandFlags::SATURATED));
        assert!(c.saturated());
        // The same bits as the law's own pair: a lockstep run applies what the simulation does.
        assert_eq!(c.valve_pair_v().map(f64::to_bits), [control.u1_v, control.u2_v].map(f64::to_bits));
        let neutral = ControlOutput { non_finite: true, ..ControlOutput::default() };
        let c = ValveCommand::from_control(CycleHeader::new(4, 1000), &neutral, CommandMode::Mss);
        assert_eq!((c.flags, c.valve_pair_v()), (CommandFlags::NON_FINITE, [2.5, 2.5]));
    }
}
