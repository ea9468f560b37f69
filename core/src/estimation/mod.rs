//! From measurements to the controller's state: the estimators of x1, x2, x3 and the Kalman
//! velocity filter.

pub mod estimator;
pub mod forgetting_least_squares;
pub mod friction_scale;
pub mod kalman;
pub mod lugre_kalman;
pub mod mass_estimate;
