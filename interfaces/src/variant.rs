//! The iceoryx2 service variant of pneuservo.
//!
//! Everything as in `ipc::Service` except the event concept: iceoryx2-cal's
//! `SemaphoreShmCountingBitSet` (a POSIX semaphore in shared memory) instead of Unix-datagram
//! sockets. Measured on the 2-core rig VM (docs/design.md §6) it cuts the per-cycle wake-up latency of a
//! 4-process chain from p99 257 µs to 36 µs. Semaphore triggers have no file descriptor, so they
//! cannot go into a WaitSet: every stage blocks on exactly one listener with a timeout.
//!
//! To fall back to the stock variant, make [`Svc`] an alias of `iceoryx2::service::ipc::Service`;
//! nothing else changes.

use core::fmt::Debug;

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::*;

/// `ipc::Service` with semaphore-based events.
#[derive(Debug, Clone)]
pub struct SemaphoreIpc {}

impl iceoryx2::service::Service for SemaphoreIpc {
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::PersistentIpc<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::SemaphoreShmCountingBitSet;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> = dynamic_storage::recommended::Ipc<KeyType>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<SemaphoreIpc> for SemaphoreIpc {}

/// The service variant every pneuservo process uses.
pub type Svc = SemaphoreIpc;
