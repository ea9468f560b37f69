//! The property targets of `core/examples/properties.rs` with `PROPTEST_CASES` cases (256 if
//! unset) through the shared harness; the example runs 100 000 per target and prints the table.

#[path = "../examples/properties.rs"]
#[allow(dead_code)]
mod properties;

fn check(name: &str) {
    pneuservo_proptest_harness::check(properties::TARGETS, name, 256);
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
