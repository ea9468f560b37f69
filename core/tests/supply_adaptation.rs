//! The supply estimated online (`controller.adapt_supply`): a plant whose supply is above the
//! model's, or sags during the run, is tracked as well as the model, and the estimate ends at the
//! plant's supply.

use pneuservo_core::config::params::Params;
use pneuservo_core::config::Config;
use pneuservo_core::simulation::closed_loop::ClosedLoop;
use pneuservo_core::trajectory::Trajectory;

/// The last 20 s's peak tracking error (mm) and the final p̂_s (Pa) of a 0.1 Hz sine on the rig stand-in.
fn sine(seconds: f64, sets: &[&str]) -> (f64, f64) {
    let mut all = vec!["sensors.profile=rig".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let p = Params::designed(&Config::default().with_overrides(&all).expect("valid")).expect("valid params");
    let mut lp = ClosedLoop::new(&p, Trajectory::parse("sine:0.15,0.1,0.1").expect("valid")).expect("fits the stroke");
    let (mut peak_mm, mut supply_hat_pa) = (0.0f64, 0.0);
    for _ in 0..(seconds / p.period.s) as usize {
        let r = lp.step();
        if r.t_s > seconds - 20.0 {
            peak_mm = peak_mm.max(1e3 * (r.truth.state.x_m - r.reference.x_m).abs());
        }
        supply_hat_pa = r.control.supply_hat_pa;
    }
    (peak_mm, supply_hat_pa)
}

#[test]
fn a_supply_above_the_model_is_found_and_tracked() {
    let (adapted_mm, supply_hat_pa) = sine(40.0, &["truth.rig.supply_pressure_pa=700000"]);
    let (fixed_mm, fixed_supply_pa) = sine(40.0, &["truth.rig.supply_pressure_pa=700000", "controller.adapt_supply=false"]);
    // Means over seeds 1-6 in docs/delay-aware-design.md: adapted well under 1 mm, several times that without.
    assert!(adapted_mm < 2.0 && fixed_mm > 4.0 * adapted_mm, "adapted {adapted_mm} mm, fixed {fixed_mm} mm");
    assert!((supply_hat_pa / 7e5 - 1.0).abs() < 0.02, "p̂_s {supply_hat_pa}");
    assert_eq!(fixed_supply_pa, 5e5, "without adaptation B uses the model's supply");
}

#[test]
fn a_sagging_supply_is_followed() {
    let drift = r#"truth.drift=[{key="rig.supply_pressure_pa",to=400000.0,start_s=20.0,over_s=20.0}]"#;
    let (peak_mm, supply_hat_pa) = sine(70.0, &["truth.rig.supply_pressure_pa=600000", drift]);
    assert!(peak_mm < 2.0, "{peak_mm} mm");
    assert!((supply_hat_pa / 4e5 - 1.0).abs() < 0.02, "p̂_s {supply_hat_pa}");
}
