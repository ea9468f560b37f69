//! pneuservo-interfaces: the contract between the processes of the set (docs/design.md §6).
//! It knows nothing of `core`: the service glue that joins the two is `pneuservo-runtime`.
//!
//! * [`samples`]: every sample as a `#[repr(C)]`, `ZeroCopySend` type with a stable `type_name`,
//!   each starting with the cycle header (`seq`, `t_ns`), units in the field names;
//! * [`change`]: the live parameter change of a running set;
//! * [`flags`]: the samples' typed bit sets and value sets;
//! * [`topics`]: the topics as constants tied to their payload type, and all QoS in one place;
//! * [`domain`]: the iceoryx2 prefix of a run, so tests and a live rig never see each other;
//! * [`Ports`]: the only way a process opens a service, so every opener uses the same settings;
//! * [`variant`]: the iceoryx2 service variant (semaphore wake-ups).

pub mod change;
pub mod domain;
pub mod flags;
pub mod ports;
pub mod samples;
pub mod topics;
pub mod variant;

pub use ports::{Listener, Notifier, Ports, Publisher, Subscriber};
pub use change::OperatorChange;
pub use samples::*;
pub use topics::{Role, Topic};
pub use variant::Svc;
/// The iceoryx2 marker trait of the samples, for code generic over them.
pub use iceoryx2::prelude::ZeroCopySend;
