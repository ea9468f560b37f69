//! An old format's `Record`: the current variants in the current order, with the samples that
//! version had where one changed since, each read as the current sample (its new fields NaN).

/// `old_record!(RecordV5 { Measurement: MeasurementV6, State: StateV5, Trace: ControllerTrace });`
/// declares that version's record, its conversion to the current [`crate::record::Record`] and
/// `decode`, a payload of that version as a current record.
macro_rules! old_record {
    ($name:ident { Measurement: $measurement:ty, State: $state:ty, Trace: $trace:ty }) => {
        #[derive(serde::Deserialize)]
        enum $name {
            Measurement($measurement),
            Truth(pneuservo_interfaces::PlantTruth),
            State($state),
            Friction(pneuservo_interfaces::ObserverFriction),
            Command(pneuservo_interfaces::ValveCommand),
            Trace($trace),
            Status(pneuservo_interfaces::IoStatus),
            Trajectory($crate::record::TrajectoryRecord),
            Stats($crate::record::LoggerStats),
            Change($crate::record::ChangeRecord),
        }

        // A sample that did not change converts to itself.
        #[allow(clippy::useless_conversion)]
        impl From<$name> for $crate::record::Record {
            fn from(r: $name) -> $crate::record::Record {
                use $crate::record::Record;
                match r {
                    $name::Measurement(s) => Record::Measurement(s.into()),
                    $name::Truth(s) => Record::Truth(s),
                    $name::State(s) => Record::State(s.into()),
                    $name::Friction(s) => Record::Friction(s),
                    $name::Command(c) => Record::Command(c),
                    $name::Trace(t) => Record::Trace(t.into()),
                    $name::Status(s) => Record::Status(s),
                    $name::Trajectory(t) => Record::Trajectory(t),
                    $name::Stats(s) => Record::Stats(s),
                    $name::Change(c) => Record::Change(c),
                }
            }
        }

        /// A payload of this version as a current record.
        pub(crate) fn decode(payload: &[u8]) -> Result<$crate::record::Record, String> {
            $crate::reader::decode_exact::<$name>(payload).map($crate::record::Record::from)
        }
    };
}

pub(crate) use old_record;
