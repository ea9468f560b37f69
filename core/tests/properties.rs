//! The property targets of `core/examples/properties.rs` with proptest's default case count
//! (the example runs 100 000 per target and prints the table).

#[path = "../examples/properties.rs"]
#[allow(dead_code)]
mod properties;

fn check(name: &str) {
    let target = properties::TARGETS.iter().find(|t| t.0 == name).unwrap_or_else(|| panic!("no target {name}"));
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256);
    if let Err(e) = properties::run_target(target, cases) {
        panic!("{name}: {e}");
    }
}

#[test]
fn controller_commands_are_always_finite_and_within_limits() {
    check("controller commands");
}

#[test]
fn the_estimator_recovers_from_any_reading() {
    check("estimator steps");
}

#[test]
fn the_observer_stays_within_its_bound() {
    check("observer steps");
}

#[test]
fn trajectory_specs_parse_or_are_refused_without_a_panic() {
    check("trajectory specs");
}

#[test]
fn config_text_and_set_values_never_panic_and_errors_name_the_key() {
    check("config text and --set");
}
