//! The property targets of `core/examples/properties.rs` with `PROPTEST_CASES` cases (256 if
//! unset) through the shared harness; the example runs 100 000 per target and prints the table.

#[path = "../examples/properties.rs"]
#[allow(dead_code)]
mod properties;

pneuservo_proptest_harness::property_tests! { properties::TARGETS, 256;
    controller_commands_are_always_finite_and_within_limits => "controller commands",
    the_estimator_recovers_from_any_reading => "estimator steps",
    the_observer_stays_within_its_bound => "observer steps",
    trajectory_specs_parse_or_are_refused_without_a_panic => "trajectory specs",
    config_text_and_set_values_never_panic_and_errors_name_the_key => "config text and --set",
}
