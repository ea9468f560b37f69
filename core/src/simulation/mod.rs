//! The whole loop offline, its trace and its figures: what `pneuservo sim`, the tests, the
//! benchmarks and the report run.

pub mod closed_loop;
pub mod plant;
pub mod metrics;
pub mod trace;
