//! Reading a format-2 log: its records as the current [`Record`]s. Version 2 differs in two
//! samples only: its `ValveCommand` also carried the valve pair (u1 = 2.5 + u, u2 = 2.5 − u,
//! dropped since: they follow from u), its trace is version 3's ([`TraceV3`]), and its `IoStatus` flags had bits of their own (LOCKSTEP
//! bit 0, FINISHED bit 1, SIMULATED bit 2) where every sample now shares [`CycleFlags`]. Every
//! other record decodes as it is.

use pneuservo_interfaces::{
    CommandFlags, CycleFlags, CycleHeader, IoStatus, ObserverFriction, PlantTruth, ValveCommand,
};
use serde::Deserialize;

use crate::format_v3::TraceV3;
use crate::format_v4::StateV4;
use crate::format_v6::MeasurementV6;
use crate::record::{LoggerStats, Record, TrajectoryRecord};

/// The version this module reads.
pub const VERSION: u32 = 2;

/// Version 2's `ValveCommand`.
#[derive(Deserialize)]
struct Command {
    header: CycleHeader,
    u_v: f64,
    _u1_v: f64,
    _u2_v: f64,
    mode: u32,
    flags: u32,
    publish_count: u64,
}

/// Version 2's `Record`: the same variants in the same order.
#[derive(Deserialize)]
enum RecordV2 {
    Measurement(MeasurementV6),
    Truth(PlantTruth),
    State(StateV4),
    Friction(ObserverFriction),
    Command(Command),
    Trace(TraceV3),
    Status(IoStatus),
    Trajectory(TrajectoryRecord),
    Stats(LoggerStats),
}

impl From<RecordV2> for Record {
    fn from(r: RecordV2) -> Record {
        match r {
            RecordV2::Measurement(s) => Record::Measurement(s.into()),
            RecordV2::Truth(s) => Record::Truth(s),
            RecordV2::State(s) => Record::State(s.into()),
            RecordV2::Friction(s) => Record::Friction(s),
            RecordV2::Command(c) => Record::Command(ValveCommand {
                header: c.header,
                u_v: c.u_v,
                mode: c.mode,
                flags: CommandFlags::from_bits_retain(c.flags),
                publish_count: c.publish_count,
            }),
            RecordV2::Trace(s) => Record::Trace(s.into()),
            RecordV2::Status(s) => Record::Status(IoStatus { flags: CycleFlags::from_io_status_v1(s.flags.bits()), ..s }),
            RecordV2::Trajectory(t) => Record::Trajectory(t),
            RecordV2::Stats(s) => Record::Stats(s),
        }
    }
}

/// A version-2 record payload as a current record.
pub(crate) fn decode(payload: &[u8]) -> Result<Record, String> {
    crate::reader::decode_exact::<RecordV2>(payload).map(Record::from)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    // What a version-2 writer wrote, field by field.
    #[derive(Serialize)]
    struct CommandV2 {
        header: CycleHeader,
        u_v: f64,
        u1_v: f64,
        u2_v: f64,
        mode: u32,
        flags: u32,
        publish_count: u64,
    }

    #[derive(Serialize)]
    enum WrittenV2 {
        _Measurement(MeasurementV6),
        _Truth(PlantTruth),
        _State(StateV4),
        _Friction(ObserverFriction),
        Command(CommandV2),
        _Trace(TraceV3),
        Status(IoStatus),
    }

    #[test]
    fn a_version_2_command_and_status_read_as_today_s() {
        let header = CycleHeader::new(7, 1_000_000);
        let command = CommandV2 { header, u_v: -0.5, u1_v: 2.0, u2_v: 3.0, mode: 1, flags: 1, publish_count: 6 };
        let bytes = postcard::to_stdvec(&WrittenV2::Command(command)).expect("encode");
        let Ok(Record::Command(c)) = decode(&bytes) else { panic!("a command") };
        assert_eq!((c.header, c.u_v, c.mode, c.flags, c.publish_count), (header, -0.5, 1, CommandFlags::SATURATED, 6));

        // Version 2's LOCKSTEP | SIMULATED (bits 0 and 2).
        let status = IoStatus { header, watchdog: 2, flags: CycleFlags::from_bits_retain(0b101), ..IoStatus::default() };
        let bytes = postcard::to_stdvec(&WrittenV2::Status(status)).expect("encode");
        let Ok(Record::Status(s)) = decode(&bytes) else { panic!("a status") };
        assert_eq!((s.flags, s.watchdog, s.header), (CycleFlags::LOCKSTEP | CycleFlags::SIMULATED, 2, header));
    }
}
