//! `pneuservo/operator/change` (history 1): a live parameter change of the running set
//! (`pneuservo set KEY=VALUE...`), answered on `pneuservo/operator/change_ack` with the
//! [`TrajectoryAck`](crate::samples::TrajectoryAck) shape (generation, generation in force, role,
//! verdict), as a trajectory change is.

use iceoryx2::prelude::ZeroCopySend;

use crate::samples::CycleHeader;

/// Capacity of [`OperatorChange::text`], bytes.
pub const CHANGE_TEXT_CAPACITY: usize = 4096;

/// A live change. `text` is a TOML document: the changed keys as a fragment of the config file
/// (`[layer]`) and the design resolved once for the result (`[design]`), so every process runs the
/// very same rates. It takes effect at cycle `header.seq`, a little ahead of the running one.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("pneuservo.OperatorChange.v1")]
pub struct OperatorChange {
    /// `seq` = the cycle from which the change is in force.
    pub header: CycleHeader,
    /// Increases with every published change (the first is 1).
    pub generation: u64,
    pub text_len: u32,
    pub reserved: u32,
    pub text: [u8; CHANGE_TEXT_CAPACITY],
}

/// The text does not fit into [`OperatorChange::text`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the change is {0} bytes long as TOML; at most {CHANGE_TEXT_CAPACITY} fit into a sample")]
pub struct ChangeTooLong(pub usize);

impl OperatorChange {
    pub fn new(text: &str, generation: u64, start_seq: u64, period_ns: u64) -> Result<OperatorChange, ChangeTooLong> {
        let bytes = text.as_bytes();
        if bytes.len() > CHANGE_TEXT_CAPACITY {
            return Err(ChangeTooLong(bytes.len()));
        }
        let mut buf = [0u8; CHANGE_TEXT_CAPACITY];
        buf[..bytes.len()].copy_from_slice(bytes);
        Ok(OperatorChange { header: CycleHeader::new(start_seq, period_ns), generation, text_len: bytes.len() as u32, reserved: 0, text: buf })
    }

    /// The text (empty if the bytes are not UTF-8, which a parser then rejects).
    pub fn text_str(&self) -> &str {
        let n = (self.text_len as usize).min(CHANGE_TEXT_CAPACITY);
        std::str::from_utf8(&self.text[..n]).unwrap_or("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_text_round_trips_and_a_long_one_is_refused() {
        let c = OperatorChange::new("[layer.observer]\ntau_z_per_s = 20.0\n", 3, 1200, 1_000_000).expect("fits");
        assert_eq!((c.text_str(), c.generation, c.header.seq), ("[layer.observer]\ntau_z_per_s = 20.0\n", 3, 1200));
        let long = "x".repeat(CHANGE_TEXT_CAPACITY + 1);
        assert_eq!(OperatorChange::new(&long, 1, 0, 1).expect_err("too long"), ChangeTooLong(CHANGE_TEXT_CAPACITY + 1));
    }
}
