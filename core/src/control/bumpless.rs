//! Bumpless transfer for a live change of the law (gains, `controller.kind`, `u_limit_v`): the
//! new law starts from the command last applied, as a textbook transfer initialises the new
//! controller on the old one's output. In the cycle of the switch the command is the last one
//! again, and the difference to the new law's decays linearly to zero over [`TRANSFER_S`]; after
//! that the new law alone commands. Each cycle of the transfer changes u by what the new law
//! asks plus at most 1/N of the offset (N = [`TRANSFER_S`] / Ts). The new law's own limit
//! applies from the first cycle (a tighter `u_limit_v` is a safety limit).

use crate::control::ControlOutput;
use crate::model::gas::valve_pair_v;

/// How long the old law's command fades out after a switch, s.
pub const TRANSFER_S: f64 = 0.1;

/// The offset between the old and the new law's command, fading out cycle by cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bumpless {
    offset_v: f64,
    /// Cycles left, counting this one.
    remaining: u32,
    cycles: u32,
}

impl Bumpless {
    /// The transfer from the command last applied, `last_u_v`, to the new law's `new` of the
    /// cycle of the switch, over [`TRANSFER_S`] at `period_s`. A non-finite side transfers
    /// nothing.
    pub fn start(last_u_v: f64, new: &ControlOutput, period_s: f64) -> Bumpless {
        let cycles = (TRANSFER_S / period_s).ceil().max(1.0) as u32;
        let offset_v = last_u_v - new.u_v;
        let offset_v = if offset_v.is_finite() && !new.non_finite { offset_v } else { 0.0 };
        Bumpless { offset_v, remaining: cycles, cycles }
    }

    /// Whether the old law's command has faded out.
    pub fn done(&self) -> bool {
        self.remaining == 0
    }

    /// The new law's `out` with this cycle's share of the offset, within ±`u_limit_v`.
    pub fn apply(&mut self, out: &mut ControlOutput, u_limit_v: f64) {
        if self.remaining == 0 || out.non_finite || out.force_test {
            return;
        }
        let share = f64::from(self.remaining) / f64::from(self.cycles);
        self.remaining -= 1;
        let u_v = (out.u_v + self.offset_v * share).clamp(-u_limit_v, u_limit_v);
        let [u1_v, u2_v] = valve_pair_v(u_v);
        out.saturated = u_v.abs() >= u_limit_v;
        (out.u_v, out.u1_v, out.u2_v) = (u_v, u1_v, u2_v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(u_v: f64) -> ControlOutput {
        let [u1_v, u2_v] = valve_pair_v(u_v);
        ControlOutput { u_v, u_unsat_v: u_v, u1_v, u2_v, ..ControlOutput::default() }
    }

    #[test]
    fn the_switch_cycle_commands_the_last_command_then_the_offset_fades_linearly() {
        let period_s = 0.01;
        let mut b = Bumpless::start(1.0, &out(0.2), period_s);
        let mut first = out(0.2);
        b.apply(&mut first, 2.5);
        assert!((first.u_v - 1.0).abs() < 1e-12 && (first.u1_v + first.u2_v - 5.0).abs() < 1e-12);
        let mut previous = first.u_v;
        for _ in 1..10 {
            let mut o = out(0.2);
            b.apply(&mut o, 2.5);
            assert!((previous - o.u_v - 0.08).abs() < 1e-9, "a tenth of the offset per cycle: {previous} -> {}", o.u_v);
            previous = o.u_v;
        }
        assert!(b.done());
        let mut o = out(0.2);
        b.apply(&mut o, 2.5);
        assert_eq!(o.u_v, 0.2, "the new law alone");
    }

    #[test]
    fn a_tighter_limit_acts_at_once_and_a_non_finite_side_transfers_nothing() {
        let mut b = Bumpless::start(2.0, &out(1.0), 0.001);
        let mut o = out(1.0);
        b.apply(&mut o, 1.5);
        assert_eq!((o.u_v, o.saturated), (1.5, true));
        let mut b = Bumpless::start(f64::NAN, &out(1.0), 0.001);
        let mut o = out(1.0);
        b.apply(&mut o, 2.5);
        assert_eq!(o.u_v, 1.0);
        let nan = ControlOutput { non_finite: true, ..out(0.0) };
        let mut b = Bumpless::start(1.0, &nan, 0.001);
        let mut o = out(0.5);
        b.apply(&mut o, 2.5);
        assert_eq!(o.u_v, 0.5);
    }
}
