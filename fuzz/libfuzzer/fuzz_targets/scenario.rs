//! libFuzzer target `scenario`: [`auv_fuzz::world::run_scenario`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::world::run_scenario(data);
});
