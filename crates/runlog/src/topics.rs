//! A set of the per-cycle topics: which samples a joined cycle has, or lacks.

use pneuservo_interfaces::topics::{CONTROLLER_COMMAND, CONTROLLER_TRACE, ESTIMATOR_STATE, IO_STATUS, MEASUREMENT, OBSERVER_FRICTION, PLANT_TRUTH};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Topics(u8);

impl Topics {
    pub const NONE: Topics = Topics(0);
    pub const MEASUREMENT: Topics = Topics(1);
    pub const TRUTH: Topics = Topics(1 << 1);
    pub const STATE: Topics = Topics(1 << 2);
    pub const FRICTION: Topics = Topics(1 << 3);
    pub const COMMAND: Topics = Topics(1 << 4);
    pub const TRACE: Topics = Topics(1 << 5);
    pub const STATUS: Topics = Topics(1 << 6);
    pub const ALL: Topics = Topics(0x7f);

    /// Every per-cycle topic with its short name, in the order of the chain.
    pub fn each() -> [(Topics, &'static str); 7] {
        [
            (Topics::MEASUREMENT, MEASUREMENT.short_name()),
            (Topics::TRUTH, PLANT_TRUTH.short_name()),
            (Topics::STATE, ESTIMATOR_STATE.short_name()),
            (Topics::FRICTION, OBSERVER_FRICTION.short_name()),
            (Topics::COMMAND, CONTROLLER_COMMAND.short_name()),
            (Topics::TRACE, CONTROLLER_TRACE.short_name()),
            (Topics::STATUS, IO_STATUS.short_name()),
        ]
    }

    pub const fn union(self, other: Topics) -> Topics {
        Topics(self.0 | other.0)
    }

    pub const fn minus(self, other: Topics) -> Topics {
        Topics(self.0 & !other.0)
    }

    pub const fn intersection(self, other: Topics) -> Topics {
        Topics(self.0 & other.0)
    }

    pub const fn contains(self, other: Topics) -> bool {
        self.0 & other.0 == other.0
    }

    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The topics' short names (`estimator/state`), in the order of the chain.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Topics::each().into_iter().filter(move |(t, _)| self.contains(*t)).map(|(_, name)| name)
    }
}

impl std::ops::BitOr for Topics {
    type Output = Topics;
    fn bitor(self, other: Topics) -> Topics {
        self.union(other)
    }
}

/// The short names, comma-separated; `none` for the empty set.
impl std::fmt::Display for Topics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_empty() {
            return write!(f, "none");
        }
        for (i, name) in self.names().enumerate() {
            write!(f, "{}{name}", if i == 0 { "" } else { ", " })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_set_names_its_topics_in_chain_order() {
        let s = Topics::TRACE | Topics::STATE;
        assert_eq!(s.to_string(), "estimator/state, controller/trace");
        assert!(s.contains(Topics::STATE) && !s.contains(Topics::COMMAND));
        assert_eq!(s.minus(Topics::STATE), Topics::TRACE);
        assert_eq!(Topics::NONE.to_string(), "none");
    }
}
