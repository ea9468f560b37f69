//! What the plant is made of: the cylinder's equations, compressible flow, LuGre friction,
//! the simulated sensors and their noise. What a controller is designed against and what the
//! simulator (`crate::simulation::plant`) integrates.

pub mod friction;
pub mod gas;
pub mod noise;
pub mod plant_state;
pub mod sensor;
