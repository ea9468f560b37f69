//! The plant and what it is made of: the cylinder's equations, compressible flow, LuGre friction,
//! the simulated sensors and their noise. What a controller is designed against and what the
//! simulator integrates.

pub mod friction;
pub mod gas;
pub mod noise;
pub mod plant;
pub mod plant_state;
pub mod sensor;
