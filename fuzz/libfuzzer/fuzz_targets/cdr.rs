//! libFuzzer target `cdr`: [`auv_fuzz::cdr::run`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::cdr::run(data);
});
