#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| gaitplan_fuzz::checks::planner(data));
