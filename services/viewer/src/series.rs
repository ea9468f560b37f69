//! The series the viewer shows: entity path, display name, colour, unit, and how each value is
//! computed from a [`ViewerCycle`]. One entity per series, so every series has its own name,
//! colour and sample count; series that share a plot share a parent entity (`position/...`).

use crate::cycle::ViewerCycle;

/// How the viewer thins a series out when zoomed out (more samples than pixels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregation {
    /// Mean of the samples in a pixel column: smooth signals.
    Average,
    /// Min and max band: signals whose extremes matter (relay-like valve commands, latency).
    MinMax,
}

/// One plotted line.
#[derive(Debug, Clone, Copy)]
pub struct Series {
    /// Rerun entity path.
    pub path: &'static str,
    /// Legend name, with the unit.
    pub name: &'static str,
    /// RGB colour.
    pub color: [u8; 3],
    /// Unit as shown.
    pub unit: &'static str,
    /// Zoomed-out thinning.
    pub aggregation: Aggregation,
    /// With decimation, show the largest value of the cycles between two kept ones instead of
    /// the kept cycle's own (so a latency spike is never decimated away).
    pub peak_over_decimation: bool,
    /// The value shown for one cycle (NaN: no sample this cycle).
    pub value: fn(&ViewerCycle) -> f64,
}

const MM_PER_M: f64 = 1.0e3;
const PA_PER_BAR: f64 = 1.0e5;

const WHITE: [u8; 3] = [235, 235, 235];
const BLUE: [u8; 3] = [66, 153, 255];
const GREEN: [u8; 3] = [70, 200, 90];
const RED: [u8; 3] = [240, 80, 70];
const AMBER: [u8; 3] = [255, 176, 0];
const MAGENTA: [u8; 3] = [230, 110, 220];
const CYAN: [u8; 3] = [60, 210, 220];

/// Every series, in a fixed order (the order of the columns a [`crate::Recorder`] buffers).
pub const SERIES: &[Series] = &[
    Series { path: "position/reference", name: "x_ref [mm]", color: WHITE, unit: "mm", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.x_ref_m * MM_PER_M },
    Series { path: "position/measured", name: "x measured [mm]", color: BLUE, unit: "mm", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.x_m * MM_PER_M },
    Series { path: "position/true", name: "x true [mm]", color: GREEN, unit: "mm", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.x_true_m * MM_PER_M },
    Series { path: "velocity/estimated", name: "v estimated [m/s]", color: BLUE, unit: "m/s", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.v_hat_m_s },
    Series { path: "velocity/true", name: "v true [m/s]", color: GREEN, unit: "m/s", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.v_true_m_s },
    Series { path: "error/measured", name: "x - x_ref measured [mm]", color: BLUE, unit: "mm", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| (c.x_m - c.x_ref_m) * MM_PER_M },
    Series { path: "error/true", name: "x - x_ref true [mm]", color: GREEN, unit: "mm", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| (c.x_true_m - c.x_ref_m) * MM_PER_M },
    Series { path: "pressure/p1", name: "p1 [bar abs]", color: RED, unit: "bar", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.p1_pa / PA_PER_BAR },
    Series { path: "pressure/p2", name: "p2 [bar abs]", color: BLUE, unit: "bar", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.p2_pa / PA_PER_BAR },
    Series { path: "pressure/supply", name: "supply measured [bar abs]", color: AMBER, unit: "bar", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.supply_pa / PA_PER_BAR },
    Series { path: "valve/u", name: "u [V]", color: AMBER, unit: "V", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.u_v },
    Series { path: "valve/u1", name: "u1 [V]", color: RED, unit: "V", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.u1_v },
    Series { path: "valve/u2", name: "u2 [V]", color: BLUE, unit: "V", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.u2_v },
    Series { path: "friction/estimated", name: "F_hat [N]", color: MAGENTA, unit: "N", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.friction_hat_n },
    Series { path: "friction/true", name: "F true [N]", color: GREEN, unit: "N", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.friction_true_n },
    Series { path: "friction/filter", name: "F filter, bristle state [N]", color: CYAN, unit: "N", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.filter_friction_hat_n },
    Series { path: "friction/disturbance", name: "d_hat, Kalman disturbance [N]", color: AMBER, unit: "N", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.disturbance_hat_n },
    Series { path: "adaptation/supply_hat", name: "p_s estimated [bar abs]", color: AMBER, unit: "bar", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.supply_hat_pa / PA_PER_BAR },
    Series { path: "adaptation/mass_hat", name: "M estimated [kg]", color: CYAN, unit: "kg", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.mass_hat_kg },
    Series { path: "adaptation/friction_scale", name: "F_st, F_cl scale estimated [x model]", color: MAGENTA, unit: "x model", aggregation: Aggregation::Average, peak_over_decimation: false, value: |c| c.friction_scale_hat },
    Series { path: "surface/s1", name: "s1 [mm]", color: CYAN, unit: "mm", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.s1_m * MM_PER_M },
    Series { path: "surface/s2", name: "s2 [m/s]", color: CYAN, unit: "m/s", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.s2_m_s },
    Series { path: "surface/s3", name: "s3 [N]", color: CYAN, unit: "N", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.s3_n },
    Series { path: "timing/latency", name: "loop latency [us]", color: AMBER, unit: "us", aggregation: Aggregation::MinMax, peak_over_decimation: true, value: |c| c.latency_us },
    // A u64 count shown as f64: exact below 2^53 cycles (285 000 years at 1 kHz).
    Series { path: "timing/missed_cycles", name: "missed cycles", color: RED, unit: "cycles", aggregation: Aggregation::MinMax, peak_over_decimation: false, value: |c| c.missed_cycles as f64 },
];

/// Number of series.
pub const SERIES_COUNT: usize = SERIES.len();

/// The series at `path`, if any.
pub fn series(path: &str) -> Option<&'static Series> {
    SERIES.iter().find(|s| s.path == path)
}
