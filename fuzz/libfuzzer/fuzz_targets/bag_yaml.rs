//! libFuzzer target `bag_yaml`: [`auv_fuzz::bag::run_yaml`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::bag::run_yaml(data);
});
