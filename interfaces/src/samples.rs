//! The samples of docs/design.md §6: one `#[repr(C)]`, `ZeroCopySend` type per topic, each starting with
//! the [`CycleHeader`] of the cycle it belongs to. Units are in the field names.
//!
//! The `type_name`s are stable strings (`pneuservo.<Type>.v1`): iceoryx2 compares them when a
//! process opens a service, so a process built from another version of a struct cannot connect.
//! Bump the suffix whenever a layout changes.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

pub use crate::flags::{AckVerdict, CommandFlags, CommandMode, CycleFlags, UnknownValue, Watchdog};

/// The cycle a sample belongs to: `seq` is the cycle index k (the same number through the whole
/// chain), `t_ns` = k Ts in nanoseconds from run start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.CycleHeader.v1")]
pub struct CycleHeader {
    pub seq: u64,
    pub t_ns: u64,
}

impl CycleHeader {
    pub fn new(seq: u64, period_ns: u64) -> CycleHeader {
        CycleHeader { seq, t_ns: seq.wrapping_mul(period_ns) }
    }
}

/// `pneuservo/io/measurement`: what the DAQ board (or the simulated sensors) read at t = k Ts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.Measurement.v2")]
pub struct Measurement {
    pub header: CycleHeader,
    pub position_m: f64,
    /// Chamber 1 pressure, Pa absolute.
    pub p1_pa: f64,
    /// Chamber 2 pressure, Pa absolute.
    pub p2_pa: f64,
    /// Measured velocity, m/s; NaN where none is measured.
    pub velocity_m_s: f64,
    /// Supply pressure, Pa absolute; NaN where none is measured (no `[daq] supply` channel).
    pub supply_pa: f64,
    /// SIMULATED, LOCKSTEP, COMMAND_MISSED, SAFE_STATE of [`CycleFlags`].
    pub status: CycleFlags,
    pub reserved: u32,
}

/// `pneuservo/plant/truth`: the simulator's true state at t = k Ts (before command k acts).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.PlantTruth.v1")]
pub struct PlantTruth {
    pub header: CycleHeader,
    pub x_m: f64,
    pub v_m_s: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    /// LuGre bristle deflection w, m.
    pub w_m: f64,
    /// F_fr, N.
    pub friction_n: f64,
}

/// `pneuservo/estimator/state`: x1, x2, x3 = p1 A1 - p2 A2 and the pressures used.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.EstimatorState.v6")]
pub struct EstimatorState {
    pub header: CycleHeader,
    pub x1_m: f64,
    pub x2_m_s: f64,
    pub x3_n: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    /// The Kalman filter's disturbance estimate d̂, N (0 from the other estimators).
    pub disturbance_hat_n: f64,
    /// θ̂_F, the scale of F_st and F_cl both LuGre models run with (1: the model's; estimated
    /// online with `controller.adapt_friction`).
    pub friction_scale_hat: f64,
    /// M̂, the mass estimated online with `controller.adapt_mass`, which the law runs, kg (the
    /// model's when not estimated).
    pub mass_hat_kg: f64,
    /// The measured supply pressure the law's B runs on, Pa absolute (NaN: none measured).
    pub supply_pa: f64,
    /// The bristle-state filter's friction F_fr(v̂, ŵ), N (`estimator.kalman_bristle_state`;
    /// NaN without that filter): the observer stage mixes it into F̂ where the map is steep.
    pub filter_friction_hat_n: f64,
    /// That filter's ŵ, m (NaN without it).
    pub filter_bristle_hat_m: f64,
    /// That filter's dŵ/dt, m/s (NaN without it).
    pub filter_bristle_rate_hat_m_s: f64,
    /// Samples this estimator has published, this one included: the logger counts its losses on
    /// this, since a `seq` gap can also be a measurement the estimator itself never received.
    pub publish_count: u64,
}

/// `pneuservo/observer/friction`: F̂, ŵ (the value used for F̂), dŵ/dt and q(x2).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.ObserverFriction.v1")]
pub struct ObserverFriction {
    pub header: CycleHeader,
    pub friction_hat_n: f64,
    pub bristle_hat_m: f64,
    pub bristle_rate_hat_m_s: f64,
    pub stribeck_n: f64,
    /// Samples this observer has published, this one included (see [`EstimatorState::publish_count`]).
    pub publish_count: u64,
}

/// `pneuservo/controller/command`: the command of cycle k, applied over [t, t + Ts).
///
/// It carries u alone: the two valve voltages follow from it (u1 = 2.5 + u, u2 = 2.5 − u, the
/// valve pair of the model, `pneuservo_core::model::gas::valve_pair_v`), and the one process that
/// drives the valves derives them where it applies them. Two more fields would only be a chance
/// for the three to disagree. The safe state is no u (venting opens both valves): the clock
/// master applies it as voltages itself.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.ValveCommand.v3")]
pub struct ValveCommand {
    pub header: CycleHeader,
    /// u after saturation, V (finite: the control law puts a non-finite one at 0).
    pub u_v: f64,
    /// A [`CommandMode`] value.
    pub mode: u32,
    pub flags: CommandFlags,
    /// Commands this controller published before this one. The controller skips stale cycles,
    /// so `seq` may jump; a jump here means the sample was lost on the way.
    pub publish_count: u64,
}

/// `pneuservo/controller/trace`: every term of the control law of cycle k.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.ControllerTrace.v3")]
pub struct ControllerTrace {
    pub header: CycleHeader,
    /// x1d, m.
    pub x1d_m: f64,
    /// ẋ1d, m/s.
    pub x1d_dot_m_s: f64,
    /// ẍ1d, m/s².
    pub x1d_ddot_m_s2: f64,
    /// x1d⃛, m/s³.
    pub x1d_dddot_m_s3: f64,
    pub s1_m: f64,
    pub s2_m_s: f64,
    pub s3_n: f64,
    pub x2d_m_s: f64,
    pub x2d_dot_m_s2: f64,
    pub x3d_n: f64,
    pub x3d1_dot_n_per_s: f64,
    pub p_term_n_per_s: f64,
    /// u before saturation, V.
    pub u_unsat_v: f64,
    /// The F̂ the law used (0 for MSS and for a fallback cycle), N.
    pub friction_hat_n: f64,
    /// The supply pressure the law's B(x, p, sign u) used: p̂_s where the law adapts it
    /// (`controller.adapt_supply`), else the model's, Pa absolute.
    pub supply_hat_pa: f64,
    /// The law's M: M̂ where the law adapts it (`controller.adapt_mass`), else the model's, kg.
    pub mass_hat_kg: f64,
    /// A [`CommandMode`] value.
    pub mode: u32,
    /// Generation of the trajectory the reference came from.
    pub trajectory_generation: u32,
    /// Traces this controller published before this one (see [`ValveCommand::publish_count`]).
    pub publish_count: u64,
}

/// Capacity of [`OperatorTrajectory::spec`], bytes.
pub const TRAJECTORY_SPEC_CAPACITY: usize = 256;

/// `pneuservo/operator/trajectory` (history 1): the reference every service evaluates.
///
/// `spec` is the canonical text of `pneuservo_core::trajectory::Trajectory` (its `Display`,
/// which prints floats in shortest round-trip form, so parsing it gives the very same bits).
/// The trajectory's t = 0 is the cycle `header.seq` (0 for the one the launcher publishes before
/// the clock starts; a later change names a cycle a little ahead of the running one).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.OperatorTrajectory.v1")]
pub struct OperatorTrajectory {
    /// `seq` = the cycle at which this trajectory starts (its t = 0).
    pub header: CycleHeader,
    /// Increases with every published trajectory.
    pub generation: u64,
    pub spec_len: u32,
    pub reserved: u32,
    pub spec: [u8; TRAJECTORY_SPEC_CAPACITY],
}

/// The spec does not fit into [`OperatorTrajectory::spec`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("trajectory spec is {0} bytes long; at most {TRAJECTORY_SPEC_CAPACITY} fit into a sample")]
pub struct SpecTooLong(pub usize);

impl OperatorTrajectory {
    pub fn new(spec: &str, generation: u64, start_seq: u64, period_ns: u64) -> Result<OperatorTrajectory, SpecTooLong> {
        let bytes = spec.as_bytes();
        if bytes.len() > TRAJECTORY_SPEC_CAPACITY {
            return Err(SpecTooLong(bytes.len()));
        }
        let mut buf = [0u8; TRAJECTORY_SPEC_CAPACITY];
        buf[..bytes.len()].copy_from_slice(bytes);
        Ok(OperatorTrajectory {
            header: CycleHeader::new(start_seq, period_ns),
            generation,
            spec_len: bytes.len() as u32,
            reserved: 0,
            spec: buf,
        })
    }

    /// The spec text (empty if the bytes are not UTF-8, which a parser then rejects).
    pub fn spec_str(&self) -> &str {
        let n = (self.spec_len as usize).min(TRAJECTORY_SPEC_CAPACITY);
        std::str::from_utf8(&self.spec[..n]).unwrap_or("")
    }
}

/// `pneuservo/operator/trajectory_ack` (history 1 per publisher): what a service that follows
/// the trajectory did with the last one it received, and the newest generation it holds. Each
/// follower publishes one when it starts (`verdict` [`AckVerdict::None`], generation 0) and one
/// for every trajectory it receives, so a late subscriber (`pneuservo trajectory`) learns from
/// the history which followers are up and the generation in force, and then sees each take (or
/// ignore) the new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.TrajectoryAck.v1")]
pub struct TrajectoryAck {
    /// `seq` = the start cycle of the trajectory received (0 for the start-up announcement).
    pub header: CycleHeader,
    /// The generation received (0 for the start-up announcement).
    pub generation: u64,
    /// The newest generation this follower holds after taking the sample in (0: none).
    pub in_force: u64,
    /// The follower: a `Role` id.
    pub role: u32,
    /// An [`AckVerdict`] value.
    pub verdict: u32,
}

impl TrajectoryAck {
    pub fn verdict(&self) -> Result<AckVerdict, UnknownValue> {
        AckVerdict::try_from(self.verdict)
    }
}

/// Marks "no command arrived" in [`IoStatus::command_latency_ns`].
pub const NO_LATENCY: u64 = u64::MAX;

/// `pneuservo/io/status`: published once per cycle by the clock master, after the command of
/// cycle `header.seq` was received (or missed): cycle timing, late/missed commands, watchdog.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.IoStatus.v2")]
pub struct IoStatus {
    pub header: CycleHeader,
    /// Measurement publish → arrival of the command of this cycle, ns; [`NO_LATENCY`] if missed.
    pub command_latency_ns: u64,
    /// How late the clock master woke for this cycle, ns (0 in lockstep).
    pub wake_late_ns: u64,
    /// Commands that arrived after their cycle ended (or with a wrong seq), total.
    pub late_commands: u64,
    /// Cycles in which the command of the cycle did not arrive in time, total.
    pub missed_cycles: u64,
    /// Cycles applied in the safe state, total.
    pub safe_state_cycles: u64,
    /// Consecutive missed cycles now.
    pub consecutive_missed: u32,
    /// A [`Watchdog`] value.
    pub watchdog: u32,
    /// Running latency figures over the run so far, ns (updated every few hundred cycles).
    pub latency_p50_ns: u64,
    pub latency_p99_ns: u64,
    pub latency_max_ns: u64,
    /// SIMULATED, LOCKSTEP, FINISHED of [`CycleFlags`].
    pub flags: CycleFlags,
    pub reserved: u32,
}

impl IoStatus {
    pub fn watchdog(&self) -> Result<Watchdog, UnknownValue> {
        Watchdog::try_from(self.watchdog)
    }

    /// The valves were safe in this cycle.
    pub fn in_safe_state(&self) -> bool {
        self.watchdog == u32::from(Watchdog::SafeState)
    }
}

impl ValveCommand {
    pub fn saturated(&self) -> bool {
        self.flags.contains(CommandFlags::SATURATED)
    }

    pub fn mode(&self) -> Result<CommandMode, UnknownValue> {
        CommandMode::try_from(self.mode)
    }
}

impl ControllerTrace {
    pub fn mode(&self) -> Result<CommandMode, UnknownValue> {
        CommandMode::try_from(self.mode)
    }
}
