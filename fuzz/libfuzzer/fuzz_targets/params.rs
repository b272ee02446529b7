//! libFuzzer target `params`: [`auv_fuzz::params::run`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::params::run(data);
});
