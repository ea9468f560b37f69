//! The moving mass estimated online (`controller.adapt_mass`): a plant ten times the model's mass
//! is tracked without the limit cycle of a filter and law that keep the model's mass, and the
//! Kalman filter runs the estimate; a step, whose reference does not move, is fitted on the
//! loop's own approach.

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::simulation::closed_loop::ClosedLoop;
use pneuservo_core::trajectory::Trajectory;

/// The last 20 s of a 30 s 0.1 Hz sine on the rig stand-in: (peak error mm, saturated fraction,
/// the final M̂ of the estimator).
fn sine(sets: &[&str]) -> (f64, f64, f64) {
    run("sine:0.15,0.1,0.1", 30.0, 10.0, sets)
}

/// `trajectory` for `secs` on the rig stand-in, judged after `from_s`.
fn run(trajectory: &str, secs: f64, from_s: f64, sets: &[&str]) -> (f64, f64, f64) {
    let mut all = vec!["sensors.profile=rig".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let p = Params::designed(&Config::default().with_overrides(&all).expect("valid")).expect("valid params");
    let mut lp = ClosedLoop::new(&p, Trajectory::parse(trajectory).expect("valid")).expect("fits the stroke");
    let (mut peak_mm, mut saturated, mut judged, mut mass_hat_kg) = (0.0f64, 0usize, 0usize, f64::NAN);
    for _ in 0..(secs / p.period.s) as usize {
        let r = lp.step();
        if r.t_s > from_s {
            peak_mm = peak_mm.max(1e3 * (r.truth.state.x_m - r.reference.x_m).abs());
            saturated += usize::from(r.control.saturated);
            judged += 1;
        }
        mass_hat_kg = r.estimate.mass_hat_kg;
    }
    (peak_mm, saturated as f64 / judged as f64, mass_hat_kg)
}

#[test]
fn a_payload_of_ten_times_the_model_is_found_and_tracked() {
    // Seed 1: 0.10 mm, none saturated (means over seeds 1-6 in docs/delay-aware-design.md); with
    // the filter at the model's mass 2.5 mm, 15 % saturated; without the estimate 4.0 mm.
    let (adapted_mm, saturated, mass_hat_kg) = sine(&["truth.rig.mass_kg=5.0"]);
    assert!(adapted_mm < 0.5 && saturated < 0.05, "adapted: {adapted_mm} mm, {:.1} % saturated", saturated * 100.0);
    assert!((mass_hat_kg / 5.0 - 1.0).abs() < 0.1, "M̂ {mass_hat_kg}");
    let (fixed_mm, _, fixed_mass) = sine(&["truth.rig.mass_kg=5.0", "controller.adapt_mass=false"]);
    assert!(fixed_mm > 2.0, "without the estimate: {fixed_mm} mm");
    assert_eq!(fixed_mass, 0.5, "the model's mass without controller.adapt_mass");
}

#[test]
fn on_the_model_the_estimate_stays_at_the_model() {
    let (peak_mm, saturated, mass_hat_kg) = sine(&[]);
    assert!(peak_mm < 1.5 && saturated == 0.0, "{peak_mm} mm, {saturated}");
    assert!((mass_hat_kg / 0.5 - 1.0).abs() < 0.15, "M̂ {mass_hat_kg}");
}

#[test]
fn a_step_finds_a_heavy_payload_on_its_approach_and_the_model_keeps_its_mass() {
    // Seed 1, the last 1 s of a 3 s step (the steady state of `sim`): with the fit gated on the
    // reference's velocity alone (0 for a step) M̂ stayed 0.5 kg and the 5 kg plant rang at
    // 0.74 mm (mean of seeds 1-6); fitted on the approach, 0.03 mm.
    let (heavy_mm, saturated, heavy_kg) = run("step:0.25", 3.0, 2.0, &["truth.rig.mass_kg=5.0"]);
    assert!((heavy_kg / 5.0 - 1.0).abs() < 0.1, "M̂ {heavy_kg}");
    assert!(heavy_mm < 0.2 && saturated == 0.0, "{heavy_mm} mm, {saturated}");
    for step in ["step:0.25", "step:0.01", "step:0.299"] {
        let (peak_mm, _, mass_hat_kg) = run(step, 3.0, 2.0, &[]);
        assert!((mass_hat_kg / 0.5 - 1.0).abs() < 0.05, "{step}: M̂ {mass_hat_kg}");
        assert!(peak_mm < 0.5, "{step}: {peak_mm} mm");
    }
}
