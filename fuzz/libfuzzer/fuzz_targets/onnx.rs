//! libFuzzer target `onnx`: [`auv_fuzz::model::run`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::model::run(data);
});
