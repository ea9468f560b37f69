//! The property targets of `examples/log_properties.rs` with proptest's default case count, 256
//! (PROPTEST_CASES to change; the example runs 100 000 per target and prints the table).

#[path = "../examples/log_properties.rs"]
#[allow(dead_code)]
mod properties;

pneuservo_proptest_harness::property_tests! { properties::TARGETS, 256;
    arbitrary_bytes_are_read_or_refused_without_a_panic => "arbitrary bytes",
    a_framed_payload_decodes_exactly_or_ends_the_log_there => "framed garbage",
    bit_flips_keep_the_records_before_them_and_name_the_damaged_frame => "bit flips",
    a_truncated_log_keeps_every_whole_record_and_reports_the_cut => "truncations",
    arbitrary_records_round_trip_bit_for_bit => "records round trip",
    arbitrary_frames_round_trip => "frames round trip",
}
