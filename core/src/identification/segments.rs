//! The static friction map from a run: one point per constant-velocity segment.
//!
//! A segment is a run of cycles whose reference cruises (ẋ1d constant and non-zero, ẍ1d = 0);
//! its first part (the corner's transient) and its last few cycles are discarded. On what is
//! left the piston's force balance gives the friction, F = p1 A1 - p2 A2 + F_rod - M a, with the
//! mean velocity and the (small) mean acceleration from a quadratic fit of the measured position.

use nalgebra::{Matrix3, Vector3};

use crate::identification::{IdentSample, PistonForce};

/// Part of a segment discarded after its corner: this fraction, at least [`SETTLE_MIN_S`].
pub const SETTLE_FRACTION: f64 = 0.25;
pub const SETTLE_MIN_S: f64 = 0.1;
/// Part discarded before the next corner.
pub const TAIL_FRACTION: f64 = 0.05;
/// Fewest cycles a segment must keep to give a point.
pub const MIN_SEGMENT_SAMPLES: usize = 50;
/// A segment is a steady slide, and its mean force a point of the static curve, only if its
/// position stays within this RMS of a smooth (quadratic) motion, m ...
pub const MAX_WOBBLE_M: f64 = 2e-4;
/// ... and its mean velocity is within this fraction of the reference's.
pub const MAX_SPEED_DEVIATION: f64 = 0.1;
/// ... and its mean force has a standard error of at most this, N (a slow pass that creeps
/// with dither relaxes the bristles and wanders; its mean is no point of the curve).
pub const MAX_STD_ERROR_N: f64 = 0.2;
/// Batches for the standard error of a segment's mean force (the samples are correlated).
const BATCHES: usize = 8;

/// One point of the static map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionPoint {
    /// Mean measured velocity, m/s.
    pub velocity_m_s: f64,
    /// Mean friction force, N (signed like the velocity).
    pub friction_n: f64,
    /// Standard error of `friction_n`, N.
    pub friction_std_error_n: f64,
    /// Mean acceleration taken out by M a, m/s².
    pub acceleration_m_s2: f64,
    /// RMS of the position about its quadratic fit, m: small for a steady slide, large for
    /// stick-slip or a limit cycle (whose mean force is not the static curve).
    pub position_wobble_m: f64,
    /// The reference's cruise velocity, m/s.
    pub reference_velocity_m_s: f64,
    pub samples: usize,
    /// Time of its first kept sample, s.
    pub t_start_s: f64,
}

/// Index ranges `[start, end)` of the cruise runs of the reference.
pub fn cruise_runs(samples: &[IdentSample]) -> Vec<(usize, usize)> {
    let cruising = |s: &IdentSample| s.a_ref_m_s2 == 0.0 && s.v_ref_m_s != 0.0 && s.v_ref_m_s.is_finite();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if !cruising(&samples[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < samples.len() && cruising(&samples[i + 1]) && samples[i + 1].v_ref_m_s == samples[start].v_ref_m_s {
            i += 1;
        }
        i += 1;
        runs.push((start, i));
    }
    runs
}

impl FrictionPoint {
    /// A steady slide at the commanded speed (see [`MAX_WOBBLE_M`], [`MAX_SPEED_DEVIATION`], [`MAX_STD_ERROR_N`]).
    pub fn is_steady(&self) -> bool {
        self.position_wobble_m <= MAX_WOBBLE_M
            && self.friction_std_error_n <= MAX_STD_ERROR_N
            && (self.velocity_m_s - self.reference_velocity_m_s).abs() <= MAX_SPEED_DEVIATION * self.reference_velocity_m_s.abs()
    }
}

/// The static-map points of a run; segments too short after trimming are left out.
pub fn friction_points(samples: &[IdentSample], piston: &PistonForce) -> Vec<FrictionPoint> {
    cruise_runs(samples)
        .into_iter()
        .filter_map(|(a, b)| {
            let run = &samples[a..b];
            let duration = run[run.len() - 1].t_s - run[0].t_s;
            let t0 = run[0].t_s + (SETTLE_FRACTION * duration).max(SETTLE_MIN_S);
            let t1 = run[run.len() - 1].t_s - TAIL_FRACTION * duration;
            let kept: Vec<&IdentSample> = run.iter().filter(|s| s.t_s >= t0 && s.t_s <= t1).collect();
            (kept.len() >= MIN_SEGMENT_SAMPLES).then(|| point(&kept, piston)).flatten()
        })
        .collect()
}

fn point(kept: &[&IdentSample], piston: &PistonForce) -> Option<FrictionPoint> {
    let n = kept.len();
    let t_mid = 0.5 * (kept[0].t_s + kept[n - 1].t_s);
    // x = c0 + c1 τ + c2 τ², τ = t - t_mid: v at the middle = c1, a = 2 c2.
    let (mut ata, mut atb) = (Matrix3::zeros(), Vector3::zeros());
    for s in kept {
        let tau = s.t_s - t_mid;
        let row = Vector3::new(1.0, tau, tau * tau);
        ata += row * row.transpose();
        atb += row * s.x_m;
    }
    let c = ata.lu().solve(&atb)?;
    let (velocity, accel) = (c[1], 2.0 * c[2]);
    let wobble = (kept.iter().map(|s| {
        let tau = s.t_s - t_mid;
        (s.x_m - c[0] - c[1] * tau - c[2] * tau * tau).powi(2)
    }).sum::<f64>() / n as f64).sqrt();
    let forces: Vec<f64> = kept.iter().map(|s| piston.net_force_n(s) - piston.mass_kg * accel).collect();
    let mean = forces.iter().sum::<f64>() / n as f64;
    let batch = n / BATCHES;
    let means: Vec<f64> = (0..BATCHES).map(|k| forces[k * batch..(k + 1) * batch].iter().sum::<f64>() / batch as f64).collect();
    let mm = means.iter().sum::<f64>() / BATCHES as f64;
    let var = means.iter().map(|m| (m - mm).powi(2)).sum::<f64>() / (BATCHES - 1) as f64;
    let se = (var / BATCHES as f64).sqrt().max(1e-3);
    (velocity.is_finite() && mean.is_finite()).then_some(FrictionPoint {
        velocity_m_s: velocity,
        friction_n: mean,
        friction_std_error_n: se,
        acceleration_m_s2: accel,
        position_wobble_m: wobble,
        reference_velocity_m_s: kept[0].v_ref_m_s,
        samples: n,
        t_start_s: kept[0].t_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piston() -> PistonForce {
        PistonForce { area1_m2: 1e-3, area2_m2: 1e-3, rod_force_n: 0.0, mass_kg: 0.5 }
    }

    #[test]
    fn a_cruise_gives_its_mean_force_and_velocity_and_corners_are_dropped() {
        let ts = 1e-3;
        let mut samples = Vec::new();
        for k in 0..3000 {
            let t = f64::from(k) * ts;
            let cruise = (500..2500).contains(&k);
            // A transient in the first 0.1 s of the cruise that must not count.
            let extra = if (500..600).contains(&k) { 1e5 } else { 0.0 };
            let noise = if k % 2 == 0 { 100.0 } else { -100.0 };
            samples.push(IdentSample {
                t_s: t,
                x_m: 0.05 + 0.02 * t,
                p1_pa: 2e5 + 1.2e4 + extra + noise,
                p2_pa: 2e5,
                v_ref_m_s: if cruise { 0.02 } else { 0.0 },
                a_ref_m_s2: if cruise { 0.0 } else { 1.0 },
                x_ref_m: 0.05 + 0.02 * t,
                force_test: false,
                force_demand_n: 0.0,
            });
        }
        let pts = friction_points(&samples, &piston());
        assert_eq!(pts.len(), 1);
        let p = pts[0];
        assert!((p.velocity_m_s - 0.02).abs() < 1e-9, "{p:?}");
        assert!((p.friction_n - 12.0).abs() < 1e-6, "{p:?}");
        assert!(p.t_start_s >= 1.0 - 1e-9 && p.samples < 1500, "{p:?}");
    }

    #[test]
    fn short_or_accelerating_runs_give_no_point() {
        let samples: Vec<IdentSample> = (0..40)
            .map(|k| IdentSample { t_s: f64::from(k) * 1e-3, x_m: 0.1, p1_pa: 1e5, p2_pa: 1e5, x_ref_m: 0.1, v_ref_m_s: 0.1, a_ref_m_s2: 0.0, force_test: false, force_demand_n: 0.0 })
            .collect();
        assert!(friction_points(&samples, &piston()).is_empty());
        assert_eq!(cruise_runs(&samples), vec![(0, 40)]);
    }
}
