//! The C interfaces of the boards, declared once: the types, constants and function signatures of
//! comedilib's `comedilib.h` ([`comedi`]) and of DAQNavi's `bdaqctrl.h` ([`daqnavi`]). The DAQ
//! bridge loads the vendor library and calls through these signatures; the simulated boards
//! export functions that are checked against the very same ones at compile time
//! (`const _: comedi::OpenFn = comedi_open;`), so the two sides cannot drift apart.
//! Declarations only: nothing here calls or loads anything.

pub mod comedi;
pub mod daqnavi;
