//! The typed flags and values of the samples. A bit set is a `#[repr(C)]` newtype over `u32` made
//! a bit set by `bitflags` (every bit pattern is a valid value, so a sample from shared memory or
//! a log cannot hold an invalid one, and serde writes it as the bare `u32`: the logged bytes are
//! those of the integer). A value set is a `#[repr(u32)]` enum; the sample keeps the plain `u32`
//! (a peer or an old log may send a number this build does not know, which must not be undefined
//! behaviour) and the enum comes out of it by a checked [`TryFrom<u32>`].

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// A bit set of a sample: the `u32` newtype with its `Debug` printing the flag names.
macro_rules! sample_bits {
    ($(#[$doc:meta])* $name:ident, $type_name:literal { $($(#[$fattr:ident $($fargs:tt)*])* $flag:ident = $bit:expr;)* }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, ZeroCopySend)]
        #[repr(C)]
        #[serde(transparent)]
        #[type_name($type_name)]
        pub struct $name(u32);

        bitflags::bitflags! {
            impl $name: u32 {
                $($(#[$fattr $($fargs)*])* const $flag = $bit;)*
            }
        }

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}(", stringify!($name))?;
                bitflags::parser::to_writer(self, &mut *f)?;
                write!(f, ")")
            }
        }
    };
}

sample_bits! {
    /// The state of a cycle, as the clock master sets it in `Measurement::status` and
    /// `IoStatus::flags`: one meaning per bit for both (`FINISHED` is only ever in `IoStatus`,
    /// `COMMAND_MISSED` and `SAFE_STATE` only in `Measurement`).
    CycleFlags, "pneuservo.CycleFlags.v1" {
        /// The cycle comes from the plant simulator, not a rig.
        SIMULATED = 1;
        /// The valves are in the safe state (the watchdog tripped or the board failed).
        SAFE_STATE = 1 << 1;
        /// The command of the previous cycle did not arrive in time; the last one was held.
        COMMAND_MISSED = 1 << 2;
        /// The clock master runs in lockstep (no wall-clock pacing).
        LOCKSTEP = 1 << 3;
        /// The clock master has run all the cycles it was asked for and stopped the loop.
        FINISHED = 1 << 4;
        /// The first cycle of a clock master started again mid-run (`--first-seq`): the cycles
        /// between the last one of the master before and this one were never run, so their
        /// samples were never sent (a gap there is not a loss).
        RESUMED = 1 << 5;
    }
}

impl CycleFlags {
    /// The flags of an `IoStatus` written by format-2 logs, whose own bit set had LOCKSTEP in
    /// bit 0, FINISHED in bit 1 and SIMULATED in bit 2.
    pub fn from_io_status_v1(bits: u32) -> CycleFlags {
        let mut flags = CycleFlags::empty();
        flags.set(CycleFlags::LOCKSTEP, bits & 1 != 0);
        flags.set(CycleFlags::FINISHED, bits & (1 << 1) != 0);
        flags.set(CycleFlags::SIMULATED, bits & (1 << 2) != 0);
        flags
    }
}

sample_bits! {
    /// `ValveCommand::flags`.
    CommandFlags, "pneuservo.CommandFlags.v1" {
        /// The command was saturated at ±u_limit.
        SATURATED = 1;
        /// An input or intermediate was not finite: the command is neutral (u = 0).
        NON_FINITE = 1 << 1;
    }
}

/// A `u32` of a sample that names no value of its set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownValue {
    pub set: &'static str,
    pub value: u32,
    /// The values of the set and their names.
    pub allowed: &'static [(u32, &'static str)],
}

impl std::fmt::Display for UnknownValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} is not a {} value (allowed:", self.value, self.set)?;
        for (i, (value, name)) in self.allowed.iter().enumerate() {
            write!(f, "{} {value} {name}", if i == 0 { "" } else { "," })?;
        }
        write!(f, ")")
    }
}

impl std::error::Error for UnknownValue {}

/// A value set: the `#[repr(u32)]` enum, its checked `TryFrom<u32>` and its `u32`.
macro_rules! sample_values {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $value:literal,)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u32)]
        pub enum $name {
            $($(#[$vdoc])* $variant = $value,)*
        }

        impl TryFrom<u32> for $name {
            type Error = UnknownValue;
            fn try_from(value: u32) -> Result<$name, UnknownValue> {
                match value {
                    $($value => Ok($name::$variant),)*
                    _ => Err(UnknownValue {
                        set: stringify!($name),
                        value,
                        allowed: &[$(($value, stringify!($variant)),)*],
                    }),
                }
            }
        }

        impl From<$name> for u32 {
            fn from(v: $name) -> u32 {
                v as u32
            }
        }
    };
}

sample_values! {
    /// `ValveCommand::mode` / `ControllerTrace::mode`.
    CommandMode {
        /// Plain MSS (`controller.kind = "mss"`).
        Mss = 0,
        /// MSS with the LuGre compensator, F̂ from the observer of this very cycle.
        Lugre = 1,
        /// `lugre` configured but no friction estimate of this cycle: plain MSS for this cycle.
        LugreFallbackMss = 2,
        /// The force loop of a friction experiment's break-away test: the trace's x3d is F_d.
        ForceTest = 3,
    }
}

sample_values! {
    /// `TrajectoryAck::verdict`.
    AckVerdict {
        /// The start-up announcement: nothing received yet.
        None = 0,
        /// Taken into the schedule.
        Accepted = 1,
        /// The very generation it holds, again (a history replayed): nothing to do.
        Already = 2,
        /// Ignored: not newer than the generation in force.
        StaleGeneration = 3,
        /// Rejected: the spec does not parse or leaves the stroke.
        Invalid = 4,
    }
}

sample_values! {
    /// `IoStatus::watchdog`.
    Watchdog {
        /// Commands arrive in time.
        Ok = 0,
        /// At least one command missed: the last one is held.
        Holding = 1,
        /// More than `safety.max_missed_cycles` in a row missed (or a board fault): the valves
        /// are in the safe state.
        SafeState = 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bit_set_is_its_u32_in_memory_and_on_disk() {
        assert_eq!((std::mem::size_of::<CycleFlags>(), std::mem::align_of::<CycleFlags>()), (4, 4));
        let f = CycleFlags::SIMULATED | CycleFlags::LOCKSTEP;
        assert_eq!(postcard::to_stdvec(&f).expect("encode"), postcard::to_stdvec(&f.bits()).expect("encode"));
        assert_eq!(format!("{f:?}"), "CycleFlags(SIMULATED | LOCKSTEP)");
        // An unknown bit (a newer writer) is kept, not lost.
        assert_eq!(CycleFlags::from_bits_retain(1 << 30).bits(), 1 << 30);
    }

    #[test]
    fn each_cycle_bit_has_one_meaning() {
        let all: Vec<u32> = CycleFlags::all().iter().map(|f| f.bits()).collect();
        assert!(all.iter().all(|b| b.count_ones() == 1));
        assert_eq!(all.iter().sum::<u32>(), CycleFlags::all().bits(), "no two flags share a bit: {all:?}");
        // The format-2 IoStatus bits map onto the shared set.
        assert_eq!(CycleFlags::from_io_status_v1(0b111), CycleFlags::LOCKSTEP | CycleFlags::FINISHED | CycleFlags::SIMULATED);
        assert_eq!(CycleFlags::from_io_status_v1(0b100), CycleFlags::SIMULATED);
    }

    #[test]
    fn a_value_is_checked_on_the_way_in() {
        for m in [CommandMode::Mss, CommandMode::Lugre, CommandMode::LugreFallbackMss, CommandMode::ForceTest] {
            assert_eq!(CommandMode::try_from(u32::from(m)), Ok(m));
        }
        assert_eq!(Watchdog::try_from(2), Ok(Watchdog::SafeState));
        assert_eq!(AckVerdict::try_from(4), Ok(AckVerdict::Invalid));
        let e = Watchdog::try_from(7).expect_err("7 is no watchdog state");
        assert_eq!(e.to_string(), "7 is not a Watchdog value (allowed: 0 Ok, 1 Holding, 2 SafeState)");
    }
}
