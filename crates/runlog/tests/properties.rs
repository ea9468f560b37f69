//! The property targets of `examples/log_properties.rs` with proptest's default case count, 256
//! (PROPTEST_CASES to change; the example runs 100 000 per target and prints the table).

#[path = "../examples/log_properties.rs"]
#[allow(dead_code)]
mod properties;

fn check(name: &str) {
    pneuservo_proptest_harness::check(properties::TARGETS, name, 256);
}

#[test]
fn arbitrary_bytes_are_read_or_refused_without_a_panic() {
    check("arbitrary bytes");
}

#[test]
fn a_framed_payload_decodes_exactly_or_ends_the_log_there() {
    check("framed garbage");
}

#[test]
fn bit_flips_keep_the_records_before_them_and_name_the_damaged_frame() {
    check("bit flips");
}

#[test]
fn a_truncated_log_keeps_every_whole_record_and_reports_the_cut() {
    check("truncations");
}

#[test]
fn arbitrary_records_round_trip_bit_for_bit() {
    check("records round trip");
}

#[test]
fn arbitrary_frames_round_trip() {
    check("frames round trip");
}
