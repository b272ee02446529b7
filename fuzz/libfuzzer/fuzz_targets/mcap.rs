//! libFuzzer target `mcap`: [`auv_fuzz::bag::run_mcap`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::bag::run_mcap(data);
});
