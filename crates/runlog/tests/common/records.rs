//! Arbitrary records for the property checks: every variant, every field from generated bits.

use proptest::prelude::*;

use pneuservo_interfaces::{CommandFlags, ControllerTrace, CycleFlags, CycleHeader, EstimatorState, IoStatus, Measurement, ObserverFriction, PlantTruth, ValveCommand};
use pneuservo_runlog::{ChangeRecord, LoggerStats, Record, TopicLoss, TrajectoryRecord};

/// Generated words handed out one field at a time.
struct Words<'a>(std::slice::Iter<'a, u64>);

impl Words<'_> {
    fn u(&mut self) -> u64 {
        self.0.next().copied().unwrap_or(0)
    }
    fn f(&mut self) -> f64 {
        f64::from_bits(self.u())
    }
    fn w(&mut self) -> u32 {
        self.u() as u32
    }
    fn header(&mut self) -> CycleHeader {
        CycleHeader { seq: self.u() % 64, t_ns: self.u() }
    }
}

const WORDS: usize = 20;

/// Bits of any f64 (NaNs with payloads, infinities, subnormals) and of ordinary values.
fn word() -> impl Strategy<Value = u64> {
    prop_oneof![3 => any::<u64>(), 2 => (-1e6f64..1e6).prop_map(f64::to_bits), 1 => Just(f64::NAN.to_bits()), 1 => 0u64..1000]
}

fn record_of(kind: u8, words: &[u64], text: String, losses: Vec<(String, u64, u64)>) -> Record {
    let mut w = Words(words.iter());
    match kind {
        0 => Record::Measurement(Measurement { header: w.header(), position_m: w.f(), p1_pa: w.f(), p2_pa: w.f(), velocity_m_s: w.f(), supply_pa: w.f(), status: CycleFlags::from_bits_retain(w.w()), reserved: w.w() }),
        1 => Record::Truth(PlantTruth { header: w.header(), x_m: w.f(), v_m_s: w.f(), p1_pa: w.f(), p2_pa: w.f(), w_m: w.f(), friction_n: w.f() }),
        2 => Record::State(EstimatorState {
            header: w.header(),
            x1_m: w.f(),
            x2_m_s: w.f(),
            x3_n: w.f(),
            p1_pa: w.f(),
            p2_pa: w.f(),
            disturbance_hat_n: w.f(),
            friction_scale_hat: w.f(),
            mass_hat_kg: w.f(),
            supply_pa: w.f(),
            filter_friction_hat_n: w.f(),
            filter_bristle_hat_m: w.f(),
            filter_bristle_rate_hat_m_s: w.f(),
            publish_count: w.u(),
        }),
        3 => Record::Friction(ObserverFriction {
            header: w.header(),
            friction_hat_n: w.f(),
            bristle_hat_m: w.f(),
            bristle_rate_hat_m_s: w.f(),
            stribeck_n: w.f(),
            publish_count: w.u(),
        }),
        4 => Record::Command(ValveCommand { header: w.header(), u_v: w.f(), mode: w.w(), flags: CommandFlags::from_bits_retain(w.w()), publish_count: w.u() }),
        5 => Record::Trace(ControllerTrace {
            header: w.header(),
            x1d_m: w.f(),
            x1d_dot_m_s: w.f(),
            x1d_ddot_m_s2: w.f(),
            x1d_dddot_m_s3: w.f(),
            s1_m: w.f(),
            s2_m_s: w.f(),
            s3_n: w.f(),
            x2d_m_s: w.f(),
            x2d_dot_m_s2: w.f(),
            x3d_n: w.f(),
            x3d1_dot_n_per_s: w.f(),
            p_term_n_per_s: w.f(),
            u_unsat_v: w.f(),
            friction_hat_n: w.f(),
            supply_hat_pa: w.f(),
            mass_hat_kg: w.f(),
            mode: w.w(),
            trajectory_generation: w.w(),
            publish_count: w.u(),
        }),
        6 => Record::Status(IoStatus {
            header: w.header(),
            command_latency_ns: w.u(),
            wake_late_ns: w.u(),
            late_commands: w.u(),
            missed_cycles: w.u(),
            safe_state_cycles: w.u(),
            consecutive_missed: w.w(),
            watchdog: w.w(),
            latency_p50_ns: w.u(),
            latency_p99_ns: w.u(),
            latency_max_ns: w.u(),
            flags: CycleFlags::from_bits_retain(w.w()),
            reserved: w.w(),
        }),
        7 => Record::Trajectory(TrajectoryRecord { generation: w.u(), start_seq: w.u(), spec: text }),
        8 => Record::Change(ChangeRecord { generation: w.u(), start_seq: w.u(), text }),
        _ => Record::Stats(LoggerStats {
            records: w.u(),
            topics: losses.into_iter().map(|(topic, received, lost)| TopicLoss { topic, received, lost }).collect(),
        }),
    }
}

/// Any record.
pub fn any_record() -> impl Strategy<Value = Record> {
    (0u8..10, proptest::collection::vec(word(), WORDS), ".{0,40}", proptest::collection::vec((".{0,12}", any::<u64>(), any::<u64>()), 0..4))
        .prop_map(|(kind, words, text, losses)| record_of(kind, &words, text, losses))
}

/// The seq a record joins its cycle by, if it is of a cycle.
pub fn cycle_seq(record: &Record) -> Option<u64> {
    Some(match record {
        Record::Measurement(s) => s.header.seq,
        Record::Truth(s) => s.header.seq,
        Record::State(s) => s.header.seq,
        Record::Friction(s) => s.header.seq,
        Record::Command(s) => s.header.seq,
        Record::Trace(s) => s.header.seq,
        Record::Status(s) => s.header.seq,
        Record::Trajectory(_) | Record::Stats(_) | Record::Change(_) => return None,
    })
}
