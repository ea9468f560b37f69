//! Conversions between the values of `core` and the samples. Every one is a plain field copy, so
//! a value that crosses a process boundary keeps its bits (the lockstep run is bit-identical to
//! the offline simulation).

use pneuservo_core::control::ControlOutput;
use pneuservo_core::estimation::estimator::StateEstimate;
use pneuservo_core::model::friction::FrictionEstimate;
use pneuservo_core::simulation::plant::PlantTruth as CoreTruth;
use pneuservo_core::control::safe_command::{self, CommandLimit};
use pneuservo_core::model::sensor::SensorReading;
use pneuservo_core::trajectory::ReferenceSample;

use pneuservo_interfaces::samples::{
    command_flags, ControllerTrace, CycleHeader, EstimatorState, Measurement, ObserverFriction, PlantTruth, ValveCommand,
};

/// A sample built from a `core` value of the same cycle.
pub trait FromCore<T> {
    fn from_core(header: CycleHeader, value: &T) -> Self;
}

/// `Measurement` <-> `SensorReading`.
pub trait MeasurementExt {
    fn from_reading(header: CycleHeader, r: &SensorReading, status: u32) -> Self;
    fn reading(&self) -> SensorReading;
}

impl MeasurementExt for Measurement {
    fn from_reading(header: CycleHeader, r: &SensorReading, status: u32) -> Measurement {
        Measurement {
            header,
            position_m: r.position_m,
            p1_pa: r.p1_pa,
            p2_pa: r.p2_pa,
            velocity_m_s: r.velocity_m_s,
            status,
            reserved: 0,
        }
    }

    fn reading(&self) -> SensorReading {
        SensorReading { position_m: self.position_m, p1_pa: self.p1_pa, p2_pa: self.p2_pa, velocity_m_s: self.velocity_m_s }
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
        EstimatorState { header, x1_m: e.x1_m, x2_m_s: e.x2_m_s, x3_n: e.x3_n, p1_pa: e.p1_pa, p2_pa: e.p2_pa, disturbance_hat_n: e.disturbance_hat_n, publish_count: 0 }
    }
}

/// `EstimatorState` -> `StateEstimate`.
pub trait EstimatorStateExt {
    fn estimate(&self) -> StateEstimate;
}

impl EstimatorStateExt for EstimatorState {
    fn estimate(&self) -> StateEstimate {
        StateEstimate { x1_m: self.x1_m, x2_m_s: self.x2_m_s, x3_n: self.x3_n, p1_pa: self.p1_pa, p2_pa: self.p2_pa, disturbance_hat_n: self.disturbance_hat_n }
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

/// `ControlOutput` -> `ValveCommand`, and core's one rule for a non-finite command applied to it.
pub trait ValveCommandExt {
    fn from_control(header: CycleHeader, c: &ControlOutput, mode: u32) -> Self;
    /// Every voltage is finite ([`safe_command::all_finite`]).
    fn has_finite_voltages(&self) -> bool;
    /// Neutral (u = [`safe_command::SAFE_U_V`], both valves at their safe value), flagged, if any
    /// voltage is not finite. Core's law already neutralises a non-finite u; this is the last
    /// guard before the valves.
    fn neutral_if_non_finite(self) -> Self;
}

impl ValveCommandExt for ValveCommand {
    fn from_control(header: CycleHeader, c: &ControlOutput, mode: u32) -> ValveCommand {
        let mut flags = 0;
        if c.saturated {
            flags |= command_flags::SATURATED;
        }
        if c.non_finite {
            flags |= command_flags::NON_FINITE;
        }
        ValveCommand { header, u_v: c.u_v, u1_v: c.u1_v, u2_v: c.u2_v, mode, flags, publish_count: 0 }
    }

    fn has_finite_voltages(&self) -> bool {
        safe_command::all_finite(&[self.u_v, self.u1_v, self.u2_v])
    }

    fn neutral_if_non_finite(mut self) -> ValveCommand {
        if !self.has_finite_voltages() {
            self.u_v = safe_command::SAFE_U_V;
            self.u1_v = CommandLimit::VALVE_V.safe;
            self.u2_v = CommandLimit::VALVE_V.safe;
            self.flags |= command_flags::NON_FINITE;
        }
        self
    }
}

/// `ReferenceSample` + `ControlOutput` -> `ControllerTrace`.
pub trait ControllerTraceExt {
    fn from_control(header: CycleHeader, r: &ReferenceSample, c: &ControlOutput, friction_hat_n: f64, mode: u32, trajectory_generation: u32) -> Self;
}

impl ControllerTraceExt for ControllerTrace {
    fn from_control(
        header: CycleHeader,
        r: &ReferenceSample,
        c: &ControlOutput,
        friction_hat_n: f64,
        mode: u32,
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
            mode,
            trajectory_generation,
            publish_count: 0,
        }
    }
}
