//! libFuzzer target `image`: [`auv_fuzz::image::run`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::image::run(data);
});
