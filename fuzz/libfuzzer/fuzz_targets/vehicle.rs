//! libFuzzer target `vehicle`: [`auv_fuzz::world::run_vehicle`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    auv_fuzz::world::run_vehicle(data);
});
