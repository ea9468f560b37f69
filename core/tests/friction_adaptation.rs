//! The friction's scale estimated online (`controller.adapt_friction`): a plant whose F_st and
//! F_cl are twice or half the model's, or grow during the run, is tracked about as well as the
//! model, and the estimate ends at the plant's scale.

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::simulation::closed_loop::ClosedLoop;
use pneuservo_core::trajectory::Trajectory;

/// The last 20 s's peak tracking error (mm) and the final θ̂_F of a 0.1 Hz sine on the rig stand-in.
fn sine(seconds: f64, sets: &[&str]) -> (f64, f64) {
    let mut all = vec!["sensors.profile=rig".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let p = Params::designed(&Config::default().with_overrides(&all).expect("valid")).expect("valid params");
    let mut lp = ClosedLoop::new(&p, Trajectory::parse("sine:0.15,0.1,0.1").expect("valid")).expect("fits the stroke");
    let (mut peak_mm, mut scale_hat) = (0.0f64, f64::NAN);
    for _ in 0..(seconds / p.period.s) as usize {
        let r = lp.step();
        if r.t_s > seconds - 20.0 {
            peak_mm = peak_mm.max(1e3 * (r.truth.state.x_m - r.reference.x_m).abs());
        }
        scale_hat = r.estimate.friction_scale_hat;
    }
    (peak_mm, scale_hat)
}

fn scaled(scale: f64) -> String {
    format!(r#"truth.drift=[{{key="friction.scale",to={scale:?},start_s=0.0,over_s=0.0}}]"#)
}

#[test]
fn a_friction_twice_and_half_the_model_is_found_and_tracked() {
    // Means over seeds 1-6 in docs/delay-aware-design.md: adapted well under 1 mm, several times
    // that without.
    for scale in [2.0, 0.5] {
        let truth = scaled(scale);
        let (adapted_mm, scale_hat) = sine(40.0, &[&truth]);
        let (fixed_mm, fixed_scale) = sine(40.0, &[&truth, "controller.adapt_friction=false"]);
        assert!(adapted_mm < 1.5 && fixed_mm > 4.0 * adapted_mm, "x{scale}: adapted {adapted_mm} mm, fixed {fixed_mm} mm");
        assert!((scale_hat / scale - 1.0).abs() < 0.05, "x{scale}: θ̂_F {scale_hat}");
        assert_eq!(fixed_scale, 1.0, "without adaptation the models keep the model's friction");
    }
}

#[test]
fn a_growing_friction_is_followed() {
    let drift = r#"truth.drift=[{key="friction.scale",to=1.6,start_s=0.0,over_s=60.0}]"#;
    let (peak_mm, scale_hat) = sine(120.0, &[drift]);
    // The issue's check: the last 20 s within 2 mm, the estimate within 15 % (seeds 1-6: 0.53 mm, 1.597).
    assert!(peak_mm < 2.0, "{peak_mm} mm");
    assert!((scale_hat / 1.6 - 1.0).abs() < 0.05, "θ̂_F {scale_hat}");
}
